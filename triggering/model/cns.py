"""The Chen-Niemeijer-Spiers (CNS) microphysical model of a gouge layer on
a quasi-dynamic spring-slider, as QDYN implements it.

References:

* [CS] Chen & Spiers (2016), J. Geophys. Res. Solid Earth 121, 8642,
  doi:10.1002/2016JB013470: the model (granular flow over a dilatant
  grain-boundary network in parallel with creep of the grains).
* [NS] Niemeijer & Spiers (2007), J. Geophys. Res. 112, B10405,
  doi:10.1029/2007JB005008: the dilatancy angle of the grain packing.
* [VdE] van den Ende, Chen, Ampuero & Niemeijer (2018), Tectonophysics
  733, 273, doi:10.1016/j.tecto.2017.11.040: the spring-slider form, the
  porosity cut-off phi_0, radiation damping, and QDYN's implementation
  (src/friction_cns.f90 and src/derivs_all.f90 of QDYN, Luo et al.,
  github.com/ydluo/qdyn), whose choices this module follows.

A gouge layer of thickness h under normal stress sigma and shear stress
tau; its state is the porosity phi.  Equation labels are this module's::

    tan psi = 2 H (phi_c - phi)                                   cns:dilatancy
    gdot_gr = gdot* exp{[tau (1 - mu* tan psi) - sigma (mu* + tan psi)]
                        / [a~ (sigma + tau tan psi)]}             cns:granular
    gdot_cr = sum_i A_i (tau (phi_c / (phi_c - phi))^m_i)^n_i     cns:creep
    edot_cr = sum_i A_i (sigma ((phi - phi_0)/(phi_c - phi))^m_i)^n_i   cns:compaction
    V       = h (gdot_gr + gdot_cr)                               cns:velocity
    d phi/dt = (1 - phi) (tan psi gdot_gr - edot_cr)              cns:porosity

cns:granular is [CS] eq. 33b (the grain-boundary friction mu~ = mu* +
a~ ln(gdot_gr/gdot*) resolved on the dilatant plane, solved for the
rate); the creep mechanisms i act in shear (cns:creep, no cut-off) and in
compaction (cns:compaction, with [VdE]'s percolation cut-off phi_0, eq. 6):
pressure solution has n = m = 1.  phi_c is the critical-state porosity,
H a geometric factor ([NS] eq. 2), gdot* the reference granular flow rate,
a~ the rate sensitivity of grain-boundary friction.

The slider (cns:spring, cns:balance)::

    d tau_s/dt = K (V_lp(t) - V)                                  cns:spring
    tau_s      = tau + eta V(tau, phi)                            cns:balance

tau_s is the stress the spring applies, tau the gouge's strength and
eta V the radiation damping (Rice 1993; eta = G/(2 c_s)).  V is explicit
in (tau, phi) (cns:velocity), so with eta = 0 the slip velocity follows
from the state directly; with eta > 0 tau is solved from cns:balance
(:func:`frictional_stress`: increasing in tau, one root).  QDYN integrates
tau instead, with d tau/dt = [K (V_lp - V) - eta V_phi phi'] / (1 + eta
V_tau) ([VdE] sec. 3.2): the same solution.

The integrated state ``y = (mu, phi, slip, load-point displacement)`` with
mu = tau_s/sigma (the package's convention: y[0] times the normal stress
is the stress the loading applies)::

    d mu/dt    = (K/sigma) (V_lp - V) + (d tau_ext/dt)/sigma - mu (d sigma/dt)/sigma
    d phi/dt   = cns:porosity
    d delta/dt = V
    d x_lp/dt  = V_lp(t)

Stress perturbations (issue 12): a shear perturbation adds to the loading
stress, a normal one to sigma (sigma = sigma_P + sigma_ext(t)), which
enters cns:granular and cns:compaction directly: the porosity does not jump
with a stress step (:func:`stress_jump`), the slip velocity does.

Assumptions, as QDYN's spring-block: the whole layer shears (no
localisation, QDYN's lambda = 1), no thermal pressurisation; creep powers
of a negative stress or of phi < phi_0 keep the sign of their base
(sign(x) |x|^p, QDYN's formula where it is defined, so that a state just
outside is pulled back rather than undefined).  The domain is phi < phi_c
and sigma + tau tan psi > 0.

Units: stresses MPa (A_i in MPa^-n_i s^-1), lengths m, velocities m/s,
time s, stiffness MPa/m, eta MPa s/m.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numba import njit

from .forcing import FT_STRESS, forcing_at, stress_perturbation

# Packed parameter row; the creep mechanisms from C_CREEP0, (A, n, m) each.
# Written by the schedule for the state jump (MPa), as the other laws' slots:
# C_TAU_STEPS, the static shear stress so far (steps, and the jumps of
# sampled forcing at its ends); C_SIGMA_EXT0, the transient normal
# perturbation at the interval's start, C_SIGMA_EXT_JUMP its jump there;
# C_FORCING_JUMP, nonzero where sampled forcing jumps there (issue 21).
(C_A_TILDE, C_MU_STAR, C_GDOT_STAR, C_H, C_PHI_C, C_PHI_0, C_THICKNESS, C_K_OVER_SIGMA, C_ETA, C_SIGMA,
 C_TAU_STEPS, C_SIGMA_EXT0, C_SIGMA_EXT_JUMP, C_FORCING_JUMP, C_N_CREEP, C_CREEP0) = range(16)
CREEP_STRIDE = 3
# cns:balance is solved to this relative precision of tau (the round-off of
# the stresses it balances)
BALANCE_RTOL = 4e-16
BALANCE_ITERATIONS = 200


@dataclass(frozen=True)
class Creep:
    """One creep mechanism of the grains (cns:creep, cns:compaction): rate
    A (sigma f(phi)^m)^n, A in MPa^-n s^-1.  Pressure solution: n = m = 1."""
    A: float
    n: float = 1.0
    m: float = 1.0


@dataclass(frozen=True)
class CNSMaterial:
    """The gouge layer (defaults: QDYN's CNS examples, van den Ende et al.
    2018): ``a_tilde`` a~, ``mu_star`` mu*, ``gamma_dot_star`` gdot* (1/s),
    ``dilatancy_factor`` H, ``phi_c``, ``phi_0``, ``thickness`` h (m), and
    its ``creep`` mechanisms."""
    a_tilde: float
    mu_star: float
    thickness: float
    creep: tuple[Creep, ...]
    gamma_dot_star: float = 1e-6
    dilatancy_factor: float = 0.577
    phi_c: float = 0.32
    phi_0: float = 0.03

    def __post_init__(self):
        for f in fields(self):
            if f.name == "creep":
                continue
            v = getattr(self, f.name)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
                raise ValueError(f"material parameter {f.name!r} must be a finite number, got {v!r}")
        for bad, why in _range_rules(vars(self)):
            if bad:
                raise ValueError(why())
        for i, c in enumerate(self.creep):
            if not (c.A >= 0 and c.n > 0 and c.m >= 0 and all(map(math.isfinite, (c.A, c.n, c.m)))):
                raise ValueError(f"creep[{i}] must have A >= 0, n > 0, m >= 0, got {c}")

    def replace(self, **changes) -> "CNSMaterial":
        import dataclasses
        return dataclasses.replace(self, **changes)


def _range_rules(m):
    """CNSMaterial's range rules on its numbers ``m`` (field -> value, or
    an array of values: one a row of :func:`pack_rows`), in the order
    checked: (bad, why) pairs, ``bad`` a bool (or a bool array), ``why()``
    the message of a scalar ``m``."""
    for name in ("a_tilde", "thickness", "gamma_dot_star", "dilatancy_factor"):
        yield m[name] <= 0, lambda name=name: f"material parameter {name!r} must be > 0, got {m[name]!r}"
    yield m["mu_star"] < 0, lambda: f"material parameter 'mu_star' must be >= 0, got {m['mu_star']!r}"
    yield (np.logical_not((0 <= m["phi_0"]) & (m["phi_0"] < m["phi_c"]) & (m["phi_c"] < 1)),
           lambda: f"porosities must be 0 <= phi_0 < phi_c < 1, got phi_0 = {m['phi_0']!r}, "
                   f"phi_c = {m['phi_c']!r}")


def pack(material: CNSMaterial, spring, sigma: float) -> np.ndarray:
    """The parameter row at normal stress sigma (MPa); ``spring`` has the
    stiffness K (MPa/m) and radiation damping eta (MPa s/m)."""
    return _pack(vars(material), material.creep, vars(spring), sigma, ())


def pack_rows(material: CNSMaterial, spring, sigma: float, material_values: dict,
              spring_values: dict) -> tuple[np.ndarray, np.ndarray]:
    """:func:`pack` with the material's and the spring's fields
    ``material_values`` and ``spring_values`` (name -> one number a row)
    set, every row at once: (rows, bad), each row :func:`pack`'s to the
    bit (the same operations, on arrays), ``bad`` the rows whose material
    breaks a rule of :class:`CNSMaterial` (its own message: :func:`pack`
    of that material)."""
    arr = lambda d: {k: np.asarray(v, dtype=float) for k, v in d.items()}      # noqa: E731
    m, sp = {**vars(material), **arr(material_values)}, {**vars(spring), **arr(spring_values)}
    shape = np.broadcast_shapes(*(np.shape(v) for v in (*material_values.values(), *spring_values.values())))
    bad = np.zeros(shape, dtype=bool)
    for v in (*material_values.values(), *spring_values.values()):
        bad |= ~np.isfinite(v)
    with np.errstate(invalid="ignore"):
        for b, _ in _range_rules(m):
            bad |= b
    return _pack(m, material.creep, sp, sigma, shape), bad


def _pack(m, creep, spring, sigma: float, shape: tuple) -> np.ndarray:
    """:func:`pack` of the numbers ``m`` and ``spring`` (field -> value; or
    arrays of ``shape``: rows, returned as (rows, len(P))) and the
    ``creep`` mechanisms."""
    if not sigma > 0:
        raise ValueError(f"normal stress must be > 0 MPa, got {sigma!r}")
    P = np.zeros((C_CREEP0 + CREEP_STRIDE * len(creep), *shape))
    P[C_A_TILDE], P[C_MU_STAR], P[C_GDOT_STAR] = m["a_tilde"], m["mu_star"], m["gamma_dot_star"]
    P[C_H], P[C_PHI_C], P[C_PHI_0], P[C_THICKNESS] = m["dilatancy_factor"], m["phi_c"], m["phi_0"], m["thickness"]
    P[C_K_OVER_SIGMA] = spring["stiffness"] / sigma
    P[C_ETA] = spring["radiation_damping"]
    P[C_SIGMA] = sigma
    P[C_N_CREEP] = len(creep)
    for i, c in enumerate(creep):
        for j, x in enumerate((c.A, c.n, c.m)):
            P[C_CREEP0 + CREEP_STRIDE * i + j] = x
    return P if shape == () else np.ascontiguousarray(P.T)


# --- the gouge ----------------------------------------------------------------

@njit(cache=True, error_model="numpy")
def signed_power(x, p):
    """sign(x) |x|^p (the creep powers' extension below their base's zero)."""
    if x >= 0.0:
        return math.pow(x, p)
    return -math.pow(-x, p)


@njit(cache=True, error_model="numpy")
def gouge_rates(tau, sigma, phi, P):
    """The layer's strain rates and their derivatives at shear stress tau,
    normal stress sigma (MPa) and porosity phi: (gdot_gr, gr_tau, gr_phi,
    gdot_cr, cr_tau, cr_phi, edot_cr, ed_phi, tan_psi), the derivatives
    partial at fixed (tau, phi) (cns:dilatancy, cns:granular, cns:creep,
    cns:compaction).  NaN outside the domain (phi >= phi_c, or sigma + tau
    tan psi <= 0)."""
    phi_c = P[C_PHI_C]
    dphi = phi_c - phi
    tpsi = 2.0 * P[C_H] * dphi
    den = sigma + tau * tpsi
    if not (dphi > 0.0 and den > 0.0):
        nan = math.nan
        return nan, nan, nan, nan, nan, nan, nan, nan, nan
    at = P[C_A_TILDE]
    ms = P[C_MU_STAR]
    gr = P[C_GDOT_STAR] * math.exp((tau * (1.0 - ms * tpsi) - sigma * (ms + tpsi)) / (at * den))
    iad2 = 1.0 / (at * den * den)
    gr_tau = gr * sigma * (1.0 + tpsi * tpsi) * iad2
    gr_phi = gr * 2.0 * P[C_H] * (sigma * sigma + tau * tau) * iad2
    f1 = phi_c / dphi                       # shear creep's porosity factor
    f2 = (phi - P[C_PHI_0]) / dphi          # compaction's, cut off at phi_0
    f2_phi = (phi_c - P[C_PHI_0]) / (dphi * dphi)
    cr = 0.0
    cr_tau = 0.0
    cr_phi = 0.0
    ed = 0.0
    ed_phi = 0.0
    for i in range(int(P[C_N_CREEP])):
        b = C_CREEP0 + CREEP_STRIDE * i
        A = P[b]
        n = P[b + 1]
        m = P[b + 2]
        s1 = A * math.pow(f1, m * n)
        g = s1 * signed_power(tau, n)
        cr += g
        cr_tau += s1 * n * math.pow(abs(tau), n - 1.0)
        cr_phi += m * n * g / dphi
        s2 = A * math.pow(sigma, n)
        ed += s2 * signed_power(f2, m * n)
        ed_phi += s2 * m * n * math.pow(abs(f2), m * n - 1.0) * f2_phi
    return gr, gr_tau, gr_phi, cr, cr_tau, cr_phi, ed, ed_phi, tpsi


@njit(cache=True, error_model="numpy")
def gouge_velocity(tau, sigma, phi, P):
    """(V, V_tau, V_phi) of cns:velocity at (tau, phi), partials."""
    gr, gr_tau, gr_phi, cr, cr_tau, cr_phi, _, _, _ = gouge_rates(tau, sigma, phi, P)
    h = P[C_THICKNESS]
    return h * (gr + cr), h * (gr_tau + cr_tau), h * (gr_phi + cr_phi)


@njit(cache=True, error_model="numpy")
def lambert_w(z):
    """W(z), z >= 0, by Newton's method on w - z e^-w from ln(1 + z)
    (above the root for z > 0, where the function is concave: monotone)."""
    w = math.log1p(z)
    for _ in range(50):
        e = z * math.exp(-w)
        dw = (w - e) / (1.0 + e)
        w -= dw
        if abs(dw) <= 1e-15 * max(w, 1e-300):
            break
    return w


@njit(cache=True, error_model="numpy")
def frictional_stress(tau_s, sigma, phi, eta, P, v_guess):
    """tau with tau + eta V(tau, phi) = tau_s (cns:balance), eta > 0.

    g(tau) = tau + eta V(tau, phi) - tau_s increases with tau; its root
    lies between tau_s and tau_s - eta V(tau_s) (where g = eta (V(tau) -
    V(tau_s)) has the other sign), cut at the domain's edge -sigma/tan psi.
    Newton's method kept inside that bracket (bisection where a step would
    leave it), from tau_s - eta ``v_guess`` (the last V; NaN: none) or, cold,
    from the root of the balance with ln V linear in tau at tau_s, d = W(z)/c
    below tau_s (z = c eta V(tau_s), c = V_tau/V: Lambert's W).  NaN where
    V(tau_s) is undefined."""
    V, V_tau, _ = gouge_velocity(tau_s, sigma, phi, P)
    if not math.isfinite(V):
        return math.nan
    if V == 0.0:
        return tau_s
    tpsi = 2.0 * P[C_H] * (P[C_PHI_C] - phi)
    edge = -sigma / tpsi
    if V > 0.0:
        lo = max(tau_s - eta * V, edge)
        hi = tau_s
    else:
        lo = tau_s
        hi = tau_s - eta * V
    if math.isfinite(v_guess):
        x = tau_s - eta * v_guess
    elif V > 0.0 and V_tau > 0.0:
        c = V_tau / V
        x = tau_s - lambert_w(c * eta * V) / c
    else:
        x = 0.5 * (lo + hi)
    if not (lo < x < hi):
        x = 0.5 * (lo + hi)
    scale = max(abs(tau_s), sigma)
    for _ in range(BALANCE_ITERATIONS):
        V, V_tau, _ = gouge_velocity(x, sigma, phi, P)
        g = x + eta * V - tau_s
        if g > 0.0:
            hi = x
        elif g < 0.0:
            lo = x
        else:
            return x
        xn = x - g / (1.0 + eta * V_tau)
        if not (lo < xn < hi):
            xn = 0.5 * (lo + hi)
        if abs(xn - x) <= BALANCE_RTOL * scale or not math.isfinite(xn):
            return xn
        x = xn
    return x


@njit(cache=True, error_model="numpy")
def normal_stress_terms(t, P, F):
    """(sigma, K/sigma, (d tau_ext/dt)/sigma, (d sigma/dt)/sigma) at time t,
    sigma = sigma_P + sigma_ext(t); the row's own values and zeros where it
    has no stress perturbation."""
    if F[FT_STRESS] == 0.0:
        return P[C_SIGMA], P[C_K_OVER_SIGMA], 0.0, 0.0
    _, tau_rate, sig_ext, sig_rate = stress_perturbation(t, F)
    sig = P[C_SIGMA] + sig_ext
    return sig, P[C_K_OVER_SIGMA] * P[C_SIGMA] / sig, tau_rate / sig, sig_rate / sig


@njit(cache=True, error_model="numpy")
def cns_rates(t, y, P, F, ws, f, J, want_jac):
    """The right-hand side of cns:spring, cns:porosity, the slip and the
    load-point displacement, and its Jacobian, in the signature of
    :mod:`triggering.solvers.base`.  ``ws[0]`` carries the last V (the
    start of cns:balance's iteration where eta > 0)."""
    mu = y[0]
    phi = y[1]
    if not (math.isfinite(mu) and math.isfinite(phi)):
        f[:] = math.nan
        return False
    vlp = forcing_at(t, F)[0]
    sig, k, stress_rate, sig_rate = normal_stress_terms(t, P, F)
    eta = P[C_ETA]
    tau_s = mu * sig
    tau = frictional_stress(tau_s, sig, phi, eta, P, ws[0]) if eta > 0.0 else tau_s
    gr, gr_tau, gr_phi, cr, cr_tau, cr_phi, ed, ed_phi, tpsi = gouge_rates(tau, sig, phi, P)
    h = P[C_THICKNESS]
    V = h * (gr + cr)
    if not math.isfinite(V):
        f[:] = math.nan
        return False
    ws[0] = V
    comp = tpsi * gr - ed
    f[0] = k * (vlp - V) + (stress_rate - mu * sig_rate)
    f[1] = (1.0 - phi) * comp
    f[2] = V
    f[3] = vlp
    if not want_jac:
        return True
    V_tau = h * (gr_tau + cr_tau)
    V_phi = h * (gr_phi + cr_phi)
    # through cns:balance: d tau/d tau_s = 1/(1 + eta V_tau), d tau/d phi = -eta V_phi/(1 + eta V_tau)
    q = 1.0 / (1.0 + eta * V_tau)
    tau_mu = sig * q
    tau_phi = -eta * V_phi * q
    V_mu = V_tau * tau_mu
    V_phit = V_phi * q
    J[0, 0] = -k * V_mu - sig_rate
    J[0, 1] = -k * V_phit
    J[1, 0] = (1.0 - phi) * tpsi * gr_tau * tau_mu
    J[1, 1] = -comp + (1.0 - phi) * (-2.0 * P[C_H] * gr + tpsi * (gr_phi + gr_tau * tau_phi) - ed_phi)
    J[2, 0] = V_mu
    J[2, 1] = V_phit
    for i in range(4):
        J[i, 2] = 0.0
        J[i, 3] = 0.0
    J[3, 0] = 0.0
    J[3, 1] = 0.0
    return True


@njit(cache=True, error_model="numpy")
def slip_rate(t, y, P, F):
    """The observable: the slip velocity V (m/s), NaN outside the domain."""
    if not (math.isfinite(y[0]) and math.isfinite(y[1])):
        return math.nan
    sig = normal_stress_terms(t, P, F)[0]
    eta = P[C_ETA]
    tau_s = y[0] * sig
    tau = frictional_stress(tau_s, sig, y[1], eta, P, math.nan) if eta > 0.0 else tau_s
    return gouge_velocity(tau, sig, y[1], P)[0]


@njit(cache=True, error_model="numpy")
def no_switch(t, y, P, F):
    """The law is smooth: no switching function (NaN)."""
    return math.nan


@njit(cache=True, error_model="numpy")
def slip_rate_no_switch(t, y, P, F):
    """(:func:`slip_rate`, :func:`no_switch`) at one point."""
    return slip_rate(t, y, P, F), math.nan


@njit(cache=True, error_model="numpy")
def stress_jump(y, P_old, P_new):
    """State map where sigma or the static shear stress steps between
    intervals (a loading step; a stress step; a sampled stress starting or
    ending with a nonzero value): the applied shear stress plus the step
    carries over (mu = tau_s/sigma jumps), the porosity is continuous, and
    V follows from cns:balance at the new stresses.  sigma includes the
    transient normal perturbation on each side (``C_SIGMA_EXT0`` after the
    jump, less ``C_SIGMA_EXT_JUMP`` before).  True also where only
    ``C_FORCING_JUMP`` is set (state unchanged)."""
    d_tau = P_new[C_TAU_STEPS] - P_old[C_TAU_STEPS]
    d_sig = P_new[C_SIGMA_EXT_JUMP]
    if P_new[C_SIGMA] == P_old[C_SIGMA] and d_tau == 0.0 and d_sig == 0.0:
        return P_new[C_FORCING_JUMP] != 0.0
    sig = P_new[C_SIGMA_EXT0]
    y[0] = (y[0] * (P_old[C_SIGMA] + sig - d_sig) + d_tau) / (P_new[C_SIGMA] + sig)
    return True


def new_workspace() -> np.ndarray:
    """ws[0]: the last slip velocity (NaN: none yet); ws[1]: the
    integrator's branch slot (unused: the law is smooth)."""
    return np.array([np.nan, 0.0])


# --- steady state (Python, at the edges) ----------------------------------------

def steady_state(material: CNSMaterial, sigma: float, v: float) -> tuple[float, float]:
    """(tau, phi) of steady sliding at slip velocity v (m/s): V(tau, phi) =
    v and d phi/dt = 0.  Along V = v, d phi/dt falls strictly with phi
    (tan psi falls, compaction creep rises, and the granular rate with
    it), from > 0 at phi_0 to -inf at phi_c: one root, by Brent's method;
    tau(phi) inside it likewise (V rises with tau)."""
    from scipy.optimize import brentq

    from .rate_state import Spring
    if not v > 0:
        raise ValueError(f"steady sliding needs a velocity > 0, got {v!r}")
    P = pack(material, Spring(1.0), sigma)

    def tau_at(phi):
        tpsi = 2.0 * material.dilatancy_factor * (material.phi_c - phi)
        lo = -sigma / tpsi * (1.0 - 1e-12)
        hi = max(sigma, 1.0)
        while gouge_velocity(hi, sigma, phi, P)[0] < v:
            hi *= 2.0
        return brentq(lambda tau: gouge_velocity(tau, sigma, phi, P)[0] - v, lo, hi, xtol=1e-15,
                      rtol=4 * np.finfo(float).eps, maxiter=500)

    def porosity_rate(phi):
        r = gouge_rates(tau_at(phi), sigma, phi, P)
        return r[8] * r[0] - r[6]

    span = material.phi_c - material.phi_0
    phi = brentq(porosity_rate, material.phi_0, material.phi_c - 1e-12 * span, xtol=1e-15,
                 rtol=4 * np.finfo(float).eps, maxiter=500)
    return tau_at(phi), phi
