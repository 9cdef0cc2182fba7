"""Slip events from the solver's crossing log, for any law.

An event opens where the law's slip rate (the STZ plastic strain rate, the
rate-and-state slip velocity) rises through ``on`` times the drive rate
and closes where it falls back through ``off`` times it (the hysteresis is
applied by the solver while it locates the crossings on its dense output).
The log also carries the extremes of mu over the steps between crossings
and the exact stress extrema (slip rate = drive rate, i.e. d mu/dt = 0),
from which:

* peak stress: the largest stress between the end of the previous event
  (or the start) and the onset;
* minimum stress: the smallest stress between the onset and the next onset
  (or the end of the run), i.e. at the end of the post-slip decay;
* stress drop = peak - minimum (also divided by the pressure at onset);
  recurrence = onset minus previous onset; cycle phase = recurrence over
  the median recurrence (1 on a limit cycle, < 1 for an early event);
* the law's own columns from the state at onset and end (STZ: plastic
  strain released, chi at onset and its jump; rate and state: slip, and
  the change of ln theta), named by the law (:class:`triggering.model.base.Law`).

Events shorter than ``min_duration`` (s) are dropped (a flicker of the
rate through the thresholds is not a slip).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..solvers.base import L_KIND, L_OBS, L_T, L_Y0, ROW_SEGMENT_END, ROW_START
from .regime import RegimeCriteria
from .scan import (EV_DROP, EV_DROP_OVER_P, EV_DURATION, EV_END, EV_END_DRIVE, EV_LOW, EV_ONSET,
                   EV_ONSET_DRIVE, EV_PEAK, EV_PEAK_RATE, EV_PHASE, EV_RECURRENCE, N_SCALAR_ROWS, scan)


def may_be_empty(law) -> tuple[str, ...]:
    """Columns that may be NaN: those of the end of an event still open when
    the run ends, and the recurrence of the first event."""
    return ("end_time_s", f"end_{law.drive}", "duration_s", *law.event_state_columns, "recurrence_s",
            "cycle_phase")


@njit(cache=True)
def sampled(log, samples):
    """The trajectory (:func:`~triggering.solvers.base.traj_width` layout) at
    the sample times of ``trajectory: {every: dt}``, from the log: each
    sample is a breakpoint, so the row that starts the run or ends an
    interval there holds its state (the nearest such row, where a sample
    fell within round-off of another breakpoint and was merged with it).
    ``samples`` increase and lie within the run."""
    ny = log.shape[1] - L_Y0
    rows = np.empty(log.shape[0], dtype=np.int64)
    m = 0
    for r in range(log.shape[0]):
        k = int(log[r, L_KIND])
        if k == ROW_START or k == ROW_SEGMENT_END:
            rows[m] = r
            m += 1
    out = np.empty((samples.shape[0], ny + 2))
    j = 0
    for i in range(samples.shape[0]):
        s = samples[i]
        while j + 1 < m and abs(log[rows[j + 1], L_T] - s) <= abs(log[rows[j], L_T] - s):
            j += 1
        r = rows[j]
        out[i, 0] = log[r, L_T]
        for c in range(ny):
            out[i, 1 + c] = log[r, L_Y0 + c]
        out[i, ny + 1] = log[r, L_OBS]
    return out


def catalog(log: np.ndarray, law, drive_at, pressure_at, min_duration: float = 0.0) -> tuple[dict, dict]:
    """The event catalog (numpy columns, in this order; the drive, the state
    columns and the peak rate named by ``law``) and the located stress maxima and minima (d mu/dt = 0,
    columns time_s, stress_MPa, is_max, in time order) of ``log``, from one
    pass over it.  ``drive_at(t)`` maps time to the drive (total strain,
    load-point displacement), ``pressure_at(t)`` to the pressure (MPa) for
    the stresses s = mu p."""
    log = np.ascontiguousarray(log, dtype=float)
    t = log[:, L_T]
    return _tally(log, law, np.ascontiguousarray(pressure_at(t), dtype=float),
                  np.ascontiguousarray(drive_at(t), dtype=float), _NO_SEGMENTS, min_duration,
                  RegimeCriteria())[:2]


def tally(log: np.ndarray, law, timeline, min_duration: float = 0.0,
          criteria: RegimeCriteria = RegimeCriteria(), pressure_at=None) -> tuple[dict, dict, list[float]]:
    """:func:`catalog` of a run on ``timeline`` (its
    :class:`~triggering.experiment.schedule.Timeline`, which gives the drive
    and the pressure at each row), and the
    :func:`~triggering.analysis.regime.statistics` of the result under
    ``criteria``, all from one compiled pass.  ``pressure_at``: the
    pressure of each row where the timeline's is not it (stress
    perturbations, state jumps: :meth:`.schedule.Schedule.pressure_at`)."""
    tl = timeline
    log = np.ascontiguousarray(log, dtype=float)
    if pressure_at is not None:
        t = log[:, L_T]
        return _tally(log, law, np.ascontiguousarray(pressure_at(t), dtype=float),
                      np.ascontiguousarray(tl.strain_at(t), dtype=float), _NO_SEGMENTS, min_duration,
                      criteria)
    return _tally(log, law, _NONE, _NONE, (tl.t, tl.strain, tl.rate0, tl.slope, tl.pressure),
                  min_duration, criteria)


_NONE = np.zeros(0)
_NO_SEGMENTS = (_NONE,) * 5


def compile_catalog_pass() -> None:
    """Compile (or load from numba's cache) the catalog pass for the one
    signature :func:`_tally` calls it with, before a run needs it: a
    first run does it while another process compiles the kernel
    (:mod:`triggering.solvers.ahead`)."""
    from ..solvers.ahead import signature

    table, vector = np.zeros((1, 2)), np.zeros(1)
    scan.compile(signature(table, *(vector,) * 7, 0.0, 0, 0.0))


def _tally(log, law, p, drive, segments, min_duration, criteria):
    C, X, is_max, S = scan(log, p, drive, *segments, float(min_duration), int(criteria.cycles),
                           float(criteria.settle))
    k = C.shape[1]
    # cycle phase: recurrence over the median recurrence (no events: nothing to divide)
    if k:
        C[EV_PHASE] = C[EV_RECURRENCE] / (np.median(C[EV_RECURRENCE, 1:]) if k > 1 else np.nan)
    events = named_columns(C, law, np.arange(1, C.shape[1] + 1))
    return events, {"time_s": X[0], "stress_MPa": X[1], "is_max": is_max}, S.tolist()


def named_columns(C, law, number) -> dict:
    """The catalog's named columns of :func:`~.scan.scan`'s event array
    ``C`` (one column per event; its rows after the scalars: the state at
    onset, then at the end), ``number`` the events' numbers."""
    ny = (C.shape[0] - N_SCALAR_ROWS) // 2
    d = law.drive
    return {
        "event": number,
        "onset_time_s": C[EV_ONSET],
        f"onset_{d}": C[EV_ONSET_DRIVE],
        "end_time_s": C[EV_END],
        f"end_{d}": C[EV_END_DRIVE],
        "duration_s": C[EV_DURATION],
        "peak_stress_MPa": C[EV_PEAK],
        "min_stress_MPa": C[EV_LOW],
        "stress_drop_MPa": C[EV_DROP],
        "stress_drop_over_p": C[EV_DROP_OVER_P],
        **law.event_state(C[N_SCALAR_ROWS:N_SCALAR_ROWS + ny], C[N_SCALAR_ROWS + ny:]),
        law.peak_rate_column: C[EV_PEAK_RATE],
        "recurrence_s": C[EV_RECURRENCE],
        "cycle_phase": C[EV_PHASE],
    }


def event_columns(log: np.ndarray, law, drive_at, pressure_at, min_duration: float = 0.0) -> dict:
    """The event catalog as a dict of numpy columns (see :func:`catalog`)."""
    return catalog(log, law, drive_at, pressure_at, min_duration)[0]


def as_frame(columns: dict) -> pd.DataFrame:
    """The catalog's columns as a DataFrame, in the order :func:`catalog`
    builds them (passing ``columns=`` to pandas would reindex: 0.07 of the
    0.18 ms it takes for a short catalog)."""
    import pandas as pd     # here: a run that only needs the summary never loads pandas
    return pd.DataFrame(columns)


def event_table(log: np.ndarray, law, drive_at, pressure_at, min_duration: float = 0.0) -> pd.DataFrame:
    """One row per slip event (see :func:`catalog`)."""
    return as_frame(event_columns(log, law, drive_at, pressure_at, min_duration))
