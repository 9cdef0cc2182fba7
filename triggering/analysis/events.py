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


def event_columns(log: np.ndarray, strain_at, pressure_at, min_duration: float = 0.0) -> dict:
    """The event catalog as a dict of numpy columns (:data:`EVENT_COLUMNS`);
    ``strain_at(t)`` maps time to total strain and ``pressure_at(t)`` to
    pressure (MPa) for the stresses s = mu p."""
    log = log.copy()
    p = pressure_at(log[:, L_T])
    for col in (L_Y0, L_MAX_Y0, L_MIN_Y0):
        log[:, col] *= p            # mu -> shear stress: extremes compare stresses
    events: list[list] = []         # onset, end, peak, min, peak rate, p, chi0, gpl0, chi1, gpl1
    peak_run = -np.inf
    min_run = np.inf
    cur = None
    for r, row in enumerate(log.tolist()):
        kind = int(row[L_KIND])
        peak_run = max(peak_run, row[L_MAX_Y0])
        min_run = min(min_run, row[L_MIN_Y0])
        if cur is not None:
            cur[4] = max(cur[4], row[L_MAX_OBS])
        if kind == ROW_ON:
            if events:
                events[-1][3] = min_run
            cur = [row[L_T], np.nan, peak_run, np.nan, row[L_OBS], p[r], row[L_Y0 + 1],
                   row[L_Y0 + 2], np.nan, np.nan]
            events.append(cur)
            min_run = row[L_Y0]
        elif kind == ROW_OFF and cur is not None:
            cur[1], cur[8], cur[9] = row[L_T], row[L_Y0 + 1], row[L_Y0 + 2]
            cur = None
            peak_run = row[L_Y0]
    if events:
        events[-1][3] = min_run
    E = np.array(events, dtype=float).reshape(-1, 10)
    E = E[~(E[:, 1] - E[:, 0] < min_duration)]
    onset, end, peak, low = E[:, 0], E[:, 1], E[:, 2], E[:, 3]
    recurrence = np.r_[np.nan, np.diff(onset)] if len(onset) else onset
    median = np.nanmedian(recurrence) if len(onset) > 1 else np.nan
    return {
        "event": np.arange(1, len(E) + 1),
        "onset_time_s": onset,
        "onset_strain": strain_at(onset),
        "end_time_s": end,
        "end_strain": np.where(np.isfinite(end), strain_at(np.nan_to_num(end)), np.nan),
        "duration_s": end - onset,
        "peak_stress_MPa": peak,
        "min_stress_MPa": low,
        "stress_drop_MPa": peak - low,
        "stress_drop_over_p": (peak - low) / E[:, 5],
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
    rows = log[np.isin(log[:, L_KIND], (ROW_EXT_UP, ROW_EXT_DOWN))]
    t = rows[:, L_T]
    return {"time_s": t, "stress_MPa": rows[:, L_Y0] * pressure_at(t),
            "is_max": rows[:, L_KIND] == ROW_EXT_UP}
