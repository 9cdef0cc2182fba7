"""A laboratory record to fit: friction against time, and optionally the
drive (load-point displacement, or total strain for STZ) that replays it.

The drive of a record is made into loading segments, each of constant
rate, by a piecewise-linear approximation of the measured drive: the
breakpoints are chosen by Ramer-Douglas-Peucker simplification (Douglas &
Peucker 1973, Cartographica 10, 112) of its running median, to within a
multiple of the measurement scatter, so that the model's load point
follows the record's changes of rate without following its noise.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Record:
    """Rows of a record, in canonical units: model time ``t`` (s, the
    data's time minus ``time_offset``), friction ``mu``, and the drive
    (m of load-point travel, or strain) where the record has it."""
    file: str
    t: np.ndarray
    mu: np.ndarray
    drive: np.ndarray | None
    time_offset: float
    columns: dict

    @property
    def n(self) -> int:
        return len(self.t)


def smoothed(y: np.ndarray, width: int = 21) -> np.ndarray:
    """The running median of ``width`` samples (robust against the spikes
    and quantisation steps of a displacement transducer)."""
    from scipy.ndimage import median_filter
    return median_filter(y, size=max(1, min(width, len(y))), mode="nearest")


def noise_scale(y: np.ndarray, width: int = 21) -> float:
    """The scatter of a series' samples about its running median: their
    standard deviation about it."""
    if len(y) < 3:
        return 0.0
    return float(np.std(y - smoothed(y, width)))


def simplify(t: np.ndarray, x: np.ndarray, tolerance: float) -> np.ndarray:
    """Indices of the breakpoints of a piecewise-linear curve through
    (t, x) that keeps every sample within ``tolerance`` of it
    (Ramer-Douglas-Peucker; the first and last sample always kept)."""
    n = len(t)
    keep = np.zeros(n, dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, n - 1)]
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            continue
        tt, xx = t[i + 1:j], x[i + 1:j]
        line = x[i] + (x[j] - x[i]) * (tt - t[i]) / (t[j] - t[i])
        dev = np.abs(xx - line)
        k = int(np.argmax(dev))
        if dev[k] > tolerance:
            m = i + 1 + k
            keep[m] = True
            stack.append((i, m))
            stack.append((m, j))
    return np.flatnonzero(keep)


@dataclass(frozen=True)
class Drive:
    """The record's drive as constant-rate segments: segment i runs from
    ``knots[i]`` to ``knots[i+1]`` (model time, s) at ``rates[i]``; the
    largest distance of a sample from it (``max_deviation``), the
    tolerance used and the scatter of the measured drive."""
    knots: np.ndarray
    rates: np.ndarray
    start: float
    max_deviation: float
    tolerance: float
    scatter: float

    def at(self, t: np.ndarray) -> np.ndarray:
        x = self.start + np.concatenate([[0.0], np.cumsum(self.rates * np.diff(self.knots))])
        return np.interp(t, self.knots, x)


def _knot_values(t, x, knots, fallback):
    """The values at the knots of the linear spline closest to (t, x) in
    least squares (unbiased at a change of rate, where a running median is
    not); the running median's where an interval between knots holds too
    few samples for that to be well posed."""
    from scipy.interpolate import make_lsq_spline
    counts = np.diff(np.searchsorted(t, knots))
    if len(knots) < 2 or np.any(counts < 3):
        return fallback
    try:
        return make_lsq_spline(t, x, np.concatenate([[knots[0]], knots, [knots[-1]]]), k=1)(knots)
    except (ValueError, np.linalg.LinAlgError):
        return fallback


def piecewise_drive(t: np.ndarray, x: np.ndarray, tolerance: float | None = None) -> Drive:
    """Constant-rate segments through the measured drive x(t): the running
    median of x (:func:`smoothed`) simplified by :func:`simplify` to within
    ``tolerance`` gives the knots.
    The values at the knots are then fitted to x by least squares.  The
    default tolerance, 10 times the scatter of x about its running
    median, is above the largest excursion of Gaussian noise over 10^6
    samples (about 5 sigma), so that segments follow the drive's changes of
    rate, not its noise.  A segment that would run backwards (noise on a
    hold) is a hold: rates are clipped at 0."""
    scatter = noise_scale(x)
    tol = tolerance if tolerance is not None else max(10.0 * scatter, 1e-9 * float(np.ptp(x)))
    xs = smoothed(x)
    idx = simplify(t, xs, tol)
    knots, xk = t[idx], _knot_values(t, x, t[idx], xs[idx])
    rates = np.maximum(np.diff(xk) / np.diff(knots), 0.0)
    drive = Drive(knots, rates, float(xk[0]), 0.0, tol, scatter)
    dev = float(np.max(np.abs(drive.at(t) - x)))
    return Drive(knots, rates, float(xk[0]), dev, tol, scatter)
