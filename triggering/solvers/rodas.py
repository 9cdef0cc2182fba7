"""Compiled, L-stable Rosenbrock methods: Rodas4 (order 4) and Rodas5P (order 5).

The methods of :mod:`.tableaus`, in the form of Hairer & Wanner's code
``rodas.f`` (*Solving Ordinary Differential Equations II*, 2nd ed.,
Springer 1996, Sec. IV.7): one Jacobian and one LU decomposition per step,
stiffly accurate stages (the last increment is the error estimate), a
continuous extension for dense output, and the step-size controller of
Sec. IV.8 with Gustafsson's predictive correction.

This module is the method only: :func:`integrate` advances the state
through one breakpoint interval and hands every accepted step, with its
dense output, to :func:`.step.finish_step` (event location, branch
switching, log and trajectory), as every method of the package does (the
contract is in :mod:`.base`).  :data:`integrate_table` runs it through a
whole table; :mod:`.bound` compiles it for a model.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .base import (AUTO_EXPLICIT, AUTO_OFF, DOMAIN_ERROR, HAND_OVER, K_H, K_METHOD, S_ACCEPTED,
                   S_FUN, S_LU, S_REJECTED, S_TO_EXPLICIT, SUCCESS)
from .calls import rates_at
from .stiffness import calm_vote
from .step import (_borrow, _dfdt, _initial_step, _lu, _lu_solve, err_norm, finish_step, gustafsson,
                   interval_branch, jacobian_at, outside, step_guard, table_integrator)

# Step-size controller (rodas.f defaults): 0.2 <= h_new/h <= 6, safety 0.9.
FAC_MIN, FAC_MAX, SAFE = 0.2, 6.0, 0.9


@njit(inline="always")
def _scratch(n, tab):
    """The integrator's work arrays for n unknowns and the tableau ``tab``
    (its stages, its dense-output coefficients): allocated once per kernel
    call, not per interval.  (V: six vectors; work: the three of
    :func:`finish_step`; J, W, piv, K, cd.)"""
    s = tab[3].shape[0]
    m = tab[6].shape[0]
    return (np.empty((6, n)), np.empty((3, n)), np.empty((n, n)), np.empty((n, n)),
            np.empty(n, dtype=np.int64), np.empty((s, n)), np.empty((m, n)))


@njit(error_model="numpy")
def integrate(fun, obs, sw, obsw, tab, t0, t1, y, P, F, tscale, ws, rtol, atol, hmax, max_steps,
              thr_on, thr_off, thr_ext, carry, store, traj, ntraj, log, nlog, stats, scratch):
    """Advance ``y`` (in place) from t0 to t1 with constant forcing ``F``.

    Returns (status, t, traj, ntraj, log, nlog): the time reached, the
    (possibly reallocated) trajectory and log arrays and their fill counts.
    ``carry`` holds the open-event flag, running extremes and the next
    step size across calls; ``stats`` accumulates the counters.  ``tab``
    is a :meth:`.tableaus.Tableau.as_tuple`; ``scratch`` is
    :func:`_scratch`; ``obsw(t, y, P, F)`` returns ``(obs, sw)`` at one
    point (the two share most of their work).
    """
    GAMMA, TA, TC, TCC, TD, TB, TH, err_exp = tab
    s = TCC.shape[0]
    n = y.shape[0]
    # borrowed views (see _borrow): the arrays outlive this call
    V, work, J, W, piv, K, cd = _borrow(scratch)
    f0, fs, ft, fm, u, ynew = _borrow((V[0], V[1], V[2], V[3], V[4], V[5]))
    y, P, F, ws = _borrow((y, P, F, ws))
    ft[:] = 0.0

    t = t0
    g_prev = interval_branch(obs, sw, t, y, P, F, ws)
    # f, J (and df/dt) at the step start are evaluated in one place, the
    # loop's top: each call site of fun inlines the whole right-hand side
    # into the kernel, and its compile time grows with them
    have_jac = False
    h = min(carry[K_H], hmax)
    reject = False
    n_accepted_here = 0
    h_acc = h
    err_acc = 1.0
    status = SUCCESS
    n_domain = 0
    n_switch = 0

    while t < t1:
        if not have_jac:
            if not jacobian_at(fun, t, y, P, F, ws, f0, J, stats):
                return DOMAIN_ERROR, t, traj, ntraj, log, nlog
            if not h > 0.0:          # the run's first step
                h = min(_initial_step(t0, t1, y, f0, rtol, atol), hmax)
            if tscale > 0.0:
                _dfdt(fun, t, y, P, F, ws, tscale, fs, fm, J, ft, stats)
            have_jac = True
        status, h, last = step_guard(stats, max_steps, t, t1, h, n_domain)
        if status != SUCCESS:
            break

        # W = I/(gamma h) - J
        fac = 1.0 / (h * GAMMA)
        for i in range(n):
            for j in range(n):
                W[i, j] = -J[i, j]
            W[i, i] += fac
        stats[S_LU] += 1
        if not _lu(W, piv):
            h *= 0.25
            stats[S_REJECTED] += 1
            continue

        ok = True
        for i in range(n):
            K[0, i] = f0[i] + h * TD[0] * ft[i]
        _lu_solve(W, piv, K, 0)
        for st in range(1, s):
            for i in range(n):
                acc = y[i]
                for j in range(st):
                    acc += TA[st, j] * K[j, i]
                u[i] = acc
            ok = rates_at(fun, t + TCC[st] * h, u, P, F, ws, fs, J, False) and ok
            for i in range(n):
                K[st, i] = fs[i] + h * TD[st] * ft[i]
            # j outside i: one division TC/h per stage coefficient, not per
            # unknown; the sums are added in the same order as before
            for j in range(st):
                c_h = TC[st, j] / h
                for i in range(n):
                    K[st, i] += c_h * K[j, i]
            _lu_solve(W, piv, K, st)
        stats[S_FUN] += s - 1
        # the stage calls use want_jac=False and leave J (at the step start) alone

        for i in range(n):
            acc = y[i]
            for j in range(s):
                acc += TB[j] * K[j, i]
            ynew[i] = acc
            u[i] = K[s - 1, i]
        # Not filtered through (I - gamma h J)^-1 (Shampine; Radau5): that saved
        # 10-30 % of the steps in stick, but hid a real error in a stiff,
        # strongly vibrated case (mu driven below 0, tests/test_stress.py).
        err = err_norm(u, y, ynew, atol, rtol)
        gs_new, out, h, n_domain = outside(obsw, t, h, ynew, P, F, err, ok, n_domain, stats)
        if out:
            reject = True
            continue

        facq = max(1.0 / FAC_MAX, min(1.0 / FAC_MIN, err ** err_exp / SAFE))
        hnew = h / facq
        if err <= 1.0:
            # accepted
            stats[S_ACCEPTED] += 1
            n_accepted_here += 1
            if n_accepted_here > 1:
                facq = gustafsson(facq, h, h_acc, err, err_acc, err_exp, SAFE, 1.0 / FAC_MAX,
                                  1.0 / FAC_MIN)
                hnew = h / facq
            h_acc = h
            err_acc = max(1e-2, err)
            for m in range(TH.shape[0]):
                for i in range(n):
                    acc = 0.0
                    for j in range(s):
                        acc += TH[m, j] * K[j, i]
                    cd[m, i] = acc
            # under auto, is the explicit method's stability bound far off
            # (.stiffness)?  J and y are still the step's start
            calm = carry[K_METHOD] != AUTO_OFF and calm_vote(h, y, J, atol, rtol, fs, fm, carry)

            t, h, g_prev, cut, n_switch, traj, ntraj, log, nlog = finish_step(
                fun, obs, sw, P, F, t, h, t1, last, y, ynew, cd, g_prev, gs_new, ws,
                (thr_on, thr_off, thr_ext), carry, store, traj, ntraj, log, nlog, stats, work, J,
                n_switch, n_accepted_here, hnew, reject, hmax)
            have_jac = False
            reject = False
            if calm:
                # the explicit method takes over (.auto); at the interval's
                # end the next interval starts with it
                carry[K_METHOD] = AUTO_EXPLICIT
                stats[S_TO_EXPLICIT] += 1
                if t < t1:
                    return HAND_OVER, t, traj, ntraj, log, nlog
        else:
            stats[S_REJECTED] += 1
            reject = True
            h = hnew
    return status, t, traj, ntraj, log, nlog


integrate_table = table_integrator(integrate, _scratch)
