"""The Fig. 8 sweep: wall time on this machine, and a sample against scipy.

What is measured
----------------
1. ``experiments/paper/fig8.yaml`` as shipped: three rho (0, 5e-4, 2e-3) x
   40 shear rates (10 to 1e4 /s, log) x 40 pressures (10 to 100 MPa, log)
   = 4800 points, each stopped as soon as its regime is certain, run with
   ``triggering sweep`` on all cores (local processes) into a fresh
   folder.  The time is the whole command as a user runs it, from a new
   process (import, worker start-up and numba cache loading included),
   best of ``--repeat`` runs.  Target (issue 5): under 20 s on the 2-core
   machine.
2. A sample of points (``--sample`` per regime found, seeded), each run
   again in this process: once as in the sweep, once with ``solver.method:
   scipy-radau`` (scipy's Radau IIA on the package's compiled right-hand
   side and analytic Jacobian, same rtol, integrated over the whole strain
   budget because only the Rodas path stops early), and once with Rodas4
   at rtol 1e-8 without early stopping (a tight reference).  Reported: the
   time ratio scipy-radau / sweep point, and whether the three agree on
   the regime.

Usage::

    python benchmarks/bench_sweep.py                # ~ 1-2 min
    python benchmarks/bench_sweep.py --sample 4     # fewer sample points

The table is printed and written to ``benchmarks/results/bench_sweep.md``.
"""
from __future__ import annotations


import _checkout  # noqa: F401  (first: this checkout's triggering)
import argparse
import dataclasses
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

import triggering
from triggering.analysis.phase import UNSTABLE
from triggering.sweeps import load_sweep

from bench_solver import machine_info

HERE = Path(__file__).resolve().parent
SPEC = HERE.parent / "experiments" / "paper" / "fig8.yaml"


def time_sweep(repeat: int) -> tuple[list[float], pd.DataFrame]:
    times, table = [], None
    for _ in range(repeat):
        out = Path(tempfile.mkdtemp(prefix="bench-fig8-"))
        try:
            t0 = time.perf_counter()
            env = {**os.environ, "PYTHONPATH": str(_checkout.ROOT)}      # this checkout's package
            subprocess.run([sys.executable, "-m", "triggering.cli", "sweep", str(SPEC), "-o", str(out), "-q"],
                           check=True, env=env)
            times.append(time.perf_counter() - t0)
            table = pd.read_parquet(out / "sweep.parquet")
        finally:
            shutil.rmtree(out, ignore_errors=True)
    return times, table


def markdown(df: pd.DataFrame, index: bool = True) -> str:
    """A pipe table (pandas' to_markdown needs tabulate)."""
    if index:
        df = df.reset_index()
    cell = lambda v: f"{v:.4g}" if isinstance(v, (float, np.floating)) else str(v)
    head = "| " + " | ".join(map(str, df.columns)) + " |"
    rule = "|" + "---|" * len(df.columns)
    body = ["| " + " | ".join(cell(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join([head, rule, *body])


def best_of(f, n: int = 3):
    best, value = np.inf, None
    for _ in range(n):
        t0 = time.perf_counter()
        value = f()
        best = min(best, time.perf_counter() - t0)
    return best, value


def sample_points(sweep, table: pd.DataFrame, per_regime: int, seed: int = 1) -> list:
    rng = random.Random(seed)
    picks = []
    for regime, rows in table.groupby("regime"):
        idx = sorted(rows["point"])
        picks += rng.sample(idx, min(per_regime, len(idx)))
    return [sweep.points[i] for i in sorted(picks)]


def compare(points) -> pd.DataFrame:
    triggering.run(points[0].experiment)                  # load the kernel
    rows = []
    for p in points:
        exp = p.experiment
        radau_exp = exp.with_solver(method="scipy-radau")
        tight = dataclasses.replace(exp.with_solver(rtol=1e-8), outputs=("events", "summary"))
        t_ours, ours = best_of(lambda: triggering.run(exp))
        t_radau, radau = best_of(lambda: triggering.run(radau_exp), 1)
        tight_res = triggering.run(tight)
        rows.append({
            **{k.split(".")[-1]: v for k, v in p.values.items()},
            "regime (sweep)": ours.summary["regime"],
            "strain reached": ours.summary["final_strain"],
            "regime (scipy-radau)": radau.summary["regime"],
            "regime (rodas 1e-8, full)": tight_res.summary["regime"],
            "ms (sweep)": 1e3 * t_ours, "ms (scipy-radau)": 1e3 * t_radau,
            "ratio": t_radau / t_ours,
        })
    return pd.DataFrame(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=2, help="sweep runs, best taken (default 2)")
    ap.add_argument("--sample", type=int, default=6, help="sample points per regime (default 6)")
    args = ap.parse_args()
    info = machine_info()
    sweep = load_sweep(SPEC)
    times, table = time_sweep(args.repeat)
    best = min(times)
    counts = table.groupby("vibration.0.rho")["regime"].value_counts().unstack(fill_value=0)
    certain = table.groupby("vibration.0.rho")["regime_certain"].mean()
    sample = compare(sample_points(sweep, table, args.sample))
    agree = (sample["regime (sweep)"] == sample["regime (scipy-radau)"]).mean()
    agree_tight = (sample["regime (sweep)"] == sample["regime (rodas 1e-8, full)"]).mean()
    slips = lambda col: sample[col].isin(UNSTABLE)
    phase = (slips("regime (sweep)") == slips("regime (scipy-radau)")).mean()
    solver = sweep.points[0].experiment.solver
    lines = [
        "# The Fig. 8 sweep: wall time, and a sample against scipy-radau",
        "",
        "Run: `python benchmarks/bench_sweep.py`.",
        "",
        "Machine: " + "; ".join(f"{k}: {v}" for k, v in info.items()),
        "",
        f"Sweep: `triggering sweep experiments/paper/fig8.yaml` ({len(sweep.points)} points; "
        f"{solver.method}, rtol {solver.rtol:g}; every point stopped once its regime is certain), "
        "local processes on all cores, from a new process:",
        "",
        "| runs | wall time (s), each | best (s) | points/s | target | |",
        "|---|---|---:|---:|---|---|",
        f"| {len(times)} | {', '.join(f'{t:.2f}' for t in times)} | {best:.2f} | "
        f"{len(table) / best:.0f} | < 20 s | {'PASS' if best < 20 else 'FAIL'} |",
        "",
        "Regimes found, per rho (fraction decided with certainty: "
        + ", ".join(f"{r:g}: {c:.3f}" for r, c in certain.items()) + "):",
        "",
        markdown(counts),
        "",
        f"Per point in the sweep (seconds of one worker): median {table['wall_time_s'].median() * 1e3:.2f} ms, "
        f"mean {table['wall_time_s'].mean() * 1e3:.2f} ms, max {table['wall_time_s'].max() * 1e3:.1f} ms "
        "(the first point of each worker includes loading the compiled kernel).",
        "",
        f"Sample of {len(sample)} points ({args.sample} per regime, seeded), each run in this process: "
        "the sweep point (best of 3), the same spec with scipy-radau (whole strain budget: only "
        "Rodas stops early), and Rodas4 at rtol 1e-8 to the end as a tight reference.",
        "",
        markdown(sample, index=False),
        "",
        f"Time ratio scipy-radau / sweep point: median {sample['ratio'].median():.0f}x, "
        f"min {sample['ratio'].min():.0f}x, max {sample['ratio'].max():.0f}x.  Regime agreement: "
        f"with scipy-radau {agree:.0%}, with the rtol 1e-8 run {agree_tight:.0%}; on stick-slip or "
        f"not (what Fig. 8 draws), with scipy-radau {phase:.0%}.",
    ]
    text = "\n".join(lines) + "\n"
    print(text)
    (HERE / "results").mkdir(exist_ok=True)
    (HERE / "results" / "bench_sweep.md").write_text(text)


if __name__ == "__main__":
    main()
