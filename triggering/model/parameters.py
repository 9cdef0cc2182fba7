"""Material parameters of the STZ granular-flow model.

Every value of Sec. V.C ("Results") of Lieou, Elbanna, Langer & Carlson,
Phys. Rev. E 92, 022209 (2015), for angular quartz sand, and the
frictionless variant the paper compares it with (``xi0 = 0``, otherwise
identical).  Units: SI except stresses (MPa), which is how the paper quotes
them; pressures elsewhere in the package are in MPa too.

The numerical core receives these values packed into a flat ``float64``
array (:func:`pack`), indexed by the ``I_*`` constants below, which numba
folds into compile-time constants.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields

import numpy as np

__all__ = ["Material", "PRESETS", "preset", "pack", "pack_rows", "inertial_time"]


def _p(symbol: str, unit: str, doc: str, default: float):
    return dataclasses.field(default=default, metadata={"symbol": symbol, "unit": unit, "doc": doc})


@dataclass(frozen=True)
class Material:
    """Material parameters (paper Sec. V.C unless noted).  Frozen: derive
    variants with :meth:`replace`."""

    # grains and elasticity
    grain_size: float = _p("a", "m", "characteristic grain diameter", 350e-6)
    grain_density: float = _p("rho_G", "kg/m^3", "grain material density", 1600.0)
    shear_modulus: float = _p("G", "MPa", "aggregate shear modulus, eq:sdot", 109.0)
    # STZ rate factors
    R0: float = _p("R_0", "1", "STZ flipping rate factor C(mu, chi) ~ R_0, eq:Gamma", 1.0)
    eps0: float = _p("epsilon_0", "1", "plastic strain per STZ flip, eq:v_pl", 1.5)
    epsZ: float = _p("epsilon_Z", "1", "STZ excess volume / a^3, in T = tanh(eps0 mu / epsZ chi)", 0.5)
    eps1: float = _p("epsilon_1", "1", "volumetric expansion coefficient, eq:xdot", 0.3)
    A0: float = _p("A_0", "1", "vibrational work per noise strength, Y = A_0 rho, eq:xdot", 0.01)
    # yield-stress parameter mu_0(chi) = mu1 + mu2 exp(1/chi), eq:mu_0
    mu1: float = _p("mu_1", "1", "large-chi limit of mu_0, eq:mu_0", 0.3)
    mu2: float = _p("mu_2", "1", "prefactor of exp(1/chi) in mu_0, eq:mu_0", 3.7e-3)
    # frictional noise xi = xi0 tanh[(tau_f gdot_pl)^2], eq:xi
    xi0: float = _p("xi_0", "1", "saturated frictional noise strength, eq:xi (0: frictionless)", 4e-3)
    tau_f: float = _p("tau_f", "s", "time scale of frictional compaction, eq:xi", 0.013)
    # shear-rate dilation chi_hat(q), eq:vft and eq:alphaeff (Sec. III)
    chi_hat0: float = _p("chi_hat_0", "1", "slow-shear limit of chi_hat, eq:alphaeff", 0.3)
    chi_hat1: float = _p("chi_hat_1", "1", "amplitude of alpha_eff, eq:alphaeff", 0.02)
    chi_hatA: float = _p("chi_hat_A", "1", "decay scale of alpha_eff, eq:alphaeff", 0.33)
    A: float = _p("A", "1", "VFT activation constant, eq:vft", 2.0)
    q0: float = _p("q_0", "1", "VFT rate prefactor; chi_hat diverges as q -> q_0, eq:vft", 2.0)

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
                raise ValueError(f"material parameter {f.name!r} must be a finite number, got {v!r}")
        for bad, why in _range_rules(vars(self)):
            if bad:
                raise ValueError(why())

    def replace(self, **changes) -> "Material":
        return dataclasses.replace(self, **changes)

    @classmethod
    def describe(cls) -> dict[str, dict]:
        """Symbol, unit and meaning of every field (for docs and error messages)."""
        return {f.name: dict(f.metadata) for f in fields(cls)}


def _range_rules(m):
    """Material's range rules on the numbers ``m`` (field -> value, or an
    array of values: one a row of :func:`pack_rows`), in the order checked:
    (bad, why) pairs, ``bad`` a bool (or a bool array), ``why()`` the
    message of a scalar ``m``."""
    for name in ("grain_size", "grain_density", "shear_modulus", "R0", "eps0", "epsZ", "eps1", "A", "q0",
                 "chi_hat1"):
        yield m[name] <= 0, lambda name=name: f"material parameter {name!r} must be > 0, got {m[name]!r}"
    for name in ("A0", "mu1", "mu2", "xi0", "tau_f", "chi_hat0"):
        yield m[name] < 0, lambda name=name: f"material parameter {name!r} must be >= 0, got {m[name]!r}"
    yield (m["mu1"] + m["mu2"] <= 0,
           lambda: "mu_0 = mu1 + mu2 exp(1/chi) must be positive: mu1 and mu2 cannot both be 0")
    yield (m["chi_hatA"] <= m["chi_hat0"],
           lambda: f"chi_hatA ({m['chi_hatA']}) must exceed chi_hat0 ({m['chi_hat0']}), eq:alphaeff")


PRESETS: dict[str, Material] = {
    "angular-quartz-sand": Material(),
    # Sec. V.C: "frictionless spherical beads ... with xi_0 = 0 and otherwise
    # identical material parameters"
    "frictionless-beads": Material(xi0=0.0),
}


def preset(name: str) -> Material:
    try:
        return PRESETS[name]
    except KeyError:
        raise KeyError(f"unknown material preset {name!r}; known: {', '.join(PRESETS)}") from None


def inertial_time(material: Material, pressure_mpa: float) -> float:
    """tau = a sqrt(rho_G / p) in seconds (Sec. IV, after eq:master)."""
    return material.grain_size * math.sqrt(material.grain_density / (pressure_mpa * 1e6))


# Index of each packed value in the parameter array handed to the compiled core.
# Written by the schedule, read by the state jump (MPa): I_TAU_STEPS, the
# static shear stress so far (the steps, and the jumps of sampled forcing at
# its ends); I_SIGMA_EXT0, the transient normal stress perturbation at the
# interval's start, and I_SIGMA_EXT_JUMP, its jump there (sampled forcing
# starting or ending); I_FORCING_JUMP, nonzero where any sampled forcing
# (rho too) jumps at the interval's start.
(I_TAU, I_G_OVER_P, I_R0, I_EPS0, I_K_T, I_EPS1, I_A0, I_MU1, I_MU2, I_XI0, I_TAU_F,
 I_CHI0, I_CHI1, I_CHIA, I_A, I_Q0, I_PRESSURE, I_TAU_STEPS, I_SIGMA_EXT0, I_SIGMA_EXT_JUMP,
 I_FORCING_JUMP, N_PARAMS) = range(22)


def pack(material: Material, pressure_mpa: float) -> np.ndarray:
    """Flatten ``material`` at pressure ``p`` into the array the compiled
    right-hand side reads.  Pressure enters only through tau and G/p."""
    return _pack(vars(material), pressure_mpa, ())


def pack_rows(material: Material, pressure_mpa: float, values: dict) -> tuple[np.ndarray, np.ndarray]:
    """:func:`pack` of ``material`` with the fields ``values`` (name -> one
    number a row) set, every row at once: (rows, bad), each row
    :func:`pack`'s of that material to the bit (the same operations, on
    arrays), ``bad`` the rows whose material breaks a rule of
    :class:`Material` (its own message: :func:`pack` of that material)."""
    m = {**vars(material), **{k: np.asarray(v, dtype=float) for k, v in values.items()}}
    shape = np.broadcast_shapes(*(np.shape(v) for v in values.values()))
    bad = np.zeros(shape, dtype=bool)
    for v in values.values():
        bad |= ~np.isfinite(v)
    with np.errstate(invalid="ignore"):
        for b, _ in _range_rules(m):
            bad |= b
    return _pack(m, pressure_mpa, shape), bad


def _pack(m, pressure_mpa: float, shape: tuple) -> np.ndarray:
    """:func:`pack` of the numbers ``m`` (field -> value; or arrays of
    ``shape``: rows, returned as (rows, N_PARAMS))."""
    if not pressure_mpa > 0:
        raise ValueError(f"pressure must be > 0 MPa, got {pressure_mpa!r}")
    P = np.empty((N_PARAMS, *shape))
    # inertial_time's operations, in its order (both square roots correctly rounded)
    sqrt = math.sqrt if shape == () else np.sqrt
    P[I_TAU] = m["grain_size"] * sqrt(m["grain_density"] / (pressure_mpa * 1e6))
    P[I_G_OVER_P] = m["shear_modulus"] / pressure_mpa
    P[I_R0] = m["R0"]
    P[I_EPS0] = m["eps0"]
    P[I_K_T] = m["eps0"] / m["epsZ"]
    P[I_EPS1] = m["eps1"]
    P[I_A0] = m["A0"]
    P[I_MU1] = m["mu1"]
    P[I_MU2] = m["mu2"]
    P[I_XI0] = m["xi0"]
    P[I_TAU_F] = m["tau_f"]
    P[I_CHI0] = m["chi_hat0"]
    P[I_CHI1] = m["chi_hat1"]
    P[I_CHIA] = m["chi_hatA"]
    P[I_A] = m["A"]
    P[I_Q0] = m["q0"]
    P[I_PRESSURE] = pressure_mpa
    P[I_TAU_STEPS] = 0.0
    P[I_SIGMA_EXT0] = 0.0
    P[I_SIGMA_EXT_JUMP] = 0.0
    P[I_FORCING_JUMP] = 0.0
    return P if shape == () else np.ascontiguousarray(P.T)
