"""Typed, validated description of one experiment.

These objects are what a YAML spec becomes after :mod:`.load` has checked
it; everything downstream (schedule, solvers, analysis) reads only these.
Canonical units: pressure MPa, shear rate 1/s, time s, strain and the
vibration intensity rho dimensionless.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..model.parameters import Material

OUTPUTS = ("trajectory", "events", "summary")
METHODS = ("rodas", "scipy-radau")

# Paper, Sec. V.C and the Fig. 8 discussion: chi_tilde = 0.18 at rho = 5e-4,
# 0.16 at rho = 2e-3 (and 0.2 "in the absence of vibration").
_PAPER_RHO = (5e-4, 2e-3)
_PAPER_CHI_TILDE = (0.18, 0.16)


def default_chi_tilde(rho: float) -> float:
    """chi_tilde(rho) when a pulse does not give it: the paper's two values,
    joined log-linearly in rho and clamped to [0.10, 0.20] outside them.

    The paper fixes chi_tilde only at its two intensities; a decreasing
    function of rho through both points is the reading it motivates
    ("increased degree of compaction due to a higher vibration intensity").
    """
    (r1, r2), (c1, c2) = _PAPER_RHO, _PAPER_CHI_TILDE
    c = c1 + (c2 - c1) * math.log(rho / r1) / math.log(r2 / r1)
    return min(0.20, max(0.10, c))


@dataclass(frozen=True)
class InitialState:
    mu: float = 1e-4     # paper Sec. V.C
    chi: float = 0.18


@dataclass(frozen=True)
class LoadingSegment:
    """Constant imposed shear rate (1/s) until the total strain reaches
    ``until_strain``."""
    shear_rate: float
    until_strain: float


@dataclass(frozen=True)
class VibrationWindow:
    """The paper's on/off vibration: constant rho (with its chi_tilde)
    between two strains.  Overlapping windows add their rho; the chi_tilde
    of the stronger one applies."""
    rho: float
    chi_tilde: float
    start_strain: float
    end_strain: float
    kind: str = "window"


@dataclass(frozen=True)
class SolverOptions:
    method: str = "rodas"
    rtol: float = 1e-6
    # absolute tolerance on (mu, chi, gamma_pl); None: 1e-3 rtol, i.e. the
    # state's natural scale (mu, chi ~ 0.1-1) times a thousandth
    atol: float | None = None
    max_steps: int = 2_000_000
    max_step: float | None = None       # s; None: unbounded
    first_step: float | None = None     # s; None: estimated

    @property
    def atol_value(self) -> float:
        return self.atol if self.atol is not None else 1e-3 * self.rtol


@dataclass(frozen=True)
class EventOptions:
    """Slip-event thresholds on the plastic strain rate, in multiples of the
    imposed shear rate: an event opens above ``on`` and closes below
    ``off`` (hysteresis)."""
    on: float = 10.0
    off: float = 2.0


@dataclass(frozen=True)
class Experiment:
    name: str
    material: Material
    material_name: str = field(compare=False)    # a label: preset and changes
    pressure: float
    loading: tuple[LoadingSegment, ...]
    initial: InitialState = InitialState()
    vibration: tuple[VibrationWindow, ...] = ()
    solver: SolverOptions = SolverOptions()
    events: EventOptions = EventOptions()
    outputs: tuple[str, ...] = OUTPUTS
    friction: bool = True
    source: str | None = field(default=None, compare=False)

    def wants(self, output: str) -> bool:
        return output in self.outputs

    @property
    def final_strain(self) -> float:
        return self.loading[-1].until_strain


def to_dict(exp: Experiment) -> dict:
    """The experiment as a spec mapping that :func:`.load.from_dict` reads
    back to an equal experiment: every default made explicit ("as run")."""
    from dataclasses import asdict, fields as dc_fields

    base = exp.material_name.split(" ")[0]
    material = {"preset": base}
    material.update({f.name: getattr(exp.material, f.name) for f in dc_fields(exp.material)})
    solver = {k: v for k, v in asdict(exp.solver).items() if v is not None}
    return {
        "name": exp.name,
        "material": material,
        "friction": exp.friction,
        "pressure": exp.pressure,
        "initial": asdict(exp.initial),
        "loading": [asdict(s) for s in exp.loading],
        "vibration": [{"kind": w.kind, "rho": w.rho, "chi_tilde": w.chi_tilde,
                       "start_strain": w.start_strain, "end_strain": w.end_strain}
                      for w in exp.vibration],
        "solver": solver,
        "events": asdict(exp.events),
        "outputs": list(exp.outputs),
    }
