"""An integration in progress: a law, a method and a breakpoint table, with
its state between calls of the compiled kernel (:mod:`.bound`), so that a
run can pause (to test its regime), branch (runs sharing a prefix compute
it once) and go on."""
from __future__ import annotations

import numpy as np

from .base import (K_IN_EVENT, K_MAX_Y0, K_MIN_Y0, K_SAMPLES, K_T, L_OBS, T_T, T_Y0, N_STATS, ROW_OFF, ROW_ON, ROW_START,
                   S_ACCEPTED, S_FUN, S_JAC, S_LU, S_REJECTED, S_ROOT, S_STIFF, S_SWITCH, S_TO_EXPLICIT,
                   S_TO_STIFF, SUCCESS, SolverOutput, log_width, traj_width)
from .auto import EXPLICIT, STIFF
from .bound import kernel
from .calls import FN_JUMP, FN_OBS, FN_OBSW, FN_RATES, FN_SW, jump_state, observe
from .step import _log_row, _traj_row, new_carry


class Integration:
    """Integrate ``law`` (a :class:`triggering.model.base.Law`) with
    ``method`` (a :class:`.methods.Method` with a compiled integrator) from
    ``y0`` through ``table`` (:class:`.base.IntervalTable`).

    :meth:`advance` integrates up to a given interval; :meth:`branch`
    copies the whole state.  ``atol`` is a scalar or one value per
    unknown.  ``samples`` (increasing times, for a method whose
    :attr:`~.methods.Method.dense_samples` is set; with ``store`` False):
    the trajectory is the state at those times, each read from the
    continuous extension of the step that covers it (a sample at a
    breakpoint: the state that ends the interval before it).
    ``compiled=False`` runs the generic (inline) table
    integrator instead of the law's cached kernel: compiled anew in each
    process, for checking the kernel against it.
    """

    def __init__(self, law, method, y0, table, *, rtol, atol, max_steps, max_step=None,
                 first_step=None, store=True, workspace=None, compiled=True, samples=None):
        if not method.resumable or not method.compiled:
            raise ValueError(f"method {method.name!r} is not a compiled, resumable integrator")
        self.law, self.method = law, method
        self.kernel = kernel(method) if compiled else None
        self.fn = law.callbacks.addresses
        self.table = table
        self.tab = method.tableau.as_tuple()
        self.y = np.array(y0, dtype=float)
        n = self.y.shape[0]
        self.ws = law.new_workspace() if workspace is None else workspace
        self.rtol, self.max_steps, self.store = float(rtol), int(max_steps), bool(store)
        self.atol = np.full(n, atol) if np.ndim(atol) == 0 else np.array(atol, dtype=float)
        self.hmax = np.inf if max_step is None else float(max_step)
        self.carry = new_carry(0.0 if first_step is None else float(first_step), law.obs_rate_index)
        self.carry[K_T] = float(table.t_edges[0])
        self.sampled = samples is not None
        if self.sampled:
            if store or not method.dense_samples:
                raise ValueError(f"samples on the dense output: not with store=True, nor with {method.name!r}")
            self.traj = np.empty((len(samples), traj_width(n)))
            self.traj[:, T_T] = samples
            self.carry[K_SAMPLES] = 1.0
        else:
            self.traj = np.empty((4096 if store else 1, traj_width(n)))
        self.log = np.empty((64, log_width(n)))
        self.stats = np.zeros(N_STATS, dtype=np.int64)
        self.status = SUCCESS
        self.row = 0                 # next interval to integrate
        self.t = float(table.t_edges[0])
        self.ntraj = 0
        self.log, self.nlog = _log_row(self.log, 0, ROW_START, self.t, self.y,
                                       observe(self.fn[FN_OBS], self.t, self.y, table.P[0], table.F[0]),
                                       self.carry)
        if store:
            self.traj, self.ntraj = _traj_row(self.traj, 0, self.t, self.y, self.log[0, L_OBS])
        elif self.sampled:                   # the samples at the start (the kernel fills the later ones)
            k = int(self.traj[:, T_T].searchsorted(self.t, side="right"))
            if k:
                self.traj[:k, T_Y0:T_Y0 + n] = self.y
                self.traj[:k, T_Y0 + n] = self.log[0, L_OBS]
            self.ntraj = k

    @property
    def done(self) -> bool:
        return self.row >= len(self.table) or self.status != SUCCESS

    def advance(self, until_row: int | None = None) -> int:
        """Integrate intervals row .. until_row - 1 (default: to the end)."""
        tb = self.table
        stop = len(tb) if until_row is None else min(int(until_row), len(tb))
        if self.done or stop <= self.row:
            return self.status
        a = self.row
        if a > 0 and jump_state(self.fn[FN_JUMP], self.y, tb.P[a - 1], tb.P[a]):
            self.carry[K_MAX_Y0] = self.carry[K_MIN_Y0] = self.y[0]
            self._jump_crossing(a)
        if a == 0 and stop == len(tb):       # the whole table (a run in one go): no views to make
            rows = (tb.t_edges, tb.F, tb.P, tb.thresholds, tb.tscale)
        else:
            rows = (tb.t_edges[a:stop + 1], tb.F[a:stop], tb.P[a:stop], tb.thresholds[a:stop],
                    tb.tscale[a:stop])
        args = (self.fn, self.tab, *rows, self.y, self.ws, self.rtol, self.atol, self.hmax, self.max_steps,
                self.carry, self.store, self.traj, self.ntraj, self.log, self.nlog, self.stats)
        if self.kernel is not None:
            try:
                out = self.kernel(*args)
            except SystemError as exc:
                # a Ctrl-C that arrived while the kernel ran is raised as it
                # returns, and numba's dispatcher reports that as a SystemError
                # (its context, or its context's)
                e = exc.__context__
                while e is not None and not isinstance(e, KeyboardInterrupt):
                    e = e.__context__
                if e is not None:
                    raise KeyboardInterrupt from None
                raise
        else:
            fn = self.fn
            out = self.method.table_integrator(fn[FN_RATES], fn[FN_OBS], fn[FN_JUMP], fn[FN_SW], fn[FN_OBSW],
                                               *args[1:])
        self.status, self.t, self.traj, self.ntraj, self.log, self.nlog = out
        self.status = int(self.status)
        self.row = stop if self.status == SUCCESS else int(tb.interval_of(self.t))
        return self.status

    def _jump_crossing(self, a: int) -> None:
        """:func:`.step.jump_crossing` for a jump at the row a call starts
        from (the kernel applies those inside a call): an event threshold
        the observable jumped across, and the state after the jump."""
        tb = self.table
        t = float(tb.t_edges[a])
        g = float(observe(self.fn[FN_OBS], t, self.y, tb.P[a], tb.F[a]))
        on, off = tb.thresholds[a, 0], tb.thresholds[a, 1]
        in_event = self.carry[K_IN_EVENT] != 0.0
        if not in_event and g >= on:
            self.carry[K_IN_EVENT] = 1.0
            self.log, self.nlog = _log_row(self.log, self.nlog, ROW_ON, t, self.y, g, self.carry)
        elif in_event and g <= off:
            self.carry[K_IN_EVENT] = 0.0
            self.log, self.nlog = _log_row(self.log, self.nlog, ROW_OFF, t, self.y, g, self.carry)
        if self.store:
            self.traj, self.ntraj = _traj_row(self.traj, self.ntraj, t, self.y, g)

    def branch(self) -> "Integration":
        """An independent copy of this integration, state and history."""
        other = object.__new__(Integration)
        other.__dict__.update(self.__dict__)
        for name in ("y", "ws", "atol", "carry", "traj", "log", "stats"):
            setattr(other, name, getattr(self, name).copy())
        return other

    def with_table(self, table) -> "Integration":
        """Continue on another table that coincides with this one up to the
        current row (e.g. the same run with a pulse from here on)."""
        assert np.array_equal(table.t_edges[:self.row + 1], self.table.t_edges[:self.row + 1])
        self.table = table
        return self

    def output(self) -> SolverOutput:
        st = self.stats.tolist()       # Python ints at once, not one numpy scalar each
        return SolverOutput(
            log=self.log[:self.nlog].copy(),
            trajectory=self.traj[:self.ntraj].copy() if self.store or self.sampled else None,
            status=self.status, t_reached=float(self.t), y_reached=self.y.copy(),
            stats={"steps_accepted": st[S_ACCEPTED], "steps_rejected": st[S_REJECTED],
                   "rhs_evaluations": st[S_FUN], "jacobian_evaluations": st[S_JAC],
                   "lu_decompositions": st[S_LU], "event_root_evaluations": st[S_ROOT],
                   "branch_switches": st[S_SWITCH], "steps_by_method": self._steps_by_method(st),
                   "method_switches": st[S_TO_STIFF] + st[S_TO_EXPLICIT]})

    def _steps_by_method(self, st) -> dict:
        """The accepted steps of each method that ran (under ``auto``, both)."""
        if self.method.integrator != "auto":
            return {self.method.name: st[S_ACCEPTED]}
        return {EXPLICIT: st[S_ACCEPTED] - st[S_STIFF], STIFF: st[S_STIFF]}


def solve(law, method, y0, table, **options) -> SolverOutput:
    """Integrate through a breakpoint table in one go (``options``: those
    of :class:`Integration`; ``method`` a name or a :class:`.methods.Method`).
    The scipy check (``scipy-radau``) goes to :func:`.radau.solve`."""
    from .methods import METHODS

    m = METHODS[method] if isinstance(method, str) else method
    if not m.compiled:
        from . import radau
        options.pop("compiled", None)
        return radau.solve(law, y0, table, **options)
    run = Integration(law, m, y0, table, **options)
    run.advance()
    return run.output()
