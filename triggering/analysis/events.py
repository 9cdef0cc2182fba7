"""Slip events from the solver's crossing log, for any law.

An event opens where the law's slip rate (the STZ plastic strain rate, the
rate-and-state slip velocity) rises through ``on`` times the drive rate
and closes where it falls back through ``off`` times it (the hysteresis is
applied by the solver while it locates the crossings on its dense output).
The log also carries the extremes of mu over the steps between crossings
and the exact stress extrema (slip rate = drive rate, i.e. d mu/dt = 0),
from which:

* peak stress: the largest stress between the end of the previous event
  (or the start) and the onset;
* minimum stress: the smallest stress between the onset and the next onset
  (or the end of the run), i.e. at the end of the post-slip decay;
* stress drop = peak - minimum (also divided by the pressure at onset);
  recurrence = onset minus previous onset; cycle phase = recurrence over
  the median recurrence (1 on a limit cycle, < 1 for an early event);
* the law's own columns from the state at onset and end (STZ: plastic
  strain released, chi at onset and its jump; rate and state: slip, and
  the change of ln theta), named by the law (:class:`triggering.model.base.Law`).

Events shorter than ``min_duration`` (s) are dropped (a flicker of the
rate through the thresholds is not a slip).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..solvers.base import (L_KIND, L_MAX_OBS, L_MAX_Y0, L_MIN_Y0, L_OBS, L_T, L_Y0, ROW_EXT_DOWN,
                            ROW_EXT_UP, ROW_OFF, ROW_ON, ROW_SEGMENT_END, ROW_START)

def may_be_empty(law) -> tuple[str, ...]:
    """Columns that may be NaN: those of the end of an event still open when
    the run ends, and the recurrence of the first event."""
    return ("end_time_s", f"end_{law.drive}", "duration_s", *law.event_state_columns, "recurrence_s",
            "cycle_phase")


# rows of the event array _scan returns (one column per event)
(_ONSET, _END, _DURATION, _PEAK, _LOW, _DROP, _DROP_OVER_P, _PEAK_RATE, _RECURRENCE, _PHASE,
 _ONSET_DRIVE, _END_DRIVE, N_SCALAR_ROWS) = range(13)


@njit(cache=True)
def _scan(log, p, drive, min_duration):
    """The crossing log, row by row, to the event catalog and the stress
    extrema.  Events: one column per event, rows ``_ONSET`` ...
    ``_END_DRIVE``, then the state at onset and the state at the end (n
    rows each; NaN where an event is still open or has no predecessor);
    events shorter than ``min_duration`` dropped.  Extrema: rows time,
    stress, is_max (1.0 or 0.0).  Stresses are mu times ``p``, the drive
    (strain, load-point displacement) ``drive`` (both per log row)."""
    n = log.shape[0]
    ny = log.shape[1] - L_Y0
    # per event: onset, end, peak, low, peak obs, p, onset drive, end drive, y onset, y end
    E = np.full((n, 8 + 2 * ny), np.nan)
    m = 0
    peak_run = -np.inf
    min_run = np.inf
    cur = -1
    for r in range(n):
        kind = int(log[r, L_KIND])
        v = log[r, L_MAX_Y0] * p[r]
        if v > peak_run:            # max()/min() of Python, NaN included
            peak_run = v
        v = log[r, L_MIN_Y0] * p[r]
        if v < min_run:
            min_run = v
        if cur >= 0 and log[r, L_MAX_OBS] > E[cur, 4]:
            E[cur, 4] = log[r, L_MAX_OBS]
        if kind == ROW_ON:
            if m > 0:
                E[m - 1, 3] = min_run
            cur = m
            m += 1
            E[cur, 0] = log[r, L_T]
            E[cur, 2] = peak_run
            E[cur, 4] = log[r, L_OBS]
            E[cur, 5] = p[r]
            E[cur, 6] = drive[r]
            for j in range(ny):
                E[cur, 8 + j] = log[r, L_Y0 + j]
            min_run = log[r, L_Y0] * p[r]
        elif kind == ROW_OFF and cur >= 0:
            E[cur, 1] = log[r, L_T]
            E[cur, 7] = drive[r]
            for j in range(ny):
                E[cur, 8 + ny + j] = log[r, L_Y0 + j]
            cur = -1
            peak_run = log[r, L_Y0] * p[r]
    if m > 0:
        E[m - 1, 3] = min_run
    keep = np.empty(m, dtype=np.bool_)
    for i in range(m):
        keep[i] = not (E[i, 1] - E[i, 0] < min_duration)
    E = E[:m][keep]
    k = E.shape[0]
    C = np.empty((N_SCALAR_ROWS + 2 * ny, k))
    for i in range(k):
        C[_ONSET, i] = E[i, 0]
        C[_END, i] = E[i, 1]
        C[_DURATION, i] = E[i, 1] - E[i, 0]
        C[_PEAK, i] = E[i, 2]
        C[_LOW, i] = E[i, 3]
        C[_DROP, i] = E[i, 2] - E[i, 3]
        C[_DROP_OVER_P, i] = (E[i, 2] - E[i, 3]) / E[i, 5]
        C[_PEAK_RATE, i] = E[i, 4]
        C[_RECURRENCE, i] = E[i, 0] - E[i - 1, 0] if i > 0 else np.nan
        C[_ONSET_DRIVE, i] = E[i, 6]
        C[_END_DRIVE, i] = E[i, 7]
        for j in range(2 * ny):
            C[N_SCALAR_ROWS + j, i] = E[i, 8 + j]
    # cycle phase: recurrence over the median recurrence
    median = np.median(C[_RECURRENCE, 1:]) if k > 1 else np.nan
    for i in range(k):
        C[_PHASE, i] = C[_RECURRENCE, i] / median
    n_ext = 0
    for r in range(n):
        if log[r, L_KIND] == ROW_EXT_UP or log[r, L_KIND] == ROW_EXT_DOWN:
            n_ext += 1
    X = np.empty((3, n_ext))
    j = 0
    for r in range(n):
        if log[r, L_KIND] == ROW_EXT_UP or log[r, L_KIND] == ROW_EXT_DOWN:
            X[0, j] = log[r, L_T]
            X[1, j] = log[r, L_Y0] * p[r]
            X[2, j] = 1.0 if log[r, L_KIND] == ROW_EXT_UP else 0.0
            j += 1
    return C, X


@njit(cache=True)
def sampled(log, samples):
    """The trajectory (:func:`~triggering.solvers.base.traj_width` layout) at
    the sample times of ``trajectory: {every: dt}``, from the log: each
    sample is a breakpoint, so the row that starts the run or ends an
    interval there holds its state (the nearest such row, where a sample
    fell within round-off of another breakpoint and was merged with it).
    ``samples`` increase and lie within the run."""
    ny = log.shape[1] - L_Y0
    rows = np.empty(log.shape[0], dtype=np.int64)
    m = 0
    for r in range(log.shape[0]):
        k = int(log[r, L_KIND])
        if k == ROW_START or k == ROW_SEGMENT_END:
            rows[m] = r
            m += 1
    out = np.empty((samples.shape[0], ny + 2))
    j = 0
    for i in range(samples.shape[0]):
        s = samples[i]
        while j + 1 < m and abs(log[rows[j + 1], L_T] - s) <= abs(log[rows[j], L_T] - s):
            j += 1
        r = rows[j]
        out[i, 0] = log[r, L_T]
        for c in range(ny):
            out[i, 1 + c] = log[r, L_Y0 + c]
        out[i, ny + 1] = log[r, L_OBS]
    return out


def catalog(log: np.ndarray, law, drive_at, pressure_at, min_duration: float = 0.0) -> tuple[dict, dict]:
    """The event catalog (numpy columns, in this order; the drive, the state
    columns and the peak rate named by ``law``) and the located stress maxima and minima (d mu/dt = 0,
    columns time_s, stress_MPa, is_max, in time order) of ``log``, from one
    pass over it.  ``drive_at(t)`` maps time to the drive (total strain,
    load-point displacement), ``pressure_at(t)`` to the pressure (MPa) for
    the stresses s = mu p."""
    log = np.ascontiguousarray(log, dtype=float)
    t = log[:, L_T]
    C, X = _scan(log, np.asarray(pressure_at(t), dtype=float), np.asarray(drive_at(t), dtype=float),
                 float(min_duration))
    ny = log.shape[1] - L_Y0
    d = law.drive
    events = {
        "event": np.arange(1, C.shape[1] + 1),
        "onset_time_s": C[_ONSET],
        f"onset_{d}": C[_ONSET_DRIVE],
        "end_time_s": C[_END],
        f"end_{d}": C[_END_DRIVE],
        "duration_s": C[_DURATION],
        "peak_stress_MPa": C[_PEAK],
        "min_stress_MPa": C[_LOW],
        "stress_drop_MPa": C[_DROP],
        "stress_drop_over_p": C[_DROP_OVER_P],
        **law.event_state(C[N_SCALAR_ROWS:N_SCALAR_ROWS + ny], C[N_SCALAR_ROWS + ny:]),
        law.peak_rate_column: C[_PEAK_RATE],
        "recurrence_s": C[_RECURRENCE],
        "cycle_phase": C[_PHASE],
    }
    return events, {"time_s": X[0], "stress_MPa": X[1], "is_max": X[2] != 0.0}


def event_columns(log: np.ndarray, law, drive_at, pressure_at, min_duration: float = 0.0) -> dict:
    """The event catalog as a dict of numpy columns (see :func:`catalog`)."""
    return catalog(log, law, drive_at, pressure_at, min_duration)[0]


def as_frame(columns: dict) -> pd.DataFrame:
    """The catalog's columns as a DataFrame, in the order :func:`catalog`
    builds them (passing ``columns=`` to pandas would reindex: 0.07 of the
    0.18 ms it takes for a short catalog)."""
    import pandas as pd     # here: a run that only needs the summary never loads pandas
    return pd.DataFrame(columns)


def event_table(log: np.ndarray, law, drive_at, pressure_at, min_duration: float = 0.0) -> pd.DataFrame:
    """One row per slip event (see :func:`catalog`)."""
    return as_frame(event_columns(log, law, drive_at, pressure_at, min_duration))
