"""From an experiment's strain-based description to the solver's time axis.

The loading segments make total strain a piecewise-linear function of time;
vibration windows given in strain are mapped through it.  The union of all
segment and window boundaries are the breakpoints: between two of them the
forcing (shear rate, rho, chi_tilde) is constant, which is what one
:class:`~triggering.solvers.base.Interval` holds.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.stz import pack_forcing
from ..solvers.base import Interval
from .spec import Experiment

# chi_tilde where no vibration acts; it multiplies rho = 0, so it is inert
# (paper Sec. V.C: chi_tilde(rho = 0) = 0.2).
CHI_TILDE_UNVIBRATED = 0.2


@dataclass(frozen=True)
class Schedule:
    knot_t: np.ndarray          # times of the loading-segment boundaries (s)
    knot_strain: np.ndarray     # total strain there
    intervals: tuple[Interval, ...]

    def strain_at(self, t):
        return np.interp(t, self.knot_t, self.knot_strain)

    def time_at(self, strain):
        return np.interp(strain, self.knot_strain, self.knot_t)

    @property
    def breakpoints(self) -> np.ndarray:
        return np.array([iv.t0 for iv in self.intervals] + [self.intervals[-1].t1])

    def forcing_at(self, t, index: int) -> np.ndarray:
        """Component ``index`` of the forcing at times ``t`` (right-continuous)."""
        bp = self.breakpoints
        k = np.clip(np.searchsorted(bp, t, side="right") - 1, 0, len(self.intervals) - 1)
        values = np.array([iv.F[index] for iv in self.intervals])
        return values[k]


def build_schedule(exp: Experiment) -> Schedule:
    strains = [0.0] + [seg.until_strain for seg in exp.loading]
    times = [0.0]
    for seg, s0 in zip(exp.loading, strains):
        times.append(times[-1] + (seg.until_strain - s0) / seg.shear_rate)
    knot_t, knot_s = np.array(times), np.array(strains)

    def t_of(strain: float) -> float:
        return float(np.interp(strain, knot_s, knot_t))

    final = knot_s[-1]
    cuts = set(times)
    windows = []
    for w in exp.vibration:
        s0, s1 = min(w.start_strain, final), min(w.end_strain, final)
        if s1 > s0:
            windows.append((t_of(s0), t_of(s1), w))
            cuts.update((t_of(s0), t_of(s1)))
    bp = np.array(sorted(cuts))
    intervals = []
    for a, b in zip(bp[:-1], bp[1:]):
        if not b > a:
            continue
        mid = 0.5 * (a + b)
        seg = exp.loading[min(int(np.searchsorted(knot_t, mid)) - 1, len(exp.loading) - 1)]
        active = [w for (ta, tb, w) in windows if ta <= mid < tb]
        rho = sum(w.rho for w in active)
        chi_tilde = max(active, key=lambda w: w.rho).chi_tilde if active else CHI_TILDE_UNVIBRATED
        rate = seg.shear_rate
        intervals.append(Interval(
            t0=float(a), t1=float(b), F=pack_forcing(rate, rho, chi_tilde),
            thr_on=exp.events.on * rate, thr_off=exp.events.off * rate, thr_ext=rate))
    return Schedule(knot_t, knot_s, tuple(intervals))
