"""The contract between a model, an integration method and the analysis.

Every compiled integrator of this package (:mod:`.rodas`, :mod:`.radau5`)
and the scipy check (:mod:`.radau`) integrate a state ``y`` of ``n``
unknowns through an :class:`IntervalTable` (one row per stretch between
breakpoints, so that forcing jumps fall on interval ends) and return a
:class:`SolverOutput`.  What they are given, and what they give back, is
written here once, as scipy's ``OdeSolver`` docstring does for its
methods; a new law (:mod:`triggering.model`) or a new method follows it.

What a model provides (compiled with numba, pure functions of their
arguments except for the workspace ``ws``)
-------------------------------------------------------------------------
Each is wrapped once per law as a C callback (:mod:`.calls`), which is
what the integrators call: they take the law as the array of its five
callbacks' addresses, never its functions.
``fun(t, y, P, F, ws, f, J, want_jac) -> bool``
    The right-hand side: fills ``f = dy/dt`` and, if ``want_jac``, the
    analytic Jacobian ``J[i, j] = d f_i / d y_j``; returns False (with NaN
    in ``f``) where ``y`` is outside the model's domain, so that the step
    is rejected instead of NaN propagating.  ``P`` is the interval's
    parameter row (the model's own packing), ``F`` its forcing row
    (:mod:`triggering.model.forcing`).  ``J`` is only read where
    ``want_jac`` is False.
``obs(t, y, P, F) -> float``
    The event observable (a slip rate: the STZ plastic strain rate, the
    rate-and-state slip velocity), in the units of the drive rate, so that
    thresholds are multiples of it.  NaN outside the domain: it is also
    the domain check of every new step point.
``sw(t, y, P, F) -> float``
    A switching function for a right-hand side with a kink: the branch is
    the sign of ``sw``, and no step integrates across ``sw = 0`` (see
    :func:`.step.finish_step`).  NaN where the field is smooth;
    :func:`.step.no_switch` for a smooth model.
``obsw(t, y, P, F) -> (obs, sw)``
    Both at one point (a model may share their work).
``jump(y, P_old, P_new) -> bool``
    The state map where the parameters change between intervals (a
    pressure step, a stress step): maps ``y`` in place, returns whether it
    changed it.  Where the observable jumps across an event threshold
    with it, the integrator opens or closes the event at the jump's time
    (:func:`.step.jump_crossing`).

The state's first component ``y[0]`` is the stress ratio (shear stress
over normal stress): its running extremes are logged between crossings,
and the stress is ``y[0]`` times the pressure.

The workspace ``ws``
--------------------
A float array the right-hand side may use to carry warm starts between
calls.  Slot :data:`WS_BRANCH` belongs to the integrator: it holds the
branch of ``sw`` (+1, -1, or 0 for "integrate the function as written").

The crossing log
----------------
One row per event-threshold crossing, located on the dense output, and one
at the start and at each interval end; :func:`log_width` ``(n)`` columns:
``L_KIND`` (a ``ROW_*`` kind), ``L_T``, ``L_OBS``, the extremes of
``y[0]`` and of ``obs`` over the accepted steps since the previous row
(``L_MAX_Y0``, ``L_MIN_Y0``, ``L_MAX_OBS``), then the state ``y[0..n-1]``
from ``L_Y0``.  Thresholds per interval ``(on, off, ext)``: ``on`` opens an
event (upward), ``off`` closes an open one (downward), ``ext`` is crossed
either way without hysteresis (obs = drive rate: the stress extrema);
``ext = 0`` disables it.  All backends write this log identically, so the
analysis never depends on the method used.

The trajectory
--------------
If stored: every accepted step point and every located crossing,
:func:`traj_width` ``(n)`` columns: time, ``y[0..n-1]``, obs.  Or, with
``carry[K_SAMPLES]`` set (and ``store`` False), the state at preset sample
times, each read from the continuous extension of the step that covers it.

Status codes
------------
``SUCCESS``, ``MAX_STEPS`` (the step budget ran out), ``STEP_UNDERFLOW``
(the step size fell below the round-off of t), ``DOMAIN_ERROR`` (the
state left the domain and no smaller step cured it), ``INTERRUPTED``
(``stats[S_STOP]`` was set while the kernel ran); messages in
:data:`STATUS_WHY`.  A failure never leaves NaN in the result: the state
reached and the log so far are returned.

What a method provides
----------------------
An interval integrator (``fun``, ``obs``, ``sw``, ``obsw``: the addresses
of the law's callbacks, called through :mod:`.calls`)
``integrate(fun, obs, sw, obsw, tab, t0, t1, y, P,
F, tscale, ws, rtol, atol, hmax, max_steps, thr_on, thr_off, thr_ext,
carry, store, traj, ntraj, log, nlog, stats, scratch) -> (status, t, traj,
ntraj, log, nlog)`` that advances ``y`` in place and hands every accepted
step, with its dense output, to :func:`.step.finish_step`; its scratch
allocator ``new_scratch(n, tab)``; its coefficients ``tab`` (a tuple).
:func:`.step.table_integrator` turns it into the table integrator that
:mod:`.bound` compiles, once for every law, and :mod:`.methods` registers
the three together.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

# Status codes.
SUCCESS, MAX_STEPS, STEP_UNDERFLOW, DOMAIN_ERROR, INTERRUPTED = 0, 1, 2, 3, 4
# Not a result: a method of ``auto`` hands the interval over to the other one
# (:mod:`.auto`); never returned by a kernel.
HAND_OVER = 5

STATUS_NAMES = {
    SUCCESS: "success",
    MAX_STEPS: "max_steps",
    STEP_UNDERFLOW: "step_underflow",
    DOMAIN_ERROR: "domain_error",
    INTERRUPTED: "interrupted",
}

STATUS_WHY = {
    MAX_STEPS: "the step budget (solver.max_steps) ran out",
    INTERRUPTED: "interrupted (a stop was asked for while it ran, e.g. Ctrl-C)",
    STEP_UNDERFLOW: "the step size fell below the round-off limit of the time variable "
                    "(the solution changes faster than the solver can resolve)",
    DOMAIN_ERROR: "the state left the model's domain (e.g. chi <= 0, or a non-finite rate) "
                  "and no smaller step avoided it",
}

# Kinds of log rows.
ROW_START, ROW_ON, ROW_OFF, ROW_EXT_UP, ROW_EXT_DOWN, ROW_SEGMENT_END = 0, 1, 2, 3, 4, 5
# Log columns: the fixed ones, then the state from L_Y0.
L_KIND, L_T, L_OBS, L_MAX_Y0, L_MIN_Y0, L_MAX_OBS, L_Y0 = range(7)
# Trajectory columns: time, the state from T_Y0, then obs (at traj_width(n) - 1).
T_T, T_Y0 = 0, 1
# Carried between segments: open-event flag, running extremes, next step size;
# and, for a thread that watches a running kernel (it releases the GIL), the
# time reached and the number of slip onsets so far.  Under ``auto``
# (:mod:`.auto`): the method now running (K_METHOD: AUTO_OFF for a named
# method, which never switches) and the stiffness test's two counters, so that
# a paused run resumes with the method and the test where they were.
(K_IN_EVENT, K_MAX_Y0, K_MIN_Y0, K_MAX_OBS, K_H, K_T, K_N_ON, K_METHOD, K_STIFF_N, K_CALM_N,
 N_CARRY) = range(11)
AUTO_OFF, AUTO_EXPLICIT, AUTO_STIFF = 0.0, 1.0, 2.0
# Counters (S_STIFF: the accepted steps of ``auto``'s stiff method; S_TO_STIFF,
# S_TO_EXPLICIT: its switches); S_STOP is not one: a watching thread sets it to
# stop the kernel at its next step (status INTERRUPTED).
(S_ACCEPTED, S_REJECTED, S_FUN, S_JAC, S_LU, S_ROOT, S_SWITCH, S_STIFF, S_TO_STIFF, S_TO_EXPLICIT,
 S_STOP, N_STATS) = range(12)
# The workspace slot the integrator owns: the branch of the switching function.
WS_BRANCH = 1
# A population's stop rule (:mod:`triggering.population.kernel`): a step that
# brings the onset count K_N_ON to carry[K_N_STOP] sets stats[S_STOP], so the
# kernel ends there (inf for a single run: never; :func:`.step.stop_reached`).
# Appended to the layout.
K_N_STOP = N_CARRY
N_CARRY += 1
# With magnitudes the stop waits, after the N-th onset, for the rows its event's
# stress drop needs: K_STOP_WAIT = 2, the event's end (ROW_OFF) and then the
# stress minimum after it (ROW_EXT_DOWN), each row counting it down; 0 (a
# single run, or a population without magnitudes): nothing, the onset ends it.
# A fault that meets no minimum ends at its next onset.
K_STOP_WAIT = N_CARRY
N_CARRY += 1
# The law's obs_rate_index (triggering.model.base.Law), -1 for none: where an
# explicit method reads the observable's rate at its stages.
K_OBS_RATE = N_CARRY
N_CARRY += 1
# Trajectory samples on the dense output (``trajectory: {every: dt}`` under a
# method whose :attr:`.methods.Method.dense_samples` is set): 1.0 where the
# rows of ``traj`` are preset with the sample times and :func:`.step.finish_step`
# fills, in each accepted step, the rows whose time it covers (``ntraj``: the
# rows filled); 0.0 otherwise.
K_SAMPLES = N_CARRY
N_CARRY += 1


def log_width(n: int) -> int:
    """Columns of the crossing log for a state of n unknowns."""
    return L_Y0 + n


def traj_width(n: int) -> int:
    """Columns of the trajectory for a state of n unknowns."""
    return n + 2


@dataclass(frozen=True)
class IntervalTable:
    """Breakpoint intervals: row i runs from ``t_edges[i]`` to
    ``t_edges[i+1]`` with forcing row ``F[i]`` (layout of
    :mod:`triggering.model.forcing`), parameter row ``P[i]`` (the model's
    packing) and event thresholds ``thresholds[i] = (on, off, ext)`` on the
    observable (ext = 0 disables the extremum crossing).  ``tscale[i]`` is
    the shortest time over which the forcing varies inside interval i (its
    length, a taper, a Gaussian's sigma), 0 where it is constant there
    (the right-hand side is then autonomous and df/dt = 0)."""
    t_edges: np.ndarray
    F: np.ndarray
    P: np.ndarray
    thresholds: np.ndarray
    tscale: np.ndarray | None = None

    def __post_init__(self):
        if self.tscale is None:
            object.__setattr__(self, "tscale", np.zeros(len(self.t_edges) - 1))
        self._check()

    def _check(self):
        n = len(self.t_edges) - 1
        assert n >= 1 and self.F.shape[0] == self.P.shape[0] == self.thresholds.shape[0] == n
        e = self.t_edges
        assert (e[1:] > e[:-1]).all(), "breakpoints must increase"

    def __len__(self) -> int:
        return len(self.t_edges) - 1

    def interval_of(self, t, ends: bool = True) -> np.ndarray:
        """Index of the interval holding time(s) t; a time on a breakpoint
        belongs to the interval it ends (``ends``) or starts."""
        side = "left" if ends else "right"
        if isinstance(t, float):       # a scalar: without numpy's array ufuncs
            return min(max(int(self.t_edges.searchsorted(t, side=side)) - 1, 0), len(self) - 1)
        k = self.t_edges.searchsorted(t, side=side) - 1
        return np.minimum(np.maximum(k, 0), len(self) - 1)


@dataclass
class SolverOutput:
    log: np.ndarray                      # (rows, log_width(n)) crossing rows
    trajectory: np.ndarray | None        # (points, traj_width(n)): t, y[0..n-1], obs
    status: int
    t_reached: float
    y_reached: np.ndarray
    stats: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status == SUCCESS
