"""Compiled Radau IIA of order 5 (three stages), after Hairer & Wanner's
code ``radau5.f`` (*Solving Ordinary Differential Equations II*, 2nd ed.,
Springer 1996, Sec. IV.8).

The implicit collocation method: the stage increments Z_i = Y_i - y0 solve
Z = h (A x I) F(Z), by simplified Newton iterations with the Jacobian at
the step start, decoupled by the eigenvalues of A^-1 (one real, gamma, and
a complex pair alpha +- i beta) into one real and one complex n x n
system (numba complex128).  As in radau5.f:

* the Newton iteration starts from the collocation polynomial of the
  previous step, extrapolated; it stops when theta/(1 - theta) |dW| <
  fnewt = max(10 eps/rtol, min(0.03, sqrt(rtol))) (theta the contraction
  rate, carried from the previous step for the first iteration); it is
  abandoned (step retried with a smaller h) where it diverges or would
  not converge within 7 iterations;
* the error estimate err = (gamma/h I - J)^-1 (f(y0) + (e . Z)/h), of
  order 3, with the second estimate through one more evaluation of f
  after a rejection or at the first step;
* the step-size controller: h_new = h / max(1/8, min(5, err^(1/4) / fac))
  with fac = safety * (1 + 2 nit)/(nit_used + 2 nit), and Gustafsson's
  predictive correction;
* the dense output is the collocation polynomial (cubic through y0 and
  the three stages), written in the form of :func:`.step.dense_eval`.

Two additions to radau5.f, for the relaxation after a slip, where the
error estimate allows steps several times larger than the ones on which
the simplified Newton iteration (Jacobian of the step start) converges:
there, radau5.f's controller alternates between a step whose iteration
diverges and one half as large (on the Fig. 3 scene at rtol 1e-4, 1284
failed iterations for 1568 accepted steps).  Here (i) a diverging
iteration (theta >= 0.99) shrinks h by THETA_REF/theta (within [0.1, 0.5])
instead of 0.5; (ii) after a failed iteration at h_f, the step is capped
at NEWT_BACKOFF h_f, the cap growing by NEWT_REGROW per accepted step; and
an accepted step of contraction theta > THETA_REF caps the next at
h THETA_REF/theta.  (On that scene: 336 rejected steps instead of 1341,
a quarter fewer RHS evaluations.)  And where a step was cut at the
yield kink, the next step starts from zero increments and assumes no
contraction (theta/(1 - theta) = 1): a first iteration accepted on the
previous branch's theta gave a step with an error of ~12 tolerance
weights (the stress suite's jamming case).  Likewise a first iteration
whose correction exceeds one tolerance weight is never accepted on the
last step's contraction alone: after a stretch of linear behaviour
(theta ~ 0, as in elastic loading) radau5.f's test accepts any first
iteration, and one at the yield point drove mu from 0.34 to -0.30 in one
step (frictionless, 9.7 MPa, 4e-4/s, rtol 1e-3: a stress-suite case).

The rtol given is used as it is (radau5.f maps it to 0.1 rtol^(2/3)
first; scipy's Radau does not).  The Jacobian is the analytic one of the
right-hand side, evaluated with f at every step start.  No df/dt is
needed (the stages are evaluated at their own times), so ``tscale`` is
ignored.

Everything around the step -- breakpoint intervals integrated exactly to
their ends, the crossing log located on the dense output, branch switching
at the yield kink, the trajectory, status codes and counters -- is that of
:mod:`.step` (:func:`.step.finish_step`, :func:`.step.table_integrator`),
with the contract of :mod:`.base`.  The binding to a model is in
:mod:`.bound`.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .base import DOMAIN_ERROR, K_H, S_ACCEPTED, S_FUN, S_LU, S_REJECTED, SUCCESS
from .calls import rates_at
from .step import (EPS, _borrow, _initial_step, _lu, _lu_solve, dense_eval, err_norm, finish_step,
                   gustafsson, interval_branch, jacobian_at, outside, step_guard, table_integrator)

NIT = 7                    # Newton iterations at the most (radau5.f default)
SAFE = 0.9
FAC_LO, FAC_HI = 1.0 / 8.0, 5.0    # h_new / h in [1/5, 8]: quot = h/h_new in [1/8, 5]
THETA_REF = 0.5
NEWT_BACKOFF, NEWT_REGROW = 0.8, 1.1


def _coefficients():
    """Radau IIA (s = 3): nodes, the eigen-decomposition of A^-1 in real
    form (T^-1 A^-1 T = [[gamma, 0, 0], [0, alpha, beta], [0, -beta,
    alpha]]), the error-estimate weights and the dense-output map."""
    s6 = math.sqrt(6.0)
    c = np.array([(4.0 - s6) / 10.0, (4.0 + s6) / 10.0, 1.0])
    A = np.array([[(88.0 - 7.0 * s6) / 360.0, (296.0 - 169.0 * s6) / 1800.0, (-2.0 + 3.0 * s6) / 225.0],
                  [(296.0 + 169.0 * s6) / 1800.0, (88.0 + 7.0 * s6) / 360.0, (-2.0 - 3.0 * s6) / 225.0],
                  [(16.0 - s6) / 36.0, (16.0 + s6) / 36.0, 1.0 / 9.0]])
    lam, V = np.linalg.eig(np.linalg.inv(A))
    real = int(np.argmin(np.abs(lam.imag)))
    cplx = int(np.argmax(lam.imag))           # alpha + i beta, beta > 0
    gamma = lam[real].real
    mu = lam[cplx]
    # columns: the real eigenvector, then Re and Im of the complex one, so
    # that A^-1 T = T [[gamma, 0, 0], [0, alpha, beta], [0, -beta, alpha]]
    T = np.column_stack([V[:, real].real, V[:, cplx].real, V[:, cplx].imag])
    TI = np.linalg.inv(T)
    # with W = T^-1 Z: the real system for W[0], and the complex one for
    # W[1] + i W[2], has the eigenvalue alpha - i beta in this basis
    e = np.array([-13.0 - 7.0 * s6, -13.0 + 7.0 * s6, -1.0]) / 3.0
    # dense output: u(theta) = (1-theta) y0 + theta y1 + theta (1-theta) (D0 + theta D1),
    # through y0 + Z_k at theta = c_k (y1 = y0 + Z_3); D = H Z
    q = np.array([[1.0 / (c[0] * (1.0 - c[0])), 0.0, -1.0 / (1.0 - c[0])],
                  [0.0, 1.0 / (c[1] * (1.0 - c[1])), -1.0 / (1.0 - c[1])]])
    H = np.array([(c[1] * q[0] - c[0] * q[1]) / (c[1] - c[0]), (q[1] - q[0]) / (c[1] - c[0])])
    return c, T, TI, gamma, mu.real, mu.imag, e, H


C, T, TI, GAMMA, ALPHA, BETA, E, H = _coefficients()


class Radau5Tableau:
    """The coefficients as the compiled integrator takes them (the
    counterpart of :class:`.tableaus.Tableau` for :class:`.integration.Integration`)."""
    name = "Radau5"
    reference = "Hairer & Wanner, Solving ODEs II (1996), Sec. IV.8; radau5.f"
    order = 5

    def as_tuple(self):
        return (C, T, TI, GAMMA, ALPHA, BETA, E, H)


RADAU5 = Radau5Tableau()


@njit(inline="always")
def _scratch(n, tab):
    """The work arrays for n unknowns, allocated once per kernel call (as
    :func:`.rodas._scratch`): V: six vectors; work: the three of
    :func:`.step.finish_step`; J, the real and complex matrices and their
    pivots, the stages' f, Z and W, cd; the right-hand sides of the real
    and complex solves (one row each: :func:`.step._lu_solve` solves a
    row in place)."""
    return (np.empty((6, n)), np.empty((3, n)), np.empty((n, n)), np.empty((n, n)),
            np.empty((n, n), dtype=np.complex128), np.empty(n, dtype=np.int64),
            np.empty(n, dtype=np.int64), np.empty((3, n)), np.empty((3, n)), np.empty((3, n)),
            np.empty((2, n)), np.empty((1, n)), np.empty((1, n), dtype=np.complex128))


@njit(error_model="numpy")
def integrate(fun, obs, sw, obsw, tab, t0, t1, y, P, F, tscale, ws, rtol, atol, hmax, max_steps,
              thr_on, thr_off, thr_ext, carry, store, traj, ntraj, log, nlog, stats, scratch):
    """Advance ``y`` (in place) from t0 to t1 with constant forcing ``F``:
    the contract and return values of :func:`.rodas.integrate`; ``tab`` is
    :meth:`Radau5Tableau.as_tuple`, ``scratch`` :func:`_scratch`."""
    TC, TT, TTI, gam, alp, bet, TE, TH = tab
    n = y.shape[0]
    # borrowed views (see .step._borrow): the arrays outlive this call
    V, work, J, Mr, Mc, pr, pc, fs, Z, W, cd, Br, Bc = _borrow(scratch)
    br, bc = _borrow((Br[0], Bc[0]))
    f0, u, ynew, scal, ev, y_old = _borrow((V[0], V[1], V[2], V[3], V[4], V[5]))
    y, P, F, ws = _borrow((y, P, F, ws))

    # f and J at the step start: at the loop's top, at the interval's start
    # and after each accepted step (one call site: each inlines the whole
    # right-hand side into the kernel, and its compile time grows with them)
    t = t0
    g_prev = interval_branch(obs, sw, t, y, P, F, ws)
    have_jac = False
    first = not carry[K_H] > 0.0     # the first step of the whole run
    h = min(carry[K_H], hmax)
    fnewt = max(10.0 * EPS / rtol, min(0.03, math.sqrt(rtol)))
    # Newton: the contraction estimate, and the cap on h after a failure
    faccon = 1.0
    theta = 1.0
    h_newt = math.inf
    # the last accepted step's polynomial (cd, y_old, h_old) predicts the stages
    have_guess = False
    h_old = h
    # the controller
    reject = False
    h_acc = h
    err_acc = 1.0
    n_accepted_here = 0
    n_domain = 0
    n_switch = 0
    status = SUCCESS

    while t < t1:
        if not have_jac:
            if not jacobian_at(fun, t, y, P, F, ws, f0, J, stats):
                return DOMAIN_ERROR, t, traj, ntraj, log, nlog
            have_jac = True
            if first and not h > 0.0:
                h = min(_initial_step(t0, t1, y, f0, rtol, atol), hmax)
                h_old = h
        status, h, last = step_guard(stats, max_steps, t, t1, h, n_domain)
        if status != SUCCESS:
            break

        # (gamma/h) I - J and ((alpha - i beta)/h) I - J
        fr = gam / h
        fc = complex(alp / h, -bet / h)
        for i in range(n):
            for j in range(n):
                Mr[i, j] = -J[i, j]
                Mc[i, j] = -J[i, j]
            Mr[i, i] += fr
            Mc[i, i] += fc
        stats[S_LU] += 2
        if not (_lu(Mr, pr) and _lu(Mc, pc)):
            h *= 0.5
            stats[S_REJECTED] += 1
            reject = True
            continue

        for i in range(n):
            scal[i] = atol[i] + rtol * abs(y[i])
        # starting values: the last step's collocation polynomial, extrapolated
        if have_guess:
            for k in range(3):
                dense_eval(1.0 + TC[k] * h / h_old, y_old, y, cd, u)
                for i in range(n):
                    Z[k, i] = u[i] - y[i]
        else:
            for k in range(3):
                for i in range(n):
                    Z[k, i] = 0.0
        for k in range(3):
            for i in range(n):
                W[k, i] = TTI[k, 0] * Z[0, i] + TTI[k, 1] * Z[1, i] + TTI[k, 2] * Z[2, i]

        # simplified Newton
        faccon = max(faccon, EPS) ** 0.8
        converged = False
        ok = True
        newt = 0
        dyno_old = 1.0
        thq_old = 1.0
        hfac = 0.5           # the step reduction if the iteration fails
        while newt < NIT:
            for k in range(3):
                for i in range(n):
                    u[i] = y[i] + Z[k, i]
                ok = rates_at(fun, t + TC[k] * h, u, P, F, ws, fs[k], J, False) and ok
            stats[S_FUN] += 3
            newt += 1
            if not ok:
                break
            for i in range(n):
                a0 = TTI[0, 0] * fs[0, i] + TTI[0, 1] * fs[1, i] + TTI[0, 2] * fs[2, i]
                a1 = TTI[1, 0] * fs[0, i] + TTI[1, 1] * fs[1, i] + TTI[1, 2] * fs[2, i]
                a2 = TTI[2, 0] * fs[0, i] + TTI[2, 1] * fs[1, i] + TTI[2, 2] * fs[2, i]
                br[i] = a0 - fr * W[0, i]
                bc[i] = complex(a1, a2) - fc * complex(W[1, i], W[2, i])
            _lu_solve(Mr, pr, Br, 0)
            _lu_solve(Mc, pc, Bc, 0)
            dyno = 0.0
            for i in range(n):
                dyno += (br[i] / scal[i]) ** 2 + (bc[i].real / scal[i]) ** 2 + (bc[i].imag / scal[i]) ** 2
            dyno = math.sqrt(dyno / (3 * n))
            if not math.isfinite(dyno):
                ok = False
                break
            if newt > 1:
                thq = dyno / dyno_old
                theta = thq if newt == 2 else math.sqrt(thq * thq_old)
                thq_old = thq
                if theta < 0.99:
                    faccon = theta / (1.0 - theta)
                    dyth = faccon * dyno * theta ** (NIT - 1 - newt) / fnewt
                    if dyth >= 1.0:
                        qnewt = max(1e-4, min(20.0, dyth))
                        hfac = 0.8 * qnewt ** (-1.0 / (4.0 + NIT - 1 - newt))
                        break
                else:
                    # diverging: a step with theta near THETA_REF
                    hfac = max(0.1, min(0.5, THETA_REF / theta))
                    break
            dyno_old = max(dyno, EPS)
            for i in range(n):
                W[0, i] += br[i]
                W[1, i] += bc[i].real
                W[2, i] += bc[i].imag
            for k in range(3):
                for i in range(n):
                    Z[k, i] = TT[k, 0] * W[0, i] + TT[k, 1] * W[1, i] + TT[k, 2] * W[2, i]
            # a first iteration is trusted on the last step's contraction
            # only if its correction is within one tolerance weight
            if faccon * dyno <= fnewt and (newt > 1 or dyno <= 1.0):
                converged = True
                break
        if ok and not converged:
            h_newt = NEWT_BACKOFF * h
            stats[S_REJECTED] += 1
            h *= hfac
            reject = True
            faccon = 1.0
            continue

        # error estimate
        for i in range(n):
            ynew[i] = y[i] + Z[2, i]
            ev[i] = (TE[0] * Z[0, i] + TE[1] * Z[1, i] + TE[2] * Z[2, i]) / h
            br[i] = f0[i] + ev[i]
        _lu_solve(Mr, pr, Br, 0)
        err = err_norm(br, y, ynew, atol, rtol)
        if ok and err >= 1.0 and (first or reject):
            for i in range(n):
                u[i] = y[i] + br[i]
            if rates_at(fun, t, u, P, F, ws, fs[0], J, False):
                for i in range(n):
                    br[i] = fs[0, i] + ev[i]
                _lu_solve(Mr, pr, Br, 0)
                err = err_norm(br, y, ynew, atol, rtol)
            stats[S_FUN] += 1
        # outside the domain in some stage (not ok) or at the end: shrink hard and retry
        gs_new, out, h, n_domain = outside(obsw, t, h, ynew, P, F, err, ok, n_domain, stats)
        if out:
            reject = True
            continue
        err = max(err, 1e-10)

        fac = min(SAFE, SAFE * (1.0 + 2.0 * NIT) / (newt + 2.0 * NIT))
        quot = max(FAC_LO, min(FAC_HI, err ** 0.25 / fac))
        hnew = h / quot
        if err < 1.0:
            # accepted
            first = False
            stats[S_ACCEPTED] += 1
            n_accepted_here += 1
            if n_accepted_here > 1:
                quot = gustafsson(quot, h, h_acc, err, err_acc, 0.25, SAFE, FAC_LO, FAC_HI)
                hnew = h / quot
            h_acc = h
            err_acc = max(1e-2, err)
            if newt > 1 and theta > THETA_REF:
                # not beyond where the Newton iteration would contract by THETA_REF
                hnew = min(hnew, h * max(THETA_REF / theta, 0.2))
            # not straight back to a step size where Newton failed
            h_newt *= NEWT_REGROW
            hnew = min(hnew, max(h_newt, h))
            for m in range(2):
                for i in range(n):
                    cd[m, i] = TH[m, 0] * Z[0, i] + TH[m, 1] * Z[1, i] + TH[m, 2] * Z[2, i]
            for i in range(n):
                y_old[i] = y[i]
            h_old = h
            t, h, g_prev, cut, n_switch, traj, ntraj, log, nlog = finish_step(
                fun, obs, sw, P, F, t, h, t1, last, y, ynew, cd, g_prev, gs_new, ws,
                (thr_on, thr_off, thr_ext), carry, store, traj, ntraj, log, nlog, stats, work, J,
                n_switch, n_accepted_here, hnew, reject, hmax)
            reject = False
            # the polynomial predicts the next stages, and theta the next
            # contraction, unless the step was cut at the surface
            have_guess = not cut
            if cut:
                faccon = 1.0
            have_jac = False
        else:
            stats[S_REJECTED] += 1
            h = 0.1 * h if first else hnew
            reject = True
    return status, t, traj, ntraj, log, nlog


integrate_table = table_integrator(integrate, _scratch)
