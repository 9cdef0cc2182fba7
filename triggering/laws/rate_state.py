"""The rate-and-state law as the package sees it (``model:
rate-and-state``): its :class:`~triggering.model.base.Law` record and its
spec schema.  The equations are in :mod:`triggering.model.rate_state`.

Dieterich-Ruina friction on a quasi-dynamic spring-slider, driven at a
load-point velocity; the drive is the load-point displacement (m).  Its
spec::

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

import functools
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from ..experiment.load import _by_content, _check_keys, _describe, _foreign_key, _mapping, _number
from ..model.base import Law, Names, SpecSchema

MODEL = "rate-and-state"


@functools.cache
def _equations():
    """:mod:`triggering.model.rate_state` (numba), imported on first use;
    cached: an import statement of a package's module costs a microsecond
    or two at every call, and a load asks five times."""
    from ..model import rate_state
    return rate_state


@dataclass(frozen=True)
class RateStateInitial:
    """The slider at t = 0: its velocity (m/s) and state theta (s; default
    Dc/velocity, steady state); mu follows from the force balance."""
    velocity: float
    theta: float | None = None


# --- spec -----------------------------------------------------------------

TOP_KEYS = ("name", "description", "model", "material", "pressure", "spring", "initial", "loading",
            "stress", "solver", "events", "regime", "clock_advance", "trajectory", "outputs")
MATERIAL_KEYS = ("a", "b", "dc", "v0", "mu0", "state_law", "regularized", "alpha")
INITIAL_KEYS = ("velocity", "theta")
SPRING_KEYS = ("stiffness", "radiation_damping")
# regime checks every this many Dc of load-point travel, unless the spec says
CHUNK_DC = 20.0


@_by_content      # pure functions of their section: read once per distinct content
def _material(ctx, v: Any):
    rs = _equations()
    if v is None:
        raise ctx.error("material", "required key is missing (a mapping such as "
                        "{a: 0.005, b: 0.01, dc: 10 um})")
    d = _mapping(ctx, v, "material")
    _foreign_key(ctx, d, "material", MODEL, MATERIAL_KEYS)
    _check_keys(ctx, d, MATERIAL_KEYS, "material", required=("a", "b", "dc"))
    law = d.get("state_law", "aging")
    if law not in rs.STATE_LAWS:
        import difflib
        near = difflib.get_close_matches(str(law), rs.STATE_LAWS, n=1, cutoff=0.6)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        raise ctx.error("material.state_law", f"expected one of {', '.join(rs.STATE_LAWS)}, "
                        f"got {_describe(law)}{hint}")
    reg = d.get("regularized", False)
    if not isinstance(reg, bool):
        raise ctx.error("material.regularized", f"expected true or false, got {_describe(reg)}")
    return rs.RateStateMaterial(
        a=_number(ctx, d, "a", "material", lo=0.0, lo_open=True, required=True),
        # b < 0: a negative evolution effect (clay-rich gouges, Ikari et al. 2009)
        b=_number(ctx, d, "b", "material", required=True),
        dc=_number(ctx, d, "dc", "material", unit="m", lo=0.0, lo_open=True, required=True),
        v0=_number(ctx, d, "v0", "material", unit="m/s", lo=0.0, lo_open=True, default=1e-6),
        mu0=_number(ctx, d, "mu0", "material", default=0.6),
        state_law=law, regularized=reg, alpha=_alpha(ctx, d))


def _alpha(ctx, d: dict) -> float:
    """Linker & Dieterich's alpha (rsf:ld): >= 0, and only with b > 0."""
    alpha = _number(ctx, d, "alpha", "material", lo=0.0, default=0.0)
    b = d.get("b")
    if alpha > 0 and isinstance(b, (int, float)) and b <= 0:
        raise ctx.error("material.alpha", "expected alpha = 0 with b <= 0 (rsf:ld changes theta by "
                        f"alpha/b), got {alpha:g}")
    return alpha


@_by_content
def read_spring(ctx, v: Any):
    """The ``spring`` section of a spring-slider spec (this law's and any
    other slider's): a :class:`triggering.model.rate_state.Spring`,
    stiffness K (MPa/m) and radiation damping eta (MPa s/m)."""
    rs = _equations()
    if v is None:
        raise ctx.error("spring", "required key is missing (a mapping such as "
                        "{stiffness: 1.0e-3 MPa/um, radiation_damping: 0})")
    d = _mapping(ctx, v, "spring")
    _check_keys(ctx, d, SPRING_KEYS, "spring", required=("stiffness",))
    return rs.Spring(
        stiffness=_number(ctx, d, "stiffness", "spring", unit="MPa/m", lo=0.0, lo_open=True,
                          required=True),
        radiation_damping=_number(ctx, d, "radiation_damping", "spring", unit="MPa*s/m", lo=0.0,
                                  default=0.0))


@_by_content
def _initial(ctx, v: Any, loading) -> RateStateInitial:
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


def read_sections(ctx, d: dict, sigma: float, loading: tuple) -> dict:
    """material, spring and initial of a rate-and-state spec."""
    rs = _equations()
    material = _material(ctx, d.get("material"))
    spring = read_spring(ctx, d.get("spring"))
    kc = rs.critical_stiffness(material, sigma)
    label = (f"rate-and-state ({material.state_law} law, a={material.a:g}, b={material.b:g}, "
             f"Dc={material.dc:g} m; K/K_c={spring.stiffness / kc:.4g})" if kc > 0 else
             f"rate-and-state ({material.state_law} law, a={material.a:g}, b={material.b:g}, "
             f"Dc={material.dc:g} m; velocity strengthening)")
    return dict(material=material, material_name=label, spring=spring,
                initial=_initial(ctx, d.get("initial"), loading), friction=False)


def write_sections(exp) -> dict:
    return {"material": {f.name: getattr(exp.material, f.name) for f in fields(exp.material)},
            "spring": asdict(exp.spring),
            "initial": {k: x for k, x in asdict(exp.initial).items() if x is not None}}


def example_spec() -> dict:
    return {"name": "rsf-example", "model": MODEL, "pressure": 10,
            "material": {"a": 0.005, "b": 0.01, "dc": "10 um"},
            "spring": {"stiffness": "1e-3 MPa/um"}, "initial": {"velocity": "1 um/s"},
            "loading": [{"velocity": "1 um/s", "until_time": 2},
                        {"velocity": "10 um/s", "until_time": 4}]}


SPEC = SpecSchema(
    top_keys=TOP_KEYS, required=("material", "pressure", "spring", "loading"),
    sections={"material": MATERIAL_KEYS, "initial": INITIAL_KEYS, "spring": SPRING_KEYS},
    loading_keys=("velocity", "velocity_end", "until_displacement"), drive_units=("m/s", "m"),
    drive_name="load-point displacement", rate_name="load-point velocity",
    loading_example="{velocity: 1 um/s, until_time: 10}",
    chunk_key="chunk_displacement", chunk_default=lambda material: CHUNK_DC * material.dc,
    vibration=False, places_by_drive=False,
    read=read_sections, write=write_sections, example=example_spec)


# --- the law --------------------------------------------------------------

def _theta(exp, psi):
    """theta = (Dc/V0) e^psi (s)."""
    return exp.material.dc / exp.material.v0 * np.exp(psi)


def _initial_state(exp) -> np.ndarray:
    """psi from theta (given, or Dc/V at steady state), mu from rsf:balance."""
    rs = _equations()
    m, v = exp.material, exp.initial.velocity
    theta = exp.initial.theta if exp.initial.theta is not None else m.dc / v
    mu = rs.friction(m, v, theta) + exp.spring.radiation_damping / exp.pressure * v
    return np.array([mu, np.log(m.v0 * theta / m.dc), 0.0, 0.0])


def _trajectory(t, Y, obs, schedule, exp) -> dict:
    return {"time_s": t, "mu": Y[:, 0], "shear_stress_MPa": Y[:, 0] * schedule.pressure_at(t),
            "slip_velocity_m_s": obs, "slip_m": Y[:, 2], "theta_s": _theta(exp, Y[:, 1]),
            "load_point_displacement_m": Y[:, 3]}


def _event_state(Y_on, Y_end) -> dict:
    # theta in units of Dc/V0 cancels in the ratio; the onset value needs
    # the material, so the catalog reports ln(theta_end/theta_onset)
    return {"slip_m": Y_end[2] - Y_on[2], "log_theta_change": Y_end[1] - Y_on[1]}


NAMES = Names("load_point_displacement_m", "load-point velocity (m/s)", "peak_slip_velocity_m_s",
              (r"Load-point displacement (mm)", 1e3), ("theta_s", r"State $\theta$ (s)", True))


def _example() -> tuple:
    rs = _equations()
    from ..model.forcing import forcing_row
    return (np.array([0.6, 0.0, 0.0, 0.0]), rs.pack(rs.RateStateMaterial(), rs.Spring(1e3), 1.0),
            forcing_row(0.0, 1e-6))


def bind() -> Law:
    """The law's record, its compiled functions imported (numba)."""
    rs = _equations()
    return Law(
        name=MODEL,
        description="Dieterich-Ruina rate-and-state friction on a quasi-dynamic spring-slider",
        state_names=("mu", "psi", "slip", "load_point_displacement"),
        rates=rs.rate_state_rates, obs=rs.slip_rate, switch=rs.no_switch, obsw=rs.slip_rate_no_switch,
        jump=rs.stress_jump,
        elastic_index=rs.R_K_OVER_SIGMA,
        stress_slots=(rs.R_TAU_STEPS, rs.R_SIGMA_EXT0, rs.R_SIGMA_EXT_JUMP, rs.R_FORCING_JUMP),
        new_workspace=rs.new_workspace,
        pack=lambda exp, pressure: rs.pack(exp.material, exp.spring, pressure),
        initial_state=_initial_state,
        # mu and psi = ln(V0 theta/Dc) are of order 1; slips are measured in Dc
        atol_scale=lambda exp: np.array([1.0, 1e3, 1e3 * exp.material.dc, 1e3 * exp.material.dc]),
        trajectory=_trajectory,
        trajectory_columns=("time_s", "mu", "shear_stress_MPa", "slip_velocity_m_s", "slip_m", "theta_s",
                            "load_point_displacement_m"),
        event_state=_event_state,
        event_state_columns=("slip_m", "log_theta_change"),
        final_state=lambda y, exp: {"mu": float(y[0]), "theta_s": float(_theta(exp, y[1])),
                                    "slip_m": float(y[2]), "load_point_displacement_m": float(y[3])},
        example=_example,
        names=NAMES,
        spec=SPEC,
        obs_rate_index=2,             # d slip/dt is the observable
    )
