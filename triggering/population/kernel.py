"""The compiled population kernel: many faults of one law through one
breakpoint table, in one call.

One compiled function per integration method (as :mod:`triggering.solvers.bound`
compiles one kernel per method), for every law: the law comes in as the
array of its callbacks' addresses.  It loops over the faults, each with its
own initial state and its own values of the varied parameter slots, on the
shared table (forcing, stress steps, thresholds), and runs the method's
interval integrator row by row as
:func:`triggering.solvers.step.table_integrator` does, with one addition:
a fault ends with the step that logs its N-th onset (``carry[K_N_STOP]``;
that step sets ``stats[S_STOP]`` and the integrator returns before the
next), so a population never integrates what its catalog does not use
(the last event's end is not reached: its end, slip and duration are
empty); with magnitudes, with the step that logs the stress minimum after
that event's end (``carry[K_STOP_WAIT]``, :func:`~triggering.solvers.step.stop_reached`),
where its stress drop is complete.  Its crossing log is appended to one flat log (``offsets`` delimit
the faults), which :func:`triggering.analysis.scan.scan_population` reads
fault by fault, compiled too.

The kernel holds the GIL for no part of its work (``nogil``): a driver
runs shards of faults in threads, one per core, with no copy and no second
compilation.  A shard writes only arrays of its own (its log, offsets,
status, states, counters and scratch), so two threads share no written
memory.
"""
from __future__ import annotations

import types
from pathlib import Path

import numpy as np
from numba import njit

from ..solvers import auto, dop853, radau5, rodas
from ..solvers.ahead import CHILDREN
from ..solvers.base import INTERRUPTED, K_MAX_Y0, K_MIN_Y0, ROW_SEGMENT_END, ROW_START, S_STOP, SUCCESS
from ..solvers.calls import (FN_JUMP, FN_OBS, FN_OBSW, FN_RATES, FN_SW, compiled_sources,
                             jump_at, scalar_at, sources_digest)
from ..solvers.step import _log_row, jump_crossing, stop_reached

# the interval integrator and its scratch allocator of each compiled integrator
_PARTS = {"rodas": (rodas.integrate, rodas._scratch), "radau5": (radau5.integrate, radau5._scratch),
          "dop853": (dop853.integrate, dop853._scratch), "auto": (auto.integrate, auto._scratch)}

INTEGRATE = NEW_SCRATCH = None     # bound per method in _make (placeholders, never compiled)


def _make(digest: str, name: str, integrate, new_scratch):

    def population(fn, tab, t_edges, Fs, Ps, thr, tscale, Y0, slots, values, ws0, carry0, rtol, atol,
                   hmax, max_steps, lo, hi, log, offsets, status, t_reached, Y_end, stats):
        """Faults lo .. hi-1: fault k starts from Y0[k] with Ps's slots
        ``slots`` set to values[k] in every row, and the carry ``carry0``
        (its ``K_N_STOP``: the onsets after which a fault ends).  Writes its
        log rows to ``log`` from offsets[k - lo] to offsets[k - lo + 1]
        (log grows: the (possibly new) log is returned with its fill count),
        its status, time and state reached; ``stats`` sums the counters."""
        if len(digest) == 0 or len(name) == 0:     # never true: both in the cache key
            stats[0] = -1
        rates, obs, jump, sw, obsw = fn[FN_RATES], fn[FN_OBS], fn[FN_JUMP], fn[FN_SW], fn[FN_OBSW]
        n = Y0.shape[1]
        nrow = Fs.shape[0]
        P = np.empty_like(Ps)
        y = np.empty(n)
        ws = np.empty_like(ws0)
        carry = np.empty_like(carry0)
        scratch = NEW_SCRATCH(n, tab)
        fstats = np.zeros_like(stats)
        nlog = 0
        traj = np.empty((1, n + 2))
        for k in range(lo, hi):
            offsets[k - lo] = nlog
            for i in range(nrow):
                for j in range(Ps.shape[1]):
                    P[i, j] = Ps[i, j]
                for j in range(slots.shape[0]):
                    P[i, slots[j]] = values[k, j]
            for j in range(n):
                y[j] = Y0[k, j]
            for j in range(ws.shape[0]):
                ws[j] = ws0[j]
            for j in range(carry.shape[0]):
                carry[j] = carry0[j]
            for j in range(fstats.shape[0]):
                fstats[j] = 0
            t = t_edges[0]
            log, nlog = _log_row(log, nlog, ROW_START, t, y, scalar_at(obs, t, y, P[0], Fs[0]), carry)
            st = SUCCESS
            for i in range(nrow):
                if i > 0 and jump_at(jump, y, P[i - 1], P[i]):
                    carry[K_MAX_Y0] = y[0]
                    carry[K_MIN_Y0] = y[0]
                    log, nlog, traj, _ = jump_crossing(obs, t, y, P[i], Fs[i], thr[i, 0], thr[i, 1],
                                                       carry, False, traj, 0, log, nlog)
                    if stop_reached(carry):      # an onset (or the end awaited) at the jump
                        break
                # the integrator's step that reaches the stop (the N-th onset,
                # or the rows awaited after it) sets fstats[S_STOP] (finish_step):
                # it returns at the next step
                st, t, traj, _, log, nlog = INTEGRATE(
                    rates, obs, sw, obsw, tab, t_edges[i], t_edges[i + 1], y, P[i], Fs[i], tscale[i],
                    ws, rtol, atol, hmax, max_steps, thr[i, 0], thr[i, 1], thr[i, 2], carry, False,
                    traj, 0, log, nlog, fstats, scratch)
                done = stop_reached(carry)
                if done:
                    fstats[S_STOP] = 0
                    if st == INTERRUPTED:
                        st = SUCCESS
                if st != SUCCESS:
                    break
                log, nlog = _log_row(log, nlog, ROW_SEGMENT_END, t, y, scalar_at(obs, t, y, P[i], Fs[i]),
                                     carry)
                if done:
                    break
            for j in range(fstats.shape[0]):
                stats[j] += fstats[j]
            status[k - lo] = st
            t_reached[k - lo] = t
            for j in range(n):
                Y_end[k - lo, j] = y[j]
        offsets[hi - lo] = nlog
        return log, nlog

    scope = dict(globals(), INTEGRATE=integrate, NEW_SCRATCH=new_scratch)
    # the integrator and allocator go in through the globals, not the
    # closure, which numba's cache key pickles (see bound._make_kernel)
    f = types.FunctionType(population.__code__, scope, name, None, population.__closure__)
    f.__qualname__ = name
    return njit(cache=True, error_model="numpy", nogil=True)(f)


_KERNELS: dict = {}


def population_kernel(method):
    """The cached population kernel of ``method`` (a compiled
    :class:`~triggering.solvers.methods.Method`), ready to call: if a child
    is compiling it (:mod:`triggering.solvers.ahead`), once it is done."""
    CHILDREN.wait("population", method)
    return _dispatcher(method)


def compile_ahead(method) -> None:
    """Start compiling ``method``'s population kernel in a child process if
    it is not cached; :func:`population_kernel` waits for it."""
    CHILDREN.start("population", method)


def compiling_ahead(method) -> bool:
    """Whether a child is compiling ``method``'s population kernel now."""
    return CHILDREN.running("population", method)


def population_signature(method):
    """The numba signature every population calls ``method``'s kernel with
    (as :func:`triggering.population.run.integrate` builds its arguments)."""
    from ..solvers.ahead import signature
    from ..solvers.base import N_STATS
    from ..solvers.step import new_carry

    v, m = np.zeros(2), np.zeros((1, 2))            # float64 vectors and C-ordered tables
    i = np.zeros(2, dtype=np.int64)
    return signature(i, method.tableau.as_tuple(), v, m, m, m, v, m, i, m, v, new_carry(), 1e-6, v, np.inf,
                     1, np.int64(0), np.int64(1), m, i, i, v, m, np.zeros(N_STATS, dtype=np.int64))


def ahead_target(method):
    """What :mod:`triggering.solvers.ahead` compiles for ``method``."""
    return _dispatcher(method), population_signature(method)


def _dispatcher(method):
    key = method.integrator
    if key not in _KERNELS:
        integrate, new_scratch = _PARTS[key]
        digest = sources_digest(compiled_sources(integrate, new_scratch, _log_row, jump_crossing)
                                + [Path(__file__).resolve()])
        _KERNELS[key] = _make(digest, f"population_{key}", integrate, new_scratch)
    return _KERNELS[key]
