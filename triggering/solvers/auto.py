"""``solver.method: auto``: DOP853 where the problem is not stiff, Rodas4
where it is, switching on a stiffness test as it goes.

A run starts with the explicit DOP853 (:mod:`.dop853`): on the smooth
stretches of a scene (a velocity step of a slider above its critical
stiffness, a slip event's fast part) its eighth order takes long steps for
no Jacobian and no LU.  Where its step becomes bounded by stability
instead of accuracy -- Hairer's test of ``dop853.f``, :mod:`.stiffness` --
the L-stable Rodas4 (:mod:`.rodas`) takes over, and hands back where its
own step is well inside DOP853's stability bound (LSODA's way back:
h rho(J) from the Jacobian Rodas already has).

The switch is at an accepted step's end, inside an interval: the method
that was running ends its :func:`integrate` there (status
:data:`.base.HAND_OVER`) and the other one starts from that point as it
starts an interval, with the step size the first one proposed.  So
nothing is interpolated across a switch: every step, of either method,
is finished by :func:`.step.finish_step` on its own dense output (event
location, kinks, trajectory rows), the jumps stay at the interval ends the
table integrator handles, and the carry (``carry[K_METHOD]`` and the
test's counters with it) is what a paused run resumes from, so a run
paused and resumed equals one run in one go.  What a switch restarts is
what an interval start restarts: the branch of a kinked right-hand side
is taken from the sign of its switching function there (where the step
left it), and the count of branch switches that detects sliding along
the surface starts anew.

The kernel compiles the two methods' interval integrators as calls
(each compiled once in a process), the table walker and this loop; the
accepted steps of each method are counted (``stats[S_STIFF]``: Rodas's).
"""
from __future__ import annotations

import functools

from numba import njit

from . import dop853
# the integrators by name: calls.compiled_sources follows a dispatcher named
# in the code, not a module's attribute, into the files the kernel's cache
# key covers
from .dop853 import _scratch as _dop853_scratch, integrate as _dop853_integrate
from .rodas import _scratch as _rodas_scratch, integrate as _rodas_integrate
from .base import AUTO_EXPLICIT, AUTO_OFF, AUTO_STIFF, HAND_OVER, K_METHOD, S_ACCEPTED, S_STIFF
from .step import _borrow, table_integrator
from .tableaus import RODAS4


class AutoTableau:
    """The coefficients of both methods: (DOP853's, Rodas4's)."""
    name = "auto"
    reference = ("DOP853 (Hairer, Norsett & Wanner, Solving ODEs I, 1993, Sec. II.10; dop853.f) and "
                 "Rodas4 (Hairer & Wanner, Solving ODEs II, 1996, Sec. IV.7), switched by dop853.f's "
                 "stiffness test (Sec. IV.2) and LSODA's way back (Petzold 1983)")

    @functools.cached_property
    def _tab(self):
        return (dop853.DOP853.as_tuple(), RODAS4.as_tuple())

    def as_tuple(self):
        """Built once (the tuples hold the same arrays at every call)."""
        return self._tab


AUTO = AutoTableau()
EXPLICIT, STIFF = "dop853", "rodas"      # the methods' names, as the run's summary counts their steps


@njit(inline="always")
def _scratch(n, tab):
    return _dop853_scratch(n, tab[0]), _rodas_scratch(n, tab[1])


@njit(inline="always")
def integrate(fun, obs, sw, obsw, tab, t0, t1, y, P, F, tscale, ws, rtol, atol, hmax, max_steps,
              thr_on, thr_off, thr_ext, carry, store, traj, ntraj, log, nlog, stats, scratch):
    """Advance ``y`` (in place) from t0 to t1, the contract and return
    values of :func:`.rodas.integrate`, with the method ``carry[K_METHOD]``
    names (the run's first call: DOP853) and the other one from where it
    hands over.  ``tab``: :meth:`AutoTableau.as_tuple`; ``scratch``:
    :func:`_scratch`."""
    if carry[K_METHOD] == AUTO_OFF:
        carry[K_METHOD] = AUTO_EXPLICIT
    # borrowed views (.step._borrow) of what outlives the calls: each
    # argument array of a call is otherwise reference-counted (atomically)
    # on entry and exit, some 60 operations a call, and a call is made per
    # interval (a trajectory sampled every dt makes each sample one)
    y, P, F, ws, atol, carry, stats = _borrow((y, P, F, ws, atol, carry, stats))
    sd, sr = _borrow(scratch[0]), _borrow(scratch[1])
    td, tr = tab
    # the arrays of the tableaus (dop853: 7 then the stage count; rodas:
    # gamma, 6 arrays, the error exponent)
    td = (_borrow(td[0]), _borrow(td[1]), _borrow(td[2]), _borrow(td[3]), _borrow(td[4]),
          _borrow(td[5]), _borrow(td[6]), td[7])
    tr = (tr[0], _borrow(tr[1]), _borrow(tr[2]), _borrow(tr[3]), _borrow(tr[4]), _borrow(tr[5]),
          _borrow(tr[6]), tr[7])
    t = t0
    while True:
        if carry[K_METHOD] == AUTO_STIFF:
            before = stats[S_ACCEPTED]
            status, t, traj, ntraj, log, nlog = _rodas_integrate(
                fun, obs, sw, obsw, tr, t, t1, y, P, F, tscale, ws, rtol, atol, hmax, max_steps,
                thr_on, thr_off, thr_ext, carry, store, traj, ntraj, log, nlog, stats, sr)
            stats[S_STIFF] += stats[S_ACCEPTED] - before
        else:
            status, t, traj, ntraj, log, nlog = _dop853_integrate(
                fun, obs, sw, obsw, td, t, t1, y, P, F, tscale, ws, rtol, atol, hmax, max_steps,
                thr_on, thr_off, thr_ext, carry, store, traj, ntraj, log, nlog, stats, sd)
        if status != HAND_OVER:
            return status, t, traj, ntraj, log, nlog


integrate_table = table_integrator(integrate, _scratch)
