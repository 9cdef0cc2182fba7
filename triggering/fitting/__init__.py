"""Fitting a law to a laboratory record: the ``fit:`` block of a
single-fault spec (:mod:`.spec`), least squares and MCMC (:mod:`.solve`)
on the compiled forward model (:mod:`.forward`).

    >>> import triggering
    >>> res = triggering.fit("experiments/fitting/sepiolite-velocity-step.yaml")
    >>> res.parameters

emcee and corner are imported only by an MCMC fit.
"""
from __future__ import annotations

__all__ = ["fit", "load_fit", "FitError", "FitResult", "FitSpec"]


def __getattr__(name):
    if name == "fit":
        from .run import fit
        return fit
    if name == "FitError":
        from .solve import FitError
        return FitError
    if name == "FitResult":
        from .result import FitResult
        return FitResult
    if name in ("load_fit", "FitSpec"):
        from . import spec
        return getattr(spec, name)
    raise AttributeError(f"module 'triggering.fitting' has no attribute {name!r}")
