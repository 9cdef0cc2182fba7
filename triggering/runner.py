"""Run one experiment: schedule, integrate, tabulate."""
from __future__ import annotations

import functools
import time
from pathlib import Path

import numpy as np
import pandas as pd

from .analysis.events import event_table
from .experiment.load import load
from .experiment.schedule import build_schedule
from .experiment.spec import Experiment
from .model.stz import event_rate, new_workspace, stz_rates
from .results import RunResult
from .solvers import radau, rodas
from .solvers.bound import integrate_stz, pressure_jump, warm_up
from .solvers.tableaus import RODAS4, RODAS5P
from .solvers.base import STATUS_NAMES, STATUS_WHY, SUCCESS

BACKENDS = {
    "rodas": functools.partial(rodas.solve, kernel=integrate_stz, tableau=RODAS4),
    "rodas4": functools.partial(rodas.solve, kernel=integrate_stz, tableau=RODAS4),
    "rodas5p": functools.partial(rodas.solve, kernel=integrate_stz, tableau=RODAS5P),
    "scipy-radau": radau.solve,
}

TRAJECTORY_COLUMNS = ["time_s", "strain", "shear_stress_MPa", "mu", "chi",
                      "plastic_strain_rate", "plastic_strain", "rho"]


def run(spec: Experiment | str | Path | dict) -> RunResult:
    """Run an experiment given as an :class:`Experiment`, a path to a YAML
    spec, or a spec mapping.  Returns a :class:`RunResult` with
    ``.events``, ``.trajectory`` (if asked for) and ``.summary``."""
    exp = _as_experiment(spec)
    schedule = build_schedule(exp)
    opts = exp.solver
    y0 = np.array([exp.initial.mu, exp.initial.chi, 0.0])
    backend = BACKENDS[opts.method]
    warm_up()
    wall = time.perf_counter()
    out = backend(stz_rates, event_rate, pressure_jump, y0, schedule.table,
                  workspace=new_workspace(), rtol=opts.rtol,
                  atol=opts.atol_value, max_steps=opts.max_steps, max_step=opts.max_step,
                  first_step=opts.first_step, store=exp.wants("trajectory"))
    wall = time.perf_counter() - wall

    events = event_table(out.log, schedule.strain_at, schedule.pressure_at)
    trajectory = None
    if out.trajectory is not None:
        tr = out.trajectory
        t = tr[:, 0]
        trajectory = pd.DataFrame({
            "time_s": t, "strain": schedule.strain_at(t),
            "shear_stress_MPa": tr[:, 1] * schedule.pressure_at(t), "mu": tr[:, 1], "chi": tr[:, 2],
            "plastic_strain_rate": tr[:, 4], "plastic_strain": tr[:, 3],
            "rho": schedule.rho_at(t),
        }, columns=TRAJECTORY_COLUMNS)

    message = "integrated to the final strain"
    if out.status != SUCCESS:
        t, y = out.t_reached, out.y_reached
        message = (f"{STATUS_WHY[out.status]}: stopped at t = {t:.9g} s (strain "
                   f"{float(schedule.strain_at(t)):.6g} of {schedule.timeline.final_strain:.6g}), state mu = "
                   f"{y[0]:.6g}, chi = {y[1]:.6g}, plastic strain = {y[2]:.6g}, after "
                   f"{out.stats['steps_accepted']} accepted steps")
    summary = {
        "name": exp.name,
        "status": STATUS_NAMES[out.status],
        "message": message,
        "n_events": int(len(events)),
        "final_time_s": out.t_reached,
        "final_strain": float(schedule.strain_at(out.t_reached)),
        "final_state": {"mu": float(out.y_reached[0]), "chi": float(out.y_reached[1]),
                        "plastic_strain": float(out.y_reached[2])},
        "mean_recurrence_s": _mean(events["recurrence_s"]),
        "mean_stress_drop_MPa": _mean(events["stress_drop_MPa"]),
        "solver": {"method": opts.method, "rtol": opts.rtol, "atol": opts.atol_value,
                   **out.stats, "wall_time_s": wall, "status": STATUS_NAMES[out.status],
                   "message": message},
    }
    return RunResult(experiment=exp, events=events, trajectory=trajectory, summary=summary)


def _mean(s: pd.Series) -> float | None:
    s = s.dropna()
    return float(s.mean()) if len(s) else None


def _as_experiment(spec) -> Experiment:
    if isinstance(spec, Experiment):
        return spec
    if isinstance(spec, dict):
        from .experiment.load import from_dict
        return from_dict(spec)
    return load(spec)
