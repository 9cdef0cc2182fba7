"""``triggering.fit(spec)``: a fit from a path, a spec mapping or a loaded
:class:`~.spec.FitSpec` (or an :class:`~triggering.experiment.spec.Experiment`
with the fit block beside it)."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .objective import Objective
from .solve import FitError, least_squares_fit, mcmc_fit
from .spec import SLOPE, FitSpec, fit_from_dict, load_fit
from .result import FitResult


def as_fit_spec(spec, block: dict | None = None, limits=None, overrides: dict | None = None) -> FitSpec:
    from ..experiment.spec import Experiment, to_dict
    if isinstance(spec, FitSpec):
        if overrides:
            raise TypeError("overrides apply to a spec before it is loaded: pass the path or mapping")
        return spec
    if isinstance(spec, Experiment):
        if block is None:
            raise TypeError("an Experiment has no fit: block; pass it as fit(exp, block={...})")
        base = Path(spec.source).resolve().parent if spec.source and Path(spec.source).is_file() else None
        return fit_from_dict(to_dict(spec), spec.source or "<experiment>", {}, base, spec.name,
                             limits, block=block, overrides=overrides)
    if isinstance(spec, dict):
        return fit_from_dict(spec, "<dict>", {}, None, spec.get("name") or "fit", limits, block=block,
                             overrides=overrides)
    return load_fit(spec, limits, overrides)


def fit(spec, *, method: str | None = None, block: dict | None = None, overrides: dict | None = None,
        limits=None) -> FitResult:
    """Fit the law of a single-fault spec to its record (its ``fit:``
    block, or ``block``), the spec a path, a mapping, a loaded
    :class:`FitSpec` or an Experiment with ``block``.  ``overrides``:
    dotted spec keys set first (``{"material.state_law": "slip"}``);
    ``method`` overrides the block's.  Raises
    :class:`~triggering.experiment.load.SpecError` for bad input and
    :class:`FitError` when the optimisation does not converge."""
    import dataclasses
    import importlib.util
    fs = as_fit_spec(spec, block, limits, overrides)
    if method is not None:
        if method not in ("least-squares", "mcmc"):
            raise ValueError(f"method: expected least-squares or mcmc, got {method!r}")
        fs = dataclasses.replace(fs, method=method)
    if fs.method == "mcmc" and importlib.util.find_spec("emcee") is None:
        from ..experiment.load import SpecError
        raise SpecError(fs.source, "fit.method", "mcmc needs emcee and corner: pip install -e \".[fit]\"")
    with _one_blas_thread():
        obj = Objective(fs)
        lsq = least_squares_fit(obj, fs.starts, fs.seed, fs.max_evaluations)
        chain = mcmc_fit(obj, lsq, fs.mcmc) if fs.method == "mcmc" else None
        return _result(fs, obj, lsq, chain)


def _one_blas_thread():
    """BLAS on one thread while fitting (threadpoolctl, where installed).  The
    products and SVDs of a fit are of 10^4 x 10 matrices, milliseconds on one
    core; OpenBLAS's threads make them 10 to 30 times slower on a busy
    machine (measured: a dot product of 16,466 rows 26 ms instead of 0.01, an
    SVD 72 ms instead of 4), which least_squares pays at every evaluation."""
    import contextlib
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")


def _result(fs: FitSpec, obj: Objective, lsq, chain) -> FitResult:
    import pandas as pd

    keys = [p.key for p in fs.parameters]
    units = [p.unit for p in fs.parameters]
    summary_params = {}
    if chain is None:
        x = lsq.x
        se = lsq.std_error
        table = pd.DataFrame({"value": x, "std_error": se, "low": [p.lo for p in fs.parameters],
                              "high": [p.hi for p in fs.parameters], "unit": units},
                             index=pd.Index(keys, name="key"))
        with np.errstate(invalid="ignore", divide="ignore"):
            corr = lsq.cov / np.outer(se, se)
        corr = pd.DataFrame(corr, index=keys, columns=keys)
        warnings = list(lsq.warnings)
    else:
        i = chain.map_index
        x = chain.samples[i, :len(keys)]
        lo_q, hi_q = 50 * (1 - fs.mcmc.interval), 50 * (1 + fs.mcmc.interval)
        S = chain.samples
        table = pd.DataFrame({"value": chain.samples[i], "median": np.median(S, axis=0),
                              "std": S.std(axis=0, ddof=1),
                              "ci_low": np.percentile(S, lo_q, axis=0),
                              "ci_high": np.percentile(S, hi_q, axis=0),
                              "unit": units + ([""] if len(chain.names) > len(keys) else [])},
                             index=pd.Index(chain.names, name="key"))
        corr = pd.DataFrame(np.corrcoef(S[:, :len(keys)], rowvar=False), index=keys, columns=keys)
        warnings = list(lsq.warnings) + list(chain.warnings)
    trial = obj.trial(x)
    mu_model = obj.model(x, trial)
    resid = fs.record.mu - mu_model
    w = fs.weights()
    rms = float(math.sqrt(np.sum(w * resid ** 2) / np.sum(w)))
    law_drive = fs.experiment.law.drive
    best = pd.DataFrame({"time_s": fs.record.t, "mu": fs.record.mu, "mu_model": mu_model,
                         "residual": resid, "weight": w, law_drive: trial.drive})
    if fs.detrend == "linear":
        best["mu_law"] = trial.mu
    fwd = obj.forward
    summary = {
        "name": fs.name, "source": fs.source, "method": fs.method, "model": fs.experiment.model,
        "state_law": getattr(fs.experiment.material, "state_law", None),
        "n": fs.record.n, "n_parameters": len(keys), "rms": rms,
        "residual_std": lsq.s if chain is None else None,
        "parameters": {k: {c: (v if not isinstance(v, str) else v) for c, v in row.items()}
                       for k, row in table.to_dict(orient="index").items()},
        "correlation": corr.to_numpy().tolist(), "correlation_keys": keys,
        "record": {"file": fs.record.file, "columns": fs.record.columns,
                   "time_offset_s": fs.record.time_offset, "t_first_s": float(fs.record.t[0]),
                   "t_last_s": float(fs.record.t[-1])},
        "detrend": fs.detrend,
        "least_squares": {
            "cost": float(0.5 * np.sum(lsq.residuals ** 2)), "rank": lsq.rank,
            "best_start": lsq.best, "wall_time_s": lsq.wall_s,
            "x": dict(zip(keys, map(float, lsq.x))), "std_error": dict(zip(keys, map(float, lsq.std_error))),
            "starts": [{"start": s.index, "cost": s.cost, "status": s.status, "message": s.message,
                        "evaluations": s.nfev, "x": dict(zip(keys, map(float, s.x)))} for s in lsq.starts]},
        "forward": {"runs": fwd.calls, "failed_runs": fwd.failures,
                    "seconds_per_run": fwd.seconds_per_run, "method": fwd.base.solver.method,
                    "rtol": fwd.base.solver.rtol,
                    "parameters_set": "typed fields (checked against the loader)" if fwd.fast
                    else "through the spec mapping and the loader"},
        "warnings": warnings,
    }
    if fs.drive is not None:
        d = fs.drive
        summary["drive"] = {"segments": len(d.rates), "tolerance": d.tolerance, "scatter": d.scatter,
                            "max_deviation": d.max_deviation}
    samples = None
    if chain is not None:
        summary["mcmc"] = {"walkers": fs.mcmc.walkers, "steps": fs.mcmc.steps, "burn": fs.mcmc.burn,
                           "thin": fs.mcmc.thin, "seed": fs.mcmc.seed, "noise": fs.mcmc.noise,
                           "interval": fs.mcmc.interval, "acceptance_fraction": chain.acceptance,
                           "autocorrelation_time": dict(zip(chain.names, map(float, chain.tau))),
                           "forward_runs": chain.n_runs, "wall_time_s": chain.wall_s,
                           "rtol": fs.mcmc.rtol, "seconds_per_run": chain.seconds_per_run,
                           "workers": fs.mcmc.workers}
        samples = pd.DataFrame(chain.samples, columns=chain.names)
        samples.insert(0, "walker", chain.walker)
        samples.insert(0, "step", chain.step)
        samples["log_prob"] = chain.log_prob
    return FitResult(name=fs.name, method=fs.method, model=fs.experiment.model, parameters=table,
                     correlation=corr, best=best, rms=rms, n=fs.record.n, summary=summary,
                     samples=samples, warnings=warnings)


__all__ = ["fit", "as_fit_spec", "FitError", "SLOPE"]
