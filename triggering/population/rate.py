"""A population's rate: counts in time bins with Garwood (1936) intervals,
and the Dieterich (1994) rate of a stress step beside it where it applies.

The rate table is :func:`triggering.analysis.catalog.rate_table` where that
module is present (branch ``seismicity``); otherwise the same columns are
computed here (exact Poisson intervals through the chi-square quantiles).
"""
from __future__ import annotations


import numpy as np

from .run import dieterich_count
from .spec import DieterichInitial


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


def step_theory(exp):
    """(t_step, r, t_a, x) of Dieterich (1994) for a rate-and-state
    population of ``kind: dieterich`` under one shear stress step and
    constant loading, with its own parameters not varied; None otherwise."""
    pop = exp.population
    if exp.model != "rate-and-state" or not isinstance(pop.initial, DieterichInitial) or pop.vary:
        return None
    steps = [s for s in exp.stress if s.kind == "step" and s.component == "shear"]
    if len(steps) != 1 or len(exp.stress) != 1 or len(exp.loading) != 1 or steps[0].start_time is None:
        return None
    lo, hi = pop.initial.time_to_failure.params
    tau_dot = exp.spring.stiffness * exp.loading[0].rate
    a_sigma = exp.material.a * exp.pressure
    return steps[0].start_time, pop.size / (hi - lo), a_sigma / tau_dot, steps[0].amplitude / a_sigma


def rate_with_theory(result):
    """:func:`rate_bins` of the merged catalog over the run (``rate: {bins,
    log}``; log bins start at the first onset), with ``rate_theory_per_s``
    (the mean of Dieterich's rate over each bin) where :func:`step_theory`
    applies."""
    exp = result.experiment
    rb = exp.population.rate
    t = np.asarray(result.event_columns.get("onset_time_s", np.zeros(0)), dtype=float)
    t0, t1 = float(result.schedule.timeline.t[0]), float(result.schedule.timeline.t_end)
    if rb.log:
        lo = float(t[t > t0].min()) if np.any(t > t0) else max(t1 * 1e-6, 1e-9)
        edges = np.geomspace(lo, t1, rb.bins + 1)
    else:
        edges = np.linspace(t0, t1, rb.bins + 1)
    table = rate_bins(t, edges)
    th = step_theory(exp)
    if th is not None:
        ts, r, t_a, x = th

        def n_of(tt):      # the expected count since t0
            tt = np.asarray(tt, dtype=float)
            return np.where(tt <= ts, r * (tt - t0), r * (ts - t0) + dieterich_count(np.maximum(tt - ts, 0.0), r, t_a, x))

        table["rate_theory_per_s"] = (n_of(edges[1:]) - n_of(edges[:-1])) / np.diff(edges)
    return table
