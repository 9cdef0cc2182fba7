"""Paired runs: how much earlier a fault slips because it was shaken.

A baseline (the experiment as specified) and, for each pulse phase and
amplitude, a perturbed run with one more pulse starting at that phase of a
chosen stick-slip cycle.  The pulse is one mechanism: vibration (rho, the
paper's acoustic fluidization; STZ) or a shear or normal stress
perturbation (either law; a ``step`` is the static stress change, the
transients the dynamic stress of a passing wave).  The pulse phase is the time since the cycle's
event over the cycle's length: a pulse "at 0.8 of cycle 3" starts at
onset_3 + 0.8 (onset_4 - onset_3) of the baseline (Gomberg, Beeler,
Blanpied & Bodin, J. Geophys. Res. 103, 24411 (1998), for the
clock-advance-versus-phase curve of a spring-slider).

Clock advance of the k-th event after the pulse = its onset time in the
baseline minus its onset time when perturbed: positive when the shaking
brings the slip earlier.  It is also given over the mean recurrence of the
baseline (events after the first).  The first event after the pulse is
*triggered* if it starts while the pulse lasts (for a step: at the step
itself) and earlier than the baseline's first event after the pulse start
by more than ``time_resolution_s``: the longer of the two solver steps
that end at these onsets (an onset is known to within its step).
``baseline_in_window`` says the baseline itself slips while the pulse
lasts (a pulse there cannot bring much earlier what happens anyway).  Its
lag is its onset minus the pulse start.

Threshold (:func:`thresholds`): at each phase, the smallest amplitude that
triggers, by bisection on branched runs that stop at the pulse's end.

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

from .analysis.events import as_frame, event_columns
from .experiment.schedule import GAUSS_CUT, build_schedule
from .experiment.spec import ClockAdvance, Experiment, Pulse
from .solvers.base import L_T, STATUS_NAMES, SUCCESS

CLOCK_COLUMNS = ["mechanism", "kind", "phase", "amplitude", "rho", "cycle", "pulse_start_s",
                 "pulse_start_strain", "pulse_end_s",
                 "event_after", "baseline_onset_s", "perturbed_onset_s", "clock_advance_s",
                 "clock_advance_norm", "lag_s", "baseline_in_window", "time_resolution_s", "triggered",
                 "baseline_peak_stress_MPa",
                 "perturbed_peak_stress_MPa", "status"]


THRESHOLD_COLUMNS = ["mechanism", "kind", "phase", "pulse_start_s", "threshold", "unit",
                     "lower", "upper", "runs", "status"]


@dataclass
class ClockAdvanceResult:
    table: pd.DataFrame            # one row per (phase, amplitude, event after the pulse)
    baseline_events: pd.DataFrame
    summary: dict
    experiment: Experiment | None = None
    threshold: pd.DataFrame | None = None     # one row per phase, if asked for

    @property
    def ok(self) -> bool:
        return bool((self.table.status == "success").all())

    OUTPUT_NAMES = ("clock_advance.parquet", "clock_advance.csv", "threshold.parquet", "threshold.csv",
                    "events.csv", "summary.json", "spec.yaml")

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
            if self.threshold is not None:
                write_table(self.threshold, st.file("threshold.parquet").with_suffix(""))
                st.file("threshold.csv")
            self.baseline_events.to_csv(st.file("events.csv"), index=False)
            st.file("summary.json").write_text(json.dumps(self.summary, indent=2) + "\n")
            st.file("spec.yaml").write_text(yaml.safe_dump(to_dict(self.experiment), sort_keys=False))
        return [st.final_path(n) for n in st.names]


def _pulse_at(p, t0: float, amplitude: float):
    """The clock-advance pulse (vibration or stress) starting at t0 with
    peak ``amplitude`` (rho, or MPa)."""
    fields = dict(start_time=t0, start_strain=None, end_time=None, end_strain=None)
    if p.kind == "gaussian":
        fields = dict(center_time=t0 + GAUSS_CUT * p.sigma, center_strain=None)
    fields["rho" if isinstance(p, Pulse) else "amplitude"] = amplitude
    return dataclasses.replace(p, **fields)


def _placed_start(p, t: float) -> float:
    """The start a pulse meant to start at ``t`` gets in the schedule: a
    Gaussian is placed by its centre t + 8 sigma, and (t + 8 sigma) - 8
    sigma may miss t by an ulp -- then the perturbed run's table would not
    share the baseline's breakpoint there (Integration.with_table)."""
    if p.kind != "gaussian":
        return t
    for _ in range(4):         # x -> (x + c) - c settles at once, or in a step or two
        back = (t + GAUSS_CUT * p.sigma) - GAUSS_CUT * p.sigma
        if back == t:
            break
        t = back
    return t


def _pulse_end(p, t0: float) -> float:
    """Where the pulse ends: a step at once (it triggers only at itself)."""
    if p.kind == "step":
        return t0
    return t0 + (2 * GAUSS_CUT * p.sigma if p.kind == "gaussian" else p.duration)


def _amplitude(p) -> float:
    return p.rho if isinstance(p, Pulse) else p.amplitude


def _with_pulse(exp: Experiment, pulse) -> Experiment:
    if isinstance(pulse, Pulse):
        return dataclasses.replace(exp, vibration=(*exp.vibration, pulse), outputs=("events", "summary"))
    return dataclasses.replace(exp, stress=(*exp.stress, pulse), outputs=("events", "summary"))


def _after(ev: dict, t0: float, shared: np.ndarray, n: int, what: str = "peak_stress_MPa"
           ) -> tuple[np.ndarray, np.ndarray]:
    """Onset times and ``what`` (peak stresses) of the first ``n`` events
    from the pulse start t0 on: those after it, and one at t0 itself that
    the baseline does not have (triggered at a step)."""
    on = ev["onset_time_s"]
    keep = (on > t0) | ((on == t0) & ~np.isin(on, shared))
    return on[keep][:n], ev[what][keep][:n]


def _events(integ, schedule, exp) -> dict:
    """The event catalog's numpy columns (a DataFrame for each perturbed
    run would cost more than integrating it), with ``onset_step_s``: the
    solver step that ends at each onset, the resolution of its time (an
    onset is the first accepted step above the event threshold)."""
    log = integ.log[:integ.nlog]
    ev = event_columns(log, exp.law, schedule.strain_at, schedule.pressure_at, exp.events.min_duration)
    t = log[:, L_T]
    on = ev["onset_time_s"]
    before = t[np.maximum(np.searchsorted(t, on) - 1, 0)]
    ev["onset_step_s"] = np.asarray(on - before, dtype=float)
    return ev


def clock_advance(spec, ca: ClockAdvance | None = None, *, branch: bool = True) -> ClockAdvanceResult:
    """Run the clock-advance experiment ``ca`` (default: the spec's
    ``clock_advance:`` block), and its threshold search if it asks for one.
    ``spec``: a path to a YAML spec, a spec mapping or an :class:`Experiment`."""
    from .experiment.given import experiment
    from .runner import start
    from .solvers.bound import compile_ahead, warm_up
    from .solvers.methods import method

    exp = experiment(spec)
    ca = ca or exp.clock_advance
    if ca is None:
        raise ValueError(f"{exp.source or exp.name}: no clock_advance: block (the pulse, its phases "
                         "and amplitudes) to run; `triggering.run` runs the experiment alone")
    base = dataclasses.replace(exp, outputs=("events", "summary"), clock_advance=None)
    m = method(exp.solver.method)
    compile_ahead(m)            # a cold kernel: compiled by a child while the schedule is built
    # the baseline: where the cycles are
    sched0 = build_schedule(base)
    warm_up(exp.law, m)
    wall = time.perf_counter()
    steps = 0
    run0 = start(base, sched0)
    run0.advance()
    steps += run0.stats[0]
    ev0 = _events(run0, sched0, base)
    k = ca.cycle
    need = k + ca.events_after + 1
    onsets = ev0["onset_time_s"]
    if len(onsets) < need:
        raise ValueError(f"clock_advance.cycle: the baseline has {len(onsets)} slip events; cycle {k} "
                         f"with {ca.events_after} events after the pulse needs {need}")
    t_cycle = onsets[k] - onsets[k - 1]
    # recurrences of the cycles: from the third event on (the second's runs from the yield)
    mean_rec = float(np.nanmean(ev0["recurrence_s"][2:]))
    starts = {phi: _placed_start(ca.pulse, float(onsets[k - 1] + phi * t_cycle)) for phi in ca.phases}
    t_stop = min(float(onsets[k - 1 + ca.events_after + 1] + mean_rec), sched0.timeline.t_end)
    amps = ca.amplitudes or (_amplitude(ca.pulse),)
    ends = sorted({_pulse_end(ca.pulse, t) for t in starts.values()}) if ca.threshold else []
    cuts = sorted(set(starts.values()) | set(ends)) + [t_stop]

    perturbed = {}
    threshold = None
    if branch:
        sched_b = build_schedule(base, extra_times=cuts)
        run_b = start(base, sched_b)
        for phi in sorted(ca.phases, key=starts.get):
            run_b.advance(sched_b.row_at(starts[phi]))
            for amp in amps:
                pexp = _with_pulse(base, _pulse_at(ca.pulse, starts[phi], amp))
                sched_p = build_schedule(pexp, extra_times=cuts)
                br = run_b.branch().with_table(sched_p.table)
                br.advance(sched_p.row_at(t_stop))
                steps += br.stats[0] - run_b.stats[0]
                perturbed[phi, amp] = (_events(br, sched_p, pexp), br.status)
        run_b.advance(sched_b.row_at(t_stop))
        steps += run_b.stats[0]
        ev_base = _events(run_b, sched_b, base)
    else:
        ev_base = ev0
        for phi in ca.phases:
            for amp in amps:
                pexp = _with_pulse(base, _pulse_at(ca.pulse, starts[phi], amp))
                sched_p = build_schedule(pexp)
                run_p = start(pexp, sched_p)
                run_p.advance()
                steps += run_p.stats[0]
                perturbed[phi, amp] = (_events(run_p, sched_p, pexp), run_p.status)
    if ca.threshold:
        threshold, n = thresholds(base, ca, starts, cuts, ev_base)
        steps += n

    rows = []
    tl = sched0.timeline
    vib = isinstance(ca.pulse, Pulse)
    shared = ev_base["onset_time_s"]
    for (phi, amp), (ev_p, status) in perturbed.items():
        t0 = starts[phi]
        t1 = _pulse_end(ca.pulse, t0)
        b, b_peak = _after(ev_base, t0, shared, ca.events_after)
        p, p_peak = _after(ev_p, t0, shared, ca.events_after)
        _, b_step = _after(ev_base, t0, shared, 1, "onset_step_s")
        _, p_step = _after(ev_p, t0, shared, 1, "onset_step_s")
        lag = float(p[0] - t0) if len(p) else np.nan
        # the first event after the pulse: triggered if it starts while the pulse
        # lasts and earlier than the baseline's by more than the time resolution
        # of the two onsets (the solver steps that end at them)
        b_in = bool(len(b) and t0 <= b[0] <= t1)
        res = float(max(b_step[0] if len(b_step) else 0.0, p_step[0] if len(p_step) else 0.0))
        lead = float(b[0] - p[0]) if len(b) and len(p) else np.inf
        trig = bool(np.isfinite(lag) and t0 + lag <= t1 and lead > res)
        for j in range(ca.events_after):
            tb = float(b[j]) if j < len(b) else np.nan
            tp = float(p[j]) if j < len(p) else np.nan
            rows.append({
                "mechanism": ca.mechanism, "kind": ca.pulse.kind, "phase": phi, "amplitude": amp,
                "rho": amp if vib else np.nan, "cycle": k, "pulse_start_s": t0,
                "pulse_start_strain": float(tl.strain_at(t0)), "pulse_end_s": t1,
                "event_after": j + 1, "baseline_onset_s": tb, "perturbed_onset_s": tp,
                "clock_advance_s": tb - tp, "clock_advance_norm": (tb - tp) / mean_rec,
                "lag_s": lag, "baseline_in_window": b_in, "time_resolution_s": res, "triggered": trig,
                "baseline_peak_stress_MPa": float(b_peak[j]) if j < len(b) else np.nan,
                "perturbed_peak_stress_MPa": float(p_peak[j]) if j < len(p) else np.nan,
                "status": STATUS_NAMES[status] if status != SUCCESS or j < len(p) else "too few events",
            })
    table = pd.DataFrame(rows, columns=CLOCK_COLUMNS).sort_values(
        ["amplitude", "phase", "event_after"], ignore_index=True)
    summary = {"name": exp.name, "mechanism": ca.mechanism, "kind": ca.pulse.kind,
               "amplitude_unit": "rho" if vib else "MPa", "cycle": k,
               "cycle_length_s": float(t_cycle), "mean_recurrence_s": mean_rec,
               "n_points": len(perturbed), "branched": branch,
               "steps_accepted": int(steps), "wall_time_s": time.perf_counter() - wall}
    if threshold is not None:
        summary["threshold_runs"] = int(threshold.runs.sum())
    return ClockAdvanceResult(table, as_frame(ev_base), summary, exp, threshold)


def _triggers(run_b, base: Experiment, ca: ClockAdvance, t0: float, amp: float, cuts,
              shared: np.ndarray) -> tuple[bool, int, int]:
    """Does the pulse of amplitude ``amp`` at t0 trigger slip while it lasts?
    A branch of ``run_b`` (paused at t0) run to the pulse's end and no
    further (for a step: across the jump only).  Returns (triggered,
    steps, status)."""
    t1 = _pulse_end(ca.pulse, t0)
    pexp = _with_pulse(base, _pulse_at(ca.pulse, t0, amp))
    # a step triggers at the jump: integrate just across it
    t_check = t1 if t1 > t0 else t0 + 1e-9 * max(abs(t0), 1.0)
    sched = build_schedule(pexp, extra_times=[*cuts, t_check])
    br = run_b.branch().with_table(sched.table)
    br.advance(sched.row_at(t_check))
    on, _ = _after(_events(br, sched, pexp), t0, shared, 1)
    hit = bool(len(on) and on[0] <= t1)
    return hit, int(br.stats[0] - run_b.stats[0]), br.status


def thresholds(base: Experiment, ca: ClockAdvance, starts: dict, cuts, ev_base: dict
               ) -> tuple[pd.DataFrame, int]:
    """The triggering threshold at each phase: the smallest amplitude in
    (0, ``ca.threshold.max``] whose pulse triggers slip while it lasts, by
    bisection to a relative width ``ca.threshold.rtol`` (triggering is
    taken to grow with the amplitude; a sign change inside the bracket is
    what is found).  Each trial is a branch from the baseline paused at
    the pulse start, stopped at the pulse's end.  Returns the table and
    the steps taken."""
    from .runner import start
    th = ca.threshold
    sched_b = build_schedule(base, extra_times=cuts)
    run_b = start(base, sched_b)
    shared = ev_base["onset_time_s"]
    rows, steps = [], 0
    unit = "rho" if isinstance(ca.pulse, Pulse) else "MPa"
    # searched in the direction of the pulse's own amplitude (unclamping: negative normal stress)
    sign = -1.0 if _amplitude(ca.pulse) < 0 else 1.0
    for phi in sorted(ca.phases, key=starts.get):
        t0 = starts[phi]
        run_b.advance(sched_b.row_at(t0))
        lo, hi, runs, status = 0.0, th.max, 0, SUCCESS
        nxt = shared[shared > t0]
        if len(nxt) and nxt[0] <= _pulse_end(ca.pulse, t0):
            # the baseline itself slips while the pulse would last: no threshold
            rows.append({"mechanism": ca.mechanism, "kind": ca.pulse.kind, "phase": phi,
                         "pulse_start_s": t0, "threshold": 0.0, "unit": unit, "lower": 0.0,
                         "upper": 0.0, "runs": 0, "status": "slips during the pulse without it"})
            continue
        hit, n, status = _triggers(run_b, base, ca, t0, sign * hi, cuts, shared)
        runs, steps = runs + 1, steps + n
        if hit:
            while hi - lo > th.rtol * hi and status == SUCCESS:
                mid = 0.5 * (lo + hi)
                hit, n, status = _triggers(run_b, base, ca, t0, sign * mid, cuts, shared)
                runs, steps = runs + 1, steps + n
                lo, hi = (lo, mid) if hit else (mid, hi)
            found = "success" if status == SUCCESS else STATUS_NAMES[status]
        else:
            found = "not triggered at max" if status == SUCCESS else STATUS_NAMES[status]
        ok = found == "success"
        rows.append({"mechanism": ca.mechanism, "kind": ca.pulse.kind, "phase": phi,
                     "pulse_start_s": t0, "threshold": sign * 0.5 * (lo + hi) if ok else np.nan,
                     "unit": unit, "lower": sign * lo, "upper": sign * hi if ok else np.nan,
                     "runs": runs, "status": found})
    steps += run_b.stats[0]
    return pd.DataFrame(rows, columns=THRESHOLD_COLUMNS), steps
