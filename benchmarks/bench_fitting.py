"""Fitting the shipped sepiolite velocity step: the package's fit against an
independent one, and what the compiled forward model buys.

* **Ours**: ``triggering.fit`` of ``experiments/fitting/sepiolite-velocity-step.yaml``
  (aging law; a, b, Dc, mu0, the machine stiffness and a linear trend; the
  record's own load-point displacement drives the model), least squares.
* **Independent**: the same fit written without the package's solver or
  optimiser coordinates code: the rate-and-state equations in plain
  Python (state mu and ln theta, V from the friction law), scipy
  ``solve_ivp(method="Radau")`` restarted at every segment of the drive,
  scipy ``least_squares`` on the same [0, 1] / log coordinates, bounds,
  start, finite-difference step and tolerances, BLAS on one thread as in
  ``triggering.fit``.  It must reach the same
  optimum: every parameter within 0.1 of our standard error, the rms
  within 0.1 %.  (The drive segments are the record's, as the spec builds
  them: both fits see the same load point.)
* **MCMC**: emcee with 32 walkers for 468 steps (15,008 forward runs) on
  2 worker processes.

    python benchmarks/bench_fitting.py        # a few minutes (the Radau fit)

writes ``benchmarks/results/bench_fitting.md``.
"""
from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

import _checkout  # noqa: F401  (this checkout's package)
import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import least_squares

HERE = Path(__file__).resolve().parent
SPEC = HERE.parent / "experiments" / "fitting" / "sepiolite-velocity-step.yaml"
RESULTS = HERE / "results"


class RadauModel:
    """mu(t) + slope (x - x0) of the aging law on the spec's drive, own code."""

    def __init__(self, fs):
        self.t = fs.record.t
        self.mu_data = fs.record.mu
        self.knots, self.rates = fs.drive.knots, fs.drive.rates
        self.sigma = fs.experiment.pressure
        self.v0 = fs.experiment.material.v0
        self.keys = [p.key for p in fs.parameters]
        self.params = fs.parameters
        x = np.concatenate([[0.0], np.cumsum(self.rates * np.diff(self.knots))])
        self.drive = np.interp(self.t, self.knots, x)
        self.runs, self.seconds = 0, 0.0
        self.rtol = fs.rtol

    def mu(self, a, b, dc, mu0, k):
        wall = time.perf_counter()
        v0, ks = self.v0, k / self.sigma

        def rhs(t, y, vlp):
            mu, lth = y
            v = v0 * math.exp((mu - mu0 - b * (math.log(v0 / dc) + lth)) / a)
            return [ks * (vlp - v), (1.0 - v * math.exp(lth) / dc) * math.exp(-lth)]

        v1 = self.rates[0]
        y = [mu0 + (a - b) * math.log(v1 / v0), math.log(dc / v1)]
        out = np.empty_like(self.t)
        for i, vlp in enumerate(self.rates):
            t0, t1 = self.knots[i], self.knots[i + 1]
            sol = solve_ivp(rhs, (t0, t1), y, method="Radau", rtol=self.rtol,
                            atol=[1e-3 * self.rtol, 1e-3 * self.rtol], args=(vlp,), dense_output=True)
            q = (self.t >= t0) & (self.t <= t1)
            out[q] = sol.sol(self.t[q])[0]
            y = sol.y[:, -1]
        self.runs += 1
        self.seconds += time.perf_counter() - wall
        return out

    def from_u(self, u):
        return np.array([u[j] * self.slope_scale if p.key == "detrend.slope" else
                         (math.exp(math.log(p.lo) + u[j] * math.log(p.hi / p.lo)) if p.log
                          else p.lo + u[j] * (p.hi - p.lo)) for j, p in enumerate(self.params)])

    def residuals(self, u):
        x = dict(zip(self.keys, self.from_u(u)))
        mu = self.mu(x["material.a"], x["material.b"], x["material.dc"], x["material.mu0"],
                     x["spring.stiffness"])
        return self.mu_data - (mu + x["detrend.slope"] * (self.drive - self.drive[0]))


def independent_fit(fs, u0):
    m = RadauModel(fs)
    m.slope_scale = float(np.ptp(fs.record.mu)) / float(np.ptp(m.drive))
    lo = np.array([-np.inf if p.key == "detrend.slope" else 0.0 for p in fs.parameters])
    hi = np.array([np.inf if p.key == "detrend.slope" else 1.0 for p in fs.parameters])
    from threadpoolctl import threadpool_limits
    wall = time.perf_counter()
    with threadpool_limits(limits=1, user_api="blas"):     # as triggering.fit does: a fair baseline
        res = least_squares(m.residuals, u0, bounds=(lo, hi), method="trf", x_scale=1.0, diff_step=1e-4,
                            ftol=1e-10, xtol=1e-10, gtol=1e-10, max_nfev=100 * (len(u0) + 1))
    wall = time.perf_counter() - wall
    r = m.residuals(res.x)
    return m.from_u(res.x), float(np.sqrt(np.mean(r ** 2))), wall, m, res


def main():
    import triggering
    from triggering.fitting.objective import Objective
    from triggering.fitting.spec import McmcOptions, load_fit

    fs = load_fit(SPEC)
    fs = dataclasses.replace(fs, method="least-squares")
    triggering.fit(fs)                       # warm: kernels loaded, pint and scipy imported
    wall = time.perf_counter()
    ours = triggering.fit(fs)
    t_ours = time.perf_counter() - wall
    fw = ours.summary["forward"]
    u0 = Objective(fs).to_u(Objective(fs).start_values())
    x_ind, rms_ind, t_ind, m, res = independent_fit(fs, u0)

    p = ours.parameters
    rows = []
    worst = 0.0
    for j, key in enumerate(p.index):
        dz = abs(x_ind[j] - p.loc[key, "value"]) / p.loc[key, "std_error"]
        worst = max(worst, dz)
        rows.append(f"| `{key}` | {p.loc[key, 'value']:.6g} | {p.loc[key, 'std_error']:.3g} | "
                    f"{x_ind[j]:.6g} | {dz:.3f} |")
    drms = abs(rms_ind / ours.rms - 1)

    # MCMC: 32 walkers x 468 steps = 15,008 forward runs on 2 processes
    mc = dataclasses.replace(fs, method="mcmc", mcmc=McmcOptions(walkers=32, steps=468, burn=100, seed=1,
                                                                 workers=2))
    wall = time.perf_counter()
    chain = triggering.fit(mc)
    t_mc = time.perf_counter() - wall
    ms = chain.summary["mcmc"]

    text = f"""# Fitting the sepiolite velocity step (benchmarks/bench_fitting.py)

Record: `data/velstep3_TR2_exp013_sepiolite.txt`, {ours.n} rows; spec
`experiments/fitting/sepiolite-velocity-step.yaml` (aging law, {len(p)} parameters,
the record's drive in {fs.drive.rates.size} segments, forward rtol {fs.rtol:g}).

## The same optimum

| parameter | ours | standard error | independent (Radau) | difference / SE |
|---|---|---|---|---|
{chr(10).join(rows)}

rms: ours {ours.rms:.6g}, independent {rms_ind:.6g} (relative difference {drms:.2e}).
Largest parameter difference {worst:.3f} standard errors (required: < 0.1); rms within
{drms * 100:.3g} % (required: < 0.1 %).  independent least_squares: {res.message} ({res.nfev} evaluations).

## Speed

| fit | wall time | forward runs | per run | ratio |
|---|---|---|---|---|
| scipy Radau forward model (own equations) | {t_ind:.2f} s | {m.runs} | {m.seconds / m.runs * 1e3:.1f} ms | 1 |
| triggering (compiled Rodas, Hermite at the data times) | {t_ours:.2f} s | {fw['runs']} | {fw['seconds_per_run'] * 1e3:.2f} ms | {t_ind / t_ours:.0f}x |

MCMC: {ms['walkers']} walkers x {ms['steps']} steps = {ms['forward_runs']} forward runs on
{ms['workers']} processes (rtol {ms['rtol']:g}) in {ms['wall_time_s']:.1f} s (the whole fit,
least squares first: {t_mc:.1f} s); acceptance {ms['acceptance_fraction']:.3f}, autocorrelation time up to
{max(ms['autocorrelation_time'].values()):.3g} steps.
"""
    print(text)
    RESULTS.mkdir(exist_ok=True)
    tmp = RESULTS / ".bench_fitting.md.tmp"
    tmp.write_text(text)
    tmp.replace(RESULTS / "bench_fitting.md")
    ok = worst < 0.1 and drms < 1e-3 and t_ind / t_ours >= 30 and ms["wall_time_s"] < 60
    print("all requirements met" if ok else "a requirement is NOT met (see above)")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
