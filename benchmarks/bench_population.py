"""A population of nucleating rate-and-state faults: the batched kernel
against scipy LSODA run fault by fault, side by side in one process.

What is measured
----------------
The scene: faults of the aging law on a spring-slider (a = 0.005, b = 0.01,
Dc = 10 um, sigma = 10 MPa, K = 1e-3 MPa/um, eta = 5 MPa s/m, loaded at
1 um/s: t_a = a sigma/(K V_lp) = 50 s), started in the nucleation regime
(``kind: dieterich``, omega = 1000) with times to instability regular on
[0, 6 t_a], a shear stress step of 2 a sigma at 1 s, run to 7 t_a, each
fault stopped after its first event (``events_per_slider: 1``), Rodas4 at
rtol 1e-6.

1. ``triggering.run`` of 10,000 faults on one thread and on two (the
   kernel's shards in two threads), best of ``--repeat``; the kernel loaded
   from numba's cache, its compilation (first call of a new process)
   timed apart in a fresh process when ``--compile`` is given.
2. The baseline: the same equations (mu, psi = ln(V0 theta/Dc); V from the
   balance through scipy's Lambert W) integrated per fault by
   ``solve_ivp(method="LSODA")`` at the same rtol and the same atol, from
   the start to the step, then to the first onset (a terminal event: less
   work than the kernel, which goes on to the event's end). On a seeded
   subsample of ``--sample`` faults only (LSODA is too slow for all), its
   mean time per fault extrapolated to the population, and said so.
   The onsets of the subsample are compared with the kernel's.
3. 1e5 faults on two threads (the 2-core machine), once.

Usage::

    python benchmarks/bench_population.py               # ~ 1 min warm
    python benchmarks/bench_population.py --sample 20 --repeat 1

The table is printed and written to ``benchmarks/results/bench_population.md``.
"""
from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.special import lambertw

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

A, B, DC, V0, MU0 = 0.005, 0.01, 1e-5, 1e-6, 0.6
SIGMA, K, ETA, VLP = 10.0, 1e3, 5.0, 1e-6
T_A = A * SIGMA / (K * VLP)
STEP_T, X, ON, RTOL = 1.0, 2.0, 100.0, 1e-6


def spec(size: int) -> dict:
    return dict(
        name="bench-population", model="rate-and-state",
        material=dict(a=A, b=B, dc=DC, v0=V0, mu0=MU0), pressure=SIGMA,
        spring=dict(stiffness=K, radiation_damping=ETA),
        loading=[dict(velocity=VLP, until_time=7 * T_A)],
        stress=[dict(kind="step", component="shear", amplitude=X * A * SIGMA, start_time=STEP_T)],
        events=dict(on=ON, off=2), solver=dict(method="rodas", rtol=RTOL),
        population=dict(size=size, seed=1, events_per_slider=1,
                        initial=dict(kind="dieterich", time_to_failure={"uniform": [0, 6 * T_A]})))


def lsoda_onset(mu0: float, psi0: float, atol) -> float:
    """The first onset of one fault by scipy LSODA (NaN: none by the end)."""
    e = ETA / SIGMA

    def velocity(mu, psi):
        s = (mu - MU0 - B * psi) / A
        return A / e * lambertw(e * V0 / A * math.exp(s)).real

    def rhs(t, y):
        v = velocity(y[0], y[1])
        return [K / SIGMA * (VLP - v), V0 / DC * math.exp(-y[1]) - v / DC]

    def onset(t, y):
        return velocity(y[0], y[1]) - ON * VLP
    onset.terminal, onset.direction = True, 1
    kw = dict(method="LSODA", rtol=RTOL, atol=atol, events=onset)
    a = solve_ivp(rhs, (0.0, STEP_T), [mu0, psi0], **kw)
    if a.status == 1:
        return float(a.t_events[0][0])
    b = solve_ivp(rhs, (STEP_T, 7 * T_A), a.y[:, -1] + [X * A, 0.0], **kw)
    return float(b.t_events[0][0]) if b.status == 1 else math.nan


def best(f, repeat: int) -> float:
    out = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        out.append(time.perf_counter() - t)
    return min(out)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--size", type=int, default=10_000)
    p.add_argument("--sample", type=int, default=40, help="faults run by LSODA")
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--big", type=int, default=100_000, help="faults of the two-core run (0: skip)")
    p.add_argument("--compile", action="store_true", help="time a cold compile (clears nothing: "
                   "run it on a fresh clone)")
    args = p.parse_args()
    import triggering
    from triggering.experiment.load import from_dict
    from triggering.population.run import build_schedule_for, inputs, run_population

    rows = []
    if args.compile:
        code = ("import time; t = time.perf_counter(); import sys; sys.path.insert(0, %r); "
                "from benchmarks.bench_population import spec; import triggering; "
                "triggering.run(spec(10)); print(time.perf_counter() - t)" % str(ROOT))
        t = float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                 check=True, cwd=ROOT).stdout.split()[-1])
        rows.append(("first run in a new process (import, cache load or compile), 10 faults", t, ""))

    exp = from_dict(spec(args.size))
    triggering.run(from_dict(spec(10)))                  # load the kernels outside the timing
    res = {}

    def go(threads):
        res[threads] = run_population(exp, threads=threads)
    t1 = best(lambda: go(1), args.repeat)
    t2 = best(lambda: go(2), args.repeat)
    r = res[2]
    n = args.size
    rows.append((f"triggering.run, {n:,} faults, 1 thread", t1, f"{1e3 * t1 / n:.4f} ms a fault"))
    rows.append((f"triggering.run, {n:,} faults, 2 threads", t2, f"{1e3 * t2 / n:.4f} ms a fault"))
    steps = r.summary["steps_accepted"] / n

    law = exp.law
    atol = exp.solver.atol_value * law.atol_scale(exp)
    Y0 = inputs(exp, build_schedule_for(exp)).Y0
    rng = np.random.default_rng(7)
    pick = np.sort(rng.choice(n, size=min(args.sample, n), replace=False))
    # each fault best of --repeat, as the kernel's runs (a shared machine's load comes and goes)
    ref, t_each = [], []
    for k in pick:
        ts = []
        for _ in range(args.repeat):
            t = time.perf_counter()
            on = lsoda_onset(Y0[k, 0], Y0[k, 1], atol[:2])
            ts.append(time.perf_counter() - t)
        ref.append(on)
        t_each.append(min(ts))
    ref = np.array(ref)
    t_lsoda = float(np.mean(t_each))
    rows.append((f"scipy LSODA per fault (mean over {len(pick)} seeded faults of each one's best of "
                 f"{args.repeat}), extrapolated to {n:,}",
                 t_lsoda * n, f"{1e3 * t_lsoda:.2f} ms a fault"))
    ev = r.events.set_index("slider")["onset_time_s"]
    ours = np.array([ev.get(k, math.nan) for k in pick])
    both = np.isfinite(ours) & np.isfinite(ref)
    dev = float(np.max(np.abs(ours[both] - ref[both]) / np.maximum(ref[both] - STEP_T, 1e-300))) \
        if both.any() else math.nan
    ratio1, ratio2 = t_lsoda * n / t1, t_lsoda * n / t2
    if args.big:
        big = from_dict(spec(args.big), limits=None)
        tb = best(lambda: res.__setitem__("big", run_population(big, threads=2)), 1)
        rows.append((f"triggering.run, {args.big:,} faults, 2 threads (target < 60 s)", tb,
                     f"{1e3 * tb / args.big:.4f} ms a fault; {res['big'].summary['n_events']:,} events"))
    lines = ["| what | wall time (s) | note |", "| --- | ---: | --- |"]
    lines += [f"| {a} | {b:.3f} | {c} |" for a, b, c in rows]
    lines += ["", f"- LSODA / kernel: {ratio1:.0f}x on one thread, {ratio2:.0f}x on two (target >= 100x)"
              f" {'PASS' if ratio1 >= 100 else 'FAIL'} (one thread)",
              f"- kernel steps per fault: {steps:.0f} accepted (to within 4 steps after the onset)",
              f"- onsets of the LSODA subsample against the kernel's: max |dt| / (t - t_step) = {dev:.2e}"
              f" ({int(both.sum())} of {len(pick)} with an onset in both)",
              f"- events: {r.summary['n_events']:,} of {n:,} faults; failed faults: "
              f"{r.summary['failed_faults'] or 'none'}",
              f"- machine: {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f} at the end"]
    text = "\n".join(lines)
    print(text)
    out = ROOT / "benchmarks" / "results" / "bench_population.md"
    tmp = out.with_suffix(".md.tmp")
    tmp.write_text("# bench_population\n\n`python benchmarks/bench_population.py`\n\n" + text + "\n")
    tmp.replace(out)


if __name__ == "__main__":
    main()
