"""triggering: earthquake-triggering experiments on the STZ model of sheared
granular fault gouge (Lieou, Elbanna, Langer & Carlson, Phys. Rev. E 92,
022209, 2015).

    >>> import triggering
    >>> result = triggering.run("experiments/paper/fig3-frictional-60MPa.yaml")
    >>> result.events.head()

Every function that takes an experiment (``load``, ``run``,
``clock_advance``, ``sweep``) takes a path to its YAML spec, a spec mapping
or an :class:`Experiment`; ``report`` takes a run's output folder.

Heavy dependencies (ObsPy, matplotlib, Dask) are imported only where used.
"""
from __future__ import annotations

__version__ = "0.1.0"

__all__ = ["run", "clock_advance", "sweep", "fit", "load", "report", "Experiment", "Material", "SpecError",
           "__version__"]


def __getattr__(name):
    # Lazy: `import triggering` stays cheap; numba and pandas load on first use.
    if name == "run":
        from .runner import run
        globals()["run"] = run         # found directly from now on (a loop of runs asks each time)
        return run
    if name == "clock_advance":
        from .paired import clock_advance
        return clock_advance
    if name == "fit":
        from .fitting.run import fit
        return fit
    if name == "sweep":
        from .sweeps import sweep
        return sweep
    if name == "load":
        # a path, a mapping or an Experiment, as run, clock_advance and sweep take
        from .experiment.given import experiment
        return experiment
    if name == "SpecError":
        from .experiment.load import SpecError
        return SpecError
    if name == "report":
        # the module, callable as its function: importing it rebinds the name anyway
        import importlib
        return importlib.import_module(".report", __name__)
    if name == "Experiment":
        from .experiment.spec import Experiment
        return Experiment
    if name == "Material":
        from .model.parameters import Material
        return Material
    raise AttributeError(f"module 'triggering' has no attribute {name!r}")
