"""Parameter sweeps: a spec with a ``sweep:`` block, run point by point.

    >>> import triggering
    >>> res = triggering.sweep("experiments/paper/fig8.yaml", "results/fig8")
    >>> res.table.groupby("vibration.0.rho").regime.value_counts()

:mod:`.spec` reads the block into points, :mod:`.store` journals their
rows in Parquet, :mod:`.execute` runs them on local processes or Dask.
"""
from __future__ import annotations

from pathlib import Path

from .spec import Sweep, load_sweep, parse_sweep, sweep_from_dict

__all__ = ["sweep", "Sweep", "SweepResult", "load_sweep", "parse_sweep", "sweep_from_dict", "run_sweep"]


def __getattr__(name):
    # the runner and its Parquet store (pandas, pyarrow) load on first use:
    # reading or validating a sweep spec does not need them
    if name in ("SweepResult", "run_sweep"):
        from . import execute
        return getattr(execute, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def sweep(spec: Sweep | str | Path | dict, outdir: str | Path, **options) -> "SweepResult":
    """Run a sweep given as a :class:`Sweep`, a path to its YAML, or a
    mapping; ``options`` as for :func:`run_sweep` (``workers``,
    ``scheduler``, ``dask_local``, ``client``, ``retry_failed``, ``batch``,
    ``progress``)."""
    from .execute import run_sweep
    if isinstance(spec, dict):
        spec = sweep_from_dict(spec)
    elif not isinstance(spec, Sweep):
        spec = load_sweep(spec)
    return run_sweep(spec, outdir, **options)
