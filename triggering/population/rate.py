"""A population's rate: counts in time bins with Garwood (1936) intervals,
and the seismicity-rate theory beside it where it applies.

The theory (``rate_theory_per_s``) is the seismicity-rate model of
:mod:`triggering.seismicity` (Dieterich 1994; Heimisson & Segall 2018) on
the population's own stress history (the ``stress:`` entries placed by
:func:`triggering.experiment.schedule.stress_schedule`, as the laws apply
them), with its parameters taken from the population's spec
(:func:`population_theory`): A sigma = a sigma, tau_dot = K V_lp, and r the
number of faults over the span of their times to failure.  The population
is finite, so its expected count is that of a population whose times to
failure fill only that span (:func:`finite_count`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .spec import CycleInitial, DieterichInitial

# the varied parameters the theory does not see: they change a fault's path
# to failure, not its time to failure (given by the generator) nor t_a = a sigma/tau_dot
_THEORY_BLIND = ("material.b", "material.dc", "material.v0", "material.mu0")


def garwood(count, confidence: float = 0.95):
    """The exact (Garwood 1936) interval of a Poisson mean given ``count``."""
    from scipy.stats import chi2
    c = np.asarray(count, dtype=float)
    alpha = 1.0 - confidence
    lo = np.where(c > 0, chi2.ppf(alpha / 2, 2 * c) / 2, 0.0)
    hi = chi2.ppf(1 - alpha / 2, 2 * (c + 1)) / 2
    return lo, hi


def rate_bins(onsets, edges):
    """bin_start_s, bin_end_s, count, rate_per_s, rate_ci_low, rate_ci_high."""
    try:
        from ..analysis.catalog import rate_table
    except ImportError:
        rate_table = None
    if rate_table is not None:
        return rate_table(np.sort(onsets), bins=edges)
    import pandas as pd
    count = np.histogram(onsets, edges)[0]
    w = np.diff(edges)
    lo, hi = garwood(count)
    return pd.DataFrame({"bin_start_s": edges[:-1], "bin_end_s": edges[1:], "count": count,
                         "rate_per_s": count / w, "rate_ci_low": lo / w, "rate_ci_high": hi / w})


@dataclass(frozen=True)
class RateTheory:
    """The seismicity-rate model's parameters for a population: A sigma
    (MPa), tau_dot (MPa/s), r (faults per s of time to failure) and the
    span [t_lo, t_hi] (s) of the faults' unperturbed times to failure."""
    a_sigma: float
    stressing_rate: float
    background_rate: float
    t_lo: float
    t_hi: float

    @property
    def t_a(self) -> float:
        return self.a_sigma / self.stressing_rate


def population_theory(exp) -> RateTheory | None:
    """The :class:`RateTheory` of ``exp``'s population, or None where the
    theory does not apply.

    A sigma = a sigma (the direct effect at the normal stress), tau_dot = K
    V_lp (the spring loaded at the load-point velocity), t_a = a sigma /
    tau_dot; r = N / (t_hi - t_lo):

    * ``kind: dieterich``: [t_lo, t_hi] is the ``time_to_failure`` range;
    * ``kind: cycle-phase`` with phases in [p_lo, p_hi] of a cycle of
      period T: a fault at phase p next fails (1 - p) T later, so
      [t_lo, t_hi] = [(1 - p_hi) T, (1 - p_lo) T].  The theory treats these
      faults as if they were nucleating (V theta/Dc >> 1): where they are
      not, the full law departs from it (which is the point of comparing).

    None: a law other than rate-and-state (STZ and CNS have no A sigma), an
    initial table (no times to failure), a varied a or spring (t_a per
    fault), more than one loading segment or a ramp (tau_dot not constant),
    a normal-stress entry (it changes A sigma too, Heimisson & Segall 2018
    sec. 4, which the seismicity-rate model holds fixed).
    """
    pop = exp.population
    ini = pop.initial
    if exp.model != "rate-and-state" or not isinstance(ini, (DieterichInitial, CycleInitial)):
        return None
    if any(k not in _THEORY_BLIND for k, _ in pop.vary):
        return None
    if len(exp.loading) != 1 or exp.loading[0].rate_end is not None or not exp.loading[0].rate > 0:
        return None
    if any(getattr(s, "component", "shear") != "shear" for s in exp.stress):
        return None
    a_sigma = exp.material.a * exp.pressure
    tau_dot = exp.spring.stiffness * exp.loading[0].rate
    if isinstance(ini, DieterichInitial):
        lo, hi = ini.time_to_failure.params
    else:
        p_lo, p_hi = ini.phase.params
        period = ini.cycle.period_s
        lo, hi = (1.0 - p_hi) * period, (1.0 - p_lo) * period
    return RateTheory(a_sigma, tau_dot, pop.size / (hi - lo), lo, hi)


def finite_count(clock, th: RateTheory):
    """The expected count of a population whose unperturbed times to
    failure fill [t_lo, t_hi] at r per s, once every fault's clock has
    advanced by ``clock``: r (clip(clock, t_lo, t_hi) - t_lo).

    In the nucleation regime every fault's time to failure is advanced by
    the same map: a fault of time to failure t_f fails when the clock
    g(t) = t_a ln(1 + (1/t_a) int_0^t K) reaches t_f (Dieterich 1994;
    Heimisson & Segall 2018, whose N(t) = r g(t) is this count for a
    population without end)."""
    return th.background_rate * (np.clip(clock, th.t_lo, th.t_hi) - th.t_lo)


def theory_count(exp, th: RateTheory, times):
    """The expected count from t = 0 to each of ``times`` (increasing, in
    [0, the run's end]) by the seismicity-rate model on the population's
    stress history: ln I at the times (made breakpoints of the stress
    schedule, :func:`triggering.seismicity.run.rate_history`), the clock
    g = t_a ln(1 + I) (logaddexp: no cancellation for t << t_a), then
    :func:`finite_count`."""
    from ..seismicity.run import rate_history
    from ..seismicity.spec import SeismicityExperiment, SeismicityParameters
    times = np.asarray(times, dtype=float)
    sexp = SeismicityExperiment(exp.name, SeismicityParameters(th.a_sigma, th.stressing_rate,
                                                               th.background_rate),
                                until_time=float(times[-1]), stress=tuple(exp.stress))
    hist = rate_history(sexp, times)
    clock = th.t_a * np.logaddexp(0.0, hist.log_I_at(times))
    return finite_count(clock, th)


def rate_with_theory(result):
    """:func:`rate_of_onsets` of the merged catalog of ``result`` (a
    :class:`~.run.PopulationResult`)."""
    t = np.asarray(result.event_columns.get("onset_time_s", np.zeros(0)), dtype=float)
    return rate_of_onsets(result.experiment, result.schedule, t)


def rate_of_onsets(exp, schedule, t):
    """:func:`rate_bins` of the onset times ``t`` (any order) over the run
    (``rate: {bins, log}``; log bins start at the first onset), with
    ``rate_theory_per_s`` (the theory's expected count in each bin over
    its width, :func:`theory_count`) where :func:`population_theory`
    applies.  The onsets are all it reads, so a catalog streamed shard by
    shard (:mod:`.stream`) gets the same table."""
    rb = exp.population.rate
    t0, t1 = float(schedule.timeline.t[0]), float(schedule.timeline.t_end)
    if rb.log:
        lo = float(t[t > t0].min()) if np.any(t > t0) else max(t1 * 1e-6, 1e-9)
        edges = np.geomspace(lo, t1, rb.bins + 1)
    else:
        edges = np.linspace(t0, t1, rb.bins + 1)
    table = rate_bins(t, edges)
    th = population_theory(exp)
    if th is not None:
        n = theory_count(exp, th, np.concatenate([[0.0], edges]) if edges[0] > 0 else edges)
        n = n[-len(edges):]
        table["rate_theory_per_s"] = np.diff(n) / np.diff(edges)
    return table
