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
import pandas as pd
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


@njit(cache=True)
def _scan(log, p, min_duration):
    """The crossing log, row by row, to one row per event: onset, end,
    peak stress, min stress, peak rate, p at onset, chi and plastic strain
    at onset and at the end (NaN while open); events shorter than
    ``min_duration`` dropped.  Stresses are mu times ``p`` (per row)."""
    n = log.shape[0]
    E = np.full((n, 10), np.nan)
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
            min_run = log[r, L_Y0] * p[r]
        elif kind == ROW_OFF and cur >= 0:
            E[cur, 1] = log[r, L_T]
            E[cur, 8] = log[r, L_Y0 + 1]
            E[cur, 9] = log[r, L_Y0 + 2]
            cur = -1
            peak_run = log[r, L_Y0] * p[r]
    if m > 0:
        E[m - 1, 3] = min_run
    keep = np.empty(m, dtype=np.bool_)
    for i in range(m):
        keep[i] = not (E[i, 1] - E[i, 0] < min_duration)
    return E[:m][keep]


def _median(x: np.ndarray) -> float:
    """np.median of finite values, without its Python overhead."""
    x = np.sort(x)
    k = len(x) // 2
    return float(x[k]) if len(x) % 2 else float((x[k - 1] + x[k]) / 2.0)


def event_columns(log: np.ndarray, strain_at, pressure_at, min_duration: float = 0.0) -> dict:
    """The event catalog as a dict of numpy columns (:data:`EVENT_COLUMNS`);
    ``strain_at(t)`` maps time to total strain and ``pressure_at(t)`` to
    pressure (MPa) for the stresses s = mu p."""
    log = np.ascontiguousarray(log, dtype=float)
    p = np.asarray(pressure_at(log[:, L_T]), dtype=float)
    E = _scan(log, p, float(min_duration))
    onset, end, peak, low = E[:, 0], E[:, 1], E[:, 2], E[:, 3]
    n = len(onset)
    if n:
        recurrence = np.empty(n)
        recurrence[0] = np.nan
        np.subtract(onset[1:], onset[:-1], out=recurrence[1:])
    else:
        recurrence = onset
    median = _median(recurrence[1:]) if n > 1 else np.nan
    # onset and end strains in one call; an open event's end is NaN
    open_end = np.isnan(end)
    strain = strain_at(np.concatenate((onset, np.where(open_end, 0.0, end))))
    onset_strain, end_strain = strain[:n], strain[n:]
    end_strain[open_end] = np.nan
    drop = peak - low
    return {
        "event": np.arange(1, n + 1),
        "onset_time_s": onset,
        "onset_strain": onset_strain,
        "end_time_s": end,
        "end_strain": end_strain,
        "duration_s": end - onset,
        "peak_stress_MPa": peak,
        "min_stress_MPa": low,
        "stress_drop_MPa": drop,
        "stress_drop_over_p": drop / E[:, 5],
        "plastic_strain_released": E[:, 9] - E[:, 7],
        "chi_onset": E[:, 6],
        "chi_jump": E[:, 8] - E[:, 6],
        "peak_plastic_strain_rate": E[:, 4],
        "recurrence_s": recurrence,
        "cycle_phase": recurrence / median,
    }


def event_table(log: np.ndarray, strain_at, pressure_at, min_duration: float = 0.0) -> pd.DataFrame:
    """One row per slip event (see :func:`event_columns`)."""
    return pd.DataFrame(event_columns(log, strain_at, pressure_at, min_duration), columns=EVENT_COLUMNS)


def stress_extrema(log: np.ndarray, pressure_at) -> dict:
    """The located stress maxima and minima (d mu/dt = 0) in time order:
    numpy columns time_s, stress_MPa, is_max."""
    kind = log[:, L_KIND]
    rows = log[(kind == ROW_EXT_UP) | (kind == ROW_EXT_DOWN)]
    t = rows[:, L_T]
    return {"time_s": t, "stress_MPa": rows[:, L_Y0] * pressure_at(t),
            "is_max": rows[:, L_KIND] == ROW_EXT_UP}
