"""The Rodas4 integrator bound to the STZ right-hand side.

numba's on-disk cache cannot key a function on a jitted-function argument
across processes, so the generic :func:`.rodas.integrate` would be compiled
afresh in every new process.  Calling it from a function whose callees are
module globals gives a signature of plain arrays and scalars, which caches.
A different constitutive law gets its own three-line binding like this one.
"""
from __future__ import annotations

from numba import njit

from ..model.stz import event_rate, stz_rates
from .rodas import integrate


@njit(cache=True)
def integrate_stz(t0, t1, y, P, F, ws, rtol, atol, hmax, max_steps, thr_on, thr_off, thr_ext,
                  carry, store, traj, ntraj, log, nlog, stats):
    return integrate(stz_rates, event_rate, t0, t1, y, P, F, ws, rtol, atol, hmax, max_steps,
                     thr_on, thr_off, thr_ext, carry, store, traj, ntraj, log, nlog, stats)


_warm = False


def warm_up() -> None:
    """Load (or compile) everything a Rodas run calls, once per process and
    outside any timing, so that a run's reported wall time is integration
    only."""
    global _warm
    if _warm:
        return
    import numpy as np

    from ..model.parameters import Material, pack
    from ..model.stz import pack_forcing
    from .base import Interval
    from .rodas import solve

    iv = (Interval(0.0, 1e-9, pack_forcing(100.0), 1e3, 2e2, 1e2),)
    for store in (True, False):
        solve(stz_rates, event_rate, np.array([1e-4, 0.18, 0.0]), pack(Material(), 60.0), iv,
              rtol=1e-6, atol=1e-9, max_steps=10, store=store, kernel=integrate_stz)
    _warm = True
