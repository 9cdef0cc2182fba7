"""Run one experiment: schedule, integrate, tabulate."""
from __future__ import annotations

import dataclasses
import functools
import math
import time
from pathlib import Path

import numpy as np

from .analysis.events import compile_catalog_pass, sampled, tally
from .analysis.regime import Regime, RegimeCriteria, classify, classify_final, may_decide
from .analysis.scan import ST_MEAN_DROP, ST_MEAN_RECURRENCE
from .experiment.given import experiment
from .experiment.schedule import build_schedule
from .experiment.spec import Experiment
from .results import RunResult
from .seismicity.spec import SeismicityExperiment
from .solvers import radau
from .solvers.base import (INTERRUPTED, K_IN_EVENT, K_N_ON, L_KIND, ROW_EXT_DOWN, ROW_EXT_UP,
                           ROW_ON, STATUS_NAMES, STATUS_WHY, SUCCESS, T_Y0)
from .solvers.bound import compile_ahead, compiling_ahead, warm_up
from .solvers.calls import FN_OBS, observe
from .solvers.integration import Integration
from .solvers.methods import method


class UnstableFixedPoint(UserWarning):
    """A run that reports steady sliding on a fixed point that is unstable."""


def run(spec: Experiment | str | Path | dict, *, progress=None) -> RunResult:
    """Run an experiment given as an :class:`Experiment`, a path to a YAML
    spec, or a spec mapping.  Returns a :class:`RunResult` with
    ``.events``, ``.trajectory`` (if asked for) and ``.summary``.

    A spec whose outputs are only the regime (and the summary) stops as
    soon as the regime is certain (checked every ``regime.chunk`` of the drive).

    ``progress``, if given, is called as ``progress(time_s=, end_time_s=,
    strain=, n_events=)`` before integrating, every 0.2 s while the kernel
    runs (from a second thread) and at the end; a Ctrl-C then stops the
    kernel at its next step (KeyboardInterrupt).

    A ``model: seismicity-rate`` spec integrates no law: its result is a
    :class:`~triggering.seismicity.run.SeismicityRateResult`; a spec with a
    ``population:`` block, a :class:`~triggering.population.run.PopulationResult`."""
    exp = spec if isinstance(spec, (Experiment, SeismicityExperiment)) else _as_experiment(spec)
    if isinstance(exp, SeismicityExperiment):     # a rate from the stress history: nothing to integrate
        from .seismicity.run import run_seismicity_rate
        return run_seismicity_rate(exp)
    if exp.population is not None:
        from .population.run import run_population
        return run_population(exp)
    m = method(exp.solver.method)
    compile_ahead(m)            # a cold kernel: compiled by a child on the second core from here
    early = exp.stops_when_classified and m.resumable
    chunks = ()
    tl = exp.timeline
    samples = _sample_times(exp, tl.t_end)
    # samples read on the steps' continuous extension (DOP853's order 7), or
    # each a breakpoint the steps end on (docs/choices.md)
    dense = samples is not None and m.dense_samples
    if early:
        strains = np.arange(exp.regime.chunk, tl.final_strain, exp.regime.chunk)
        chunks = tl.times_at(strains)
    # samples come with a trajectory, chunks only without (the run stops early)
    schedule = build_schedule(exp, extra_times=chunks if samples is None else () if dense else samples,
                              timeline=tl)
    if m.compiled:
        if compiling_ahead(m):
            compile_catalog_pass()      # what this process needs after the kernel, compiled meanwhile
        warm_up(exp.law, m)
    wall = time.perf_counter()
    if not m.resumable:
        out = radau.solve(exp.law, schedule.initial_state(exp), schedule.table, **_solver_options(exp))
        regime = None
    else:
        integ = start(exp, schedule, samples if dense else None)
        regime = _advance(integ, exp, schedule, schedule.rows_at(chunks) if early else [], progress)
        out = integ.output()
    wall = time.perf_counter() - wall
    if samples is not None and not dense:
        if out.t_reached < samples[-1]:          # stopped short: the samples it reached
            samples = samples[samples <= out.t_reached]
        out.trajectory = sampled(out.log, samples)
    return _result(exp, schedule, out, wall, regime)


def _sample_times(exp: Experiment, t_end: float) -> np.ndarray | None:
    """t = 0, dt, 2 dt, ... up to the end, for ``trajectory: {every: dt}``
    (read-only: shared by the runs of one (dt, t_end))."""
    if exp.trajectory_every is None or not exp.wants("trajectory"):
        return None
    return _samples_of(float(exp.trajectory_every), float(t_end))


@functools.lru_cache(maxsize=64)
def _samples_of(dt: float, t_end: float) -> np.ndarray:
    k = np.arange(0, math.floor(t_end / dt * (1 + 1e-12)) + 1)
    s = np.minimum(k * dt, t_end)
    s.flags.writeable = False
    return s


def start(exp: Experiment, schedule, samples=None) -> Integration:
    """An integration of ``exp`` on ``schedule`` with its compiled method
    (Rodas, Radau5), not yet advanced; ``samples``: the trajectory's sample
    times, read on the dense output (:class:`Integration`)."""
    return Integration(exp.law, method(exp.solver.method), schedule.initial_state(exp), schedule.table,
                       samples=samples, **_solver_options(exp))


def _solver_options(exp: Experiment) -> dict:
    """Tolerances (the absolute one scaled per unknown by the law), budget, storage."""
    o = exp.solver
    every_step = exp.wants("trajectory") and exp.trajectory_every is None
    return dict(rtol=o.rtol, atol=o.atol_value * exp.law.atol_scale(exp), max_steps=o.max_steps,
                max_step=o.max_step, first_step=o.first_step, store=every_step)


def _advance(integ, exp, schedule, stops, progress=None) -> Regime | None:
    """Advance to the end, or, through ``stops`` (rows), until the regime is
    certain; returns the regime if it was decided on the way.  With
    ``progress``, a thread reports the kernel's progress while it runs and
    stops it at once on Ctrl-C (:class:`~triggering.solvers.watch.Watch`;
    the integration is the same, watched or not)."""
    if progress is None:
        return _advance_through(integ, exp, schedule, stops)
    from .solvers.watch import Watch

    t_end = float(schedule.timeline.t_end)

    def tell(t, n_onsets):
        progress(time_s=t, end_time_s=t_end, strain=float(schedule.strain_at(t)), n_events=n_onsets)

    # the onsets so far: counted by the kernel as it logs them (carry[K_N_ON])
    tell(float(integ.t), int(integ.carry[K_N_ON]))
    with Watch(integ, tell):
        regime = _advance_through(integ, exp, schedule, stops)
    if integ.status == INTERRUPTED:
        raise KeyboardInterrupt
    tell(float(integ.t), int(integ.carry[K_N_ON]))
    return regime


def _advance_through(integ, exp, schedule, stops) -> Regime | None:
    if not stops:
        integ.advance()
        return None
    constant = schedule.constant_from()
    for row in [*stops, len(schedule.table)]:
        integ.advance(row)
        if integ.done:
            return None
        regime = classify_now(integ, exp, schedule, bool(constant[min(row, len(constant) - 1)]))
        if regime is not None and regime.certain:
            return regime
    return None


@functools.lru_cache(maxsize=64)
def _criteria(r) -> RegimeCriteria:
    """The regime test's criteria of a spec's ``regime`` options."""
    return RegimeCriteria(r.cycles, r.spread, r.settle)


def _regime_inputs(exp, schedule, t, y, in_event, criteria=None) -> dict:
    """What the regime test needs of the state at time t besides the log:
    how far the slip rate is from the drive rate, how fast the stress still
    moves (d ln mu per unit drive), whether a slip is under way."""
    t = float(t)
    tb = schedule.table
    k = tb.interval_of(t)
    P = tb.P[k]
    law = exp.law
    gdot = schedule.timeline.rate_at(t, ends=True)
    ratio = observe(law.callbacks.addresses[FN_OBS], t, y, P, tb.F[k]) / gdot if gdot > 0 else math.inf
    # Python floats: comparisons of numpy scalars cost a microsecond each
    return dict(rate_ratio=ratio, in_event=bool(in_event),
                stress_rate=float(P[law.elastic_index]) * abs(1.0 - ratio) / max(abs(float(y[0])), 1e-300),
                criteria=criteria if criteria is not None else _criteria(exp.regime))


def _regime_at(events, extrema, stats, kw, *, forcing_constant, final=False):
    """The regime test on the events, stress extrema and statistics of a log
    (:func:`~triggering.analysis.events.tally`) and the state ``kw``
    (:func:`_regime_inputs`).  ``final``: a best guess if no test holds
    (the end of a run)."""
    regime = classify(events, extrema, forcing_constant=forcing_constant, stats=stats, **kw)
    if regime is None and final:
        regime = classify_final(events, extrema, undecided=True, stats=stats, **kw)
    return regime


def qualified(regime: Regime | None, exp: Experiment, y, strain: float) -> Regime | None:
    """What the regime test cannot see: a fixed point that holds only
    because nothing perturbs it, or no plastic flow at all.  A spring-slider
    below K_c (rate and state, ``rsf:kc``) started at steady state stays on
    its unstable fixed point: "steady sliding", not certain, with a
    warning.  STZ gouge whose plastic strain is below ``settle`` of the
    imposed strain is loaded elastically: "elastic loading", not certain
    (a longer drive, or a lower pressure, yields).  ``y``: the state at
    ``strain``, the drive reached."""
    if regime is None or regime.name != "steady sliding":
        return regime
    if exp.model == "rate-and-state":
        kc = _rate_state().critical_stiffness(exp.material, exp.pressure)
        if kc > 0 and exp.spring.stiffness < kc:
            why = (f"an unstable fixed point: K = {exp.spring.stiffness:.4g} < K_c = {kc:.4g} MPa/m; "
                   "started at steady state, nothing perturbs it (any perturbation grows into stick-slip)")
            return dataclasses.replace(regime, certain=False, reason=why)
    elif exp.model == "stz" and regime.n_events == 0:
        plastic = float(y[2])
        if strain > 0 and abs(plastic) < exp.regime.settle * strain:
            why = (f"no plastic flow: plastic strain {plastic:.3g} of the imposed {strain:.3g} "
                   "(the stress still rises elastically)")
            return dataclasses.replace(regime, name="elastic loading", certain=False, reason=why)
    return regime


@functools.cache
def _rate_state():
    """:mod:`triggering.model.rate_state`, imported on first use (an STZ
    run never needs it) and then kept (an import in a function costs at
    every call)."""
    from .model import rate_state
    return rate_state


def _may_decide(log, kw) -> bool:
    """:func:`~triggering.analysis.regime.may_decide` on the counts of onset
    and extremum rows in ``log``."""
    kind = log[:, L_KIND]
    return may_decide(int(np.count_nonzero(kind == ROW_ON)),
                      int(np.count_nonzero((kind == ROW_EXT_UP) | (kind == ROW_EXT_DOWN))), **kw)


def classify_now(integ, exp, schedule, forcing_constant: bool) -> Regime | None:
    """The regime of an integration at its current point (None: undecided)."""
    log = integ.log[:integ.nlog]
    kw = _regime_inputs(exp, schedule, integ.t, integ.y, integ.carry[K_IN_EVENT] != 0.0)
    if not _may_decide(log, kw):
        return None
    regime = _regime_at(*tally(log, exp.law, schedule.timeline, exp.events.min_duration, kw["criteria"],
                               _row_pressure(schedule)), kw, forcing_constant=forcing_constant)
    return qualified(regime, exp, integ.y, float(schedule.strain_at(integ.t)))


def _row_pressure(schedule):
    """The schedule's ``pressure_at`` where the timeline alone does not give
    a log row's pressure: a normal stress perturbation, or a state jump
    (whose second row at one time is after it); None otherwise."""
    if schedule.jumps or "normal" in schedule.stress_components:
        return schedule.pressure_at
    return None


def _result(exp, schedule, out, wall, regime) -> RunResult:
    law = exp.law
    criteria = _criteria(exp.regime)
    events, extrema, stats = tally(out.log, law, schedule.timeline, exp.events.min_duration,
                                   criteria, _row_pressure(schedule))
    trajectory = None
    if out.trajectory is not None:
        tr = out.trajectory
        trajectory = law.trajectory(tr[:, 0], tr[:, T_Y0:T_Y0 + law.n], tr[:, T_Y0 + law.n], schedule,
                                    exp)
        trajectory.update(schedule.stress_columns(tr[:, 0]))
    final_strain = float(schedule.strain_at(out.t_reached))
    drive = law.drive.replace("_", " ").removesuffix(" m")
    if regime is None:
        end = events["end_time_s"]
        in_event = len(end) > 0 and not math.isfinite(end[-1])
        # a run that reached its end is judged like a chunk end with nothing left to change
        kw = _regime_inputs(exp, schedule, out.t_reached, out.y_reached, in_event, criteria)
        regime = _regime_at(events, extrema, stats, kw, forcing_constant=out.status == SUCCESS,
                            final=True)
        stopped_early = False
    else:
        stopped_early = out.status == SUCCESS and final_strain < schedule.timeline.final_strain
    regime = qualified(regime, exp, out.y_reached, final_strain)
    if regime is not None and not regime.certain and regime.reason.startswith("an unstable fixed point"):
        import warnings
        warnings.warn(f"{exp.name}: steady sliding on {regime.reason}", UnstableFixedPoint, stacklevel=3)
    message = f"integrated to the final {drive}"
    if stopped_early:
        message = f"stopped at {drive} {final_strain:.6g}: the regime is certain ({regime.reason})"
    if out.status != SUCCESS:
        t, y = out.t_reached, out.y_reached
        message = (f"{STATUS_WHY[out.status]}: stopped at t = {t:.9g} s ({drive} "
                   f"{final_strain:.6g} of {schedule.timeline.final_strain:.6g}), state "
                   f"{law.describe_state(y, exp)}, after {out.stats['steps_accepted']} accepted steps")
    summary = {
        "name": exp.name,
        "status": STATUS_NAMES[out.status],
        "message": message,
        "n_events": int(len(events["event"])),
        **regime.as_dict(),
        "model": law.name,
        "final_time_s": out.t_reached,
        f"final_{law.drive}": final_strain,
        "final_state": law.final_state(out.y_reached, exp),
        "mean_recurrence_s": _none_if_nan(stats[ST_MEAN_RECURRENCE]),
        "mean_stress_drop_MPa": _none_if_nan(stats[ST_MEAN_DROP]),
        "solver": {"method": exp.solver.method, "rtol": exp.solver.rtol,
                   "atol": exp.solver.atol_value, **out.stats, "wall_time_s": wall,
                   "status": STATUS_NAMES[out.status], "message": message},
    }
    return RunResult(experiment=exp, event_columns=events, trajectory_columns=trajectory,
                     summary=summary)


def _none_if_nan(x: float) -> float | None:
    """A mean of no value as None (JSON null)."""
    return None if math.isnan(x) else x


def _as_experiment(spec) -> Experiment:
    return experiment(spec)
