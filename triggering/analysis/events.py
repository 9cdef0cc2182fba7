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
* stress drop = peak - minimum; recurrence = onset minus previous onset.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from ..solvers.rodas import (L_KIND, L_MAX_OBS, L_MAX_Y0, L_MIN_Y0, L_OBS, L_T, L_Y0, ROW_OFF,
                             ROW_ON)

EVENT_COLUMNS = ["event", "onset_time_s", "onset_strain", "end_time_s", "end_strain",
                 "peak_stress_MPa", "min_stress_MPa", "stress_drop_MPa",
                 "peak_plastic_strain_rate", "recurrence_s"]


def event_table(log: np.ndarray, strain_at, pressure_at) -> pd.DataFrame:
    """One row per slip event; ``strain_at(t)`` maps time to total strain
    and ``pressure_at(t)`` to pressure (MPa) for the stresses s = mu p."""
    log = log.copy()
    p = pressure_at(log[:, L_T])
    for col in (L_Y0, L_MAX_Y0, L_MIN_Y0):
        log[:, col] *= p            # mu -> shear stress: extremes compare stresses
    events: list[dict] = []
    peak_run = -np.inf
    min_run = np.inf
    cur: dict | None = None
    for row in log:
        kind, t, mu, g = int(row[L_KIND]), row[L_T], row[L_Y0], row[L_OBS]
        peak_run = max(peak_run, row[L_MAX_Y0])
        min_run = min(min_run, row[L_MIN_Y0])
        if cur is not None:
            cur["peak_rate"] = max(cur["peak_rate"], row[L_MAX_OBS])
        if kind == ROW_ON:
            if events:
                events[-1]["min_mu"] = min_run
            cur = {"onset": t, "end": np.nan, "peak_mu": peak_run, "min_mu": np.nan, "peak_rate": g}
            events.append(cur)
            min_run = mu
        elif kind == ROW_OFF and cur is not None:
            cur["end"] = t
            cur = None
            peak_run = mu
    if events:
        events[-1]["min_mu"] = min_run
    onset = np.array([e["onset"] for e in events], dtype=float)
    end = np.array([e["end"] for e in events], dtype=float)
    peak = np.array([e["peak_mu"] for e in events], dtype=float)
    low = np.array([e["min_mu"] for e in events], dtype=float)
    return pd.DataFrame({
        "event": np.arange(1, len(events) + 1),
        "onset_time_s": onset,
        "onset_strain": strain_at(onset),
        "end_time_s": end,
        "end_strain": np.where(np.isfinite(end), strain_at(np.nan_to_num(end)), np.nan),
        "peak_stress_MPa": peak,
        "min_stress_MPa": low,
        "stress_drop_MPa": peak - low,
        "peak_plastic_strain_rate": np.array([e["peak_rate"] for e in events], dtype=float),
        "recurrence_s": np.r_[np.nan, np.diff(onset)] if len(onset) else onset,
    }, columns=EVENT_COLUMNS)
