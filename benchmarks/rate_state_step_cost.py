"""What a step of the rate-and-state stick-slip scene costs, piece by piece.

On the states the scene visits (experiments/rate-and-state/rsf-stick-slip.yaml
to t = 1000 s: its accepted steps at rtol 1e-6, in time order, about half in
stick and half in slip): the balance solve with radiation damping
(``slip_velocity``, warm from the previous point's V and cold), the
right-hand side with and without its Jacobian, and the observable, each
with eta = 5 MPa s/m and with eta = 0 (closed form: the floor); then the
kernel's time per step (``summary.solver.wall_time_s`` over accepted plus
rejected steps) of whole runs.  Best of 40 passes each: the machine is
shared, and the minimum is the cost without interference.

    python benchmarks/rate_state_step_cost.py
"""
from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

import _checkout  # noqa: F401  (this checkout's package)
import numpy as np
from numba import njit

import triggering
from triggering.experiment.load import load
from triggering.laws import law
from triggering.model import rate_state as rs
from triggering.model.forcing import forcing_row

RATE_STATE = law("rate-and-state")

SPEC = Path(__file__).resolve().parents[1] / "experiments" / "rate-and-state" / "rsf-stick-slip.yaml"
RATES, OBS, BALANCE = RATE_STATE.rates, RATE_STATE.obs, rs.slip_velocity


@njit
def _balance(Y, P, warm, reps):
    s = 0.0
    for _ in range(reps):
        g = math.nan
        for i in range(Y.shape[0]):
            V = BALANCE(Y[i, 0], Y[i, 1], P, g)[0]
            if warm:
                g = V
            s += V
    return s


@njit
def _rates(Y, P, F, ws, f, J, want_jac, reps):
    s = 0.0
    for _ in range(reps):
        for i in range(Y.shape[0]):
            RATES(0.0, Y[i], P, F, ws, f, J, want_jac)
            s += f[0]
    return s


@njit
def _obs(Y, P, F, reps):
    s = 0.0
    for _ in range(reps):
        for i in range(Y.shape[0]):
            s += OBS(0.0, Y[i], P, F)
    return s


def per_call_ns(loop, Y, *args, reps=20, passes=40) -> float:
    loop(Y, *args, 1)
    best = math.inf
    for _ in range(passes):
        w = time.perf_counter()
        loop(Y, *args, reps)
        best = min(best, time.perf_counter() - w)
    return best / (reps * Y.shape[0]) * 1e9


def scene():
    exp = load(SPEC)
    return dataclasses.replace(exp, loading=(dataclasses.replace(exp.loading[0], until_time=1000.0),),
                               outputs=("events", "summary"))


def visited_states(exp) -> np.ndarray:
    tr = triggering.run(dataclasses.replace(exp, outputs=("trajectory", "events", "summary")).with_solver(
        method="rodas", rtol=1e-6)).trajectory
    m = exp.material
    return np.ascontiguousarray(np.c_[tr.mu.to_numpy(), np.log(m.v0 * tr.theta_s.to_numpy() / m.dc),
                                      tr.slip_m.to_numpy(), tr.load_point_displacement_m.to_numpy()])


def main() -> None:
    exp = scene()
    Y = visited_states(exp)
    P = rs.pack(exp.material, exp.spring, exp.pressure)
    P0 = P.copy()
    P0[rs.R_ETA_OVER_SIGMA] = 0.0
    F = forcing_row(0.0, exp.loading[0].rate)
    f, J = np.empty(4), np.empty((4, 4))
    print(f"{Y.shape[0]} states")
    print(f"balance, eta = 5 MPa s/m: warm {per_call_ns(_balance, Y, P, True):.1f} ns, "
          f"cold {per_call_ns(_balance, Y, P, False):.1f} ns; eta = 0: {per_call_ns(_balance, Y, P0, False):.1f} ns")
    for name, PP in (("eta = 5 MPa s/m", P), ("eta = 0", P0)):
        print(f"right-hand side, {name}: {per_call_ns(_rates, Y, PP, F, rs.new_workspace(), f, J, False):.1f} ns, "
              f"with the Jacobian {per_call_ns(_rates, Y, PP, F, rs.new_workspace(), f, J, True):.1f} ns; "
              f"observable {per_call_ns(_obs, Y, PP, F):.1f} ns")
    cases = [("rodas", 1e-4), ("rodas", 1e-6), ("radau5", 1e-4), ("radau5", 1e-5)]
    runs = {c: exp.with_solver(method=c[0], rtol=c[1]) for c in cases}
    for e in runs.values():
        triggering.run(e)
    best = {c: (math.inf, math.inf) for c in cases}
    out = {}
    for _ in range(40):                       # round robin
        for c, e in runs.items():
            w = time.perf_counter()
            out[c] = triggering.run(e)
            wall = time.perf_counter() - w
            best[c] = (min(best[c][0], wall), min(best[c][1], out[c].summary["solver"]["wall_time_s"]))
    for c in cases:
        s = out[c].summary["solver"]
        n = s["steps_accepted"] + s["steps_rejected"]
        print(f"{c[0]} rtol {c[1]:.0e}: {s['steps_accepted']} + {s['steps_rejected']} steps, "
              f"{s['rhs_evaluations']} RHS, {s['event_root_evaluations']} root evaluations; kernel "
              f"{best[c][1] * 1e3:.3f} ms = {best[c][1] / n * 1e6:.2f} us/step; whole run {best[c][0] * 1e3:.3f} ms")


if __name__ == "__main__":
    main()
