"""Run ``model: seismicity-rate``: the stress history of the spec's
``stress:`` entries (the schedule a single-fault run builds from them,
:func:`triggering.experiment.schedule.stress_schedule`), its Coulomb
stress, the integral of K over it piece by piece
(:mod:`.integral`), and the rate and expected count at every sample
(:mod:`triggering.model.seismicity_rate`)."""
from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model.forcing import FT_NSTRESS, stress_perturbation
from ..model.seismicity_rate import (coulomb_stress_change, expected_count, log_rate_kernel,
                                     rate_ratio)
from .integral import IntegralError, log_piece_integrals
from .spec import TRAJECTORY_COLUMNS, SeismicityExperiment


@dataclass(frozen=True)
class RateHistory:
    """The history on the breakpoints of the stress schedule: ``edges``
    (s), ln I at each (I = (1/t_a) int_0^t K; -inf at t = 0), and the
    schedule (its :meth:`stress_perturbation_at` is what the rate uses)."""
    edges: np.ndarray
    log_I: np.ndarray
    schedule: object
    n_quadrature: int
    quad_error: float

    def log_I_at(self, t) -> np.ndarray:
        """ln I at times t that are breakpoints (the trajectory samples are)."""
        k = np.clip(np.searchsorted(self.edges, t), 0, len(self.edges) - 1)
        below = np.clip(k - 1, 0, None)
        k = np.where(np.abs(self.edges[below] - t) < np.abs(self.edges[k] - t), below, k)
        return self.log_I[k]


def coulomb_at(exp: SeismicityExperiment, schedule, t) -> np.ndarray:
    """The Coulomb stress change dS (MPa) at times t, as the schedule
    reports the perturbations (at a step's own time: before it)."""
    tau, sig = schedule.stress_perturbation_at(t)
    return coulomb_stress_change(tau, sig, exp.seismicity.friction or 0.0)


def rate_history(exp: SeismicityExperiment, extra_times=()) -> RateHistory:
    """ln I at every breakpoint of the stress history of ``exp`` (and at
    ``extra_times``, made breakpoints)."""
    from ..experiment.schedule import _stress_series, stress_schedule   # its compiled series of a row
    from ..experiment.stress import steps_before

    par = exp.seismicity
    f = par.friction or 0.0
    sched = stress_schedule(exp.stress, exp.until_time, extra_times)
    tb = sched.table
    edges = np.asarray(tb.t_edges, dtype=float)
    a, b = edges[:-1], edges[1:]
    idx = np.arange(len(a))
    # each piece's own one-sided values: its row at both ends, its steps (those before its midpoint)
    mid = 0.5 * (a + b)
    static = (steps_before(mid, *sched.shear_steps) - f * steps_before(mid, *sched.normal_steps))
    tau_a, sig_a = _stress_series(a, idx, tb.F)
    tau_b, sig_b = _stress_series(b, idx, tb.F)
    u_a = log_rate_kernel(a, static + tau_a - f * sig_a, par.a_sigma, par.t_a)
    u_b = log_rate_kernel(b, static + tau_b - f * sig_b, par.a_sigma, par.t_a)
    linear = tb.F[:, FT_NSTRESS] == 0.0          # no analytic pulse on the piece

    def u_at(i, t):
        tau, _, sig, _ = stress_perturbation(t, tb.F[i])
        return t / par.t_a + (static[i] + tau - f * sig) / par.a_sigma

    log_J, err = log_piece_integrals(a, b, u_a, u_b, linear, u_at)
    log_I = np.empty(len(edges))
    log_I[0] = -math.inf
    log_I[1:] = np.logaddexp.accumulate(log_J) - math.log(par.t_a)
    return RateHistory(edges, log_I, sched, int(np.count_nonzero(~linear)), err)


def sample_times(exp: SeismicityExperiment) -> np.ndarray:
    """t = 0, dt, 2 dt, ... up to ``until_time`` (``trajectory: {every: dt}``)."""
    dt, t_end = exp.trajectory_every, exp.until_time
    k = np.arange(0, math.floor(t_end / dt * (1 + 1e-12)) + 1)
    return np.minimum(k * dt, t_end)


def run_seismicity_rate(exp: SeismicityExperiment) -> "SeismicityRateResult":
    """The trajectory (:data:`.spec.TRAJECTORY_COLUMNS`) and summary of ``exp``."""
    par = exp.seismicity
    wall = time.perf_counter()
    samples = sample_times(exp) if exp.trajectory_every else np.zeros(1)
    times = np.union1d(samples, [exp.until_time])     # the summary's values are at the end
    status, message = "success", "integrated to until_time"
    try:
        hist = rate_history(exp, times)
    except IntegralError as exc:
        status, message, hist = "failed", str(exc), None
    trajectory, summary_extra = None, {}
    if hist is not None:
        dS = coulomb_at(exp, hist.schedule, times)
        log_I = hist.log_I_at(times)
        ratio = rate_ratio(log_rate_kernel(times, dS, par.a_sigma, par.t_a), log_I)
        count = expected_count(par.background_rate, par.t_a, log_I)
        sampled = np.isin(times, samples)
        if exp.wants("trajectory"):
            trajectory = {k: v[sampled] for k, v in zip(TRAJECTORY_COLUMNS, (times, ratio, count, dS))}
        k = int(np.argmax(np.where(sampled, ratio, -np.inf)))
        summary_extra = {
            "expected_count": float(count[-1]),
            "background_count": par.background_rate * exp.until_time,
            "peak_sampled_rate_ratio": float(ratio[k]), "peak_sampled_rate_ratio_time_s": float(times[k]),
            "final_rate_ratio": float(ratio[-1]),
            "integration": {"pieces": len(hist.edges) - 1, "quadrature_pieces": hist.n_quadrature,
                            "quadrature_error": hist.quad_error}}
    summary = {"name": exp.name, "status": status, "message": message, "model": exp.model,
               "final_time_s": exp.until_time if hist is not None else 0.0,
               "aftershock_duration_s": par.t_a, **summary_extra,
               "wall_time_s": time.perf_counter() - wall}
    return SeismicityRateResult(exp, summary, trajectory)


@dataclass
class SeismicityRateResult:
    """The outcome of a seismicity-rate run: ``.trajectory`` (a DataFrame,
    or None if the outputs leave it out) and ``.summary``."""
    experiment: SeismicityExperiment
    summary: dict
    trajectory_columns: dict | None = None
    events = None                        # a rate, not a catalog

    @property
    def trajectory(self):
        if self.trajectory_columns is None:
            return None
        import pandas as pd
        return pd.DataFrame(self.trajectory_columns)

    @property
    def ok(self) -> bool:
        return self.summary["status"] == "success"

    def output_names(self) -> list[str]:
        return output_names(self.experiment)

    def write(self, outdir: str | Path) -> list[Path]:
        """The outputs and the spec as run into ``outdir``, as a run of a law
        writes them (:func:`triggering.outdir.publish`, the ``run`` slot)."""
        import yaml

        from ..outdir import publish
        from ..results import RUN_CLEARS, RUN_SLOT
        with publish(outdir, RUN_SLOT, clears=RUN_CLEARS) as st:
            if self.trajectory is not None:
                self.trajectory.to_parquet(st.file("trajectory.parquet"), index=False)
            if self.experiment.wants("summary"):
                st.file("summary.json").write_text(json.dumps(self.summary, indent=2) + "\n")
            st.file("spec.yaml").write_text(yaml.safe_dump(self.experiment.to_dict(), sort_keys=False))
        return [st.final_path(n) for n in st.names]

    def __repr__(self) -> str:
        s = self.summary
        return (f"<SeismicityRateResult {s['name']!r}: {s['status']}, expected count "
                f"{s.get('expected_count', math.nan):.6g} by t = {s['final_time_s']:.6g} s>")


def output_names(exp: SeismicityExperiment) -> list[str]:
    return ["trajectory.parquet"] * exp.wants("trajectory") + ["summary.json"] * exp.wants("summary") + \
        ["spec.yaml"]
