"""Work-precision: run time against error on four scenes (issue 6).

Scenes (frictional angular quartz sand of Sec. V.C unless noted; initial
mu = 1e-4, chi = 0.18; Lieou, Elbanna, Langer & Carlson, PRE 92, 022209
(2015)):

1. ``fig3`` -- Fig. 3 stick-slip: p = 60 MPa, 100/s, strain 0..10, no
   vibration (19 slip events);
2. ``fig6`` -- Fig. 6: p = 50 MPa, 240/s, strain 0..10, vibration window
   rho = 5e-4, chi_tilde = 0.18 for 6 < strain < 8;
3. ``record`` -- ``experiments/seismic/knet-akt013-50MPa.yaml`` as shipped
   (the K-NET record BO.AKT013..EW as rho(t), 5,900 samples from strain 6);
4. ``steady`` -- frictionless grains (``friction: false``), 60 MPa, 100/s,
   strain 0..10: one event (the first yield), then steady sliding;

and the two rate-and-state scenes of ``bench_rate_state.py`` (``--scenes
rate-and-state``), run, scored and reported by its functions (its
baselines and references; see its docstring), as two more panels and a
section of their own:

5. the velocity step of rsfmodel's test (error: max |mu - mu_ref| at t =
   0..40 s; baselines LSODA as rsfmodel runs it, and with a lean
   right-hand side);
6. stick-slip below K_c with radiation damping (``rsf-stick-slip.yaml`` to
   t = 1000 s; error: max relative error of onsets, recurrences and stress
   drops; baselines Radau, BDF, LSODA).

Methods, every rtol from 1e-3 to 1e-10 (one a decade; ``--quick``: 1e-4,
1e-6, 1e-8), atol = 1e-3 rtol, all measured in the same run:

* ``auto`` (DOP853, and Rodas4 where the problem is stiff),
  ``rodas`` (Rodas4), ``rodas5p`` and ``radau5`` (the compiled Radau IIA
  of order 5) -- ``triggering.run(spec)`` with
  ``outputs: [events, summary]``, the whole call timed, best of N
  round-robin passes over all (method, rtol) of the scene after one
  warm-up run each (compilation and cache loading excluded).  The call
  returns the event catalog as numpy columns; the pandas DataFrame
  ``.events`` is built on first access, after the timing (its cost is
  printed per scene: ~0.2 ms, as much as the whole steady-scene run);
* ``Radau``, ``BDF``, ``LSODA`` -- ``solve_ivp`` on the plain-Python RHS of
  ``_baseline.py`` (brentq chi_hat, finite-difference Jacobian) plus event
  extraction, best of 1-2.  The forcing is integrated piece by piece: a
  fresh ``solve_ivp`` call at every breakpoint of the package's schedule
  (``build_schedule(exp).table.t_edges``: the window's edges; every sample
  of the record), the state carried over.  On each piece rho is linear in
  t (constant for the window); its end values come from
  ``build_schedule(exp).rho_at`` -- the same intensity samples the package
  integrates -- evaluated once per piece before the run, so the Python
  RHS itself does no numpy/numba call for rho.  A point whose time,
  extrapolated from the two looser rungs, exceeds ~30 s is skipped (and
  so is everything tighter); the table says so.

Errors against a reference: ``triggering.run`` with ``scipy-radau`` (scipy's
Radau IIA on the package's compiled RHS and analytic Jacobian) at rtol
1e-12, cached in ``benchmarks/.cache/`` under a key made of the scene (the
experiment as run, and the bytes of any record file) and a hash of the
package's sources.  Three measures: slip onset times (max relative error,
events matched one to one, ``inf`` if the count differs), stress drops (max
relative, ``inf`` likewise) and the final state (max relative over mu, chi
and plastic strain).  For the steady scene the level analysis uses the
final-state measure (its one event is scored too); elsewhere the onset
measure.

Outputs: per scene, the table of runs; per scene and error level (1e-4,
1e-8), the cheapest run of each method that reaches it and the time ratios
(baseline / ours); PASS/FAIL against the issue's targets (>= 300x Radau,
>= 20x LSODA, using the fastest of rodas/rodas5p/radau5); what skipping unneeded
work saves (best of N, interleaved): (a) no trajectory, outputs [events,
summary] vs [trajectory, events, summary]; (b) no vibration terms at rho =
0, against a window of rho = 1e-300 over the whole run (falling back to
1e-250 if the package fails on it; the same events required within rtol); (c)
stopping once the regime is certain, outputs [regime, summary] (measured if
the package has it, else "not implemented yet (issue 4)"); (d) branching
the Fig. 6 pair (vibration on/off) at strain 6 with
``Integration.branch`` against two integrations (likewise); the
diagram
``benchmarks/results/work_precision.png``; everything in
``benchmarks/results/work_precision.md`` with machine info.

Usage::

    python benchmarks/work_precision.py            # full run, ~ 10 min
    python benchmarks/work_precision.py --quick    # 3 tolerances, ~ 2 min

(plus a few minutes once, while the references are computed and cached).
"""
from __future__ import annotations


import _checkout  # noqa: F401  (first: this checkout's triggering)
import argparse
import dataclasses
import functools
import hashlib
import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

import bench_rate_state
import triggering
from triggering.experiment.load import from_dict, load
from triggering.experiment.schedule import build_schedule
from triggering.experiment.spec import Experiment, SolverOptions, WaveformPulse
from triggering.model.parameters import Material

from _baseline import CHI_TILDE_OFF, Piece, PlainRHS, baseline_events, integrate_piecewise
from bench_solver import (Run, best_interleaved, best_time, event_errors, fmt_err, fmt_ms,
                          machine_info, predicted_time, progress, publish)
from bench_solver import runs_table as bench_runs_table

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
CACHE_DIR = HERE / ".cache"
RESULTS_MD = HERE / "results" / "work_precision.md"
RESULTS_PNG = HERE / "results" / "work_precision.png"

REFERENCE = SolverOptions(method="scipy-radau", rtol=1e-12)
PROJECT_METHODS = ["auto", "rodas", "rodas5p", "radau5"]     # auto: DOP853 switching to Rodas4
BASELINE_METHODS = ["Radau", "BDF", "LSODA"]
LEVELS = [1e-4, 1e-8]
RATE_STATE = "rate-and-state"          # the --scenes key of the two rate-and-state scenes
VS_METHODS = ["auto", "dop853", "rodas5p", "rodas", "radau5"]     # the velocity step is smooth: dop853 too
SS_METHODS = ["auto", "rodas", "rodas5p", "radau5"]
SS_LEVELS = [1e-4, 1e-6]
TARGETS = {"Radau": 300.0, "LSODA": 20.0}      # issue 6: at equal error, ours >= N x faster
ONLY_EVENTS = ("events", "summary")
# (b) of the skip measurements: a window this weak is zero in effect but takes
# the vibration code path; the larger values are fallbacks if the package fails
TINY_RHOS = [1e-300, 1e-250]
REPEAT_UNDER_S = 2.0     # baselines: a second run (best of 2) only below this time
STATE_KEYS = ("mu", "chi", "plastic_strain")


# ---------------------------------------------------------------------------
# Scenes
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class Scene:
    key: str
    title: str
    exp: Experiment
    steady: bool = False      # score the level analysis on the final state

    @property
    def measure(self) -> str:
        return "final" if self.steady else "onset"


def _spec(name: str, pressure: float, rate: float, friction: bool = True, vibration=()) -> Experiment:
    return from_dict({"name": name, "material": "angular-quartz-sand", "friction": friction,
                      "pressure": pressure, "initial": {"mu": 1e-4, "chi": 0.18},
                      "loading": [{"shear_rate": rate, "until_strain": 10}],
                      "vibration": list(vibration)})


def scenes() -> list[Scene]:
    window = {"kind": "window", "rho": 5.0e-4, "chi_tilde": 0.18, "start_strain": 6, "end_strain": 8}
    return [
        Scene("fig3", "Fig. 3 stick-slip: 60 MPa, 100/s, no vibration",
              _spec("wp-fig3-60MPa", 60, 100)),
        Scene("fig6", "Fig. 6: 50 MPa, 240/s, window rho 5e-4 for 6 < strain < 8",
              _spec("wp-fig6-50MPa", 50, 240, vibration=[window])),
        Scene("record", "K-NET AKT013 record: 50 MPa, 240/s (knet-akt013-50MPa.yaml)",
              load(REPO / "experiments" / "seismic" / "knet-akt013-50MPa.yaml")),
        Scene("steady", "steady sliding: frictionless, 60 MPa, 100/s",
              _spec("wp-steady-frictionless-60MPa", 60, 100, friction=False), steady=True),
    ]


def as_run(exp: Experiment, method: str, rtol: float, outputs=ONLY_EVENTS) -> Experiment:
    return dataclasses.replace(exp, solver=SolverOptions(method=method, rtol=rtol), outputs=outputs)


# ---------------------------------------------------------------------------
# Reference
# ---------------------------------------------------------------------------

@dataclass
class Reference:
    events: pd.DataFrame
    final: np.ndarray
    info: dict


def source_hash() -> str:
    h = hashlib.sha256()
    root = Path(triggering.__file__).parent
    for src in sorted(root.rglob("*.py")):
        h.update(str(src.relative_to(root)).encode())
        h.update(src.read_bytes())
    return h.hexdigest()[:16]


def reference_key(scene: Scene) -> str:
    h = hashlib.sha256(repr(as_run(scene.exp, REFERENCE.method, REFERENCE.rtol)).encode())
    for v in scene.exp.vibration:
        if isinstance(v, WaveformPulse):
            h.update(Path(v.file).read_bytes())
    h.update(source_hash().encode())
    return f"wp-{scene.key}-{h.hexdigest()[:16]}"


def reference(scene: Scene) -> Reference:
    path = CACHE_DIR / f"{reference_key(scene)}.json"
    if path.exists():
        data = json.loads(path.read_text())
        info = dict(data["info"], cache=f"{path.relative_to(REPO)} (cached)")
        return Reference(pd.DataFrame(data["events"]), np.array(data["final"]), info)
    progress(f"computing the reference of {scene.key} (scipy-radau, rtol 1e-12) ...")
    res = triggering.run(as_run(scene.exp, REFERENCE.method, REFERENCE.rtol))
    if res.summary["status"] != "success":
        raise RuntimeError(f"reference run of {scene.key} failed: {res.summary['message']}")
    s = res.summary["solver"]
    final = [res.summary["final_state"][k] for k in STATE_KEYS]
    info = {"wall_s": s["wall_time_s"], "steps": s["steps_accepted"], "n_events": len(res.events)}
    CACHE_DIR.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"scene": scene.key, "info": info, "final": final,
                                "events": res.events.to_dict(orient="list")}, indent=1))
    return Reference(res.events, np.array(final), dict(info, cache=f"{path.relative_to(REPO)} (computed now)"))


# ---------------------------------------------------------------------------
# Runs
# ---------------------------------------------------------------------------

@dataclass
class Point(Run):
    """A :class:`bench_solver.Run` with the final state and its error."""
    final: np.ndarray | None = None
    final_err: float = math.nan
    integration_s: float = math.nan   # project runs: the integrator alone

    def error(self, measure: str) -> float:
        return self.final_err if measure == "final" else self.onset_err

    def score(self, ref: Reference) -> None:
        if self.done:
            self.onset_err, self.drop_err = event_errors(self.events, ref.events)
            self.final_err = float(np.max(np.abs(self.final - ref.final) / np.abs(ref.final)))


def project_point(method: str, rtol: float, wall: float, repeats: int, res) -> Point:
    s = res.summary["solver"]
    if res.summary["status"] != "success":
        return Point(method, rtol, wall, repeats, note=res.summary["message"])
    return Point(method, rtol, wall, repeats, steps=s["steps_accepted"], rhs_evals=s["rhs_evaluations"],
                 events=res.events, final=np.array([res.summary["final_state"][k] for k in STATE_KEYS]),
                 integration_s=s["wall_time_s"])


def timed_round_robin(specs: dict, repeats: int) -> dict:
    """:func:`bench_solver.best_interleaved` of ``triggering.run`` on each
    spec.  Interleaving spreads each key's repeats over the whole
    measurement, so a burst of load from other users of the machine spoils
    at most one of them."""
    return best_interleaved({k: functools.partial(triggering.run, spec) for k, spec in specs.items()},
                            repeats)


def sweep_project(scene: Scene, rtols: list[float], repeats: int) -> list[Point]:
    specs = {(m, r): as_run(scene.exp, m, r) for m in PROJECT_METHODS for r in rtols}
    best = timed_round_robin(specs, repeats)
    points = [project_point(m, r, wall, repeats, res) for (m, r), (wall, res) in best.items()]
    for p in points:
        progress(f"  {p.method:7s} rtol={p.rtol:.0e}: {1e3 * p.wall_s:8.2f} ms, {p.steps} steps")
    return points


@dataclass
class BaselineScene:
    """A scene as the plain-Python baseline integrates it."""
    pressure: float
    shear_rate: float
    xi0: float
    pieces: list[Piece]
    y0: list[float]
    on: float
    off: float


def baseline_scene(exp: Experiment) -> BaselineScene:
    """The scene's parameters and its pieces between the package's
    breakpoints, rho linear on each (from ``rho_at`` at 1/4 and 3/4 of the
    piece, so a breakpoint's own one-sided value is never used)."""
    if len(exp.loading) != 1 or exp.loading[0].rate_end is not None:
        raise ValueError(f"{exp.name}: the baseline handles one constant-rate loading segment")
    if exp.material.replace(xi0=Material().xi0) != Material():
        raise ValueError(f"{exp.name}: the baseline has the Sec. V.C parameters only (xi0 may differ)")
    if len(exp.vibration) > 1:
        raise ValueError(f"{exp.name}: the baseline handles at most one vibration entry")
    chi_tilde = exp.vibration[0].chi_tilde if exp.vibration else CHI_TILDE_OFF
    sched = build_schedule(exp)
    edges = sched.table.t_edges
    a, b = edges[:-1], edges[1:]
    d = b - a
    r1, r3 = sched.rho_at(a + 0.25 * d), sched.rho_at(a + 0.75 * d)
    slope = (r3 - r1) / (0.5 * d)
    rho_a = r1 - 0.25 * d * slope
    pieces = [Piece(float(a[i]), float(b[i]), float(max(rho_a[i], 0.0)), float(slope[i]), chi_tilde)
              for i in range(len(a))]
    return BaselineScene(exp.pressure, exp.loading[0].rate, exp.material.xi0, pieces,
                         [exp.initial.mu, exp.initial.chi, 0.0], exp.events.on, exp.events.off)


def run_baseline(bs: BaselineScene, method: str, rtol: float, best_of: int) -> Point:
    def once():
        rhs = PlainRHS(bs.pressure, bs.shear_rate, bs.xi0)
        sol = integrate_piecewise(rhs, method, rtol, bs.pieces, bs.y0, on=bs.on, off=bs.off)
        return sol, baseline_events(sol.sols, bs.pressure) if sol.status == 0 else None

    # a second repeat only for runs short enough to afford it
    wall, (sol, events), n = best_time(once, lambda first: best_of if first < REPEAT_UNDER_S else 1)
    if sol.status != 0:
        return Point(method, rtol, wall, n, note=f"solve_ivp failed {sol.message}")
    return Point(method, rtol, wall, n, steps=sol.steps, rhs_evals=sol.calls, events=events,
                 final=np.array(sol.y_end))


def sweep_baselines(bs: BaselineScene, methods: list[str], rtols: list[float], best_of: int,
                    skip_over_s: float) -> list[Point]:
    """Loose to tight, method by method in turn; a point whose predicted
    single-run time exceeds ``skip_over_s`` is skipped with every tighter one."""
    points: list[Point] = []
    skipped: dict[str, str] = {}
    for rtol in rtols:
        for m in methods:
            if m in skipped:
                points.append(Point(m, rtol, note=skipped[m]))
                continue
            plan = predicted_time([p for p in points if p.method == m])
            if plan > skip_over_s:
                note = f"skipped: predicted {plan:.0f} s > {skip_over_s:.0f} s"
                skipped[m] = f"skipped (rtol {rtol:.0e} was predicted at {plan:.0f} s)"
                points.append(Point(m, rtol, note=note))
                progress(f"  {m:7s} rtol={rtol:.0e}: {note}")
                continue
            p = run_baseline(bs, m, rtol, best_of)
            points.append(p)
            progress(f"  {m:7s} rtol={rtol:.0e}: {p.wall_s:8.2f} s (best of {p.repeats}), "
                     f"{p.steps} steps {p.note}")
    return points


# ---------------------------------------------------------------------------
# Levels, ratios, targets
# ---------------------------------------------------------------------------

def cheapest_reaching(points: list[Point], method: str, level: float, measure: str) -> Point | None:
    ok = [p for p in points if p.method == method and p.done and math.isfinite(p.onset_err)
          and p.error(measure) <= level]
    return min(ok, key=lambda p: p.wall_s) if ok else None


def most_expensive_done(points: list[Point], method: str) -> Point | None:
    done = [p for p in points if p.method == method and p.done]
    return max(done, key=lambda p: p.wall_s) if done else None


@dataclass
class LevelResult:
    scene: Scene
    level: float
    baselines: list[str]      # the baseline methods that were run
    cheapest: dict            # method -> Point | None
    ours: Point | None        # the fastest of PROJECT_METHODS at this level
    ratios: dict = field(default_factory=dict)   # baseline -> {ours-method: ratio or None}
    bounds: dict = field(default_factory=dict)   # baseline -> lower bound on the ratio vs ours, if not reached


def level_results(scene: Scene, points: list[Point]) -> list[LevelResult]:
    out = []
    baselines = [b for b in BASELINE_METHODS if any(p.method == b for p in points)]
    for level in LEVELS:
        cheapest = {m: cheapest_reaching(points, m, level, scene.measure)
                    for m in PROJECT_METHODS + baselines}
        mine = [cheapest[m] for m in PROJECT_METHODS if cheapest[m] is not None]
        lr = LevelResult(scene, level, baselines, cheapest,
                         min(mine, key=lambda p: p.wall_s) if mine else None)
        for b in baselines:
            base = cheapest[b]
            ours = {m: cheapest[m] for m in PROJECT_METHODS}
            ours["best"] = lr.ours
            lr.ratios[b] = {m: base.wall_s / p.wall_s if base and p else None for m, p in ours.items()}
            if base is None and lr.ours is not None:
                # it would take at least as long as its most expensive run that fell short
                worst = most_expensive_done(points, b)
                lr.bounds[b] = worst.wall_s / lr.ours.wall_s if worst else None
        out.append(lr)
    return out


def verdict_line(lr: LevelResult) -> str:
    head = f"{lr.scene.key} @ {lr.scene.measure} error {lr.level:.0e}:"
    if lr.ours is None:
        return f"{head} FAIL (none of {'/'.join(PROJECT_METHODS)} reaches it at any rtol tried)"
    parts, ok_all = [], True
    for b, target in TARGETS.items():
        r = lr.ratios[b].get("best")
        if r is not None:
            ok = r >= target
            parts.append(f"{b}/{lr.ours.method} = {r:.0f}x (target {target:.0f}x) {'PASS' if ok else 'FAIL'}")
        else:
            lb = lr.bounds.get(b)
            ok = lb is not None and lb >= target
            bound = f"> {lb:.0f}x" if lb is not None else "unknown"
            parts.append(f"{b} never reaches it, ratio {bound} (target {target:.0f}x) "
                         f"{'PASS (bound)' if ok else 'n/a'}")
        ok_all &= ok
    ours = f"ours: {lr.ours.method} rtol {lr.ours.rtol:.0e}, {fmt_ms(lr.ours.wall_s)} ms"
    return f"{head} {'PASS' if ok_all else 'FAIL'} -- {'; '.join(parts)} ({ours})"


# ---------------------------------------------------------------------------
# Skip what a scene does not need (Fig. 3 scene)
# ---------------------------------------------------------------------------

def skip_savings(fig3: Scene, rtols: list[float], repeats: int) -> list[str]:
    """(a) no trajectory; (b) no vibration terms at rho = 0, against a
    window of rho = 1e-300 over the whole run (the vibration code path,
    same physics)."""
    notes = []
    for rho in TINY_RHOS:
        vib = _spec(f"{fig3.exp.name}-rho-{rho:.0e}", 60, 100, vibration=[
            {"kind": "window", "rho": rho, "chi_tilde": 0.2, "start_strain": 0, "end_strain": 10}])
        try:
            triggering.run(as_run(vib, "rodas", rtols[0]))
            break
        except Exception as exc:          # the package's failure, reported, not hidden
            notes.append(f"note: the run with a window of rho = {rho:.0e} raised "
                         f"{type(exc).__name__}: {exc}")
    else:
        return notes + ["(b) not measured: every tiny rho failed"]
    specs = {}
    for r in rtols:
        specs[("events", r)] = as_run(fig3.exp, "rodas", r)
        specs[("trajectory", r)] = as_run(fig3.exp, "rodas", r, ("trajectory", "events", "summary"))
        specs[("tiny rho", r)] = as_run(vib, "rodas", r)
    best = timed_round_robin(specs, repeats)
    lines = ["| what is skipped | rodas rtol | without it (ms) | with it (ms) | saved: time ratio | "
             "steps with / without | check |",
             "|---|---|---:|---:|---:|---|---|"]
    for r in rtols:
        t_ev, ev = best[("events", r)]
        t_tr, tr = best[("trajectory", r)]
        t_vb, vb = best[("tiny rho", r)]
        n_rows = len(tr.trajectory) if tr.trajectory is not None else 0
        lines.append(f"| (a) trajectory (outputs [events, summary] vs [trajectory, events, summary]) | "
                     f"{r:.0e} | {fmt_ms(t_ev)} | {fmt_ms(t_tr)} | {t_tr / t_ev:.2f} | "
                     f"{tr.summary['solver']['steps_accepted']} / {ev.summary['solver']['steps_accepted']} | "
                     f"{n_rows} trajectory rows |")
        on, drop = event_errors(vb.events, ev.events)
        # the two take different code paths (no branch switch at the yield
        # kink where rho > 0: other steps), so they agree to the tolerance,
        # not to round-off
        same = on <= r and drop <= r
        lines.append(f"| (b) vibration terms (rho = 0 vs window rho = {rho:.0e}, strain 0-10) | {r:.0e} | "
                     f"{fmt_ms(t_ev)} | {fmt_ms(t_vb)} | {t_vb / t_ev:.2f} | "
                     f"{vb.summary['solver']['steps_accepted']} / {ev.summary['solver']['steps_accepted']} | "
                     f"events {len(vb.events)} vs {len(ev.events)}, max rel. diff onset {fmt_err(on)}, "
                     f"drop {fmt_err(drop)}: {'the same within rtol' if same else 'DIFFERENT beyond rtol'} |")
    lines += early_stop_rows(fig3, rtols, repeats)
    lines += branching_rows(rtols, repeats)
    return lines + ([""] + notes if notes else [])


NOT_YET = "not implemented yet (issue 4)"


def early_stop_rows(fig3: Scene, rtols: list[float], repeats: int) -> list[str]:
    """(c) outputs [regime, summary] (the run stops once the regime is
    certain) against the full run with outputs [events, summary]."""
    try:
        specs = {}
        for r in rtols:
            specs[("full", r)] = as_run(fig3.exp, "rodas", r)
            specs[("regime", r)] = as_run(fig3.exp, "rodas", r, ("regime", "summary"))
        best = timed_round_robin(specs, repeats)
    except Exception as exc:       # no such output (yet), or it fails: say so
        return [f"| (c) stopping once the regime is certain | - | - | - | - | - | {NOT_YET} "
                f"({type(exc).__name__}: {exc}) |"]
    rows = []
    for r in rtols:
        t_full, full = best[("full", r)]
        t_reg, reg = best[("regime", r)]
        sr, sf = reg.summary, full.summary
        rows.append(f"| (c) stopping once the regime is certain (outputs [regime, summary] vs "
                    f"[events, summary]) | {r:.0e} | {fmt_ms(t_reg)} | {fmt_ms(t_full)} | "
                    f"{t_full / t_reg:.2f} | {sf['solver']['steps_accepted']} / "
                    f"{sr['solver']['steps_accepted']} | regime {sr.get('regime')!r} (full run: "
                    f"{sf.get('regime')!r}), stopped at strain {sr['final_strain']:.4g} of 10 |")
    return rows


def branching_rows(rtols: list[float], repeats: int) -> list[str]:
    """(d) the Fig. 6 pair (window rho 5e-4 for 6 < strain < 8, and the same
    without vibration) as two independent integrations, and as one up to
    strain 6 branched there (``Integration.branch`` + ``with_table``:
    a library-level API, there is no spec for paired runs).  Integration
    alone, schedules built beforehand; both tables have a breakpoint at
    strain 6, so the branched pair must equal the independent one exactly."""
    try:
        from triggering.runner import start
        fig6 = next(s for s in scenes() if s.key == "fig6")
        on_exp = fig6.exp
        off_exp = dataclasses.replace(on_exp, vibration=())
        t6 = build_schedule(on_exp).time_at(6.0)
        cases, prefix = {}, {}
        for r in rtols:
            on, off = as_run(on_exp, "rodas", r), as_run(off_exp, "rodas", r)
            s_on, s_off = build_schedule(on), build_schedule(off, extra_times=[t6])
            row = s_on.row_at(t6)
            assert s_off.row_at(t6) == row
            head = start(on, s_on)
            head.advance(row)
            prefix[r] = int(head.output().stats["steps_accepted"])

            def independent(on=on, off=off, s_on=s_on, s_off=s_off):
                a, b = start(on, s_on), start(off, s_off)
                a.advance()
                b.advance()
                return a, b

            def branched(on=on, off=off, s_on=s_on, s_off=s_off, row=row):
                a = start(on, s_on)
                a.advance(row)
                b = a.branch().with_table(s_off.table)
                a.advance()
                b.advance()
                return a, b
            cases[("independent", r)], cases[("branched", r)] = independent, branched
        best = best_interleaved(cases, repeats)
    except Exception as exc:
        return [f"| (d) branching paired runs from a saved state | - | - | - | - | - | {NOT_YET} "
                f"({type(exc).__name__}: {exc}) |"]
    rows = []
    for r in rtols:
        t_ind, (ia, ib) = best[("independent", r)]
        t_br, (ba, bb) = best[("branched", r)]
        same = (np.array_equal(ia.y, ba.y) and np.array_equal(ib.y, bb.y)
                and np.array_equal(ia.log[:ia.nlog], ba.log[:ba.nlog])
                and np.array_equal(ib.log[:ib.nlog], bb.log[:bb.nlog]))
        both = sum(int(i.output().stats["steps_accepted"]) for i in (ia, ib))
        rows.append(f"| (d) branching the Fig. 6 pair (on/off vibration) at strain 6 vs two "
                    f"integrations (integration alone, library API) | {r:.0e} | {fmt_ms(t_br)} | "
                    f"{fmt_ms(t_ind)} | {t_ind / t_br:.2f} | {both} / {both - prefix[r]} | final "
                    f"states and crossing logs {'identical' if same else 'DIFFERENT'} |")
    return rows


# ---------------------------------------------------------------------------
# Report
# ---------------------------------------------------------------------------

def runs_table(points: list[Point]) -> str:
    def note(p):
        return f"integration alone {fmt_ms(p.integration_s)} ms" if math.isfinite(p.integration_s) else p.note

    return bench_runs_table(points, extra=[("final-state rel. error", lambda p: fmt_err(p.final_err))],
                            note=note)


def level_table(lrs: list[LevelResult]) -> str:
    baselines = lrs[0].baselines
    methods = PROJECT_METHODS + baselines
    lines = ["| error level | " + " | ".join(methods) + " | "
             + " | ".join(f"{b}/" + ", /".join(PROJECT_METHODS) + ", /best" for b in baselines) + " |",
             "|---|" + "---|" * (len(methods) + len(baselines))]
    for lr in lrs:
        cells = []
        for m in methods:
            p = lr.cheapest[m]
            cells.append("not reached" if p is None else f"rtol {p.rtol:.0e}, {fmt_ms(p.wall_s)} ms")
        for b in baselines:
            rs = lr.ratios[b]
            cell = ", ".join("-" if rs.get(m) is None else f"{rs[m]:.0f}x" for m in PROJECT_METHODS + ["best"])
            if b in lr.bounds and lr.bounds[b] is not None:
                cell += f" (not reached: > {lr.bounds[b]:.0f}x)"
            cells.append(cell)
        lines.append(f"| {lr.scene.measure} {lr.level:.0e} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def frame_cost(scene: Scene) -> tuple[float, int]:
    """Best time (s) of building the pandas DataFrame of a run's event
    catalog (what ``RunResult.events`` does on first access), and the
    number of events: not in the timed calls, which return the catalog as
    numpy columns."""
    from triggering.analysis.events import as_frame
    res = triggering.run(as_run(scene.exp, "rodas", 1e-6))
    wall, _, _ = best_time(lambda: as_frame(res.event_columns), lambda _: 20)
    return wall, len(res.event_columns["event"])


def scene_section(scene: Scene, ref: Reference, points: list[Point], lrs: list[LevelResult],
                  frame: tuple[float, int]) -> str:
    i = ref.info
    return "\n".join([
        f"## {scene.key}: {scene.title}",
        "",
        f"Reference: scipy-radau rtol 1e-12 on the package's RHS: {i['n_events']} events, "
        f"{i['steps']} steps, {i['wall_s']:.1f} s when computed; {i['cache']}.",
        "",
        f"Not in our times below: the pandas DataFrame of the event catalog (`RunResult.events`, "
        f"built on first access) takes {fmt_ms(frame[0])} ms for this scene's {frame[1]} events "
        f"(16 columns); the catalog itself, as numpy columns (`RunResult.event_columns`), is in them.",
        "",
        runs_table(points),
        "",
        f"Cheapest run of each method reaching the {scene.measure}-error level, and time ratios "
        f"baseline / ours (best = the fastest of {', '.join(PROJECT_METHODS)} there):",
        "",
        level_table(lrs),
        "",
    ] + [verdict_line(lr) for lr in lrs]) + "\n"


@dataclass
class Panel:
    """A panel of the diagram: ``curves`` of (label, [(error, wall ms)],
    dotted), tight to loose; ``levels``: the error levels it is scored at."""
    title: str
    xlabel: str
    curves: list
    levels: tuple = tuple(LEVELS)


STYLES = {"auto": ("k", "*"), "rodas": ("C0", "o"), "rodas5p": ("C1", "s"), "radau5": ("C5", "P"), "dop853": ("C6", "X"),
          "Radau": ("C2", "^"), "BDF": ("C3", "v"), "LSODA": ("C4", "D"),
          "LSODA, rsfmodel's right-hand side": ("C4", "D"), "LSODA, lean math right-hand side": ("C7", "d")}


def scene_panel(scene: Scene, points: list[Point]) -> Panel:
    """An STZ scene's panel: onset error (and, dotted, the final-state error
    of the steady scene); runs with a wrong event count left out."""
    curves = []
    for m in STYLES:
        ps = sorted((p for p in points if p.method == m and p.done and math.isfinite(p.onset_err)
                     and p.onset_err > 0), key=lambda p: p.rtol, reverse=True)
        if ps:
            curves.append((m, [(p.onset_err, 1e3 * p.wall_s) for p in ps], False))
        if scene.steady:
            fs = sorted((p for p in points if p.method == m and p.done and p.final_err > 0),
                        key=lambda p: p.rtol, reverse=True)
            if fs:
                curves.append((m, [(p.final_err, 1e3 * p.wall_s) for p in fs], True))
    return Panel(scene.title, "max rel. error of slip onset times"
                 + (" (dotted: final state)" if scene.steady else ""), curves)


def rate_state_panel(title: str, xlabel: str, rows: list[dict], levels=()) -> Panel:
    """A panel of rows of :mod:`bench_rate_state` (who, rtol, ms, error)."""
    curves = []
    for who in dict.fromkeys(r["who"] for r in rows):
        pts = sorted((r for r in rows if r["who"] == who and math.isfinite(r["error"]) and r["error"] > 0),
                     key=lambda r: r["rtol"], reverse=True)
        if pts:
            curves.append((who, [(r["error"], r["ms"]) for r in pts], False))
    return Panel(title, xlabel, curves, tuple(levels))


def diagram(panels: list[Panel], path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ncol = 2 if len(panels) > 1 else 1
    nrow = math.ceil(len(panels) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(6.0 * ncol, 4.6 * nrow), squeeze=False)
    for ax in axes.flat[len(panels):]:
        ax.set_visible(False)
    for ax, panel in zip(axes.flat, panels):
        for label, pts, dotted in panel.curves:
            color, marker = STYLES.get(label, ("0.5", "."))
            ax.loglog([e for e, _ in pts], [ms for _, ms in pts], marker=marker, color=color,
                      **(dict(linestyle=":", markerfacecolor="none") if dotted else dict(label=label)))
        for level in panel.levels:
            ax.axvline(level, color="0.8", linewidth=0.8, zorder=0)
        ax.set_title(panel.title, fontsize=8)
        ax.set_xlabel(panel.xlabel)
        ax.set_ylabel("wall time (ms)")
        ax.grid(True, which="major", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Work-precision (runs with a wrong event count left out)", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def rate_state(plan: Plan) -> tuple[list[str], list[Panel]]:
    """The two rate-and-state scenes by :mod:`bench_rate_state`'s functions:
    the report's lines (tables, ratios, its targets) and the two panels."""
    progress("rate and state: velocity step (rsfmodel's test)")
    vs = bench_rate_state.velocity_step(plan.vs_rtols, VS_METHODS, plan.vs_repeats)
    progress("rate and state: stick-slip below K_c with radiation damping")
    ss = bench_rate_state.stick_slip(plan.ss_rtols, SS_METHODS, plan.baseline_methods, plan.ss_base_rtols,
                                     plan.ss_repeats, plan.skip_over_s)
    lines, passes = bench_rate_state.report(vs, ss, SS_LEVELS)
    lines = [line.replace("## ", "### ", 1) if line.startswith("## ") else line for line in lines]
    lines.append("")
    lines.append(f"Rate-and-state targets (bench_rate_state.py's, not counted above): {sum(passes)} of "
                 f"{len(passes)} pass.")
    # the velocity step is scored at each baseline's own error (its points)
    panels = [rate_state_panel("rate and state: velocity step (rsfmodel's test), LSODA as rsfmodel runs it",
                               "max |mu - mu_ref| at t = 0..40 s", vs["rows"]),
              rate_state_panel(f"rate and state: stick-slip below K_c, radiation damping "
                               f"({ss['n_events']} events to 1000 s)",
                               "max rel. error of onsets, recurrences, stress drops", ss["rows"], SS_LEVELS)]
    return lines, panels


# ---------------------------------------------------------------------------
# Main
# ---------------------------------------------------------------------------

@dataclass
class Plan:
    rtols: list[float]
    project_repeats: int
    baseline_best_of: int
    skip_over_s: float = 30.0
    skip_rtols: list[float] = field(default_factory=lambda: [1e-6, 1e-8])
    skip_repeats: int = 7
    baseline_methods: list[str] = field(default_factory=lambda: list(BASELINE_METHODS))
    # rate and state (bench_rate_state.py's full and --quick choices)
    vs_rtols: list[float] = field(default_factory=lambda: [10.0 ** -k for k in range(5, 13)] + [3e-11])
    vs_repeats: int = 20
    ss_rtols: list[float] = field(default_factory=lambda: [10.0 ** -k for k in range(4, 11)])
    ss_base_rtols: list[float] = field(default_factory=lambda: [10.0 ** -k for k in range(4, 10)])
    ss_repeats: int = 5


FULL = Plan(rtols=[10.0 ** -k for k in range(3, 11)], project_repeats=5, baseline_best_of=2)
QUICK = Plan(rtols=[1e-4, 1e-6, 1e-8], project_repeats=3, baseline_best_of=1, skip_over_s=20.0,
             skip_rtols=[1e-6], skip_repeats=5, baseline_methods=["Radau", "LSODA"],
             vs_rtols=[1e-8, 1e-10, 1e-11], vs_repeats=5, ss_rtols=[1e-5, 1e-7], ss_base_rtols=[1e-5, 1e-7],
             ss_repeats=3)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="3 tolerances, best of 1 for the baselines (~2 min)")
    ap.add_argument("--scenes", nargs="*",
                    help=f"only these scenes (fig3 fig6 record steady {RATE_STATE})")
    args = ap.parse_args(argv)
    plan = QUICK if args.quick else FULL
    t_start = time.perf_counter()
    info = machine_info()
    chosen = [s for s in scenes() if not args.scenes or s.key in args.scenes]

    sections, results, verdicts = [], [], []
    for scene in chosen:
        progress(f"{scene.key}: {scene.title}")
        ref = reference(scene)
        points = sweep_project(scene, plan.rtols, plan.project_repeats)
        points += sweep_baselines(baseline_scene(scene.exp), plan.baseline_methods, plan.rtols,
                                  plan.baseline_best_of, plan.skip_over_s)
        for p in points:
            p.score(ref)
        lrs = level_results(scene, points)
        sections.append(scene_section(scene, ref, points, lrs, frame_cost(scene)))
        verdicts += [verdict_line(lr) for lr in lrs]
        results.append((scene, points))

    skip_lines = []
    fig3 = next((s for s in chosen if s.key == "fig3"), None)
    if fig3 is not None:
        progress("skip what a scene does not need (fig3)")
        skip_lines = skip_savings(fig3, plan.skip_rtols, plan.skip_repeats)
    rs_lines, rs_panels = rate_state(plan) if not args.scenes or RATE_STATE in args.scenes else ([], [])
    diagram([scene_panel(scene, points) for scene, points in results] + rs_panels, RESULTS_PNG)
    total = time.perf_counter() - t_start

    text = "\n".join([
        "# Work-precision: run time against error",
        "",
        f"{'Quick run (--quick)' if args.quick else 'Full run'}: `python benchmarks/work_precision.py"
        f"{' --quick' if args.quick else ''}`. atol = 1e-3 rtol everywhere.",
        "",
        "Machine: " + "; ".join(f"{k}: {v}" for k, v in info.items()),
        "",
        "auto (DOP853, Rodas4 where stiff), rodas (Rodas4), rodas5p, radau5 (compiled Radau IIA): `triggering.run(spec)` with outputs [events, summary], whole call "
        "(the event catalog as numpy columns; its pandas DataFrame, built on first access, not timed: see each scene), "
        f"best of {plan.project_repeats} round-robin passes after a warm-up. Radau/BDF/LSODA: "
        "`solve_ivp` on the plain-Python RHS of `_baseline.py` (brentq chi_hat, finite-difference "
        f"Jacobian), restarted at every breakpoint of the package's schedule, plus event extraction, "
        f"best of 1-{plan.baseline_best_of} (2 only for runs under {REPEAT_UNDER_S:.0f} s); points predicted over "
        f"{plan.skip_over_s:.0f} s skipped. Errors: max relative, against scipy-radau rtol 1e-12 on the "
        "package's RHS; onset and stress-drop errors are inf when the event count differs. "
        "Levels: onset-time error, final-state error for the steady scene. Ratio \"> Nx\": the baseline "
        "never reached the level; N is its most expensive run that fell short, over ours.",
        "",
    ] + sections + [
        "## Targets (at equal error: >= 300x faster than Radau, >= 20x faster than LSODA; "
        f"ours = the fastest of {'/'.join(PROJECT_METHODS)})",
        "",
    ] + verdicts + [
        "",
        "## Skip what a scene does not need (Fig. 3 scene, rodas; (d) on the Fig. 6 pair)",
        "",
    ] + (skip_lines or ["(fig3 not run)"]) + [
        "",
        "## Rate and state (the scenes, baselines and references of bench_rate_state.py)",
        "",
        "Ours: `triggering.run` of the spec, whole call, best of round-robin passes (velocity step: "
        f"{plan.vs_repeats}, stick-slip: {plan.ss_repeats}); baselines in the same run.",
        "",
    ] + (rs_lines or [f"({RATE_STATE} not run)"]) + [
        "",
        f"Diagram: {RESULTS_PNG.relative_to(REPO)}.",
        "",
        f"Total run time: {total:.0f} s.",
    ]) + "\n"
    publish(text, RESULTS_MD, RESULTS_PNG)
    return 0


if __name__ == "__main__":
    sys.exit(main())
