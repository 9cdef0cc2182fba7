"""Typed, validated description of one experiment.

These objects are what a YAML spec becomes after :mod:`.load` has checked
it; everything downstream (schedule, solvers, analysis) reads only these.
Canonical units: pressure MPa, shear rate 1/s, time s, strain and the
vibration intensity rho dimensionless.
"""
from __future__ import annotations

import functools
import math
from typing import Any
from dataclasses import dataclass, field

OUTPUTS = ("trajectory", "events", "summary", "regime", "statistics")
DEFAULT_OUTPUTS = ("trajectory", "events", "summary")
PULSE_KINDS = ("window", "hann", "tukey", "gaussian", "waveform")
STRESS_KINDS = ("step", "window", "hann", "tukey", "gaussian", "waveform", "table")
STRESS_COMPONENTS = ("shear", "normal")
MAPPINGS = ("plane-wave",)
# the keys of triggering.solvers.methods.METHODS (not imported: it compiles); rodas = rodas4
METHODS = ("auto", "rodas", "rodas4", "rodas5p", "radau5", "dop853", "scipy-radau")

# Paper, Sec. V.C and the Fig. 8 discussion: chi_tilde = 0.18 at rho = 5e-4,
# 0.16 at rho = 2e-3 (and 0.2 "in the absence of vibration").
_PAPER_RHO = (5e-4, 2e-3)
_PAPER_CHI_TILDE = (0.18, 0.16)


class once:
    """A property computed on first access and kept in the instance's
    ``__dict__`` (which a frozen dataclass's ``__setattr__`` does not
    guard): :func:`functools.cached_property` without the lock Python
    3.11's takes at every first access (3.12 dropped it), a microsecond or
    two on each of the few an experiment's run asks for."""

    def __init__(self, func):
        self.func = func
        self.name = func.__name__
        self.__doc__ = func.__doc__

    def __set_name__(self, owner, name):
        self.name = name

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        value = obj.__dict__[self.name] = self.func(obj)
        return value


@functools.cache
def schedule_module():
    """:mod:`.schedule` (numba), imported on first use: a relative import
    inside a function costs a microsecond or two at every call."""
    from . import schedule
    return schedule


@functools.cache
def _laws():
    """The law registry (:mod:`triggering.laws`: numpy), imported on first use."""
    from .. import laws
    return laws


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
class LoadingSegment:
    """One segment of the loading history, applied after the previous one.

    The drive rate ``rate`` -- the law's (:attr:`.Experiment.loading_keys`):
    the imposed shear rate (1/s, STZ; the spec's ``shear_rate``), the
    load-point velocity (m/s, spring-sliders; ``velocity``) -- holds
    throughout, or, with ``rate_end``, ramps linearly in time to it; 0 is
    a hold.  The segment ends where the drive (total strain; load-point
    displacement, m) reaches ``until_drive`` (``until_strain``,
    ``until_displacement``), at an absolute time (``until_time``, s) or
    after a ``duration`` (s): exactly one is set.  ``pressure`` (MPa; the
    normal stress for a spring-slider), if set, applies from this segment
    on (a step at its start).
    """
    rate: float
    until_drive: float | None = None
    until_time: float | None = None
    duration: float | None = None
    rate_end: float | None = None
    pressure: float | None = None


@dataclass(frozen=True)
class Pulse:
    """A vibration pulse of peak intensity ``rho`` with its ``chi_tilde``.

    kind: ``window`` (constant rho; the paper's on/off vibration),
    ``hann`` (sin^2 envelope), ``tukey`` (cosine tapers over the fraction
    ``taper`` of its length, flat between) or ``gaussian`` (``sigma`` s,
    centred at ``center_time``/``center_strain``).  Start and end are
    given by time (s) or by total strain, the end also as a ``duration``
    (s).  ``count`` > 1 repeats it every ``period`` s (a pulse train).
    """
    kind: str
    rho: float
    chi_tilde: float
    start_time: float | None = None
    start_strain: float | None = None
    end_time: float | None = None
    end_strain: float | None = None
    duration: float | None = None
    taper: float | None = None
    sigma: float | None = None
    center_time: float | None = None
    center_strain: float | None = None
    count: int = 1
    period: float | None = None


@dataclass(frozen=True)
class WaveformPulse:
    """A real seismogram as vibration: rho(t) follows its intensity
    (displacement envelope x instantaneous frequency^2, see
    :mod:`.waveform`), scaled to a peak ``rho_peak`` or physically by
    ``rho_per_m_s2``.  Record time is mapped onto model time by
    ``time_scale`` (model seconds per record second); the record's first
    sample lands at ``start_time`` (s) or ``start_strain``.  rho is zero
    outside the record."""
    file: str
    chi_tilde: float
    seed_id: str | None = None
    response: str | None = None
    bandpass: tuple[float, float] | None = None
    units: str | None = None
    rho_peak: float | None = None
    rho_per_m_s2: float | None = None
    time_scale: float = 1.0
    start_time: float | None = None
    start_strain: float | None = None
    kind: str = "waveform"


@dataclass(frozen=True)
class StressPulse:
    """A perturbation of the shear or normal stress on the fault
    (``component``) of peak ``amplitude`` (MPa, signed: a positive shear
    perturbation loads the fault, a positive normal one clamps it).

    kind: ``step`` (a permanent change of the stress at its start, a jump
    of the state there), or the transient shapes of :class:`Pulse`
    (``window``, ``hann``, ``tukey``, ``gaussian``) placed the same way,
    trains included."""
    kind: str
    component: str
    amplitude: float
    start_time: float | None = None
    start_strain: float | None = None
    end_time: float | None = None
    end_strain: float | None = None
    duration: float | None = None
    taper: float | None = None
    sigma: float | None = None
    center_time: float | None = None
    center_strain: float | None = None
    count: int = 1
    period: float | None = None


@dataclass(frozen=True)
class StressWaveform:
    """A real seismogram as a stress perturbation (``component`` shear or
    normal), linear between its samples.  The ground velocity v(t)
    (:func:`.waveform.read_velocity`) becomes stress by ``mapping:
    plane-wave`` (shear G v / c_s, normal (lambda + 2G) v / c_p; see
    :func:`.waveform.plane_wave_stress`) or is scaled to the peak
    ``amplitude_peak`` (MPa).  Placement and ``time_scale`` as for
    :class:`WaveformPulse`."""
    file: str
    component: str
    seed_id: str | None = None
    response: str | None = None
    bandpass: tuple[float, float] | None = None
    units: str | None = None
    mapping: str | None = None
    shear_modulus: float | None = None      # MPa
    shear_wave_speed: float | None = None   # m/s
    p_wave_speed: float | None = None       # m/s
    lame_lambda: float | None = None        # MPa; None: = shear_modulus (a Poisson solid)
    amplitude_peak: float | None = None     # MPa
    time_scale: float = 1.0
    start_time: float | None = None
    start_strain: float | None = None
    kind: str = "waveform"


@dataclass(frozen=True)
class StressTable:
    """A stress history read from a CSV file (``component`` shear or
    normal): columns ``time_s`` (the run's clock, s, increasing) and
    ``stress_MPa``; linear between its samples and zero outside them, the
    values at its first and last sample applied as jumps of the state, as
    for a record (:mod:`.stress`).  A Coulomb stress history from another
    code, for instance."""
    file: str
    component: str
    kind: str = "table"


@dataclass(frozen=True)
class SolverOptions:
    # DOP853 where smooth, Rodas4 where stiff (docs/choices.md, solver.method: auto)
    method: str = "auto"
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
    ``off`` (hysteresis); events shorter than ``min_duration`` (s) are
    dropped."""
    on: float = 10.0
    off: float = 2.0
    min_duration: float = 0.0


@dataclass(frozen=True)
class RegimeOptions:
    """How a run is classified (see :mod:`triggering.analysis.regime`), and
    how often it is checked when it may stop early: every ``chunk`` of the
    drive (the law's key, :attr:`triggering.model.base.SpecSchema.chunk_key`:
    ``chunk_strain``, total strain, for STZ; ``chunk_displacement``, m of
    load-point travel, for a spring-slider)."""
    cycles: int = 5
    spread: float = 1e-2
    settle: float = 1e-4
    chunk: float = 0.25


@dataclass(frozen=True)
class ThresholdSearch:
    """The smallest amplitude that triggers slip during the pulse, at each
    phase (:func:`triggering.paired.thresholds`): bisection on (0, ``max``]
    (rho, or MPa for a stress pulse) to a relative width ``rtol``."""
    max: float
    rtol: float = 1e-2


@dataclass(frozen=True)
class ClockAdvance:
    """Paired runs (:mod:`triggering.paired`): ``pulse`` (placement fields
    unset) starts at each of ``phases`` of stick-slip cycle ``cycle`` of the
    baseline, with each of ``amplitudes`` (default: the pulse's own; rho
    for a vibration pulse, MPa for a stress pulse); the first
    ``events_after`` events after it are compared.  The pulse is one
    mechanism: a vibration :class:`Pulse` (STZ) or a :class:`StressPulse`
    (either law).  ``threshold``: also search the triggering threshold."""
    pulse: Pulse | StressPulse
    phases: tuple[float, ...]
    cycle: int = 3
    amplitudes: tuple[float, ...] | None = None
    events_after: int = 3
    threshold: ThresholdSearch | None = None

    @property
    def mechanism(self) -> str:
        """``vibration``, ``shear stress`` or ``normal stress``."""
        return "vibration" if isinstance(self.pulse, Pulse) else f"{self.pulse.component} stress"


@dataclass(frozen=True)
class Experiment:
    """One experiment.  ``model`` names the law (a key of
    :data:`triggering.laws.LAWS`); with it go its ``material``, its
    ``initial`` state and, for a spring-slider, the ``spring``: the law's
    own typed objects, which its spec schema reads
    (:attr:`triggering.model.base.Law.spec`; e.g. STZ's
    :class:`~triggering.model.parameters.Material` and
    :class:`triggering.laws.stz.InitialState`).  ``pressure`` is the
    confining pressure (STZ) or the normal stress sigma (a spring-slider),
    MPa."""
    name: str
    material: Any
    material_name: str = field(compare=False)    # a label: preset and changes
    pressure: float
    loading: tuple[LoadingSegment, ...]
    initial: Any = None
    model: str = "stz"
    spring: Any = None
    # the trajectory at every multiple of this time (s), not at every step
    trajectory_every: float | None = None
    vibration: tuple[Pulse | WaveformPulse, ...] = ()
    # stress perturbations (both laws); empty: the kernels skip their terms
    stress: tuple[StressPulse | StressWaveform | StressTable, ...] = ()
    solver: SolverOptions = SolverOptions()
    events: EventOptions = EventOptions()
    regime: RegimeOptions = RegimeOptions()
    clock_advance: ClockAdvance | None = None
    outputs: tuple[str, ...] = DEFAULT_OUTPUTS
    friction: bool = True
    source: str | None = field(default=None, compare=False)
    # a population of faults of this law (triggering.population.spec.Population)
    population: Any = None

    def wants(self, output: str) -> bool:
        return output in self.outputs

    @once
    def law(self):
        """The bound law (:class:`triggering.model.base.Law`) of ``model``."""
        return _laws().law(self.model)

    @once
    def timeline(self):
        """The loading on the time axis (:func:`.schedule.build_timeline`),
        built once: the load checks it, the run lays its schedule on it
        (its arrays are shared: read them, never write)."""
        return schedule_module().build_timeline(self)

    @property
    def schema(self):
        """The law's spec schema (:class:`triggering.model.base.SpecSchema`)."""
        return _laws().spec(self.model)

    @property
    def loading_keys(self) -> tuple[str, str, str]:
        """The spec's names of a segment's rate, ramp end and drive target."""
        return self.schema.loading_keys

    @property
    def stops_when_classified(self) -> bool:
        """Asked for the regime and no history: the run stops once the
        regime is certain."""
        return "regime" in self.outputs and set(self.outputs) <= {"regime", "summary"}

    def with_solver(self, **changes) -> "Experiment":
        """A copy with other solver options; a new rtol without an atol
        brings the default atol (1e-3 rtol) with it."""
        import dataclasses
        if "rtol" in changes and "atol" not in changes:
            changes["atol"] = 1e-3 * changes["rtol"]
        return dataclasses.replace(self, solver=dataclasses.replace(self.solver, **changes))



def _drop_none(d: dict) -> dict:
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in d.items() if v is not None}


def _clock_dict(ca: ClockAdvance) -> dict:
    from dataclasses import asdict
    pulse = _drop_none(asdict(ca.pulse))
    pulse.pop("count", None)
    vib = isinstance(ca.pulse, Pulse)
    d = {"pulse" if vib else "stress": {"kind": pulse.pop("kind"), **pulse}, "cycle": ca.cycle,
         "phase": list(ca.phases), "events_after": ca.events_after}
    if ca.amplitudes:
        d["rho" if vib else "amplitude"] = list(ca.amplitudes)
    if ca.threshold:
        d["threshold"] = asdict(ca.threshold)
    return d


def _regime_dict(exp: Experiment) -> dict:
    from dataclasses import asdict
    d = asdict(exp.regime)
    d[exp.schema.chunk_key] = d.pop("chunk")
    return d


def _pulse_dicts(pulses) -> list:
    """Vibration or stress pulses as spec entries: kind first, unset and
    default (count 1) fields left out."""
    from dataclasses import asdict
    out = []
    for v in pulses:
        d = _drop_none(asdict(v))
        if d.get("count") == 1:
            d.pop("count")
        out.append({"kind": d.pop("kind"), **d})
    return out


# The order of the sections in a written spec; a law's own sections that
# are not here go after "initial".
SECTION_ORDER = ("name", "model", "material", "friction", "pressure", "spring", "initial", "loading",
                 "vibration", "stress", "solver", "events", "regime", "clock_advance", "trajectory",
                 "outputs", "population")


def to_dict(exp: Experiment) -> dict:
    """The experiment as a spec mapping that :func:`.load.from_dict` reads
    back to an equal experiment: every default made explicit ("as run").
    The law's own sections are its schema's
    (:attr:`triggering.model.base.SpecSchema.write`).  A spec of another
    kind (``model: seismicity-rate``) writes itself."""
    if not isinstance(exp, Experiment):
        return exp.to_dict()
    from dataclasses import asdict

    rate, rate_end, until = exp.loading_keys
    loading = []
    for s in exp.loading:
        d = _drop_none(asdict(s))
        for old, new in (("rate", rate), ("rate_end", rate_end), ("until_drive", until)):
            if old in d:
                d[new] = d.pop(old)
        loading.append({rate: d.pop(rate), **d})
    out = {
        "name": exp.name, "model": exp.model, "pressure": exp.pressure, "loading": loading,
        **({"vibration": _pulse_dicts(exp.vibration)} if exp.schema.vibration else {}),
        **({"stress": _pulse_dicts(exp.stress)} if exp.stress else {}),
        "solver": {**asdict(exp.solver), "atol": exp.solver.atol_value},
        "events": asdict(exp.events), "regime": _regime_dict(exp),
        **({"clock_advance": _clock_dict(exp.clock_advance)} if exp.clock_advance else {}),
        **({"trajectory": {"every": exp.trajectory_every}} if exp.trajectory_every else {}),
        "outputs": list(exp.outputs),
        **exp.schema.write(exp),
    }
    if exp.population is not None:
        from ..population.spec import population_dict
        out["population"] = population_dict(exp.population)
    after = SECTION_ORDER.index("initial") + 0.5
    return {k: out[k] for k in sorted(out, key=lambda k: SECTION_ORDER.index(k) if k in SECTION_ORDER
                                      else after)}
