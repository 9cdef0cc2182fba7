"""Rate-and-state friction on a quasi-dynamic spring-slider.

The laboratory law of Dieterich (1979) and Ruina (1983), in the form of
Marone (1998, Annu. Rev. Earth Planet. Sci. 26, 643) and of the codes the
field uses (rsfmodel, Leeman et al.; QDYN, Luo et al.), on a single degree
of freedom: a block of slip velocity V on a frictional interface under
normal stress sigma, pulled through a spring of stiffness K whose far end
(the load point) moves at V_lp(t).  Equation labels are this module's.

Friction and state (rsf:friction, rsf:aging, rsf:slip)::

    f(V, theta) = mu0 + a ln(V/V0) + b ln(V0 theta/Dc)          rsf:friction
    d theta/dt  = 1 - V theta/Dc                  (Dieterich)   rsf:aging
    d theta/dt  = -(V theta/Dc) ln(V theta/Dc)    (Ruina)       rsf:slip

and, with ``regularized: true``, the form that stays finite as V -> 0 and
allows V < 0 (Rice & Ben-Zion 1996, PNAS 93, 3811; Lapusta et al. 2000)::

    f(V, theta) = a asinh[V/(2 V0) exp((mu0 + b ln(V0 theta/Dc))/a)]   rsf:regularized

Quasi-dynamic force balance and the spring (rsf:balance, rsf:spring)::

    tau = sigma f(V, theta) + eta V                             rsf:balance
    d tau/dt = K (V_lp(t) - V)                                  rsf:spring

eta is the radiation damping, G/(2 c_s) for a fault in an elastic body
(Rice 1993, JGR 98, 9885); eta = 0 is the quasi-static slider of rsfmodel.
Steady state and linear stability (Ruina 1983, JMPS 31, 167; Rice & Ruina
1983, J. Appl. Mech. 50, 343)::

    f_ss(V) = mu0 + (a - b) ln(V/V0)                            rsf:steady
    K_c = sigma (b - a) / Dc                                    rsf:kc

Sliding is unstable (stick-slip) for K < K_c with b > a (velocity
weakening), stable for K > K_c (quasi-static, eta = 0; radiation damping
bounds the slip velocity but leaves K_c as it is).

The integrated state ``y = (mu, psi, slip, load-point displacement)``:
mu = tau/sigma (with eta = 0, the friction coefficient f), psi =
ln(V0 theta/Dc) (the state in logarithmic form, so theta stays positive and
its error is relative over the many decades it spans between a hold and a
slip), slip delta and load-point displacement x_lp (m)::

    d mu/dt      = (K/sigma) (V_lp - V)                         rsf:spring
    d psi/dt     = (V0/Dc) e^{-psi} - |V|/Dc                    rsf:aging
                 = -(|V|/Dc) ln(|V| theta/Dc)                   rsf:slip
    d delta/dt   = V
    d x_lp/dt    = V_lp(t)

V is not a state variable: it is solved from rsf:balance at each
evaluation (closed form at eta = 0; through Lambert's W otherwise), so the
balance holds exactly at every point and d tau/dt = K (V_lp - V) is the
only stiff equation.

Stress perturbations (issue 12): a shear perturbation tau_ext(t) adds to
the loading stress and a normal one to sigma, sigma(t) = sigma_P +
sigma_ext(t), with the state response of Linker & Dieterich (1992, JGR 97,
4923) to a change of normal stress (rsf:ld)::

    d tau/dt   = K (V_lp - V) + d tau_ext/dt                    rsf:spring
    d theta/dt = (rsf:aging or rsf:slip) - alpha theta (d sigma/dt)/(b sigma)   rsf:ld

so that, with mu = tau/sigma,
d mu/dt = (K/sigma)(V_lp - V) + (d tau_ext/dt)/sigma - mu (d sigma/dt)/sigma
and d psi/dt gains -(alpha/b)(d sigma/dt)/sigma.  alpha is a material
constant (Linker & Dieterich measured 0.2 on granite; 0, the default, is
no state response).  A step (:func:`stress_jump`) keeps tau + the shear
step continuous and jumps theta by (sigma_old/sigma_new)^(alpha/b); V then
follows from rsf:balance, so it jumps too.

Units: stresses MPa, lengths m, velocities m/s, time s, stiffness MPa/m,
eta MPa s/m.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numba import njit

from .forcing import FT_STRESS, forcing_at, stress_perturbation

# Packed parameter row.
# Written by the schedule for the state jump (MPa), as STZ's I_* slots
# (:mod:`.parameters`): R_TAU_STEPS, the static shear stress so far (steps,
# and the jumps of sampled forcing at its ends); R_SIGMA_EXT0, the
# transient normal perturbation at the interval's start, R_SIGMA_EXT_JUMP
# its jump there; R_FORCING_JUMP, nonzero where sampled forcing jumps there.
(R_A, R_B, R_DC, R_V0, R_MU0, R_K_OVER_SIGMA, R_ETA_OVER_SIGMA, R_SIGMA, R_SLIP_LAW, R_REGULARIZED,
 R_ALPHA_OVER_B, R_TAU_STEPS, R_SIGMA_EXT0, R_SIGMA_EXT_JUMP, R_FORCING_JUMP, N_RS_PARAMS) = range(16)
STATE_LAWS = ("aging", "slip")


@dataclass(frozen=True)
class RateStateMaterial:
    """Frictional parameters of the interface (rsf:friction).  Defaults:
    the velocity-step test of rsfmodel (a = 0.005, b = 0.01, Dc = 10 um,
    V0 = 1 um/s, mu0 = 0.6)."""
    a: float = 0.005             # direct effect
    b: float = 0.01              # evolution effect
    dc: float = 10e-6            # critical slip distance Dc (m)
    v0: float = 1e-6             # reference velocity V0 (m/s)
    mu0: float = 0.6             # steady-state friction at V0
    state_law: str = "aging"     # aging (Dieterich) | slip (Ruina)
    regularized: bool = False    # rsf:regularized
    alpha: float = 0.0           # Linker-Dieterich normal-stress coefficient (rsf:ld)

    def __post_init__(self):
        for name in _NUMERIC_FIELDS:
            v = getattr(self, name)
            if (type(v) is not float and (not isinstance(v, (int, float)) or isinstance(v, bool))) \
                    or not math.isfinite(v):
                raise ValueError(f"material parameter {name!r} must be a finite number, got {v!r}")
        for name in ("a", "dc", "v0"):
            if getattr(self, name) <= 0:
                raise ValueError(f"material parameter {name!r} must be > 0, got {getattr(self, name)!r}")
        # b < 0 is allowed: the negative evolution effect of clay-rich gouges (Ikari et al.
        # 2009, JGR 114, B05409), friction rising further after the direct effect of a step up
        if self.alpha < 0 or (self.alpha > 0 and self.b <= 0):
            raise ValueError(f"material parameter 'alpha' must be >= 0, and needs b > 0 (rsf:ld has "
                             f"alpha/b), got alpha = {self.alpha!r}, b = {self.b!r}")
        if self.state_law not in STATE_LAWS:
            raise ValueError(f"state_law must be one of {', '.join(STATE_LAWS)}, got {self.state_law!r}")

    def replace(self, **changes) -> "RateStateMaterial":
        import dataclasses
        return dataclasses.replace(self, **changes)


# the material's numbers (every field but the two switches), checked finite
_NUMERIC_FIELDS = tuple(f.name for f in fields(RateStateMaterial) if f.name not in ("state_law", "regularized"))


@dataclass(frozen=True)
class Spring:
    """The loading system: stiffness K (MPa/m) and radiation damping eta
    (MPa s/m; 0: quasi-static)."""
    stiffness: float
    radiation_damping: float = 0.0


def critical_stiffness(material: RateStateMaterial, sigma: float) -> float:
    """K_c = sigma (b - a) / Dc (rsf:kc), MPa/m; <= 0: stable at any K."""
    return sigma * (material.b - material.a) / material.dc


def steady_friction(material: RateStateMaterial, v) -> np.ndarray:
    """f_ss(V) = mu0 + (a - b) ln(V/V0) (rsf:steady)."""
    return material.mu0 + (material.a - material.b) * np.log(np.asarray(v, dtype=float) / material.v0)


def pack(material: RateStateMaterial, spring: Spring, sigma: float) -> np.ndarray:
    """The parameter row the compiled functions read, at normal stress sigma (MPa)."""
    if not sigma > 0:
        raise ValueError(f"normal stress must be > 0 MPa, got {sigma!r}")
    P = np.empty(N_RS_PARAMS)
    P[R_A], P[R_B], P[R_DC], P[R_V0], P[R_MU0] = (material.a, material.b, material.dc, material.v0,
                                                  material.mu0)
    P[R_K_OVER_SIGMA] = spring.stiffness / sigma
    P[R_ETA_OVER_SIGMA] = spring.radiation_damping / sigma
    P[R_SIGMA] = sigma
    P[R_SLIP_LAW] = 1.0 if material.state_law == "slip" else 0.0
    P[R_REGULARIZED] = 1.0 if material.regularized else 0.0
    P[R_ALPHA_OVER_B] = material.alpha / material.b if material.alpha > 0 else 0.0
    P[R_TAU_STEPS] = 0.0
    P[R_SIGMA_EXT0] = 0.0
    P[R_SIGMA_EXT_JUMP] = 0.0
    P[R_FORCING_JUMP] = 0.0
    return P


def friction(material: RateStateMaterial, v: float, theta: float) -> float:
    """f(V, theta), rsf:friction or rsf:regularized."""
    psi = math.log(material.v0 * theta / material.dc)
    if material.regularized:
        return material.a * math.asinh(v / (2 * material.v0)
                                       * math.exp((material.mu0 + material.b * psi) / material.a))
    return material.mu0 + material.a * math.log(v / material.v0) + material.b * psi


# e^{-W(z)} = W(z)/z = sum_{n >= 1} (-n)^{n-1}/n! z^{n-1} for Lambert's W
# (Corless et al. 1996, Adv. Comput. Math. 5, 329, eq. 3.1); cut after z^5,
# the first term left out is 23.3 z^6: below 2.4e-17 for z <= Z_SERIES.
Z_SERIES = 1e-3
S1, S2, S3, S4, S5 = -1.0, 1.5, -8.0 / 3.0, 125.0 / 24.0, -10.8
# The [4/4] Pade approximant of W at 0 (from the same series), within 1.3e-2
# of W for z <= Z_PADE; above it the asymptotic series in ln z (Corless et
# al., eq. 4.19) to its L2/L1^3 term, within 1.8e-2.
Z_PADE = 4.0
PA1, PA2, PA3 = 4.0360505385340436, 4.4908179151266111, 1.1733101751338833
PB1, PB2, PB3, PB4 = 5.0360505385340436, 8.0268684536606547, 4.3127694876601393, 0.49360157659327353
# Halley's method converges cubically on x + r e^x = s, e_new < e^3/12 (the
# error constant h''^2/(4 h'^2) - h'''/(6 h') lies in [-1/36, 1/12] there):
# after a step below HALLEY_EXIT the error left is below 1e-16.
HALLEY_EXIT = 1e-5


@njit(cache=True, error_model="numpy")
def lambert_w_guess(z, s, r):
    """W(z) for z > Z_SERIES to about 2e-2 (absolute), the start of
    :func:`damped_velocity_ratio`: the Pade approximant, or the asymptotic
    series in L1 = ln z (= s + ln r where z = r e^s overflows)."""
    if z <= Z_PADE:
        return (z * (1.0 + z * (PA1 + z * (PA2 + z * PA3)))
                / (1.0 + z * (PB1 + z * (PB2 + z * (PB3 + z * PB4)))))
    l1 = math.log(z) if z < math.inf else s + math.log(r)
    l2 = math.log(l1)
    i1 = 1.0 / l1
    return l1 - l2 + l2 * i1 * (1.0 + i1 * (0.5 * (l2 - 2.0) + i1 * (l2 * (l2 / 3.0 - 1.5) + 1.0)))


@njit(cache=True, error_model="numpy")
def damped_velocity_ratio(s, r, w_guess):
    """V/V0 = e^x from rsf:balance with radiation damping, which in x =
    ln(V/V0) reads x + r e^x = s, s = (mu - mu0 - b psi)/a, r = eta
    V0/(sigma a): x = s - W(r e^s), W Lambert's function; W = r e^x = eta
    V/(sigma a) is the damping term over the direct effect.

    Stick (z = r e^s <= Z_SERIES): e^x = e^s e^{-W} from the series of
    e^{-W}, no iteration.  Else Halley's method on h(x) = x + r e^x - s
    (increasing, convex) from x = s - w, w = ``w_guess`` (the last W; NaN
    or <= Z_SERIES: none) or :func:`lambert_w_guess`.  From x <= s a step
    stays <= s, where the denominator 2 h'^2 - h h'' is positive; the last
    e^x is the previous one times the Taylor polynomial of e^dx.  One or
    two steps from the cold guess (within 2e-2: 5e-7 after one step)."""
    warm = w_guess > Z_SERIES
    if warm:
        w = w_guess
    else:
        es = math.exp(s)
        z = r * es
        if z <= Z_SERIES:
            return es * (1.0 + z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * S5)))))
        w = lambert_w_guess(z, s, r)
    x = s - w
    E = math.exp(x)
    for _ in range(60):
        W = r * E
        h = x + W - s
        if warm and abs(h) > 2.0:
            # a stale guess (V off by more than e^2): start cold
            warm = False
            x = s - lambert_w_guess(r * math.exp(s), s, r)
            E = math.exp(x)
            continue
        hp = 1.0 + W
        dx = -2.0 * h * hp / (2.0 * hp * hp - h * W)
        x += dx
        if abs(dx) <= HALLEY_EXIT or not math.isfinite(dx):
            E *= 1.0 + dx * (1.0 + dx * (0.5 + dx * (1.0 / 6.0)))
            break
        E = math.exp(x)
    return E


@njit(cache=True, error_model="numpy")
def regularized_slip_velocity(mu, psi, P, guess, e):
    """(V, dV/dmu, dV/dpsi) of :func:`slip_velocity` for rsf:regularized:
    V = (2 V0/E) sinh z with E = exp((mu0 + b psi)/a) and a z + e V = mu,
    by Newton's method in z kept inside a bracket."""
    a = P[R_A]
    b = P[R_B]
    v0 = P[R_V0]
    c0 = P[R_MU0] + b * psi
    iE2 = 2.0 * v0 * math.exp(-c0 / a)
    z = mu / a
    if e > 0.0:
        if math.isfinite(guess) and guess == guess:
            z = math.asinh(guess / iE2)
        # a z + e iE2 sinh z - mu is increasing; Newton, kept inside the bracket
        lo = min(0.0, mu / a) - 1.0
        hi = max(0.0, mu / a) + 1.0
        for _ in range(200):
            sh = math.sinh(z)
            g = a * z + e * iE2 * sh - mu
            if g > 0.0:
                hi = min(hi, z)
            else:
                lo = max(lo, z)
            zn = z - g / (a + e * iE2 * math.cosh(z))
            if not (lo < zn < hi):
                zn = 0.5 * (lo + hi)
            if abs(zn - z) <= 1e-13 * max(1.0, abs(z)):
                z = zn
                break
            z = zn
    V = iE2 * math.sinh(z)
    Dz = iE2 * math.cosh(z)          # dV/dz at fixed psi
    den = a + e * Dz
    return V, Dz / den, -b * V / den


# inline: a call passing the array P costs ~10 ns (and its reference count)
# against the ~20 ns of the whole solve in stick
@njit(cache=True, error_model="numpy", inline="always")
def slip_velocity(mu, psi, P, guess, e):
    """V from the balance mu = f(V, theta) + e V (rsf:balance), e =
    eta/sigma (``P[R_ETA_OVER_SIGMA]`` at the row's sigma; another where
    sigma is perturbed), with dV/dmu and dV/dpsi.  ``guess``: a previous V
    (NaN: none), the start of the iteration where eta > 0
    (:func:`damped_velocity_ratio`).  Returns (V, V_mu, V_psi)."""
    if P[R_REGULARIZED] != 0.0:
        return regularized_slip_velocity(mu, psi, P, guess, e)
    a = P[R_A]
    b = P[R_B]
    v0 = P[R_V0]
    # x = ln(V/V0): a x + e V0 e^x = mu - mu0 - b psi
    s = (mu - (P[R_MU0] + b * psi)) / a
    if e > 0.0:
        V = v0 * damped_velocity_ratio(s, e * v0 / a, e * guess / a)
    else:
        V = v0 * math.exp(s)
    D = V / (a + e * V)
    return V, D, -b * D


@njit(cache=True, error_model="numpy", inline="always")
def stress_terms(t, P, F):
    """(K/sigma, eta/sigma, (d tau_ext/dt)/sigma, (d sigma/dt)/sigma) at
    time t, sigma = sigma_P + sigma_ext(t) (rsf:spring, rsf:ld); the row's
    own values and zeros where it has no stress perturbation."""
    if F[FT_STRESS] == 0.0:
        return P[R_K_OVER_SIGMA], P[R_ETA_OVER_SIGMA], 0.0, 0.0
    _, tau_rate, sig_ext, sig_rate = stress_perturbation(t, F)
    sig = P[R_SIGMA] + sig_ext
    scale = P[R_SIGMA] / sig
    return P[R_K_OVER_SIGMA] * scale, P[R_ETA_OVER_SIGMA] * scale, tau_rate / sig, sig_rate / sig


@njit(cache=True, error_model="numpy", inline="always")
def rate_state_rates(t, y, P, F, ws, f, J, want_jac):
    """The right-hand side of rsf:spring, rsf:aging or rsf:slip, the slip
    and the load-point displacement, and its Jacobian, in the signature of
    :mod:`triggering.solvers.base`.  ``ws[0]`` carries the last V (the
    start of the balance's iteration where eta > 0)."""
    mu = y[0]
    psi = y[1]
    if not (math.isfinite(mu) and math.isfinite(psi)):
        f[:] = math.nan
        return False
    vlp = forcing_at(t, F)[0]
    k, e, stress_rate, sig_rate = stress_terms(t, P, F)
    V, V_mu, V_psi = slip_velocity(mu, psi, P, ws[0], e)
    if not math.isfinite(V):
        f[:] = math.nan
        return False
    ws[0] = V
    dc = P[R_DC]
    u = abs(V)
    s = 1.0 if V >= 0.0 else -1.0
    if P[R_SLIP_LAW] == 0.0:
        heal = P[R_V0] / dc * math.exp(-psi)
        psidot = heal - u / dc
    else:
        lvt = math.log(u / P[R_V0]) + psi if u > 0.0 else 0.0   # ln(V theta / Dc)
        psidot = -u / dc * lvt
    f[0] = k * (vlp - V) + (stress_rate - mu * sig_rate)
    f[1] = psidot - P[R_ALPHA_OVER_B] * sig_rate
    f[2] = V
    f[3] = vlp
    if not want_jac:
        return True
    if P[R_SLIP_LAW] == 0.0:
        p_mu = -s * V_mu / dc
        p_psi = -heal - s * V_psi / dc
    else:
        dlv = -(lvt + 1.0) / dc if u > 0.0 else 0.0       # d psidot / d|V|
        p_mu = dlv * s * V_mu
        p_psi = -u / dc + dlv * s * V_psi
    J[0, 0] = -k * V_mu - sig_rate
    J[0, 1] = -k * V_psi
    J[1, 0] = p_mu
    J[1, 1] = p_psi
    J[2, 0] = V_mu
    J[2, 1] = V_psi
    for i in range(4):
        J[i, 2] = 0.0
        J[i, 3] = 0.0
    J[3, 0] = 0.0
    J[3, 1] = 0.0
    return True


@njit(cache=True, error_model="numpy", inline="always")
def slip_rate(t, y, P, F):
    """The observable: the slip velocity V (m/s), NaN outside the domain."""
    if not (math.isfinite(y[0]) and math.isfinite(y[1])):
        return math.nan
    return slip_velocity(y[0], y[1], P, math.nan, stress_terms(t, P, F)[1])[0]


@njit(cache=True, error_model="numpy", inline="always")
def no_switch(t, y, P, F):
    """The law is smooth: no switching function (NaN)."""
    return math.nan


@njit(cache=True, error_model="numpy", inline="always")
def slip_rate_no_switch(t, y, P, F):
    """(:func:`slip_rate`, :func:`no_switch`) at one point."""
    return slip_rate(t, y, P, F), math.nan


@njit(cache=True, error_model="numpy")
def stress_jump(y, P_old, P_new):
    """State map where sigma or the static shear stress steps between
    intervals (a loading normal-stress step; a stress step; a sampled
    stress starting or ending with a nonzero value, issue 21): tau plus the
    shear step carries over (so mu = tau/sigma jumps), theta jumps by
    (sigma_old/sigma_new)^(alpha/b) (rsf:ld integrated across the step;
    continuous at alpha = 0), and V follows from rsf:balance.  sigma
    includes the transient normal perturbation on each side
    (``R_SIGMA_EXT0`` after the jump, less ``R_SIGMA_EXT_JUMP`` before).
    True also where only ``R_FORCING_JUMP`` is set (state unchanged)."""
    d_tau = P_new[R_TAU_STEPS] - P_old[R_TAU_STEPS]
    d_sig = P_new[R_SIGMA_EXT_JUMP]
    if P_new[R_SIGMA] == P_old[R_SIGMA] and d_tau == 0.0 and d_sig == 0.0:
        return P_new[R_FORCING_JUMP] != 0.0
    sig = P_new[R_SIGMA_EXT0]
    s_old = P_old[R_SIGMA] + sig - d_sig
    s_new = P_new[R_SIGMA] + sig
    y[0] = (y[0] * s_old + d_tau) / s_new
    if P_new[R_ALPHA_OVER_B] != 0.0:
        y[1] -= P_new[R_ALPHA_OVER_B] * math.log(s_new / s_old)
    return True


def new_workspace() -> np.ndarray:
    """ws[0]: the last slip velocity (NaN: none yet); ws[1]: the
    integrator's branch slot (unused: the law is smooth)."""
    return np.array([np.nan, 0.0])
