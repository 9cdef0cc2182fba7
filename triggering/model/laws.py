"""The constitutive laws, bound for the solvers and the analysis (the
contract is :class:`.base.Law`).

* ``stz``: the Shear-Transformation-Zone theory of a sheared, vibrated
  granular layer (Lieou et al., PRE 2015; :mod:`.stz`), driven at an
  imposed shear rate; the drive is the total shear strain.
* ``rate-and-state``: Dieterich-Ruina friction on a quasi-dynamic
  spring-slider (:mod:`.rate_state`), driven at a load-point velocity; the
  drive is the load-point displacement (m).
"""
from __future__ import annotations

import numpy as np

from . import rate_state as rs
from . import stz
from .base import Law
from .forcing import forcing_row
from .names import NAMES
from .parameters import (I_FORCING_JUMP, I_G_OVER_P, I_SIGMA_EXT0, I_SIGMA_EXT_JUMP, I_TAU_STEPS,
                         Material)
from .parameters import pack as stz_pack


# --- STZ ----------------------------------------------------------------

def _stz_trajectory(t, Y, obs, schedule, exp) -> dict:
    return {"time_s": t, "strain": schedule.strain_at(t),
            "shear_stress_MPa": Y[:, 0] * schedule.pressure_at(t), "mu": Y[:, 0], "chi": Y[:, 1],
            "plastic_strain_rate": obs, "plastic_strain": Y[:, 2], "rho": schedule.rho_at(t)}


def _stz_event_state(Y_on, Y_end) -> dict:
    return {"plastic_strain_released": Y_end[2] - Y_on[2], "chi_onset": Y_on[1],
            "chi_jump": Y_end[1] - Y_on[1]}


STZ = Law(
    name="stz",
    description="Shear-Transformation-Zone theory of sheared granular flow (Lieou et al. 2015)",
    state_names=("mu", "chi", "plastic_strain"),
    rates=stz.stz_rates, obs=stz.event_rate, switch=stz.yield_switch,
    obsw=stz.event_rate_and_switch, jump=stz.pressure_jump,
    elastic_index=I_G_OVER_P,
    stress_slots=(I_TAU_STEPS, I_SIGMA_EXT0, I_SIGMA_EXT_JUMP, I_FORCING_JUMP),
    new_workspace=stz.new_workspace,
    pack=lambda exp, pressure: stz_pack(exp.material, pressure),
    initial_state=lambda exp: np.array([exp.initial.mu, exp.initial.chi, 0.0]),
    # mu and chi are of order 0.1-1, the plastic strain of order 1-10
    atol_scale=lambda exp: np.ones(3),
    trajectory=_stz_trajectory,
    trajectory_columns=("time_s", "strain", "shear_stress_MPa", "mu", "chi", "plastic_strain_rate",
                        "plastic_strain", "rho"),
    event_state=_stz_event_state,
    event_state_columns=("plastic_strain_released", "chi_onset", "chi_jump"),
    final_state=lambda y, exp: {"mu": float(y[0]), "chi": float(y[1]), "plastic_strain": float(y[2])},
    example=lambda: (np.array([1e-4, 0.18, 0.0]), stz_pack(Material(), 60.0), forcing_row(0.0, 100.0)),
    names=NAMES["stz"],
)


# --- rate and state -----------------------------------------------------

def _theta(exp, psi):
    """theta = (Dc/V0) e^psi (s)."""
    return exp.material.dc / exp.material.v0 * np.exp(psi)


def _rs_initial(exp) -> np.ndarray:
    """psi from theta (given, or Dc/V at steady state), mu from rsf:balance."""
    m, v = exp.material, exp.initial.velocity
    theta = exp.initial.theta if exp.initial.theta is not None else m.dc / v
    mu = rs.friction(m, v, theta) + exp.spring.radiation_damping / exp.pressure * v
    return np.array([mu, np.log(m.v0 * theta / m.dc), 0.0, 0.0])


def _rs_trajectory(t, Y, obs, schedule, exp) -> dict:
    return {"time_s": t, "mu": Y[:, 0], "shear_stress_MPa": Y[:, 0] * schedule.pressure_at(t),
            "slip_velocity_m_s": obs, "slip_m": Y[:, 2], "theta_s": _theta(exp, Y[:, 1]),
            "load_point_displacement_m": Y[:, 3]}


def _rs_event_state(Y_on, Y_end) -> dict:
    # theta in units of Dc/V0 cancels in the ratio; the onset value needs
    # the material, so the catalog reports ln(theta_end/theta_onset)
    return {"slip_m": Y_end[2] - Y_on[2], "log_theta_change": Y_end[1] - Y_on[1]}


RATE_STATE = Law(
    name="rate-and-state",
    description="Dieterich-Ruina rate-and-state friction on a quasi-dynamic spring-slider",
    state_names=("mu", "psi", "slip", "load_point_displacement"),
    rates=rs.rate_state_rates, obs=rs.slip_rate, switch=rs.no_switch, obsw=rs.slip_rate_no_switch,
    jump=rs.stress_jump,
    elastic_index=rs.R_K_OVER_SIGMA,
    stress_slots=(rs.R_TAU_STEPS, rs.R_SIGMA_EXT0, rs.R_SIGMA_EXT_JUMP, rs.R_FORCING_JUMP),
    new_workspace=rs.new_workspace,
    pack=lambda exp, pressure: rs.pack(exp.material, exp.spring, pressure),
    initial_state=_rs_initial,
    # mu and psi = ln(V0 theta/Dc) are of order 1; slips are measured in Dc
    atol_scale=lambda exp: np.array([1.0, 1e3, 1e3 * exp.material.dc, 1e3 * exp.material.dc]),
    trajectory=_rs_trajectory,
    trajectory_columns=("time_s", "mu", "shear_stress_MPa", "slip_velocity_m_s", "slip_m", "theta_s",
                        "load_point_displacement_m"),
    event_state=_rs_event_state,
    event_state_columns=("slip_m", "log_theta_change"),
    final_state=lambda y, exp: {"mu": float(y[0]), "theta_s": float(_theta(exp, y[1])),
                                "slip_m": float(y[2]), "load_point_displacement_m": float(y[3])},
    example=lambda: (np.array([0.6, 0.0, 0.0, 0.0]),
                     rs.pack(rs.RateStateMaterial(), rs.Spring(1e3), 1.0), forcing_row(0.0, 1e-6)),
    names=NAMES["rate-and-state"],
)

LAWS = {law.name: law for law in (STZ, RATE_STATE)}


def law(name: str) -> Law:
    try:
        return LAWS[name]
    except KeyError:
        raise KeyError(f"unknown model {name!r}; known: {', '.join(LAWS)}") from None
