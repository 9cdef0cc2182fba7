"""The sections of a rate-and-state spec (``model: rate-and-state``), read
with the checks of :mod:`.load`::

    model: rate-and-state
    material: {a: 0.005, b: 0.01, dc: 10 um, v0: 1 um/s, mu0: 0.6, state_law: aging}
    pressure: 1                       # normal stress sigma, MPa
    spring: {stiffness: 1.0e-3 MPa/um, radiation_damping: 0}
    initial: {velocity: 1 um/s}       # theta = dc/velocity unless theta (s) is given
    loading:
      - {velocity: 1 um/s, until_time: 10}
      - {velocity: 10 um/s, until_time: 40}

Canonical units (plain numbers): lengths m, velocities m/s, stiffness
MPa/m, radiation damping MPa s/m, time s, stress MPa.
"""
from __future__ import annotations

from typing import Any

from ..model.rate_state import STATE_LAWS, RateStateMaterial, Spring, critical_stiffness
from .load_stress import stress_list
from .spec import Experiment, RateStateInitial

TOP_KEYS = ("name", "description", "model", "material", "pressure", "spring", "initial", "loading",
            "stress", "solver", "events", "regime", "clock_advance", "trajectory", "outputs")
MATERIAL_KEYS = ("a", "b", "dc", "v0", "mu0", "state_law", "regularized", "alpha")
INITIAL_KEYS = ("velocity", "theta")
SPRING_KEYS = ("stiffness", "radiation_damping")
MODEL = "rate-and-state"
# regime checks every this many Dc of load-point travel, unless the spec says
CHUNK_DC = 20.0


def _material(ctx, v: Any) -> RateStateMaterial:
    from .load import _check_keys, _describe, _foreign_key, _mapping, _number
    if v is None:
        raise ctx.error("material", "required key is missing (a mapping such as "
                        "{a: 0.005, b: 0.01, dc: 10 um})")
    d = _mapping(ctx, v, "material")
    _foreign_key(ctx, d, "material", MODEL, MATERIAL_KEYS)
    _check_keys(ctx, d, MATERIAL_KEYS, "material", required=("a", "b", "dc"))
    law = d.get("state_law", "aging")
    if law not in STATE_LAWS:
        import difflib
        near = difflib.get_close_matches(str(law), STATE_LAWS, n=1, cutoff=0.6)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        raise ctx.error("material.state_law", f"expected one of {', '.join(STATE_LAWS)}, "
                        f"got {_describe(law)}{hint}")
    reg = d.get("regularized", False)
    if not isinstance(reg, bool):
        raise ctx.error("material.regularized", f"expected true or false, got {_describe(reg)}")
    return RateStateMaterial(
        a=_number(ctx, d, "a", "material", lo=0.0, lo_open=True, required=True),
        b=_number(ctx, d, "b", "material", lo=0.0, required=True),
        dc=_number(ctx, d, "dc", "material", unit="m", lo=0.0, lo_open=True, required=True),
        v0=_number(ctx, d, "v0", "material", unit="m/s", lo=0.0, lo_open=True, default=1e-6),
        mu0=_number(ctx, d, "mu0", "material", default=0.6),
        state_law=law, regularized=reg, alpha=_alpha(ctx, d))


def _alpha(ctx, d: dict) -> float:
    """Linker & Dieterich's alpha (rsf:ld): >= 0, and only with b > 0."""
    from .load import _number
    alpha = _number(ctx, d, "alpha", "material", lo=0.0, default=0.0)
    if alpha > 0 and d.get("b") == 0:
        raise ctx.error("material.alpha", "expected alpha = 0 with b = 0 (rsf:ld changes theta by "
                        f"alpha/b), got {alpha:g}")
    return alpha


def _spring(ctx, v: Any) -> Spring:
    from .load import _check_keys, _mapping, _number
    if v is None:
        raise ctx.error("spring", "required key is missing (a mapping such as "
                        "{stiffness: 1.0e-3 MPa/um, radiation_damping: 0})")
    d = _mapping(ctx, v, "spring")
    _check_keys(ctx, d, SPRING_KEYS, "spring", required=("stiffness",))
    return Spring(
        stiffness=_number(ctx, d, "stiffness", "spring", unit="MPa/m", lo=0.0, lo_open=True,
                          required=True),
        radiation_damping=_number(ctx, d, "radiation_damping", "spring", unit="MPa*s/m", lo=0.0,
                                  default=0.0))


def _initial(ctx, v: Any, loading) -> RateStateInitial:
    from .load import _check_keys, _foreign_key, _mapping, _number
    d = _mapping(ctx, v if v is not None else {}, "initial")
    _foreign_key(ctx, d, "initial", MODEL, INITIAL_KEYS)
    _check_keys(ctx, d, INITIAL_KEYS, "initial")
    velocity = _number(ctx, d, "velocity", "initial", unit="m/s", lo=0.0, lo_open=True)
    if velocity is None:
        # steady sliding at the first load-point velocity
        velocity = loading[0].rate
        if not velocity > 0:
            raise ctx.error("initial.velocity", "required key is missing: the loading starts with a "
                            "hold, so the slider's initial velocity (m/s) must be given")
    return RateStateInitial(velocity=velocity,
                            theta=_number(ctx, d, "theta", "initial", unit="s", lo=0.0, lo_open=True))


def rate_state_experiment(ctx, d: dict) -> Experiment:
    """The :class:`~.spec.Experiment` of a rate-and-state spec mapping ``d``."""
    from .load import (_check_keys, _clock_advance, _events, _foreign_key, _loading, _name, _number,
                       _outputs, _regime, _solver, _trajectory_every)
    _foreign_key(ctx, d, "", MODEL, TOP_KEYS)
    _check_keys(ctx, d, TOP_KEYS, "", required=("material", "pressure", "spring", "loading"))
    name = _name(ctx, d)
    material = _material(ctx, d.get("material"))
    sigma = _number(ctx, d, "pressure", "", unit="MPa", lo=0.0, lo_open=True, required=True)
    spring = _spring(ctx, d.get("spring"))
    loading = _loading(ctx, d.get("loading"), MODEL)
    kc = critical_stiffness(material, sigma)
    label = (f"rate-and-state ({material.state_law} law, a={material.a:g}, b={material.b:g}, "
             f"Dc={material.dc:g} m; K/K_c={spring.stiffness / kc:.4g})" if kc > 0 else
             f"rate-and-state ({material.state_law} law, a={material.a:g}, b={material.b:g}, "
             f"Dc={material.dc:g} m; velocity strengthening)")
    exp = Experiment(
        name=name, model=MODEL, material=material, material_name=label, pressure=sigma,
        spring=spring, loading=loading, initial=_initial(ctx, d.get("initial"), loading),
        stress=stress_list(ctx, d.get("stress"), MODEL),
        solver=_solver(ctx, d.get("solver")), events=_events(ctx, d.get("events"), MODEL),
        regime=_regime(ctx, d.get("regime"), MODEL, chunk_default=CHUNK_DC * material.dc),
        outputs=_outputs(ctx, d.get("outputs")), friction=False, source=ctx.source,
        trajectory_every=_trajectory_every(ctx, d.get("trajectory")),
        clock_advance=_clock_advance(ctx, d.get("clock_advance"), MODEL))
    from .load import _check_placement
    _check_placement(ctx, exp)
    return exp
