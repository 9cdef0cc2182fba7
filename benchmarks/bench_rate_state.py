"""Time against error for the rate-and-state law, the baselines measured in
the same run.

Two scenes:

* **velocity step** (rsfmodel's published test, ``tests/rsf_tests.py``:
  aging law, a = 0.005, b = 0.01, Dc = 10 um, k = 1e-3/um, the load point
  1 -> 10 um/s at t = 10 s): the error is the largest |mu - mu_ref| at
  t = 0, 1, ..., 40 s.  Baselines: what rsfmodel itself does -- LSODA (it
  calls odeint) at its default rtol = atol = 1e-12, in its units (um, s),
  across the step, with a plain Python right-hand side built as rsfmodel's
  is (the state written into a model object and its state-relation objects
  at every call, numpy functions on scalars, the load-point velocity looked
  up in the time table by a boolean mask) -- and the same with a lean
  ``math`` right-hand side (so the ratio does not rest on a slow baseline).
* **stick-slip** (experiments/rate-and-state/rsf-stick-slip.yaml to t = 1000 s:
  four slip events below K_c with radiation damping): the error is the
  largest relative error of the onset times, recurrences and stress drops.
  Baseline: scipy's ``solve_ivp(method="Radau")`` (and BDF, LSODA) with a
  plain Python right-hand side, V from the force balance by Newton's method,
  events located by solve_ivp.  Ours and the baselines run on the same rtol
  grid, half a decade apart from 1e-2 (loose enough that the cheapest run
  of each at errors 1e-4 and 1e-6 is inside it, not at its loose end); a
  baseline run under 5 s is timed best of 3, ours best of the round-robin
  passes.

References: the same plain equations under Radau at rtol 1e-13 (velocity
step) and 1e-12 (stick-slip); they share no code with the package.

Ours is the whole ``triggering.run`` call (schedule, integration, event
catalog, regime, summary), best of several round-robin passes, for each
method, ``auto`` among them (DOP853 switching to Rodas4);
every time, ours and the baselines', is CPU time (``time.process_time``:
the machine is shared); the pandas
DataFrames of ``RunResult.events`` and ``.trajectory`` are built later, on
first access (as in ``work_precision.py``).

    python benchmarks/bench_rate_state.py            # about 5 minutes
    python benchmarks/bench_rate_state.py --quick    # fewer tolerances

writes ``benchmarks/results/bench_rate_state.md`` and ``.png``.
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from pathlib import Path

import _checkout  # noqa: F401  (this checkout's package)
import numpy as np
from scipy.integrate import solve_ivp

import triggering
from triggering.experiment.load import load

HERE = Path(__file__).resolve().parent
SPECS = HERE.parent / "experiments" / "rate-and-state"
RESULTS = HERE / "results"

# rsfmodel's velocity step, in its units: um, um/s, s
A, B, DC, V0, MU0, K = 0.005, 0.01, 10.0, 1.0, 0.6, 1e-3
T_OUT = np.arange(41.0)


def _best(f, repeats: int) -> tuple[float, object]:
    best, out = math.inf, None
    for _ in range(repeats):
        w = time.process_time()
        out = f()
        best = min(best, time.process_time() - w)
    return best, out


# --- velocity step --------------------------------------------------------

def _vs_rhs_lean(vlp):
    def f(t, y):
        v = V0 * math.exp((y[0] - MU0 - B * math.log(V0 * y[1] / DC)) / A)
        return [K * (vlp(t) - v), 1.0 - v * y[1] / DC]
    return f


def vs_reference() -> np.ndarray:
    """mu at T_OUT: Radau at rtol 1e-13, restarted at the step."""
    f1, f2 = _vs_rhs_lean(lambda t: 1.0), _vs_rhs_lean(lambda t: 10.0)
    s1 = solve_ivp(f1, (0, 10), [MU0, DC / V0], method="Radau", rtol=1e-13, atol=1e-15, dense_output=True)
    s2 = solve_ivp(f2, (10, 40), s1.y[:, -1], method="Radau", rtol=1e-13, atol=1e-15, dense_output=True)
    return np.where(T_OUT <= 10, s1.sol(np.minimum(T_OUT, 10))[0], s2.sol(np.maximum(T_OUT, 10))[0])


class _AgingState:
    """One state variable as rsfmodel models it: an object holding b, Dc and
    its current theta, asked for its friction term and its rate."""

    def __init__(self, b, dc):
        self.b, self.dc, self.theta = b, dc, None

    def friction_term(self, model):
        return self.b * np.log(model.v0 * self.theta / self.dc)

    def rate(self, model):
        return 1.0 - model.v * self.theta / self.dc


class _RsfmodelLike:
    """The spring-slider the way rsfmodel evaluates it (its structure, not
    its code): the state written into attributes of a model object and of
    its state-relation objects at every call, V from the friction law with
    numpy functions on scalars, the load-point velocity looked up in the
    table of the output times by a boolean mask."""

    def __init__(self):
        self.a, self.mu0, self.v0, self.k = A, MU0, V0, K
        self.states = [_AgingState(B, DC)]
        self.time = T_OUT
        self.vlp = np.where(T_OUT >= 10, 10.0, 1.0)
        self.mu = self.v = None

    def rhs(self, t, w):
        self.mu = w[0]
        for i, s in enumerate(self.states):
            s.theta = w[i + 1]
        terms = 0.0
        for s in self.states:
            terms += s.friction_term(self)
        self.v = self.v0 * math.exp((self.mu - self.mu0 - terms) / self.a)
        vlp = self.vlp[self.time <= t][-1]
        return [self.k * (vlp - self.v)] + [s.rate(self) for s in self.states]


def vs_rsfmodel_like():
    """rsfmodel's way (LSODA, which its odeint call is, at its rtol = atol =
    1e-12, across the step) on :class:`_RsfmodelLike`."""
    m = _RsfmodelLike()
    return solve_ivp(m.rhs, (0, 40), [MU0, DC / V0], method="LSODA", rtol=1e-12, atol=1e-12,
                     t_eval=T_OUT)


def vs_lean():
    f = _vs_rhs_lean(lambda t: 10.0 if t >= 10 else 1.0)
    return solve_ivp(f, (0, 40), [MU0, DC / V0], method="LSODA", rtol=1e-12, atol=1e-12, t_eval=T_OUT)


def velocity_step(rtols, methods, repeats) -> dict:
    ref = vs_reference()
    rows = []
    for name, fn in (("LSODA, rsfmodel's right-hand side", vs_rsfmodel_like),
                     ("LSODA, lean math right-hand side", vs_lean)):
        wall, sol = _best(fn, 3)
        rows.append(dict(who=name, rtol=1e-12, ms=wall * 1e3, error=float(np.abs(sol.y[0] - ref).max()),
                         steps=None, baseline=True))
    base = load(SPECS / "rsf-velocity-step.yaml")
    runs = {(m, r): base.with_solver(method=m, rtol=r) for m in methods for r in rtols}
    for e in runs.values():
        triggering.run(e)                     # compiled kernels loaded outside the timing
    best = {k: math.inf for k in runs}
    results = {}
    for _ in range(repeats):                  # round robin: one slow moment hits all alike
        for k, e in runs.items():
            w = time.process_time()
            res = triggering.run(e)
            best[k] = min(best[k], time.process_time() - w)
            results[k] = res
    for (m, r), res in results.items():
        err = float(np.abs(res.trajectory.mu.to_numpy() - ref).max())
        rows.append(dict(who=m, rtol=r, ms=best[m, r] * 1e3, error=err,
                         steps=res.summary["solver"]["steps_accepted"], baseline=False))
    return {"rows": rows}


# --- stick-slip -----------------------------------------------------------

class Slider:
    """The stick-slip scene in plain numpy (SI units, MPa): state
    (tau/sigma, theta, slip); V from a ln(V/V0) + (eta/sigma) V = mu - mu0 -
    b ln(V0 theta/Dc) by Newton's method on ln V."""

    def __init__(self, exp):
        m, s = exp.material, exp.spring
        self.a, self.b, self.dc, self.v0, self.mu0 = m.a, m.b, m.dc, m.v0, m.mu0
        self.k, self.e = s.stiffness / exp.pressure, s.radiation_damping / exp.pressure
        self.vlp, self.sigma = exp.loading[0].rate, exp.pressure
        self.theta0 = exp.initial.theta
        self.mu_init = float(exp.law.initial_state(exp)[0])
        self.t_end = exp.loading[0].until_time

    def velocity(self, mu, theta):
        c = mu - self.mu0 - self.b * math.log(self.v0 * theta / self.dc)
        x = c / self.a
        beta = self.e * self.v0
        if x > 0:
            x = min(x, math.log(c / beta))
        for _ in range(100):
            ex = math.exp(x)
            dx = -(self.a * x + beta * ex - c) / (self.a + beta * ex)
            x += dx
            if abs(dx) < 1e-14 * max(1.0, abs(x)):
                break
        return self.v0 * math.exp(x)

    def rhs(self, t, y):
        v = self.velocity(y[0], y[1])
        return [self.k * (self.vlp - v), 1.0 - v * y[1] / self.dc, v]

    def solve(self, method, rtol):
        on = lambda t, y: self.velocity(y[0], y[1]) - 100 * self.vlp
        on.direction = 1.0
        ext = lambda t, y: self.velocity(y[0], y[1]) - self.vlp
        sol = solve_ivp(self.rhs, (0, self.t_end), [self.mu_init, self.theta0, 0.0], method=method,
                        rtol=rtol, atol=[1e-3 * rtol, 1e-3 * rtol * self.theta0, 1e-3 * rtol * self.dc],
                        events=[on, ext])
        onsets = sol.t_events[0]
        t_ext, s_ext = sol.t_events[1], sol.y_events[1][:, 0] * self.sigma
        drops = []
        for t_on in onsets:
            before, after = s_ext[t_ext < t_on], s_ext[t_ext > t_on]
            peak = before[-1] if len(before) else self.mu_init * self.sigma
            drops.append(peak - after[0] if len(after) else math.nan)
        return np.array(onsets), np.array(drops), sol


def _rel_error(onsets, drops, ref_onsets, ref_drops) -> float:
    if len(onsets) != len(ref_onsets):
        return math.inf
    rec, ref_rec = np.diff(onsets), np.diff(ref_onsets)
    ok = np.isfinite(ref_drops) & np.isfinite(drops)
    return float(max(np.max(np.abs(onsets / ref_onsets - 1)), np.max(np.abs(rec / ref_rec - 1)),
                     np.max(np.abs(drops[ok] / ref_drops[ok] - 1))))


def stick_slip(rtols, methods, baselines, base_rtols, repeats, skip_over_s) -> dict:
    exp = load(SPECS / "rsf-stick-slip.yaml")
    exp = dataclasses.replace(exp, loading=(dataclasses.replace(exp.loading[0], until_time=1000.0),),
                              outputs=("events", "summary"))
    slider = Slider(exp)
    ref_on, ref_drop, _ = slider.solve("Radau", 1e-12)
    rows = []
    for bm in baselines:
        for r in base_rtols:
            try:
                wall, (on, drop, sol) = _best(lambda: slider.solve(bm, r), 1)
            except ValueError:      # loose rtol: a step took theta <= 0 (log of it)
                rows.append(dict(who=bm, rtol=r, ms=math.nan, error=math.inf, steps=None, baseline=True))
                continue
            if wall < 5.0:          # the same footing as ours: best of several
                wall = min(wall, _best(lambda: slider.solve(bm, r), 2)[0])
            rows.append(dict(who=bm, rtol=r, ms=wall * 1e3, error=_rel_error(on, drop, ref_on, ref_drop),
                             steps=len(sol.t) - 1, baseline=True))
            if wall > skip_over_s:
                break
    runs = {(m, r): exp.with_solver(method=m, rtol=r) for m in methods for r in rtols}
    for e in runs.values():
        triggering.run(e)
    best = {k: math.inf for k in runs}
    results = {}
    for _ in range(repeats):
        for k, e in runs.items():
            w = time.process_time()
            results[k] = triggering.run(e)
            best[k] = min(best[k], time.process_time() - w)
    for (m, r), res in results.items():
        c = res.event_columns
        drops = np.where(np.isfinite(c["end_time_s"]), c["stress_drop_MPa"], np.nan)
        err = _rel_error(c["onset_time_s"], drops, ref_on, np.where(np.isfinite(drops), ref_drop, np.nan)
                         if len(drops) == len(ref_drop) else ref_drop)
        rows.append(dict(who=m, rtol=r, ms=best[m, r] * 1e3, error=err,
                         steps=res.summary["solver"]["steps_accepted"], baseline=False))
    return {"rows": rows, "n_events": len(ref_on)}


# --- report ---------------------------------------------------------------

def _cheapest(rows, level, baseline):
    ok = [r for r in rows if r["baseline"] == baseline and r["error"] <= level]
    return min(ok, key=lambda r: r["ms"]) if ok else None


def _table(rows) -> list[str]:
    out = ["| who | rtol | ms | steps | error |", "|---|---:|---:|---:|---:|"]
    for r in sorted(rows, key=lambda r: (not r["baseline"], r["who"], -r["rtol"])):
        steps = "" if r["steps"] is None else str(r["steps"])
        out.append(f"| {r['who']} | {r['rtol']:.1e} | {r['ms']:.3f} | {steps} | {r['error']:.2e} |")
    return out


def report(vs, ss, levels_ss) -> tuple[list[str], list[bool]]:
    lines, passes = [], []
    lines += ["## Velocity step (rsfmodel's test)", "", *_table(vs["rows"]), ""]
    for b in [r for r in vs["rows"] if r["baseline"]]:
        ours = _cheapest(vs["rows"], b["error"], False)
        if ours is None:
            lines.append(f"- against {b['who']} ({b['ms']:.1f} ms, error {b['error']:.1e}): no run of ours "
                         "reaches its error")
            passes.append(False)
            continue
        ratio = b["ms"] / ours["ms"]
        target = 100.0 if "rsfmodel" in b["who"] else None
        ok = target is None or ratio >= target
        if target:
            passes.append(ok)
        lines.append(f"- against {b['who']} ({b['ms']:.1f} ms, error {b['error']:.1e}): ours "
                     f"{ours['who']} rtol {ours['rtol']:.1e}, {ours['ms']:.3f} ms, error {ours['error']:.1e}: "
                     f"**{ratio:.0f}x**" + (f" (target >= {target:.0f}x: {'PASS' if ok else 'FAIL'})"
                                            if target else ""))
        # auto's own cheapest run at that error
        auto = _cheapest([r for r in vs["rows"] if r["who"] == "auto"], b["error"], False)
        if auto is not None:
            ratio = b["ms"] / auto["ms"]
            ok = target is None or ratio >= target
            if target:
                passes.append(ok)
            lines.append(f"  - auto: rtol {auto['rtol']:.1e}, {auto['ms']:.3f} ms, "
                         f"error {auto['error']:.1e}: **{ratio:.0f}x**"
                         + (f" (target >= {target:.0f}x: {'PASS' if ok else 'FAIL'})" if target else ""))
    lines += ["", f"## Stick-slip below K_c with radiation damping ({ss['n_events']} events)", "",
              *_table(ss["rows"]), ""]
    for level in levels_ss:
        for bm in sorted({r["who"] for r in ss["rows"] if r["baseline"]}):
            b = _cheapest([r for r in ss["rows"] if r["who"] == bm], level, True)
            ours = _cheapest(ss["rows"], level, False)
            if b is None or ours is None:
                lines.append(f"- error {level:.0e}: {bm} {'never reaches it' if b is None else ''}"
                             f"{'ours never reaches it' if ours is None else ''}")
                if bm == "Radau":
                    passes.append(b is None and ours is not None)
                continue
            ratio = b["ms"] / ours["ms"]
            ok = ratio >= 300.0 if bm == "Radau" else True
            if bm == "Radau":
                passes.append(ok)
            lines.append(f"- error {level:.0e}: {bm} rtol {b['rtol']:.1e} ({b['ms']:.1f} ms) / ours "
                         f"{ours['who']} rtol {ours['rtol']:.1e} ({ours['ms']:.3f} ms) = **{ratio:.0f}x**"
                         + (f" (target >= 300x: {'PASS' if ok else 'FAIL'})" if bm == "Radau" else ""))
            auto = _cheapest([r for r in ss["rows"] if r["who"] == "auto"], level, False)
            if auto is not None:
                lines.append(f"  - auto: rtol {auto['rtol']:.1e} "
                             f"({auto['ms']:.3f} ms) = **{b['ms'] / auto['ms']:.0f}x**")
    return lines, passes


def diagram(vs, ss, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    for ax, data, title, xlabel in ((axes[0], vs, "velocity step (rsfmodel's test)", "max |mu - mu_ref|"),
                                    (axes[1], ss, "stick-slip, radiation damping",
                                     "max relative error (onsets, recurrences, stress drops)")):
        for who in sorted({r["who"] for r in data["rows"]}):
            pts = sorted([r for r in data["rows"] if r["who"] == who and math.isfinite(r["error"])],
                         key=lambda r: r["rtol"])
            if not pts:
                continue
            base = pts[0]["baseline"]
            ax.loglog([max(p["error"], 1e-16) for p in pts], [p["ms"] for p in pts],
                      marker="s" if base else "o", ls="--" if base else "-", label=who, ms=4)
        ax.set_xlabel(xlabel)
        ax.set_ylabel("wall time (ms)")
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=6)
        ax.grid(True, which="major", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=150)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="fewer tolerances and repeats")
    args = p.parse_args(argv)
    if args.quick:
        rtols, repeats = [1e-8, 1e-10, 1e-11], 5
    else:
        rtols, repeats = [10.0 ** -k for k in range(5, 13)] + [3e-11], 20
    t0 = time.perf_counter()
    vs = velocity_step(rtols, ["auto", "dop853", "rodas5p", "rodas", "radau5"], repeats)
    # one grid for ours and the baselines (the baselines stop at 1e-9 or 30 s a run)
    grid = [10.0 ** (-k / 2) for k in range(4, 21)]
    ss_rtols = grid if not args.quick else [1e-3, 1e-5, 1e-7]
    ss = stick_slip(ss_rtols, ["auto", "rodas", "rodas5p", "radau5"], ["Radau", "BDF", "LSODA"],
                    [r for r in grid if r >= 1e-9] if not args.quick else [1e-3, 1e-5, 1e-7],
                    max(3, repeats // 4), 30.0)
    lines, passes = report(vs, ss, [1e-4, 1e-6])
    import platform
    head = [f"# Rate-and-state: time against error", "",
            f"`python benchmarks/bench_rate_state.py{' --quick' if args.quick else ''}` on "
            f"{platform.node() or 'this machine'} ({platform.machine()}, Python {platform.python_version()}), "
            f"{time.strftime('%Y-%m-%d')}, {time.perf_counter() - t0:.0f} s; baselines in the same run.",
            f"Load average at the end: {' '.join(f'{x:.2f}' for x in __import__('os').getloadavg())} "
            "(a shared two-core machine: every time is CPU time, `time.process_time`).",
            "", "Ours is the whole `triggering.run` call, best of round-robin passes; the DataFrames "
            "are built after the timed call. Errors against the plain-numpy references (Radau, rtol "
            "1e-13 and 1e-12).", ""]
    text = "\n".join(head + lines) + "\n"
    print(text)
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "bench_rate_state.md").write_text(text)
    diagram(vs, ss, RESULTS / "bench_rate_state.png")
    print(f"wrote {RESULTS / 'bench_rate_state.md'} and .png; targets: "
          f"{sum(passes)} of {len(passes)} pass")
    return 0 if all(passes) else 1


if __name__ == "__main__":
    sys.exit(main())
