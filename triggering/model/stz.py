"""The STZ equations of motion for a sheared, vibrated granular layer.

Lieou, Elbanna, Langer & Carlson, "Stick-slip instabilities in sheared
granular flow: the role of friction and acoustic vibrations",
Phys. Rev. E 92, 022209 (2015).  Equation labels are the paper's.

State ``y = (mu, chi, gamma_pl)``: stress ratio mu = s/p, dimensionless
compactivity chi, accumulated plastic strain gamma_pl.  Time in seconds.

    d mu/dt      = (G/p) (gdot - gdot_pl)                          eq:sdot
    d chi/dt     = 2 eps0 mu0 e^{-1/chi} / (tau eps1)
                     [Gamma (1 - chi/chi_hat) - xi chi/chi_hat]
                   + A0 rho / (tau eps1) [1 - e^{-q^2/rho} chi/chi_tilde]   eq:xdot
    d gamma_pl/dt = gdot_pl                                        eq:v_pl

Stress perturbations (issue 12; the paper holds p and the loading fixed):
a shear perturbation s_ext(t) adds its rate to eq:sdot, a normal one makes
the pressure p(t) = p + sigma_ext(t), and with mu = s/p::

    d mu/dt = (G/p)(gdot - gdot_pl) + (d s_ext/dt)/p - mu (dp/dt)/p

with G/p and the inertial time tau = a sqrt(rho_G/p) at the current p
(:func:`stress_terms`); a step is a jump of the state (:func:`pressure_jump`).

Every function is a pure scalar function compiled with numba; each returns
its value together with the partial derivatives the analytic Jacobian needs.
Two numerical precautions run through the module:

* ``e^{1/chi}`` is never formed: mu0 only appears as mu0 e^{-1/chi} =
  mu1 e^{-1/chi} + mu2 and as mu/mu0 = mu e^{-1/chi} / (mu1 e^{-1/chi} + mu2),
  both finite for any chi > 0.
* T - m_eq, the driving term of eq:v_pl, is computed in a form free of
  cancellation (see :func:`bias_deficit`), so the creep rate below yield and
  with rho > 0 keeps full relative precision.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .forcing import FT_STRESS, forcing_at, forcing_row, stress_perturbation
from .parameters import (I_A, I_A0, I_CHI0, I_CHI1, I_CHIA, I_EPS0, I_EPS1, I_G_OVER_P,
                         I_FORCING_JUMP, I_K_T, I_MU1, I_MU2, I_PRESSURE, I_Q0, I_R0,
                         I_SIGMA_EXT0, I_SIGMA_EXT_JUMP, I_TAU, I_TAU_F, I_TAU_STEPS, I_XI0)

_SMALLEST_S = 1e-300

# error_model="numpy" on every compiled model function, as on the kernel: a
# division by zero gives inf or nan (a rejected step), never an exception,
# whether a function is first compiled from Python or inside the kernel.



@njit(cache=True, error_model="numpy")
def mu_0_boltzmann(chi, mu1, mu2):
    """mu_0(chi) e^{-1/chi} = mu1 e^{-1/chi} + mu2 (eq:mu_0), and its
    chi-derivative.  Returns (value, d/dchi, e^{-1/chi})."""
    e = math.exp(-1.0 / chi)
    de = e / (chi * chi)
    return mu1 * e + mu2, mu1 * de, e


@njit(cache=True, error_model="numpy")
def mu_0(chi, mu1, mu2):
    """Yield-stress parameter mu_0 = mu1 + mu2 e^{1/chi} (eq:mu_0).  For
    display only: the equations of motion use :func:`mu_0_boltzmann`."""
    return mu1 + mu2 * math.exp(1.0 / chi)


@njit(cache=True, error_model="numpy")
def calT(mu, chi, kT):
    """T(mu, chi) = tanh(eps0 mu / (epsZ chi)) (Sec. IV, from eq:calT and the
    second law), with kT = eps0/epsZ.  Returns (T, dT/dmu, dT/dchi)."""
    a = kT * mu / chi
    T = math.tanh(a)
    sech2 = 1.0 - T * T
    return T, kT / chi * sech2, -a / chi * sech2


@njit(cache=True, error_model="numpy")
def bias_deficit(y, c):
    """phi = (T - m_eq)/T from eq:m_eq, with y = (mu/mu0) T and c = rho/(2 R0).

    eq:m_eq rationalised: m_eq = 2T/(B + S), B = 1 + y + c,
    S = sqrt((1-y)^2 + 2c(1+y) + c^2)  (a sum of non-negative terms), so
    phi = (B + S - 2)/(B + S).  The numerator B + S - 2 = (y - 1 + c) + S
    cancels when y < 1 - c; there it equals 4c / (S + 1 - y - c) exactly.
    For c = 0 this reduces to the paper's m_eq = T below yield (phi = 0) and
    m_eq = mu0/mu above.  Returns (phi, dphi/dy).
    """
    B = 1.0 + y + c
    S = math.sqrt((1.0 - y) * (1.0 - y) + 2.0 * c * (1.0 + y) + c * c)
    a = y - 1.0 + c
    if a >= 0.0:
        D = a + S
    else:
        D = 4.0 * c / (S - a)
    BS = B + S
    phi = D / BS
    dphi = 2.0 * D / (S * BS * BS) if S > _SMALLEST_S else 0.0
    return phi, dphi


@njit(cache=True, error_model="numpy")
def _chi_hat_cold(L, chi0, chi1, chiA, A):
    """Newton's method for s = ln(chi_hat - chi_hat0), from the asymptotes:
    in s both limits (chi_hat -> chi_hat0 as q -> 0, chi_hat ~ A/ln(q0/q)
    as q -> q0) are tame and the residual is monotone, so it converges
    from anywhere.  Returns u = chi_hat - chi_hat0."""
    w = chiA - chi0
    lim = A / chi0 if chi0 > 0.0 else math.inf
    u = chi1 / (L - lim) if L > lim + 1.0 else max(A / L - chi0, 1e-3)
    s = math.log(u)
    for _ in range(100):
        u = math.exp(s)
        chi = chi0 + u
        ex = math.exp(-3.0 * u / w)
        F = A / chi + chi1 * ex / u - L
        Fs = -A * u / (chi * chi) - chi1 * ex * (1.0 / u + 3.0 / w)
        ds = min(3.0, max(-3.0, -F / Fs))
        s += ds
        if abs(ds) < 1e-3:
            break
    return math.exp(s)


@njit(cache=True, error_model="numpy")
def chi_hat(q, chi0, chi1, chiA, A, q0, u_guess, L_guess=math.nan, dudL_guess=0.0):
    """Inverse of eq:vft (see :func:`chi_hat_warm`), warm-started along the
    tangent only.  Returns (chi_hat, q dchi_hat/dq, u, L, 1/F'(u))."""
    ch, ch_lnq, u, L, dudL, _ = chi_hat_warm(q, chi0, chi1, chiA, A, q0, u_guess, L_guess,
                                             dudL_guess, 0.0)
    return ch, ch_lnq, u, L, dudL


@njit(cache=True, error_model="numpy")
def chi_hat_warm(q, chi0, chi1, chiA, A, q0, u_guess, L_guess, dudL_guess, d2_guess):
    """Inverse of eq:vft: the chi_hat with 1/q = (1/q0) exp[A/chi_hat + alpha_eff(chi_hat)],
    alpha_eff from eq:alphaeff.

    Halley's method for u = chi_hat - chi_hat0 on
    F(u) = A/(chi0 + u) + alpha_eff - ln(q0/q) = 0, which is convex and
    decreasing in u.  The warm start is the previous call's solution
    ``u_guess`` at ``L_guess`` = ln(q0/q_prev), moved to this q along the
    Taylor polynomial of u(L) with ``dudL_guess`` = 1/F'(u) and
    ``d2_guess`` = d2u/dL2 = -F''(u)/F'(u)^3: within a step the stages
    change L by ~1e-3, the quadratic predictor is then good to ~1e-9 (the
    tangent alone to ~1e-6, which took a second iteration on 40 % of the
    calls of a stick-slip run at rtol 1e-6), and one cubically convergent
    step reaches round-off.  NaN, a non-positive guess or a
    failed warm iteration fall back to Newton in ln u from the asymptotes
    (:func:`_chi_hat_cold`).  Iterations stop once the relative Halley
    step is below 1e-5: the cubic convergence then leaves ~1e-15.

    Returns (chi_hat, q dchi_hat/dq, u, L, 1/F'(u), d2u/dL2); the last four
    are the next call's warm start.  q <= 0 gives chi_hat0 (the limit);
    q >= q0 gives +inf (shear-rate dilation diverges).
    """
    if q <= 0.0:
        return chi0, 0.0, math.nan, math.nan, 0.0, 0.0
    if q >= q0:
        return math.inf, 0.0, math.nan, math.nan, 0.0, 0.0
    if q < 0.5 * q0:
        L = math.log(q0 / q)
    else:
        L = -math.log1p((q - q0) / q0)
    w = chiA - chi0
    u = u_guess
    if u > 0.0 and L_guess == L_guess:
        dL = L - L_guess
        u += dL * (dudL_guess + 0.5 * d2_guess * dL)
    Fu = -1.0
    Fuu = 0.0
    for attempt in range(2):
        if attempt == 1 or not u > 0.0:
            u = _chi_hat_cold(L, chi0, chi1, chiA, A)
        done = False
        for _ in range(12):
            chi = chi0 + u
            ex = chi1 * math.exp(-3.0 * u / w)
            iu = 1.0 / u
            F = A / chi + ex * iu - L
            Fu = -A / (chi * chi) - ex * iu * (iu + 3.0 / w)
            Fuu = 2.0 * A / (chi * chi * chi) + ex * iu * (2.0 * iu * iu + 6.0 / w * iu + 9.0 / (w * w))
            du = -2.0 * F * Fu / (2.0 * Fu * Fu - F * Fuu)
            unew = u + du
            if not unew > 0.0:          # overshoot: halve towards zero instead
                unew = 0.5 * u
            du = unew - u
            u = unew
            Fu += Fuu * du              # F' at the new u, to O(du^2), for the Jacobian
            if abs(du) < 1e-5 * u:
                done = True
                break
        if done:
            break
    # F(u) = L(q), dL/dq = -1/q: q du/dq = -1/F'(u)
    iFu = 1.0 / Fu
    return chi0 + u, -iFu, u, L, iFu, -Fuu * iFu * iFu * iFu


@njit(cache=True, error_model="numpy")
def xi_friction(gdot_pl, xi0, tau_f):
    """Frictional noise strength xi = xi0 tanh[(tau_f gdot_pl)^2] (eq:xi).
    Returns (xi, dxi/dgdot_pl)."""
    if xi0 == 0.0:
        return 0.0, 0.0
    z = tau_f * gdot_pl
    t = math.tanh(z * z)
    return xi0 * t, xi0 * (1.0 - t * t) * 2.0 * tau_f * z


@njit(cache=True, error_model="numpy")
def plastic_strain_rate(mu, chi, P, rho):
    """gdot_pl = (4 eps0 / tau) e^{-1/chi} R0 [T - m_eq] (eq:v_pl), in 1/s.
    Cheap (no chi_hat): used to locate slip events on the dense output."""
    if not chi > 0.0:
        return math.nan
    M, _, e = mu_0_boltzmann(chi, P[I_MU1], P[I_MU2])
    T = math.tanh(P[I_K_T] * mu / chi)
    phi, _ = bias_deficit(mu * e / M * T, 0.5 * rho / P[I_R0])
    return 4.0 * P[I_EPS0] * P[I_R0] / P[I_TAU] * e * T * phi


@njit(cache=True, error_model="numpy", inline="always")
def stz_core(y, P, gdot, rho, w, ws, f, J, want_jac, p_scale=1.0, stress_rate=0.0, p_rate=0.0):
    """Right-hand side f = dy/dt of eq:sdot, eq:xdot, eq:v_pl at imposed
    shear rate ``gdot``, vibration intensity ``rho`` and w = sum rho_i /
    chi_tilde_i (see :mod:`.forcing`) and, if ``want_jac``, the Jacobian J
    (3x3, row = equation, column = variable).

    Stress perturbations (see :func:`stress_terms`): ``p_scale`` = p_P / p,
    the parameter row's pressure over the pressure now, ``stress_rate`` =
    (d s_ext/dt) / p and ``p_rate`` = (dp/dt) / p.  With mu = s/p,
    eq:sdot becomes d mu/dt = (G/p)(gdot - gdot_pl) + stress_rate -
    mu p_rate, and the inertial time tau = a sqrt(rho_G/p) scales as
    sqrt(p_scale); the defaults (1, 0, 0) are the paper's fixed p.

    ``ws[0]``, ``ws[2]``, ``ws[3]``, ``ws[4]`` carry the warm start of
    :func:`chi_hat_warm` (u, L, du/dL, d2u/dL2) between calls; ``ws[1]`` selects the branch of eq:m_eq
    where rho = 0: 0 the formula as written (kinked at yield), +1 flowing,
    -1 jammed (set by the integrator from :func:`yield_switch`).
    Returns False (and leaves NaN in f) where the state is outside the
    model's domain (chi <= 0 or non-finite), so the integrator can reject
    the step rather than propagate NaN.
    """
    mu = y[0]
    chi = y[1]
    if not (chi > 0.0 and math.isfinite(mu) and math.isfinite(chi)):
        f[:] = math.nan
        return False
    tau = P[I_TAU] if p_scale == 1.0 else P[I_TAU] * math.sqrt(p_scale)
    R0 = P[I_R0]

    # yield-stress parameter and STZ density, eq:mu_0 and Lambda_eq = 2 e^{-1/chi}
    M, M_chi, e = mu_0_boltzmann(chi, P[I_MU1], P[I_MU2])   # M = mu0 e^{-1/chi}
    de = e / (chi * chi)
    x = mu * e / M                                          # mu / mu0
    # orientational bias and its deficit T - m_eq, eq:calT, eq:m_eq
    T, T_mu, T_chi = calT(mu, chi, P[I_K_T])
    yv = x * T
    branch = ws[1]
    if rho == 0.0 and branch != 0.0:
        # one of the two smooth branches of eq:m_eq at rho = 0 (see
        # yield_switch): flowing, phi = 1 - mu0/(mu T), continued below yield
        # for the solver's stages; or jammed, phi = 0
        if branch > 0.0:
            if not yv > 0.0:
                f[:] = math.nan
                return False
            phi = 1.0 - 1.0 / yv
            phi_y = 1.0 / (yv * yv)
        else:
            phi = 0.0
            phi_y = 0.0
    else:
        phi, phi_y = bias_deficit(yv, 0.5 * rho / R0)
    Dl = T * phi                                            # T - m_eq
    # plastic strain rate, eq:v_pl
    K = 4.0 * P[I_EPS0] * R0 / tau
    g = K * e * Dl
    # mechanical noise, eq:Gamma (second form)
    Gam = 2.0 * R0 * x * Dl
    # shear-rate dilation chi_hat(q), q = tau gdot_pl, eq:vft
    q = tau * abs(g)
    ch, ch_lnq, ws[0], ws[2], ws[3], ws[4] = chi_hat_warm(q, P[I_CHI0], P[I_CHI1], P[I_CHIA], P[I_A],
                                                          P[I_Q0], ws[0], ws[2], ws[3], ws[4])
    h = chi / ch
    # frictional noise, eq:xi
    xi, xi_g = xi_friction(g, P[I_XI0], P[I_TAU_F])

    C1 = 2.0 * P[I_EPS0] / (tau * P[I_EPS1])
    Q = Gam - (Gam + xi) * h
    chidot = C1 * M * Q
    vib = rho > 0.0   # no vibration terms when rho = 0 (Sec. II: r = 0)
    if vib:
        # sum_i A0 rho_i [1 - r chi / chi_tilde_i] = A0 [rho - r chi w]
        C2 = P[I_A0] / (tau * P[I_EPS1])
        r = math.exp(-q * q / rho)
        chidot += C2 * (rho - r * chi * w)

    Gp = P[I_G_OVER_P] * p_scale
    f[0] = Gp * (gdot - g) + (stress_rate - mu * p_rate)
    f[1] = chidot
    f[2] = g
    if not want_jac:
        return True

    x_mu = e / M
    x_chi = mu * P[I_MU2] * de / (M * M)
    y_mu = x_mu * T + x * T_mu
    y_chi = x_chi * T + x * T_chi
    D_mu = T_mu * phi + T * phi_y * y_mu
    D_chi = T_chi * phi + T * phi_y * y_chi
    g_mu = K * e * D_mu
    g_chi = K * (de * Dl + e * D_chi)
    G_mu = 2.0 * R0 * (x_mu * Dl + x * D_mu)
    G_chi = 2.0 * R0 * (x_chi * Dl + x * D_chi)
    # d(ln q)/dvar; q = 0 exactly only on the jammed branch where g' = 0 too
    if g != 0.0:
        lq_mu = g_mu / g
        lq_chi = g_chi / g
    else:
        lq_mu = 0.0
        lq_chi = 0.0
    hc = h / ch * ch_lnq if math.isfinite(ch) else 0.0     # (chi/ch^2) q dch/dq
    h_mu = -hc * lq_mu
    h_chi = (1.0 / ch) - hc * lq_chi
    Q_mu = G_mu * (1.0 - h) - (Gam + xi) * h_mu - xi_g * g_mu * h
    Q_chi = G_chi * (1.0 - h) - (Gam + xi) * h_chi - xi_g * g_chi * h
    cd_mu = C1 * M * Q_mu
    cd_chi = C1 * (M_chi * Q + M * Q_chi)
    if vib:
        # r = exp(-q^2/rho): dr/dvar = -2 r q^2 / rho * dlnq/dvar
        rq = -2.0 * r * q * q / rho
        cd_mu += -C2 * chi * w * rq * lq_mu
        cd_chi += -C2 * w * (r + chi * rq * lq_chi)
    J[0, 0] = -Gp * g_mu - p_rate
    J[0, 1] = -Gp * g_chi
    J[0, 2] = 0.0
    J[1, 0] = cd_mu
    J[1, 1] = cd_chi
    J[1, 2] = 0.0
    J[2, 0] = g_mu
    J[2, 1] = g_chi
    J[2, 2] = 0.0
    return True


@njit(cache=True, error_model="numpy", inline="always")
def stress_terms(t, P, F):
    """(p_scale, stress_rate, p_rate) of :func:`stz_core` at time t: the
    shear stress perturbation adds its rate to eq:sdot, the normal one is
    the pressure p = p_P + sigma_ext(t) (issue 12; the paper keeps p
    fixed).  (1, 0, 0) where the row has no stress perturbation."""
    if F[FT_STRESS] == 0.0:
        return 1.0, 0.0, 0.0
    _, tau_rate, sig, sig_rate = stress_perturbation(t, F)
    p = P[I_PRESSURE] + sig
    return P[I_PRESSURE] / p, tau_rate / p, sig_rate / p


@njit(cache=True, error_model="numpy", inline="always")
def stz_rates(t, y, P, F, ws, f, J, want_jac):
    """The right-hand side at time t with the forcing row F (see
    :mod:`.forcing`), in the signature of :mod:`triggering.solvers.base`."""
    gdot, rho, w = forcing_at(t, F)
    p_scale, stress_rate, p_rate = stress_terms(t, P, F)
    return stz_core(y, P, gdot, rho, w, ws, f, J, want_jac, p_scale, stress_rate, p_rate)


@njit(cache=True, error_model="numpy", inline="always")
def yield_switch(t, y, P, F):
    """Switching function of the yield kink: (mu/mu0) T - 1 where rho = 0,
    NaN where rho > 0 (eq:m_eq is smooth there).

    At rho = 0, eq:m_eq gives no plastic flow below yield ((mu/mu0)T < 1)
    and T - m_eq = T (1 - mu0/(mu T)) above: continuous, with a kink.  In
    stick the state creeps just above it (by ~1e-3 at 100/s, ~1e-10 at
    1e-4/s), so the stages of a step straddle the kink, where the
    Jacobian of the flowing side does not hold: steps are accepted with
    large errors and slow creep chatters.  Integrating each branch as a
    smooth ODE and switching where this function changes sign avoids both.
    """
    gdot, rho, w = forcing_at(t, F)
    if rho > 0.0:
        return math.nan
    mu = y[0]
    chi = y[1]
    if not chi > 0.0:
        return math.nan
    M, _, e = mu_0_boltzmann(chi, P[I_MU1], P[I_MU2])
    return mu * e / M * math.tanh(P[I_K_T] * mu / chi) - 1.0


@njit(cache=True, error_model="numpy", inline="always")
def event_rate(t, y, P, F):
    """Observable the integrator watches for slip events: gdot_pl (1/s)."""
    gdot, rho, w = forcing_at(t, F)
    g = plastic_strain_rate(y[0], y[1], P, rho)
    # gdot_pl is proportional to 1/tau, and tau to sqrt(p_scale)
    return g if F[FT_STRESS] == 0.0 else g / math.sqrt(stress_terms(t, P, F)[0])


@njit(cache=True, error_model="numpy", inline="always")
def event_rate_and_switch(t, y, P, F):
    """(:func:`event_rate`, :func:`yield_switch`) at one point, sharing
    the forcing, e^{-1/chi} and T; the same arithmetic as the two."""
    gdot, rho, w = forcing_at(t, F)
    mu = y[0]
    chi = y[1]
    if not chi > 0.0:
        return math.nan, math.nan
    M, _, e = mu_0_boltzmann(chi, P[I_MU1], P[I_MU2])
    T = math.tanh(P[I_K_T] * mu / chi)
    yv = mu * e / M * T
    phi, _ = bias_deficit(yv, 0.5 * rho / P[I_R0])
    g = 4.0 * P[I_EPS0] * P[I_R0] / P[I_TAU] * e * T * phi
    if F[FT_STRESS] != 0.0:
        g /= math.sqrt(stress_terms(t, P, F)[0])
    return g, (math.nan if rho > 0.0 else yv - 1.0)


def new_workspace() -> np.ndarray:
    """Scratch the right-hand side carries between calls: chi_hat's warm
    start (u, L, du/dL, d2u/dL2 in entries 0, 2, 3, 4) and the branch of
    eq:m_eq (entry 1, set by the integrator)."""
    return np.array([np.nan, 0.0, np.nan, 0.0, 0.0])


def pack_forcing(shear_rate: float, rho: float = 0.0, chi_tilde: float = 0.2) -> np.ndarray:
    """A constant forcing row (no pulses)."""
    return forcing_row(0.0, shear_rate, rho=rho, w=rho / chi_tilde if rho > 0 else 0.0)


@njit(cache=True, error_model="numpy")
def pressure_jump(y, P_old, P_new):
    """State map where the pressure or the static shear stress steps between
    intervals (a loading pressure step, a stress step of issue 12, a
    sampled stress starting or ending with a nonzero value, issue 21): the
    elastically stored shear stress s = mu p does not jump except by the
    shear step, so mu does (our reading; the paper keeps p fixed); chi and
    the plastic strain are continuous.  p includes the transient normal
    perturbation on each side (``I_SIGMA_EXT0`` after the jump, less
    ``I_SIGMA_EXT_JUMP`` before it).  Returns True also where only the
    forcing jumps (``I_FORCING_JUMP``: rho of a record's first or last
    sample), the state unchanged: the integrator then checks the event
    thresholds and stores the row after the jump."""
    d_tau = P_new[I_TAU_STEPS] - P_old[I_TAU_STEPS]
    d_sig = P_new[I_SIGMA_EXT_JUMP]
    if P_new[I_PRESSURE] == P_old[I_PRESSURE] and d_tau == 0.0 and d_sig == 0.0:
        return P_new[I_FORCING_JUMP] != 0.0
    sig = P_new[I_SIGMA_EXT0]
    y[0] = (y[0] * (P_old[I_PRESSURE] + sig - d_sig) + d_tau) / (P_new[I_PRESSURE] + sig)
    return True
