"""Rate-and-state seismicity-rate theory: the rate of earthquakes of a
population of nucleating faults under a stress history.

    J. H. Dieterich, "A constitutive law for rate of earthquake production
    and its application to earthquake clustering", J. Geophys. Res. 99,
    2601-2618 (1994).
    E. R. Heimisson & P. Segall, "Constitutive law for earthquake
    production based on rate-and-state friction: Dieterich 1994
    revisited", J. Geophys. Res. 123, 4141-4156 (2018).

With background stressing rate tau_dot, A sigma the direct-effect stress
and r the background rate, a Coulomb stress history dS(t) (dS(0) = 0)
gives (Heimisson & Segall 2018, their eq. 33 with a fixed A sigma)

    R(t) / r = K(t) / (1 + (1/t_a) int_0^t K(s) ds),
    K(t) = exp((tau_dot t + dS(t)) / (A sigma)),   t_a = A sigma / tau_dot,

and, since d/dt ln(1 + (1/t_a) int K) = R / (r t_a), the expected number
of events from 0 to t is exactly N(t) = r t_a ln(1 + (1/t_a) int_0^t K).

These functions take log K and log I, I = (1/t_a) int_0^t K (computed by
:mod:`triggering.seismicity.integral`): t_a is often thousands of years
while t is hours, so I is tiny and K huge after a large step; in logs,
with log1p, neither overflows nor cancels.  Stresses in MPa, times in s.
"""
from __future__ import annotations

import numpy as np

__all__ = ["aftershock_duration", "coulomb_stress_change", "log_rate_kernel", "rate_ratio",
           "expected_count", "dieterich_step_rate_ratio", "dieterich_step_count"]


def aftershock_duration(a_sigma: float, stressing_rate: float) -> float:
    """t_a = A sigma / tau_dot (s), the time over which the rate returns to
    the background after a step (Dieterich 1994, eq. 10)."""
    return a_sigma / stressing_rate


def coulomb_stress_change(shear, normal, friction: float):
    """The Coulomb stress change dS = d tau - f d sigma_n (MPa), the sign
    convention of ``stress:``: a positive shear change loads the fault, a
    positive normal change clamps it (so lowers dS).  A sigma is held
    fixed: the normal stress enters only through f (Dieterich 1994 sec. 5's
    Coulomb form; Heimisson & Segall 2018 sec. 4 give the full sigma(t)
    dependence this leaves out)."""
    return np.asarray(shear, dtype=float) - friction * np.asarray(normal, dtype=float)


def log_rate_kernel(t, stress_change, a_sigma: float, t_a: float):
    """ln K(t) = t / t_a + dS(t) / (A sigma) (tau_dot t / (A sigma) = t / t_a)."""
    return np.asarray(t, dtype=float) / t_a + np.asarray(stress_change, dtype=float) / a_sigma


def rate_ratio(log_K, log_I):
    """R / r = K / (1 + I) from ln K and ln I (ln I = -inf at t = 0)."""
    return np.exp(np.asarray(log_K, dtype=float) - np.logaddexp(0.0, log_I))


def expected_count(background_rate: float, t_a: float, log_I):
    """N(t) = r t_a ln(1 + I), from ln I (log1p without forming 1 + I)."""
    return background_rate * t_a * np.logaddexp(0.0, log_I)


def dieterich_step_rate_ratio(t, x: float, t_a: float):
    """R / r at time t after a Coulomb step x = dS / (A sigma) on a
    population in steady state (Dieterich 1994, eq. 12):
    1 / (1 + (e^-x - 1) e^(-t/t_a)); 1 before the step (t < 0).  Its
    denominator is taken as e^(-x - t/t_a) - expm1(-t/t_a): two positive
    terms (as written it cancels for a large x just after the step)."""
    t = np.asarray(t, dtype=float)
    tau = np.maximum(t, 0.0) / t_a
    after = 1.0 / (np.exp(-x - tau) - np.expm1(-tau))
    return np.where(t < 0, 1.0, after)


def dieterich_step_count(t, x: float, t_a: float, background_rate: float):
    """Events from the step to time t after it (Dieterich 1994, eq. 14):
    N = r t_a ln(1 + e^x (e^(t/t_a) - 1)), with expm1 and log1p."""
    t = np.maximum(np.asarray(t, dtype=float), 0.0)
    return background_rate * t_a * np.log1p(np.exp(x) * np.expm1(t / t_a))
