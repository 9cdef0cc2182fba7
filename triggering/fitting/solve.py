"""Least squares (scipy ``least_squares``, bounded, from one or several
starts) and MCMC (emcee's affine-invariant ensemble sampler, Foreman-Mackey
et al. 2013, PASP 125, 306) on an :class:`~.objective.Objective`."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .objective import Objective, covariance
from .spec import SLOPE

# least_squares' tolerances: the forward model is accurate to ~rtol, so
# tighter ones would chase the solver's own error
TOL = 1e-10
DIFF_STEP = 1e-4          # finite-difference step in the [0, 1] coordinates


class FitError(RuntimeError):
    """A fit that did not converge, or whose forward model failed; the
    message says where and why."""


@dataclass
class Start:
    index: int
    u0: np.ndarray
    x: np.ndarray
    cost: float
    status: int
    message: str
    nfev: int

    @property
    def converged(self) -> bool:
        return self.status > 0


@dataclass
class LeastSquares:
    x: np.ndarray                   # the optimum, canonical units
    cov: np.ndarray
    s: float                        # residual standard deviation (weight-1 rows)
    rank: int
    residuals: np.ndarray
    starts: list[Start]
    best: int
    wall_s: float
    warnings: list[str] = field(default_factory=list)

    @property
    def std_error(self) -> np.ndarray:
        with np.errstate(invalid="ignore"):
            return np.sqrt(np.diag(self.cov))


def start_points(obj: Objective, starts: int, seed: int) -> list[np.ndarray]:
    """The spec's values first, then points drawn by Latin hypercube over
    [0.05, 0.95] of each bounded coordinate (the slope starts at 0), those
    where the forward model runs (a draw may land where the law has no
    steady sliding, e.g. stick-slip below the critical stiffness)."""
    u0 = obj.to_u(obj.start_values())
    pts = [u0]
    if starts > 1:
        from scipy.stats import qmc
        draw = qmc.LatinHypercube(d=obj.p, seed=seed).random(5 * (starts - 1))
        for row in draw:
            u = 0.05 + 0.9 * row
            for j, p in enumerate(obj.params):
                if p.key == SLOPE:
                    u[j] = 0.0
            if obj.model(obj.from_u(u)) is not None:
                pts.append(u)
            if len(pts) == starts:
                break
    return pts


def least_squares_fit(obj: Objective, starts: int = 1, seed: int = 0,
                      max_evaluations: int | None = None) -> LeastSquares:
    """The bounded least-squares optimum over ``starts`` starting points
    (the lowest cost among those that converged); FitError if none did."""
    from scipy.optimize import least_squares

    wall = time.perf_counter()
    lo, hi = obj.u_bounds()
    runs: list[Start] = []
    nfev = max_evaluations or 100 * (obj.p + 1)
    for i, u0 in enumerate(start_points(obj, starts, seed)):
        r0 = obj.residuals_u(u0)
        if i == 0 and obj.model(obj.from_u(u0)) is None:
            raise FitError(f"the forward model fails at the spec's parameter values: {obj.last_failure}")
        try:
            res = least_squares(obj.residuals_u, u0, bounds=(lo, hi), method="trf", x_scale=1.0,
                                diff_step=DIFF_STEP, ftol=TOL, xtol=TOL, gtol=TOL, max_nfev=nfev)
        except ValueError as exc:          # e.g. non-finite residuals
            runs.append(Start(i, u0, obj.from_u(u0), 0.5 * float(r0 @ r0), -1, str(exc), 0))
            continue
        runs.append(Start(i, u0, obj.from_u(res.x), float(res.cost), int(res.status), res.message,
                          int(res.nfev)))
    ok = [s for s in runs if s.converged and obj.model(s.x) is not None]
    if not ok:
        best = min(runs, key=lambda s: s.cost)
        why = best.message + (f"; the forward model failed {obj.failures} times, last: {obj.last_failure}"
                              if obj.failures else "")
        raise FitError(f"least squares did not converge from any of {len(runs)} start(s): the best "
                       f"reached cost {best.cost:.6g} after {best.nfev} evaluations ({why}); "
                       "raise fit.max_evaluations, narrow the bounds or try more fit.starts")
    best = min(ok, key=lambda s: s.cost)
    x = best.x
    r = obj.residuals(x)
    J = obj.jacobian_x(x)
    cov, s, rank = covariance(J, r)
    notes = []
    if rank < obj.p:
        notes.append(f"the Jacobian has rank {rank} of {obj.p}: some parameters (or combinations) "
                     "are not constrained by the data; their standard errors are infinite")
    for j, p in enumerate(obj.params):
        if p.key != SLOPE and (math.isclose(obj.to_u(x)[j], 0.0, abs_tol=1e-6)
                               or math.isclose(obj.to_u(x)[j], 1.0, abs_tol=1e-6)):
            notes.append(f"{p.key} ended at a bound ({x[j]:.6g}): its standard error assumes an "
                         "interior optimum; widen the bounds")
    spread = [s_.cost for s_ in ok]
    if len(ok) > 1 and max(spread) > best.cost * (1 + 1e-6) + 1e-300:
        notes.append(f"the {len(ok)} converged starts reached different costs (from {best.cost:.6g} "
                     f"to {max(spread):.6g}): the problem is multimodal; the lowest is reported")
    return LeastSquares(x=x, cov=cov, s=s, rank=rank, residuals=r, starts=runs,
                        best=best.index, wall_s=time.perf_counter() - wall, warnings=notes)


# --- MCMC -------------------------------------------------------------------

@dataclass
class Chain:
    samples: np.ndarray             # (walkers * kept steps, ndim): canonical parameters (and sigma)
    log_prob: np.ndarray
    walker: np.ndarray
    step: np.ndarray
    names: list[str]
    acceptance: float
    tau: np.ndarray                 # autocorrelation time of each coordinate, steps
    n_runs: int
    wall_s: float
    seconds_per_run: float
    noise_fixed: float | None
    warnings: list[str] = field(default_factory=list)

    @property
    def map_index(self) -> int:
        return int(np.argmax(self.log_prob))


class LogPosterior:
    """log p(u | data) in the optimiser's coordinates (prior uniform on
    each bounded coordinate, i.e. log-uniform for a log-scaled parameter;
    flat in the slope and in ln sigma), with Gaussian errors of standard
    deviation sigma / sqrt(w)."""

    def __init__(self, obj: Objective, noise: float | None):
        self.obj, self.noise = obj, noise
        self.lo, self.hi = obj.u_bounds()
        self.runs = 0

    def __call__(self, v) -> float:
        obj = self.obj
        u = v[:obj.p]
        if np.any(u < self.lo) or np.any(u > self.hi):
            return -np.inf
        ln_s = math.log(self.noise) if self.noise is not None else float(v[obj.p])
        if not -30.0 < ln_s < 5.0:
            return -np.inf
        self.runs += 1
        mu = obj.model(obj.from_u(u))
        if mu is None:
            return -np.inf
        r = obj.sqrt_w * (obj.data - mu)
        # a sum, not r @ r: BLAS' threads cost milliseconds on a busy machine for 10^4 rows
        return -0.5 * float(np.sum(r * r)) * math.exp(-2.0 * ln_s) - obj.n * ln_s


_WORKER: LogPosterior | None = None


def _worker_call(v):
    return _WORKER(v)


class _Pool:
    """Worker processes forked from this one after the posterior is set up:
    they inherit it, its forward model and the loaded kernels, so emcee's
    map calls ship only the walkers' positions and no worker loads or
    compiles anything.  (Not the sweeps' fork server: it preloads the STZ
    kernel of the installed package only.)  Where there is no fork (Windows,
    macOS' default), one process."""

    def __init__(self, post: LogPosterior, workers: int):
        import multiprocessing as mp
        global _WORKER
        _WORKER = post
        self.pool = mp.get_context("fork").Pool(workers) if "fork" in mp.get_all_start_methods() else None

    def map(self, fn, items):
        items = list(items)
        if self.pool is None:
            return [fn(v) for v in items]
        return self.pool.map(_worker_call, items)

    def close(self):
        global _WORKER
        if self.pool is not None:
            self.pool.close()
            self.pool.join()
        _WORKER = None


def mcmc_fit(obj: Objective, lsq: LeastSquares, opts) -> Chain:
    """emcee from a small ball around the least-squares optimum (half its
    standard errors in the optimiser's coordinates), the forward model at
    ``opts.rtol``; the acceptance
    fraction and the autocorrelation time are reported, and a chain
    shorter than 50 autocorrelation times is flagged."""
    import dataclasses

    import emcee

    wall = time.perf_counter()
    fs = dataclasses.replace(obj.fs, rtol=opts.rtol)
    if opts.rtol != obj.fs.rtol:
        obj = Objective(fs)
    noise = None if opts.noise == "estimate" else float(opts.noise)
    u_best = obj.to_u(lsq.x)
    se_u = lsq.std_error / obj.dx_du(lsq.x)
    se_u = np.where(np.isfinite(se_u) & (se_u > 0), se_u, 1e-3)
    rng = np.random.default_rng(opts.seed)
    ndim = obj.p + (1 if noise is None else 0)
    lo, hi = obj.u_bounds()
    p0 = np.empty((opts.walkers, ndim))
    for w in range(opts.walkers):
        u = u_best + 0.5 * se_u * rng.standard_normal(obj.p)
        p0[w, :obj.p] = np.clip(u, lo + 1e-9, hi - 1e-9)
        if noise is None:
            p0[w, obj.p] = math.log(lsq.s) + rng.standard_normal() / math.sqrt(2.0 * obj.n)
    post = LogPosterior(obj, noise)
    pool = _Pool(post, opts.workers) if opts.workers > 1 else None
    try:
        sampler = emcee.EnsembleSampler(opts.walkers, ndim, post, pool=pool)
        # the moves' random numbers: reproducible from the seed
        sampler.random_state = np.random.RandomState(opts.seed).get_state()
        sampler.run_mcmc(p0, opts.steps, progress=False)
    finally:
        if pool is not None:
            pool.close()
    n_runs = opts.walkers * (opts.steps + 1)
    chain = sampler.get_chain(discard=opts.burn, thin=opts.thin)          # (steps, walkers, ndim)
    lp = sampler.get_log_prob(discard=opts.burn, thin=opts.thin)
    tau = np.asarray(sampler.get_autocorr_time(tol=0, discard=opts.burn, quiet=True))
    notes = []
    kept = opts.steps - opts.burn
    if not np.all(np.isfinite(tau)) or kept < 50 * np.nanmax(tau):
        notes.append(f"the chain is short: {kept} steps after burn-in, less than 50 autocorrelation "
                     f"times (tau up to {np.nanmax(tau):.3g} steps); raise fit.mcmc.steps for "
                     "reliable intervals")
    acc = float(np.mean(sampler.acceptance_fraction))
    if acc < 0.1:
        notes.append(f"the mean acceptance fraction is low ({acc:.3f}): the walkers hardly move")
    steps_, walkers_ = chain.shape[0], chain.shape[1]
    flat = chain.reshape(-1, ndim)
    x = np.array([obj.from_u(row[:obj.p]) for row in flat])
    cols = [x]
    names = [p.key for p in obj.params]
    if noise is None:
        cols.append(np.exp(flat[:, obj.p:obj.p + 1]))
        names.append("noise.sigma")
    step_idx = opts.burn + opts.thin * np.repeat(np.arange(steps_), walkers_)
    return Chain(samples=np.hstack(cols), log_prob=lp.reshape(-1), walker=np.tile(np.arange(walkers_), steps_),
                 step=step_idx, names=names, acceptance=acc, tau=tau, n_runs=n_runs,
                 seconds_per_run=obj.forward.seconds_per_run if pool is None else math.nan,
                 wall_s=time.perf_counter() - wall, noise_fixed=noise, warnings=notes)

