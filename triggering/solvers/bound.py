"""The Rodas4 integrator bound to the STZ right-hand side.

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
from ..model.stz import event_rate, shear_stress_continuous, stz_rates
from .rodas import integrate_table


@njit(cache=True)
def pressure_jump(y, P_old, P_new):
    """State map where the pressure steps between intervals (see
    :func:`triggering.model.stz.shear_stress_continuous`)."""
    if P_new[I_PRESSURE] == P_old[I_PRESSURE]:
        return False
    y[0] = shear_stress_continuous(y[0], P_old[I_PRESSURE], P_new[I_PRESSURE])
    return True


@njit(cache=True)
def integrate_stz(t_edges, Fs, Ps, thr, y, ws, rtol, atol, hmax, max_steps, carry, store,
                  traj, ntraj, log, nlog, stats):
    return integrate_table(stz_rates, event_rate, pressure_jump, t_edges, Fs, Ps, thr, y, ws,
                           rtol, atol, hmax, max_steps, carry, store, traj, ntraj, log, nlog, stats)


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
    from .base import IntervalTable
    from .rodas import solve

    table = IntervalTable(np.array([0.0, 1e-9]), pack_forcing(100.0)[None, :],
                          pack(Material(), 60.0)[None, :], np.array([[1e3, 2e2, 1e2]]))
    for store in (True, False):
        solve(stz_rates, event_rate, pressure_jump, np.array([1e-4, 0.18, 0.0]), table,
              rtol=1e-6, atol=1e-9, max_steps=10, store=store, kernel=integrate_stz)
    _warm = True
