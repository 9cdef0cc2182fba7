"""The independent check: scipy's ``solve_ivp(method="Radau")``.

Radau IIA of order 5 (Hairer & Wanner 1996, Sec. IV.8, as implemented in
``scipy.integrate.Radau``) on the same compiled right-hand side and
analytic Jacobian as the Rodas4 backend, with scipy's own event location.
Its crossings are gated with the same hysteresis and written in the same
log format, so both backends feed identical analysis.  ``solve_ivp`` has no
step budget: ``max_steps`` is not enforced here.
"""
from __future__ import annotations

import numpy as np

from .base import (DOMAIN_ERROR, L_KIND, L_MAX_OBS, L_MAX_Y0, L_MIN_Y0, L_OBS, L_T, L_Y0,
                   ROW_EXT_DOWN, ROW_EXT_UP, ROW_OFF, ROW_ON, ROW_SEGMENT_END, ROW_START,
                   STEP_UNDERFLOW, SUCCESS, SolverOutput, log_width)


class _Rows:
    """Builds log rows and tracks the extremes of y[0] and obs between them."""

    def __init__(self):
        self.rows: list[np.ndarray] = []
        self.max_y0, self.min_y0, self.max_obs = -np.inf, np.inf, -np.inf

    def see(self, y0: float, g: float) -> None:
        self.max_y0 = max(self.max_y0, y0)
        self.min_y0 = min(self.min_y0, y0)
        self.max_obs = max(self.max_obs, g)

    def add(self, kind: int, t: float, y: np.ndarray, g: float) -> None:
        r = np.empty(log_width(y.shape[0]))
        r[L_KIND], r[L_T] = kind, t
        r[L_Y0:] = y
        r[L_OBS] = g
        r[L_MAX_Y0] = max(self.max_y0, y[0])
        r[L_MIN_Y0] = min(self.min_y0, y[0])
        r[L_MAX_OBS] = max(self.max_obs, g)
        self.rows.append(r)
        self.max_y0 = self.min_y0 = y[0]
        self.max_obs = g


def solve(law, y0, table, *, rtol, atol, max_steps, max_step=None, first_step=None, store=True,
          workspace=None):
    """Integrate ``law`` (:class:`triggering.model.base.Law`) from ``y0``
    through ``table``; the arguments of :class:`.integration.Integration`
    (``atol`` a scalar or one per unknown).  The law's switching function
    is not used: scipy integrates the right-hand side as written
    (``ws[WS_BRANCH]`` = 0)."""
    from scipy.integrate import solve_ivp

    fun, obs, jump = law.rates, law.obs, law.jump
    y = np.array(y0, dtype=float)
    n = y.shape[0]
    atol = np.broadcast_to(np.asarray(atol, dtype=float), (n,)).copy()
    # the right-hand side's scratch, carried between calls
    ws = law.new_workspace() if workspace is None else workspace
    f = np.empty(n)
    J = np.empty((n, n))
    rows = _Rows()
    traj: list[np.ndarray] = []
    counts = {"steps_accepted": 0, "steps_rejected": None, "rhs_evaluations": 0,
              "jacobian_evaluations": 0, "lu_decompositions": 0}
    t0 = float(table.t_edges[0])
    g = obs(t0, y, table.P[0], table.F[0])
    rows.add(ROW_START, t0, y, g)
    if store:
        traj.append(np.r_[t0, y, g])
    in_event = False
    status, t_reached = SUCCESS, t0
    for i in range(len(table)):
        F, P = table.F[i], table.P[i]
        thr_on, thr_off, thr_ext = table.thresholds[i]
        if i > 0 and jump(y, table.P[i - 1], P):
            # as :func:`.step.jump_crossing`: a threshold the jump crossed
            rows.max_y0 = rows.min_y0 = y[0]
            g = obs(t_reached, y, P, F)
            if not in_event and g >= thr_on:
                rows.add(ROW_ON, t_reached, y, g)
                in_event = True
            elif in_event and g <= thr_off:
                rows.add(ROW_OFF, t_reached, y, g)
                in_event = False
            if store:
                traj.append(np.r_[t_reached, y, g])

        def rhs(t, yy, F=F, P=P):
            fun(t, yy, P, F, ws, f, J, False)
            return f.copy()

        def jac(t, yy, F=F, P=P):
            fun(t, yy, P, F, ws, f, J, True)
            return J.copy()

        def crossing(thr, F=F, P=P):
            return lambda t, yy: obs(t, yy, P, F) - thr

        ev_on, ev_off, ev_ext = crossing(thr_on), crossing(thr_off), crossing(thr_ext)
        ev_on.direction, ev_off.direction = 1.0, -1.0
        events = [ev_on, ev_off] + ([ev_ext] if thr_ext > 0 else [])
        kw = {} if first_step is None else {"first_step": first_step}
        t_a, t_b = float(table.t_edges[i]), float(table.t_edges[i + 1])
        sol = solve_ivp(rhs, (t_a, t_b), y, method="Radau", jac=jac, rtol=rtol, atol=atol,
                        max_step=np.inf if max_step is None else max_step, events=events, **kw)
        counts["steps_accepted"] += len(sol.t) - 1
        counts["rhs_evaluations"] += sol.nfev
        counts["jacobian_evaluations"] += sol.njev
        counts["lu_decompositions"] += sol.nlu
        # merge step points and gated crossings in time order
        marks = [(tt, which, yy, obs(tt, yy, P, F))
                 for which, (te, ye) in enumerate(zip(sol.t_events, sol.y_events))
                 for tt, yy in zip(te, ye)]
        steps = [(tt, -1, sol.y[:, k], obs(tt, sol.y[:, k], P, F)) for k, tt in enumerate(sol.t[1:], 1)]
        above_ext = obs(t_a, y, P, F) >= thr_ext
        for tt, which, yy, g_e in sorted(marks + steps, key=lambda m: (m[0], m[1] == -1)):
            if which == -1:
                rows.see(yy[0], g_e)
                if store:
                    traj.append(np.r_[tt, yy, g_e])
                continue
            if which == 0 and not in_event:
                kind, in_event = ROW_ON, True
            elif which == 1 and in_event:
                kind, in_event = ROW_OFF, False
            elif which == 2:
                kind = ROW_EXT_DOWN if above_ext else ROW_EXT_UP
                above_ext = not above_ext
            else:
                continue
            rows.add(kind, tt, yy, g_e)
            if store:
                traj.append(np.r_[tt, yy, g_e])
        y = sol.y[:, -1].copy()
        t_reached = float(sol.t[-1])
        rows.add(ROW_SEGMENT_END, t_reached, y, obs(t_reached, y, P, F))
        if sol.status != 0:
            # solve_ivp stops with "Required step size is less than spacing between numbers"
            status = DOMAIN_ERROR if not np.all(np.isfinite(y)) else STEP_UNDERFLOW
            break
    log = np.array(rows.rows)
    trajectory = np.array(traj) if store else None
    return SolverOutput(log=log, trajectory=trajectory, status=status, t_reached=t_reached,
                        y_reached=y, stats=counts)
