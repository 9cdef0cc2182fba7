"""The integrators (Rodas, Radau5) bound to the STZ right-hand side.

numba cannot cache a function that receives jitted functions as arguments
(they become dynamic globals), so the generic integrator of :mod:`.rodas`
is declared ``inline="always"``: called here with the STZ functions as
module globals, its body is inlined into :func:`integrate_stz`, whose
arguments are plain arrays and scalars, and the whole kernel caches.  A
different constitutive law gets its own short binding like this one.
"""
from __future__ import annotations

from numba import njit

from ..model.parameters import I_PRESSURE
from ..model.stz import (event_rate, event_rate_and_switch, new_workspace,
                         shear_stress_continuous, stz_rates, yield_switch)
from . import radau5, rodas


@njit(cache=True)
def pressure_jump(y, P_old, P_new):
    """State map where the pressure steps between intervals (see
    :func:`triggering.model.stz.shear_stress_continuous`)."""
    if P_new[I_PRESSURE] == P_old[I_PRESSURE]:
        return False
    y[0] = shear_stress_continuous(y[0], P_old[I_PRESSURE], P_new[I_PRESSURE])
    return True


def _sources_digest() -> str:
    """Digest of the sources the kernel compiles in.  numba's cache checks
    only the stamp of the file that defines a function (this one), not of
    the functions it inlines; keying the kernel on this digest (through its
    closure, which numba's cache index hashes) recompiles it whenever the
    model, the forcing or the integrator change."""
    import hashlib
    from pathlib import Path

    here = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for f in sorted([*here.glob("*.py"), *(here.parent / "model").glob("*.py")]):
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def _make_kernel(digest: str, name: str, table_integrator):
    """The STZ binding of ``table_integrator`` (e.g.
    :data:`.rodas.integrate_table`), compiled as ``name``, the sources
    digest in its closure.  The integrator goes in through the function's
    globals, not its closure: numba's cache key pickles the closure, and a
    pickled dispatcher carries a per-process id, so the kernel would be
    compiled anew in every process."""
    import types

    def kernel(tab, t_edges, Fs, Ps, thr, tscale, y, ws, rtol, atol, hmax, max_steps, carry,
               store, traj, ntraj, log, nlog, stats):
        if len(digest) == 0 or len(name) == 0:     # never true: puts both in the cache key
            stats[0] = -1
        return TABLE_INTEGRATOR(stz_rates, event_rate, pressure_jump, yield_switch, event_rate_and_switch,
                                tab, t_edges, Fs, Ps, thr, tscale, y, ws, rtol, atol, hmax, max_steps,
                                carry, store, traj, ntraj, log, nlog, stats)

    fn = types.FunctionType(kernel.__code__, dict(globals(), TABLE_INTEGRATOR=table_integrator), name,
                            None, kernel.__closure__)
    fn.__qualname__ = name
    # error_model="numpy": a division by zero anywhere in the kernel gives
    # inf/NaN, which the integrator rejects as a step, instead of raising
    return njit(cache=True, error_model="numpy")(fn)


_DIGEST = _sources_digest()
integrate_stz = _make_kernel(_DIGEST, "integrate_stz", rodas.integrate_table)
integrate_stz_radau5 = _make_kernel(_DIGEST, "integrate_stz_radau5", radau5.integrate_table)


_warm = False


def warm_up() -> None:
    """Load (or compile) everything a Rodas or Radau5 run calls, once per process and
    outside any timing, so that a run's reported wall time is integration
    only."""
    global _warm
    if _warm:
        return
    import numpy as np

    from ..model.parameters import Material, pack
    from ..model.stz import pack_forcing
    from .base import IntervalTable
    from .rodas import solve

    table = IntervalTable(np.array([0.0, 1e-9]), pack_forcing(100.0)[None, :],
                          pack(Material(), 60.0)[None, :], np.array([[1e3, 2e2, 1e2]]))
    for store in (True, False):
        for kernel, tab in ((integrate_stz, None), (integrate_stz_radau5, radau5.RADAU5)):
            solve(stz_rates, event_rate, pressure_jump, np.array([1e-4, 0.18, 0.0]), table,
                  workspace=new_workspace(), rtol=1e-6, atol=1e-9, max_steps=10, store=store,
                  kernel=kernel, tableau=tab)
    _warm = True
