"""The compiled kernels: one per integration method, for every law.

A kernel is the generic table integrator of :mod:`.step` (``inline``: its
body is compiled into the kernel) taking the law as the array of its
callbacks' addresses (:mod:`.calls`), so its arguments are plain arrays
and scalars and numba caches it.  numba checks only the stamp of the file
that defines a cached function, not of what it compiles in; each kernel
carries in its closure (which numba's cache index hashes) a digest of the
files it actually compiles (:func:`.calls.compiled_sources`): an edit of
an integrator recompiles the kernels that use it, and an edit of a law
none (its callbacks are cached on their own).

Kernels are compiled on first use, one per method a process runs (a Rodas
run never compiles Radau5), and loaded from numba's cache in later
processes.
"""
from __future__ import annotations

import types

from numba import njit

from .ahead import CHILDREN, signature
from .calls import FN_JUMP, FN_OBS, FN_OBSW, FN_RATES, FN_SW, compiled_sources, sources_digest


TABLE_INTEGRATOR = None      # bound per method in _make_kernel (a placeholder, never compiled)


def _make_kernel(digest: str, name: str, table_integrator):
    """``table_integrator`` (e.g. :data:`.rodas.integrate_table`) compiled
    as ``name``, the law's callbacks ``fn`` its first argument."""

    def kernel(fn, tab, t_edges, Fs, Ps, thr, tscale, y, ws, rtol, atol, hmax, max_steps, carry,
               store, traj, ntraj, log, nlog, stats):
        if len(digest) == 0 or len(name) == 0:     # never true: puts both in the cache key
            stats[0] = -1
        return TABLE_INTEGRATOR(fn[FN_RATES], fn[FN_OBS], fn[FN_JUMP], fn[FN_SW], fn[FN_OBSW], tab,
                                t_edges, Fs, Ps, thr, tscale, y, ws, rtol, atol, hmax, max_steps,
                                carry, store, traj, ntraj, log, nlog, stats)

    # the integrator goes in through the globals, not the closure: numba's
    # cache key pickles the closure, and a pickled dispatcher carries a
    # per-process id, so the kernel would be compiled anew in every process
    scope = dict(globals(), TABLE_INTEGRATOR=table_integrator)
    fn = types.FunctionType(kernel.__code__, scope, name, None, kernel.__closure__)
    fn.__qualname__ = name
    # error_model="numpy": a division by zero anywhere in the kernel gives
    # inf/NaN, which the integrator rejects as a step, instead of raising;
    # nogil: a thread may watch its progress (carry) and stop it (stats)
    return njit(cache=True, error_model="numpy", nogil=True)(fn)


class KernelCache:
    """The compiled kernels of one process, made on first request."""

    def __init__(self):
        self._kernels: dict = {}
        self.warm: set = set()          # (law, integrator) already called in this process

    def dispatcher(self, method):
        """The kernel of ``method`` (a :class:`.methods.Method` with a
        compiled integrator) as numba's dispatcher, compiled or not."""
        key = method.integrator
        if key not in self._kernels:
            digest = sources_digest(compiled_sources(method.table_integrator))
            self._kernels[key] = _make_kernel(digest, f"integrate_{method.integrator}",
                                              method.table_integrator)
        return self._kernels[key]

    def kernel(self, method):
        """The kernel of ``method``, ready to call: if a child is compiling
        it (:mod:`.ahead`), once the child is done."""
        CHILDREN.wait("kernel", method)
        return self.dispatcher(method)


KERNELS = KernelCache()


def kernel(method):
    """:meth:`KernelCache.kernel` of this process's cache."""
    return KERNELS.kernel(method)


def compile_ahead(method) -> None:
    """Start compiling ``method``'s kernel in a child process if it is not
    cached (:mod:`.ahead`); :func:`kernel` waits for it."""
    CHILDREN.start("kernel", method)


def compiling_ahead(method) -> bool:
    """Whether a child is compiling ``method``'s kernel now."""
    return CHILDREN.running("kernel", method)


def ahead_target(method):
    """What :mod:`.ahead` compiles for ``method``: its kernel and signature."""
    return KERNELS.dispatcher(method), kernel_signature(method)


def kernel_signature(method):
    """The numba signature every run calls ``method``'s kernel with (as
    :class:`.integration.Integration` builds its arguments): what
    :mod:`.ahead` compiles without a law or a run at hand."""
    import numpy as np

    from .base import N_STATS
    from .step import new_carry

    v, m = np.zeros(2), np.zeros((1, 2))            # float64 vectors and C-ordered tables
    args = (np.zeros(5, dtype=np.int64), method.tableau.as_tuple(), v, m, m, m, v, v, v, 1e-6, v, np.inf,
            1, new_carry(), True, m, 1, m, 1, np.zeros(N_STATS, dtype=np.int64))
    return signature(*args)


def warm_up(law=None, method=None) -> None:
    """Load (or compile) the kernel of ``method`` and the callbacks of
    ``law`` (default: STZ, Rodas), once per process and outside any timing,
    so that a run's reported wall time is integration only; with and
    without trajectory."""
    if law is not None and method is not None and (law.name, method.integrator) in KERNELS.warm:
        return
    import numpy as np

    from ..laws import law as bound_law
    from .integration import Integration
    from .methods import METHODS

    law = law or bound_law("stz")
    method = method or METHODS["rodas"]
    compile_ahead(method)                       # the kernel on the second core, if cold ...
    law.callbacks.addresses                     # ... while this one compiles the law's callbacks
    if not kernel(method).signatures:
        from .base import IntervalTable

        from ..model.forcing import FT_GDOT

        y0, P, F = law.example()
        rate = F[FT_GDOT]
        table = IntervalTable(np.array([0.0, 1e-9]), F[None, :], P[None, :],
                              np.array([[10.0 * rate, 2.0 * rate, rate]]))
        for store in (True, False):
            Integration(law, method, y0, table, rtol=1e-6, atol=1e-9, max_steps=10, store=store).advance()
    KERNELS.warm.add((law.name, method.integrator))     # only once it is (a Ctrl-C may come first)
