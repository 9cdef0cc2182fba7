"""The CNS law as the package sees it (``model: cns``): its
:class:`~triggering.model.base.Law` record and its spec schema.  The
equations (Chen & Spiers 2016; van den Ende et al. 2018; QDYN's
friction_cns.f90) are in :mod:`triggering.model.cns`, with their
references and assumptions; docs/cns.md has them by label.

The Chen-Niemeijer-Spiers microphysical model of a gouge layer on a
quasi-dynamic spring-slider, driven at a load-point velocity; the drive is
the load-point displacement (m).  Its spec::

    model: cns
    material: {a_tilde: 0.02, mu_star: 0.4, gamma_dot_star: 1e-6 /s, dilatancy_factor: 0.577,
               phi_c: 0.32, phi_0: 0.03, thickness: 0.1 mm,
               creep: [{A: 5e-11 /Pa/s, n: 1, m: 1}]}
    pressure: 5                               # normal stress sigma, MPa
    spring: {stiffness: 2e10 Pa/m, radiation_damping: 0}
    initial: {shear_stress: 3 MPa, porosity: 0.25}   # default: steady sliding at the first velocity
    loading: [{velocity: 10 um/s, until_time: 50}]

Canonical units (plain numbers): A_i in MPa^-n_i s^-1 (any pint unit of
that dimension), gamma_dot_star 1/s, thickness m, stiffness MPa/m,
radiation damping MPa s/m, stresses MPa, velocities m/s.  Required:
a_tilde, mu_star, thickness, creep (a list, possibly empty); the others
default to QDYN's CNS examples.
"""
from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from ..model.base import Law, Names, SpecSchema, section_values
from .rate_state import SPRING_KEYS, read_spring

MODEL = "cns"


@dataclass(frozen=True)
class CNSInitial:
    """The slider at t = 0: the shear stress the spring applies (MPa) and
    the porosity; the slip velocity follows from cns:balance."""
    shear_stress: float
    porosity: float


# --- spec -----------------------------------------------------------------

TOP_KEYS = ("name", "description", "model", "material", "pressure", "spring", "initial", "loading",
            "stress", "solver", "events", "regime", "clock_advance", "trajectory", "outputs")
MATERIAL_KEYS = ("a_tilde", "mu_star", "gamma_dot_star", "dilatancy_factor", "phi_c", "phi_0",
                 "thickness", "creep")
CREEP_KEYS = ("A", "n", "m")
INITIAL_KEYS = ("shear_stress", "porosity")
# regime checks every this many layer thicknesses of load-point travel, unless the spec says
CHUNK_THICKNESS = 10.0


def _creep(ctx, v: Any) -> tuple:
    from ..experiment.load import _check_keys, _list, _mapping, _number
    from ..experiment.units import to_canonical
    from ..model import cns
    out = []
    for i, item in enumerate(_list(ctx, v, "material.creep", allow_empty=True)):
        key = f"material.creep[{i}]"
        d = _mapping(ctx, item, key)
        _check_keys(ctx, d, CREEP_KEYS, key, required=("A",))
        n = _number(ctx, d, "n", key, lo=0.0, lo_open=True, default=1.0)
        m = _number(ctx, d, "m", key, lo=0.0, default=1.0)
        unit = f"MPa**-{n:g}/s"
        A = d["A"]
        if isinstance(A, str):           # its unit depends on n: converted here
            try:
                A = to_canonical(A, unit)
            except ValueError as exc:
                raise ctx.error(f"{key}.A", f"expected a number >= 0 (MPa^-n s^-1) or a quantity with "
                                f"units, got {exc}") from None
        A = _number(ctx, {"A": A}, "A", key, unit="MPa^-n s^-1", lo=0.0, required=True)
        out.append(cns.Creep(A=A, n=n, m=m))
    return tuple(out)


def _material(ctx, v: Any):
    from ..experiment.load import _check_keys, _foreign_key, _mapping, _number
    from ..model import cns
    if v is None:
        raise ctx.error("material", "required key is missing (a mapping such as {a_tilde: 0.02, "
                        "mu_star: 0.4, thickness: 0.1 mm, creep: [{A: 5e-11 /Pa/s}]})")
    d = _mapping(ctx, v, "material")
    _foreign_key(ctx, d, "material", MODEL, MATERIAL_KEYS)
    _check_keys(ctx, d, MATERIAL_KEYS, "material", required=("a_tilde", "mu_star", "thickness", "creep"))
    phi_c = _number(ctx, d, "phi_c", "material", lo=0.0, lo_open=True, hi=1.0, default=0.32)
    phi_0 = _number(ctx, d, "phi_0", "material", lo=0.0, default=0.03)
    if phi_0 >= phi_c or phi_c == 1.0:
        raise ctx.error("material.phi_0" if "phi_0" in d else "material.phi_c",
                        f"expected 0 <= phi_0 < phi_c < 1 (the cut-off below the critical-state "
                        f"porosity), got phi_0 = {phi_0:g}, phi_c = {phi_c:g}")
    return cns.CNSMaterial(
        a_tilde=_number(ctx, d, "a_tilde", "material", lo=0.0, lo_open=True, required=True),
        mu_star=_number(ctx, d, "mu_star", "material", lo=0.0, required=True),
        gamma_dot_star=_number(ctx, d, "gamma_dot_star", "material", unit="1/s", lo=0.0, lo_open=True,
                               default=1e-6),
        dilatancy_factor=_number(ctx, d, "dilatancy_factor", "material", lo=0.0, lo_open=True,
                                 default=0.577),
        phi_c=phi_c, phi_0=phi_0,
        thickness=_number(ctx, d, "thickness", "material", unit="m", lo=0.0, lo_open=True, required=True),
        creep=_creep(ctx, d["creep"]))


def _initial(ctx, v: Any, material, sigma: float, loading) -> CNSInitial:
    """Given, or steady sliding at the first load-point velocity."""
    from ..experiment.load import _check_keys, _foreign_key, _mapping, _number
    from ..model import cns
    if v is None:
        v0 = loading[0].rate
        if not v0 > 0:
            raise ctx.error("initial", "required key is missing: the loading starts with a hold, so "
                            "the initial shear_stress (MPa) and porosity must be given")
        try:
            tau, phi = cns.steady_state(material, sigma, v0)
        except ValueError as exc:
            raise ctx.error("initial", f"no steady sliding at {v0:g} m/s to start from ({exc}); "
                            "give shear_stress and porosity") from None
        return CNSInitial(shear_stress=tau, porosity=phi)     # eta V is added by the law
    d = _mapping(ctx, v, "initial")
    _foreign_key(ctx, d, "initial", MODEL, INITIAL_KEYS)
    _check_keys(ctx, d, INITIAL_KEYS, "initial", required=INITIAL_KEYS)
    phi = _number(ctx, d, "porosity", "initial", lo=material.phi_0, required=True)
    if not phi < material.phi_c:
        raise ctx.error("initial.porosity", f"expected a porosity below phi_c ({material.phi_c:g}), "
                        f"got {phi:g}")
    tau = _number(ctx, d, "shear_stress", "initial", unit="MPa", lo=0.0, lo_open=True, required=True)
    return CNSInitial(shear_stress=tau, porosity=phi)


def read_sections(ctx, d: dict, sigma: float, loading: tuple) -> dict:
    """material, spring and initial of a CNS spec."""
    material = _material(ctx, d.get("material"))
    spring = read_spring(ctx, d.get("spring"))
    initial = _initial(ctx, d.get("initial"), material, sigma, loading)
    if d.get("initial") is None and spring.radiation_damping > 0:
        # steady sliding: the applied stress carries the damping term too
        initial = CNSInitial(initial.shear_stress + spring.radiation_damping * loading[0].rate,
                             initial.porosity)
    creep = ", ".join(f"A={c.A:g}, n={c.n:g}, m={c.m:g}" for c in material.creep) or "none"
    label = (f"CNS (a~={material.a_tilde:g}, mu*={material.mu_star:g}, h={material.thickness:g} m; "
             f"creep {creep})")
    return dict(material=material, material_name=label, spring=spring, initial=initial, friction=False)


def write_sections(exp) -> dict:
    m = exp.material
    material = {f.name: getattr(m, f.name) for f in fields(m) if f.name != "creep"}
    material["creep"] = [{"A": c.A, "n": c.n, "m": c.m} for c in m.creep]
    return {"material": material,
            "spring": {"stiffness": exp.spring.stiffness, "radiation_damping": exp.spring.radiation_damping},
            "initial": {"shear_stress": exp.initial.shear_stress, "porosity": exp.initial.porosity}}


def example_spec() -> dict:
    return {"name": "cns-example", "model": MODEL, "pressure": 5,
            "material": {"a_tilde": 0.02, "mu_star": 0.4, "thickness": "0.1 mm",
                         "creep": [{"A": "5e-11 /Pa/s"}]},
            "spring": {"stiffness": "2e10 Pa/m", "radiation_damping": "1 MPa*s/m"},
            "initial": {"shear_stress": "3 MPa", "porosity": 0.25},
            "loading": [{"velocity": "10 um/s", "until_time": 1},
                        {"velocity": "15 um/s", "until_time": 2}]}


SPEC = SpecSchema(
    top_keys=TOP_KEYS, required=("material", "pressure", "spring", "loading"),
    sections={"material": MATERIAL_KEYS, "initial": INITIAL_KEYS, "spring": SPRING_KEYS},
    loading_keys=("velocity", "velocity_end", "until_displacement"), drive_units=("m/s", "m"),
    drive_name="load-point displacement", rate_name="load-point velocity",
    loading_example="{velocity: 10 um/s, until_time: 50}",
    chunk_key="chunk_displacement", chunk_default=lambda material: CHUNK_THICKNESS * material.thickness,
    vibration=False, places_by_drive=False,
    read=read_sections, write=write_sections, example=example_spec)


# --- the law --------------------------------------------------------------

def _initial_state(exp) -> np.ndarray:
    return np.array([exp.initial.shear_stress / exp.pressure, exp.initial.porosity, 0.0, 0.0])


def _trajectory(t, Y, obs, schedule, exp) -> dict:
    return {"time_s": t, "mu": Y[:, 0], "shear_stress_MPa": Y[:, 0] * schedule.pressure_at(t),
            "slip_velocity_m_s": obs, "slip_m": Y[:, 2], "porosity": Y[:, 1],
            "load_point_displacement_m": Y[:, 3]}


def _event_state(Y_on, Y_end) -> dict:
    return {"slip_m": Y_end[2] - Y_on[2], "porosity_onset": Y_on[1], "porosity_change": Y_end[1] - Y_on[1]}


def _example() -> tuple:
    from ..model import cns
    from ..model.forcing import forcing_row
    from ..model.rate_state import Spring
    m = cns.CNSMaterial(a_tilde=0.02, mu_star=0.4, thickness=1e-4, creep=(cns.Creep(5e-5),))
    return (np.array([0.65, 0.25, 0.0, 0.0]), cns.pack(m, Spring(2e4, 1.0), 5.0), forcing_row(0.0, 1e-5))


NAMES = Names("load_point_displacement_m", "load-point velocity (m/s)", "peak_slip_velocity_m_s",
              (r"Load-point displacement (mm)", 1e3), ("porosity", r"Porosity $\phi$", False))


def bind() -> Law:
    """The law's record, its compiled functions imported (numba)."""
    from ..model import cns
    return Law(
        name=MODEL,
        description="Chen-Niemeijer-Spiers microphysical model of a gouge layer on a quasi-dynamic "
                    "spring-slider (van den Ende et al. 2018, as QDYN)",
        state_names=("mu", "phi", "slip", "load_point_displacement"),
        rates=cns.cns_rates, obs=cns.slip_rate, switch=cns.no_switch, obsw=cns.slip_rate_no_switch,
        jump=cns.stress_jump,
        elastic_index=cns.C_K_OVER_SIGMA,
        stress_slots=(cns.C_TAU_STEPS, cns.C_SIGMA_EXT0, cns.C_SIGMA_EXT_JUMP, cns.C_FORCING_JUMP),
        new_workspace=cns.new_workspace,
        pack=lambda exp, pressure: cns.pack(exp.material, exp.spring, pressure),
        pack_rows=lambda exp, values, pressure: cns.pack_rows(
            exp.material, exp.spring, pressure, section_values(values, "material"), section_values(values, "spring")),
        initial_state=_initial_state,
        # mu and phi are of order 0.1-1; slips are measured in layer thicknesses
        atol_scale=lambda exp: np.array([1.0, 1.0, 1e2 * exp.material.thickness, 1e2 * exp.material.thickness]),
        trajectory=_trajectory,
        trajectory_columns=("time_s", "mu", "shear_stress_MPa", "slip_velocity_m_s", "slip_m", "porosity",
                            "load_point_displacement_m"),
        event_state=_event_state,
        event_state_columns=("slip_m", "porosity_onset", "porosity_change"),
        final_state=lambda y, exp: {"mu": float(y[0]), "porosity": float(y[1]), "slip_m": float(y[2]),
                                    "load_point_displacement_m": float(y[3])},
        example=_example,
        names=NAMES,
        spec=SPEC,
        obs_rate_index=2,             # d slip/dt is the observable
    )
