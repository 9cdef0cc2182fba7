"""A population of nucleating rate-and-state faults: the batched kernel
against scipy LSODA run fault by fault, side by side in one process, as
time against error.

What is measured
----------------
The scene: faults of the aging law on a spring-slider (a = 0.005, b = 0.01,
Dc = 10 um, sigma = 10 MPa, K = 1e-3 MPa/um, eta = 5 MPa s/m, loaded at
1 um/s: t_a = a sigma/(K V_lp) = 50 s), started in the nucleation regime
(``kind: dieterich``, omega = 1000) with times to instability regular on
[0, 6 t_a], a shear stress step of 2 a sigma at 1 s, run to 7 t_a, each
fault stopped at its first onset (``events_per_slider: 1``).

1. ``run_population`` (what ``triggering.run`` does after loading the
   spec: initial states, the kernel, the compiled catalog pass) of
   ``--size`` faults, per method and rtol, on one thread and on two (the
   kernel's shards), best of ``--repeat`` in wall time, with the CPU time
   (``time.process_time``, both threads) of that run; the kernels loaded
   from numba's cache (a first call outside the timing).
2. The baseline: the same equations (mu, psi = ln(V0 theta/Dc); V from the
   balance through scipy's Lambert W) integrated fault by fault by
   ``solve_ivp(method="LSODA")`` at each rtol with the same atol, from the
   start to the step, then to the first onset (a terminal event: no more
   work than the kernel, which also stops at the onset's step), on a
   seeded sample of ``--sample`` faults, each fault's best of
   ``--repeat``; the mean time a fault.
3. The error of each: the first onset of the sample's faults against an
   independent reference, scipy Radau at rtol 1e-12 on (mu, theta) (theta
   itself the state, not its log), relative to the time from the step
   (from the start for a fault that fails before it); the largest and the
   median over the sample; and over all faults, how many are off by more
   than 1e-3 from Rodas4 at rtol 1e-10 (a wrong onset LSODA's sample
   would miss).
4. 1e5 faults on two threads and on one, once each, auto, Rodas4 and DOP853 at
   rtol 1e-6: wall and CPU time, so the scaling and whether the other core
   was free (CPU/wall) are read together with the load average.
5. Magnitudes (``patch_radius``), Rodas4 and DOP853 at rtol 1e-6 on one
   thread, interleaved, best of ``--repeat``: each fault stopped at the
   stress minimum after its event (now), against the same faults run on
   to their next onset (before: what a population with magnitudes ran
   until this change, which ``events_per_slider: 2`` without radii runs
   step for step, its catalog trimmed to each fault's first event) and
   against no magnitudes (stopped at the onset); whether the stress drops
   are the same to the bit.  ``--part magnitudes`` runs only this and
   rewrites its section of the results file.
6. ``vary`` packed for 20,000 STZ and CNS faults: all at once
   (``Law.pack_rows``) against fault by fault (the law's ``pack`` of each
   fault's variant), CPU best of ``--repeat``, the rows compared to the
   bit; ``--part vary`` runs only this.

Usage::

    python benchmarks/bench_population.py                    # ~ 3 min warm
    python benchmarks/bench_population.py --sample 20 --repeat 2 --big 0
    python benchmarks/bench_population.py --part magnitudes  # ~ 30 s warm
    python benchmarks/bench_population.py --part vary        # ~ 15 s

The table is printed and written to ``benchmarks/results/bench_population.md``.
"""
from __future__ import annotations

import argparse
import math
import os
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
STEP_T, X, ON = 1.0, 2.0, 100.0
RTOLS = (1e-4, 1e-6, 1e-8)
METHODS = ("auto", "rodas", "rodas5p", "dop853")      # auto: the default


def spec(size: int, method: str = "rodas", rtol: float = 1e-6, **population) -> dict:
    return dict(
        name="bench-population", model="rate-and-state",
        material=dict(a=A, b=B, dc=DC, v0=V0, mu0=MU0), pressure=SIGMA,
        spring=dict(stiffness=K, radiation_damping=ETA),
        loading=[dict(velocity=VLP, until_time=7 * T_A)],
        stress=[dict(kind="step", component="shear", amplitude=X * A * SIGMA, start_time=STEP_T)],
        events=dict(on=ON, off=2), solver=dict(method=method, rtol=rtol),
        population={"size": size, "seed": 1, "events_per_slider": 1,
                    "initial": dict(kind="dieterich", time_to_failure={"uniform": [0, 6 * T_A]}), **population})


def _velocity(mu, log_theta):
    """V from the balance mu = mu0 + a ln(V/V0) + b ln(V0 theta/Dc) + (eta/sigma) V."""
    e = ETA / SIGMA
    s = (mu - MU0 - B * log_theta) / A
    return A / e * lambertw(e * V0 / A * math.exp(s)).real


def onset_by(method: str, mu0: float, psi0: float, rtol: float, atol) -> float:
    """The first onset (V = ON V_lp) of one fault by scipy's ``method`` on
    (mu, psi), the step applied between two solves (NaN: none)."""
    def rhs(t, y):
        v = _velocity(y[0], y[1])
        return [K / SIGMA * (VLP - v), V0 / DC * math.exp(-y[1]) - v / DC]

    def onset(t, y):
        return _velocity(y[0], y[1]) - ON * VLP
    onset.terminal, onset.direction = True, 1
    kw = dict(method=method, rtol=rtol, atol=atol, events=onset)
    a = solve_ivp(rhs, (0.0, STEP_T), [mu0, psi0], **kw)
    if a.status == 1:
        return float(a.t_events[0][0])
    b = solve_ivp(rhs, (STEP_T, 7 * T_A), a.y[:, -1] + [X * A, 0.0], **kw)
    return float(b.t_events[0][0]) if b.status == 1 else math.nan


def reference_onset(mu0: float, psi0: float) -> float:
    """The first onset by scipy Radau at rtol 1e-12 with theta (s) as the
    state: another formulation than both the kernel's and LSODA's."""
    th0 = DC / V0 * math.exp(psi0)

    def rhs(t, y):
        v = _velocity(y[0], math.log(V0 * y[1] / DC))
        return [K / SIGMA * (VLP - v), 1.0 - v * y[1] / DC]

    def onset(t, y):
        return _velocity(y[0], math.log(V0 * y[1] / DC)) - ON * VLP
    onset.terminal, onset.direction = True, 1
    kw = dict(method="Radau", rtol=1e-12, atol=[1e-14, 1e-12 * th0], events=onset)
    a = solve_ivp(rhs, (0.0, STEP_T), [mu0, th0], **kw)
    if a.status == 1:
        return float(a.t_events[0][0])
    b = solve_ivp(rhs, (STEP_T, 7 * T_A), a.y[:, -1] + [X * A, 0.0], **kw)
    return float(b.t_events[0][0]) if b.status == 1 else math.nan


def rel_error(t, ref) -> np.ndarray:
    """|t - ref| over the time from the step (from the start before it)."""
    t, ref = np.asarray(t, float), np.asarray(ref, float)
    return np.abs(t - ref) / np.where(ref > STEP_T, ref - STEP_T, ref)


def timed(f, repeat: int):
    """Best of ``repeat`` wall times of f(), with the CPU time (all
    threads) of that run and its result."""
    best = (math.inf, math.nan, None)
    for _ in range(repeat):
        w, c = time.perf_counter(), time.process_time()
        r = f()
        w, c = time.perf_counter() - w, time.process_time() - c
        if w < best[0]:
            best = (w, c, r)
    return best


MAGNITUDES = "## Magnitudes"


def magnitude_rows(n: int, repeat: int) -> str:
    """Item 5 of the docstring: the section's text."""
    import triggering
    from triggering.experiment.load import from_dict
    from triggering.population.run import run_population
    radius = {"patch_radius": {"pareto": ["100 m", 2.0]}}
    drop = ["min_stress_MPa", "stress_drop_MPa", "end_time_s", "slip_m"]
    load0 = os.getloadavg()[0]
    lines = [MAGNITUDES, "", "`python benchmarks/bench_population.py --part magnitudes`", "",
             f"{n:,} faults, rtol 1e-6, one thread, best of {repeat} interleaved (CPU: time.process_time)",
             "",
             "| method | stop | steps a fault, accepted + rejected | CPU a fault (us) | CPU before / this | "
             "stress drops, to the bit |", "| --- | --- | ---: | ---: | ---: | --- |"]
    for method in ("rodas", "dop853"):
        triggering.run(from_dict(spec(10, method)))
        cases = {"the stress minimum after the event (now)": from_dict(spec(n, method, **radius)),
                 "the next onset (before)": from_dict(spec(n, method, events_per_slider=2)),
                 "the onset, no magnitudes": from_dict(spec(n, method))}
        best = {k: (math.inf, None) for k in cases}
        for _ in range(repeat):
            for k, exp in cases.items():
                c = time.process_time()
                r = run_population(exp, threads=1)
                c = time.process_time() - c
                if c < best[k][0]:
                    best[k] = (c, r)
        now = best["the stress minimum after the event (now)"][1].events
        before = best["the next onset (before)"][1].events.groupby("slider", sort=False).head(1)
        same = all(np.array_equal(now[c].to_numpy(), before[c].to_numpy(), equal_nan=True) for c in drop)
        c_before = best["the next onset (before)"][0]
        for k, (c, r) in best.items():
            s = r.summary
            lines.append(f"| {method} | {k} | {s['steps_accepted'] / n:.1f} + {s['steps_rejected'] / n:.1f} | "
                         f"{c / n * 1e6:.1f} | {c_before / c:.2f}x | "
                         f"{('yes' if same else 'NO') if 'now' in k else '-'} |")
    lines += ["", f"- stress drops: {', '.join(drop)} of each fault's event, now against before; "
              f"load average {load0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end"]
    return "\n".join(lines)


VARY = "## Packing vary"


def vary_rows(n: int, repeat: int) -> str:
    """Item 6 of the docstring: the section's text."""
    from triggering.experiment.load import from_dict
    from triggering.population.run import _pack_one, packed_slots
    rng = np.random.default_rng(3)
    scenes = {
        "stz": (dict(name="s", material="angular-quartz-sand", friction=True, pressure=60,
                     loading=[dict(shear_rate=100, until_strain=1)]),
                {"material.grain_size": 350e-6 * np.exp(rng.normal(0, 0.1, n)),
                 "material.grain_density": rng.uniform(1500, 1700, n),
                 "material.shear_modulus": rng.normal(109, 10, n), "material.epsZ": rng.uniform(0.4, 0.6, n),
                 "material.tau_f": rng.uniform(0.01, 0.02, n), "material.chi_hat0": rng.uniform(0.2, 0.3, n)}),
        "cns": (dict(name="c", model="cns", pressure=5,
                     material=dict(a_tilde=0.02, mu_star=0.4, thickness="0.1 mm", creep=[{"A": "1e-10 /Pa/s"}]),
                     spring=dict(stiffness="2e9 Pa/m", radiation_damping="3 MPa*s/m"),
                     loading=[dict(velocity="1 um/s", until_time=10)]),
                {"material.a_tilde": rng.uniform(0.018, 0.022, n), "material.phi_c": rng.uniform(0.3, 0.34, n),
                 "material.thickness": rng.uniform(5e-5, 2e-4, n),
                 "spring.stiffness": 2e3 * np.exp(rng.normal(0, 0.1, n)),
                 "spring.radiation_damping": rng.uniform(1, 5, n)})}
    lines = [VARY, "", "`python benchmarks/bench_population.py --part vary`", "",
             f"{n:,} faults, CPU (time.process_time) best of {repeat}, interleaved", "",
             "| law | keys varied | fault by fault (us a fault) | all at once (us a fault) | ratio | rows to the bit |",
             "| --- | ---: | ---: | ---: | ---: | --- |"]
    for law, (d, vals) in scenes.items():
        exp = from_dict(d)
        t_one = t_all = math.inf
        for _ in range(repeat):
            c = time.process_time()
            rows = np.array([_pack_one(exp, vals, i) for i in range(n)])
            t_one = min(t_one, time.process_time() - c)
            c = time.process_time()
            slots, got = packed_slots(exp, vals, n)
            t_all = min(t_all, time.process_time() - c)
        want = np.flatnonzero((rows != exp.law.pack(exp, exp.pressure)).any(axis=0))
        same = np.array_equal(slots, want) and np.array_equal(got, rows[:, want])
        lines.append(f"| {law} | {len(vals)} | {t_one / n * 1e6:.1f} | {t_all / n * 1e6:.2f} | {t_one / t_all:.0f}x | "
                     f"{'yes' if same else 'NO'} |")
    lines += ["", "- fault by fault: the law's `pack` of each fault's variant (the path before `pack_rows`); "
              f"load average {os.getloadavg()[0]:.1f}"]
    return "\n".join(lines)


def write_section(out: Path, head: str, text: str) -> None:
    """Replace the section ``head`` (to the next "## " or the end) of the
    results file ``out`` with ``text``, atomically."""
    old = out.read_text() if out.is_file() else "# bench_population\n"
    if head in old:
        a = old.index(head)
        b = old.find("\n## ", a + len(head))
        old = old[:a].rstrip("\n") + ("\n" + old[b:] if b >= 0 else "")
    tmp = out.with_suffix(".md.tmp")
    tmp.write_text(old.rstrip("\n") + "\n\n" + text + "\n")
    tmp.replace(out)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--size", type=int, default=10_000)
    p.add_argument("--sample", type=int, default=40, help="faults run by LSODA and the reference")
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--big", type=int, default=100_000, help="faults of the two-thread run (0: skip)")
    p.add_argument("--part", choices=("all", "magnitudes", "vary"), default="all")
    args = p.parse_args()
    out = ROOT / "benchmarks" / "results" / "bench_population.md"
    if args.part != "all":
        head, text = ((MAGNITUDES, magnitude_rows(args.size, args.repeat)) if args.part == "magnitudes"
                      else (VARY, vary_rows(20_000, args.repeat)))
        print(text)
        write_section(out, head, text)
        return
    import triggering
    from triggering.experiment.load import from_dict
    from triggering.population.run import build_schedule_for, inputs, run_population

    n = args.size
    load0 = os.getloadavg()
    exp0 = from_dict(spec(n))
    Y0 = inputs(exp0, build_schedule_for(exp0)).Y0
    scale = exp0.law.atol_scale(exp0)[:2]
    rng = np.random.default_rng(7)
    pick = np.sort(rng.choice(n, size=min(args.sample, n), replace=False))
    ref = np.array([reference_onset(Y0[k, 0], Y0[k, 1]) for k in pick])

    # LSODA per fault, at each rtol with the atol a spec of that rtol has
    lsoda = {}
    for rtol in RTOLS:
        on, ws, cs = [], [], []
        for k in pick:
            w, c, r = timed(lambda: onset_by("LSODA", Y0[k, 0], Y0[k, 1], rtol, 1e-3 * rtol * scale),
                            args.repeat)
            on.append(r)
            ws.append(w)
            cs.append(c)
        lsoda[rtol] = (float(np.mean(ws)), float(np.mean(cs)), rel_error(on, ref))
    base_w, base_c = lsoda[1e-6][:2]

    # every fault's onset against Rodas4 at rtol 1e-10 (the sample's check is Radau's)
    tight = run_population(from_dict(spec(n, "rodas", 1e-10)), threads=2).events
    tight = tight.set_index("slider")["onset_time_s"].reindex(range(n)).to_numpy()
    tight_err = rel_error(tight[pick], ref)

    rows = []
    for rtol in RTOLS:
        w, c, err = lsoda[rtol]
        rows.append((f"scipy LSODA per fault, {len(pick)} faults", rtol, "-", w * 1e6, c * 1e6, "-", err,
                     "-", base_w / w, base_c / c))
    for method in METHODS:
        triggering.run(from_dict(spec(10, method)))           # load the kernels outside the timing
        for rtol in RTOLS:
            exp = from_dict(spec(n, method, rtol))
            for threads in (1, 2):
                w, c, r = timed(lambda: run_population(exp, threads=threads), args.repeat)
                ev = r.events.set_index("slider")["onset_time_s"].reindex(range(n)).to_numpy()
                err = rel_error(ev[pick], ref)
                with np.errstate(invalid="ignore"):
                    bad = int(np.count_nonzero((np.isnan(ev) != np.isnan(tight))
                                               | (rel_error(ev, tight) > 1e-3)))
                steps = r.summary["steps_accepted"] / n
                rej = r.summary["steps_rejected"] / n
                rows.append((f"{method}, {n:,} faults, {threads} thread{'s' * (threads > 1)}", rtol,
                             f"{steps:.1f} + {rej:.1f}", w / n * 1e6, c / n * 1e6,
                             f"{1e6 * c / (r.summary['steps_accepted'] + r.summary['steps_rejected']):.2f}",
                             err, str(bad), base_w / (w / n), base_c / (c / n)))
    big = []
    if args.big:
        for method in ("auto", "rodas", "dop853"):
            exp = from_dict(spec(args.big, method), limits=None)
            la = os.getloadavg()[0]
            w2, c2, r = timed(lambda: run_population(exp, threads=2), 1)
            w1, c1, _ = timed(lambda: run_population(exp, threads=1), 1)
            big.append(f"- {args.big:,} faults, {method}, rtol 1e-6: **{w2:.2f} s wall on 2 threads** "
                       f"(CPU {c2:.2f} s, CPU/wall {c2 / w2:.2f}), {w1:.2f} s on 1 (CPU {c1:.2f} s, "
                       f"CPU/wall {c1 / w1:.2f}): 2 threads {w1 / w2:.2f}x the wall speed of 1, "
                       f"CPU 2/1 threads {c2 / c1:.3f} (target < 60 s; load average {la:.1f} before); "
                       f"{r.summary['n_events']:,} events")

    def e(x):
        x = x[np.isfinite(x)]
        return f"{x.max():.1e} / {np.median(x):.1e}" if len(x) else "-"
    lines = ["| what | rtol | steps a fault, accepted + rejected | wall a fault (us) | CPU a fault (us) | "
             "CPU a step (us) | onset error, max / median | faults off > 1e-3 | LSODA rtol 1e-6 / this, "
             "wall | same, CPU |",
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    lines += [f"| {a} | {b:.0e} | {s} | {w:.1f} | {c:.1f} | {cs} | {e(er)} | {bad} | {rw:.1f}x | {rc:.1f}x |"
              for a, b, s, w, c, cs, er, bad, rw, rc in rows]
    lines += ["", *big,
              f"- onset error: |t - t_ref| / (t_ref - t_step) over {len(pick)} seeded faults, t_ref by "
              "scipy Radau at rtol 1e-12 on (mu, theta); LSODA's atol scaled with its rtol as the spec's",
              f"- faults off: of all {n:,}, those whose onset is off by more than 1e-3 (same measure) "
              "from Rodas4 at rtol 1e-10, or that have an onset where it has none or none where it "
              f"has one (its own error on the sample: {e(tight_err)}; {int(np.isnan(tight).sum())} "
              "faults start above V = ON V_lp and have no onset)",
              "- wall a fault: the best of the repeats over the population (the kernel's threads, the "
              "catalog); CPU: time.process_time of that run, all threads",
              f"- machine: {os.cpu_count()} cores, load average {load0[0]:.1f} at the start, "
              f"{os.getloadavg()[0]:.1f} at the end (shared)"]
    text = "\n".join(lines) + "\n\n" + magnitude_rows(n, args.repeat) + "\n\n" + vary_rows(20_000, args.repeat)
    print(text)
    tmp = out.with_suffix(".md.tmp")
    tmp.write_text("# bench_population\n\n`python benchmarks/bench_population.py`\n\n" + text + "\n")
    tmp.replace(out)


if __name__ == "__main__":
    main()
