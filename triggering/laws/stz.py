"""The STZ law as the package sees it (``model: stz``, the default): its
:class:`~triggering.model.base.Law` record and its spec schema.  The
equations are in :mod:`triggering.model.stz`, the material in
:mod:`triggering.model.parameters`.

The Shear-Transformation-Zone theory of a sheared, vibrated granular layer
(Lieou, Elbanna, Langer & Carlson, Phys. Rev. E 92, 022209, 2015), driven
at an imposed shear rate; the drive is the total shear strain.  Its spec::

    material: angular-quartz-sand          # a preset, or {preset: ..., <field>: value}
    friction: true                         # false: xi0 = 0 (frictionless)
    pressure: 60                           # confining pressure, MPa
    initial: {mu: 1.0e-4, chi: 0.18}
    loading: [{shear_rate: 100, until_strain: 10}]
    vibration: [...]                       # this law only
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from ..experiment.load import _check_keys, _describe, _foreign_key, _mapping, _number
from ..model.base import Law, Names, SpecSchema, section_values
from ..model.parameters import (I_FORCING_JUMP, I_G_OVER_P, I_SIGMA_EXT0, I_SIGMA_EXT_JUMP, I_TAU_STEPS,
                                PRESETS, Material)
from ..model.parameters import pack as stz_pack
from ..model.parameters import pack_rows as stz_pack_rows

DEFAULT_PRESET = "angular-quartz-sand"


@dataclass(frozen=True)
class InitialState:
    """The layer at t = 0 (paper Sec. V.C)."""
    mu: float = 1e-4
    chi: float = 0.18


# --- spec -----------------------------------------------------------------

TOP_KEYS = ("name", "description", "model", "material", "friction", "pressure", "initial", "loading",
            "vibration", "stress", "solver", "events", "regime", "clock_advance", "trajectory", "outputs")
MATERIAL_KEYS = ("preset", *(f.name for f in fields(Material)))
INITIAL_KEYS = ("mu", "chi")


def read_material(ctx, v: Any) -> tuple[Material, str]:
    """STZ's ``material``: a preset's name, or a mapping of a preset and
    changed fields; (material, label)."""
    import difflib

    if v is None:
        v = DEFAULT_PRESET
    if isinstance(v, str):
        if v not in PRESETS:
            near = difflib.get_close_matches(v, list(PRESETS), n=1)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            raise ctx.error("material", f"unknown preset {v!r}{hint} (known: {', '.join(PRESETS)})")
        return PRESETS[v], v
    d = _mapping(ctx, v, "material")
    _foreign_key(ctx, d, "material", "stz", MATERIAL_KEYS)
    _check_keys(ctx, d, list(MATERIAL_KEYS), "material")
    base_name = d.get("preset", DEFAULT_PRESET)
    if not isinstance(base_name, str) or base_name not in PRESETS:
        raise ctx.error("material.preset", f"expected one of {', '.join(PRESETS)}, got {_describe(base_name)}")
    base = PRESETS[base_name]
    names = MATERIAL_KEYS[1:]
    changes = {k: _number(ctx, d, k, "material") for k in names if k in d}
    changes = {k: x for k, x in changes.items() if x != getattr(base, k)}
    try:
        mat = base.replace(**changes)
    except ValueError as exc:
        raise ctx.error("material", str(exc)) from None
    label = base_name + ("" if not changes else " (" + ", ".join(f"{k}={x:g}" for k, x in changes.items()) + ")")
    return mat, label


def read_sections(ctx, d: dict, pressure: float, loading: tuple) -> dict:
    """material (with ``friction``) and initial of an STZ spec."""
    material, label = read_material(ctx, d.get("material"))
    friction = d.get("friction", True)
    if not isinstance(friction, bool):
        raise ctx.error("friction", f"expected true or false, got {_describe(friction)}")
    if "friction" in d and friction and material.xi0 == 0.0:
        raise ctx.error("friction", "friction: true contradicts the material's xi0 = 0 "
                        "(frictionless); drop one of them")
    if not friction:
        if isinstance(d.get("material"), dict) and d["material"].get("xi0", 0.0) != 0.0:
            raise ctx.error("friction", f"friction: false contradicts material.xi0 = {d['material']['xi0']}")
        material = material.replace(xi0=0.0)
        label += ", frictionless"
    ini = d.get("initial")
    if ini is None:
        initial = InitialState()
    else:
        di = _mapping(ctx, ini, "initial")
        _foreign_key(ctx, di, "initial", "stz", INITIAL_KEYS)
        _check_keys(ctx, di, INITIAL_KEYS, "initial")
        initial = InitialState(_number(ctx, di, "mu", "initial", default=1e-4),
                               _number(ctx, di, "chi", "initial", lo=0.0, lo_open=True, default=0.18))
    return dict(material=material, material_name=label, friction=friction, initial=initial)


def write_sections(exp) -> dict:
    # the label is "preset", "preset (changes)" or either + ", frictionless"
    material = {"preset": exp.material_name.split(" ")[0].rstrip(",")}
    material.update({f.name: getattr(exp.material, f.name) for f in fields(exp.material)
                     if exp.friction or f.name != "xi0"})      # friction: false says xi0 = 0
    return {"material": material, "friction": exp.friction, "initial": asdict(exp.initial)}


def example_spec() -> dict:
    return {"name": "stz-example", "pressure": 60,
            "loading": [{"shear_rate": 100, "until_strain": 0.5}]}


SPEC = SpecSchema(
    top_keys=TOP_KEYS, required=("pressure", "loading"),
    sections={"material": MATERIAL_KEYS, "initial": INITIAL_KEYS},
    loading_keys=("shear_rate", "shear_rate_end", "until_strain"), drive_units=("1/s", ""),
    drive_name="strain", rate_name="shear rate",
    loading_example="{shear_rate: 100, until_strain: 10}",
    chunk_key="chunk_strain", chunk_default=lambda material: 0.25,
    vibration=True, places_by_drive=True,
    read=read_sections, write=write_sections, example=example_spec)


# --- the law --------------------------------------------------------------

def _trajectory(t, Y, obs, schedule, exp) -> dict:
    return {"time_s": t, "strain": schedule.strain_at(t),
            "shear_stress_MPa": Y[:, 0] * schedule.pressure_at(t), "mu": Y[:, 0], "chi": Y[:, 1],
            "plastic_strain_rate": obs, "plastic_strain": Y[:, 2], "rho": schedule.rho_at(t)}


def _event_state(Y_on, Y_end) -> dict:
    return {"plastic_strain_released": Y_end[2] - Y_on[2], "chi_onset": Y_on[1],
            "chi_jump": Y_end[1] - Y_on[1]}


NAMES = Names("strain", "shear rate (1/s)", "peak_plastic_strain_rate",
              (r"Shear strain $\gamma$", 1.0), ("chi", r"Compactivity $\chi$", False))


def _example() -> tuple:
    from ..model.forcing import forcing_row
    return np.array([1e-4, 0.18, 0.0]), stz_pack(Material(), 60.0), forcing_row(0.0, 100.0)


def bind() -> Law:
    """The law's record, its compiled functions imported (numba)."""
    from ..model import stz
    return Law(
        name="stz",
        description="Shear-Transformation-Zone theory of sheared granular flow (Lieou et al. 2015)",
        state_names=("mu", "chi", "plastic_strain"),
        rates=stz.stz_rates, obs=stz.event_rate, switch=stz.yield_switch,
        obsw=stz.event_rate_and_switch, jump=stz.pressure_jump,
        elastic_index=I_G_OVER_P,
        stress_slots=(I_TAU_STEPS, I_SIGMA_EXT0, I_SIGMA_EXT_JUMP, I_FORCING_JUMP),
        new_workspace=stz.new_workspace,
        pack=lambda exp, pressure: stz_pack(exp.material, pressure),
        pack_rows=lambda exp, values, pressure: stz_pack_rows(exp.material, pressure,
                                                              section_values(values, "material")),
        initial_state=lambda exp: np.array([exp.initial.mu, exp.initial.chi, 0.0]),
        # mu and chi are of order 0.1-1, the plastic strain of order 1-10
        atol_scale=lambda exp: np.ones(3),
        trajectory=_trajectory,
        trajectory_columns=("time_s", "strain", "shear_stress_MPa", "mu", "chi", "plastic_strain_rate",
                            "plastic_strain", "rho"),
        event_state=_event_state,
        event_state_columns=("plastic_strain_released", "chi_onset", "chi_jump"),
        final_state=lambda y, exp: {"mu": float(y[0]), "chi": float(y[1]), "plastic_strain": float(y[2])},
        example=_example,
        names=NAMES,
        spec=SPEC,
        obs_rate_index=2,             # d plastic strain/dt is the observable
    )
