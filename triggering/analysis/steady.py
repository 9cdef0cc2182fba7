"""Steady sliding: the fixed point of eq:sdot and eq:xdot at an imposed rate.

At a fixed point of the two equations of motion under a constant imposed
shear rate gdot and a constant vibration intensity rho,

    d mu/dt  = 0   <=>  gdot_pl(mu, chi) = gdot          (eq:sdot, eq:v_pl)
    d chi/dt = 0                                         (eq:xdot at q = tau gdot)

This module solves those two equations directly, by root finding, instead
of integrating to late times: for a given chi the first fixes mu (gdot_pl
increases monotonically with mu), which leaves one equation in chi, whose
roots are bracketed on a grid and refined by Brent's method.  The
residual is the model's own right-hand side (:func:`triggering.model.stz.stz_core`), so a
fixed point here is a fixed point of what the integrator integrates.

With rho = 0 and xi0 = 0 the answer is chi_ss = chi_hat(tau gdot)
(eq:vft; Sec. II: the frictionless, unvibrated steady state); friction lowers it
(the xi term of eq:xdot), vibration pulls it towards chi_tilde at slow
rates, where r = exp(-q^2/rho) is close to 1.

Units: shear rate 1/s, pressure MPa.  Stability is that of the 2 x 2
Jacobian of (mu, chi) at the fixed point: a stable focus is the spiral of
Fig. 6(b), an unstable one a limit cycle around it (stick-slip).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.parameters import I_EPS0, I_R0, I_TAU, Material, pack
from ..model.stz import new_workspace, plastic_strain_rate, stz_core

__all__ = ["SteadyState", "steady_states", "steady_state", "steady_curve"]

# the chi grid on which roots of d chi/dt are bracketed, and its upper end
_GRID = 48
_CHI_TOP = 5.0


@dataclass(frozen=True)
class SteadyState:
    """A fixed point at imposed rate ``shear_rate`` (1/s): stress ratio
    ``mu``, compactivity ``chi``, shear stress ``mu p`` (MPa), and the
    eigenvalues (1/s) of the Jacobian of (mu, chi) there."""
    shear_rate: float
    pressure: float
    mu: float
    chi: float
    eigenvalues: tuple[complex, complex]

    @property
    def shear_stress(self) -> float:
        return self.mu * self.pressure

    @property
    def stable(self) -> bool:
        return all(ev.real < 0 for ev in self.eigenvalues)

    @property
    def spiral(self) -> bool:
        """A focus (complex eigenvalues): trajectories near it wind round it."""
        return any(abs(ev.imag) > 0 for ev in self.eigenvalues)


class _Model:
    """The right-hand side at a fixed imposed rate and vibration."""

    def __init__(self, material: Material, pressure: float, shear_rate: float, rho: float,
                 chi_tilde: float | None):
        if not shear_rate > 0:
            raise ValueError(f"a steady state needs a shear rate > 0 (1/s), got {shear_rate!r}")
        if rho < 0:
            raise ValueError(f"rho must be >= 0, got {rho!r}")
        if rho > 0 and not (chi_tilde and chi_tilde > 0):
            raise ValueError(f"a vibrated steady state needs chi_tilde > 0, got {chi_tilde!r}")
        self.P = pack(material, pressure)
        self.gdot, self.rho = float(shear_rate), float(rho)
        self.w = rho / chi_tilde if rho > 0 else 0.0
        self.ws = new_workspace()
        self.f = np.empty(3)
        self.J = np.empty((3, 3))
        self.y = np.zeros(3)
        # sup over mu of gdot_pl at fixed chi (eq:v_pl with T - m_eq -> 1) is
        # (4 eps0 R0 / tau) e^{-1/chi}: below this chi the layer cannot flow
        # at gdot however large mu is
        K = 4.0 * self.P[I_EPS0] * self.P[I_R0] / self.P[I_TAU]
        self.chi_min = 1.0 / math.log(K / self.gdot) if K > self.gdot else math.inf

    def rate(self, mu: float, chi: float) -> float:
        return plastic_strain_rate(mu, chi, self.P, self.rho)

    def mu_at(self, chi: float) -> float:
        """The mu with gdot_pl(mu, chi) = gdot (eq:v_pl), by bisection-Brent
        in ln mu; gdot_pl is increasing in mu."""
        from scipy.optimize import brentq
        g = lambda lm: self.rate(math.exp(lm), chi) - self.gdot   # noqa: E731
        lo, hi = math.log(1e-8), math.log(1.0)
        while g(hi) < 0:
            lo, hi = hi, hi + 2.0
            if hi > 60:
                return math.inf
        while g(lo) > 0:
            lo -= 4.0
            if lo < -700:
                return 0.0
        return math.exp(brentq(g, lo, hi, xtol=1e-15, rtol=1e-15, maxiter=200))

    def rhs(self, mu: float, chi: float, jac: bool = False):
        self.y[0], self.y[1] = mu, chi
        self.ws[:] = new_workspace()
        stz_core(self.y, self.P, self.gdot, self.rho, self.w, self.ws, self.f, self.J, jac)
        return self.f, self.J

    def chi_rate(self, chi: float) -> float:
        """d chi/dt on the curve d mu/dt = 0."""
        mu = self.mu_at(chi)
        if not math.isfinite(mu):
            return math.nan
        return float(self.rhs(mu, chi)[0][1])


def steady_states(material: Material, pressure: float, shear_rate: float, rho: float = 0.0,
                  chi_tilde: float | None = None) -> list[SteadyState]:
    """Every fixed point of eq:sdot and eq:xdot at the imposed shear rate
    (1/s), pressure (MPa) and vibration (rho, chi_tilde), in increasing chi.

    Roots of d chi/dt along d mu/dt = 0 are bracketed on a grid in chi from
    where the layer can first flow at this rate up to chi = 5 (further
    while d chi/dt > 0 there) and refined to round-off.  A fixed point closer to another than the grid spacing
    could be missed; none occurs for the paper's parameters."""
    from scipy.optimize import brentq

    m = _Model(material, pressure, shear_rate, rho, chi_tilde)
    lo = m.chi_min * (1.0 + 1e-9)
    if not math.isfinite(lo):
        return []
    top = max(_CHI_TOP, 2.0 * lo)
    while m.chi_rate(top) > 0 and top < 1e3:     # near q0, chi_hat and chi_ss grow without bound
        top *= 2.0
    grid = lo + (top - lo) * np.linspace(0.0, 1.0, _GRID) ** 2   # denser at small chi
    vals = [m.chi_rate(c) for c in grid]
    out = []
    for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
        if not (math.isfinite(fa) and math.isfinite(fb)) or fa * fb > 0 or fa == 0:
            continue
        chi = brentq(m.chi_rate, a, b, xtol=1e-14, rtol=1e-15, maxiter=200)
        mu = m.mu_at(chi)
        J = m.rhs(mu, chi, jac=True)[1][:2, :2]
        ev = np.linalg.eigvals(J)
        out.append(SteadyState(m.gdot, float(pressure), mu, chi, (complex(ev[0]), complex(ev[1]))))
    return out


def steady_state(material: Material, pressure: float, shear_rate: float, rho: float = 0.0,
                 chi_tilde: float | None = None) -> SteadyState:
    """The fixed point at this rate; if there are several, the stable one
    with the smallest chi, else the one with the smallest chi.  Raises
    ValueError if there is none (the rate cannot be sustained)."""
    states = steady_states(material, pressure, shear_rate, rho, chi_tilde)
    if not states:
        raise ValueError(f"no steady state at {shear_rate:g}/s, {pressure:g} MPa, rho = {rho:g}")
    stable = [s for s in states if s.stable]
    return (stable or states)[0]


def steady_curve(material: Material, pressure: float, shear_rates, rho: float = 0.0,
                 chi_tilde: float | None = None) -> dict[str, np.ndarray]:
    """Steady states over an array of shear rates: columns ``shear_rate``,
    ``mu``, ``chi``, ``shear_stress_MPa``, ``stable``, ``n_roots`` (the
    number of fixed points at that rate; the columns give the one
    :func:`steady_state` picks).  NaN where there is none."""
    rates = np.asarray(shear_rates, dtype=float)
    cols = {k: np.full(len(rates), np.nan) for k in ("mu", "chi", "shear_stress_MPa")}
    stable = np.zeros(len(rates), bool)
    n = np.zeros(len(rates), int)
    for i, g in enumerate(rates):
        states = steady_states(material, pressure, float(g), rho, chi_tilde)
        n[i] = len(states)
        if not states:
            continue
        s = ([s for s in states if s.stable] or states)[0]
        cols["mu"][i], cols["chi"][i], cols["shear_stress_MPa"][i] = s.mu, s.chi, s.shear_stress
        stable[i] = s.stable
    return {"shear_rate": rates, **cols, "stable": stable, "n_roots": n}
