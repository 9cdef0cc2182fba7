"""The limit cycle of one fault under the spec's loading, and the states at
phases of it (``population.initial: {kind: cycle-phase}``; any law).

The *baseline* is the spec's fault alone: its initial state, the first
loading segment's constant drive held for as long as it takes, no stress
perturbation and no vibration (the population's ``stress:`` is what the
faults respond to; the cycle is what they do without it).  It is integrated
chunk by chunk (``regime.chunk`` of the drive) until the last
:data:`AGREE` periods between onsets agree to ``tolerance`` relative
(max - min over the last); the transient before is skipped.  A fault that
settles onto steady sliding, or never settles, has no cycle
(:class:`NoCycle`, one line saying which).

Phase p of the cycle is the time since an onset over the period (the
convention of :mod:`triggering.paired`: onset_k + p (onset_{k+1} -
onset_k)); an onset is where the slip rate crosses ``events.on`` times the
drive rate.  The state at phase p (:func:`phase_states`) is not
interpolated: the fault is integrated once more from the state at the
last onset over one period with a breakpoint at every p T, and the
integrator stops there (as it does at the samples of ``trajectory:
{every}``), so each state is the integrator's own, to the spec's rtol.
The system is autonomous (constant drive), so that cycle is the
baseline's next one, shifted to start at t = 0.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

# periods that must agree, and the default tolerance of their agreement
AGREE = 3
TOLERANCE = 1e-4
# where the baseline gives up: onsets, and chunks of the drive
MAX_CYCLES = 500
MAX_CHUNKS = 20_000


class NoCycle(ValueError):
    """The baseline has no limit cycle to take phases of: one line why."""


@dataclass(frozen=True, eq=False)
class LimitCycle:
    """One cycle of the baseline, onset to onset: its ``period_s``, the
    state at its onset ``y_onset`` (the law's state vector; slip and
    load-point displacement as the baseline accumulated them), the
    baseline's time of that onset, how many onsets it took to settle and
    the relative spread of the last :data:`AGREE` periods."""
    period_s: float
    y_onset: np.ndarray
    onset_time_s: float
    onsets: int
    period_spread: float


def baseline(exp, until_drive: float | None = None, until_time: float | None = None):
    """The spec's fault alone under ``loading[0]``'s drive, to ``until_drive``
    or ``until_time``: no stress, vibration, population or clock advance."""
    seg = dataclasses.replace(exp.loading[0], until_drive=until_drive, until_time=until_time,
                              duration=None)
    return dataclasses.replace(exp, loading=(seg,), stress=(), vibration=(), population=None,
                               clock_advance=None, outputs=("events", "summary"),
                               trajectory_every=None)


def _method(exp):
    from ..solvers.methods import method
    m = method(exp.solver.method)
    return m if (m.compiled and m.resumable) else method("rodas")


def limit_cycle(exp, tolerance: float = TOLERANCE) -> LimitCycle:
    """The limit cycle of ``exp``'s fault under its first loading segment
    (see the module's docstring), or :class:`NoCycle`."""
    from ..experiment.schedule import build_schedule
    from ..runner import _solver_options, classify_now
    from ..solvers.base import L_KIND, L_T, L_Y0, ROW_ON, STATUS_WHY, SUCCESS
    from ..solvers.bound import warm_up
    from ..solvers.integration import Integration

    chunk = float(exp.regime.chunk)
    base = baseline(exp, until_drive=chunk * MAX_CHUNKS)
    m = _method(base)
    base = base.with_solver(method=m.name, rtol=base.solver.rtol, atol=base.solver.atol)
    tl = base.timeline
    stops = tl.times_at(np.arange(1, MAX_CHUNKS) * chunk)
    schedule = build_schedule(base, extra_times=stops, timeline=tl)
    warm_up(base.law, m)
    opts = _solver_options(base)
    integ = Integration(base.law, m, schedule.initial_state(base), schedule.table,
                        **{**opts, "store": False})
    n = base.law.n
    seen = 0
    for row in [*schedule.rows_at(stops), len(schedule.table)]:
        integ.advance(row)
        if integ.status != SUCCESS:
            raise NoCycle(f"the fault's run to its limit cycle failed at t = {integ.t:.6g} s: "
                          f"{STATUS_WHY.get(integ.status, integ.status)}")
        log = integ.log[:integ.nlog]
        on = np.flatnonzero(log[:, L_KIND] == ROW_ON)
        if len(on) > AGREE + 1:
            t_on = log[on[-AGREE - 1:], L_T]
            periods = np.diff(t_on)
            spread = float((periods.max() - periods.min()) / periods[-1])
            if spread <= tolerance:
                return LimitCycle(float(periods[-1]), log[on[-1], L_Y0:L_Y0 + n].copy(),
                                  float(t_on[-1]), len(on), spread)
            if len(on) > MAX_CYCLES:
                raise NoCycle(f"the fault's cycle does not settle: after {len(on)} slips the last "
                              f"{AGREE} periods still differ by {spread:.2g} of the period (tolerance "
                              f"{tolerance:g}): irregular slip, no one cycle to take phases of")
        if len(on) == seen:            # a chunk without an onset: has it settled?
            regime = classify_now(integ, base, schedule, True)
            if regime is not None:
                if regime.name in ("steady sliding", "decaying oscillation") and regime.certain:
                    raise NoCycle("the fault slides steadily under this loading: no cycle to take "
                                  f"phases of ({regime.reason})")
                if regime.name == "steady sliding":
                    raise NoCycle(f"the fault starts on steady sliding and stays there ({regime.reason}): "
                                  "give an initial state off it to reach the cycle")
                if regime.name == "stick-slip" and len(on) < 2:
                    raise NoCycle("the fault's cycle never reaches the event threshold events.on: no "
                                  f"onsets to take phases from ({regime.reason}); lower events.on")
        seen = len(on)
    raise NoCycle(f"no limit cycle within {MAX_CHUNKS} regime chunks of the drive ({chunk:g} each, "
                  f"regime.{base.schema.chunk_key}; {len(on)} slips): the periods did not settle")


def phase_states(exp, cycle: LimitCycle, phases) -> np.ndarray:
    """The states (len(phases), n) at ``phases`` (in [0, 1)) of ``cycle``:
    one integration from its onset state over one period, stopping at every
    p T (a breakpoint; merged with another within round-off)."""
    from ..analysis.events import sampled
    from ..experiment.schedule import build_schedule
    from ..runner import _solver_options
    from ..solvers.base import SUCCESS, STATUS_WHY, T_Y0
    from ..solvers.bound import warm_up
    from ..solvers.integration import Integration

    phases = np.asarray(phases, dtype=float)
    period = cycle.period_s
    base = baseline(exp, until_time=period)
    m = _method(base)
    base = base.with_solver(method=m.name, rtol=base.solver.rtol, atol=base.solver.atol)
    times, back = np.unique(phases * period, return_inverse=True)
    inside = times[(times > 0) & (times < period)]
    schedule = build_schedule(base, extra_times=inside, timeline=base.timeline)
    warm_up(base.law, m)
    integ = Integration(base.law, m, cycle.y_onset, schedule.table,
                        **{**_solver_options(base), "store": False})
    integ.advance()
    if integ.status != SUCCESS:
        raise ValueError(f"population.initial: the cycle's states failed at t = {integ.t:.6g} s of "
                         f"{period:.6g} s: {STATUS_WHY.get(integ.status, integ.status)}")
    tr = sampled(integ.log[:integ.nlog], times)
    Y = tr[:, T_Y0:T_Y0 + base.law.n]
    miss = np.abs(tr[:, 0] - times)
    if not (miss <= 1e-9 * period).all():     # a breakpoint merged with another beyond round-off
        k = int(np.argmax(miss))
        raise ValueError(f"population.initial: the state at phase {times[k] / period:.9g} was taken "
                         f"{miss[k]:.3g} s away from it (a breakpoint merged with another)")
    return np.ascontiguousarray(Y[back])


def draw_phases(ini, size: int, seed: int) -> np.ndarray:
    """The seeded phases of ``ini`` (a :class:`.spec.CycleInitial`): regular
    (p_i = lo + (i + 1/2)(hi - lo)/N) or random."""
    rng = np.random.default_rng(seed)
    p = ini.phase.draw(rng, size, regular=ini.spacing == "regular")
    return np.minimum(p, math.nextafter(1.0, 0.0))
