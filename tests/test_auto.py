"""``solver.method: auto`` (triggering/solvers/auto.py), which stays
explicit where the problem is smooth and hands over to Rodas4 where it is
stiff.  Its agreement with scipy Radau is checked with Rodas4's, in
test_solver.py (the Fig. 3 scenes, convergence) and test_rate_state.py
(the stick-slip cycle)."""
from __future__ import annotations

import dataclasses

import numpy as np

import triggering
from triggering import runner
from triggering.experiment.load import load, read_yaml
from triggering.experiment.schedule import build_schedule
from triggering.solvers.base import AUTO_EXPLICIT, AUTO_STIFF, K_METHOD
from triggering.solvers.integration import Integration
from triggering.solvers.methods import METHODS

from conftest import PAPER
from test_rate_state import RSFMODEL_MU, SPECS, Reference


def test_the_velocity_step_stays_explicit():
    """rsfmodel's velocity step, smooth and barely stiff: every step is
    DOP853's, the very steps of ``dop853`` named (to the bit), within 1e-8
    of rsfmodel's truth table."""
    d = read_yaml((SPECS / "rsf-velocity-step.yaml").read_text())[0]
    d["solver"]["method"] = "auto"
    r = triggering.run(d)
    s = r.summary["solver"]
    assert s["method"] == "auto" and s["method_switches"] == 0
    assert s["steps_by_method"] == {"dop853": s["steps_accepted"], "rodas": 0}
    d["solver"]["method"] = "dop853"
    named = triggering.run(d)
    assert np.array_equal(r.trajectory.to_numpy(), named.trajectory.to_numpy())
    assert np.abs(r.trajectory.mu.to_numpy() - RSFMODEL_MU).max() < 1e-8


def test_trajectory_samples_on_the_dense_output(monkeypatch):
    """``trajectory: {every: 1}`` under DOP853 is read on its order-7
    continuous extension, no sample a breakpoint: at rtol 1e-8, mu at
    t = 0..40 s within 2e-9 of scipy Radau (rtol 1e-12; measured 6.9e-10)
    and of the same run with each sample a breakpoint (as Rodas samples;
    measured 7.1e-10), in fewer steps (44 against 66)."""
    d = read_yaml((SPECS / "rsf-velocity-step.yaml").read_text())[0]
    d["solver"] = {"method": "dop853", "rtol": 1e-8}
    r = triggering.run(d)
    tr = r.trajectory
    t = np.arange(41.0)
    assert np.array_equal(tr.time_s.to_numpy(), t)
    sols = Reference(r.experiment).solve([0.6, 10.0, 0.0], [10.0, 40.0], [1e-6, 1e-5], dense=True)
    mu_ref = np.where(t <= 10, sols[0].sol(np.minimum(t, 10))[0], sols[1].sol(np.maximum(t, 10))[0])
    assert np.abs(tr.mu.to_numpy() - mu_ref).max() < 2e-9
    # the same method with the samples as breakpoints
    monkeypatch.setattr(runner, "method", lambda name: dataclasses.replace(METHODS[name], dense_samples=False))
    bp = triggering.run(d)
    assert np.array_equal(bp.trajectory.time_s.to_numpy(), t)
    assert np.abs(bp.trajectory.mu.to_numpy() - tr.mu.to_numpy()).max() < 2e-9
    assert np.allclose(bp.trajectory.theta_s.to_numpy(), tr.theta_s.to_numpy(), rtol=1e-7, atol=0)
    assert r.summary["solver"]["steps_accepted"] < bp.summary["solver"]["steps_accepted"]


def test_dense_samples_leave_the_steps_and_events_alone():
    """The rate-and-state stick-slip (10 slip events to t = 3000 s) with a
    trajectory sampled every 5 s takes the very steps of the run without a
    trajectory, so its events are the same to the bit (auto and DOP853)."""
    d = read_yaml((SPECS / "rsf-stick-slip.yaml").read_text())[0]
    for m in ("auto", "dop853"):
        plain = dict(d, solver={"method": m, "rtol": 1e-6}, outputs=["events", "summary"])
        sampled = dict(plain, outputs=["events", "summary", "trajectory"], trajectory={"every": 5})
        a, b = triggering.run(plain), triggering.run(sampled)
        assert len(b.trajectory) == 601 and np.array_equal(b.trajectory.time_s.to_numpy(), 5.0 * np.arange(601))
        assert a.summary["solver"]["steps_accepted"] == b.summary["solver"]["steps_accepted"]
        assert len(a.events) == 10
        for c in a.events.columns:
            assert np.array_equal(a.events[c].to_numpy(), b.events[c].to_numpy(), equal_nan=True), c


def test_a_run_paused_across_switches_equals_one_run():
    """Fig. 3 (stiff in stick, fast in slip) cut into 200 intervals and
    run one interval per call: the method is carried between calls (each
    of the two runs when some call ends), and the log, the trajectory, the
    counters and the state equal those of one call to the bit."""
    exp = load(PAPER / "fig3-frictional-60MPa.yaml")
    tl = exp.timeline
    sched = build_schedule(exp, extra_times=np.linspace(tl.t[0], tl.t_end, 201)[1:-1], timeline=tl)
    m = METHODS["auto"]
    o = exp.solver

    def start():
        return Integration(exp.law, m, sched.initial_state(exp), sched.table, rtol=o.rtol,
                           atol=o.atol_value, max_steps=o.max_steps)

    whole = start()
    whole.advance()
    paused = start()
    at_pause = set()
    for row in range(1, len(sched.table) + 1):
        paused.advance(row)
        at_pause.add(paused.carry[K_METHOD])
    assert at_pause == {AUTO_EXPLICIT, AUTO_STIFF}
    a, b = whole.output(), paused.output()
    assert a.ok and b.ok
    assert a.stats == b.stats and a.stats["method_switches"] >= 2, a.stats
    assert min(a.stats["steps_by_method"].values()) > 0, a.stats
    assert np.array_equal(a.log, b.log) and np.array_equal(a.trajectory, b.trajectory)
    assert np.array_equal(a.y_reached, b.y_reached)
    # trajectory samples on the dense output of both methods (Rodas4's
    # stretches on its own continuous extension), paused or not
    samples = np.linspace(tl.t[0], tl.t_end, 1001)
    runs = []
    for rows in ([len(sched.table)], range(1, len(sched.table) + 1)):
        run = Integration(exp.law, m, sched.initial_state(exp), sched.table, rtol=o.rtol,
                          atol=o.atol_value, max_steps=o.max_steps, store=False, samples=samples)
        for row in rows:
            run.advance(row)
        runs.append(run.output())
    assert np.array_equal(runs[0].trajectory, runs[1].trajectory) and len(runs[0].trajectory) == 1001
    assert np.array_equal(runs[0].trajectory[:, 0], samples) and np.array_equal(runs[0].log, a.log)


def test_auto_sees_every_slip_event_of_a_vibrated_scene():
    """The Fig. 6 scene (50 MPa, 240/s, vibration for 6 < strain < 8):
    scipy Radau at rtol 1e-12 finds 67 events, and so does Rodas4 at 1e-6
    (benchmarks/results/work_precision.md); auto and DOP853 at 1e-6 found
    53 and 49 while they looked only at their steps' ends, 67 since they
    look at their stages too (dop853._excursion)."""
    d = dict(name="fig6", pressure=50, loading=[dict(shear_rate=240, until_strain=10)],
             vibration=[dict(rho=5e-4, chi_tilde=0.18, start_strain=6, end_strain=8)],
             outputs=["events", "summary"])
    counts = {m: triggering.run(dict(d, solver=dict(method=m, rtol=1e-6))).summary["n_events"]
              for m in ("rodas", "auto", "dop853")}
    assert counts["rodas"] == 67
    assert counts["auto"] == counts["dop853"] == counts["rodas"], counts
