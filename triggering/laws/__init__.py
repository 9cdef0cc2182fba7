"""The constitutive laws, and their registry: one line per law.

A law is a plug-in: its equations (compiled, in :mod:`triggering.model`)
and one module here with its names, its spec schema and the binding of
its compiled functions into a :class:`~triggering.model.base.Law` record
(the contract).  The spec reader, the runner and the writers find a law
here by the spec's ``model`` name and never branch on it;
``tests/test_laws.py`` checks every registered law against the contract.

A law's module is numba-free at import (its :data:`NAMES` and
:data:`SPEC` are plain data; ``bind()`` imports the compiled model), so
that :func:`names` and :func:`spec` serve the readers of result folders
(``triggering report``) without loading numba; :data:`LAWS` binds a law on
first use.

* ``stz`` (:mod:`.stz`; equations :mod:`triggering.model.stz`): the
  Shear-Transformation-Zone theory of a sheared, vibrated granular layer
  (Lieou et al., PRE 2015), driven at an imposed shear rate; the drive is
  the total shear strain.
* ``rate-and-state`` (:mod:`.rate_state`; :mod:`triggering.model.rate_state`):
  Dieterich-Ruina friction on a quasi-dynamic spring-slider, driven at a
  load-point velocity; the drive is the load-point displacement (m).
* ``cns`` (:mod:`.cns`; :mod:`triggering.model.cns`): the
  Chen-Niemeijer-Spiers microphysical model of a gouge layer (porosity as
  the state) on a quasi-dynamic spring-slider, as QDYN implements it.
"""
from __future__ import annotations

import importlib
from collections.abc import Mapping

from ..model.base import Law, Names, SpecSchema

# model name -> the module of this package that defines it
REGISTRY = {
    "stz": "stz",
    "rate-and-state": "rate_state",
    "cns": "cns",
}
DEFAULT = "stz"
MODELS = tuple(REGISTRY)


_MODULES: dict = {}         # model name -> its module, once imported (a spec's load asks ~7 times)


def _module(name: str):
    try:
        return _MODULES[name]
    except KeyError:
        pass
    try:
        module = importlib.import_module(f"{__name__}.{REGISTRY[name]}")
    except KeyError:
        raise KeyError(f"unknown model {name!r}; known: {', '.join(REGISTRY)}") from None
    _MODULES[name] = module
    return module


def names(name: str) -> Names:
    """The law's names (numba-free)."""
    return _module(name).NAMES


def spec(name: str) -> SpecSchema:
    """The law's spec schema (numba-free)."""
    return _module(name).SPEC


class _Laws(Mapping):
    """The bound laws by model name, each bound on first access."""

    def __init__(self):
        self._bound: dict[str, Law] = {}

    def __getitem__(self, name: str) -> Law:
        if name not in self._bound:
            self._bound[name] = _module(name).bind()
        return self._bound[name]

    def __iter__(self):
        return iter(REGISTRY)

    def __len__(self) -> int:
        return len(REGISTRY)


LAWS: Mapping[str, Law] = _Laws()


def law(name: str) -> Law:
    return LAWS[name]

