"""Ensembles of records: a sweep whose points are the same fault shaken by
different records, arrival phases and amplitudes (issue 12).

A sweep spec with an ``ensemble:`` block beside its ``sweep:`` block::

    stress:
      - {kind: waveform, component: shear, file: ../../data/IU.ULN.00.LH1.2015-07-18.mseed,
         response: ../../data/IU.ULN.00.LH1.xml, amplitude_peak: 0.1, time_scale: 0.01}
    ensemble: {cycle: 3, phase: 0.5}
    sweep:
      stress.0: [{file: ..., response: ...}, {file: ..., response: null, units: acceleration}]
      stress.0.amplitude_peak: [0.05, 0.1, 0.2]
      ensemble.phase: [0.2, 0.5, 0.8]

The *perturbation* of a point is its records: the ``waveform`` entries of
``stress:`` and ``vibration:``.  Its *baseline* is the same experiment
without them (other pulses stay); points that differ only in their records
share one baseline, which is integrated once per task (:func:`tasks`): once
to find its cycles, and once more with a breakpoint at the first sample of
every record of the task, where each point branches from it
(:meth:`~triggering.solvers.integration.Integration.branch`, as
:mod:`triggering.paired` does).

Definitions (the columns of a point's row):

* **Strong-motion window** [t5, t95]: where the cumulative integral of the
  forcing squared (the stress perturbation of a stress record, rho of a
  vibration record) reaches 5 % and 95 % of its total: the significant
  duration of Trifunac & Brady (BSSA 65, 581, 1975), Arias intensity's
  window, on the model's clock.  A three-hour teleseism mapped by
  ``time_scale`` has its P coda and quiet tail outside it; the surface
  waves inside.  Over several records of one point: the earliest t5, the
  latest t95.  ``ensemble.window`` changes the fractions.
* **Arrival** = t5.  ``ensemble.phase`` places it at phase ``phase`` of the
  baseline's stick-slip cycle ``cycle`` (onset_{cycle-1} + phase x the
  cycle's length, the convention of :mod:`triggering.paired`); the records
  are shifted together.  Without a phase the records stay where the spec
  puts them (``start_time``), and ``arrival_phase`` says where that is.
* **The first slip after the record begins**: the first onset after the
  record's first sample in each run (before it the two runs are the same
  run).  **Triggered**: it starts before the strong motion ends (<= t95).
  ``baseline_in_window`` says whether the baseline slips then too (the
  chance of a slip during the window without any shaking).
* **Clock advance** = baseline onset minus perturbed onset of that slip
  (positive: earlier), also over the baseline's mean recurrence.
* **Peak measures**: ``pgv_m_s`` the peak ground velocity of the records
  (ObsPy's processing, :func:`~triggering.experiment.waveform.read_velocity`),
  ``peak_stress_MPa`` the peak |stress perturbation| of the stress records,
  ``peak_rho`` the peak rho of the vibration records (NaN where the point
  has no record of that mechanism): each over the samples the run applies,
  those inside its loading once placed (issue 21: a record is linear
  between its samples and its end values are applied as jumps, so the
  samples' peak is the applied one; the part after the loading's end is
  not applied and not counted).

A point computes what it needs: its branch stops a mean recurrence after
the later of the baseline's slip and t95 (further, a recurrence at a time,
only while no slip has come), unless the sweep's ``outputs`` ask for
``summary`` or ``regime``: then it runs to the end of the loading and the
row also has the columns of a plain sweep's row.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..experiment.spec import Experiment, StressWaveform, WaveformPulse

ENSEMBLE_KEYS = ("cycle", "phase", "window")
DEFAULT_WINDOW = (0.05, 0.95)
MAX_CHECKS = 8            # recurrences a delayed point is checked at before it runs to the end



@dataclass(frozen=True)
class Ensemble:
    """The ``ensemble:`` block: the baseline cycle the records arrive in,
    the arrival phase (None: the records' own start times), the fractions
    of the forcing's cumulative square that bound the strong-motion
    window, and whether a point runs on to the end (``outputs`` with
    summary or regime)."""
    cycle: int = 3
    phase: float | None = None
    window: tuple[float, float] = DEFAULT_WINDOW
    to_end: bool = False

    def at(self, values: dict) -> "Ensemble":
        """The options of a point: its ``ensemble.<key>`` sweep values applied."""
        changes = {k.split(".", 1)[1]: v for k, v in values.items() if k.startswith("ensemble.")}
        if "window" in changes:
            changes["window"] = tuple(changes["window"])
        return dataclasses.replace(self, **changes) if changes else self


def parse_ensemble(block: Any, error) -> Ensemble:
    """The ``ensemble:`` block; ``error(key, message)`` makes the SpecError."""
    if block is None:
        block = {}
    if not isinstance(block, dict):
        raise error("ensemble", "expected a mapping (cycle, phase, window), e.g. {cycle: 3, phase: 0.5}")
    for k in block:
        if k not in ENSEMBLE_KEYS:
            raise error(f"ensemble.{k}", f"unknown key {k!r}: expected one of {', '.join(ENSEMBLE_KEYS)}")
    return Ensemble(**{k: check_value(k, v, lambda m, k=k: error(f"ensemble.{k}", m))
                       for k, v in block.items()})


def check_value(key: str, v: Any, error):
    """One ensemble option, checked (also each value of an ``ensemble.<key>``
    sweep axis)."""
    if key == "cycle":
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise error(f"expected an integer >= 1 (the baseline's cycle between its events "
                        f"cycle and cycle + 1), got {v!r}")
        return v
    if key == "phase":
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0.0 <= v < 1.0:
            raise error(f"expected a number in [0, 1) (the arrival's phase in the cycle), got {v!r}")
        return float(v)
    if key == "window":
        if not (isinstance(v, (list, tuple)) and len(v) == 2
                and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
                and 0.0 <= v[0] < v[1] <= 1.0):
            raise error(f"expected [first, last] fractions of the forcing's cumulative square with "
                        f"0 <= first < last <= 1, got {v!r}")
        return (float(v[0]), float(v[1]))
    raise error(f"unknown key {key!r}: expected one of {', '.join(ENSEMBLE_KEYS)}")


# --- a point's records -----------------------------------------------------

def records(exp: Experiment) -> list:
    """The record entries of ``exp`` (its perturbation), as (section, index, entry)."""
    return ([("stress", i, p) for i, p in enumerate(exp.stress) if isinstance(p, StressWaveform)]
            + [("vibration", i, p) for i, p in enumerate(exp.vibration) if isinstance(p, WaveformPulse)])


def baseline_of(exp: Experiment, name: str) -> Experiment:
    """``exp`` without its records, events and summary only, named ``name``."""
    return dataclasses.replace(
        exp, name=name, outputs=("events", "summary"),
        stress=tuple(p for p in exp.stress if not isinstance(p, StressWaveform)),
        vibration=tuple(p for p in exp.vibration if not isinstance(p, WaveformPulse)))


def baseline_key(base: Experiment) -> str:
    """A content hash of a baseline: the points it is shared by have the same."""
    from ..experiment.spec import to_dict
    blob = json.dumps(to_dict(base), sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def mechanism(entries) -> str:
    """'vibration', 'shear stress', 'normal stress' or their sum, e.g.
    'shear stress + vibration'."""
    names = {("vibration" if sec == "vibration" else f"{p.component} stress") for sec, _, p in entries}
    return " + ".join(sorted(names))


@dataclass(frozen=True)
class Forcing:
    """What a point's records are, independent of where they are placed:
    offsets (model s) from the first sample of the earliest record."""
    mechanism: str
    record: str               # the SEED ids, ' + ' between several
    pgv_m_s: float
    peak_stress_MPa: float
    peak_rho: float
    window: tuple[float, float]     # strong-motion window, offsets from the first record's start
    starts: tuple[float, ...]       # each record's first sample, offsets likewise
    # per record: sample offsets (model s, from the first record's start), |v|
    # (m/s), and |stress| (MPa) or rho: what :meth:`applied_peaks` reads
    samples: tuple = ()

    def applied_peaks(self, start: float, t_end: float) -> tuple[float, float, float]:
        """(PGV, peak stress, peak rho) over the samples inside [0, t_end]
        with the records' first sample at ``start``: what the run applies
        (NaN for a mechanism it does not have, or none of whose samples
        fall inside)."""
        pgv, stress, rho = math.nan, math.nan, math.nan
        for sec, t, v, f in self.samples:
            m = (start + t >= 0.0) & (start + t <= t_end)
            if not m.any():
                continue
            pgv = float(np.nanmax([pgv, np.max(v[m])]))
            if sec == "stress":
                stress = float(np.nanmax([stress, np.max(f[m])]))
            else:
                rho = float(np.nanmax([rho, np.max(f[m])]))
        return pgv, stress, rho


def _window(t: np.ndarray, f: np.ndarray, fractions) -> tuple[float, float]:
    """Where the cumulative integral of f^2 (trapezoids) reaches the two
    fractions of its total."""
    e = np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] ** 2 + f[:-1] ** 2) * np.diff(t))])
    if not e[-1] > 0:
        return float(t[0]), float(t[-1])
    return tuple(float(np.interp(q * e[-1], e, t)) for q in fractions)


def forcing(exp: Experiment, tl, fractions=DEFAULT_WINDOW) -> Forcing:
    """The peak measures and the strong-motion window of ``exp``'s records
    (``tl``: its timeline, to place a record given by strain)."""
    from ..experiment.schedule import _start, read_record, record_rho
    from ..experiment.stress import read_velocity_record, record_stress
    from ..experiment.waveform import peak_ground_velocity

    entries = records(exp)
    if not entries:
        raise ValueError("the point has no record (no waveform entry in stress: or vibration:): "
                         "nothing to compare with its baseline")
    starts = [_start(p, tl, f"{sec}[{i}]") for sec, i, p in entries]
    t0 = min(starts)
    pgv, stress, rho, ids, lo, hi = 0.0, math.nan, math.nan, [], math.inf, -math.inf
    samples = []
    for (sec, i, p), s0 in zip(entries, starts):
        v = read_velocity_record(p.file, p.seed_id, p.response, p.bandpass, p.units)
        pgv = max(pgv, peak_ground_velocity(v.velocity))
        if v.seed_id not in ids:
            ids.append(v.seed_id)
        at0 = dataclasses.replace(p, start_time=0.0, start_strain=None)
        if sec == "stress":
            t, f = record_stress(at0, 0.0)
            stress = float(np.nanmax([stress, np.max(np.abs(f))]))
        else:
            read_record(p.file, p.seed_id, p.response, p.bandpass, p.units)
            t, f = record_rho(at0, tl, f"{sec}[{i}]")
            rho = float(np.nanmax([rho, np.max(f)]))
        samples.append((sec, t + (s0 - t0), np.abs(v.velocity), np.abs(f)))
        a, b = _window(t, f, fractions)
        lo, hi = min(lo, s0 - t0 + a), max(hi, s0 - t0 + b)
    return Forcing(mechanism(entries), " + ".join(ids), pgv, stress, rho, (lo, hi),
                   tuple(s - t0 for s in starts), tuple(samples))


def placed(exp: Experiment, start: float, f: Forcing) -> Experiment:
    """``exp`` with its records' first samples at ``start`` + their offsets."""
    entries = records(exp)
    stress, vibration = list(exp.stress), list(exp.vibration)
    for (sec, i, p), off in zip(entries, f.starts):
        q = dataclasses.replace(p, start_time=start + off, start_strain=None)
        (stress if sec == "stress" else vibration)[i] = q
    return dataclasses.replace(exp, stress=tuple(stress), vibration=tuple(vibration))


# --- tasks -------------------------------------------------------------------

def by_baseline(points) -> dict[str, list]:
    """The points by the key of their baseline, in their order."""
    groups: dict[str, list] = {}
    for p in points:
        groups.setdefault(baseline_key(baseline_of(p.experiment, "baseline")), []).append(p)
    return groups


def tasks(points, n_workers: int, max_points: int = 64) -> list[list]:
    """The points grouped by baseline, each group cut into tasks: one per
    baseline when there are at least as many baselines as workers (the
    baseline runs once), else as many as keep the workers busy; at most
    ``max_points`` a task (what an interruption may lose)."""
    groups = by_baseline(points)
    out = []
    per_group = max(1, math.ceil(n_workers / len(groups))) if groups else 1
    for g in groups.values():
        n = max(per_group, math.ceil(len(g) / max_points))
        size = math.ceil(len(g) / n)
        out += [g[i:i + size] for i in range(0, len(g), size)]
    return out


def run_points(ensemble: Ensemble, points) -> list[dict]:
    """The rows of ``points`` (one baseline or several): a point that raises
    is a row with its error, the others go on."""
    groups = by_baseline(points)
    rows = []
    for key, group in groups.items():
        try:
            rows += _run_group(ensemble, key, group)
        except Exception as exc:          # the baseline itself: every point of it fails
            rows += [_error_row(p, exc, 0.0) for p in group]
    return rows


def _error_row(point, exc, wall: float) -> dict:
    frame = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
    where = f" (at {Path(frame.filename).name}:{frame.lineno})" if frame else ""
    return {"point": point.index, "key": point.key, **_cells(point.values), "status": "error",
            "message": f"{type(exc).__name__}: {exc}{where}", "wall_time_s": wall}


def _cells(values: dict) -> dict:
    from .execute import _cells
    return _cells(values)


def _events(integ, schedule, exp):
    from ..analysis.events import event_table
    return event_table(integ.log[:integ.nlog], exp.law, schedule.strain_at, schedule.pressure_at,
                       exp.events.min_duration)


def _first_after(onsets: np.ndarray, t: float) -> float:
    later = onsets[onsets > t]
    return float(later[0]) if len(later) else math.nan


def _phase_of(onsets: np.ndarray, t: float) -> float:
    """The phase of time t in the baseline cycle holding it (NaN outside)."""
    k = int(np.searchsorted(onsets, t, side="right"))
    if k == 0 or k >= len(onsets):
        return math.nan
    return float((t - onsets[k - 1]) / (onsets[k] - onsets[k - 1]))


def _run_group(ensemble: Ensemble, key: str, group: list) -> list[dict]:
    from ..experiment.schedule import _start, build_schedule, build_timeline
    from ..runner import _result, start
    from ..solvers.bound import compile_ahead, warm_up
    from ..solvers.methods import method

    base = baseline_of(group[0].experiment, "baseline")
    m = method(base.solver.method)
    if not m.resumable:
        raise ValueError(f"solver.method {base.solver.method!r}: an ensemble branches runs, which "
                         "needs a compiled method (auto, rodas, rodas5p, radau5, dop853)")
    compile_ahead(m)            # a cold kernel: compiled by a child while the schedule is built
    tl = build_timeline(base)
    # the baseline's cycles: where the arrival phases are, and how long a point must run
    sched0 = build_schedule(base, timeline=tl)
    warm_up(base.law, m)
    run0 = start(base, sched0)
    run0.advance()
    onsets0 = _events(run0, sched0, base).onset_time_s.to_numpy()
    # the cycles' recurrence: from the third event on (the second's runs from the first yield)
    mean_rec = float(np.mean(np.diff(onsets0[1:]))) if len(onsets0) > 2 else tl.t_end

    # each point placed, with what it needs from the baseline
    plan, rows = [], {}
    for p in group:
        try:
            opts = ensemble.at(p.values)
            exp = p.experiment
            f = forcing(exp, tl, opts.window)
            if opts.phase is not None:
                k = opts.cycle
                if len(onsets0) < k + 1:
                    raise ValueError(f"ensemble.cycle: the baseline has {len(onsets0)} slip events; "
                                     f"cycle {k} needs {k + 1}")
                arrival = onsets0[k - 1] + opts.phase * (onsets0[k] - onsets0[k - 1])
                t0 = float(arrival - f.window[0])
                if t0 < 0:
                    raise ValueError(f"ensemble.phase {opts.phase:g}: the record would start at "
                                     f"t = {t0:.6g} s, before the run (its strong motion starts "
                                     f"{f.window[0]:.6g} s after its first sample)")
                exp = placed(exp, t0, f)
            else:
                t0 = min(_start(q, tl, f"{sec}[{i}]") for sec, i, q in records(exp))
            if t0 >= tl.t_end:
                raise ValueError(f"the record starts at t = {t0:.6g} s, after the loading ends "
                                 f"(t = {tl.t_end:.6g} s)")
            plan.append((t0, p, exp, f))
        except Exception as exc:
            rows[p.index] = _error_row(p, exc, 0.0)

    # the baseline again, paused at every record start; each point branches there
    starts = sorted({t0 for t0, *_ in plan})
    sched_b = build_schedule(base, extra_times=starts, timeline=tl)
    run_b = start(base, sched_b)
    results = []
    for t0, p, exp, f in sorted(plan, key=lambda x: x[0]):
        run_b.advance(sched_b.row_at(t0))
        t_wall = time.perf_counter()
        try:
            results.append((t0, p, exp, f, *_branch(run_b, exp, t0, f, starts, onsets0, mean_rec,
                                                    ensemble.to_end, _result)))
        except Exception as exc:
            rows[p.index] = _error_row(p, exc, time.perf_counter() - t_wall)
    run_b.advance()
    onsets_b = _events(run_b, sched_b, base).onset_time_s.to_numpy()

    for t0, p, exp, f, onset_p, steps, summary, status, wall in results:
        arrival, end = t0 + f.window[0], t0 + f.window[1]
        tb = _first_after(onsets_b, t0)
        pgv, peak_stress, peak_rho = f.applied_peaks(t0, tl.t_end)
        row = {"point": p.index, "key": p.key, **_cells(p.values),
               "status": status, "message": "",
               "mechanism": f.mechanism, "record": f.record, "pgv_m_s": pgv,
               "peak_stress_MPa": peak_stress, "peak_rho": peak_rho,
               "record_start_s": t0, "arrival_s": arrival, "strong_motion_end_s": end,
               "arrival_phase": _phase_of(onsets_b, arrival),
               "baseline_onset_s": tb, "perturbed_onset_s": onset_p,
               "clock_advance_s": tb - onset_p, "clock_advance_norm": (tb - onset_p) / mean_rec,
               "lag_s": onset_p - arrival, "triggered": bool(onset_p <= end),
               "baseline_in_window": bool(tb <= end), "baseline_mean_recurrence_s": mean_rec,
               "baseline": key, "steps": steps}
        if not math.isfinite(onset_p):
            row["message"] = "no slip after the record begins, to the end of the loading"
        if summary is not None:
            row.update(_summary_columns(summary))
            row["message"] = row["message"] or summary["message"]
        row["wall_time_s"] = wall
        rows[p.index] = row
    return [rows[p.index] for p in group]


def _branch(run_b, exp, t0, f, starts, onsets0, mean_rec, to_end, result):
    """The point's run, branched from the baseline paused at t0: the onset
    of its first slip after t0, its steps, its summary (to the end only),
    its status and wall time.  It stops a mean recurrence after the later
    of the baseline's slip and the strong motion's end, or at each further
    recurrence (up to ``MAX_CHECKS``) until it has slipped, else at the end."""
    from ..experiment.schedule import build_schedule
    from ..solvers.base import STATUS_NAMES, SUCCESS

    pexp = dataclasses.replace(exp, outputs=("events", "summary"))
    tb0 = _first_after(onsets0, t0)
    t_check = max(t0 + f.window[1], tb0 if math.isfinite(tb0) else t0) + mean_rec
    t_end = run_b.table.t_edges[-1]
    checks = [t for t in (t_check + k * mean_rec for k in range(MAX_CHECKS)) if t < t_end]
    sched = build_schedule(pexp, extra_times=[*starts, *checks])
    wall = time.perf_counter()
    br = run_b.branch().with_table(sched.table)
    steps0 = int(run_b.stats[0])
    onset = math.nan
    for t in ([] if to_end else checks):
        br.advance(sched.row_at(t))
        onset = _first_after(_events(br, sched, pexp).onset_time_s.to_numpy(), t0)
        if math.isfinite(onset) or br.done:
            break
    if to_end or not math.isfinite(onset):
        br.advance()
        onset = _first_after(_events(br, sched, pexp).onset_time_s.to_numpy(), t0)
    summary = None
    if to_end:
        summary = result(pexp, sched, br.output(), time.perf_counter() - wall, None).summary
    status = STATUS_NAMES[br.status] if br.status != SUCCESS else "success"
    return onset, int(br.stats[0]) - steps0, summary, status, time.perf_counter() - wall


def _summary_columns(s: dict) -> dict:
    """The columns a plain sweep row has (:func:`.execute.run_point`)."""
    return dict(regime=s["regime"], regime_certain=s["regime_certain"], regime_reason=s["regime_reason"],
                cycle_amplitude_MPa=s["cycle_amplitude_MPa"], cycle_period_s=s["cycle_period_s"],
                n_events=s["n_events"], mean_stress_drop_MPa=s["mean_stress_drop_MPa"],
                mean_recurrence_s=s["mean_recurrence_s"])
