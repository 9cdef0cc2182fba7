"""One shape for the public API: an experiment given as a path to its YAML
spec, a spec mapping or an :class:`~.spec.Experiment` already loaded
(``triggering.load``, ``run``, ``clock_advance``; a sweep likewise)."""
from __future__ import annotations

from collections.abc import Mapping
from os import PathLike
from pathlib import Path

from . import load as _load
from .limits import Limits
from .spec import Experiment


def experiment(spec: Experiment | str | PathLike | Mapping, limits: Limits | None = None) -> Experiment:
    """``spec`` as an :class:`Experiment`: loaded from a path, read from a
    mapping, or returned as it is.  Bad input raises
    :class:`~.load.SpecError` naming the file (or ``<dict>``) and the key."""
    if isinstance(spec, Experiment):
        return spec
    if isinstance(spec, Mapping):
        return _load.from_dict(dict(spec), limits=limits)
    if isinstance(spec, (str, PathLike)):
        return _load.load(Path(spec), limits)
    raise TypeError(f"expected a path to a YAML spec, a spec mapping or an Experiment, "
                    f"got {type(spec).__name__}")
