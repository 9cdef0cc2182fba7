"""The plain-Python baseline the benchmarks time the project's solver against.

The paper's equations (Lieou, Elbanna, Langer & Carlson, Phys. Rev. E 92,
022209 (2015), Sec. V.A, parameters of Sec. V.C) written with ``math`` and
scipy only -- nothing from ``triggering.model`` -- the way a user without
this package would write them, and integrated with
``scipy.integrate.solve_ivp`` (finite-difference Jacobian):

* chi_hat(q), the inverse of eq:vft, by ``scipy.optimize.brentq`` at every
  call;
* m_eq by eq:m_eq: the paper's two-case form at rho = 0, and with
  vibration (rho > 0) the closed form rationalised to m_eq = 2T/(B + S)
  (B = 1 + (mu/mu0) T + rho/(2 R0), S the square root of eq:m_eq), which
  avoids the cancellation of B - S for small mu;
* the vibration term of eq:xdot only where rho > 0.

The forcing is piecewise: :func:`integrate_piecewise` restarts
``solve_ivp`` at every breakpoint (forcing jump or kink), as a careful
user would, with rho linear in t and chi_tilde constant on each piece.
Slip events come from solve_ivp ``events=`` (see :func:`baseline_events`).

Shared by ``bench_solver.py`` and ``work_precision.py``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

# Sec. V.C and Sec. III of the paper.
GRAIN_SIZE = 350e-6      # a, m
GRAIN_DENSITY = 1600.0   # rho_G, kg/m^3
SHEAR_MODULUS = 109.0    # G, MPa
R0 = 1.0
EPS0, EPS_Z, EPS1 = 1.5, 0.5, 0.3
A0 = 0.01                                    # eq:xdot, Y = A0 rho
MU1, MU2 = 0.3, 3.7e-3                       # eq:mu_0
XI0, TAU_F = 4e-3, 0.013                     # eq:xi (tau_f in s)
CHI_HAT0, CHI_HAT1, CHI_HATA = 0.3, 0.02, 0.33   # eq:alphaeff
VFT_A, Q0 = 2.0, 2.0                         # eq:vft
CHI_TILDE_OFF = 0.2                          # the paper's unvibrated chi_tilde


def inertial_time(pressure: float) -> float:
    """tau = a sqrt(rho_G / p) in s, p in MPa (Sec. IV)."""
    return GRAIN_SIZE * math.sqrt(GRAIN_DENSITY / (pressure * 1e6))


def mu_0(chi):
    """Yield-stress parameter mu_0 = mu_1 + mu_2 exp(1/chi), eq:mu_0."""
    return MU1 + MU2 * math.exp(1.0 / chi)


def orientational_bias(mu, chi):
    """T(mu, chi) = tanh(eps0 mu / (epsZ chi)), Sec. IV."""
    return math.tanh(EPS0 * mu / (EPS_Z * chi))


def m_eq(mu, T, mu0, rho=0.0):
    """Stationary STZ orientation, eq:m_eq.  At rho = 0 the paper's
    two-case form (T below yield, mu_0/mu at and above it); for rho > 0
    eq:m_eq as 2T/(B + S), which is (mu0/2mu)(B - S) without its
    cancellation."""
    y = (mu / mu0) * T
    if rho == 0.0:
        return T if y < 1.0 else mu0 / mu
    c = rho / (2.0 * R0)
    B = 1.0 + y + c
    S = math.sqrt((1.0 - y) ** 2 + 2.0 * c * (1.0 + y) + c * c)   # sqrt(B^2 - 4y)
    return 2.0 * T / (B + S)


def vft_residual(chi_h, log_q0_over_q):
    """A/chi_hat + alpha_eff(chi_hat) - ln(q0/q): zero at chi_hat(q), from
    eq:vft and eq:alphaeff.  Decreasing in chi_hat on (chi_hat0, inf)."""
    u = chi_h - CHI_HAT0
    alpha = CHI_HAT1 / u * math.exp(-3.0 * u / (CHI_HATA - CHI_HAT0))
    return VFT_A / chi_h + alpha - log_q0_over_q


def chi_hat(q):
    """Steady-state compactivity chi_hat(q): the root of eq:vft, by brentq.

    Bracket: chi_hat0 + 1e-5 (where alpha_eff > 2000 exceeds any ln(q0/q)
    a double can produce) and an upper end doubled until the residual is
    negative.  q <= 0 gives chi_hat0 (the q -> 0 limit; it only multiplies
    a vanishing noise there), q >= q0 gives +inf (eq:vft diverges).
    """
    if q <= 0.0:
        return CHI_HAT0
    if q >= Q0:
        return math.inf
    L = math.log(Q0 / q)
    lo, hi = CHI_HAT0 + 1e-5, CHI_HAT0 + 1.0
    while vft_residual(hi, L) > 0.0:
        lo, hi = hi, 2.0 * hi
    return brentq(vft_residual, lo, hi, args=(L,), xtol=1e-14, rtol=4 * np.finfo(float).eps)


class PlainRHS:
    """dy/dt for y = (mu, chi, gamma_pl) at pressure ``pressure`` (MPa),
    imposed shear rate ``shear_rate`` (1/s) and frictional noise xi0:
    eq:sdot, eq:xdot, eq:v_pl, with Gamma from eq:Gamma (second form),
    q = tau gdot_pl and xi from eq:xi.  Counts its calls (solve_ivp's
    ``nfev`` leaves out the finite-difference Jacobian's calls for Radau
    and BDF).  The vibration of the current piece is set by
    :meth:`set_forcing`; NaN outside chi > 0, which makes the implicit
    solvers reject the step."""

    def __init__(self, pressure: float, shear_rate: float, xi0: float = XI0):
        self.pressure = pressure
        self.shear_rate = shear_rate
        self.xi0 = xi0
        self.tau = inertial_time(pressure)
        self.calls = 0
        self.set_forcing()

    def set_forcing(self, t0: float = 0.0, rho: float = 0.0, rho_slope: float = 0.0,
                    chi_tilde: float = CHI_TILDE_OFF) -> None:
        """rho(t) = rho + rho_slope (t - t0) from now on."""
        self.t0, self.rho0, self.rho_slope, self.chi_tilde = t0, rho, rho_slope, chi_tilde

    def rho(self, t: float) -> float:
        if self.rho_slope == 0.0:
            return self.rho0
        return max(self.rho0 + self.rho_slope * (t - self.t0), 0.0)

    def plastic_strain_rate(self, mu, chi, rho):
        """gdot_pl = (4 eps0 / tau) e^{-1/chi} R0 (T - m_eq), eq:v_pl, in 1/s."""
        mu0 = mu_0(chi)
        T = orientational_bias(mu, chi)
        return 4.0 * EPS0 / self.tau * math.exp(-1.0 / chi) * R0 * (T - m_eq(mu, T, mu0, rho))

    def __call__(self, t, y):
        self.calls += 1
        mu, chi = y[0], y[1]
        if not chi > 0.0:
            return np.full(3, np.nan)
        tau = self.tau
        rho = self.rho(t)
        mu0 = mu_0(chi)
        T = orientational_bias(mu, chi)
        deficit = T - m_eq(mu, T, mu0, rho)                          # T - m_eq
        boltz = math.exp(-1.0 / chi)
        gdot_pl = 4.0 * EPS0 / tau * boltz * R0 * deficit             # eq:v_pl
        gamma = 2.0 * mu / mu0 * R0 * deficit                         # eq:Gamma
        q = tau * gdot_pl
        ratio = chi / chi_hat(q)
        xi = self.xi0 * math.tanh((TAU_F * gdot_pl) ** 2)             # eq:xi
        chidot = 2.0 * EPS0 * mu0 * boltz / (tau * EPS1) * (gamma * (1.0 - ratio) - xi * ratio)
        if rho > 0.0:                                                 # eq:xdot, second line
            chidot += A0 * rho / (tau * EPS1) * (1.0 - math.exp(-q * q / rho) * chi / self.chi_tilde)
        mudot = SHEAR_MODULUS / self.pressure * (self.shear_rate - gdot_pl)   # eq:sdot
        return np.array([mudot, chidot, gdot_pl])


def rate_crossing(rhs: PlainRHS, multiple: float, direction: float):
    """solve_ivp event function: gdot_pl - multiple * gdot."""
    def g(t, y):
        return rhs.plastic_strain_rate(y[0], y[1], rhs.rho(t)) - multiple * rhs.shear_rate
    g.direction = direction
    return g


@dataclass(frozen=True)
class Piece:
    """One stretch between breakpoints: rho(t) = rho + rho_slope (t - a)."""
    a: float
    b: float
    rho: float = 0.0
    rho_slope: float = 0.0
    chi_tilde: float = CHI_TILDE_OFF


@dataclass
class BaselineSolution:
    """The solve_ivp solutions of the pieces, in time order."""
    sols: list
    calls: int
    status: int = 0
    message: str = ""

    @property
    def steps(self) -> int:
        return sum(len(s.t) - 1 for s in self.sols)

    @property
    def y_end(self) -> np.ndarray:
        return self.sols[-1].y[:, -1]


def integrate_piecewise(rhs: PlainRHS, method: str, rtol: float, pieces: list[Piece], y0,
                        on: float = 10.0, off: float = 2.0) -> BaselineSolution:
    """solve_ivp on ``rhs`` piece by piece (a fresh call at every breakpoint,
    the state carried over), atol = 1e-3 rtol, finite-difference Jacobian,
    with three crossings of gdot_pl watched: ``on`` gdot upward (onset
    candidates), ``off`` gdot downward (end candidates), gdot either way
    (d mu/dt = 0: the exact stress extrema).  Stops at the first failure."""
    rhs.calls = 0
    events = [rate_crossing(rhs, on, 1.0), rate_crossing(rhs, off, -1.0),
              rate_crossing(rhs, 1.0, 0.0)]
    out = BaselineSolution([], 0)
    y = np.asarray(y0, dtype=float)
    with np.errstate(over="ignore"):
        # scipy's finite-difference Jacobian grows its step for the gamma_pl
        # column without bound, because no equation depends on gamma_pl
        # (that column is identically zero, so the overflow is harmless)
        for p in pieces:
            rhs.set_forcing(p.a, p.rho, p.rho_slope, p.chi_tilde)
            sol = solve_ivp(rhs, (p.a, p.b), y, method=method, rtol=rtol, atol=1e-3 * rtol,
                            events=events)
            out.sols.append(sol)
            if sol.status != 0:
                out.status, out.message = sol.status, f"at t = {sol.t[-1]:.9g} s: {sol.message}"
                break
            y = sol.y[:, -1]
            if not np.all(np.isfinite(sol.y)):   # LSODA can step on through a NaN
                bad = sol.t[np.flatnonzero(~np.all(np.isfinite(sol.y), axis=0))[0]]
                out.status, out.message = -1, f"non-finite state from t = {bad:.9g} s on"
                break
    out.calls = rhs.calls
    return out


def baseline_events(sols, pressure: float) -> pd.DataFrame:
    """Slip events from solve_ivp solutions (in time order), as the project
    defines them.

    The step points and the located crossings are merged in time order.
    With hysteresis, an onset (10 gdot upward) counts only when no event is
    open, and an end (2 gdot downward) only when one is: an onset needs the
    rate to have fallen below 2 gdot since the previous onset.  Peak stress:
    the largest mu p over the points between the previous end (or t = 0)
    and the onset; minimum stress: the smallest between the onset and the
    next onset (or the end of the run).  The stress extrema between step
    points are exact because the gdot crossings (mu_dot = 0) are points.
    """
    marks = []
    for sol in sols:
        marks += [(t, -1, y[0]) for t, y in zip(sol.t, sol.y.T)]
        for kind, (te, ye) in enumerate(zip(sol.t_events, sol.y_events)):
            marks += [(t, kind, y[0]) for t, y in zip(te, ye)]
    marks.sort(key=lambda m: m[0])
    onsets, peaks, lows = [], [], []
    in_event = False
    peak, low = -math.inf, math.inf
    for t, kind, mu in marks:
        peak, low = max(peak, mu), min(low, mu)
        if kind == 0 and not in_event:
            if onsets:
                lows.append(low)
            onsets.append(t)
            peaks.append(peak)
            low, in_event = mu, True
        elif kind == 1 and in_event:
            peak, in_event = mu, False
    if onsets:
        lows.append(low)
    peak_s, low_s = np.array(peaks) * pressure, np.array(lows) * pressure
    return pd.DataFrame({"onset_time_s": np.array(onsets), "peak_stress_MPa": peak_s,
                         "min_stress_MPa": low_s, "stress_drop_MPa": peak_s - low_s})
