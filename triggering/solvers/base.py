"""What every backend takes and returns.

A backend integrates the state through a list of :class:`Interval` (one
per stretch of constant forcing, so forcing jumps fall on interval ends)
and returns a :class:`SolverOutput`: the crossing log, the optional
trajectory, the counters and a status.  The log format is the one of
:mod:`.rodas` (``L_*`` columns, ``ROW_*`` kinds); backends must produce it
identically so that analysis never depends on the solver used.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .rodas import DOMAIN_ERROR, MAX_STEPS, SINGULAR, STEP_UNDERFLOW, SUCCESS

STATUS_NAMES = {
    SUCCESS: "success",
    MAX_STEPS: "max_steps",
    STEP_UNDERFLOW: "step_underflow",
    DOMAIN_ERROR: "domain_error",
    SINGULAR: "singular",
}

STATUS_WHY = {
    MAX_STEPS: "the step budget (solver.max_steps) ran out",
    STEP_UNDERFLOW: "the step size fell below the round-off limit of the time variable "
                    "(the solution changes faster than the solver can resolve)",
    DOMAIN_ERROR: "the state left the model's domain (chi <= 0 or a non-finite rate) "
                  "and no smaller step avoided it",
    SINGULAR: "the Newton matrix I/(gamma h) - J was singular",
}


@dataclass(frozen=True)
class Interval:
    """A stretch [t0, t1] of constant forcing ``F`` with its event thresholds
    on the observable (plastic strain rate, 1/s)."""
    t0: float
    t1: float
    F: np.ndarray
    thr_on: float
    thr_off: float
    thr_ext: float


@dataclass
class SolverOutput:
    log: np.ndarray                      # (n, N_LOG) crossing rows
    trajectory: np.ndarray | None        # (n, 5): t, y0, y1, y2, obs
    status: int
    t_reached: float
    y_reached: np.ndarray
    stats: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status == SUCCESS
