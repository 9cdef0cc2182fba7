"""What a constitutive law gives the rest of the package: the contract.

A law is one :class:`Law` record, registered in :mod:`triggering.laws` (one line
per law).  It binds the law's compiled functions (signatures in
:mod:`triggering.solvers.base`) to what the runner, the event catalog, the
writers and the spec reader need to know of it: how its parameters are
packed, its initial state, the names and units of its state and of the
columns it adds to the trajectory and the event catalog, the scale of each
unknown for the absolute tolerance, and its spec schema
(:class:`SpecSchema`: its keys, units, defaults and checks).  Nothing
outside :mod:`triggering.model` names a law's own variables or keys;
everything else reads them from here.  ``tests/test_laws.py`` checks every
registered law against this contract.

Conventions every law follows (the solvers and the analysis rely on them):

* ``y[0]`` is the stress ratio mu = shear stress / normal stress; the
  stress is mu times the pressure of the interval.
* The observable is a slip rate in the units of the drive rate (STZ: the
  plastic strain rate, 1/s, against the imposed shear rate; the
  spring-sliders: the slip velocity, m/s, against the load-point
  velocity), so event thresholds are multiples of the drive rate and obs =
  drive rate is a stress extremum.
* ``P[law.elastic_index]`` is d mu / d(drive) at obs = 0: the elastic
  stiffness over the normal stress (STZ: G/p; spring-sliders: K/sigma),
  so that d mu/dt = P[elastic_index] (drive rate - obs).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Mapping

import numpy as np

if TYPE_CHECKING:                       # annotations only: no import cycle at run time
    from ..experiment.schedule import Schedule
    from ..experiment.spec import Experiment

# The Python side of a law, called once per run at the edges.  Each
# signature is written here once; the Law fields below carry these types.
#: ``pack(exp, pressure) -> P``: the parameter row at a pressure (MPa).
Pack = Callable[["Experiment", float], np.ndarray]
#: ``pack_rows(exp, values, pressure) -> (rows, bad)``: ``pack`` of many
#: variants of ``exp`` at once (a population's ``vary``: ``values`` maps
#: ``section.field`` to one number a row): rows (size, len(P)), each
#: ``pack``'s of that variant to the bit, and ``bad`` (size,) the rows whose
#: variant breaks one of the law's checks (``pack`` of it raises them).
PackRows = Callable[["Experiment", dict, float], tuple]


def section_values(values: dict, section: str) -> dict:
    """The fields of ``section`` in ``values`` (``section.field`` -> x), by
    field name: what a law's ``pack_rows`` hands its model's."""
    return {k.partition(".")[2]: v for k, v in values.items() if k.partition(".")[0] == section}
#: ``initial_state(exp) -> y0`` (n,).
InitialState = Callable[["Experiment"], np.ndarray]
#: ``atol_scale(exp) -> scale`` (n,): each unknown's natural scale; the
#: absolute tolerance is ``solver.atol`` times it.
AtolScale = Callable[["Experiment"], np.ndarray]
#: ``trajectory(t, Y, obs, schedule, exp) -> {column: array}``: the
#: trajectory's columns (in :attr:`Law.trajectory_columns` order) from the
#: stored times ``t`` (points,), states ``Y`` (points, n) and observable.
Trajectory = Callable[[np.ndarray, np.ndarray, np.ndarray, "Schedule", "Experiment"], dict]
#: ``event_state(Y_onset, Y_end) -> {column: float}``: the catalog's columns
#: that depend on the state at an event's onset and end.
EventState = Callable[[np.ndarray, np.ndarray], dict]
#: ``final_state(y, exp) -> {name: float}``: the state in the summary.
FinalState = Callable[[np.ndarray, "Experiment"], dict]
#: ``example() -> (y, P, F)``: a valid state, parameter row and forcing row
#: (a kernel is compiled or loaded by a call on them).
Example = Callable[[], tuple]
#: ``new_workspace() -> ws``: the right-hand side's scratch (slot
#: :data:`triggering.solvers.base.WS_BRANCH` is the integrator's).
NewWorkspace = Callable[[], np.ndarray]


@dataclass(frozen=True)
class Names:
    """What a law calls its quantities, for the readers of result folders
    (``triggering report``) and the messages."""
    drive: str                 # the drive's column: "strain", "load_point_displacement_m"
    drive_rate: str            # what the loading imposes, with its unit
    peak_rate_column: str      # the catalog's peak slip rate
    report_drive: tuple        # (axis label, scale factor) of the drive in figures
    report_lower: tuple        # (column, axis label, log scale) drawn under the stress


#: ``read(ctx, d, pressure, loading) -> {Experiment field: value}``: the
#: law's own sections of the spec mapping ``d`` (its material, initial
#: state, spring, ...), checked with the helpers of
#: :mod:`triggering.experiment.load` (errors through ``ctx.error``), given
#: the normal stress and the loading read before them.  The fields it sets:
#: ``material``, ``material_name`` and ``initial``, and any of ``spring``,
#: ``friction``.
ReadSections = Callable[[Any, dict, float, tuple], dict]
#: ``write(exp) -> {spec key: value}``: those sections back, every default
#: explicit (:func:`triggering.experiment.spec.to_dict`; read back by
#: ``read`` to an equal experiment).
WriteSections = Callable[["Experiment"], dict]


@dataclass(frozen=True)
class SpecSchema:
    """A law's spec (``model: <name>``): the keys it takes, their units and
    the law's own sections.  :mod:`triggering.experiment.load` reads every
    spec through this; the sections all laws share (loading, stress,
    solver, events, regime, clock_advance, trajectory, outputs) it reads
    itself, with the names and units given here.

    ``top_keys``: every top-level key (the shared ones included);
    ``required``: those that must be given; ``sections``: the keys of the
    law's own sections by section name (``material``, ``initial``, ...),
    so that a key of another law is named as such.  ``loading_keys``: a
    segment's drive rate, its ramp end and its drive target, in
    ``drive_units`` (rate, drive); ``drive_name`` and ``rate_name`` in
    words.  ``chunk_key``: the regime check interval's key (in the drive's
    unit), ``chunk_default(material)`` its default.  ``vibration``: the law
    responds to vibration (``vibration:`` pulses, a vibration
    clock-advance pulse); ``places_by_drive``: pulses may be placed by the
    drive (``start_strain``, ...).  ``example``: a small valid spec mapping
    (the contract test reads and round-trips it)."""
    top_keys: tuple[str, ...]
    required: tuple[str, ...]
    sections: Mapping[str, tuple[str, ...]]
    loading_keys: tuple[str, str, str]
    drive_units: tuple[str, str]
    drive_name: str
    rate_name: str
    loading_example: str
    chunk_key: str
    chunk_default: Callable[[Any], float]
    vibration: bool
    places_by_drive: bool
    read: ReadSections
    write: WriteSections
    example: Callable[[], dict]


@dataclass(frozen=True, eq=False)
class Law:
    """One constitutive law, bound for the solvers, the analysis and the
    spec reader.

    Compiled (signatures in :mod:`triggering.solvers.base`): ``rates``
    (``fun``), ``obs``, ``switch`` (``sw``), ``obsw``, ``jump``.

    ``obs_rate_index``: an unknown whose rate is the observable (f[k] =
    obs, or obs times a factor within [1/2, 2]: STZ's plastic strain rate
    under a stress perturbation), -1 if none.  An explicit method reads
    f[k] at its stages to see an event inside a step whose two ends do not
    show it (:mod:`triggering.solvers.dop853`).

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
    new_workspace: NewWorkspace
    pack: Pack
    initial_state: InitialState
    atol_scale: AtolScale
    trajectory: Trajectory
    trajectory_columns: tuple[str, ...]
    event_state: EventState
    event_state_columns: tuple[str, ...]
    final_state: FinalState
    example: Example
    names: Names
    spec: SpecSchema
    obs_rate_index: int = -1
    pack_rows: PackRows | None = None       # None: a population packs its faults one by one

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

    @property
    def callbacks(self):
        """The law's compiled functions as the C callbacks the integrators
        call (:mod:`triggering.solvers.calls`), made on first use."""
        cb = self.__dict__.get("_callbacks")
        if cb is None:
            from ..solvers.calls import Callbacks

            y = self.example()[0]
            cb = Callbacks(self.name, self.rates, self.obs, self.switch, self.obsw, self.jump,
                           n=len(y), n_ws=len(self.new_workspace()))
            object.__setattr__(self, "_callbacks", cb)
        return cb

    def describe_state(self, y, exp) -> str:
        """The state as ``name = value, ...`` for messages."""
        return ", ".join(f"{k} = {v:.6g}" for k, v in self.final_state(np.asarray(y), exp).items())

    def __repr__(self) -> str:
        return f"<Law {self.name}: state ({', '.join(self.state_names)})>"
