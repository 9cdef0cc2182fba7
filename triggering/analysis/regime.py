"""What kind of motion a run settles into.

Four regimes, decided from the slip events after the first one (the first
is the yield on initial loading, Fig. 3, and says nothing about the
regime), the located stress extrema, and the state now:

* **stick-slip** (a limit cycle, Fig. 4): the last ``cycles`` events have
  recurrences and stress drops that agree to a relative spread
  (std/mean) below ``spread``; or, for a cycle too gentle to reach the
  event threshold (45 MPa at 240/s, Fig. 6: slip rates up to 2x the
  imposed one), the last ``2 cycles`` stress swings between located
  extrema repeat in size and timing to that spread, and are larger than
  ``settle`` relative;
* **irregular**: ``4 * cycles`` events after the first without the last
  ``cycles`` of them meeting that test;
* **steady sliding** (a fixed point): no event is open, the plastic strain
  rate matches the imposed rate to ``settle`` and the stress has stopped
  moving, and after the first event's stress minimum (or from the start,
  if the first yield was too gentle to be an event: low rates under
  vibration) the stress had no further oscillation larger than ``settle``
  relative (it creeps onto the fixed point);
* **decaying oscillation** (a spiral onto the fixed point, Fig. 6 at
  45 MPa under vibration): settled like steady sliding, but only after
  stress oscillations, or events, that died out: the last swing between
  located extrema is below ``settle`` relative too (at any extremum the
  plastic rate equals the imposed one for an instant).

A regime is *certain* when its test holds and the forcing stays constant
for the rest of the run (an autonomous system on a limit cycle or at a
fixed point stays there).  A run that ends undecided is classified by
the test it comes closest to, and marked not certain.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .scan import (ST_BIG_SWINGS, ST_DROP_MEAN, ST_DROP_SPREAD, ST_FINAL_DROP_MEAN,
                   ST_FINAL_REC_MEAN, ST_LAST_DROP, ST_LAST_SMALL, ST_REC_MEAN, ST_REC_SPREAD,
                   ST_SHRINKING, ST_SWING_DT_SPREAD, ST_SWING_MEAN, ST_SWING_PERIOD, ST_SWING_REL,
                   ST_SWING_SPREAD, ST_SWINGS, regime_statistics)

# "elastic loading": no plastic flow at all (runner.qualified), not a fixed point
REGIMES = ("stick-slip", "irregular", "steady sliding", "decaying oscillation", "elastic loading")


@dataclass(frozen=True)
class RegimeCriteria:
    cycles: int = 5          # events that make a limit cycle
    spread: float = 1e-2     # their allowed std/mean of recurrence and stress drop
    settle: float = 1e-4     # relative distance from the fixed point that counts as settled


@dataclass(frozen=True)
class Regime:
    name: str
    certain: bool
    reason: str
    n_events: int
    amplitude_MPa: float = 0.0      # the cycle's stress drop (0 when sliding steadily)
    period_s: float = float("nan")  # its recurrence time

    def as_dict(self) -> dict:
        # no cycle, no period: None (JSON null, an empty cell), never NaN in summary.json
        period = self.period_s if math.isfinite(self.period_s) else None
        return {"regime": self.name, "regime_certain": self.certain, "regime_reason": self.reason,
                "cycle_amplitude_MPa": self.amplitude_MPa, "cycle_period_s": period}


def statistics(events, extrema, criteria: RegimeCriteria = RegimeCriteria()) -> list[float]:
    """:func:`regime_statistics` of an event catalog (a DataFrame or a dict of
    its columns) and the stress extrema of
    :func:`triggering.analysis.events.catalog`, as Python floats."""
    col = lambda d, k: np.ascontiguousarray(d[k], dtype=float)    # noqa: E731
    end = col(events, "end_time_s")
    return regime_statistics(col(events, "recurrence_s"), col(events, "stress_drop_MPa"),
                             float(end[0]) if len(end) else math.nan, col(extrema, "time_s"),
                             col(extrema, "stress_MPa"), int(criteria.cycles),
                             float(criteria.settle)).tolist()


def _settled_now(rate_ratio: float, stress_rate: float, in_event: bool, c: RegimeCriteria) -> bool:
    """The instantaneous part of settling: no slip under way, the plastic
    rate at the imposed one and the stress at rest, to ``settle``."""
    return (not in_event) and abs(rate_ratio - 1.0) < c.settle and stress_rate < c.settle


def may_decide(n_onsets: int, n_extrema: int, *, rate_ratio: float, stress_rate: float,
               in_event: bool, criteria: RegimeCriteria = RegimeCriteria()) -> bool:
    """A necessary condition for :func:`classify` to decide, cheap enough to
    test at every chunk end before the event catalog is built: settled now,
    or enough onsets (or located extrema) for its limit-cycle tests."""
    c = criteria
    return (_settled_now(rate_ratio, stress_rate, in_event, c) or n_onsets > c.cycles
            or n_extrema > 2 * c.cycles)


def classify(events, extrema, *, rate_ratio: float, stress_rate: float, in_event: bool,
             forcing_constant: bool, criteria: RegimeCriteria = RegimeCriteria(),
             stats: list[float] | None = None) -> Regime | None:
    """The regime, or None if none of the tests holds yet.

    ``events``: the event catalog (a DataFrame or a dict of its columns);
    ``extrema``: the stress extrema of :func:`triggering.analysis.events.catalog`;
    ``rate_ratio``: plastic over imposed strain rate now; ``stress_rate``:
    relative stress change per unit strain now; ``in_event``: a slip is
    under way; ``forcing_constant``: nothing changes in the loading or
    vibration from now on; ``stats``: their :func:`statistics` under
    ``criteria``, if already at hand (:func:`triggering.analysis.events.tally`).
    """
    c = criteria
    st = statistics(events, extrema, c) if stats is None else stats
    n_all = len(events["onset_time_s"])
    n = max(n_all - 1, 0)
    if n >= c.cycles:
        s_rec, s_drop = st[ST_REC_SPREAD], st[ST_DROP_SPREAD]
        if s_rec < c.spread and s_drop < c.spread:
            return Regime("stick-slip", forcing_constant,
                          f"the last {c.cycles} events repeat: spread of recurrence {s_rec:.1e}, "
                          f"of stress drop {s_drop:.1e}", n_all, st[ST_DROP_MEAN], st[ST_REC_MEAN])
        if n >= 4 * c.cycles:
            return Regime("irregular", forcing_constant,
                          f"{n} events after the first without a limit cycle: spread of the last "
                          f"{c.cycles} recurrences {s_rec:.1e}, stress drops {s_drop:.1e}", n_all,
                          st[ST_DROP_MEAN], st[ST_REC_MEAN])
    m = 2 * c.cycles
    if st[ST_SWINGS] >= m:
        s_amp, s_dt, rel = st[ST_SWING_SPREAD], st[ST_SWING_DT_SPREAD], st[ST_SWING_REL]
        if s_amp < c.spread and s_dt < c.spread and rel > c.settle:
            return Regime("stick-slip", forcing_constant,
                          f"the last {m} stress swings repeat ({rel:.1e} of the stress, "
                          f"spread {s_amp:.1e} in size, {s_dt:.1e} in duration); "
                          f"{n} events after the first", n_all, st[ST_SWING_MEAN], st[ST_SWING_PERIOD])
    # At every stress extremum gdot_pl = gdot and the stress stands still for
    # an instant: an oscillation only counts as settled once its last swing
    # has died out too.
    if _settled_now(rate_ratio, stress_rate, in_event, c) and st[ST_LAST_SMALL]:
        big = int(st[ST_BIG_SWINGS])
        if n == 0 and big == 0:
            how = ("one slip on first loading, then a monotone approach" if n_all else
                   "no slip event (the first yield is gentler than the event threshold), a monotone "
                   "approach")
            return Regime("steady sliding", forcing_constant, how + " to steady sliding", n_all)
        return Regime("decaying oscillation", forcing_constant,
                      f"settled onto steady sliding after {n} more events and {big} stress "
                      f"swings", n_all)
    return None


def classify_final(events, extrema, *, rate_ratio: float, stress_rate: float, in_event: bool,
                   criteria: RegimeCriteria = RegimeCriteria(), undecided: bool = False,
                   stats: list[float] | None = None) -> Regime:
    """Best guess at the end of a run that no test decided (not certain);
    ``undecided``: :func:`classify` already found no regime here; ``stats``
    as for :func:`classify`."""
    st = statistics(events, extrema, criteria) if stats is None else stats
    r = None if undecided else classify(events, extrema, rate_ratio=rate_ratio,
                                        stress_rate=stress_rate, in_event=in_event,
                                        forcing_constant=False, criteria=criteria, stats=st)
    if r is not None:
        return r
    n_all = len(events["onset_time_s"])
    n = n_all - 1
    if n >= 2:
        if st[ST_SHRINKING]:
            return Regime("decaying oscillation", False,
                          "stress drops still shrinking when the run ended", n_all, st[ST_LAST_DROP])
        return Regime("stick-slip", False,
                      f"{n} events after the first; the limit-cycle test did not converge before "
                      "the run ended", n_all, st[ST_FINAL_DROP_MEAN], st[ST_FINAL_REC_MEAN])
    return Regime("steady sliding" if n <= 0 else "decaying oscillation", False,
                  "not yet settled when the run ended", n_all)
