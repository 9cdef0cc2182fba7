"""The regime test at an instant of standstill, and the Fig. 8 cells."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from triggering.analysis.phase import phase_cells
from triggering.analysis.regime import RegimeCriteria, classify

NO_EVENTS = {k: np.array([]) for k in ("onset_time_s", "end_time_s", "recurrence_s", "stress_drop_MPa")}


def _extrema(amplitudes):
    """Alternating maxima and minima about 50 MPa with these swings."""
    s = [50.0]
    for i, a in enumerate(amplitudes):
        s.append(s[-1] + (a if i % 2 else -a))
    t = np.arange(len(s)) * 1e-3
    return {"time_s": t, "stress_MPa": np.array(s), "is_max": np.arange(len(s)) % 2 == 0}


def test_a_stress_extremum_is_not_a_fixed_point():
    # At an extremum gdot_pl = gdot and d mu/dt = 0: the instantaneous
    # tests of settling hold, yet the oscillation (last swing 2 MPa) goes on.
    kw = dict(rate_ratio=1.0, stress_rate=0.0, in_event=False, forcing_constant=True,
              criteria=RegimeCriteria())
    assert classify(NO_EVENTS, _extrema([3.0, 2.9, 2.5, 2.0]), **kw) is None
    # once the swings have died out it is a decaying oscillation
    r = classify(NO_EVENTS, _extrema([3.0, 1.0, 0.1, 1e-4]), **kw)
    assert r.name == "decaying oscillation" and r.amplitude_MPa == 0.0
    # and without any swing, steady sliding, even with no slip event at all
    r = classify(NO_EVENTS, _extrema([]), **kw)
    assert r.name == "steady sliding" and "no slip event" in r.reason


def _table(cells: dict) -> pd.DataFrame:
    """A sweep table from {(rate, p): [(regime, amplitude) for rho 0, 5e-4, 2e-3]}."""
    rows = []
    for (rate, p), runs in cells.items():
        for rho, (regime, amp) in zip((0.0, 5e-4, 2e-3), runs):
            rows.append({"loading.0.shear_rate": rate, "pressure": p, "vibration.0.rho": rho,
                         "regime": regime, "cycle_amplitude_MPa": amp, "status": "success"})
    return pd.DataFrame(rows)


S, D, F = "stick-slip", "decaying oscillation", "steady sliding"


def test_phase_cells_are_the_captions_categories():
    t = _table({
        (10, 10): [(F, 0), (F, 0), (D, 0)],
        (100, 40): [(S, 5), (D, 0), (F, 0)],          # pink
        (100, 60): [(S, 5), (S, 9), (S, 12)],         # yellow
        (240, 45): [(S, 2), (D, 0), (S, 14)],         # green: only the stronger vibration keeps it
        (240, 47): [(S, 2), (S, 3), (F, 0)],          # magenta
        (300, 50): [(S, 5), (S, 4), (S, 12)],         # not amplified by both
        (600, 90): [(F, 0), ("irregular", 3), (F, 0)],  # only under vibration
    })
    c = phase_cells(t).set_index(["loading.0.shear_rate", "pressure"])["category"]
    assert c.to_dict() == {
        (10, 10): "none", (100, 40): "suppressed", (100, 60): "amplified", (240, 45): "only 0.002",
        (240, 47): "only 0.0005", (300, 50): "unchanged or weakened", (600, 90): "induced"}


def test_phase_cells_need_the_unvibrated_runs():
    t = _table({(10, 10): [(F, 0), (F, 0), (F, 0)]})
    with pytest.raises(ValueError, match="no unvibrated points"):
        phase_cells(t[t["vibration.0.rho"] > 0])


def test_a_cell_with_a_failed_point_says_so():
    t = _table({(100, 60): [(S, 5), (S, 9), (S, 12)], (100, 40): [(S, 5), (D, 0), (F, 0)]})
    t.loc[(t["vibration.0.rho"] == 5e-4) & (t["pressure"] == 60), ["status", "regime"]] = ["error", None]
    c = phase_cells(t).set_index("pressure")["category"]
    assert c[60] == "failed" and c[40] == "suppressed"
