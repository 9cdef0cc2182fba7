"""The spec of ``model: seismicity-rate`` (its own schema; read with the
checks of :mod:`triggering.experiment.load`)::

    model: seismicity-rate
    seismicity: {a_sigma: 1 MPa, stressing_rate: 3.171e-5 Pa/s, background_rate: 1 /day,
                 friction: 0.4}
    stress:
      - {kind: step, component: shear, amplitude: 0.1 MPa, start_time: 10 h}
    until_time: 100 h
    trajectory: {every: 1 h}

``a_sigma`` (A sigma, MPa), ``stressing_rate`` (tau_dot, MPa/s) and
``background_rate`` (r, events per s) are required and > 0; ``friction``
(f >= 0) is required when a ``stress:`` entry is a normal stress change,
which enters as the Coulomb stress -f d sigma_n (positive normal clamps).
``stress:`` takes every kind of the single-fault laws, placed by time.
Outputs: ``trajectory`` (which needs ``trajectory.every``) and ``summary``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from ..model.seismicity_rate import aftershock_duration

MODEL = "seismicity-rate"
TOP_KEYS = ("name", "description", "model", "seismicity", "stress", "until_time", "trajectory",
            "outputs")
SEISMICITY_KEYS = ("a_sigma", "stressing_rate", "background_rate", "friction")
OUTPUTS = ("trajectory", "summary")
TRAJECTORY_COLUMNS = ("time_s", "seismicity_rate_ratio", "expected_count", "stress_change_MPa")


@dataclass(frozen=True)
class SeismicityParameters:
    """A sigma (MPa), tau_dot (MPa/s), r (1/s) and the Coulomb friction f
    (None: no normal stress change to weigh)."""
    a_sigma: float
    stressing_rate: float
    background_rate: float
    friction: float | None = None

    @property
    def t_a(self) -> float:
        return aftershock_duration(self.a_sigma, self.stressing_rate)


@dataclass(frozen=True)
class SeismicityExperiment:
    """One seismicity-rate computation: the population's parameters, the
    stress history (the entries of ``stress:``) on [0, ``until_time``] s,
    the trajectory every ``trajectory_every`` s."""
    name: str
    seismicity: SeismicityParameters
    until_time: float
    stress: tuple = ()
    trajectory_every: float | None = None
    outputs: tuple[str, ...] = OUTPUTS
    source: str | None = field(default=None, compare=False)
    model: str = MODEL

    def wants(self, output: str) -> bool:
        return output in self.outputs

    def to_dict(self) -> dict:
        """The spec as run: read back by :func:`.load.from_dict` to an equal one."""
        from dataclasses import asdict

        from ..experiment.spec import _pulse_dicts
        s = asdict(self.seismicity)
        if s["friction"] is None:
            del s["friction"]
        return {"name": self.name, "model": MODEL, "seismicity": s,
                **({"stress": _pulse_dicts(self.stress)} if self.stress else {}),
                "until_time": self.until_time,
                **({"trajectory": {"every": self.trajectory_every}} if self.trajectory_every else {}),
                "outputs": list(self.outputs)}


def _quantity(ctx, d: dict, k: str, key: str, unit: str, **kw):
    """:func:`.load._number` for a unit it does not convert (MPa/s)."""
    from ..experiment.load import _number
    from ..experiment.units import to_canonical
    v = d.get(k)
    if isinstance(v, str):
        try:
            v = to_canonical(v, unit)
        except ValueError as exc:
            raise ctx.error(f"{key}.{k}", f"expected a number in {unit} or a quantity with units, "
                            f"got {exc}") from None
    return _number(ctx, {k: v} if k in d else {}, k, key, unit=unit, **kw)


def _parameters(ctx, v: Any, normal: bool) -> SeismicityParameters:
    from ..experiment.load import _check_keys, _mapping, _number
    if v is None:
        raise ctx.error("seismicity", "required key is missing (a mapping such as {a_sigma: 1 MPa, "
                        "stressing_rate: 3.171e-5 Pa/s, background_rate: 1 /day})")
    d = _mapping(ctx, v, "seismicity")
    _check_keys(ctx, d, SEISMICITY_KEYS, "seismicity",
                required=("a_sigma", "stressing_rate", "background_rate"))
    friction = _number(ctx, d, "friction", "seismicity", lo=0.0)
    if normal and friction is None:
        raise ctx.error("seismicity.friction", "required key is missing: a normal stress change "
                        "enters as the Coulomb stress -f d sigma_n; give the friction f")
    return SeismicityParameters(
        a_sigma=_number(ctx, d, "a_sigma", "seismicity", unit="MPa", lo=0.0, lo_open=True, required=True),
        stressing_rate=_quantity(ctx, d, "stressing_rate", "seismicity", "MPa/s", lo=0.0, lo_open=True,
                                 required=True),
        background_rate=_number(ctx, d, "background_rate", "seismicity", unit="1/s", lo=0.0,
                                lo_open=True, required=True),
        friction=friction)


def _outputs(ctx, v: Any) -> tuple[str, ...]:
    from ..experiment.load import _describe
    if v is None:
        return OUTPUTS
    items = [v] if isinstance(v, str) else v
    if not isinstance(items, list) or not items:
        raise ctx.error("outputs", f"expected a list drawn from {', '.join(OUTPUTS)}, got {_describe(v)}")
    for i, o in enumerate(items):
        if o not in OUTPUTS:
            why = (" (the seismicity-rate model gives a rate, not a catalog of events)"
                   if o in ("events", "statistics", "regime") else "")
            raise ctx.error(f"outputs[{i}]", f"expected one of {', '.join(OUTPUTS)}, got "
                            f"{_describe(o)}{why}")
    return tuple(o for o in OUTPUTS if o in items)


def seismicity_experiment(ctx, d: dict) -> SeismicityExperiment:
    """The :class:`SeismicityExperiment` of a spec mapping ``d``."""
    from ..experiment.load import _check_keys, _name, _number, _trajectory_every
    from ..experiment.load_stress import stress_list
    _check_keys(ctx, d, TOP_KEYS, "", required=("seismicity", "until_time"))
    stress = stress_list(ctx, d.get("stress"), MODEL)
    exp = SeismicityExperiment(
        name=_name(ctx, d),
        seismicity=_parameters(ctx, d.get("seismicity"), any(p.component == "normal" for p in stress)),
        until_time=_number(ctx, d, "until_time", "", unit="s", lo=0.0, lo_open=True, required=True),
        stress=stress, trajectory_every=_trajectory_every(ctx, d.get("trajectory")),
        outputs=_outputs(ctx, d.get("outputs")), source=ctx.source)
    if exp.wants("trajectory") and exp.trajectory_every is None:
        raise ctx.error("trajectory", "required key is missing: the seismicity-rate model reports its "
                        "trajectory at samples; give them as trajectory: {every: dt}")
    _check_placement(ctx, exp)
    return exp


def _check_placement(ctx, exp: SeismicityExperiment) -> None:
    """The stress history placed once here (errors by key, as for the
    laws): every entry starts before ``until_time``, and the caps on
    pulses, breakpoints and overlapping pulses hold."""
    import numpy as np

    from ..experiment.load import _max_overlap
    from ..experiment.schedule import ScheduleError, Timeline
    from ..experiment.spec import StressPulse
    from ..experiment.stress import place_stress
    lim, t_end = ctx.limits, exp.until_time
    total = 0
    for i, p in enumerate(exp.stress):
        if isinstance(p, StressPulse):
            total += p.count
            if total > lim.pulses:
                raise ctx.error(f"stress[{i}].count", lim.exceeded("pulses", "pulses in all trains", total))
    n_samples = math.floor(t_end / exp.trajectory_every) + 1 if exp.trajectory_every else 0
    tl = Timeline(np.array([0.0, t_end]), np.zeros(2), np.zeros(1), np.zeros(1), np.zeros(1),
                  np.ones(1), True)
    try:
        placed = place_stress(exp.stress, tl, t_end)
    except ScheduleError as exc:
        raise ctx.error(exc.key, str(exc)) from None
    for key, t0, _, _ in placed.spans:
        if t0 >= t_end:
            p = exp.stress[int(key[7:-1])]
            where = next((k for k in ("center_time", "start_time") if getattr(p, k, None) is not None),
                         "start_time")
            raise ctx.error(f"{key}.{where}", f"the perturbation starts after until_time "
                            f"({t_end:.9g} s): it would never act")
    n_bp = n_samples + int(sum(np.size(c) for c in placed.cuts))
    if n_bp > lim.breakpoints:
        raise ctx.error("trajectory.every" if n_samples > lim.breakpoints else "stress", lim.exceeded(
            "breakpoints", "breakpoints (trajectory samples, pulse joints, record samples)", n_bp))
    overlap, key = _max_overlap([(a, b, "stress") for _, a, b, _, _, _, _ in placed.pulses if a < t_end])
    if overlap > lim.overlapping_pulses:
        raise ctx.error(key, lim.exceeded("overlapping_pulses", "hann, tukey or gaussian pulses at one "
                                          "moment", overlap))
