"""Paired runs: how much earlier a fault slips because it was shaken.

A baseline (the experiment as specified) and, for each pulse phase and
amplitude, a perturbed run with one more pulse starting at that phase of a
chosen stick-slip cycle.  The pulse phase is the time since the cycle's
event over the cycle's length: a pulse "at 0.8 of cycle 3" starts at
onset_3 + 0.8 (onset_4 - onset_3) of the baseline (Gomberg, Beeler,
Blanpied & Bodin, J. Geophys. Res. 103, 24411 (1998), for the
clock-advance-versus-phase curve of a spring-slider).

Clock advance of the k-th event after the pulse = its onset time in the
baseline minus its onset time when perturbed: positive when the shaking
brings the slip earlier.  It is also given over the mean recurrence of the
baseline (events after the first).  The first event after the pulse is
*triggered* if it starts while the pulse lasts; its lag is its onset minus
the pulse start.

Branching: the baseline is integrated once more with a breakpoint at every
pulse start, and each perturbed run continues from a copy of its state
there (:meth:`triggering.solvers.integration.Integration.branch`), so the common
prefix is computed once; each perturbed run stops a mean recurrence after
the baseline's ``events_after``-th event past the pulse.  ``branch=False``
runs every perturbed experiment from t = 0 instead (the check).
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .analysis.events import event_table
from .experiment.schedule import build_schedule
from .experiment.spec import ClockAdvance, Experiment, Pulse
from .solvers.base import STATUS_NAMES, SUCCESS

CLOCK_COLUMNS = ["phase", "rho", "cycle", "pulse_start_s", "pulse_start_strain", "pulse_end_s",
                 "event_after", "baseline_onset_s", "perturbed_onset_s", "clock_advance_s",
                 "clock_advance_norm", "lag_s", "triggered", "baseline_peak_stress_MPa",
                 "perturbed_peak_stress_MPa", "status"]


@dataclass
class ClockAdvanceResult:
    table: pd.DataFrame            # one row per (phase, rho, event after the pulse)
    baseline_events: pd.DataFrame
    summary: dict
    experiment: Experiment | None = None

    @property
    def ok(self) -> bool:
        return bool((self.table.status == "success").all())

    OUTPUT_NAMES = ("clock_advance.parquet", "clock_advance.csv", "events.csv", "summary.json",
                    "spec.yaml")

    def write(self, outdir) -> list:
        """clock_advance.parquet/.csv, the baseline's events.csv,
        summary.json and the spec as run: the folder's "run" result, as
        :meth:`triggering.results.RunResult.write` writes it."""
        import json

        import yaml

        from .analysis.statistics import write_table
        from .experiment.spec import to_dict
        from .outdir import publish
        from .results import RUN_CLEARS, RUN_SLOT

        with publish(outdir, RUN_SLOT, clears=RUN_CLEARS) as st:
            write_table(self.table, st.file("clock_advance.parquet").with_suffix(""))
            st.file("clock_advance.csv")
            self.baseline_events.to_csv(st.file("events.csv"), index=False)
            st.file("summary.json").write_text(json.dumps(self.summary, indent=2) + "\n")
            st.file("spec.yaml").write_text(yaml.safe_dump(to_dict(self.experiment), sort_keys=False))
        return [st.final_path(n) for n in st.names]


def _pulse_at(p: Pulse, t0: float, rho: float) -> Pulse:
    """The clock-advance pulse starting at t0 with peak rho."""
    fields = dict(start_time=t0, start_strain=None, end_time=None, end_strain=None, rho=rho)
    if p.kind == "gaussian":
        fields = dict(center_time=t0 + 8.0 * p.sigma, center_strain=None, rho=rho)
    return dataclasses.replace(p, **fields)


def _pulse_end(p: Pulse, t0: float) -> float:
    return t0 + (16.0 * p.sigma if p.kind == "gaussian" else p.duration)


def _with_pulse(exp: Experiment, pulse: Pulse) -> Experiment:
    return dataclasses.replace(exp, vibration=(*exp.vibration, pulse), outputs=("events", "summary"))


def _events(integ, schedule, exp) -> pd.DataFrame:
    return event_table(integ.log[:integ.nlog], exp.law, schedule.strain_at, schedule.pressure_at,
                       exp.events.min_duration)


def clock_advance(exp: Experiment, ca: ClockAdvance | None = None, *, branch: bool = True) -> ClockAdvanceResult:
    """Run the clock-advance experiment ``ca`` (default: ``exp.clock_advance``)."""
    from .runner import start
    from .solvers.bound import warm_up

    ca = ca or exp.clock_advance
    base = dataclasses.replace(exp, outputs=("events", "summary"), clock_advance=None)
    from .solvers.methods import method
    warm_up(exp.law, method(exp.solver.method))
    wall = time.perf_counter()
    steps = 0

    # the baseline: where the cycles are
    sched0 = build_schedule(base)
    run0 = start(base, sched0)
    run0.advance()
    steps += run0.stats[0]
    ev0 = _events(run0, sched0, base)
    k = ca.cycle
    need = k + ca.events_after + 1
    if len(ev0) < need:
        raise ValueError(f"clock_advance.cycle: the baseline has {len(ev0)} slip events; cycle {k} "
                         f"with {ca.events_after} events after the pulse needs {need}")
    onsets = ev0.onset_time_s.to_numpy()
    t_cycle = onsets[k] - onsets[k - 1]
    # recurrences of the cycles: from the third event on (the second's runs from the yield)
    mean_rec = float(np.nanmean(ev0.recurrence_s.to_numpy()[2:]))
    starts = {phi: float(onsets[k - 1] + phi * t_cycle) for phi in ca.phases}
    t_stop = min(float(onsets[k - 1 + ca.events_after + 1] + mean_rec), sched0.timeline.t_end)
    cuts = sorted(set(starts.values())) + [t_stop]
    rhos = ca.rhos or (ca.pulse.rho,)

    perturbed = {}
    if branch:
        sched_b = build_schedule(base, extra_times=cuts)
        run_b = start(base, sched_b)
        for phi in sorted(ca.phases, key=starts.get):
            run_b.advance(sched_b.row_at(starts[phi]))
            for rho in rhos:
                pexp = _with_pulse(base, _pulse_at(ca.pulse, starts[phi], rho))
                sched_p = build_schedule(pexp, extra_times=cuts)
                br = run_b.branch().with_table(sched_p.table)
                br.advance(sched_p.row_at(t_stop))
                steps += br.stats[0] - run_b.stats[0]
                perturbed[phi, rho] = (_events(br, sched_p, pexp), br.status)
        run_b.advance(sched_b.row_at(t_stop))
        steps += run_b.stats[0]
        ev_base = _events(run_b, sched_b, base)
    else:
        ev_base = ev0
        for phi in ca.phases:
            for rho in rhos:
                pexp = _with_pulse(base, _pulse_at(ca.pulse, starts[phi], rho))
                sched_p = build_schedule(pexp)
                run_p = start(pexp, sched_p)
                run_p.advance()
                steps += run_p.stats[0]
                perturbed[phi, rho] = (_events(run_p, sched_p, pexp), run_p.status)

    rows = []
    tl = sched0.timeline
    for (phi, rho), (ev_p, status) in perturbed.items():
        t0 = starts[phi]
        t1 = _pulse_end(ca.pulse, t0)
        b = ev_base[ev_base.onset_time_s > t0].iloc[:ca.events_after]
        p = ev_p[ev_p.onset_time_s > t0].iloc[:ca.events_after]
        lag = float(p.onset_time_s.iloc[0] - t0) if len(p) else np.nan
        for j in range(ca.events_after):
            tb = float(b.onset_time_s.iloc[j]) if j < len(b) else np.nan
            tp = float(p.onset_time_s.iloc[j]) if j < len(p) else np.nan
            rows.append({
                "phase": phi, "rho": rho, "cycle": k, "pulse_start_s": t0,
                "pulse_start_strain": float(tl.strain_at(t0)), "pulse_end_s": t1,
                "event_after": j + 1, "baseline_onset_s": tb, "perturbed_onset_s": tp,
                "clock_advance_s": tb - tp, "clock_advance_norm": (tb - tp) / mean_rec,
                "lag_s": lag, "triggered": bool(np.isfinite(lag) and t0 + lag <= t1),
                "baseline_peak_stress_MPa": float(b.peak_stress_MPa.iloc[j]) if j < len(b) else np.nan,
                "perturbed_peak_stress_MPa": float(p.peak_stress_MPa.iloc[j]) if j < len(p) else np.nan,
                "status": STATUS_NAMES[status] if status != SUCCESS or j < len(p) else "too few events",
            })
    table = pd.DataFrame(rows, columns=CLOCK_COLUMNS).sort_values(
        ["rho", "phase", "event_after"], ignore_index=True)
    summary = {"name": exp.name, "cycle": k, "cycle_length_s": float(t_cycle),
               "mean_recurrence_s": mean_rec, "n_points": len(perturbed), "branched": branch,
               "steps_accepted": int(steps), "wall_time_s": time.perf_counter() - wall}
    return ClockAdvanceResult(table, ev_base, summary, exp)
