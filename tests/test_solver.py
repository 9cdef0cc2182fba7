"""The Rodas4 integrator (and ``auto``, DOP853 switching to it): convergence
order, agreement with the independent scipy Radau backend, breakpoints,
invariants and failure reporting."""
from __future__ import annotations

import functools
import math

import numpy as np
import pytest

import triggering
from triggering.solvers.base import L_KIND, L_T, ROW_SEGMENT_END

from conftest import FIG3_SCENES, SHARED, reference_run


def _spec(method="rodas", rtol=1e-6, vib=True, until=3.0, **extra):
    d = dict(name="t", pressure=60, loading=[dict(shear_rate=100, until_strain=until)],
             solver=dict(method=method, rtol=rtol), outputs=["events", "summary"])
    if vib:
        d["vibration"] = [dict(rho=5e-4, chi_tilde=0.18, start_strain=0, end_strain=until)]
    d.update(extra)
    return d


def _final(summary):
    s = summary["final_state"]
    return np.array([s["mu"], s["chi"], s["plastic_strain"]])


@functools.lru_cache(maxsize=None)
def _smooth_reference():
    # shared with test_radau5's order test: its users are one xdist group
    return _final(triggering.run(_spec("scipy-radau", 1e-12)).summary)


def observed_order(method, rtols):
    """(order, steps, errors): the final-state error against Radau at rtol
    1e-12 on a smooth scene (vibrated: rho > 0 keeps eq:m_eq smooth) with
    five slip events, at each rtol; order = -slope of log error against
    log steps."""
    ref = _smooth_reference()
    steps, errs = [], []
    for rtol in rtols:
        s = triggering.run(_spec(method, rtol)).summary
        assert s["n_events"] == 5
        steps.append(s["solver"]["steps_accepted"])
        errs.append(np.max(np.abs(_final(s) - ref) / np.abs(ref)))
    return -np.polyfit(np.log(steps), np.log(errs), 1)[0], steps, errs


@pytest.mark.xdist_group(SHARED)
def test_convergence_order_is_four():
    """Rodas4 is fourth order: error ~ steps^-4."""
    order, steps, errs = observed_order("rodas", (1e-5, 1e-6, 1e-7, 1e-8, 1e-9))
    assert np.all(np.diff(errs) < 0), errs
    assert 3.6 <= order <= 5.5, (order, steps, errs)
    # and the tolerance is honoured: error within a small multiple of rtol
    assert errs[-1] < 20 * 1e-9


@pytest.mark.xdist_group(SHARED)
def test_auto_converges_as_rtol_shrinks():
    """``auto`` (DOP853 and Rodas4 by turns, a mixed order): the final-state
    error against Radau falls with rtol and stays within a small multiple
    of it."""
    _, steps, errs = observed_order("auto", (1e-5, 1e-7, 1e-9))
    assert np.all(np.diff(errs) < 0) and np.all(np.diff(steps) > 0), (steps, errs)
    assert all(e < 20 * r for e, r in zip(errs, (1e-5, 1e-7, 1e-9))), errs


@pytest.mark.parametrize("scene", [pytest.param(s, marks=pytest.mark.xdist_group(SHARED))
                                   if s == "fig3-frictional-60MPa" else s for s in FIG3_SCENES])
def test_agrees_with_scipy_radau_on_fig3(scene, run_paper):
    """Slip onset times at rtol 1e-9 within 1e-6 relative of Radau at 1e-11,
    with Rodas4 and with ``auto`` (at this rtol DOP853's steps are short
    enough for its stability on most of the run: it switches at looser
    ones, test_auto.py)."""
    ref = reference_run(scene)              # 60 MPa frictional: test_radau5's too
    for method in ("rodas", "auto"):
        got = run_paper(scene, method, 1e-9, trajectory=False)
        assert got.ok and ref.ok
        assert len(got.events) == len(ref.events) >= 1
        rel = np.abs(got.events.onset_time_s.values / ref.events.onset_time_s.values - 1)
        assert rel.max() < 1e-6, (method, rel.max())
        drop = np.abs(got.events.stress_drop_MPa.values / ref.events.stress_drop_MPa.values - 1)
        assert drop.max() < 1e-6, (method, drop.max())
        assert np.allclose(_final(got.summary), _final(ref.summary), rtol=1e-6)
        s = got.summary["solver"]
        assert sum(s["steps_by_method"].values()) == s["steps_accepted"], s


def test_plastic_strain_is_integrated_as_state(run_paper):
    """eq:sdot integrates exactly: mu - mu(0) = (G/p)(strain - gamma_pl),
    so the state gamma_pl must satisfy it to the tolerance everywhere."""
    r = run_paper("fig3-frictional-60MPa")
    tr = r.trajectory
    G_over_p = r.experiment.material.shear_modulus / r.experiment.pressure
    implied = tr.strain - (tr.mu - r.experiment.initial.mu) / G_over_p
    assert np.max(np.abs(implied - tr.plastic_strain)) < 1e-5
    assert np.all(np.diff(tr.plastic_strain) >= -1e-12)


def test_breakpoints_are_hit_exactly():
    d = _spec(vib=False, until=10.0)
    d["vibration"] = [dict(rho=5e-4, chi_tilde=0.18, start_strain=6.0, end_strain=8.0)]
    d["outputs"] = ["trajectory", "events", "summary"]
    r = triggering.run(d)
    assert r.ok
    tr = r.trajectory
    for strain in (6.0, 8.0):
        t_b = strain / 100.0
        assert np.any(tr.time_s.values == t_b), strain
        after = tr[tr.time_s > t_b].iloc[0]
        before = tr[tr.time_s < t_b].iloc[-1]
        assert (after.rho > 0) == (strain == 6.0) and (before.rho > 0) == (strain == 8.0)


def test_radau_and_rodas_logs_have_same_segments():
    d = _spec(vib=False, until=10.0)
    d["vibration"] = [dict(rho=5e-4, start_strain=6.0, end_strain=8.0)]
    from triggering.experiment.load import from_dict
    from triggering.experiment.schedule import build_schedule
    from triggering.laws import law
    STZ = law("stz")
    from triggering.solvers.integration import solve
    sched = build_schedule(from_dict(d))
    y0 = np.array([1e-4, 0.18, 0.0])
    logs = [solve(STZ, m, y0, sched.table, rtol=1e-8, atol=1e-11, max_steps=10**6, store=False).log
            for m in ("rodas", "scipy-radau")]
    ends = [lg[lg[:, L_KIND] == ROW_SEGMENT_END][:, L_T] for lg in logs]
    assert np.array_equal(ends[0], ends[1])
    assert np.allclose(ends[0], [0.06, 0.08, 0.10], rtol=0, atol=1e-15)


def test_failure_is_reported_not_nan():
    r = triggering.run(_spec(vib=False, until=10.0, solver=dict(method="rodas", rtol=1e-6, max_steps=300)))
    assert not r.ok
    s = r.summary
    assert s["status"] == "max_steps"
    assert "max_steps" in s["message"] and "strain" in s["message"] and "chi" in s["message"]
    assert 0 < s["final_strain"] < 10
    assert all(math.isfinite(v) for v in s["final_state"].values())
    from triggering.analysis.events import may_be_empty
    assert not r.events.drop(columns=list(may_be_empty(r.experiment.law))).isna().any().any()


def test_trajectory_only_when_asked():
    r = triggering.run(_spec(vib=False, until=2.0))
    assert r.trajectory is None and len(r.events) >= 1


def test_events_are_located_on_the_threshold(run_paper):
    r = run_paper("fig3-frictional-60MPa")
    from triggering.solvers.base import L_OBS, ROW_OFF, ROW_ON
    # the onset rows of the trajectory sit on 10x the imposed rate
    tr = r.trajectory
    at_onsets = tr.set_index("time_s").loc[r.events.onset_time_s.values, "plastic_strain_rate"]
    assert np.allclose(at_onsets.values, 1000.0, rtol=1e-9)
    ended = r.events.dropna(subset=["end_time_s"])
    at_ends = tr.set_index("time_s").loc[ended.end_time_s.values, "plastic_strain_rate"]
    assert np.allclose(at_ends.values, 200.0, rtol=1e-9)
