"""What every backend takes and returns.

A backend integrates the state through an :class:`IntervalTable` (one
row per stretch between breakpoints, so forcing jumps fall on interval
ends)
and returns a :class:`SolverOutput`: the crossing log, the optional
trajectory, the counters and a status.  The log format is the one of
:mod:`.rodas` (``L_*`` columns, ``ROW_*`` kinds); backends must produce it
identically so that analysis never depends on the solver used.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .rodas import DOMAIN_ERROR, MAX_STEPS, STEP_UNDERFLOW, SUCCESS

STATUS_NAMES = {
    SUCCESS: "success",
    MAX_STEPS: "max_steps",
    STEP_UNDERFLOW: "step_underflow",
    DOMAIN_ERROR: "domain_error",
}

STATUS_WHY = {
    MAX_STEPS: "the step budget (solver.max_steps) ran out",
    STEP_UNDERFLOW: "the step size fell below the round-off limit of the time variable "
                    "(the solution changes faster than the solver can resolve)",
    DOMAIN_ERROR: "the state left the model's domain (chi <= 0 or a non-finite rate) "
                  "and no smaller step avoided it",
}


@dataclass(frozen=True)
class IntervalTable:
    """Breakpoint intervals: row i runs from ``t_edges[i]`` to
    ``t_edges[i+1]`` with forcing row ``F[i]`` (layout of
    :mod:`triggering.model.forcing`), parameter row ``P[i]`` (layout of
    :func:`triggering.model.parameters.pack`) and event thresholds
    ``thresholds[i] = (on, off, ext)`` on the observable (1/s; ext = 0
    disables the extremum crossing).  ``tscale[i]`` is the shortest time
    over which the forcing varies inside interval i (its length, a taper,
    a Gaussian's sigma), 0 where it is constant there (the right-hand
    side is then autonomous and df/dt = 0)."""
    t_edges: np.ndarray
    F: np.ndarray
    P: np.ndarray
    thresholds: np.ndarray
    tscale: np.ndarray | None = None

    def __post_init__(self):
        if self.tscale is None:
            object.__setattr__(self, "tscale", np.zeros(len(self.t_edges) - 1))
        self._check()

    def _check(self):
        n = len(self.t_edges) - 1
        assert n >= 1 and self.F.shape[0] == self.P.shape[0] == self.thresholds.shape[0] == n
        e = self.t_edges
        assert (e[1:] > e[:-1]).all(), "breakpoints must increase"

    def __len__(self) -> int:
        return len(self.t_edges) - 1

    def interval_of(self, t, ends: bool = True) -> np.ndarray:
        """Index of the interval holding time(s) t; a time on a breakpoint
        belongs to the interval it ends (``ends``) or starts."""
        side = "left" if ends else "right"
        if isinstance(t, float):       # a scalar: without numpy's array ufuncs
            return min(max(int(self.t_edges.searchsorted(t, side=side)) - 1, 0), len(self) - 1)
        k = self.t_edges.searchsorted(t, side=side) - 1
        return np.minimum(np.maximum(k, 0), len(self) - 1)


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
