"""The registry of integration methods: each name with its coefficients,
its compiled interval integrator and whether a run can pause and resume
(branch, stop early), so that a kernel is never paired with another
method's coefficients.  ``solver.method`` in a spec is a key of
:data:`METHODS`."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from . import auto, dop853, radau5, rodas
from .tableaus import RODAS4, RODAS5P


@dataclass(frozen=True, eq=False)
class Method:
    name: str                 # as a spec writes it
    integrator: str           # the compiled integrator ("rodas", "radau5", "auto"); "" for scipy
    tableau: Any              # its coefficients (.as_tuple() is what the kernel takes)
    table_integrator: Any     # the generic table integrator (inline), bound per law in .bound
    resumable: bool           # an Integration that can pause, branch and go on
    reference: str = ""
    # trajectory: {every: dt} read on the steps' continuous extension (else
    # each sample time is a breakpoint the steps end on): docs/choices.md
    dense_samples: bool = False

    @property
    def compiled(self) -> bool:
        return self.table_integrator is not None


_RODAS4 = Method("rodas", "rodas", RODAS4, rodas.integrate_table, True, RODAS4.reference)
METHODS = {
    # DOP853 where the problem is not stiff, Rodas4 where it is (see .auto)
    "auto": Method("auto", "auto", auto.AUTO, auto.integrate_table, True, auto.AUTO.reference,
                   dense_samples=True),
    "rodas": _RODAS4,
    "rodas4": _RODAS4,
    "rodas5p": Method("rodas5p", "rodas", RODAS5P, rodas.integrate_table, True, RODAS5P.reference),
    "radau5": Method("radau5", "radau5", radau5.RADAU5, radau5.integrate_table, True,
                     radau5.RADAU5.reference),
    # explicit, order 8: for smooth, barely stiff scenes at tight tolerances
    "dop853": Method("dop853", "dop853", dop853.DOP853, dop853.integrate_table, True,
                     dop853.DOP853.reference, dense_samples=True),
    # the independent check: scipy's solve_ivp(method="Radau"), see .radau
    "scipy-radau": Method("scipy-radau", "", None, None, False,
                          "scipy.integrate.Radau (Hairer & Wanner 1996, Sec. IV.8)"),
}


def method(name: str) -> Method:
    try:
        return METHODS[name]
    except KeyError:
        raise KeyError(f"unknown method {name!r}; known: {', '.join(METHODS)}") from None
