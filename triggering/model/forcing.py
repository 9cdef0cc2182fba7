"""Forcing of the layer between two breakpoints: imposed drive rate,
vibration intensity and stress perturbations as functions of time.

One breakpoint interval is described by a flat ``float64`` row ``F`` (see
the ``FT_*`` layout) that the compiled right-hand side evaluates at any t:

* the shear rate is linear in t (constant segments, steps, holds, ramps);
* rho has a part linear in t (on/off windows, and sampled records, whose
  samples are breakpoints and are joined linearly, so no peak is smeared
  or stepped over) plus analytic pulses (Tukey/Hann and Gaussian
  envelopes) that overlap the interval;
* with several pulses at once their intensities add, and so do their
  vibrational terms of eq:xdot: sum_i A0 rho_i [1 - r chi/chi_tilde_i]
  = A0 [rho - r chi w] with w = sum_i rho_i / chi_tilde_i.  The effective
  chi_tilde is therefore the rho-weighted harmonic mean rho / w, which is
  each pulse's own value where it acts alone and varies smoothly where
  pulses overlap.  (r = exp(-q^2/rho) uses the total rho.)
* the transient stress perturbations (issue 12; the static ones, steps,
  are state jumps at breakpoints and live in the parameter rows): a shear
  perturbation enters the equations only through its rate d tau_ext/dt,
  a normal one through its value sigma_ext and rate.  Each has a part
  linear in t (sampled records) plus analytic pulses after the vibration
  pulses in the row (:func:`stress_perturbation`).  ``FT_STRESS`` is 0
  where there is none, so a law skips their terms at the cost of one test.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

# Row layout.  Times are absolute (s); slopes per second from FT_T0.
# FT_TAU, FT_TAU_RATE: the shear stress perturbation (MPa) at FT_T0 and its
# rate (MPa/s); FT_SIG, FT_SIG_SLOPE: the normal one; FT_NPULSE vibration
# pulses, then FT_NSTRESS stress pulses, from FT_PULSE0.
(FT_T0, FT_GDOT, FT_GDOT_SLOPE, FT_RHO, FT_RHO_SLOPE, FT_W, FT_W_SLOPE, FT_STRESS, FT_TAU,
 FT_TAU_RATE, FT_SIG, FT_SIG_SLOPE, FT_NPULSE, FT_NSTRESS, FT_PULSE0) = range(15)
# Each analytic pulse: kind, start, end, peak (rho; MPa for stress), shape
# parameter, and PK_AUX: 1/chi_tilde for a vibration pulse, the component
# (COMPONENT_SHEAR, COMPONENT_NORMAL) for a stress pulse.
PK_KIND, PK_START, PK_END, PK_AMP, PK_SHAPE, PK_AUX, PULSE_STRIDE = range(7)
KIND_TUKEY, KIND_GAUSSIAN = 1.0, 2.0
COMPONENT_SHEAR, COMPONENT_NORMAL = 0.0, 1.0
# A Gaussian is cut where it has fallen to exp(-GAUSS_CUT^2/2) = 1.3e-14 of its peak.
GAUSS_CUT = 8.0

# error_model="numpy" on every compiled model function, as on the kernel: a
# division by zero gives inf or nan (a rejected step), never an exception,
# whether a function is first compiled from Python or inside the kernel.



@njit(cache=True, error_model="numpy")
def tukey_envelope(t, start, end, taper):
    """Tukey window on [start, end]: cosine tapers over the fraction
    ``taper`` of the length (half at each end), flat between; taper = 1 is
    the Hann window sin^2, taper = 0 the rectangular window."""
    if t < start or t > end:
        return 0.0
    x = (t - start) / (end - start)
    half = 0.5 * taper
    if x < half:
        return 0.5 * (1.0 - math.cos(math.pi * x / half))
    if x > 1.0 - half:
        return 0.5 * (1.0 - math.cos(math.pi * (1.0 - x) / half))
    return 1.0


@njit(cache=True, error_model="numpy")
def gaussian_envelope(t, start, end, sigma):
    """exp(-(t - c)^2 / (2 sigma^2)), c the midpoint of [start, end] (the
    cut points c -+ GAUSS_CUT sigma)."""
    if t < start or t > end:
        return 0.0
    z = (t - 0.5 * (start + end)) / sigma
    return math.exp(-0.5 * z * z)


@njit(cache=True, error_model="numpy")
def tukey_envelope_rate(t, start, end, taper):
    """d/dt of :func:`tukey_envelope` (0 on the flat top and outside)."""
    if t < start or t > end:
        return 0.0
    length = end - start
    x = (t - start) / length
    half = 0.5 * taper
    if x < half:
        return 0.5 * math.pi / (half * length) * math.sin(math.pi * x / half)
    if x > 1.0 - half:
        return -0.5 * math.pi / (half * length) * math.sin(math.pi * (1.0 - x) / half)
    return 0.0


@njit(cache=True, error_model="numpy")
def gaussian_envelope_rate(t, start, end, sigma):
    """d/dt of :func:`gaussian_envelope`."""
    if t < start or t > end:
        return 0.0
    z = (t - 0.5 * (start + end)) / sigma
    return -z / sigma * math.exp(-0.5 * z * z)


@njit(cache=True, error_model="numpy", inline="always")
def forcing_at(t, F):
    """(gdot, rho, w) at time t: imposed shear rate (1/s), total vibration
    intensity rho and w = sum_i rho_i / chi_tilde_i."""
    dt = t - F[FT_T0]
    gdot = F[FT_GDOT] + F[FT_GDOT_SLOPE] * dt
    rho = F[FT_RHO] + F[FT_RHO_SLOPE] * dt
    w = F[FT_W] + F[FT_W_SLOPE] * dt
    for k in range(int(F[FT_NPULSE])):
        b = FT_PULSE0 + k * PULSE_STRIDE
        kind = F[b + PK_KIND]
        if kind == KIND_TUKEY:
            env = tukey_envelope(t, F[b + PK_START], F[b + PK_END], F[b + PK_SHAPE])
        else:
            env = gaussian_envelope(t, F[b + PK_START], F[b + PK_END], F[b + PK_SHAPE])
        r = F[b + PK_AMP] * env
        rho += r
        w += r * F[b + PK_AUX]
    # linear pieces of non-negative samples are non-negative; guard round-off
    return gdot, max(rho, 0.0), max(w, 0.0)


# not inlined: the laws call it only on rows that have stress transients,
# and one copy of it in a kernel (not one per call site) keeps compiling cheap
@njit(cache=True, error_model="numpy")
def stress_perturbation(t, F):
    """The transient stress perturbations at time t: (tau_ext, d tau_ext/dt,
    sigma_ext, d sigma_ext/dt) in MPa and MPa/s; zeros where
    ``F[FT_STRESS]`` is 0.  The static part (steps) is not here: it is in
    the state and the parameter rows."""
    if F[FT_STRESS] == 0.0:
        return 0.0, 0.0, 0.0, 0.0
    dt = t - F[FT_T0]
    tau = F[FT_TAU] + F[FT_TAU_RATE] * dt
    tau_rate = F[FT_TAU_RATE]
    sig = F[FT_SIG] + F[FT_SIG_SLOPE] * dt
    sig_rate = F[FT_SIG_SLOPE]
    base = FT_PULSE0 + PULSE_STRIDE * int(F[FT_NPULSE])
    for k in range(int(F[FT_NSTRESS])):
        b = base + k * PULSE_STRIDE
        a, e, shape = F[b + PK_START], F[b + PK_END], F[b + PK_SHAPE]
        if F[b + PK_KIND] == KIND_TUKEY:
            env = tukey_envelope(t, a, e, shape)
            rate = tukey_envelope_rate(t, a, e, shape)
        else:
            env = gaussian_envelope(t, a, e, shape)
            rate = gaussian_envelope_rate(t, a, e, shape)
        amp = F[b + PK_AMP]
        if F[b + PK_AUX] == COMPONENT_SHEAR:
            tau += amp * env
            tau_rate += amp * rate
        else:
            sig += amp * env
            sig_rate += amp * rate
    return tau, tau_rate, sig, sig_rate


def forcing_row(t0: float, gdot: float, gdot_slope: float = 0.0, rho: float = 0.0,
                rho_slope: float = 0.0, w: float = 0.0, w_slope: float = 0.0,
                pulses=(), width: int | None = None) -> np.ndarray:
    """Build one row without stress perturbations.  ``pulses``: tuples
    (kind, start, end, amp, shape, 1/chi_tilde)."""
    n = FT_PULSE0 + PULSE_STRIDE * len(pulses)
    F = np.zeros(max(n, width or 0))
    F[FT_T0], F[FT_GDOT], F[FT_GDOT_SLOPE] = t0, gdot, gdot_slope
    F[FT_RHO], F[FT_RHO_SLOPE], F[FT_W], F[FT_W_SLOPE] = rho, rho_slope, w, w_slope
    F[FT_NPULSE] = len(pulses)
    for k, p in enumerate(pulses):
        F[FT_PULSE0 + k * PULSE_STRIDE: FT_PULSE0 + (k + 1) * PULSE_STRIDE] = p
    return F
