"""``solver.method: auto`` (triggering/solvers/auto.py), which stays
explicit where the problem is smooth and hands over to Rodas4 where it is
stiff.  Its agreement with scipy Radau is checked with Rodas4's, in
test_solver.py (the Fig. 3 scenes, convergence) and test_rate_state.py
(the stick-slip cycle)."""
from __future__ import annotations

import numpy as np

import triggering
from triggering.experiment.load import load, read_yaml
from triggering.experiment.schedule import build_schedule
from triggering.solvers.base import AUTO_EXPLICIT, AUTO_STIFF, K_METHOD
from triggering.solvers.integration import Integration
from triggering.solvers.methods import METHODS

from conftest import PAPER
from test_rate_state import RSFMODEL_MU, SPECS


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
