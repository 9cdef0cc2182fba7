"""The one compiled pass over a run's crossing log: the event catalog, the
located stress extrema and the numbers the regime test reads, in arrays
(:func:`scan`); :mod:`.events` names the catalog's columns,
:mod:`.regime` decides from the statistics.

In one module because numba's cache checks only the file that defines a
function: whatever :func:`scan` calls is defined here, so that a change to
it recompiles :func:`scan`.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..solvers.base import (L_KIND, L_MAX_OBS, L_MAX_Y0, L_MIN_Y0, L_OBS, L_T, L_Y0, ROW_EXT_DOWN,
                            ROW_EXT_UP, ROW_OFF, ROW_ON)

# rows of the event array scan returns (one column per event)
(EV_ONSET, EV_END, EV_DURATION, EV_PEAK, EV_LOW, EV_DROP, EV_DROP_OVER_P, EV_PEAK_RATE, EV_RECURRENCE,
 EV_PHASE, EV_ONSET_DRIVE, EV_END_DRIVE, N_SCALAR_ROWS) = range(13)


@njit(cache=True)
def bisect_left(a, x):
    """np.searchsorted(a, x) (side "left") of a sorted array and a scalar."""
    lo, hi = 0, a.shape[0]
    while lo < hi:
        mid = (lo + hi) // 2
        if a[mid] < x:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(cache=True)
def bisect_right(a, x):
    """np.searchsorted(a, x, side="right") of a sorted array and a scalar."""
    lo, hi = 0, a.shape[0]
    while lo < hi:
        mid = (lo + hi) // 2
        if x < a[mid]:
            hi = mid
        else:
            lo = mid + 1
    return lo


@njit(cache=True)
def scan(log, p, drive, seg_t, seg_drive, seg_rate0, seg_slope, seg_p, min_duration, cycles, settle):
    """The crossing log, row by row, to the event catalog, the stress
    extrema and the regime statistics.  Events: one column per event, rows
    ``EV_ONSET`` ... ``EV_END_DRIVE``, then the state at onset and the state at
    the end (n rows each; NaN where an event is still open or has no
    predecessor); events shorter than ``min_duration`` dropped.  Extrema:
    rows time and stress, and whether each is a maximum.  Statistics:
    :func:`regime_statistics` under ``cycles`` and ``settle``.
    Stresses are mu times ``p``, the drive (strain, load-point displacement)
    ``drive``, both per log row; if they are empty, from the loading
    segments (:class:`~triggering.experiment.schedule.Timeline`: start times
    ``seg_t``, drive, rate, slope, pressure), as ``Timeline.strain_at`` and
    ``Timeline.pressure_at`` give them."""
    n = log.shape[0]
    ny = log.shape[1] - L_Y0
    if p.shape[0] == 0:
        p, drive = np.empty(n), np.empty(n)
        nseg = seg_rate0.shape[0]
        for r in range(n):
            t = log[r, L_T]
            # the segment a time on a breakpoint ends (searchsorted "left")
            g = min(max(bisect_left(seg_t, t) - 1, 0), nseg - 1)
            tau = t - seg_t[g]
            drive[r] = seg_drive[g] + seg_rate0[g] * tau + 0.5 * seg_slope[g] * tau * tau
            p[r] = seg_p[g]
    # per event: onset, end, peak, low, peak obs, p, onset drive, end drive, y onset, y end
    E = np.full((n, 8 + 2 * ny), np.nan)
    m = 0
    peak_run = -np.inf
    min_run = np.inf
    cur = -1
    for r in range(n):
        kind = int(log[r, L_KIND])
        v = log[r, L_MAX_Y0] * p[r]
        if v > peak_run:            # max()/min() of Python, NaN included
            peak_run = v
        v = log[r, L_MIN_Y0] * p[r]
        if v < min_run:
            min_run = v
        if cur >= 0 and log[r, L_MAX_OBS] > E[cur, 4]:
            E[cur, 4] = log[r, L_MAX_OBS]
        if kind == ROW_ON:
            if m > 0:
                E[m - 1, 3] = min_run
            cur = m
            m += 1
            E[cur, 0] = log[r, L_T]
            E[cur, 2] = peak_run
            E[cur, 4] = log[r, L_OBS]
            E[cur, 5] = p[r]
            E[cur, 6] = drive[r]
            for j in range(ny):
                E[cur, 8 + j] = log[r, L_Y0 + j]
            min_run = log[r, L_Y0] * p[r]
        elif kind == ROW_OFF and cur >= 0:
            E[cur, 1] = log[r, L_T]
            E[cur, 7] = drive[r]
            for j in range(ny):
                E[cur, 8 + ny + j] = log[r, L_Y0 + j]
            cur = -1
            peak_run = log[r, L_Y0] * p[r]
    if m > 0:
        E[m - 1, 3] = min_run
    # drop the short events, in place (a loop: boolean indexing costs
    # seconds of compilation for microseconds of run time)
    k = 0
    for i in range(m):
        if not (E[i, 1] - E[i, 0] < min_duration):
            for j in range(E.shape[1]):
                E[k, j] = E[i, j]
            k += 1
    C = np.empty((N_SCALAR_ROWS + 2 * ny, k))
    for i in range(k):
        C[EV_ONSET, i] = E[i, 0]
        C[EV_END, i] = E[i, 1]
        C[EV_DURATION, i] = E[i, 1] - E[i, 0]
        C[EV_PEAK, i] = E[i, 2]
        C[EV_LOW, i] = E[i, 3]
        C[EV_DROP, i] = E[i, 2] - E[i, 3]
        C[EV_DROP_OVER_P, i] = (E[i, 2] - E[i, 3]) / E[i, 5]
        C[EV_PEAK_RATE, i] = E[i, 4]
        C[EV_RECURRENCE, i] = E[i, 0] - E[i - 1, 0] if i > 0 else np.nan
        C[EV_ONSET_DRIVE, i] = E[i, 6]
        C[EV_END_DRIVE, i] = E[i, 7]
        for j in range(2 * ny):
            C[N_SCALAR_ROWS + j, i] = E[i, 8 + j]
    # cycle phase (recurrence over the median recurrence): by the caller,
    # numpy's median (a compiled one costs seconds of compilation)
    n_ext = 0
    for r in range(n):
        if log[r, L_KIND] == ROW_EXT_UP or log[r, L_KIND] == ROW_EXT_DOWN:
            n_ext += 1
    X = np.empty((2, n_ext))
    is_max = np.empty(n_ext, dtype=np.bool_)
    j = 0
    for r in range(n):
        if log[r, L_KIND] == ROW_EXT_UP or log[r, L_KIND] == ROW_EXT_DOWN:
            X[0, j] = log[r, L_T]
            X[1, j] = log[r, L_Y0] * p[r]
            is_max[j] = log[r, L_KIND] == ROW_EXT_UP
            j += 1
    S = regime_statistics(C[EV_RECURRENCE], C[EV_DROP], C[EV_END, 0] if k > 0 else np.nan, X[0], X[1],
                          cycles, settle)
    return C, X, is_max, S


# The numbers the tests read, from one compiled pass over the catalog and the
# stress extrema (:func:`regime_statistics`), by slot; NaN where a test does
# not apply (too few events or swings):
# the last `cycles` events after the first: spread of recurrence and of stress
# drop, mean stress drop and recurrence;
(ST_REC_SPREAD, ST_DROP_SPREAD, ST_DROP_MEAN, ST_REC_MEAN,
 # the stress swings (all of them: their number, whether the last is below
 # `settle`, how many are above it) and the last 2 `cycles` of them: spread of
 # size and of duration, mean size relative to the stress, mean size, period;
 ST_SWINGS, ST_LAST_SMALL, ST_BIG_SWINGS, ST_SWING_SPREAD, ST_SWING_DT_SPREAD, ST_SWING_REL,
 ST_SWING_MEAN, ST_SWING_PERIOD,
 # a run's end without a decision: the last 3 stress drops shrinking (1/0), the
 # last drop, the means of the last min(n, cycles) drops and recurrences;
 ST_SHRINKING, ST_LAST_DROP, ST_FINAL_DROP_MEAN, ST_FINAL_REC_MEAN,
 # all events, the first included (the summary's means)
 ST_MEAN_RECURRENCE, ST_MEAN_DROP, N_ST) = range(19)


@njit(cache=True)
def _sum(x):
    """np.add.reduce(x), to the bit: numpy's pairwise summation (blocks of
    up to 128 values summed in 8 partial sums; longer runs split in halves,
    a multiple of 8 on the left, and the halves' sums added).  The halving
    is walked with a stack (numba cannot cache a recursive function)."""
    # tasks: (start, length), or length -1: add the two sums on top of `sums`
    lo, ln = np.empty(128, np.int64), np.empty(128, np.int64)
    sums = np.empty(64)
    lo[0], ln[0] = 0, x.shape[0]
    nt, ns = 1, 0
    while nt:
        nt -= 1
        a, n = lo[nt], ln[nt]
        if n < 0:
            ns -= 1
            sums[ns - 1] += sums[ns]
        elif n <= 128:
            sums[ns] = _block_sum(x, a, n)
            ns += 1
        else:
            h = n // 2
            h -= h % 8
            lo[nt], ln[nt] = 0, -1
            lo[nt + 1], ln[nt + 1] = a + h, n - h
            lo[nt + 2], ln[nt + 2] = a, h
            nt += 3
    return 0.0 + sums[0]


@njit(cache=True)
def _block_sum(x, lo, n):
    """numpy's pairwise sum of n <= 128 values from x[lo]."""
    if n < 8:
        s = -0.0
        for i in range(lo, lo + n):
            s += x[i]
        return s
    r = x[lo:lo + 8].copy()
    i = 8
    while i < n - n % 8:
        for j in range(8):
            r[j] += x[lo + i + j]
        i += 8
    s = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while i < n:
        s += x[lo + i]
        i += 1
    return s


@njit(cache=True)
def _finite_mean(x):
    """Mean of the finite values of x (NaN if there is none), as np.mean
    of them."""
    if x.shape[0] == 1:
        return x[0] if np.isfinite(x[0]) else np.nan
    v = x[np.isfinite(x)]
    return _sum(v) / v.shape[0] if v.shape[0] else np.nan


@njit(cache=True)
def _spread(x):
    """std/|mean| of the finite values (inf for fewer than two or a zero
    mean), summed in order (as Python's sum)."""
    n = 0
    s = 0.0
    for a in x:
        if np.isfinite(a):
            s += a
            n += 1
    if n < 2:
        return np.inf
    m = s / n
    if m == 0:
        return np.inf
    q = 0.0
    for a in x:
        if np.isfinite(a):
            q += (a - m) * (a - m)
    return math.sqrt(q / n) / abs(m)


@njit(cache=True)
def _last(x, k):
    """x[-k:] (all of x for k = 0)."""
    return x[max(x.shape[0] - k, 0):] if k > 0 else x


@njit(cache=True)
def regime_statistics(recurrence, stress_drop, first_end, ext_time, ext_stress, cycles, settle):
    """The ``ST_*`` slots from the catalog's recurrences and stress drops
    (all events), the first event's end time (NaN: none, or still open) and
    the located stress extrema (time order).  The swings are those between
    successive extrema after the first event's stress minimum (the
    transient of first loading is not one)."""
    out = np.full(N_ST, np.nan)
    out[ST_MEAN_RECURRENCE] = _finite_mean(recurrence)
    out[ST_MEAN_DROP] = _finite_mean(stress_drop)
    rec, drop = recurrence[1:], stress_drop[1:]
    n = rec.shape[0]
    c = cycles
    if n >= c:
        out[ST_REC_SPREAD] = _spread(_last(rec, c))
        out[ST_DROP_SPREAD] = _spread(_last(drop, c))
        out[ST_REC_MEAN] = _finite_mean(_last(rec, c))
        out[ST_DROP_MEAN] = _finite_mean(_last(drop, c))
    if n >= 2:
        shrinking = n >= 3 and drop[n - 2] - drop[n - 3] < 0 and drop[n - 1] - drop[n - 2] < 0
        out[ST_SHRINKING] = 1.0 if shrinking else 0.0
        out[ST_LAST_DROP] = drop[n - 1]
        out[ST_FINAL_DROP_MEAN] = _finite_mean(_last(drop, min(n, c)))
        out[ST_FINAL_REC_MEAN] = _finite_mean(_last(rec, min(n, c)))
    t, s = ext_time, ext_stress
    if np.isfinite(first_end):
        # the extrema after the end, less the first
        k = bisect_right(t, first_end) + 1
        t, s = t[k:], s[k:]
    m = max(s.shape[0] - 1, 0)
    amp, dur, level = np.empty(m), np.empty(m), np.empty(m)
    big = 0
    for i in range(m):
        amp[i] = abs(s[i + 1] - s[i])
        dur[i] = t[i + 1] - t[i]
        a = abs(0.5 * (s[i + 1] + s[i]))
        level[i] = a if a >= 1e-300 or a != a else 1e-300      # np.maximum: NaN stays
        if amp[i] > settle * level[i]:
            big += 1
    out[ST_SWINGS] = m
    out[ST_BIG_SWINGS] = big
    out[ST_LAST_SMALL] = 1.0 if m == 0 or amp[m - 1] < settle * level[m - 1] else 0.0
    w = 2 * c
    if m >= w:
        amp, dur, level = _last(amp, w), _last(dur, w), _last(level, w)
        out[ST_SWING_SPREAD] = _spread(amp)
        # rises and drops take different times: compare alike
        a, b = _spread(dur[0::2]), _spread(dur[1::2])
        out[ST_SWING_DT_SPREAD] = b if b > a else a
        out[ST_SWING_REL] = _sum(amp / level) / w
        out[ST_SWING_MEAN] = _finite_mean(amp)
        out[ST_SWING_PERIOD] = _finite_mean(dur[0::2]) + _finite_mean(dur[1::2])
    return out




@njit(cache=True)
def _median(x):
    """np.median of a short 1-d array, to the bit (an insertion sort; NaN
    if any value is NaN, as numpy's)."""
    n = x.shape[0]
    s = np.empty(n)
    for i in range(n):
        v = x[i]
        if v != v:
            return np.nan
        j = i
        while j > 0 and s[j - 1] > v:
            s[j] = s[j - 1]
            j -= 1
        s[j] = v
    if n % 2 == 1:
        return s[n // 2]
    return (s[n // 2 - 1] + s[n // 2]) / 2.0


@njit(cache=True, nogil=True)
def scan_population(log, offsets, p, drive, min_duration, cycles, settle):
    """:func:`scan` of each fault of a population's flat log (fault k's rows
    from ``offsets[k]`` to ``offsets[k + 1]``), with ``p`` and ``drive`` per
    row: the events of all faults, one column each (:func:`scan`'s rows, the
    cycle phase filled in as :func:`~triggering.analysis.events._tally`
    does, over each fault's own recurrences), in fault order, with each
    event's fault and its number in the fault's catalog (from 1).  Returns
    (C, fault, number, m): the first m columns hold them."""
    ny = log.shape[1] - L_Y0
    n_on = 0
    for r in range(log.shape[0]):
        if log[r, L_KIND] == ROW_ON:
            n_on += 1
    C = np.empty((N_SCALAR_ROWS + 2 * ny, n_on))
    fault = np.empty(n_on, dtype=np.int64)
    number = np.empty(n_on, dtype=np.int64)
    none = np.empty(0)
    m = 0
    for k in range(offsets.shape[0] - 1):
        a, b = offsets[k], offsets[k + 1]
        has = False
        for r in range(a, b):
            if log[r, L_KIND] == ROW_ON:
                has = True
                break
        if not has:
            continue
        Ck = scan(log[a:b], p[a:b], drive[a:b], none, none, none, none, none, min_duration, cycles,
                  settle)[0]
        nk = Ck.shape[1]
        med = _median(Ck[EV_RECURRENCE, 1:]) if nk > 1 else np.nan
        for i in range(nk):
            for j in range(C.shape[0]):
                C[j, m + i] = Ck[j, i]
            C[EV_PHASE, m + i] = Ck[EV_RECURRENCE, i] / med
            fault[m + i] = k
            number[m + i] = i + 1
        m += nk
    return C, fault, number, m
