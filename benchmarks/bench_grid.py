"""The held-out 429-point STZ grid against scipy's LSODA (issue 17).

What is measured
----------------
``experiments/benchmarks/stz-grid-429.yaml``: the Fig. 8 plane (3 rho x 11
shear rates x 13 pressures, log grids placed between the nodes of
``experiments/paper/fig8.yaml``'s 40 x 40 grid, so nothing was tuned on
it), every point to strain 5, no method named.  For every point, all in
this one process:

* ours -- the whole ``triggering.run`` of the point's experiment as the
  sweep builds it (``outputs: [events, summary]``: the catalog, no
  trajectory) with ``solver.method`` ``auto`` and ``rodas`` named, at the
  spec's rtol (the default, 1e-6; atol 1e-3 rtol); CPU time
  (``time.process_time``), best of ``--repeat`` passes interleaved between
  the two methods after one warm-up call each;
* LSODA -- ``scipy.integrate.solve_ivp(method="LSODA")`` on the
  plain-Python right-hand side of ``_baseline.py`` (the paper's equations
  with ``math`` and brentq, finite-difference Jacobian), piece by piece
  between the package's breakpoints, plus the event extraction, as
  ``work_precision.py`` times it (its ``baseline_scene``; the integration
  and events of its ``run_baseline``), at rtol 1e-4 ... 1e-8 (atol 1e-3
  rtol), CPU time, best of 2 under 0.1 s, else one run.  A run that fails
  (solve_ivp's event location raised: brentq found no sign change on a
  step's dense output) reaches no error level;
* the reference -- ``triggering.run`` with ``scipy-radau`` (scipy's Radau
  IIA on the package's compiled right-hand side and analytic Jacobian) at
  rtol 1e-10 on every point, cached in ``benchmarks/.cache/`` under a key
  of the experiment as run and of the sources that define its equations
  and events (model/, laws/, analysis/, experiment/, runner.py,
  solvers/base.py and radau.py: not the compiled integrators, which this
  benchmark is about).  The first run computes them: 25 min of wall time
  at a load average of 3-6.  Against scipy-radau at 1e-12 (points 111,
  200 and 60: steady, decaying, 26 slips) their errors are 8e-13, 1e-13
  and 1.8e-10 by the measure below.

Errors: a point is scored by its regime in the reference run.  Where it
slips more than once (stick-slip), the max relative error over the slip
onset times and stress drops (events matched one to one; ``inf`` if the
counts differ; not the last event's drop: its minimum stress is taken up
to the window's end, which may cut it mid-slip); elsewhere (one slip,
the first yield, then steady sliding or a decaying oscillation; or none)
the max of the onset-time relative error and the final state's (mu, chi,
plastic strain: max relative).

Ratios (LSODA time / ours), per point:

* at matched error (work_precision.py's convention: each side's run at
  equal or better error) -- ours as a user gets it (rtol 1e-6), against
  the cheapest LSODA rtol whose error is at or below ours; where none is,
  LSODA's tightest run, and the ratio is a lower bound (marked);
* at the same rtol (1e-6), whatever the errors.

Reported per regime and over the grid: the median, the minimum and the
total ratio (sum of LSODA's times / sum of ours); where ``auto``'s steps go
(DOP853 / Rodas4 steps, switches, right-hand-side evaluations).

Usage::

    python benchmarks/bench_grid.py                 # all 429 points, ~5 min (+ ~10 min once: references)
    python benchmarks/bench_grid.py --quick         # every 7th point (62), ~35 s
    python benchmarks/bench_grid.py --references    # only compute the missing references

Tables: printed and written to ``benchmarks/results/bench_grid.md``, one
row per point in ``benchmarks/results/bench_grid.csv``.
"""
from __future__ import annotations

import _checkout  # noqa: F401  (first: this checkout's triggering)
import argparse
import dataclasses
import hashlib
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

import triggering
from triggering.experiment.spec import Experiment, SolverOptions, to_dict
from triggering.sweeps import load_sweep

from _baseline import PlainRHS, baseline_events, integrate_piecewise
from bench_solver import best_time, event_errors, machine_info, progress
from bench_sweep import markdown
from work_precision import STATE_KEYS, baseline_scene

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
SPEC = REPO / "experiments" / "benchmarks" / "stz-grid-429.yaml"
CACHE_DIR = HERE / ".cache"
RESULTS_MD = HERE / "results" / "bench_grid.md"
RESULTS_CSV = HERE / "results" / "bench_grid.csv"

OURS = ("auto", "rodas")
LSODA_RTOLS = (1e-4, 1e-5, 1e-6, 1e-7, 1e-8)
REFERENCE = SolverOptions(method="scipy-radau", rtol=1e-10)
QUICK_EVERY = 7
LSODA_REPEAT_UNDER_S = 0.1
# what the reference depends on: the equations, the forcing, the events
# (not the compiled integrators: tuning them must not invalidate it)
REFERENCE_SOURCES = ("model", "laws", "analysis", "experiment", "runner.py", "solvers/base.py",
                     "solvers/radau.py")


def events_only(exp: Experiment, solver: SolverOptions | None = None) -> Experiment:
    return dataclasses.replace(exp, outputs=("events", "summary"),
                               **({"solver": solver} if solver is not None else {}))


# ---------------------------------------------------------------------------
# Reference
# ---------------------------------------------------------------------------

def _sources_hash() -> str:
    root = Path(triggering.__file__).parent
    h = hashlib.sha256()
    for name in REFERENCE_SOURCES:
        p = root / name
        for src in sorted(p.rglob("*.py")) if p.is_dir() else [p]:
            h.update(str(src.relative_to(root)).encode())
            h.update(src.read_bytes())
    return h.hexdigest()[:16]


def _final(summary: dict) -> list[float]:
    return [float(summary["final_state"][k]) for k in STATE_KEYS]


def reference_key(ref_exp: Experiment, sources: str) -> str:
    """The experiment as run (every default explicit; not its name or the
    file it came from: the same point from another checkout has the same
    key) and the sources' hash."""
    spec = {k: v for k, v in to_dict(ref_exp).items() if k != "name"}
    return hashlib.sha256((json.dumps(spec, sort_keys=True, default=str) + sources).encode()).hexdigest()[:20]


def reference(exp: Experiment, sources: str) -> dict:
    """The point's scipy-radau run at rtol 1e-10 (cached): regime, events
    (onset times, stress drops), final state, and its cost."""
    ref_exp = events_only(exp, REFERENCE)
    path = CACHE_DIR / f"grid-{reference_key(ref_exp, sources)}.json"
    if path.exists():
        return json.loads(path.read_text())
    t0 = time.process_time()
    res = triggering.run(ref_exp)
    if res.summary["status"] != "success":
        raise RuntimeError(f"the reference of {exp.name} failed: {res.summary['message']}")
    ev = res.events
    data = {"regime": res.summary["regime"], "cpu_s": time.process_time() - t0,
            "steps": res.summary["solver"]["steps_accepted"], "final": _final(res.summary),
            "events": {"onset_time_s": ev["onset_time_s"].tolist(),
                       "stress_drop_MPa": ev["stress_drop_MPa"].tolist()}}
    CACHE_DIR.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=CACHE_DIR, suffix=".tmp")      # atomic: a temp, then rename
    with os.fdopen(fd, "w") as f:
        json.dump(data, f)
    os.replace(tmp, path)
    return data


def point_error(events: pd.DataFrame | None, final, ref: dict) -> float:
    """The point's error against its reference (see the module docstring)."""
    if events is None:
        return math.inf
    ref_ev = pd.DataFrame(ref["events"])
    if len(ref_ev) >= 2:
        onset = event_errors(events, ref_ev)[0]
        if not math.isfinite(onset):
            return onset
        # the last drop runs to the window's end, mid-slip where it is cut
        # there: the state at one instant of a fast slip, not a drop
        return max(onset, event_errors(events.iloc[:-1], ref_ev.iloc[:-1])[1])
    if len(events) != len(ref_ev):
        return math.inf
    rf = np.array(ref["final"])
    err = float(np.max(np.abs(np.asarray(final) - rf) / np.abs(rf)))
    if len(ref_ev):
        err = max(err, event_errors(events, ref_ev)[0])
    return err


# ---------------------------------------------------------------------------
# Runs
# ---------------------------------------------------------------------------

def time_ours(exp: Experiment, repeat: int) -> dict:
    """Each of OURS at the point's own rtol: best CPU time over ``repeat``
    interleaved passes after a warm-up, and the result of that call."""
    specs = {m: events_only(exp, dataclasses.replace(exp.solver, method=m)) for m in OURS}
    for e in specs.values():
        triggering.run(e)
    best = {m: (math.inf, None) for m in OURS}
    for _ in range(repeat):
        for m, e in specs.items():
            t0 = time.process_time()
            res = triggering.run(e)
            dt = time.process_time() - t0
            if dt < best[m][0]:
                best[m] = (dt, res)
    return best


def time_lsoda(exp: Experiment) -> dict:
    """LSODA at each of LSODA_RTOLS: (CPU s, events or None, final state, note)."""
    bs = baseline_scene(exp)
    out = {}
    for rtol in LSODA_RTOLS:
        def once():
            rhs = PlainRHS(bs.pressure, bs.shear_rate, bs.xi0)
            try:
                sol = integrate_piecewise(rhs, "LSODA", rtol, bs.pieces, bs.y0, on=bs.on, off=bs.off)
            except ValueError as e:
                # solve_ivp's event location: brentq on the dense output of a
                # step whose ends straddle a threshold the output does not
                return None, f"solve_ivp raised: {e}"
            if sol.status != 0:
                return None, sol.message
            return sol, baseline_events(sol.sols, bs.pressure)

        cpu, (sol, events), _ = best_time(once, lambda first: 2 if first < LSODA_REPEAT_UNDER_S else 1)
        if sol is None:                  # a failed run reaches no error level
            out[rtol] = (cpu, None, None, events)
        else:
            out[rtol] = (cpu, events, sol.y_end, "")
    return out


def measure_point(i: int, exp: Experiment, values: dict, ref: dict, repeat: int) -> dict:
    row = {"point": i, "rho": values["vibration.0.rho"], "shear_rate": values["loading.0.shear_rate"],
           "pressure": values["pressure"], "regime": ref["regime"], "n_events_ref": len(ref["events"]["onset_time_s"])}
    rtol = exp.solver.rtol
    for m, (cpu, res) in time_ours(exp, repeat).items():
        s = res.summary["solver"]
        ok = res.summary["status"] == "success"
        row.update({f"{m}_ms": 1e3 * cpu, f"{m}_err": point_error(res.events if ok else None, _final(res.summary), ref),
                    f"{m}_events": len(res.events) if ok else -1, f"{m}_steps": s["steps_accepted"],
                    f"{m}_rejected": s["steps_rejected"], f"{m}_rhs": s["rhs_evaluations"],
                    f"{m}_integration_ms": 1e3 * s["wall_time_s"]})
        if m == "auto":
            by = s.get("steps_by_method", {})
            row.update({"auto_dop853_steps": by.get("dop853", 0), "auto_rodas_steps": by.get("rodas", 0),
                        "auto_switches": s.get("method_switches", 0)})
    for r, (cpu, events, final, note) in time_lsoda(exp).items():
        row[f"lsoda_{r:.0e}_ms"] = 1e3 * cpu
        row[f"lsoda_{r:.0e}_err"] = point_error(events, final, ref) if events is not None else math.inf
        row[f"lsoda_{r:.0e}_failed"] = note
    for m in OURS:
        err = row[f"{m}_err"]
        reached = [r for r in LSODA_RTOLS if row[f"lsoda_{r:.0e}_err"] <= err]
        if reached:
            best = min(reached, key=lambda r: row[f"lsoda_{r:.0e}_ms"])
            row[f"{m}_matched_rtol"], row[f"{m}_bound"] = best, False
        else:              # LSODA's tightest run is still worse: a lower bound
            best = LSODA_RTOLS[-1]
            row[f"{m}_matched_rtol"], row[f"{m}_bound"] = best, True
        row[f"{m}_lsoda_ms"] = row[f"lsoda_{best:.0e}_ms"]
        row[f"{m}_ratio"] = row[f"{m}_lsoda_ms"] / row[f"{m}_ms"]
        row[f"{m}_ratio_same_rtol"] = row[f"lsoda_{rtol:.0e}_ms"] / row[f"{m}_ms"]
    return row


# ---------------------------------------------------------------------------
# Report
# ---------------------------------------------------------------------------

def ratio_rows(df: pd.DataFrame) -> pd.DataFrame:
    rows = []
    groups = [("all", df)] + [(k, g) for k, g in df.groupby("regime")] \
        + [(f"rho {k:g}", g) for k, g in df.groupby("rho")]
    for name, g in groups:
        for m in OURS:
            rows.append({
                "points": name, "n": len(g), "method": m,
                "median": g[f"{m}_ratio"].median(), "min": g[f"{m}_ratio"].min(),
                "total": g[f"{m}_lsoda_ms"].sum() / g[f"{m}_ms"].sum(),
                "lower bounds": int(g[f"{m}_bound"].sum()),
                "median (same rtol)": g[f"{m}_ratio_same_rtol"].median(),
                "total (same rtol)": g["lsoda_1e-06_ms"].sum() / g[f"{m}_ms"].sum(),
                "ours total (ms)": g[f"{m}_ms"].sum(), "LSODA matched total (ms)": g[f"{m}_lsoda_ms"].sum(),
            })
    return pd.DataFrame(rows)


def error_rows(df: pd.DataFrame) -> pd.DataFrame:
    cols = [("auto", "auto_err"), ("rodas", "rodas_err")] + [(f"LSODA {r:.0e}", f"lsoda_{r:.0e}_err")
                                                            for r in LSODA_RTOLS]
    rows = []
    for regime, g in [("all", df)] + list(df.groupby("regime")):
        for name, c in cols:
            e = g[c]
            fail = c.replace("_err", "_failed")
            failed = (g[fail] != "") if fail in g else pd.Series(False, index=g.index)
            rows.append({"points": regime, "run": name, "median error": e.median(), "max error": e[~failed].max(),
                         "wrong event count": int((np.isinf(e) & ~failed).sum()), "failed": int(failed.sum())})
    return pd.DataFrame(rows)


def auto_rows(df: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for regime, g in [("all", df)] + list(df.groupby("regime")):
        rows.append({"points": regime, "n": len(g),
                     "auto ms (mean)": g["auto_ms"].mean(), "rodas ms (mean)": g["rodas_ms"].mean(),
                     "auto integration ms (mean)": g["auto_integration_ms"].mean(),
                     "auto steps: dop853 / rodas (mean)": f"{g['auto_dop853_steps'].mean():.0f} / "
                                                           f"{g['auto_rodas_steps'].mean():.0f}",
                     "rodas steps (mean)": g["rodas_steps"].mean(),
                     "auto switches (mean)": g["auto_switches"].mean(),
                     "rhs evals auto / rodas (mean)": f"{g['auto_rhs'].mean():.0f} / {g['rodas_rhs'].mean():.0f}"})
    return pd.DataFrame(rows)


def fixed_cost_line(df: pd.DataFrame) -> str:
    """How much of ours is the run's Python around the compiled
    integration (the summary's wall_time_s), and the ratios without it."""
    outside = df["auto_ms"] - df["auto_integration_ms"]
    share = (outside / df["auto_ms"]).median()
    lean = df["auto_integration_ms"] + 0.05
    return (f"Outside the integration the summary times (`solver.wall_time_s`, wall clock; what is "
            f"left is the schedule, the result and the catalog, in Python): median {outside.median():.3f} ms of auto's {df['auto_ms'].median():.3f} ms a point "
            f"({share:.0%}). Were it 0.05 ms, auto's ratios would be: matched error median "
            f"{(df['auto_lsoda_ms'] / lean).median():.0f}x, total {df['auto_lsoda_ms'].sum() / lean.sum():.0f}x; "
            f"same rtol median {(df['lsoda_1e-06_ms'] / lean).median():.0f}x, total "
            f"{df['lsoda_1e-06_ms'].sum() / lean.sum():.0f}x.")


def worst_rows(df: pd.DataFrame, n: int = 12) -> pd.DataFrame:
    w = df.nsmallest(n, "auto_ratio")
    return w[["point", "rho", "shear_rate", "pressure", "regime", "auto_ms", "rodas_ms", "auto_err",
              "auto_matched_rtol", "auto_lsoda_ms", "auto_ratio", "auto_dop853_steps", "auto_rodas_steps",
              "auto_switches"]]


def report(info: dict, df: pd.DataFrame, every: int, repeat: int, ref_cpu: float, wall: float) -> str:
    ratios = ratio_rows(df)
    lines = [
        "# The held-out STZ grid (429 points) against scipy's LSODA",
        "",
        f"Run: `python benchmarks/bench_grid.py{f' --every {every}' if every > 1 else ''}` "
        f"({len(df)} points{f', every {every}th' if every > 1 else ''}; this run took {wall / 60:.1f} min).",
        "",
        "Machine: " + "; ".join(f"{k}: {v}" for k, v in info.items()),
        "",
        "Grid: `experiments/benchmarks/stz-grid-429.yaml` (3 rho x 11 shear rates x 13 pressures, "
        "between Fig. 8's grid nodes; strain 0 to 5; no method named: rtol 1e-6). Ours: "
        f"`triggering.run` of each point's experiment, `outputs: [events, summary]`, `auto` and "
        f"`rodas` named, CPU time best of {repeat} interleaved. LSODA: `solve_ivp` on `_baseline.py`'s "
        "plain-Python right-hand side, rtol " + ", ".join(f"{r:.0e}" for r in LSODA_RTOLS)
        + " (best of 2 under 0.1 s). Errors against scipy-radau at rtol 1e-10 on every point "
        f"(cached; {ref_cpu:.0f} s of CPU to compute). See the script's docstring for the measures.",
        "",
        "## Time ratio LSODA / ours",
        "",
        "At matched error: ours at rtol 1e-6 against LSODA's cheapest rtol with an error at or below "
        "ours (\"lower bounds\": points where no LSODA rtol reached ours, LSODA's 1e-8 time used). "
        "Same rtol: LSODA at 1e-6.",
        "",
        markdown(ratios, index=False),
        "",
        "## Errors (against scipy-radau rtol 1e-10)",
        "",
        markdown(error_rows(df), index=False),
        "",
        "## Where auto's time goes",
        "",
        markdown(auto_rows(df), index=False),
        "",
        fixed_cost_line(df),
        "",
        "The points with the lowest ratio (auto, matched error):",
        "",
        markdown(worst_rows(df), index=False),
        "",
        f"Every point: `{RESULTS_CSV.relative_to(REPO)}`.",
    ]
    return "\n".join(lines) + "\n"


def _write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help=f"every {QUICK_EVERY}th point only")
    ap.add_argument("--every", type=int, default=0, help="every N-th point only (--quick: 7)")
    ap.add_argument("--references", action="store_true", help="only compute the missing references")
    ap.add_argument("--repeat", type=int, default=5, help="passes over ours, best taken (default 5)")
    args = ap.parse_args(argv)
    t_start = time.perf_counter()
    info = machine_info()
    sweep = load_sweep(SPEC)
    points = list(enumerate(sweep.points))
    every = args.every or (QUICK_EVERY if args.quick else 1)
    points = points[::every]
    sources = _sources_hash()
    refs, ref_cpu = {}, 0.0
    for k, (i, p) in enumerate(points):
        refs[i] = reference(p.experiment, sources)
        ref_cpu += refs[i]["cpu_s"]
        if k % 20 == 0:
            progress(f"references: {k + 1}/{len(points)}")
    if args.references:
        return 0
    rows = []
    for k, (i, p) in enumerate(points):
        rows.append(measure_point(i, p.experiment, p.values, refs[i], args.repeat))
        r = rows[-1]
        if k % 10 == 0:
            progress(f"{k + 1}/{len(points)}: point {i} {r['regime']}: auto {r['auto_ms']:.2f} ms, "
                     f"rodas {r['rodas_ms']:.2f} ms, LSODA 1e-6 {r['lsoda_1e-06_ms']:.0f} ms, "
                     f"ratio {r['auto_ratio']:.0f}x")
    df = pd.DataFrame(rows)
    text = report(info, df, every, args.repeat, ref_cpu, time.perf_counter() - t_start)
    print(text)
    if every == 1:
        _write(RESULTS_MD, text)
        _write(RESULTS_CSV, df.to_csv(index=False, float_format="%.4g"))
        progress(f"written to {RESULTS_MD.relative_to(REPO)} and {RESULTS_CSV.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
