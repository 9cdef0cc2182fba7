"""From an experiment's description to the solver's breakpoint table.

1. The loading segments give the time axis: total strain, shear rate and
   pressure as functions of time (:class:`Timeline`).
2. Pulses placed by strain are mapped to time through it (the first time
   the strain is reached), trains are expanded, records are read.
3. Every point where the forcing is not smooth is a breakpoint: segment
   ends, window edges, taper joints, Gaussian centres and cut points,
   every sample of a record.  Between two breakpoints the forcing is one
   row of :mod:`triggering.model.forcing`.
"""
from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..model.forcing import (FT_GDOT, FT_GDOT_SLOPE, FT_NPULSE, FT_PULSE0, FT_RHO, FT_RHO_SLOPE,
                             FT_T0, FT_W, FT_W_SLOPE, GAUSS_CUT, KIND_GAUSSIAN, KIND_TUKEY,
                             PK_END, PK_START, PULSE_STRIDE, forcing_at)
from ..solvers.base import IntervalTable
from .spec import Experiment, Pulse, WaveformPulse


_EPS4 = 4.0 * np.finfo(float).eps


class ScheduleError(ValueError):
    """A loading or pulse that cannot be placed; ``key`` is its spec path."""

    def __init__(self, key: str, message: str):
        self.key = key
        super().__init__(message)


@dataclass(frozen=True)
class Timeline:
    """The loading history on the time axis: segment i runs from t[i] to
    t[i+1] with drive rate rate0[i] + slope[i] (t - t[i]) at pressure[i].
    The drive is the law's (:attr:`triggering.model.base.Law.drive`): here
    called ``strain`` throughout, it is the total shear strain for STZ and
    the load-point displacement (m) for rate and state."""
    t: np.ndarray
    strain: np.ndarray
    rate0: np.ndarray
    slope: np.ndarray
    pressure: np.ndarray
    ref_rate: np.ndarray      # the rate event thresholds refer to, per segment
    one_pressure: bool        # the same pressure in every segment

    @property
    def t_end(self) -> float:
        return float(self.t[-1])

    @property
    def final_strain(self) -> float:
        return float(self.strain[-1])

    def segment_of(self, t, ends: bool = True):
        n = len(self.rate0)
        if isinstance(t, float):       # a scalar: Python ints, not numpy's ufuncs
            return 0 if n == 1 else min(max(int(self.t.searchsorted(
                t, side="left" if ends else "right")) - 1, 0), n - 1)
        if n == 1:     # one loading segment: no search
            return np.zeros(np.shape(t), dtype=np.intp) if np.ndim(t) else 0
        k = self.t.searchsorted(t, side="left" if ends else "right") - 1
        # np.minimum/np.maximum: np.clip's Python wrapper costs more than the search
        return np.minimum(np.maximum(k, 0), n - 1)

    def strain_at(self, t):
        if isinstance(t, float):       # a scalar: the same arithmetic on Python floats
            k = self.segment_of(t)
            tau = t - float(self.t[k])
            return (float(self.strain[k]) + float(self.rate0[k]) * tau
                    + 0.5 * float(self.slope[k]) * tau * tau)
        t = np.asarray(t, dtype=float)
        # one segment: its scalars broadcast (the same values as a gather)
        k = 0 if len(self.rate0) == 1 else self.segment_of(t)
        tau = t - self.t[k]
        return self.strain[k] + self.rate0[k] * tau + 0.5 * self.slope[k] * tau * tau

    def rate_at(self, t, ends: bool = False):
        if isinstance(t, float):       # a scalar: the same arithmetic on Python floats
            k = self.segment_of(t, ends)
            return float(self.rate0[k]) + float(self.slope[k]) * (t - float(self.t[k]))
        k = 0 if len(self.rate0) == 1 else self.segment_of(t, ends)
        return self.rate0[k] + self.slope[k] * (np.asarray(t) - self.t[k])

    def pressure_at(self, t, ends: bool = True):
        if self.one_pressure and np.ndim(t):     # no search for what is the same everywhere
            return np.full(np.shape(t), self.pressure[0])
        return self.pressure[self.segment_of(t, ends)]

    def times_at(self, strains) -> np.ndarray:
        """First time the total strain reaches each of ``strains`` (inf if never)."""
        x = np.asarray(strains, dtype=float)
        k = np.clip(np.searchsorted(self.strain, x, side="left") - 1, 0, len(self.rate0) - 1)
        d = x - self.strain[k]
        r0, s = self.rate0[k], self.slope[k]
        with np.errstate(invalid="ignore", divide="ignore"):
            t = self.t[k] + 2.0 * d / (r0 + np.sqrt(r0 * r0 + 2.0 * s * d))
        t[x <= self.strain[0]] = self.t[0]
        t[x > self.strain[-1]] = np.inf
        return t

    def time_at(self, strain: float) -> float:
        """First time the total strain reaches ``strain`` (inf if never)."""
        return float(self.times_at([strain])[0])


def build_timeline(exp: Experiment) -> Timeline:
    t, strain, rate0, slope, pressure = [0.0], [0.0], [], [], []
    p = exp.pressure
    for i, seg in enumerate(exp.loading):
        r0 = seg.rate
        r1 = seg.rate_end if seg.rate_end is not None else r0
        if seg.pressure is not None:
            p = seg.pressure
        if seg.until_drive is not None:
            d = seg.until_drive - strain[-1]
            if not d > 0:
                raise ScheduleError(f"loading[{i}].{exp.loading_keys[2]}",
                                    f"expected a {_drive_name(exp)} beyond the {strain[-1]:.6g} "
                                    f"reached before this segment, got {seg.until_drive:g}")
            if r0 + r1 <= 0:
                raise ScheduleError(f"loading[{i}].{exp.loading_keys[2]}",
                                    f"a hold ({_rate_name(exp)} 0) never reaches a {_drive_name(exp)}: "
                                    "end it with until_time or duration")
            T = 2.0 * d / (r0 + r1)
        elif seg.until_time is not None:
            T = seg.until_time - t[-1]
            if not T > 0:
                raise ScheduleError(f"loading[{i}].until_time", f"expected a time after this segment's "
                                    f"start ({t[-1]:.9g} s), got {seg.until_time:g}")
        else:
            T = seg.duration
        rate0.append(r0)
        slope.append((r1 - r0) / T)
        pressure.append(p)
        # the strain a segment ends at is exact, not accumulated
        strain.append(seg.until_drive if seg.until_drive is not None else strain[-1] + 0.5 * (r0 + r1) * T)
        t.append(t[-1] + T)
    ref = [max(a, a + b * (t1 - t0)) for a, b, t0, t1 in zip(rate0, slope, t[:-1], t[1:])]
    moving = [k for k, r in enumerate(ref) if r > 0]
    if not moving:
        raise ScheduleError("loading", f"expected at least one segment with a {_rate_name(exp)} > 0")
    # holds take the event thresholds of the last moving segment (or the first, if they lead)
    for k in range(len(ref)):
        if ref[k] == 0:
            before = [j for j in moving if j < k]
            ref[k] = ref[before[-1]] if before else ref[moving[0]]
    # two arrays, their rows the fields (a run builds one timeline: each array costs)
    ends, segs = np.array((t, strain)), np.array((rate0, slope, pressure, ref))
    return Timeline(ends[0], ends[1], segs[0], segs[1], segs[2], segs[3],
                    pressure.count(pressure[0]) == len(pressure))


def _drive_name(exp: Experiment) -> str:
    return "strain" if exp.model == "stz" else "load-point displacement"


def _rate_name(exp: Experiment) -> str:
    return "shear rate" if exp.model == "stz" else "load-point velocity"


# --- pulses -------------------------------------------------------------

def _start(p, tl: Timeline, key: str) -> float:
    if p.start_time is not None:
        return p.start_time
    t = tl.time_at(p.start_strain)
    if not math.isfinite(t):
        raise ScheduleError(f"{key}.start_strain", f"expected a strain reached by the loading "
                            f"(up to {tl.final_strain:.6g}), got {p.start_strain:g}")
    return t


def pulse_times(p: Pulse, tl: Timeline, key: str) -> list[tuple[float, float]]:
    """[start, end] in seconds of each repetition of ``p``."""
    if p.kind == "gaussian":
        c = p.center_time if p.center_time is not None else tl.time_at(p.center_strain)
        if not math.isfinite(c):
            raise ScheduleError(f"{key}.center_strain", f"expected a strain reached by the loading "
                                f"(up to {tl.final_strain:.6g}), got {p.center_strain:g}")
        a, b = c - GAUSS_CUT * p.sigma, c + GAUSS_CUT * p.sigma
    else:
        a = _start(p, tl, key)
        if p.end_time is not None:
            b = p.end_time
        elif p.end_strain is not None:
            b = tl.time_at(p.end_strain)
            if not math.isfinite(b):
                b = math.inf      # runs to the end of the loading
        else:
            b = a + p.duration
        if not b > a:
            which = "end_time" if p.end_time is not None else "end_strain"
            raise ScheduleError(f"{key}.{which}", f"expected the pulse to end after it starts "
                                f"(t = {a:.9g} s), it ends at t = {b:.9g} s")
    period = p.period or 0.0
    if p.count > 1 and not period > 0:
        raise ScheduleError(f"{key}.period", "a train (count > 1) needs a period > 0 (s)")
    return [(a + k * period, b + k * period) for k in range(p.count)]


@functools.lru_cache(maxsize=32)
def read_record(file: str, seed_id, response, bandpass, units):
    """Memoised :func:`.waveform.read_intensity` (validation and the run read
    the same record)."""
    from .waveform import read_intensity
    return read_intensity(file, seed_id=seed_id, response=response, bandpass=bandpass, units=units)


def record_rho(w: WaveformPulse, tl: Timeline, key: str) -> tuple[np.ndarray, np.ndarray]:
    """Model times and rho of every sample of a record."""
    rec = read_record(w.file, w.seed_id, w.response, w.bandpass, w.units)
    t = _start(w, tl, key) + w.time_scale * rec.t
    if w.rho_peak is not None:
        peak = float(np.max(rec.intensity))
        rho = w.rho_peak * rec.intensity / peak if peak > 0 else np.zeros_like(rec.intensity)
    else:
        # rho per unit acceleration amplitude; I ~ acceleration / (4 pi^2)
        rho = w.rho_per_m_s2 * 4.0 * math.pi ** 2 * rec.intensity
    return t, rho


# --- the table ----------------------------------------------------------

@dataclass(frozen=True)
class Schedule:
    timeline: Timeline
    table: IntervalTable

    def strain_at(self, t):
        return self.timeline.strain_at(t)

    def time_at(self, strain):
        return self.timeline.time_at(strain)

    def rho_at(self, t) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        return _rho_series(t, self.table.interval_of(t), self.table.F)

    def row_at(self, t: float) -> int:
        """Index of the breakpoint at time t (the interval starting there)."""
        return int(np.searchsorted(self.table.t_edges, t, side="left"))

    def rows_at(self, times) -> list[int]:
        """:meth:`row_at` of each of ``times``."""
        return np.searchsorted(self.table.t_edges, np.asarray(times, dtype=float), side="left").tolist()

    def constant_from(self) -> np.ndarray:
        """Per interval: the forcing and parameters do not change from its
        start to the end of the run."""
        tb = self.table
        F = tb.F[:, 1:]                   # FT_T0 (column 0) differs by construction
        step_same = np.ones(len(tb), dtype=bool)
        step_same[:-1] = np.all(F[:-1] == F[1:], axis=1) & np.all(tb.P[:-1] == tb.P[1:], axis=1)
        ok = step_same & (tb.tscale == 0)
        return np.logical_and.accumulate(ok[::-1])[::-1]   # ok here and at every later row

    def pressure_at(self, t) -> np.ndarray:
        """Pressure at times t; a time on a breakpoint has the pressure of
        the interval it ends (the state there is the one before any step)."""
        return self.timeline.pressure_at(t, ends=True)


@njit(cache=True)
def _rho_series(t, idx, Fs):
    out = np.empty(t.shape[0])
    for i in range(t.shape[0]):
        out[i] = forcing_at(t[i], Fs[idx[i]])[1]
    return out


def build_schedule(exp: Experiment, extra_times=(), timeline: Timeline | None = None) -> Schedule:
    """The breakpoint table of ``exp``; ``extra_times`` (s) are added as
    breakpoints (places where a run may pause: chunk ends, branch points,
    trajectory samples).  ``timeline``: ``exp``'s, if already built.

    Pulses are placed here (in Python, where a misplaced one is reported by
    its key); the table itself is assembled by :func:`_assemble`."""
    tl = build_timeline(exp) if timeline is None else timeline
    t_end = tl.t_end
    cuts = [tl.t, np.asarray(extra_times, dtype=float)]
    windows, pulses, rec_t, rec_rho, rec_inv_ct = [], [], [], [], []
    for i, v in enumerate(exp.vibration):
        key = f"vibration[{i}]"
        inv_ct = 1.0 / v.chi_tilde
        if isinstance(v, WaveformPulse):
            tr, rr = record_rho(v, tl, key)
            rec_t.append(tr)
            rec_rho.append(rr)
            rec_inv_ct.append(inv_ct)
            cuts.append(tr[(tr > 0) & (tr < t_end)])
            continue
        for a, b in pulse_times(v, tl, key):
            if v.kind == "window":
                windows.append((a, b, v.rho, inv_ct))
                cuts.append(np.array([a, b]))
            elif v.kind == "gaussian":
                pulses.append((KIND_GAUSSIAN, a, b, v.rho, v.sigma, inv_ct, v.sigma))
                cuts.append(np.array([a, 0.5 * (a + b), b]))
            else:
                taper = 1.0 if v.kind == "hann" else v.taper
                half = 0.5 * taper * (b - a)
                pulses.append((KIND_TUKEY, a, b, v.rho, taper, inv_ct, half if half > 0 else b - a))
                cuts.append(np.array([a, a + half, b - half, b]))
    # one parameter row per loading segment (pack once per distinct pressure)
    law = exp.law
    pressures = tl.pressure.tolist()
    rows = {pr: law.pack(exp, pr) for pr in dict.fromkeys(pressures)}
    P_seg = np.array([rows[pr] for pr in pressures])
    bp, F, P, thr, tscale = _assemble(
        np.concatenate(cuts), t_end, tl.t, tl.rate0, tl.slope, tl.ref_rate, P_seg,
        np.array(windows, dtype=float).reshape(-1, 4) if windows else _NO_WINDOWS,
        np.array(pulses, dtype=float).reshape(-1, 7) if pulses else _NO_PULSES,
        np.concatenate(rec_t) if rec_t else _NONE, np.concatenate(rec_rho) if rec_rho else _NONE,
        np.array([0, *itertools.accumulate(len(r) for r in rec_t)], dtype=np.int64) if rec_t else _NO_RECORDS,
        np.array(rec_inv_ct, dtype=float) if rec_t else _NONE, float(exp.events.on), float(exp.events.off))
    return Schedule(tl, AssembledTable(bp, F, P, thr, tscale))


class AssembledTable(IntervalTable):
    """An :class:`~triggering.solvers.base.IntervalTable` as
    :func:`_assemble` makes it: increasing breakpoints and one row per
    interval by construction, so not checked again (every run builds one)."""

    def _check(self):
        pass


# no vibration: the empty arrays _assemble is given (made once, not per run)
_NONE = np.zeros(0)
_NO_WINDOWS, _NO_PULSES = np.zeros((0, 4)), np.zeros((0, 7))
_NO_RECORDS = np.zeros(1, dtype=np.int64)      # the offsets of no record


@njit(cache=True)
def _assemble(cuts, t_end, seg_t, seg_rate0, seg_slope, seg_ref, P_seg, windows, pulses,
              rec_t, rec_rho, rec_off, rec_inv_ct, on, off):
    """The table's arrays (t_edges, F, P, thresholds, tscale) from the
    breakpoint candidates ``cuts`` and the placed forcing: the loading
    segments (start times ``seg_t``, rates, reference rates, parameter
    rows), ``windows`` (start, end, rho, 1/chi_tilde), analytic ``pulses``
    (the six PK_* values, then their time scale) and sampled records
    (concatenated times and rho, split at ``rec_off``).  Compiled: it is
    most of the fixed cost of a short run, in many small array steps."""
    bp = np.sort(cuts)
    bp = bp[(bp >= 0.0) & (bp <= t_end)]
    # drop repeated breakpoints, and those closer than round-off to a neighbour
    keep = np.empty(len(bp), dtype=np.bool_)
    keep[0] = True
    for i in range(1, len(bp)):
        keep[i] = bp[i] - bp[i - 1] > _EPS4 * max(1.0, bp[i])
    bp = bp[keep]
    bp[-1] = t_end
    n = len(bp) - 1
    a, b = bp[:-1], bp[1:]
    mid = 0.5 * (a + b)
    # the loading segment of each interval (that of its midpoint)
    nseg = len(seg_rate0)
    seg = np.zeros(n, dtype=np.int64)
    if nseg > 1:
        seg = np.minimum(np.maximum(np.searchsorted(seg_t, mid) - 1, 0), nseg - 1)

    count = 0
    if len(pulses):
        for i in range(n):
            c = 0
            for k in range(len(pulses)):
                if pulses[k, PK_START] < b[i] and pulses[k, PK_END] > a[i]:
                    c += 1
            count = max(count, c)
    F = np.zeros((n, FT_PULSE0 + PULSE_STRIDE * count))
    tscale = b - a
    thr = np.empty((n, 3))
    P = np.empty((n, P_seg.shape[1]))
    for i in range(n):
        k = seg[i]
        gdot_a = seg_rate0[k] + seg_slope[k] * (a[i] - seg_t[k])
        F[i, FT_T0] = a[i]
        F[i, FT_GDOT] = gdot_a
        F[i, FT_GDOT_SLOPE] = seg_slope[k]
        for j in range(len(windows)):
            if windows[j, 0] < mid[i] and mid[i] < windows[j, 1]:
                F[i, FT_RHO] += windows[j, 2]
                F[i, FT_W] += windows[j, 2] * windows[j, 3]
        P[i] = P_seg[k]
        thr[i, 0] = on * seg_ref[k]
        thr[i, 1] = off * seg_ref[k]
        thr[i, 2] = gdot_a if seg_slope[k] == 0.0 else 0.0   # stress extrema only at constant rate
    # records: linear between samples (every sample is a breakpoint)
    for r in range(len(rec_inv_ct)):
        tr, rr = rec_t[rec_off[r]:rec_off[r + 1]], rec_rho[rec_off[r]:rec_off[r + 1]]
        on_r = (mid > tr[0]) & (mid < tr[-1])
        ra, rb = np.interp(a[on_r], tr, rr), np.interp(b[on_r], tr, rr)
        sl = (rb - ra) / (b[on_r] - a[on_r])
        rows = np.flatnonzero(on_r)
        for j in range(len(rows)):
            i = rows[j]
            F[i, FT_RHO] += ra[j]
            F[i, FT_RHO_SLOPE] += sl[j]
            F[i, FT_W] += ra[j] * rec_inv_ct[r]
            F[i, FT_W_SLOPE] += sl[j] * rec_inv_ct[r]
    # analytic pulses: each overlapping one in the next free slot of the row
    for k in range(len(pulses)):
        for i in range(n):
            if pulses[k, PK_START] < b[i] and pulses[k, PK_END] > a[i]:
                base = FT_PULSE0 + PULSE_STRIDE * int(F[i, FT_NPULSE])
                for j in range(PULSE_STRIDE):
                    F[i, base + j] = pulses[k, j]
                tscale[i] = min(tscale[i], pulses[k, PULSE_STRIDE])
                F[i, FT_NPULSE] += 1.0
    for i in range(n):
        if F[i, FT_GDOT_SLOPE] == 0.0 and F[i, FT_RHO_SLOPE] == 0.0 and F[i, FT_NPULSE] == 0.0:
            tscale[i] = 0.0      # constant forcing: df/dt = 0
    return bp, F, P, thr, tscale
