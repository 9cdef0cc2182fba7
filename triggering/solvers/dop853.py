"""Compiled explicit Runge-Kutta method of order 8: Dormand & Prince's DOP853.

The method of Hairer, Norsett & Wanner, *Solving Ordinary Differential
Equations I*, 2nd ed., Springer 1993, Sec. II.10 (code ``dop853.f``):
12 stages, the first-same-as-last evaluation at the step's end, the
combined 5th- and 3rd-order error estimate of ``dop853.f``, and the
7th-order continuous extension from three more stages.  The coefficients
are scipy's (``scipy.integrate._ivp.dop853_coefficients``, from the same
code), read at import.

For smooth, barely stiff problems at tight tolerances -- a velocity step of
a rate-and-state slider well above its critical stiffness -- it takes a
fraction of the steps of the 5th-order implicit methods, at no Jacobian and
no LU.  It is explicit, so it is no method for stiff scenes (a slip event,
the STZ model in stick): there its step is bounded by stability, not by
accuracy; use ``rodas`` or ``radau5``.

The continuous extension is evaluated only on steps that may hold a
threshold crossing or a branch switch (the obs or sw values at the ends
straddle one) or a trajectory sample (``trajectory: {every: dt}``, read
on it: :func:`.step._samples`) -- the only steps on which
:func:`.step.finish_step` reads it --, and is converted once per such step to the form of
:func:`.step.dense_eval`: y(theta) = (1-theta) y0 + theta y1 +
theta (1-theta) P(theta), P of degree 5.  Everything around the step is
that of :mod:`.step`, with the contract of :mod:`.base`.
"""
from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit

from .base import (AUTO_OFF, AUTO_STIFF, DOMAIN_ERROR, HAND_OVER, K_H, K_IN_EVENT, K_METHOD, K_OBS_RATE,
                   S_ACCEPTED, S_FUN, S_REJECTED, S_TO_STIFF, SUCCESS)
from .calls import rates_at, scalar_at
from .stiffness import stiff_vote
from .step import _borrow, _initial_step, finish_step, interval_branch, outside, samples_due, \
    step_guard, table_integrator

# Step-size controller of dop853.f: 1/3 <= h_new/h <= 6, safety 0.9, exponent 1/8.
FAC_MIN, FAC_MAX, SAFE = 1.0 / 3.0, 6.0, 0.9


def _coefficients():
    """scipy's DOP853 tableau, and the map from its dense-output rows
    F1..F6 to the monomial coefficients of P (y(x) = y0 + x (F0 + (1-x)
    (F1 + x (F2 + (1-x) (F3 + x (F4 + (1-x) (F5 + x F6)))))), F0 = y1 - y0)."""
    from numpy.polynomial import polynomial as Pn
    from scipy.integrate._ivp import dop853_coefficients as d

    # P(x) = F1 + x (F2 + (1-x) (F3 + x (F4 + (1-x) (F5 + x F6)))), from the
    # inside out; column j: the monomial coefficients F_{j+1} contributes
    x, one_minus_x = (0.0, 1.0), (1.0, -1.0)
    M = np.zeros((6, 6))
    for j in range(6):
        e = np.eye(6)[j]
        p = np.array([e[4]]) + Pn.polymul(x, [e[5]])                 # F5 + x F6
        for k, factor in ((3, one_minus_x), (2, x), (1, one_minus_x), (0, x)):
            p = Pn.polyadd([e[k]], Pn.polymul(factor, p))
        M[:len(p), j] = p
    n = d.N_STAGES
    return (np.ascontiguousarray(d.A), np.ascontiguousarray(d.C), np.ascontiguousarray(d.B),
            np.ascontiguousarray(d.E3), np.ascontiguousarray(d.E5), np.ascontiguousarray(d.D), M, n)


class Dop853Tableau:
    """The coefficients as the compiled integrator takes them, read from
    scipy on first use (importing scipy.integrate costs 0.4 s: a run of
    another method never pays it)."""
    name = "DOP853"
    reference = "Hairer, Norsett & Wanner, Solving ODEs I (1993), Sec. II.10; dop853.f"
    order = 8

    @functools.cached_property
    def _tab(self):
        return _coefficients()

    def as_tuple(self):
        return self._tab


DOP853 = Dop853Tableau()


@njit(inline="always")
def _scratch(n, tab):
    """Work arrays, once per kernel call: V (five vectors), work (the three
    of :func:`.step.finish_step`), J (the Jacobian slot of the contract,
    filled only at interval starts), K (the 16 stages), cd (the six rows of
    P), Fd (the dense-output rows F1..F6)."""
    return (np.empty((5, n)), np.empty((3, n)), np.empty((n, n)), np.empty((16, n)),
            np.empty((6, n)), np.empty((6, n)))


@njit(inline="always")
def _stage_argument(TA, K, st, h, y, u):
    """u = y + h sum_j a_{st,j} K[j]: the argument of stage ``st``."""
    for i in range(y.shape[0]):
        acc = 0.0
        for j in range(st):
            acc += TA[st, j] * K[j, i]
        u[i] = y[i] + h * acc


@njit(inline="always")
def _stage(fun, TA, TC, K, st, t, h, y, u, fk, P, F, ws, J):
    """Stage ``st``: K[st] = f(t + c h, y + h sum_j a_j K[j]); False outside
    the domain.  ``fk`` is a borrowed vector: a row view of K per call would
    cost reference counting."""
    _stage_argument(TA, K, st, h, y, u)
    ok = rates_at(fun, t + TC[st] * h, u, P, F, ws, fk, J, False)
    for i in range(y.shape[0]):
        K[st, i] = fk[i]
    return ok


@njit(inline="always")
def _straddles(a, b, thr):
    return (a - thr) * (b - thr) <= 0.0


@njit(inline="always")
def _stage_obs(obs, TA, TC, K, st, t, h, y, u, P, F):
    """obs at stage ``st``'s argument (rebuilt in ``u`` from K)."""
    _stage_argument(TA, K, st, h, y, u)
    return scalar_at(obs, t + TC[st] * h, u, P, F)


@njit(inline="always")
def _excursion(obs, TA, TC, K, s, t, h, y, u, P, F, g0, g1, thr_on, thr_off, carry):
    """The stage inside a step at which the observable is past an event
    threshold that neither end of the step is past (a slip event that
    starts and ends, or an end and a new start, inside one long explicit
    step: the ends alone would not show it), or 0.  The stages' rates of
    the unknown ``carry[K_OBS_RATE]`` (the law's ``obs_rate_index``: the
    observable within a factor 2) say where to look; obs there decides, so
    the step is cut only where the observable is past the threshold."""
    k = int(carry[K_OBS_RATE])
    if k < 0:
        return 0
    if carry[K_IN_EVENT] == 0.0:
        if not (g0 < thr_on and g1 < thr_on):
            return 0
        jx, fx = 0, 0.5 * thr_on
        for j in range(1, s):
            if K[j, k] > fx:
                jx, fx = j, K[j, k]
        if jx > 0 and _stage_obs(obs, TA, TC, K, jx, t, h, y, u, P, F) >= thr_on:
            return jx
    else:
        if not (g0 > thr_off and g1 > thr_off):
            return 0
        jx, fx = 0, 2.0 * thr_off
        for j in range(1, s):
            if K[j, k] < fx:
                jx, fx = j, K[j, k]
        if jx > 0 and _stage_obs(obs, TA, TC, K, jx, t, h, y, u, P, F) <= thr_off:
            return jx
    return 0


@njit(error_model="numpy")
def integrate(fun, obs, sw, obsw, tab, t0, t1, y, P, F, tscale, ws, rtol, atol, hmax, max_steps,
              thr_on, thr_off, thr_ext, carry, store, traj, ntraj, log, nlog, stats, scratch):
    """Advance ``y`` (in place) from t0 to t1 with constant forcing ``F``:
    the contract and return values of :func:`.rodas.integrate`; ``tab`` is
    :meth:`Dop853Tableau.as_tuple`, ``scratch`` :func:`_scratch`.  No
    df/dt is needed (the stages are evaluated at their own times)."""
    TA, TC, TB, TE3, TE5, TD, TM, s = tab
    n = y.shape[0]
    V, work, J, K, cd, Fd = _borrow(scratch)
    f0, u, ynew, f1, fk = _borrow((V[0], V[1], V[2], V[3], V[4]))
    y, P, F, ws = _borrow((y, P, F, ws))

    t = t0
    # f only: an explicit method has no use for the Jacobian (an interval
    # starts at every breakpoint: a trajectory sample, a kink, a jump)
    g_prev = interval_branch(obs, sw, t, y, P, F, ws)
    ok = rates_at(fun, t, y, P, F, ws, f0, J, False)
    stats[S_FUN] += 1
    if not ok:
        return DOMAIN_ERROR, t, traj, ntraj, log, nlog
    s_prev = scalar_at(sw, t, y, P, F)
    h = carry[K_H]
    if not h > 0.0:
        h = _initial_step(t0, t1, y, f0, rtol, atol)
    h = min(h, hmax)
    reject = False
    n_accepted_here = 0
    status = SUCCESS
    n_domain = 0
    n_switch = 0
    expo = 1.0 / 8.0

    while t < t1:
        status, h, last = step_guard(stats, max_steps, t, t1, h, n_domain)
        if status != SUCCESS:
            break
        # the 12 stages; K[0] = f(t, y)
        for i in range(n):
            K[0, i] = f0[i]
        ok = True
        for st in range(1, s):
            ok = _stage(fun, TA, TC, K, st, t, h, y, u, fk, P, F, ws, J) and ok
        for i in range(n):
            acc = 0.0
            for j in range(s):
                acc += TB[j] * K[j, i]
            ynew[i] = y[i] + h * acc
        # the last evaluation: f at the step's end (the next step's first stage)
        ok = rates_at(fun, t + h, ynew, P, F, ws, f1, J, False) and ok
        stats[S_FUN] += s
        for i in range(n):
            K[s, i] = f1[i]
        # dop853.f's error estimate: the 5th-order one, damped by the 3rd
        e5 = 0.0
        e3 = 0.0
        for i in range(n):
            sk = atol[i] + rtol * max(abs(y[i]), abs(ynew[i]))
            a5 = 0.0
            a3 = 0.0
            for j in range(s + 1):
                a5 += TE5[j] * K[j, i]
                a3 += TE3[j] * K[j, i]
            e5 += (a5 / sk) ** 2
            e3 += (a3 / sk) ** 2
        den = e5 + 0.01 * e3
        # a non-finite stage (f overflowing where the step overshot) makes den
        # NaN: a rejection, not err = 0 (which accepted such steps)
        err = abs(h) * e5 / math.sqrt(den * n) if den > 0.0 else (0.0 if den == 0.0 else math.inf)
        gs_new, out, h, n_domain = outside(obsw, t, h, ynew, P, F, err, ok, n_domain, stats)
        if out:
            reject = True
            continue

        fac = min(FAC_MAX, max(FAC_MIN, SAFE * err ** -expo)) if err > 0.0 else FAC_MAX
        # a slip event inside the step that its ends do not show: the step
        # ends at that stage instead (then its end is past the threshold)
        jx = 0 if err > 1.0 else _excursion(obs, TA, TC, K, s, t, h, y, fk, P, F, g_prev, gs_new[0],
                                            thr_on, thr_off, carry)
        if jx > 0:
            stats[S_REJECTED] += 1
            reject = True
            # at most half (a stage at c = 1 disagrees with the step's end:
            # a shorter step, whose stages are closer to the solution, decides)
            h *= min(TC[jx], 0.5)
        elif err <= 1.0:
            stats[S_ACCEPTED] += 1
            n_accepted_here += 1
            hnew = h * (min(fac, 1.0) if reject else fac)
            g_new, s_new = gs_new
            # under auto, Hairer's stiffness test (.stiffness), on the 12th
            # stage (argument u, f in K[s - 1]) and the step's end, before
            # the dense-output stages overwrite u
            to_stiff = carry[K_METHOD] != AUTO_OFF and stiff_vote(h, y, ynew, u, f1, K[s - 1], atol,
                                                                  rtol, carry)
            # the continuous extension, where finish_step may read it (a
            # crossing, a kink, a trajectory sample inside the step)
            if (_straddles(g_prev, g_new, thr_on) or _straddles(g_prev, g_new, thr_off)
                    or (thr_ext > 0.0 and _straddles(g_prev, g_new, thr_ext))
                    or (s_prev == s_prev and s_new == s_new and (s_prev >= 0.0) != (s_new >= 0.0))
                    or samples_due(carry, traj, ntraj, t1 if last else t + h)):
                for st in range(s + 1, 16):
                    ok = _stage(fun, TA, TC, K, st, t, h, y, u, fk, P, F, ws, J) and ok
                stats[S_FUN] += 16 - s - 1
                for i in range(n):
                    dy = ynew[i] - y[i]
                    Fd[0, i] = h * f0[i] - dy
                    Fd[1, i] = 2.0 * dy - h * (f1[i] + f0[i])
                    for r in range(4):
                        acc = 0.0
                        for j in range(16):
                            acc += TD[r, j] * K[j, i]
                        Fd[2 + r, i] = h * acc
                    for k in range(6):
                        acc = 0.0
                        for j in range(6):
                            acc += TM[k, j] * Fd[j, i]
                        cd[k, i] = acc
            t, h, g_prev, cut, n_switch, traj, ntraj, log, nlog = finish_step(
                fun, obs, sw, P, F, t, h, t1, last, y, ynew, cd, g_prev, gs_new, ws,
                (thr_on, thr_off, thr_ext), carry, store, traj, ntraj, log, nlog, stats, work, J,
                n_switch, n_accepted_here, hnew, reject, hmax)
            reject = False
            if cut:
                # the step ended inside: f at the new point
                ok = rates_at(fun, t, y, P, F, ws, f0, J, False)
                stats[S_FUN] += 1
                if not ok:
                    return DOMAIN_ERROR, t, traj, ntraj, log, nlog
            else:
                for i in range(n):
                    f0[i] = f1[i]
            s_prev = scalar_at(sw, t, y, P, F)
            if to_stiff:
                # the step ends where a stiff method takes over (.auto); at
                # the interval's end the next interval starts with it
                carry[K_METHOD] = AUTO_STIFF
                stats[S_TO_STIFF] += 1
                if t < t1:
                    return HAND_OVER, t, traj, ntraj, log, nlog
        else:
            stats[S_REJECTED] += 1
            reject = True
            h *= min(1.0, fac)
    return status, t, traj, ntraj, log, nlog


integrate_table = table_integrator(integrate, _scratch)
