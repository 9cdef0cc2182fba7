"""Run one experiment: schedule, integrate, tabulate."""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from .analysis.events import catalog
from .analysis.regime import (Regime, RegimeCriteria, classify, classify_final, finite_mean,
                              may_decide)
from .experiment.load import load
from .experiment.schedule import build_schedule, build_timeline
from .model.parameters import I_G_OVER_P
from .experiment.spec import Experiment
from .model.stz import event_rate, new_workspace, stz_rates
from .results import RunResult
from .solvers import radau, rodas
from .solvers.bound import integrate_stz, integrate_stz_radau5, pressure_jump, warm_up
from .solvers.radau5 import RADAU5
from .solvers.tableaus import RODAS4, RODAS5P
from .solvers.base import STATUS_NAMES, STATUS_WHY, SUCCESS

TABLEAUS = {"rodas": RODAS4, "rodas4": RODAS4, "rodas5p": RODAS5P, "radau5": RADAU5}
KERNELS = {"radau5": integrate_stz_radau5}      # the others: integrate_stz

TRAJECTORY_COLUMNS = ["time_s", "strain", "shear_stress_MPa", "mu", "chi",
                      "plastic_strain_rate", "plastic_strain", "rho"]


def run(spec: Experiment | str | Path | dict, *, progress=None) -> RunResult:
    """Run an experiment given as an :class:`Experiment`, a path to a YAML
    spec, or a spec mapping.  Returns a :class:`RunResult` with
    ``.events``, ``.trajectory`` (if asked for) and ``.summary``.

    A spec whose outputs are only the regime (and the summary) stops as
    soon as the regime is certain (checked every ``regime.chunk_strain``).

    ``progress``, if given, is called as ``progress(time_s=, end_time_s=,
    strain=, n_events=)`` once before integrating and between chunks of
    the integration: the regime checks, else groups of the schedule's
    intervals (a single-interval run is one chunk)."""
    exp = _as_experiment(spec)
    early = exp.stops_when_classified and exp.solver.method != "scipy-radau"
    chunks = ()
    if early:
        tl = build_timeline(exp)
        strains = np.arange(exp.regime.chunk_strain, tl.final_strain, exp.regime.chunk_strain)
        chunks = tl.times_at(strains)
    schedule = build_schedule(exp, extra_times=chunks)
    warm_up()
    wall = time.perf_counter()
    if exp.solver.method == "scipy-radau":
        out = radau.solve(stz_rates, event_rate, pressure_jump, _y0(exp), schedule.table,
                          **_solver_options(exp))
        regime = None
    else:
        integ = start(exp, schedule)
        regime = _advance(integ, exp, schedule, schedule.rows_at(chunks), progress)
        out = integ.output()
    wall = time.perf_counter() - wall
    return _result(exp, schedule, out, wall, regime)


def start(exp: Experiment, schedule) -> rodas.Integration:
    """A Rodas (or Radau5) integration of ``exp`` on ``schedule``, not yet advanced."""
    m = exp.solver.method
    return rodas.Integration(stz_rates, event_rate, pressure_jump, _y0(exp), schedule.table,
                             kernel=KERNELS.get(m, integrate_stz), tableau=TABLEAUS[m],
                             **_solver_options(exp))


def _y0(exp: Experiment) -> np.ndarray:
    return np.array([exp.initial.mu, exp.initial.chi, 0.0])


def _solver_options(exp: Experiment) -> dict:
    o = exp.solver
    return dict(workspace=new_workspace(), rtol=o.rtol, atol=o.atol_value, max_steps=o.max_steps,
                max_step=o.max_step, first_step=o.first_step, store=exp.wants("trajectory"))


def _advance(integ, exp, schedule, stops, progress=None) -> Regime | None:
    """Advance to the end, or, through ``stops`` (rows), until the regime is
    certain; returns the regime if it was decided on the way."""
    if not stops:
        # progress: stop only where the schedule has a breakpoint anyway, so
        # the integration is the same as in one call
        for row in _progress_rows(schedule) if progress else [None]:
            _tell(progress, integ, schedule)
            integ.advance(row)
        _tell(progress, integ, schedule)
        return None
    constant = schedule.constant_from()
    for row in [*stops, len(schedule.table)]:
        _tell(progress, integ, schedule)
        integ.advance(row)
        if integ.done:
            _tell(progress, integ, schedule)
            return None
        regime = classify_now(integ, exp, schedule, bool(constant[min(row, len(constant) - 1)]))
        if regime is not None and regime.certain:
            return regime
    return None


def _progress_rows(schedule, n: int = 100) -> list[int]:
    """Ends of at most ``n`` groups of intervals, evenly spread in time."""
    tb = schedule.table
    rows = schedule.rows_at(np.linspace(tb.t_edges[0], tb.t_edges[-1], n + 1)[1:-1])
    return sorted({r for r in rows if 0 < r < len(tb)} | {len(tb)})


def _tell(progress, integ, schedule) -> None:
    if progress is not None:
        from .solvers.rodas import L_KIND, ROW_ON
        progress(time_s=float(integ.t), end_time_s=float(schedule.timeline.t_end),
                 strain=float(schedule.strain_at(integ.t)),
                 n_events=int(np.count_nonzero(integ.log[:integ.nlog, L_KIND] == ROW_ON)))


def _regime_inputs(exp, schedule, t, y, in_event) -> dict:
    """What the regime test needs of the state at time t besides the log:
    how far the plastic strain rate is from the imposed one, how fast the
    stress still moves, whether a slip is under way."""
    t = float(t)
    k = int(schedule.table.interval_of(t))
    P = schedule.table.P[k]
    gdot = float(schedule.timeline.rate_at(t, ends=True))
    ratio = event_rate(t, y, P, schedule.table.F[k]) / gdot if gdot > 0 else math.inf
    r = exp.regime
    # Python floats: comparisons of numpy scalars cost a microsecond each
    return dict(rate_ratio=ratio, in_event=bool(in_event),
                stress_rate=float(P[I_G_OVER_P]) * abs(1.0 - ratio) / max(abs(float(y[0])), 1e-300),
                criteria=RegimeCriteria(r.cycles, r.spread, r.settle))


def _regime_at(events, extrema, kw, *, forcing_constant, final=False):
    """The regime test on the events and stress extrema of a log
    (:func:`~triggering.analysis.events.catalog`) and the state ``kw``
    (:func:`_regime_inputs`).  ``final``: a best guess if no test holds
    (the end of a run)."""
    regime = classify(events, extrema, forcing_constant=forcing_constant, **kw)
    if regime is None and final:
        regime = classify_final(events, extrema, **kw)
    return regime


def _may_decide(log, kw) -> bool:
    """:func:`~triggering.analysis.regime.may_decide` on the counts of onset
    and extremum rows in ``log``."""
    from .solvers.rodas import L_KIND, ROW_EXT_DOWN, ROW_EXT_UP, ROW_ON
    kind = log[:, L_KIND]
    return may_decide(int(np.count_nonzero(kind == ROW_ON)),
                      int(np.count_nonzero((kind == ROW_EXT_UP) | (kind == ROW_EXT_DOWN))), **kw)


def classify_now(integ, exp, schedule, forcing_constant: bool) -> Regime | None:
    """The regime of an integration at its current point (None: undecided)."""
    from .solvers.rodas import K_IN_EVENT
    log = integ.log[:integ.nlog]
    kw = _regime_inputs(exp, schedule, integ.t, integ.y, integ.carry[K_IN_EVENT] != 0.0)
    if not _may_decide(log, kw):
        return None
    events, extrema = catalog(log, schedule.strain_at, schedule.pressure_at, exp.events.min_duration)
    return _regime_at(events, extrema, kw, forcing_constant=forcing_constant)


def _result(exp, schedule, out, wall, regime) -> RunResult:
    events, extrema = catalog(out.log, schedule.strain_at, schedule.pressure_at, exp.events.min_duration)
    trajectory = None
    if out.trajectory is not None:
        import pandas as pd     # here: runs without a trajectory (sweeps, regime only) never load it
        tr = out.trajectory
        t = tr[:, 0]
        trajectory = pd.DataFrame({
            "time_s": t, "strain": schedule.strain_at(t),
            "shear_stress_MPa": tr[:, 1] * schedule.pressure_at(t), "mu": tr[:, 1], "chi": tr[:, 2],
            "plastic_strain_rate": tr[:, 4], "plastic_strain": tr[:, 3],
            "rho": schedule.rho_at(t),
        }, columns=TRAJECTORY_COLUMNS)
    final_strain = float(schedule.strain_at(out.t_reached))
    if regime is None:
        in_event = len(events["end_time_s"]) > 0 and not np.isfinite(events["end_time_s"][-1])
        # a run that reached its end is judged like a chunk end with nothing left to change
        kw = _regime_inputs(exp, schedule, out.t_reached, out.y_reached, in_event)
        regime = _regime_at(events, extrema, kw, forcing_constant=out.status == SUCCESS, final=True)
        stopped_early = False
    else:
        stopped_early = out.status == SUCCESS and final_strain < schedule.timeline.final_strain
    message = "integrated to the final strain"
    if stopped_early:
        message = f"stopped at strain {final_strain:.6g}: the regime is certain ({regime.reason})"
    if out.status != SUCCESS:
        t, y = out.t_reached, out.y_reached
        message = (f"{STATUS_WHY[out.status]}: stopped at t = {t:.9g} s (strain "
                   f"{final_strain:.6g} of {schedule.timeline.final_strain:.6g}), state mu = "
                   f"{y[0]:.6g}, chi = {y[1]:.6g}, plastic strain = {y[2]:.6g}, after "
                   f"{out.stats['steps_accepted']} accepted steps")
    summary = {
        "name": exp.name,
        "status": STATUS_NAMES[out.status],
        "message": message,
        "n_events": int(len(events["event"])),
        **regime.as_dict(),
        "final_time_s": out.t_reached,
        "final_strain": final_strain,
        "final_state": {"mu": float(out.y_reached[0]), "chi": float(out.y_reached[1]),
                        "plastic_strain": float(out.y_reached[2])},
        "mean_recurrence_s": _mean(events["recurrence_s"]),
        "mean_stress_drop_MPa": _mean(events["stress_drop_MPa"]),
        "solver": {"method": exp.solver.method, "rtol": exp.solver.rtol,
                   "atol": exp.solver.atol_value, **out.stats, "wall_time_s": wall,
                   "status": STATUS_NAMES[out.status], "message": message},
    }
    return RunResult(experiment=exp, event_columns=events, trajectory=trajectory, summary=summary)


def _mean(x: np.ndarray) -> float | None:
    """:func:`~triggering.analysis.regime.finite_mean`, None for no value (JSON null)."""
    m = finite_mean(x)
    return None if math.isnan(m) else m


def _as_experiment(spec) -> Experiment:
    if isinstance(spec, Experiment):
        return spec
    if isinstance(spec, dict):
        from .experiment.load import from_dict
        return from_dict(spec)
    return load(spec)
