"""Slip events from the solver's crossing log.

An event opens where the plastic strain rate rises through ``on`` times the
imposed rate and closes where it falls back through ``off`` times it (the
hysteresis is applied by the solver while it locates the crossings on its
dense output).  The log also carries the extremes of mu over the steps
between crossings and the exact stress extrema (gdot_pl = gdot, i.e.
d mu/dt = 0 in eq:sdot), from which:

* peak stress: the largest stress between the end of the previous event
  (or the start) and the onset;
* minimum stress: the smallest stress between the onset and the next onset
  (or the end of the run), i.e. at the end of the post-slip decay;
* stress drop = peak - minimum (also divided by the pressure at onset);
  recurrence = onset minus previous onset; cycle phase = recurrence over
  the median recurrence (1 on a limit cycle, < 1 for an early event);
* plastic strain released and jump in chi: their change from onset to end.

Events shorter than ``min_duration`` (s) are dropped (a flicker of the
rate through the thresholds is not a slip).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..solvers.rodas import (L_KIND, L_MAX_OBS, L_MAX_Y0, L_MIN_Y0, L_OBS, L_T, L_Y0, ROW_EXT_DOWN,
                             ROW_EXT_UP, ROW_OFF, ROW_ON)

EVENT_COLUMNS = ["event", "onset_time_s", "onset_strain", "end_time_s", "end_strain", "duration_s",
                 "peak_stress_MPa", "min_stress_MPa", "stress_drop_MPa", "stress_drop_over_p",
                 "plastic_strain_released", "chi_onset", "chi_jump", "peak_plastic_strain_rate",
                 "recurrence_s", "cycle_phase"]
# Empty (NaN) by definition: for the first event (no previous one), or for an
# event still open when the run ends (no end).
MAY_BE_EMPTY = ("end_time_s", "end_strain", "duration_s", "plastic_strain_released", "chi_jump",
                "recurrence_s", "cycle_phase")


# rows of the event array _scan returns (one column per event)
(_ONSET, _END, _DURATION, _PEAK, _LOW, _DROP, _DROP_OVER_P, _RELEASED, _CHI_ONSET, _CHI_JUMP,
 _PEAK_RATE, _RECURRENCE, _PHASE, _ONSET_STRAIN, _END_STRAIN) = range(15)


@njit(cache=True)
def _scan(log, p, strain, min_duration):
    """The crossing log, row by row, to the event catalog and the stress
    extrema.  Events: one column per event, rows ``_ONSET`` ...
    ``_END_STRAIN`` (NaN where an event is still open or has no
    predecessor); events shorter than ``min_duration`` dropped.  Extrema:
    rows time, stress, is_max (1.0 or 0.0).  Stresses are mu times ``p``,
    strains ``strain`` (both per log row)."""
    n = log.shape[0]
    E = np.full((n, 12), np.nan)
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
            E[cur, 6] = log[r, L_Y0 + 1]
            E[cur, 7] = log[r, L_Y0 + 2]
            E[cur, 10] = strain[r]
            min_run = log[r, L_Y0] * p[r]
        elif kind == ROW_OFF and cur >= 0:
            E[cur, 1] = log[r, L_T]
            E[cur, 8] = log[r, L_Y0 + 1]
            E[cur, 9] = log[r, L_Y0 + 2]
            E[cur, 11] = strain[r]
            cur = -1
            peak_run = log[r, L_Y0] * p[r]
    if m > 0:
        E[m - 1, 3] = min_run
    keep = np.empty(m, dtype=np.bool_)
    for i in range(m):
        keep[i] = not (E[i, 1] - E[i, 0] < min_duration)
    E = E[:m][keep]
    k = E.shape[0]
    C = np.empty((15, k))
    for i in range(k):
        C[_ONSET, i] = E[i, 0]
        C[_END, i] = E[i, 1]
        C[_DURATION, i] = E[i, 1] - E[i, 0]
        C[_PEAK, i] = E[i, 2]
        C[_LOW, i] = E[i, 3]
        C[_DROP, i] = E[i, 2] - E[i, 3]
        C[_DROP_OVER_P, i] = (E[i, 2] - E[i, 3]) / E[i, 5]
        C[_RELEASED, i] = E[i, 9] - E[i, 7]
        C[_CHI_ONSET, i] = E[i, 6]
        C[_CHI_JUMP, i] = E[i, 8] - E[i, 6]
        C[_PEAK_RATE, i] = E[i, 4]
        C[_RECURRENCE, i] = E[i, 0] - E[i - 1, 0] if i > 0 else np.nan
        C[_ONSET_STRAIN, i] = E[i, 10]
        C[_END_STRAIN, i] = E[i, 11]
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


def catalog(log: np.ndarray, strain_at, pressure_at, min_duration: float = 0.0) -> tuple[dict, dict]:
    """The event catalog (:func:`event_columns`) and the located stress
    maxima and minima (d mu/dt = 0, columns time_s, stress_MPa, is_max, in
    time order) of ``log``, from one pass over it."""
    log = np.ascontiguousarray(log, dtype=float)
    t = log[:, L_T]
    C, X = _scan(log, np.asarray(pressure_at(t), dtype=float), np.asarray(strain_at(t), dtype=float),
                 float(min_duration))
    events = {
        "event": np.arange(1, C.shape[1] + 1),
        "onset_time_s": C[_ONSET],
        "onset_strain": C[_ONSET_STRAIN],
        "end_time_s": C[_END],
        "end_strain": C[_END_STRAIN],
        "duration_s": C[_DURATION],
        "peak_stress_MPa": C[_PEAK],
        "min_stress_MPa": C[_LOW],
        "stress_drop_MPa": C[_DROP],
        "stress_drop_over_p": C[_DROP_OVER_P],
        "plastic_strain_released": C[_RELEASED],
        "chi_onset": C[_CHI_ONSET],
        "chi_jump": C[_CHI_JUMP],
        "peak_plastic_strain_rate": C[_PEAK_RATE],
        "recurrence_s": C[_RECURRENCE],
        "cycle_phase": C[_PHASE],
    }
    return events, {"time_s": X[0], "stress_MPa": X[1], "is_max": X[2] != 0.0}


def event_columns(log: np.ndarray, strain_at, pressure_at, min_duration: float = 0.0) -> dict:
    """The event catalog as a dict of numpy columns (:data:`EVENT_COLUMNS`);
    ``strain_at(t)`` maps time to total strain and ``pressure_at(t)`` to
    pressure (MPa) for the stresses s = mu p."""
    return catalog(log, strain_at, pressure_at, min_duration)[0]


def as_frame(columns: dict) -> pd.DataFrame:
    """The catalog's columns as a DataFrame in :data:`EVENT_COLUMNS` order.
    Passing ``columns=`` to pandas reindexes (0.07 of the 0.18 ms it takes
    for a short catalog), so only a dict in another order gets it."""
    import pandas as pd     # here: a run that only needs the summary never loads pandas
    if list(columns) == EVENT_COLUMNS:
        return pd.DataFrame(columns)
    return pd.DataFrame(columns, columns=EVENT_COLUMNS)


def event_table(log: np.ndarray, strain_at, pressure_at, min_duration: float = 0.0) -> pd.DataFrame:
    """One row per slip event (see :func:`event_columns`)."""
    return as_frame(event_columns(log, strain_at, pressure_at, min_duration))
