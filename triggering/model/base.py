"""What a constitutive law gives the rest of the package.

A :class:`Law` binds one model's compiled functions (the right-hand side
and its Jacobian, the event observable, the switching function, the
state jump; signatures in :mod:`triggering.solvers.base`) to what the
runner, the event catalog and the writers need to know of it: how its
parameters are packed, its initial state, the names and units of its state
and of the columns it adds to the trajectory and the event catalog, and
the scale of each unknown for the absolute tolerance.  Nothing outside
:mod:`triggering.model` names a law's own variables; everything else reads
them from here.  The laws are in :mod:`.laws`.

Conventions every law follows (the solvers and the analysis rely on them):

* ``y[0]`` is the stress ratio mu = shear stress / normal stress; the
  stress is mu times the pressure of the interval.
* The observable is a slip rate in the units of the drive rate (STZ: the
  plastic strain rate, 1/s, against the imposed shear rate; rate and
  state: the slip velocity, m/s, against the load-point velocity), so
  event thresholds are multiples of the drive rate and obs = drive rate is
  a stress extremum.
* ``P[law.elastic_index]`` is d mu / d(drive) at obs = 0: the elastic
  stiffness over the normal stress (STZ: G/p; rate and state: K/sigma),
  so that d mu/dt = P[elastic_index] (drive rate - obs).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from .names import Names


@dataclass(frozen=True, eq=False)
class Law:
    """One constitutive law, bound for the solvers and the analysis.

    Compiled (see :mod:`triggering.solvers.base` for their contract):
    ``rates``, ``obs``, ``switch``, ``obsw``, ``jump``.

    Python, called once per run at the edges:

    * ``new_workspace() -> ndarray``: the right-hand side's scratch (slot
      :data:`triggering.solvers.base.WS_BRANCH` is the integrator's);
    * ``pack(exp, pressure) -> ndarray``: the parameter row at a pressure;
    * ``initial_state(exp) -> ndarray``;
    * ``atol_scale(exp) -> ndarray``: each unknown's natural scale; the
      absolute tolerance is ``solver.atol`` times it;
    * ``trajectory(t, Y, obs, schedule) -> dict``: the trajectory's columns
      (in :attr:`trajectory_columns` order) from the stored state ``Y``
      (points x n) and observable;
    * ``event_state(Y_onset, Y_end) -> dict``: the catalog's columns that
      depend on the state at onset and end (:attr:`event_state_columns`);
    * ``final_state(y, exp) -> dict``: the state in the summary, by name;
    * ``example() -> (y, P, F)``: a valid state, parameter row and forcing
      row (a kernel is compiled or loaded by a call on them).

    ``stress_slots``: the indices in the parameter row of the static shear
    stress so far (the steps, and the jumps of sampled forcing at its
    ends), of the transient normal stress perturbation at the interval's
    start and of its jump there (MPa), and of the flag that sampled forcing
    jumps there, which the schedule writes and ``jump`` reads (stress
    perturbations, :mod:`.forcing`; issue 21).
    """
    name: str
    description: str
    state_names: tuple[str, ...]
    rates: Any
    obs: Any
    switch: Any
    obsw: Any
    jump: Any
    elastic_index: int
    stress_slots: tuple[int, int, int, int]
    new_workspace: Callable[[], np.ndarray]
    pack: Callable[..., np.ndarray]
    initial_state: Callable[..., np.ndarray]
    atol_scale: Callable[..., np.ndarray]
    trajectory: Callable[..., dict]
    trajectory_columns: tuple[str, ...]
    event_state: Callable[..., dict]
    event_state_columns: tuple[str, ...]
    final_state: Callable[..., dict]
    example: Callable[[], tuple]
    # the drive, the peak-rate column and the report's panels (:mod:`.names`)
    names: Names

    @property
    def drive(self) -> str:
        """The drive's column: ``strain`` (STZ), ``load_point_displacement_m``."""
        return self.names.drive

    @property
    def peak_rate_column(self) -> str:
        return self.names.peak_rate_column

    @property
    def n(self) -> int:
        return len(self.state_names)

    def describe_state(self, y, exp) -> str:
        """The state as ``name = value, ...`` for messages."""
        return ", ".join(f"{k} = {v:.6g}" for k, v in self.final_state(np.asarray(y), exp).items())

    def __repr__(self) -> str:
        return f"<Law {self.name}: state ({', '.join(self.state_names)})>"
