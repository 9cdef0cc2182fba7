"""The compiled Radau IIA (order 5) integrator, ``solver: {method: radau5}``:
agreement with scipy's Radau, convergence order, the Fig. 3 and Fig. 6
scenes, the log contract shared with Rodas, failure reporting."""
from __future__ import annotations

import math

import numpy as np
import pytest

import triggering
from triggering.solvers.base import L_KIND, L_OBS, L_T, ROW_OFF, ROW_ON, ROW_SEGMENT_END

from conftest import SHARED, reference_run
from test_solver import _final, _spec, observed_order

pytestmark = pytest.mark.xdist_group(SHARED)     # the Radau5 kernel compiled in one worker


def _rel(a, b):
    return float(np.max(np.abs(np.asarray(a) / np.asarray(b) - 1)))


def test_agrees_with_scipy_radau_on_fig3(run_paper):
    """Fig. 3, 60 MPa frictional: the stick-slip regime with its 19 slips;
    at rtol 1e-8 the onset times, stress drops and final state within
    1e-7 relative of scipy's Radau at rtol 1e-11."""
    ref = reference_run("fig3-frictional-60MPa")
    got = run_paper("fig3-frictional-60MPa", "radau5", 1e-8, trajectory=False)
    assert got.ok and ref.ok
    assert got.summary["solver"]["method"] == "radau5"
    assert len(got.events) == len(ref.events) == 19
    assert _rel(got.events.onset_time_s.values, ref.events.onset_time_s.values) < 1e-7
    assert _rel(got.events.stress_drop_MPa.values, ref.events.stress_drop_MPa.values) < 1e-7
    assert np.allclose(_final(got.summary), _final(ref.summary), rtol=1e-7)


def test_error_is_proportional_to_the_tolerance(run_paper):
    """Onset-time error of Fig. 3 (60 MPa frictional, through the yield
    kink) within a small multiple of rtol, and falling with it."""
    ref = reference_run("fig3-frictional-60MPa")
    errs = []
    for rtol in (1e-5, 1e-7):
        got = run_paper("fig3-frictional-60MPa", "radau5", rtol, trajectory=False)
        assert len(got.events) == len(ref.events)
        errs.append(_rel(got.events.onset_time_s.values, ref.events.onset_time_s.values))
        assert errs[-1] < 10 * rtol, (rtol, errs[-1])
    assert errs[1] < errs[0] / 30, errs


def test_convergence_order_is_five():
    """Final-state error on the smooth vibrated scene of test_solver (five
    slips): Radau IIA is of order 5 at the step ends, error ~ steps^-5."""
    order, steps, errs = observed_order("radau5", (1e-5, 1e-6, 1e-7, 1e-8))
    assert np.all(np.diff(errs) < 0), errs
    assert 4.3 <= order <= 7.0, (order, steps, errs)
    assert errs[-1] < 10 * 1e-8


def _fig6(method, rtol, outputs=("events", "summary")):
    return dict(name="fig6-50MPa", pressure=50, loading=[dict(shear_rate=240, until_strain=10)],
                vibration=[dict(kind="window", rho=5e-4, chi_tilde=0.18, start_strain=6, end_strain=8)],
                solver=dict(method=method, rtol=rtol), outputs=list(outputs))


def test_vibrated_window_fig6():
    """Fig. 6, 50 MPa, 240/s, vibration for 6 < strain < 8: the breakpoints
    at the window's edges, and the slips, as Rodas5P computes them at a
    far tighter tolerance."""
    ref = triggering.run(_fig6("rodas5p", 1e-10))
    got = triggering.run(_fig6("radau5", 1e-8, ("trajectory", "events", "summary")))
    assert got.ok and ref.ok
    assert len(got.events) == len(ref.events) > 20
    assert _rel(got.events.onset_time_s.values, ref.events.onset_time_s.values) < 1e-6
    assert np.allclose(_final(got.summary), _final(ref.summary), rtol=1e-6)
    # the steps end exactly on the window's edges (t = strain / 240)
    t = got.trajectory.time_s.values
    for strain in (6.0, 8.0):
        assert np.any(t == strain / 240.0) or np.any(np.abs(t - strain / 240.0) < 1e-15)


def test_log_contract_same_as_rodas():
    """Same segment ends as Rodas; the crossing rows on their thresholds."""
    from triggering.experiment.load import from_dict
    from triggering.experiment.schedule import build_schedule
    from triggering.laws import law
    STZ = law("stz")
    from triggering.solvers.integration import solve
    d = _spec(vib=False, until=10.0)
    d["vibration"] = [dict(rho=5e-4, start_strain=6.0, end_strain=8.0)]
    sched = build_schedule(from_dict(d))
    y0 = np.array([1e-4, 0.18, 0.0])
    logs = [solve(STZ, m, y0, sched.table, rtol=1e-8, atol=1e-11, max_steps=10**6, store=False).log
            for m in ("rodas", "radau5")]
    ends = [lg[lg[:, L_KIND] == ROW_SEGMENT_END][:, L_T] for lg in logs]
    assert np.array_equal(ends[0], ends[1])
    lg = logs[1]
    thr = sched.table.thresholds[0]
    assert np.allclose(lg[lg[:, L_KIND] == ROW_ON][:, L_OBS], thr[0], rtol=1e-9)
    assert np.allclose(lg[lg[:, L_KIND] == ROW_OFF][:, L_OBS], thr[1], rtol=1e-9)
    n_on = [int(np.sum(x[:, L_KIND] == ROW_ON)) for x in logs]
    assert n_on[0] == n_on[1] > 0


def test_generic_integrate_table_matches_the_kernel():
    """The uncached generic function (no kernel) gives the kernel's result."""
    from triggering.experiment.load import from_dict
    from triggering.experiment.schedule import build_schedule
    from triggering.laws import law
    STZ = law("stz")
    from triggering.solvers.integration import solve
    sched = build_schedule(from_dict(_spec(vib=False, until=1.0)))
    y0 = np.array([1e-4, 0.18, 0.0])
    outs = [solve(STZ, "radau5", y0, sched.table, rtol=1e-6, atol=1e-9, max_steps=10**5, store=False,
                  compiled=c) for c in (True, False)]
    assert np.array_equal(outs[0].log, outs[1].log)
    assert outs[0].stats == outs[1].stats


def test_failure_is_reported_not_nan():
    r = triggering.run(_spec(vib=False, until=10.0, solver=dict(method="radau5", rtol=1e-6, max_steps=300)))
    assert not r.ok
    s = r.summary
    assert s["status"] == "max_steps"
    assert 0 < s["final_strain"] < 10
    assert all(math.isfinite(v) for v in s["final_state"].values())


@pytest.mark.parametrize("rtol", [1e-3, 1e-10])
def test_extreme_tolerances_succeed(rtol):
    r = triggering.run(_spec("radau5", rtol, vib=False, until=3.0))
    assert r.ok, r.summary["message"]
    assert len(r.events) >= 1


def test_first_iteration_not_trusted_at_the_yield_point():
    """Found by the stress box: frictionless, 9.7 MPa, 4e-4/s, rtol 1e-3.
    After elastic loading (linear: contraction ~ 0) radau5.f's test accepted
    the first Newton iteration at the yield point, a step that took mu from
    0.34 to -0.30.  (The run then creeps just above the yield kink, where
    radau5 took ~780,000 steps while every numerical dip below yield
    switched to the jammed branch and the sliding fallback followed; with
    such switches refused, ~3,400.)"""
    r = triggering.run({"pressure": 9.693554282531776, "friction": False,
                        "initial": {"mu": 0.4020822310919959, "chi": 0.5},
                        "loading": [{"shear_rate": 0.0003924189758484536, "until_strain": 0.4446584533271457}],
                        "solver": {"method": "radau5", "rtol": 1e-3, "max_steps": 20_000},
                        "outputs": ["trajectory", "summary"]})
    assert r.summary["status"] == "success", r.summary["message"]
    assert r.trajectory.mu.min() > 0.33, r.trajectory.mu.min()


def test_kernels_load_from_the_cache_in_a_new_process():
    """Both kernels compile once and load from numba's on-disk cache
    afterwards (a dispatcher in the kernel's closure made every process
    compile it anew, ~50 s)."""
    import subprocess
    import sys
    from pathlib import Path
    spec = {"pressure": 60, "loading": [{"shear_rate": 100, "until_strain": 0.1}], "outputs": ["summary"]}
    for m in ("rodas", "radau5"):     # compiled and cached here first
        assert triggering.run(dict(spec, solver={"method": m})).ok
    code = ("import triggering\nfrom triggering.solvers import bound, methods\n"
            "from triggering.laws import law\nSTZ = law('stz')\n"
            f"for m in ('rodas', 'radau5'): triggering.run(dict({spec!r}, solver={{'method': m}}))\n"
            "for m in ('rodas', 'radau5'):\n    k = bound.kernel(methods.METHODS[m])\n"
            "    print(sum(k.stats.cache_hits.values()), sum(k.stats.cache_misses.values()))")
    out = subprocess.run([sys.executable, "-c", code], cwd=Path(__file__).resolve().parents[1],
                         capture_output=True, text=True, timeout=300, check=True).stdout.split()
    assert out[-4:] == ["1", "0", "1", "0"], out    # hits, misses of each kernel
