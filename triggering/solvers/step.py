"""The step machinery every integrator of this package shares.

Written once here, used by the Rosenbrock methods of :mod:`.rodas` and
the Radau IIA method of :mod:`.radau5` (the contract is in :mod:`.base`):

* small dense linear algebra (LU with partial pivoting, in place);
* the continuous extension of a step in the form of ``rodas.f``, on which
  event thresholds are located by Illinois root-finding (:func:`_bracket`);
* the crossing log and the trajectory (:func:`_log_row`, :func:`_traj_row`,
  sized from the state), the running extremes of ``y[0]`` and ``obs``;
* the guards of a step (budget, round-off of t, the domain), the step-size
  controller's pieces (:func:`gustafsson`, :func:`err_norm`) and the
  starting step (Hairer, Norsett & Wanner, Vol. I, Sec. II.4);
* :func:`finish_step`, what follows an accepted step: a piecewise-smooth
  right-hand side is integrated branch by branch (a switching function
  ``sw`` selects the branch by its sign, ``ws[WS_BRANCH]`` = +1 or -1,
  which ``fun`` reads; where an accepted step ends with the other sign,
  the step is cut at the root of ``sw`` on the dense output, so no step
  integrates across the kink: Hairer, Norsett & Wanner, Vol. I, Sec.
  II.6).  The branch flips there only if the other branch's field leads
  into its side (:func:`_enters`); where it leads back, the exact solution
  cannot cross there and the crossing is the step's error: the step ends
  just on this side and the branch stays.  After a cut the next step is
  no longer than the part of the step taken.  A solution that slides along
  the surface (more than 20 switches, one per 10 steps, in an interval)
  would chatter: there the function is integrated as written
  (``ws[WS_BRANCH]`` = 0) for the rest of the interval;
* :func:`table_integrator`: an interval integrator run through every
  interval of a breakpoint table, the state mapped by the model's
  ``jump`` where the parameters change.

Where the forcing varies inside an interval (its ``tscale`` > 0) the
stages need df/dt too: :func:`_dfdt`, a central difference in t with step
1e-5 tscale (truncation and round-off near 1e-10 relative).

The law comes in as the addresses of its callbacks (``fun``, ``obs``,
``sw``, ``obsw``, ``jump``: int64 values, :mod:`.calls`), so these
functions compile once for every law.  What runs at every step
(:func:`finish_step`, the Jacobian and domain checks, the arithmetic of
LU, dense output and the controller) is ``inline``: a call passes its
arrays' reference counts through atomic operations, which cost a quarter
of a rate-and-state step when finish_step was a call.  What runs only at
a crossing, a kink or a jump (:func:`_bracket`, :func:`_enters`,
:func:`jump_crossing`) is an ordinary compiled call, compiled once.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from .base import (AUTO_OFF, DOMAIN_ERROR, INTERRUPTED, K_CALM_N, K_H, K_IN_EVENT, K_MAX_OBS,
                   K_MAX_Y0, K_METHOD, K_MIN_Y0, K_N_ON, K_N_STOP, K_OBS_RATE, K_SAMPLES, K_STIFF_N,
                   K_STOP_WAIT, K_T,
                   L_KIND, L_MAX_OBS, L_MAX_Y0, L_MIN_Y0, L_OBS, L_T, L_Y0, MAX_STEPS, N_CARRY,
                   ROW_EXT_DOWN, ROW_EXT_UP, ROW_OFF, ROW_ON, ROW_SEGMENT_END, S_ACCEPTED, S_FUN, S_JAC,
                   S_REJECTED, S_ROOT, S_STOP, S_SWITCH, STEP_UNDERFLOW, SUCCESS, T_T, T_Y0, WS_BRANCH)
from .calls import jump_at, obsw_at, rates_at, scalar_at

EPS = 2.220446049250313e-16       # the float64 machine epsilon

def new_carry(h0: float = 0.0, obs_rate: int = -1) -> np.ndarray:
    """A run's carry: ``h0`` its first step (0: chosen), ``obs_rate`` its
    law's :attr:`~triggering.model.base.Law.obs_rate_index`."""
    c = np.empty(N_CARRY)
    c[K_N_STOP] = np.inf
    c[K_STOP_WAIT] = 0.0
    c[K_OBS_RATE] = float(obs_rate)
    c[K_IN_EVENT] = 0.0
    c[K_MAX_Y0] = -np.inf
    c[K_MIN_Y0] = np.inf
    c[K_MAX_OBS] = -np.inf
    c[K_H] = h0
    c[K_T] = np.nan
    c[K_N_ON] = 0.0
    c[K_METHOD] = AUTO_OFF           # auto's integrate sets its own on its first call
    c[K_STIFF_N] = 0.0
    c[K_CALM_N] = 0.0
    c[K_SAMPLES] = 0.0               # Integration sets it for samples on the dense output
    return c


@njit(cache=True, inline="always")
def _lu(A, piv):
    """In-place LU with partial pivoting of a small dense matrix.
    Returns False if singular."""
    n = A.shape[0]
    for k in range(n):
        p = k
        amax = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > amax:
                amax = abs(A[i, k])
                p = i
        piv[k] = p
        if amax == 0.0 or not math.isfinite(amax):
            return False
        if p != k:
            for j in range(n):
                tmp = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = tmp
        inv = 1.0 / A[k, k]
        for i in range(k + 1, n):
            A[i, k] *= inv
            lik = A[i, k]
            if lik != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= lik * A[k, j]
    return True


@njit(cache=True, inline="always")
def _lu_solve(LU, piv, B, r):
    """Solve LU x = B[r] in place (row r of B: no view of it is made)."""
    n = LU.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = B[r, k]
            B[r, k] = B[r, p]
            B[r, p] = tmp
    for i in range(1, n):
        s = B[r, i]
        for j in range(i):
            s -= LU[i, j] * B[r, j]
        B[r, i] = s
    for i in range(n - 1, -1, -1):
        s = B[r, i]
        for j in range(i + 1, n):
            s -= LU[i, j] * B[r, j]
        B[r, i] = s / LU[i, i]


@njit(cache=True, inline="always")
def dense_eval(theta, y0, y1, cd, out):
    """Continuous extension: y(t0 + theta h) = (1-theta) y0 + theta (y1 +
    (1-theta)(cd[0] + theta (cd[1] + theta cd[2] ...)))."""
    m = cd.shape[0]
    for i in range(y0.shape[0]):
        p = cd[m - 1, i]
        for k in range(m - 2, -1, -1):
            p = cd[k, i] + theta * p
        out[i] = (1.0 - theta) * y0[i] + theta * (y1[i] + (1.0 - theta) * p)


@njit(cache=True)
def _grow(a, n_used):
    b = np.empty((2 * a.shape[0] + 16, a.shape[1]))
    for i in range(n_used):         # a loop: a slice copy compiles numba's shape checks
        for j in range(a.shape[1]):
            b[i, j] = a[i, j]
    return b


@njit(error_model="numpy")
def _bracket(obs, P, F, thr, ga, gb, y0, y1, cd, t, h, ytmp, stats, b_end):
    """Illinois (modified regula falsi) for obs(y(theta)) = thr on
    [0, b_end], ga and gb being obs - thr at the ends, of opposite signs.
    Returns (a, c): the last point found on the side of ga and the first
    past the threshold (on the side of gb, or on it)."""
    a = 0.0
    b = b_end
    fa = ga
    fb = gb
    side = 0
    tol = 4.0 * EPS * max(abs(t), abs(t + h)) / h
    c = b_end
    for _ in range(100):
        c = (a * fb - b * fa) / (fb - fa) if fb != fa else 0.5 * (a + b)
        if not (a < c < b):
            c = 0.5 * (a + b)
        dense_eval(c, y0, y1, cd, ytmp)
        fc = scalar_at(obs, t + c * h, ytmp, P, F) - thr
        stats[S_ROOT] += 1
        if fc == 0.0 or not math.isfinite(fc):
            break
        if (fc > 0.0) == (fb > 0.0):
            b = c
            fb = fc
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            a = c
            fa = fc
            if side == 1:
                fb *= 0.5
            side = 1
        if b - a <= tol:
            c = b   # the first point past the threshold
            break
    return a, c


@njit(error_model="numpy")
def _locate(obs, P, F, thr, ga, gb, y0, y1, cd, t, h, ytmp, stats, b_end):
    """The first point past the threshold of :func:`_bracket`."""
    return _bracket(obs, P, F, thr, ga, gb, y0, y1, cd, t, h, ytmp, stats, b_end)[1]


@njit(cache=True)
def _log_row(log, nlog, kind, t, y, g, carry):
    if nlog >= log.shape[0]:
        log = _grow(log, nlog)
    log[nlog, L_KIND] = kind
    log[nlog, L_T] = t
    for i in range(y.shape[0]):
        log[nlog, L_Y0 + i] = y[i]
    log[nlog, L_OBS] = g
    log[nlog, L_MAX_Y0] = max(carry[K_MAX_Y0], y[0])
    log[nlog, L_MIN_Y0] = min(carry[K_MIN_Y0], y[0])
    log[nlog, L_MAX_OBS] = max(carry[K_MAX_OBS], g)
    carry[K_MAX_Y0] = y[0]
    carry[K_MIN_Y0] = y[0]
    carry[K_MAX_OBS] = g
    if kind == ROW_ON:
        carry[K_N_ON] += 1.0
    elif carry[K_STOP_WAIT] != 0.0 and carry[K_N_ON] >= carry[K_N_STOP]:
        # after the N-th onset: its event's end, then the stress minimum after it
        if (kind == ROW_OFF and carry[K_STOP_WAIT] == 2.0) or (kind == ROW_EXT_DOWN
                                                               and carry[K_STOP_WAIT] == 1.0):
            carry[K_STOP_WAIT] -= 1.0
    return log, nlog + 1


@njit(inline="always")
def stop_reached(carry):
    """Whether a population's fault ends here (:data:`.base.K_N_STOP`,
    :data:`.base.K_STOP_WAIT`): its N-th onset logged and the rows the stop
    waits for after it, or its next onset."""
    return carry[K_N_ON] >= carry[K_N_STOP] and (carry[K_STOP_WAIT] == 0.0
                                                 or carry[K_N_ON] > carry[K_N_STOP])


@njit(cache=True)
def _traj_row(traj, ntraj, t, y, g):
    if ntraj >= traj.shape[0]:
        traj = _grow(traj, ntraj)
    n = y.shape[0]
    traj[ntraj, T_T] = t
    for i in range(n):
        traj[ntraj, T_Y0 + i] = y[i]
    traj[ntraj, T_Y0 + n] = g
    return traj, ntraj + 1


@njit(cache=True)
def _samples(obs, P, F, t, h, t_new, th_end, y0, y1, cd, traj, ntraj, ytmp):
    """The trajectory rows whose preset times (``traj[:, T_T]``, from row
    ``ntraj`` on) the accepted step from t to t_new (= t + th_end h, the
    step's end after any cut) covers: the state from its continuous
    extension (y0, y1, cd of :func:`dense_eval`; at the step's end exactly
    y1, at a cut the state it ends with) and obs there.  Returns the rows
    filled so far.  A call, not inline: it runs at most once a step."""
    n = y0.shape[0]
    while ntraj < traj.shape[0] and traj[ntraj, T_T] <= t_new:
        ts = traj[ntraj, T_T]
        theta = min(max((ts - t) / h, 0.0), th_end)
        dense_eval(theta, y0, y1, cd, ytmp)
        for i in range(n):
            traj[ntraj, T_Y0 + i] = ytmp[i]
        traj[ntraj, T_Y0 + n] = scalar_at(obs, ts, ytmp, P, F)
        ntraj += 1
    return ntraj


@njit(inline="always")
def samples_due(carry, traj, ntraj, t_new):
    """Whether a step ending at t_new covers a trajectory sample (under
    ``carry[K_SAMPLES]``): where an explicit method must build its
    continuous extension."""
    return carry[K_SAMPLES] != 0.0 and ntraj < traj.shape[0] and traj[ntraj, T_T] <= t_new


@njit(inline="always")
def _dfdt(fun, t, y, P, F, ws, tscale, fp, fm, J, ft, stats):
    """df/dt by a central difference (J is only read, never written, with
    want_jac=False)."""
    # not below the resolution of t itself, or the difference is of round-off
    dt = max(1e-5 * tscale, 64.0 * EPS * abs(t), 1e-300)
    # one call site in a loop: each site would inline the whole right-hand side
    for k in range(2):
        rates_at(fun, t + dt if k == 0 else t - dt, y, P, F, ws, fp if k == 0 else fm, J, False)
    stats[S_FUN] += 2
    for i in range(y.shape[0]):
        ft[i] = (fp[i] - fm[i]) / (2.0 * dt)


@njit(cache=True)
def _initial_step(t0, t1, y0, f0, rtol, atol):
    """Starting step from the scaled norms of y0 and f0 (Hairer, Norsett &
    Wanner, Vol. I, Sec. II.4), capped at 1e-3 of the segment."""
    n = y0.shape[0]
    d0 = 0.0
    d1 = 0.0
    for i in range(n):
        sk = atol[i] + rtol * abs(y0[i])
        d0 += (y0[i] / sk) ** 2
        d1 += (f0[i] / sk) ** 2
    d0 = math.sqrt(d0 / n)
    d1 = math.sqrt(d1 / n)
    if d0 < 1e-5 or d1 < 1e-5:
        h = 1e-6 * (t1 - t0)
    else:
        h = 0.01 * d0 / d1
    return min(h, 1e-3 * (t1 - t0))


def _borrowed(context, builder, ty, value):
    view = context.make_array(ty)(context, builder, value=value)
    view.meminfo = cgutils.get_null_value(view.meminfo.type)
    view.parent = cgutils.get_null_value(view.parent.type)
    return view._getvalue()


@intrinsic
def _borrow(typingctx, a):
    """A view of the array ``a`` that holds no reference to its memory
    (NULL meminfo): handing it to an inlined function then costs no atomic
    reference counting.  Only for arrays that outlive the view.  Of a
    tuple of arrays, the tuple of their views."""
    if isinstance(a, types.Array):
        def codegen(context, builder, sig, args):
            return _borrowed(context, builder, sig.args[0], args[0])

        return a(a), codegen
    if isinstance(a, types.BaseTuple) and all(isinstance(t, types.Array) for t in a.types):
        def codegen_tuple(context, builder, sig, args):
            views = [_borrowed(context, builder, t, builder.extract_value(args[0], i))
                     for i, t in enumerate(sig.args[0].types)]
            return context.make_tuple(builder, sig.return_type, views)

        return a(a), codegen_tuple
    return None


@njit(inline="always")
def step_guard(stats, max_steps, t, t1, h, n_domain):
    """Before a step: the step budget and the round-off limit on h, and h
    cut to end on t1 if it nearly does.  Returns (status, h, last); the
    integration goes on where status is SUCCESS."""
    if stats[S_STOP] != 0:
        return INTERRUPTED, h, False
    if stats[S_ACCEPTED] + stats[S_REJECTED] >= max_steps:
        return MAX_STEPS, h, False
    hmin = 16.0 * EPS * max(abs(t), 1e-300)
    if h < hmin:
        return (STEP_UNDERFLOW if n_domain == 0 else DOMAIN_ERROR), h, False
    if t + 1.0001 * h >= t1:
        return SUCCESS, t1 - t, True
    return SUCCESS, h, False


@njit(inline="always")
def jacobian_at(fun, t, y, P, F, ws, f0, J, stats):
    """f and its Jacobian at (t, y); False outside the domain."""
    ok = rates_at(fun, t, y, P, F, ws, f0, J, True)
    stats[S_FUN] += 1
    stats[S_JAC] += 1
    return ok


@njit(inline="always")
def interval_branch(obs, sw, t, y, P, F, ws):
    """At the start of an interval: the branch ws[WS_BRANCH] (the sign of
    ``sw``, 0 where it is NaN).  Returns obs there."""
    s_now = scalar_at(sw, t, y, P, F)
    if math.isnan(s_now):
        ws[WS_BRANCH] = 0.0
    else:
        ws[WS_BRANCH] = 1.0 if s_now >= 0.0 else -1.0
    return scalar_at(obs, t, y, P, F)


@njit(inline="always")
def interval_start(fun, obs, sw, t, y, P, F, ws, f0, J, stats):
    """:func:`interval_branch`, then f and its Jacobian.  Returns (ok,
    obs), ok False outside the domain."""
    g = interval_branch(obs, sw, t, y, P, F, ws)
    return jacobian_at(fun, t, y, P, F, ws, f0, J, stats), g


@njit(inline="always")
def err_norm(e, y, ynew, atol, rtol):
    """RMS of e scaled by atol + rtol max(|y|, |ynew|)."""
    n = y.shape[0]
    err = 0.0
    for i in range(n):
        sk = atol[i] + rtol * max(abs(y[i]), abs(ynew[i]))
        err += (e[i] / sk) ** 2
    return math.sqrt(err / n)


@njit(inline="always")
def outside(obsw, t, h, ynew, P, F, err, ok, n_domain, stats):
    """obs at the step's end, which doubles as the domain check of the new
    point (NaN outside), and whether the step left the domain (``ok``
    False: in some stage).  Returns (gs_new, out, h, n_domain), gs_new =
    (obs, sw) there from one call of ``obsw``: a step that left the domain
    is rejected, to be retried with h / 4."""
    gs_new = obsw_at(obsw, t + h, ynew, P, F)
    if ok and math.isfinite(err) and math.isfinite(gs_new[0]):
        return gs_new, False, h, 0
    stats[S_REJECTED] += 1
    return gs_new, True, 0.25 * h, n_domain + 1


@njit(inline="always")
def gustafsson(quot, h, h_acc, err, err_acc, expo, safe, q_lo, q_hi):
    """Gustafsson's predictive step-size correction (Hairer & Wanner,
    Vol. II, Sec. IV.8): quot = h / h_new, the larger of the two."""
    facgus = (h_acc / h) * (err * err / err_acc) ** expo / safe
    return max(quot, max(q_lo, min(q_hi, facgus)))


@njit(error_model="numpy")
def _enters(fun, sw, tc, yc, P, F, ws, side, f, z, J, stats):
    """Whether the field of branch ``side`` (+1: sw >= 0, -1: sw < 0) at
    the point ``yc`` on the surface sw = 0 (time ``tc``) leads into that
    side: the sign of d sw/dt along the field, from sw at yc -+ dt f with
    dt f a relative displacement of 1e-6 (the central difference cancels
    the small value of sw at yc itself and the curvature of sw).  A
    solution crosses the surface only where its field does; where this
    field leads back, a step's crossing is that step's error.  Tangent
    (the difference within 1e-12), outside the domain or undecided: True.
    ``f`` and ``z``: scratch vectors; ``ws[WS_BRANCH]`` is left as it was."""
    branch = ws[WS_BRANCH]
    ws[WS_BRANCH] = side
    ok = rates_at(fun, tc, yc, P, F, ws, f, J, False)
    ws[WS_BRANCH] = branch
    stats[S_FUN] += 1
    if not ok:
        return True
    n = yc.shape[0]
    ymax = 0.0
    fmax = 0.0
    for i in range(n):
        ymax = max(ymax, abs(yc[i]))
        fmax = max(fmax, abs(f[i]))
    if not (fmax > 0.0 and math.isfinite(fmax)):
        return True
    dt = 1e-6 * ymax / fmax
    for i in range(n):
        z[i] = yc[i] + dt * f[i]
    s_up = scalar_at(sw, tc, z, P, F)
    for i in range(n):
        z[i] = yc[i] - dt * f[i]
    d = s_up - scalar_at(sw, tc, z, P, F)
    if not (abs(d) > 1e-12):
        return True
    return (d > 0.0) == (side > 0.0)


@njit(inline="always")
def finish_step(fun, obs, sw, P, F, t, h, t1, last, y, ynew, cd, g_prev, gs_new, ws, thr, carry,
                store, traj, ntraj, log, nlog, stats, work, J, n_switch, n_accepted_here, hnew, reject,
                hmax):
    """What follows an accepted step from t to t + h with the dense output
    (y, ynew, cd) of :func:`dense_eval`, common to the integrators: cut the
    step at a root of ``sw`` and flip the branch if the field of the other
    branch leads there (:func:`_enters`; else stay on this one), log the
    threshold crossings inside it, move ``y`` (in place) to the step's end,
    update the running extremes and the trajectory; the next step:
    ``hnew`` (the controller's; after a cut at the surface no longer than
    the part of the step taken; at most h after a rejection, at most
    ``hmax``), carried to the next interval unless this step ended one.
    ``g_prev``: obs at the start; ``gs_new``: (obs, sw) at the end (of
    :func:`outside`); ``thr``: the thresholds (on, off, ext) (the tuples
    keep this call within the 30 arguments that Python passes without a
    tuple, as numba's inliner needs); ``work``: (3, n) scratch; ``J``: the
    Jacobian array ``fun`` takes (not written: want_jac=False).  Returns
    (t, h_next, g_new, cut, n_switch, traj, ntraj, log, nlog), ``cut``
    True where the step was cut at the surface (branch flipped or not)."""
    n = y.shape[0]
    g_new, s_new = gs_new
    thr_on, thr_off, thr_ext = thr
    ytmp = work[0]
    ystar = work[1]
    yend = work[2]
    # a switching point inside the step: the step ends there
    th_end = 1.0
    cut = False
    switched = False
    if ws[WS_BRANCH] != 0.0:
        if (not math.isnan(s_new)) and ((s_new >= 0.0) != (ws[WS_BRANCH] > 0.0)):
            s_old = scalar_at(sw, t, y, P, F)
            th_stay = 0.0
            if math.isnan(s_old) or (s_old >= 0.0) == (s_new >= 0.0):
                th_end = 0.0    # on the surface already at the start
            else:
                th_stay, th_end = _bracket(sw, P, F, 0.0, s_old, s_new, y, ynew, cd, t, h,
                                           ytmp, stats, 1.0)
            cut = True
            if th_end < 1.0:
                dense_eval(th_end, y, ynew, cd, yend)
            else:
                for i in range(n):
                    yend[i] = ynew[i]
            # where the other branch's field leads straight back, the
            # crossing is this step's error, not the solution's: the step
            # ends on this side of the surface and the branch stays
            switched = _enters(fun, sw, t + th_end * h, yend, P, F, ws, -ws[WS_BRANCH], ystar, ytmp, J,
                               stats)
            if switched:
                stats[S_SWITCH] += 1
            else:
                th_end = th_stay
                dense_eval(th_end, y, ynew, cd, yend)
            if th_end < 1.0:
                g_new = scalar_at(obs, t + th_end * h, yend, P, F)
                last = False

    # threshold crossings inside the step, in time order
    th_on = 2.0
    th_off = 2.0
    th_up = 2.0
    th_dn = 2.0
    in_event = carry[K_IN_EVENT] != 0.0
    if (not in_event) and g_prev < thr_on <= g_new:
        th_on = _locate(obs, P, F, thr_on, g_prev - thr_on, g_new - thr_on,
                        y, ynew, cd, t, h, ytmp, stats, th_end)
    if in_event and g_prev > thr_off >= g_new:
        th_off = _locate(obs, P, F, thr_off, g_prev - thr_off, g_new - thr_off,
                         y, ynew, cd, t, h, ytmp, stats, th_end)
    if thr_ext > 0.0:
        if g_prev < thr_ext <= g_new:
            th_up = _locate(obs, P, F, thr_ext, g_prev - thr_ext, g_new - thr_ext,
                            y, ynew, cd, t, h, ytmp, stats, th_end)
        elif g_prev > thr_ext >= g_new:
            th_dn = _locate(obs, P, F, thr_ext, g_prev - thr_ext, g_new - thr_ext,
                            y, ynew, cd, t, h, ytmp, stats, th_end)
    while True:
        th = min(th_on, th_off, th_up, th_dn)
        if th > th_end:
            break
        if th == th_on:
            kind = ROW_ON
            th_on = 2.0
            carry[K_IN_EVENT] = 1.0
        elif th == th_off:
            kind = ROW_OFF
            th_off = 2.0
            carry[K_IN_EVENT] = 0.0
        elif th == th_up:
            kind = ROW_EXT_UP
            th_up = 2.0
        else:
            kind = ROW_EXT_DOWN
            th_dn = 2.0
        dense_eval(th, y, ynew, cd, ystar)
        ts = min(t + th * h, t1)     # t + h rounds to t1 at an interval's end
        g_star = scalar_at(obs, ts, ystar, P, F)
        log, nlog = _log_row(log, nlog, kind, ts, ystar, g_star, carry)
        if store:
            traj, ntraj = _traj_row(traj, ntraj, ts, ystar, g_star)

    if stop_reached(carry):
        stats[S_STOP] = 1    # a population's fault ends with this step
    t_old = t
    t = t1 if last else t + th_end * h
    if samples_due(carry, traj, ntraj, t):
        ntraj = _samples(obs, P, F, t_old, h, t, th_end, y, ynew, cd, traj, ntraj, ytmp)
    for i in range(n):
        y[i] = yend[i] if th_end < 1.0 else ynew[i]
    if switched:
        ws[WS_BRANCH] = -ws[WS_BRANCH]
        n_switch += 1
        # a solution sliding along the surface (both fields leading into
        # it) would switch at every step: there, integrate the function
        # as written instead
        if n_switch > 20 and 10 * n_switch > n_accepted_here:
            ws[WS_BRANCH] = 0.0
    if cut:
        # the right-hand side has a kink here, where the error
        # estimate of this step says nothing about the next one:
        # restart from a step no longer than the part just taken
        hnew = min(hnew, max(th_end, 0.01) * h)
    carry[K_MAX_Y0] = max(carry[K_MAX_Y0], y[0])
    carry[K_MIN_Y0] = min(carry[K_MIN_Y0], y[0])
    carry[K_MAX_OBS] = max(carry[K_MAX_OBS], g_new)
    if store:
        traj, ntraj = _traj_row(traj, ntraj, t, y, g_new)
    if reject:
        hnew = min(hnew, h)
    if not last:
        carry[K_H] = min(hnew, hmax)
    carry[K_T] = t                   # for a thread watching the kernel
    return t, min(hnew, hmax), g_new, cut, n_switch, traj, ntraj, log, nlog

@njit(error_model="numpy")
def jump_crossing(obs, t, y, P, F, thr_on, thr_off, carry, store, traj, ntraj, log, nlog):
    """After a state jump at a breakpoint (a stress step): the observable
    may have jumped across an event threshold, where no step sees it cross
    (a step looks for g_prev < on <= g_new).  Opens (or closes) the event
    at the jump's time, and stores the state after the jump in the
    trajectory (the row before it ended the previous interval)."""
    g = scalar_at(obs, t, y, P, F)
    if carry[K_IN_EVENT] == 0.0 and g >= thr_on:
        carry[K_IN_EVENT] = 1.0
        log, nlog = _log_row(log, nlog, ROW_ON, t, y, g, carry)
    elif carry[K_IN_EVENT] != 0.0 and g <= thr_off:
        carry[K_IN_EVENT] = 0.0
        log, nlog = _log_row(log, nlog, ROW_OFF, t, y, g, carry)
    if store:
        traj, ntraj = _traj_row(traj, ntraj, t, y, g)
    return log, nlog, traj, ntraj


def table_integrator(integrate, new_scratch):
    """``integrate_table`` for an interval integrator with the signature
    of :func:`integrate` (this module's, or :func:`.radau5.integrate`);
    ``new_scratch(n, tab)`` allocates its work arrays (its last argument),
    once per kernel call."""

    @njit(inline="always")
    def integrate_table(fun, obs, jump, sw, obsw, tab, t_edges, Fs, Ps, thr, tscale, y, ws, rtol,
                        atol, hmax, max_steps, carry, store, traj, ntraj, log, nlog, stats):
        """Integrate through every interval of a breakpoint table: row i runs
        from t_edges[i] to t_edges[i+1] with forcing Fs[i], parameters Ps[i]
        and thresholds thr[i] = (on, off, ext).  Each interval's end writes a
        ROW_SEGMENT_END log row.  Returns (status, t, traj, ntraj, log, nlog)."""
        status = SUCCESS
        t = t_edges[0]
        scratch = new_scratch(y.shape[0], tab)
        for i in range(Fs.shape[0]):
            if i > 0 and jump_at(jump, y, Ps[i - 1], Ps[i]):
                carry[K_MAX_Y0] = y[0]
                carry[K_MIN_Y0] = y[0]
                log, nlog, traj, ntraj = jump_crossing(obs, t, y, Ps[i], Fs[i], thr[i, 0], thr[i, 1],
                                                       carry, store, traj, ntraj, log, nlog)
            status, t, traj, ntraj, log, nlog = integrate(
                fun, obs, sw, obsw, tab, t_edges[i], t_edges[i + 1], y, Ps[i], Fs[i], tscale[i], ws,
                rtol, atol, hmax, max_steps, thr[i, 0], thr[i, 1], thr[i, 2], carry, store, traj,
                ntraj, log, nlog, stats, scratch)
            log, nlog = _log_row(log, nlog, ROW_SEGMENT_END, t, y, scalar_at(obs, t, y, Ps[i], Fs[i]),
                                 carry)
            if status != SUCCESS:
                break
        return status, t, traj, ntraj, log, nlog

    return integrate_table



@njit(cache=True)
def no_switch(t, y, P, F):
    """The switching function of a smooth problem."""
    return math.nan
