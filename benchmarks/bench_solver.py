"""Run time against accuracy: this project's Rodas4 and Radau5 solvers versus scipy.

What is measured
----------------
One scene, the paper's Fig. 3 (Lieou, Elbanna, Langer & Carlson, Phys. Rev.
E 92, 022209 (2015)): frictional angular quartz sand (Sec. V.C parameters)
at p = 60 MPa, sheared at 100/s from strain 0 to 10 (t = 0 .. 0.1 s), from
mu = 1e-4, chi = 0.18, without vibration (rho = 0).  It has 19 slip events.

Two ways of computing it are timed at a ladder of relative tolerances
``rtol`` (``atol = 1e-3 rtol`` throughout, the project's default):

1. ``auto`` (DOP853 switching to Rodas4 where the problem is stiff), ``rodas`` and ``radau5`` -- ``triggering.run(spec)`` with
   ``solver: {method: rodas}`` (or ``radau5``, the compiled Radau IIA) and
   ``outputs: [events, summary]`` (no trajectory stored), measured in the
   same round-robin.  The time is
   that of the whole call, best of N = 5 repeats after one warm-up run, so
   numba compilation and cache loading are excluded.  Every time of ours
   and of the baselines is CPU time (``time.process_time``: the machine is
   shared), except the first-run subprocess's (wall).  Separately, the wall time of a fresh
   ``python -c "import triggering; triggering.run(...)"`` subprocess is
   measured: the first-run cost of a user, with numba's on-disk cache warm.
2. ``Radau``, ``BDF``, ``LSODA`` -- ``scipy.integrate.solve_ivp`` on a plain
   Python right-hand side written from the paper's equations with
   ``math`` only (``_baseline.py``), the way a user without this package would write it:
   chi_hat(q) (the inverse of eq:vft) by ``scipy.optimize.brentq`` at every
   call, and the Jacobian by solve_ivp's default finite differences.  Slip
   events come from solve_ivp ``events=`` (see :func:`baseline_events`).
   The time (integration plus event extraction) is the best of 2-3
   repeats; tolerances whose predicted run time is excessive are skipped
   and reported.

Accuracy is measured against a reference: ``triggering.run`` with
``solver: {method: scipy-radau, rtol: 1e-12}`` (scipy's Radau IIA on the
project's compiled right-hand side and analytic Jacobian -- a different
method from Rodas4), computed once and cached in ``benchmarks/.cache/``.
For every run, events are matched to the reference one by one (k-th with
k-th); reported are

* the max relative error of the slip onset times, and
* the max relative error of the stress drops (peak stress between the end
  of the previous event and the onset, minus the minimum stress between
  the onset and the next onset),

or ``inf`` for both when the number of events differs from the reference.

Outputs: a table of run time, steps and errors; a table of speed ratios
(for each point of ours and each baseline method, the cheapest baseline
run whose onset error is <= our run's onset error, divided by our time);
one line checking the performance targets (those at rtol 1e-6 on rodas; the
Radau ratio's minimum over the points of either method).  All of it is printed
and written to ``benchmarks/results/bench_solver.md`` with machine info.

Usage::

    python benchmarks/bench_solver.py            # full run, ~ 2 min
    python benchmarks/bench_solver.py --quick    # fewer tolerances, ~ 30 s

(plus ~ 15 s once, while the reference is computed and cached).
"""
from __future__ import annotations


import _checkout  # noqa: F401  (first: this checkout's triggering)
import argparse
import datetime
import functools
import hashlib
import json
import math
import os
import platform
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from _baseline import BaselineSolution, Piece, PlainRHS, baseline_events, integrate_piecewise

HERE = Path(__file__).resolve().parent
CACHE_DIR = HERE / ".cache"
RESULTS_FILE = HERE / "results" / "bench_solver.md"

# ---------------------------------------------------------------------------
# The scene
# ---------------------------------------------------------------------------

PRESSURE = 60.0          # MPa
SHEAR_RATE = 100.0       # imposed gdot, 1/s
FINAL_STRAIN = 10.0
T_END = FINAL_STRAIN / SHEAR_RATE   # 0.1 s
MU_INIT, CHI_INIT = 1e-4, 0.18
EVENT_ON, EVENT_OFF = 10.0, 2.0     # event thresholds, multiples of SHEAR_RATE
EXPECTED_EVENTS = 19

REFERENCE_SOLVER = {"method": "scipy-radau", "rtol": 1e-12}

# The plain-Python physics (written from the paper, nothing from
# triggering.model) is in _baseline.py, shared with work_precision.py.

# ---------------------------------------------------------------------------
# Runs
# ---------------------------------------------------------------------------

@dataclass
class Run:
    """One timed integration of the scene."""
    method: str
    rtol: float
    wall_s: float = math.nan       # best over the repeats
    repeats: int = 0
    steps: int | None = None       # accepted steps
    rhs_evals: int | None = None   # incl. Jacobian evaluations (analytic or finite-difference)
    events: pd.DataFrame | None = None
    onset_err: float = math.nan
    drop_err: float = math.nan
    note: str = ""

    @property
    def done(self) -> bool:
        return self.events is not None


def progress(msg: str) -> None:
    """A progress line on stderr (the tables go to stdout)."""
    print(msg, file=sys.stderr, flush=True)


def project_spec(method: str, rtol: float) -> dict:
    """The scene as a triggering spec (events and summary only)."""
    return {
        "name": "bench-fig3-frictional-60MPa",
        "material": "angular-quartz-sand",
        "friction": True,
        "pressure": PRESSURE,
        "initial": {"mu": MU_INIT, "chi": CHI_INIT},
        "loading": [{"shear_rate": SHEAR_RATE, "until_strain": FINAL_STRAIN}],
        "events": {"on": EVENT_ON, "off": EVENT_OFF},
        "solver": {"method": method, "rtol": rtol},
        "outputs": ["events", "summary"],
    }


def best_time(fn, repeats):
    """Call ``fn`` ``repeats(first call's time)`` times in all; return
    (best wall time in s, last result, number of calls)."""
    t0 = time.process_time()
    out = fn()
    best = time.process_time() - t0
    n = repeats(best)
    for _ in range(n - 1):
        t0 = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t0)
    return best, out, n


def best_interleaved(calls: dict, repeats: int) -> dict:
    """Every callable of ``calls`` once (warm-up: numba compilation or cache
    loading), then ``repeats`` round-robin passes over all of them; per key,
    (best wall time in s, the result of that call)."""
    for fn in calls.values():
        fn()
    best = {k: (math.inf, None) for k in calls}
    for _ in range(repeats):
        for k, fn in calls.items():
            t0 = time.process_time()
            out = fn()
            dt = time.process_time() - t0
            if dt < best[k][0]:
                best[k] = (dt, out)
    return best


PROJECT_METHODS = ["auto", "rodas", "radau5"]      # auto: DOP853 switching to Rodas4


def project_run(method: str, rtol: float, wall: float, repeats: int, res) -> Run:
    """A :class:`Run` from a ``triggering.run`` result and its best time."""
    s = res.summary["solver"]
    if res.summary["status"] != "success":
        return Run(method, rtol, wall, repeats, note=res.summary["message"])
    return Run(method, rtol, wall, repeats, steps=s["steps_accepted"],
               rhs_evals=s["rhs_evaluations"], events=res.events,
               note=f"integration alone {1e3 * s['wall_time_s']:.3g} ms")


def sweep_project(rtols: list[float], repeats: int) -> list[Run]:
    """``triggering.run`` with each of PROJECT_METHODS at each rtol, timing
    the whole call (spec parsing, integration, event table).  One warm-up
    run per point (numba compilation or cache loading), then ``repeats``
    round-robin passes over all points; the best time per point is kept.  Round-robin
    spreads the repeats over time, so a burst of load from other users of
    the machine does not spoil all of them."""
    import triggering

    specs = {(m, rtol): project_spec(m, rtol) for m in PROJECT_METHODS for rtol in rtols}
    best = best_interleaved({k: functools.partial(triggering.run, spec)
                             for k, spec in specs.items()}, repeats)
    runs = [project_run(m, rtol, wall, repeats, res) for (m, rtol), (wall, res) in best.items()]
    for r in runs:
        progress(f"  {r.method:6s} rtol={r.rtol:.0e}: {1e3 * r.wall_s:.2f} ms")
    return runs


def first_run_cost(rtol: float = 1e-6, runs: int = 3) -> list[float]:
    """Wall times (s) of fresh ``python -c "import triggering;
    triggering.run(spec)"`` processes, measured from outside: interpreter
    start, imports, loading numba's on-disk cache, one run.  Call after
    :func:`run_project` so the cache exists."""
    code = f"import triggering; triggering.run({project_spec('rodas', rtol)!r})"
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], check=True, cwd=HERE.parent)
        times.append(time.perf_counter() - t0)
    return times


def integrate_baseline(method: str, rtol: float) -> BaselineSolution:
    """solve_ivp on the plain-Python right-hand side of :mod:`_baseline`
    (one piece, rho = 0), finite-difference Jacobian, with the crossings of
    gdot_pl watched that :func:`_baseline.integrate_piecewise` describes."""
    rhs = PlainRHS(PRESSURE, SHEAR_RATE)
    return integrate_piecewise(rhs, method, rtol, [Piece(0.0, T_END)], [MU_INIT, CHI_INIT, 0.0],
                               on=EVENT_ON, off=EVENT_OFF)


def baseline_repeats(first_s: float) -> int:
    """Best of 3 for runs under 2 s, else of 2 (1 only past 20 s)."""
    return 3 if first_s < 2.0 else 2 if first_s < 20.0 else 1


def run_baseline(method: str, rtol: float) -> Run:
    """Time :func:`integrate_baseline` plus :func:`_baseline.baseline_events`
    (the analogue of the whole ``triggering.run`` call), best of 1-3 repeats."""
    def once():
        sol = integrate_baseline(method, rtol)
        return sol, baseline_events(sol.sols, PRESSURE) if sol.status == 0 else None

    wall, (sol, events), n = best_time(once, baseline_repeats)
    if sol.status != 0:
        return Run(method, rtol, wall, n, note=f"solve_ivp failed: {sol.message}")
    return Run(method, rtol, wall, n, steps=sol.steps, rhs_evals=sol.calls, events=events)


# ---------------------------------------------------------------------------
# Reference and errors
# ---------------------------------------------------------------------------

def reference_key() -> str:
    """Cache key: the reference spec (scene + solver) and the source of the
    package's model, so an edit of the physics invalidates the cache."""
    import triggering

    h = hashlib.sha256(json.dumps(project_spec(**REFERENCE_SOLVER), sort_keys=True).encode())
    for src in sorted((Path(triggering.__file__).parent / "model").glob("*.py")):
        h.update(src.read_bytes())
    return h.hexdigest()[:16]


def reference_events() -> tuple[pd.DataFrame, dict]:
    """Events of the reference run (scipy Radau, rtol 1e-12, on the
    project's compiled RHS), from ``benchmarks/.cache/`` or computed and
    cached there (a few tens of seconds).  Returns (events, info)."""
    import triggering

    path = CACHE_DIR / f"reference-{reference_key()}.json"
    if path.exists():
        data = json.loads(path.read_text())
        info = dict(data["info"], cache=f"{path.relative_to(HERE.parent)} (cached)")
        return pd.DataFrame(data["events"]), info
    print(f"computing the reference ({REFERENCE_SOLVER}) ...", file=sys.stderr, flush=True)
    res = triggering.run(project_spec(**REFERENCE_SOLVER))
    if res.summary["status"] != "success":
        raise RuntimeError(f"reference run failed: {res.summary['message']}")
    s = res.summary["solver"]
    info = {"solver": REFERENCE_SOLVER, "wall_s": s["wall_time_s"],
            "steps": s["steps_accepted"], "n_events": len(res.events)}
    CACHE_DIR.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"spec": project_spec(**REFERENCE_SOLVER), "info": info,
                                "events": res.events.to_dict(orient="list")}, indent=1))
    return res.events, dict(info, cache=f"{path.relative_to(HERE.parent)} (computed now)")


def event_errors(events: pd.DataFrame, ref: pd.DataFrame) -> tuple[float, float]:
    """(max relative error of onset times, of stress drops), events matched
    in order; (inf, inf) if the event counts differ."""
    if len(events) != len(ref) or len(ref) == 0:
        return math.inf, math.inf

    def rel(col):
        a, b = events[col].to_numpy(float), ref[col].to_numpy(float)
        return float(np.max(np.abs(a - b) / np.abs(b)))

    return rel("onset_time_s"), rel("stress_drop_MPa")


def score(runs: list[Run], ref: pd.DataFrame) -> None:
    """Fill in the errors of the completed runs."""
    for r in runs:
        if r.done:
            r.onset_err, r.drop_err = event_errors(r.events, ref)


# ---------------------------------------------------------------------------
# Sweeps
# ---------------------------------------------------------------------------

def predicted_time(done: list[Run]) -> float:
    """Next rung's run time extrapolated geometrically from the last two
    rungs (one decade of rtol apart); 0 if fewer than two are known."""
    done = [r for r in done if r.done]
    if len(done) < 2:
        return 0.0
    a, b = done[-2].wall_s, done[-1].wall_s
    return b * max(b / a, 1.0)


def sweep_baselines(methods: list[str], rtols: list[float], optional: list[float],
                    skip_over_s: float, optional_budget_s: float) -> list[Run]:
    """Run every method at every rtol in ``rtols``, then at the ``optional``
    rungs only if the sweep's summed single-run time (measured plus
    predicted) stays within ``optional_budget_s``.  A point whose predicted
    time exceeds ``skip_over_s`` is skipped (recorded with a note)."""
    runs: list[Run] = []
    spent = 0.0

    def mine(m):
        return [r for r in runs if r.method == m]

    for rtol in rtols + optional:
        plan = {m: predicted_time(mine(m)) for m in methods}
        if rtol in optional and spent + sum(plan.values()) > optional_budget_s:
            for m in methods:
                runs.append(Run(m, rtol, note=f"skipped: sweep would exceed {optional_budget_s:.0f} s "
                                              f"(predicted {plan[m]:.1f} s for this point)"))
            continue
        for m in methods:
            if any(r.note.startswith("skipped") for r in mine(m)):
                runs.append(Run(m, rtol, note="skipped: a looser rtol was skipped already"))
                continue
            if plan[m] > skip_over_s:
                runs.append(Run(m, rtol, note=f"skipped: predicted {plan[m]:.0f} s > {skip_over_s:.0f} s"))
                continue
            r = run_baseline(m, rtol)
            runs.append(r)
            spent += r.wall_s
            progress(f"  {m:6s} rtol={rtol:.0e}: {r.wall_s:.2f} s (best of {r.repeats}) {r.note}")
    return runs


# ---------------------------------------------------------------------------
# Comparison
# ---------------------------------------------------------------------------

def cheapest_within(baselines: list[Run], error: float) -> Run | None:
    """The fastest completed baseline run whose onset error is finite (event
    count right) and <= ``error``."""
    ok = [b for b in baselines if b.done and math.isfinite(b.onset_err) and b.onset_err <= error]
    return min(ok, key=lambda b: b.wall_s) if ok else None


def speed_ratios(ours: list[Run], baselines: list[Run], methods: list[str]) -> list[dict]:
    """For each of our runs and each method: the pairing of
    :func:`cheapest_within` and the time ratio baseline/ours."""
    rows = []
    for r in ours:
        row = {"ours": r}
        for m in methods:
            ok = r.done and math.isfinite(r.onset_err)
            b = cheapest_within([x for x in baselines if x.method == m], r.onset_err) if ok else None
            row[m] = (b, b.wall_s / r.wall_s) if b else None
        rows.append(row)
    return rows


@dataclass
class Targets:
    """rodas at rtol 1e-6 <= 10 ms; >= 300x faster than Radau at equal or
    smaller onset error (judged at the rodas rtol 1e-6 point); first run in
    a fresh process < 2 s (best of the subprocess runs)."""
    rodas_1e6_ms: float
    radau_ratio: float | None          # at the rodas rtol = 1e-6 point
    radau_ratio_min: float | None      # over all paired points of ours
    first_run_s: float

    def line(self) -> str:
        def verdict(ok):
            return "PASS" if ok else "FAIL"
        rr = ("not reached" if self.radau_ratio is None else f"{self.radau_ratio:.0f}x")
        rmin = ("" if self.radau_ratio_min is None
                else f"; min over all paired points of {'/'.join(PROJECT_METHODS)} "
                f"{self.radau_ratio_min:.0f}x")
        return (f"Targets: rodas at rtol 1e-6 = {self.rodas_1e6_ms:.2f} ms <= 10 ms: "
                f"{verdict(self.rodas_1e6_ms <= 10)} | Radau time / rodas time at equal or smaller "
                f"onset error, rodas rtol 1e-6 = {rr} >= 300x: "
                f"{verdict(self.radau_ratio is not None and self.radau_ratio >= 300)}{rmin} | "
                f"first-run subprocess = {self.first_run_s:.2f} s < 2 s: "
                f"{verdict(self.first_run_s < 2)}")


def targets(ratios: list[dict], first_run: list[float]) -> Targets:
    """The three performance targets, from the speed ratios and first-run times."""
    at6 = next(row for row in ratios
               if row["ours"].method == "rodas" and math.isclose(row["ours"].rtol, 1e-6))
    radau = [row["Radau"][1] for row in ratios if row.get("Radau")]
    return Targets(rodas_1e6_ms=1e3 * at6["ours"].wall_s,
                   radau_ratio=at6["Radau"][1] if at6.get("Radau") else None,
                   radau_ratio_min=min(radau) if radau else None,
                   first_run_s=min(first_run))


def physics_check(baselines: list[Run], tol: float = 1e-6) -> str:
    """Does the plain-Python RHS reproduce the reference (computed on the
    project's RHS) at the tightest baseline tolerance reached?"""
    done = [b for b in baselines if b.done]
    if not done:
        return "Physics check: no baseline run completed."
    tight = min(b.rtol for b in done)
    best = min((b for b in done if b.rtol == tight), key=lambda b: max(b.onset_err, b.drop_err))
    worst = max(best.onset_err, best.drop_err)
    verdict = "agrees" if worst <= tol else "DISAGREES"
    return (f"Physics check: plain-Python RHS ({best.method}, rtol {tight:.0e}) vs reference: "
            f"onset error {best.onset_err:.1e}, stress-drop error {best.drop_err:.1e} -> "
            f"{verdict} (threshold {tol:.0e}).")


# ---------------------------------------------------------------------------
# Report
# ---------------------------------------------------------------------------

def fmt_err(x: float) -> str:
    return "n/a" if math.isnan(x) else "inf" if math.isinf(x) else f"{x:.2e}"


def fmt_ms(s: float) -> str:
    ms = 1e3 * s
    return f"{ms:.3g}" if ms < 1000 else f"{ms:.0f}"


def runs_table(runs: list[Run], extra=(), note=lambda r: r.note) -> str:
    """One row a run; ``extra``: (header, cell function) columns placed
    before the note, ``note``: the note of a completed run."""
    heads = ["method", "rtol", "wall time (ms)", "best of", "steps", "RHS evals", "events",
             "onset-time rel. error", "stress-drop rel. error", *(h for h, _ in extra), "note"]
    lines = ["| " + " | ".join(heads) + " |", "|---|---|" + "---:|" * (len(heads) - 3) + "---|"]
    for r in runs:
        if r.done:
            cells = [r.method, f"{r.rtol:.0e}", fmt_ms(r.wall_s), r.repeats, r.steps, r.rhs_evals,
                     len(r.events), fmt_err(r.onset_err), fmt_err(r.drop_err),
                     *(cell(r) for _, cell in extra), note(r)]
        else:
            wall = fmt_ms(r.wall_s) if math.isfinite(r.wall_s) else "-"
            cells = [r.method, f"{r.rtol:.0e}", wall, *["-"] * (len(heads) - 4), r.note]
        lines.append("| " + " | ".join(str(c) for c in cells) + " |")
    return "\n".join(lines)


def ratios_table(ratios: list[dict], methods: list[str]) -> str:
    head = "| ours | rtol | onset error | time (ms) | " + " | ".join(
        f"{m} / ours" for m in methods) + " |"
    lines = [head, "|---|---|---:|---:|" + "---|" * len(methods)]
    for row in ratios:
        r = row["ours"]
        cells = []
        for m in methods:
            pair = row[m]
            cells.append("not reached" if pair is None else
                         f"{pair[1]:.0f}x ({m} rtol {pair[0].rtol:.0e}, {fmt_ms(pair[0].wall_s)} ms)")
        lines.append(f"| {r.method} | {r.rtol:.0e} | {fmt_err(r.onset_err)} | {fmt_ms(r.wall_s)} | "
                     + " | ".join(cells) + " |")
    return "\n".join(lines)


PAIRING_RULE = ("Pairing rule: for each point of ours, the cheapest run of the baseline method whose "
                "onset-time rel. error is <= our point's onset-time rel. error (and whose event "
                "count matches the reference); ratio = that run's wall time / our wall time. "
                "\"not reached\" if no run of that method is accurate enough.")


def publish(text: str, path: Path, *also: Path) -> None:
    """Print the report and write it to ``path`` (``also``: other files
    the run wrote, named in the closing line)."""
    print(text)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    names = " and ".join(str(f.relative_to(HERE.parent)) for f in (path, *also))
    progress(f"written to {names}")


def machine_info() -> dict:
    import numba
    import scipy

    import triggering

    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        commit = subprocess.run(["git", "describe", "--always", "--dirty"], cwd=HERE.parent,
                                capture_output=True, text=True).stdout.strip() or "unknown"
    except OSError:
        commit = "unknown"
    return {
        "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        "cpu": f"{cpu} ({os.cpu_count()} logical CPUs)",
        "load average (1/5/15 min, at start)": " ".join(f"{x:.2f}" for x in os.getloadavg()),
        "python": platform.python_version(),
        "numpy": np.__version__, "scipy": scipy.__version__, "numba": numba.__version__,
        "pandas": pd.__version__, "triggering": f"{triggering.__version__} (git {commit})",
    }


def report(info: dict, ref_info: dict, runs: list[Run], ratio_table: str, first_run: list[float],
           target_line: str, physics_line: str, total_s: float, quick: bool) -> str:
    first = ", ".join(f"{t:.2f}" for t in first_run)
    parts = [
        "# Solver benchmark: run time against error",
        "",
        "Scene: paper Fig. 3 -- frictional angular quartz sand (Sec. V.C), p = 60 MPa, "
        "shear rate 100/s, strain 0..10 (t = 0..0.1 s), mu0 = 1e-4, chi0 = 0.18, rho = 0. "
        f"atol = 1e-3 rtol. {'Quick run (--quick).' if quick else 'Full run.'}",
        "",
        "Machine: " + "; ".join(f"{k}: {v}" for k, v in info.items()),
        "",
        f"Reference: triggering.run with solver {ref_info['solver']} ({ref_info['n_events']} events, "
        f"{ref_info['steps']} steps, {ref_info['wall_s']:.1f} s when computed); {ref_info['cache']}.",
        "",
        "rodas, radau5: triggering.run(spec) (whole call), best of N after a warm-up, round-robin. "
        "Radau/BDF/LSODA: solve_ivp on a plain-Python RHS with brentq chi_hat and "
        "finite-difference Jacobian, plus event extraction; steps = accepted steps; "
        "RHS evals include Jacobian evaluations.",
        "",
        runs_table(runs),
        "",
        PAIRING_RULE,
        "",
        ratio_table,
        "",
        f"First-run cost (fresh `python -c 'import triggering; triggering.run(spec)'`, rtol 1e-6, "
        f"numba cache warm), wall times of separate processes: {first} s (best {min(first_run):.2f} s).",
        "",
        target_line,
        "",
        physics_line,
        "",
        f"Total benchmark time: {total_s:.0f} s.",
    ]
    return "\n".join(parts) + "\n"


# ---------------------------------------------------------------------------
# Main
# ---------------------------------------------------------------------------

@dataclass
class Plan:
    rodas_rtols: list[float]
    rodas_repeats: int
    baseline_rtols: list[float]
    baseline_optional: list[float] = field(default_factory=list)
    first_runs: int = 3
    methods: list[str] = field(default_factory=lambda: ["Radau", "BDF", "LSODA"])
    skip_over_s: float = 30.0          # per baseline point, predicted
    optional_budget_s: float = 60.0    # summed baseline single-run time incl. optional rungs


FULL = Plan(rodas_rtols=[10.0 ** -k for k in range(4, 11)], rodas_repeats=5,
            baseline_rtols=[10.0 ** -k for k in range(4, 9)], baseline_optional=[1e-9])
QUICK = Plan(rodas_rtols=[1e-4, 1e-6, 1e-8], rodas_repeats=5,
             baseline_rtols=[1e-4, 1e-6], first_runs=2)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer tolerances (~1 min)")
    args = ap.parse_args(argv)
    plan = QUICK if args.quick else FULL
    t_start = time.perf_counter()
    info = machine_info()

    ref, ref_info = reference_events()
    if len(ref) != EXPECTED_EVENTS:
        progress(f"warning: the reference has {len(ref)} events, expected {EXPECTED_EVENTS}")
    progress(f"project solvers ({', '.join(PROJECT_METHODS)}):")
    ours = sweep_project(plan.rodas_rtols, plan.rodas_repeats)
    first_run = first_run_cost(runs=plan.first_runs)
    progress(f"  first-run subprocess: {', '.join(f'{t:.2f}' for t in first_run)} s")
    progress("plain-Python baselines (solve_ivp):")
    baselines = sweep_baselines(plan.methods, plan.baseline_rtols, plan.baseline_optional,
                                plan.skip_over_s, plan.optional_budget_s)
    score(ours + baselines, ref)

    ratios = speed_ratios(ours, baselines, plan.methods)
    target_line = targets(ratios, first_run).line()
    physics_line = physics_check(baselines)
    text = report(info, ref_info, ours + baselines, ratios_table(ratios, plan.methods), first_run,
                  target_line, physics_line, time.perf_counter() - t_start, args.quick)
    publish(text, RESULTS_FILE)
    return 0


if __name__ == "__main__":
    sys.exit(main())
