"""Slip-event detection and regime classification."""
from __future__ import annotations

import numpy as np
import pytest

import triggering
from triggering.analysis.events import event_table
from triggering.laws import law
from triggering.solvers.base import (L_KIND, L_MAX_OBS, L_MAX_Y0, L_MIN_Y0, L_OBS, L_T, L_Y0,
                                     ROW_EXT_DOWN, ROW_EXT_UP, ROW_OFF, ROW_ON, ROW_SEGMENT_END,
                                     ROW_START, log_width)

STZ = law("stz")


def _log(rows):
    """rows: (kind, t, mu, chi, gpl, rate, max_mu, min_mu, max_rate) since the previous row."""
    log = np.zeros((len(rows), log_width(3)))
    cols = [L_KIND, L_T, L_Y0, L_Y0 + 1, L_Y0 + 2, L_OBS, L_MAX_Y0, L_MIN_Y0, L_MAX_OBS]
    for i, r in enumerate(rows):
        log[i, cols] = r
    return log


def test_detector_on_a_synthetic_series():
    """Two events on a known saw-tooth: stress (p = 10 MPa) rises to 0.5,
    slips at t = 1 to 0.2, rises to 0.6, slips at t = 3 to 0.25."""
    rows = [
        (ROW_START, 0.0, 0.0, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0),
        (ROW_EXT_UP, 0.9, 0.5, 0.18, 0.1, 1.0, 0.5, 0.0, 1.0),      # peak 0.5
        (ROW_ON, 1.0, 0.45, 0.18, 0.11, 10.0, 0.5, 0.45, 10.0),
        (ROW_OFF, 1.1, 0.25, 0.30, 0.41, 2.0, 0.45, 0.25, 500.0),   # peak rate 500 in between
        (ROW_EXT_DOWN, 1.2, 0.2, 0.29, 0.45, 1.0, 0.25, 0.2, 2.0),  # minimum 0.2
        (ROW_EXT_UP, 2.9, 0.6, 0.2, 0.6, 1.0, 0.6, 0.2, 1.0),
        (ROW_ON, 3.0, 0.58, 0.2, 0.61, 10.0, 0.6, 0.58, 10.0),
        (ROW_OFF, 3.05, 0.3, 0.33, 0.9, 2.0, 0.58, 0.3, 800.0),
        (ROW_SEGMENT_END, 4.0, 0.35, 0.25, 1.0, 0.5, 0.35, 0.25, 2.0),
    ]
    ev = event_table(_log(rows), STZ, lambda t: 100 * np.asarray(t), lambda t: 10.0 + 0 * np.asarray(t))
    assert list(ev.event) == [1, 2]
    assert np.allclose(ev.onset_time_s, [1.0, 3.0]) and np.allclose(ev.end_time_s, [1.1, 3.05])
    assert np.allclose(ev.onset_strain, [100, 300])
    assert np.allclose(ev.peak_stress_MPa, [5.0, 6.0])
    assert np.allclose(ev.min_stress_MPa, [2.0, 2.5])
    assert np.allclose(ev.stress_drop_MPa, [3.0, 3.5]) and np.allclose(ev.stress_drop_over_p, [0.3, 0.35])
    assert np.allclose(ev.peak_plastic_strain_rate, [500.0, 800.0])
    assert np.allclose(ev.plastic_strain_released, [0.30, 0.29])
    assert np.allclose(ev.chi_jump, [0.12, 0.13])
    assert np.isnan(ev.recurrence_s[0]) and ev.recurrence_s[1] == pytest.approx(2.0)
    # a minimum duration drops the shorter (second, 0.05 s) event
    short = event_table(_log(rows), STZ, lambda t: 100 * np.asarray(t), lambda t: 10.0 + 0 * np.asarray(t),
                        min_duration=0.08)
    assert list(short.onset_time_s) == [1.0]


def test_an_event_open_at_the_end_has_no_end():
    rows = [(ROW_START, 0, 0, 0.2, 0, 0, 0, 0, 0), (ROW_ON, 1.0, 0.5, 0.2, 0.1, 10, 0.5, 0, 10),
            (ROW_SEGMENT_END, 1.01, 0.4, 0.3, 0.2, 300, 0.5, 0.4, 300)]
    ev = event_table(_log(rows), STZ, lambda t: t, lambda t: 1.0 + 0 * np.asarray(t))
    assert len(ev) == 1 and np.isnan(ev.end_time_s[0]) and ev.min_stress_MPa[0] == 0.4


def test_the_compiled_means_and_spreads_are_numpys_and_pythons():
    """The regime statistics (analysis/scan.py) sum as np.add.reduce does
    (pairwise) and as Python's sum does (in order), to the bit: the
    summary's means and the regime's numbers do not depend on where they
    are computed."""
    import math

    from triggering.analysis.scan import _finite_mean, _spread, _sum
    rng = np.random.default_rng(3)
    for n in (1, 2, 7, 8, 9, 15, 16, 17, 127, 128, 129, 255, 256, 1000, 4099):
        x = rng.standard_normal(n) * 10.0 ** rng.uniform(-4, 4, n)
        assert _sum(x) == np.add.reduce(x)
        x[n // 2] = np.nan
        v = x[np.isfinite(x)]
        assert _finite_mean(x) == (np.add.reduce(v) / len(v) if len(v) else math.nan) or n == 1
        if len(v) >= 2:
            m = sum(v.tolist()) / len(v)
            assert _spread(x) == math.sqrt(sum((a - m) * (a - m) for a in v.tolist()) / len(v)) / abs(m)


def _regime(p, rate=100, vib=False, friction=True, until=30):
    d = {"pressure": p, "friction": friction, "loading": [{"shear_rate": rate, "until_strain": until}],
         "outputs": ["regime"]}
    if vib:
        d["vibration"] = [{"kind": "window", "rho": 5e-4, "chi_tilde": 0.18, "start_strain": 0,
                           "end_strain": until}]
    return triggering.run(d).summary


@pytest.mark.parametrize("case,expected", [
    ((60, 100), "stick-slip"),                       # Figs. 3-5
    ((40, 100), "stick-slip"),
    ((60, 100, False, False), "steady sliding"),     # frictionless, Fig. 3 dashed
    ((40, 100, False, False), "steady sliding"),
    ((45, 240), "stick-slip"),                       # Fig. 6: a (gentle) limit cycle unvibrated ...
    ((45, 240, True), "decaying oscillation"),       # ... and a spiral onto the fixed point vibrated
    ((50, 240, True), "stick-slip"),                 # Fig. 6: bigger cycle under vibration
])
def test_regimes_of_the_papers_scenes(case, expected):
    s = _regime(*case)
    assert s["regime"] == expected, s["regime_reason"]
    assert s["regime_certain"]
    assert s["final_strain"] < 30                    # stopped as soon as it was certain


def test_stopping_early_computes_less(run_paper):
    full = run_paper("fig3-frictional-60MPa", trajectory=False).summary
    early = _regime(60, until=10)
    assert early["regime"] == full["regime"] == "stick-slip"
    assert early["solver"]["steps_accepted"] < 0.5 * full["solver"]["steps_accepted"]


# --- statistics ---------------------------------------------------------

def test_run_statistics_and_bootstrap():
    import pandas as pd
    from triggering.analysis.statistics import catalog_statistics, run_statistics
    rng = np.random.default_rng(1)
    drops = np.r_[50.0, rng.normal(10.0, 1.0, 400)]          # first event: the loading yield
    rec = np.r_[np.nan, rng.normal(2.0, 0.1, 400)]
    ev = pd.DataFrame({"stress_drop_MPa": drops, "recurrence_s": rec})
    st = run_statistics(ev, n_boot=500)
    assert st["n_events"] == 401 and st["n_used"] == 400     # recurrences: 399 (event 2's dropped)
    assert st["stress_drop_mean"] == pytest.approx(drops[1:].mean())
    assert st["stress_drop_mean_lo"] < 10.0 < st["stress_drop_mean_hi"]      # true mean inside
    assert st["recurrence_cv"] == pytest.approx(0.05, rel=0.15)
    assert st["recurrence_cv_lo"] < st["recurrence_cv"] < st["recurrence_cv_hi"]
    # the interval narrows like 1/sqrt(n)
    st_small = run_statistics(ev.iloc[:101], n_boot=500)
    w = lambda s: s["stress_drop_mean_hi"] - s["stress_drop_mean_lo"]   # noqa: E731
    assert 1.4 < w(st_small) / w(st) < 2.8
    cat = catalog_statistics({"a": ev.iloc[:201], "b": ev.iloc[200:]}, n_boot=200)
    assert list(cat.run) == ["a", "b", "<all>"]
    assert cat.n_used.iloc[-1] == 200 + 200      # each run without its first event


# --- clock advance ------------------------------------------------------

@pytest.fixture(scope="module")
def clock_runs():
    from triggering.experiment.load import load
    from triggering.paired import clock_advance
    from conftest import ROOT
    exp = load(ROOT / "experiments" / "triggering" / "clock-advance-50MPa.yaml")
    return clock_advance(exp), clock_advance(exp, branch=False)


def test_clock_advance_signs(clock_runs):
    """A pulse late in the cycle brings the slip forward (positive clock
    advance) while it lasts; at 50 MPa an early pulse delays it
    (negative): vibration lengthens the cycle there (Fig. 6).  At phase
    0.9 the baseline slips within the 0.1 ms pulse anyway, and the 22 us
    lead is within the 25 us step that ends at the baseline's onset: not
    counted as triggered (issue 19)."""
    table = clock_runs[0].table
    first = table[table.event_after == 1].set_index(["rho", "phase"])
    late = first.loc[(2e-3, 0.9)]
    assert late.clock_advance_s > 0 and late.lag_s < 1e-4 and late.baseline_in_window
    assert late.triggered == (late.clock_advance_s > late.time_resolution_s)
    assert late.perturbed_onset_s == pytest.approx(late.pulse_start_s + late.lag_s)
    assert late.clock_advance_s == pytest.approx(late.baseline_onset_s - late.perturbed_onset_s)
    early = first.loc[(2e-3, 0.2)]
    assert early.clock_advance_s < 0 and not early.triggered
    # a stronger pulse moves the slip more
    assert abs(first.loc[(2e-3, 0.5)].clock_advance_s) > abs(first.loc[(5e-4, 0.5)].clock_advance_s)
    assert (table.status == "success").all()


def test_branching_matches_full_runs_and_costs_less(clock_runs):
    branched, full = clock_runs
    diff = np.abs(branched.table.clock_advance_s - full.table.clock_advance_s)
    assert diff.max() < 1e-4 * branched.summary["mean_recurrence_s"]
    assert (branched.table.triggered == full.table.triggered).all()
    assert full.summary["steps_accepted"] > 4 * branched.summary["steps_accepted"]


def test_fig7_vibration_advances_the_first_slip_at_lower_stress():
    """Fig. 7: at 240/s, vibration clock-advances the first slip after
    initial loading, which happens at a lower shear stress."""
    first = {}
    for vib in (False, True):
        d = {"pressure": 50, "loading": [{"shear_rate": 240, "until_strain": 2}],
             "outputs": ["events", "summary"]}
        if vib:
            d["vibration"] = [{"kind": "window", "rho": 5e-4, "chi_tilde": 0.18, "start_strain": 0,
                               "end_strain": 2}]
        first[vib] = triggering.run(d).events.iloc[0]
    assert first[True].onset_time_s < 0.9 * first[False].onset_time_s
    assert first[True].peak_stress_MPa < 0.9 * first[False].peak_stress_MPa


def test_clock_advance_spec_errors():
    from triggering.experiment.load import SpecError, from_dict
    base = {"pressure": 50, "loading": [{"shear_rate": 240, "until_strain": 6}]}
    with pytest.raises(SpecError, match="clock_advance.pulse.duration: required key is missing"):
        from_dict({**base, "clock_advance": {"pulse": {"kind": "hann", "rho": 1e-3}, "phase": 0.5}})
    with pytest.raises(SpecError, match="clock_advance.phase: expected a number >= 0 and <= 1"):
        from_dict({**base, "clock_advance": {"pulse": {"rho": 1e-3, "duration": 1e-4}, "phase": [0.5, 1.5]}})
    from triggering.paired import clock_advance
    exp = from_dict({**base, "clock_advance": {"pulse": {"rho": 1e-3, "duration": 1e-4}, "phase": 0.5,
                                               "cycle": 400}})
    with pytest.raises(ValueError, match="cycle 400"):
        clock_advance(exp)


def test_stats_command_writes_a_catalog(tmp_path, capsys):
    from triggering.cli import main
    from conftest import ROOT
    for name in ("fig3-frictional-40MPa", "fig3-frictional-60MPa"):
        assert main(["run", str(ROOT / "experiments" / "paper" / f"{name}.yaml"), "-o",
                     str(tmp_path / name), "-q"]) == 0
    out = tmp_path / "cat"
    assert main(["stats", str(tmp_path / "fig3-frictional-40MPa"), str(tmp_path / "fig3-frictional-60MPa"),
                 "-o", str(out), "--n-boot", "200"]) == 0
    import pandas as pd
    table = pd.read_parquet(out.with_suffix(".parquet"))
    assert list(table.run) == ["fig3-frictional-40MPa", "fig3-frictional-60MPa", "<all>"]
    csv = pd.read_csv(out.with_suffix(".csv"))
    assert list(csv.run) == list(table.run)
    assert np.allclose(csv.stress_drop_mean, table.stress_drop_mean, rtol=1e-12)
    assert table.n_events.iloc[-1] == table.n_events.iloc[:2].sum()
    assert main(["stats", str(tmp_path)]) == 2
