"""The physics functions against independent evaluations of the paper's
formulas (mpmath at 50 digits) and against finite differences."""
from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest

from triggering.model.parameters import PRESETS, Material, inertial_time, pack
from triggering.model.stz import (bias_deficit, chi_hat, mu_0, new_workspace, pack_forcing,
                                  plastic_strain_rate, stz_rates)

mp.mp.dps = 50
MAT = PRESETS["angular-quartz-sand"]
CHI0, CHI1, CHIA, A, Q0 = MAT.chi_hat0, MAT.chi_hat1, MAT.chi_hatA, MAT.A, MAT.q0


def test_presets_are_the_papers_values():
    m = PRESETS["angular-quartz-sand"]
    assert (m.grain_size, m.grain_density, m.shear_modulus) == (350e-6, 1600.0, 109.0)
    assert (m.R0, m.A0, m.eps0, m.epsZ, m.eps1) == (1.0, 0.01, 1.5, 0.5, 0.3)
    assert (m.xi0, m.tau_f, m.chi_hat0) == (4e-3, 0.013, 0.3)
    assert (m.mu1, m.mu2) == (0.3, 3.7e-3)
    assert (m.chi_hat1, m.chi_hatA, m.A, m.q0) == (0.02, 0.33, 2.0, 2.0)
    f = PRESETS["frictionless-beads"]
    assert f.xi0 == 0.0 and f.replace(xi0=m.xi0) == m


def test_material_rejects_bad_values():
    with pytest.raises(ValueError, match="shear_modulus"):
        Material(shear_modulus=-1.0)
    with pytest.raises(ValueError, match="chi_hatA"):
        Material(chi_hatA=0.2)


def test_inertial_time():
    # tau = a sqrt(rho_G / p): 350 um * sqrt(1600 / 60e6) = 1.807e-6 s
    assert inertial_time(MAT, 60.0) == pytest.approx(350e-6 * math.sqrt(1600 / 60e6), rel=1e-15)


def _q_of_chi(chi):
    """eq:vft forward, exactly: q = q0 exp[-(A/chi + alpha_eff(chi))]."""
    chi = mp.mpf(chi)
    alpha = CHI1 / (chi - CHI0) * mp.exp(-3 * (chi - CHI0) / (mp.mpf(CHIA) - CHI0))
    return Q0 * mp.exp(-(A / chi + alpha))


def _chi_of_q(q):
    q = mp.mpf(q)
    L = mp.log(Q0 / q)
    f = lambda u: A / (CHI0 + u) + CHI1 / u * mp.exp(-3 * u / (mp.mpf(CHIA) - CHI0)) - L
    lo, hi = mp.mpf("1e-40"), mp.mpf("1e40")
    # bisection in log u: f is monotone decreasing in u
    a, b = mp.log(lo), mp.log(hi)
    for _ in range(400):
        m = (a + b) / 2
        if f(mp.exp(m)) > 0:
            a = m
        else:
            b = m
    return CHI0 + mp.exp((a + b) / 2)


@pytest.mark.parametrize("q", [1e-300, 1e-200, 1e-100, 1e-30, 1e-12, 1e-6, 1e-4, 1e-3,
                               3e-3, 1e-2, 0.1, 0.5, 1.0, 1.9, 1.999, 2 - 1e-9, 2 - 1e-12])
def test_chi_hat_inverts_vft_to_1e12(q):
    exact = _chi_of_q(q)
    for guess in (math.nan, 0.0, 1e-9, 3e-4, 0.5, 80.0):     # cold and badly warm-started
        c, c_lnq, u, L, dudL = chi_hat(q, CHI0, CHI1, CHIA, A, Q0, guess)
        assert abs(c - float(exact)) <= 1e-12 * float(exact), (q, guess, c, exact)
    # derivative: q dchi/dq against the exact inverse
    dq = mp.mpf(q) * mp.mpf("1e-20")
    d_exact = (_chi_of_q(mp.mpf(q) + dq) - _chi_of_q(mp.mpf(q) - dq)) / (2 * dq) * q
    assert c_lnq == pytest.approx(float(d_exact), rel=1e-6)


def test_chi_hat_warm_start_follows_the_tangent():
    c1, _, u, L, dudL = chi_hat(1e-4, CHI0, CHI1, CHIA, A, Q0, math.nan)
    for q in (1.001e-4, 1.1e-4, 3e-4, 0.5):
        warm = chi_hat(q, CHI0, CHI1, CHIA, A, Q0, u, L, dudL)[0]
        cold = chi_hat(q, CHI0, CHI1, CHIA, A, Q0, math.nan)[0]
        assert warm == pytest.approx(cold, rel=1e-13)


def test_chi_hat_quadratic_warm_start():
    # the right-hand side's warm start: tangent and curvature of u(L)
    from triggering.model.stz import chi_hat_warm
    c1, _, u, L, dudL, d2 = chi_hat_warm(1e-4, CHI0, CHI1, CHIA, A, Q0, math.nan, math.nan, 0.0, 0.0)
    assert d2 != 0.0 and math.isfinite(d2)
    for q in (1.001e-4, 1.1e-4, 3e-4, 0.5):
        warm = chi_hat_warm(q, CHI0, CHI1, CHIA, A, Q0, u, L, dudL, d2)
        cold = chi_hat(q, CHI0, CHI1, CHIA, A, Q0, math.nan)
        assert warm[0] == pytest.approx(cold[0], rel=1e-13)
        assert warm[1] == pytest.approx(cold[1], rel=1e-9)
    # d2 against a difference of the slopes du/dL at neighbouring L
    h = 1e-4
    s_p = chi_hat_warm(1e-4 * math.exp(-h), CHI0, CHI1, CHIA, A, Q0, math.nan, math.nan, 0.0, 0.0)[4]
    s_m = chi_hat_warm(1e-4 * math.exp(h), CHI0, CHI1, CHIA, A, Q0, math.nan, math.nan, 0.0, 0.0)[4]
    assert d2 == pytest.approx((s_p - s_m) / (2 * h), rel=1e-5)


def test_chi_hat_limits():
    assert chi_hat(0.0, CHI0, CHI1, CHIA, A, Q0, math.nan)[0] == CHI0
    assert chi_hat(Q0, CHI0, CHI1, CHIA, A, Q0, math.nan)[0] == math.inf
    assert chi_hat(3.0, CHI0, CHI1, CHIA, A, Q0, math.nan)[0] == math.inf


def _deficit_exact(mu, chi, rho):
    """T - m_eq straight from eq:m_eq, in 200-digit arithmetic: the formula
    cancels catastrophically, which is the point of the test."""
    mp.mp.dps = 200
    mu, chi, rho = mp.mpf(mu), mp.mpf(chi), mp.mpf(rho)
    T = mp.tanh(MAT.eps0 * mu / (MAT.epsZ * chi))
    mu0 = MAT.mu1 + MAT.mu2 * mp.exp(1 / chi)
    B = 1 + mu / mu0 * T + rho / (2 * MAT.R0)
    m = mu0 / (2 * mu) * (B - mp.sqrt(B * B - 4 * mu / mu0 * T))
    mp.mp.dps = 50
    return T - m


@pytest.mark.parametrize("mu", [1e-8, 1e-4, 0.01, 0.3, 0.9, 1.5, 3.0])
@pytest.mark.parametrize("chi", [0.05, 0.18, 0.25, 0.4])
@pytest.mark.parametrize("rho", [0.0, 1e-9, 5e-4, 2e-3, 0.1])
def test_m_eq_without_cancellation(mu, chi, rho):
    e = math.exp(-1 / chi)
    M = MAT.mu1 * e + MAT.mu2
    T = math.tanh(MAT.eps0 * mu / (MAT.epsZ * chi))
    phi, _ = bias_deficit(mu * e / M * T, rho / (2 * MAT.R0))
    exact = _deficit_exact(mu, chi, rho)
    if rho == 0 and abs(exact) < 1e-100:   # below yield: m_eq = T exactly
        assert phi == 0.0
    else:
        assert T * phi == pytest.approx(float(exact), rel=1e-12, abs=0)


def test_m_eq_rho_zero_branches():
    # below yield m_eq = T (no flow); above, m_eq = mu0/mu
    chi = 0.25
    mu0 = float(mu_0(chi, MAT.mu1, MAT.mu2))
    for mu in (0.5 * mu0, 0.99 * mu0):
        assert plastic_strain_rate(mu, chi, pack(MAT, 60.0), 0.0) == 0.0
    mu = 2.0 * mu0
    T = math.tanh(MAT.eps0 * mu / (MAT.epsZ * chi))
    P = pack(MAT, 60.0)
    expected = 4 * MAT.eps0 * MAT.R0 / inertial_time(MAT, 60.0) * math.exp(-1 / chi) * (T - mu0 / mu)
    assert plastic_strain_rate(mu, chi, P, 0.0) == pytest.approx(expected, rel=1e-13)


@pytest.mark.parametrize("chi", [1e-4, 1e-3, 0.01])
def test_small_chi_is_finite(chi):
    P = pack(MAT, 60.0)
    f, J, ft = np.empty(3), np.empty((3, 3)), np.empty(3)
    for rho in (0.0, 5e-4):
        ok = stz_rates(0.0, np.array([0.5, chi, 0.0]), P, pack_forcing(100.0, rho, 0.18),
                       new_workspace(), f, J, True)
        assert ok and np.all(np.isfinite(f)) and np.all(np.isfinite(J))


def test_outside_domain_reports_false_not_nan_propagation():
    P = pack(MAT, 60.0)
    f, J, ft = np.empty(3), np.empty((3, 3)), np.empty(3)
    assert not stz_rates(0.0, np.array([0.5, -0.1, 0.0]), P, pack_forcing(100.0), new_workspace(),
                         f, J, True)
    assert math.isnan(plastic_strain_rate(0.5, 0.0, P, 0.0))


@pytest.mark.parametrize("state", [(0.5, 0.25), (1.2, 0.2), (0.3, 0.35), (0.05, 0.18),
                                   (0.9, 0.3), (0.45, 0.27), (-0.4, 0.3)])
@pytest.mark.parametrize("rho,friction", [(0.0, True), (5e-4, True), (2e-3, True), (5e-4, False)])
def test_jacobian_matches_finite_differences(state, rho, friction):
    mat = MAT if friction else PRESETS["frictionless-beads"]
    P = pack(mat, 60.0)
    F = pack_forcing(100.0, rho, 0.18)
    ws = new_workspace()
    f, J, ft = np.empty(3), np.empty((3, 3)), np.empty(3)
    y = np.array([state[0], state[1], 0.1])
    stz_rates(0.0, y, P, F, ws, f, J, True)
    Jn = np.zeros((3, 3))
    for k in range(2):
        d = 1e-6 * abs(y[k])
        fp, fm = np.empty(3), np.empty(3)
        yp, ym = y.copy(), y.copy()
        yp[k] += d
        ym[k] -= d
        stz_rates(0.0, yp, P, F, ws, fp, J.copy(), False)
        stz_rates(0.0, ym, P, F, ws, fm, J.copy(), False)
        Jn[:, k] = (fp - fm) / (2 * d)
    scale = np.abs(Jn).max(axis=1, keepdims=True) + 1e-300
    assert np.all(np.abs(J - Jn) <= 1e-5 * scale), (J, Jn)
    assert np.all(J[:, 2] == 0.0)


@pytest.mark.parametrize("rho", [0.0, 5e-4])
def test_event_rate_and_switch_is_the_two_functions(rho):
    # the integrator evaluates both through one function at each new step point
    from triggering.model.stz import event_rate, event_rate_and_switch, yield_switch
    P = pack(MAT, 60.0)
    F = pack_forcing(100.0, rho=rho)
    rng = np.random.default_rng(3)
    for mu, chi in [*zip(rng.uniform(0.0, 1.5, 50), rng.uniform(0.05, 1.0, 50)), (0.5, 0.0), (0.5, -1.0)]:
        y = np.array([mu, chi, 0.0])
        g, s = event_rate_and_switch(0.0, y, P, F)
        np.testing.assert_array_equal([g, s], [event_rate(0.0, y, P, F), yield_switch(0.0, y, P, F)])
