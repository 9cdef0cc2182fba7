"""The integrators bound to a law: one cached kernel per (law, integrator).

numba cannot cache a function that receives jitted functions as arguments
(they become dynamic globals), so the generic table integrator of
:mod:`.step` is declared ``inline="always"``: called here with the law's
functions as module globals, its body is inlined into a kernel whose
arguments are plain arrays and scalars, and the whole kernel caches.

Kernels are compiled on first use, one per law and integrator that a
process actually runs (a Rodas run never compiles Radau5), and loaded from
numba's cache in later processes.
"""
from __future__ import annotations

import types

from numba import njit


def _sources_digest() -> str:
    """Digest of the sources the kernels compile in.  numba's cache checks
    only the stamp of the file that defines a function (this one), not of
    the functions it inlines; keying each kernel on this digest (through its
    closure, which numba's cache index hashes) recompiles it whenever a
    law, the forcing or an integrator change."""
    import hashlib
    from pathlib import Path

    here = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for f in sorted([*here.glob("*.py"), *(here.parent / "model").glob("*.py")]):
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def _make_kernel(digest: str, name: str, table_integrator, law):
    """The binding of ``table_integrator`` (e.g. :data:`.rodas.integrate_table`)
    to ``law``'s compiled functions, compiled as ``name``, the sources
    digest in its closure.  The integrator and the law's functions go in
    through the function's globals, not its closure: numba's cache key
    pickles the closure, and a pickled dispatcher carries a per-process id,
    so the kernel would be compiled anew in every process."""

    def kernel(tab, t_edges, Fs, Ps, thr, tscale, y, ws, rtol, atol, hmax, max_steps, carry,
               store, traj, ntraj, log, nlog, stats):
        if len(digest) == 0 or len(name) == 0:     # never true: puts both in the cache key
            stats[0] = -1
        return TABLE_INTEGRATOR(RATES, OBS, JUMP, SWITCH, OBSW, tab, t_edges, Fs, Ps, thr, tscale, y,
                                ws, rtol, atol, hmax, max_steps, carry, store, traj, ntraj, log, nlog,
                                stats)

    scope = dict(globals(), TABLE_INTEGRATOR=table_integrator, RATES=law.rates, OBS=law.obs,
                 JUMP=law.jump, SWITCH=law.switch, OBSW=law.obsw)
    fn = types.FunctionType(kernel.__code__, scope, name, None, kernel.__closure__)
    fn.__qualname__ = name
    # error_model="numpy": a division by zero anywhere in the kernel gives
    # inf/NaN, which the integrator rejects as a step, instead of raising;
    # nogil: a thread may watch its progress (carry) and stop it (stats)
    return njit(cache=True, error_model="numpy", nogil=True)(fn)


class KernelCache:
    """The compiled kernels of one process, made on first request."""

    def __init__(self):
        self._digest = None
        self._kernels: dict = {}
        self.warm: set = set()          # (law, integrator) already called in this process

    def kernel(self, law, method):
        """The cached kernel of ``law`` (a :class:`triggering.model.base.Law`)
        and ``method`` (a :class:`.methods.Method` with a compiled
        integrator)."""
        key = (law.name, method.integrator)
        if key not in self._kernels:
            if self._digest is None:
                self._digest = _sources_digest()
            name = f"integrate_{law.name.replace('-', '_')}_{method.integrator}"
            self._kernels[key] = _make_kernel(self._digest, name, method.table_integrator, law)
        return self._kernels[key]


KERNELS = KernelCache()


def kernel(law, method):
    """:meth:`KernelCache.kernel` of this process's cache."""
    return KERNELS.kernel(law, method)


def warm_up(law=None, method=None) -> None:
    """Load (or compile) the kernel of ``law`` and ``method`` (default: STZ,
    Rodas), once per process and outside any timing, so that a run's
    reported wall time is integration only; with and without trajectory."""
    if law is not None and method is not None and (law.name, method.integrator) in KERNELS.warm:
        return
    import numpy as np

    from ..laws import law as bound_law
    from .integration import Integration
    from .methods import METHODS

    law = law or bound_law("stz")
    method = method or METHODS["rodas"]
    KERNELS.warm.add((law.name, method.integrator))
    if kernel(law, method).signatures:
        return
    from .base import IntervalTable

    from ..model.forcing import FT_GDOT

    y0, P, F = law.example()
    rate = F[FT_GDOT]
    table = IntervalTable(np.array([0.0, 1e-9]), F[None, :], P[None, :],
                          np.array([[10.0 * rate, 2.0 * rate, rate]]))
    for store in (True, False):
        Integration(law, method, y0, table, rtol=1e-6, atol=1e-9, max_steps=10, store=store).advance()

