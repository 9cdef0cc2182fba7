"""From an experiment's description to the solver's breakpoint table.

1. The loading segments give the time axis: total strain, shear rate and
   pressure as functions of time (:class:`Timeline`).
2. Pulses placed by strain are mapped to time through it (the first time
   the strain is reached), trains are expanded, records are read.
3. Every point where the forcing is not smooth is a breakpoint: segment
   ends, window edges, taper joints, Gaussian centres and cut points,
   every sample of a record.  Between two breakpoints the forcing is one
   row of :mod:`triggering.model.forcing`.
"""
from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..model.forcing import (COMPONENT_NORMAL, COMPONENT_SHEAR, FT_GDOT, FT_GDOT_SLOPE,
                             FT_NPULSE, FT_NSTRESS, FT_PULSE0, FT_RHO, FT_RHO_SLOPE, FT_SIG,
                             FT_SIG_SLOPE, FT_STRESS, FT_T0, FT_TAU, FT_TAU_RATE, FT_W, FT_W_SLOPE,
                             GAUSS_CUT, KIND_GAUSSIAN, KIND_TUKEY, PK_AMP, PK_AUX, PK_END,
                             PK_START, PULSE_STRIDE, forcing_at, stress_perturbation)
from ..solvers.base import IntervalTable
from .spec import Experiment, Pulse, WaveformPulse, once


_EPS4 = 4.0 * np.finfo(float).eps


class ScheduleError(ValueError):
    """A loading or pulse that cannot be placed; ``key`` is its spec path."""

    def __init__(self, key: str, message: str):
        self.key = key
        super().__init__(message)


@dataclass(frozen=True)
class Timeline:
    """The loading history on the time axis: segment i runs from t[i] to
    t[i+1] with drive rate rate0[i] + slope[i] (t - t[i]) at pressure[i].
    The drive is the law's (:attr:`triggering.model.base.Law.drive`): here
    called ``strain`` throughout, it is the total shear strain for STZ and
    the load-point displacement (m) for rate and state."""
    t: np.ndarray
    strain: np.ndarray
    rate0: np.ndarray
    slope: np.ndarray
    pressure: np.ndarray
    ref_rate: np.ndarray      # the rate event thresholds refer to, per segment
    one_pressure: bool        # the same pressure in every segment

    @property
    def t_end(self) -> float:
        return float(self.t[-1])

    @property
    def final_strain(self) -> float:
        return float(self.strain[-1])

    def segment_of(self, t, ends: bool = True):
        n = len(self.rate0)
        if isinstance(t, float):       # a scalar: Python ints, not numpy's ufuncs
            return 0 if n == 1 else min(max(int(self.t.searchsorted(
                t, side="left" if ends else "right")) - 1, 0), n - 1)
        if n == 1:     # one loading segment: no search
            return np.zeros(np.shape(t), dtype=np.intp) if np.ndim(t) else 0
        k = self.t.searchsorted(t, side="left" if ends else "right") - 1
        # np.minimum/np.maximum: np.clip's Python wrapper costs more than the search
        return np.minimum(np.maximum(k, 0), n - 1)

    def strain_at(self, t):
        if isinstance(t, float):       # a scalar: the same arithmetic on Python floats
            k = self.segment_of(t)
            tau = t - float(self.t[k])
            return (float(self.strain[k]) + float(self.rate0[k]) * tau
                    + 0.5 * float(self.slope[k]) * tau * tau)
        t = np.asarray(t, dtype=float)
        # one segment: its scalars broadcast (the same values as a gather)
        k = 0 if len(self.rate0) == 1 else self.segment_of(t)
        tau = t - self.t[k]
        return self.strain[k] + self.rate0[k] * tau + 0.5 * self.slope[k] * tau * tau

    def rate_at(self, t, ends: bool = False):
        if isinstance(t, float):       # a scalar: the same arithmetic on Python floats
            k = self.segment_of(t, ends)
            return float(self.rate0[k]) + float(self.slope[k]) * (t - float(self.t[k]))
        k = 0 if len(self.rate0) == 1 else self.segment_of(t, ends)
        return self.rate0[k] + self.slope[k] * (np.asarray(t) - self.t[k])

    def pressure_at(self, t, ends: bool = True):
        if self.one_pressure and np.ndim(t):     # no search for what is the same everywhere
            return np.full(np.shape(t), self.pressure[0])
        return self.pressure[self.segment_of(t, ends)]

    def times_at(self, strains) -> np.ndarray:
        """First time the total strain reaches each of ``strains`` (inf if never)."""
        x = np.asarray(strains, dtype=float)
        k = np.clip(np.searchsorted(self.strain, x, side="left") - 1, 0, len(self.rate0) - 1)
        d = x - self.strain[k]
        r0, s = self.rate0[k], self.slope[k]
        with np.errstate(invalid="ignore", divide="ignore"):
            t = self.t[k] + 2.0 * d / (r0 + np.sqrt(r0 * r0 + 2.0 * s * d))
        t[x <= self.strain[0]] = self.t[0]
        t[x > self.strain[-1]] = np.inf
        return t

    def time_at(self, strain: float) -> float:
        """First time the total strain reaches ``strain`` (inf if never)."""
        return float(self.times_at([strain])[0])


def build_timeline(exp: Experiment) -> Timeline:
    t, strain, rate0, slope, pressure = [0.0], [0.0], [], [], []
    p = exp.pressure
    for i, seg in enumerate(exp.loading):
        r0 = seg.rate
        r1 = seg.rate_end if seg.rate_end is not None else r0
        if seg.pressure is not None:
            p = seg.pressure
        if seg.until_drive is not None:
            d = seg.until_drive - strain[-1]
            if not d > 0:
                raise ScheduleError(f"loading[{i}].{exp.loading_keys[2]}",
                                    f"expected a {_drive_name(exp)} beyond the {strain[-1]:.6g} "
                                    f"reached before this segment, got {seg.until_drive:g}")
            if r0 + r1 <= 0:
                raise ScheduleError(f"loading[{i}].{exp.loading_keys[2]}",
                                    f"a hold ({_rate_name(exp)} 0) never reaches a {_drive_name(exp)}: "
                                    "end it with until_time or duration")
            T = 2.0 * d / (r0 + r1)
        elif seg.until_time is not None:
            T = seg.until_time - t[-1]
            if not T > 0:
                raise ScheduleError(f"loading[{i}].until_time", f"expected a time after this segment's "
                                    f"start ({t[-1]:.9g} s), got {seg.until_time:g}")
        else:
            T = seg.duration
        rate0.append(r0)
        slope.append((r1 - r0) / T)
        pressure.append(p)
        # the strain a segment ends at is exact, not accumulated
        strain.append(seg.until_drive if seg.until_drive is not None else strain[-1] + 0.5 * (r0 + r1) * T)
        t.append(t[-1] + T)
    ref = [max(a, a + b * (t1 - t0)) for a, b, t0, t1 in zip(rate0, slope, t[:-1], t[1:])]
    moving = [k for k, r in enumerate(ref) if r > 0]
    if not moving:
        raise ScheduleError("loading", f"expected at least one segment with a {_rate_name(exp)} > 0")
    # holds take the event thresholds of the last moving segment (or the first, if they lead)
    for k in range(len(ref)):
        if ref[k] == 0:
            before = [j for j in moving if j < k]
            ref[k] = ref[before[-1]] if before else ref[moving[0]]
    # two arrays, their rows the fields (a run builds one timeline: each array costs)
    ends, segs = np.array((t, strain)), np.array((rate0, slope, pressure, ref))
    return Timeline(ends[0], ends[1], segs[0], segs[1], segs[2], segs[3],
                    pressure.count(pressure[0]) == len(pressure))


def _drive_name(exp: Experiment) -> str:
    return exp.schema.drive_name


def _rate_name(exp: Experiment) -> str:
    return exp.schema.rate_name


# --- pulses -------------------------------------------------------------

def _start(p, tl: Timeline, key: str) -> float:
    if p.start_time is not None:
        return p.start_time
    t = tl.time_at(p.start_strain)
    if not math.isfinite(t):
        raise ScheduleError(f"{key}.start_strain", f"expected a strain reached by the loading "
                            f"(up to {tl.final_strain:.6g}), got {p.start_strain:g}")
    return t


def pulse_times(p: Pulse, tl: Timeline, key: str) -> list[tuple[float, float]]:
    """[start, end] in seconds of each repetition of ``p``."""
    if p.kind == "gaussian":
        c = p.center_time if p.center_time is not None else tl.time_at(p.center_strain)
        if not math.isfinite(c):
            raise ScheduleError(f"{key}.center_strain", f"expected a strain reached by the loading "
                                f"(up to {tl.final_strain:.6g}), got {p.center_strain:g}")
        a, b = c - GAUSS_CUT * p.sigma, c + GAUSS_CUT * p.sigma
    else:
        a = _start(p, tl, key)
        if p.end_time is not None:
            b = p.end_time
        elif p.end_strain is not None:
            b = tl.time_at(p.end_strain)
            if not math.isfinite(b):
                b = math.inf      # runs to the end of the loading
        else:
            b = a + p.duration
        if not b > a:
            which = "end_time" if p.end_time is not None else "end_strain"
            raise ScheduleError(f"{key}.{which}", f"expected the pulse to end after it starts "
                                f"(t = {a:.9g} s), it ends at t = {b:.9g} s")
    period = p.period or 0.0
    if p.count > 1 and not period > 0:
        raise ScheduleError(f"{key}.period", "a train (count > 1) needs a period > 0 (s)")
    return [(a + k * period, b + k * period) for k in range(p.count)]


def pulse_shape(p, a: float, b: float) -> tuple[float, float, float, np.ndarray]:
    """An analytic pulse (Hann, Tukey or Gaussian, vibration or stress) on
    [a, b] as a forcing row holds it: its kind code, shape parameter (taper
    or sigma) and time scale, and the breakpoints where it is not smooth
    (the ends, the taper joints or the Gaussian's centre)."""
    if p.kind == "gaussian":
        return KIND_GAUSSIAN, p.sigma, p.sigma, np.array([a, 0.5 * (a + b), b])
    taper = 1.0 if p.kind == "hann" else p.taper
    half = 0.5 * taper * (b - a)
    return KIND_TUKEY, taper, half if half > 0 else b - a, np.array([a, a + half, b - half, b])


@functools.lru_cache(maxsize=32)
def read_record(file: str, seed_id, response, bandpass, units):
    """Memoised :func:`.waveform.read_intensity` (validation and the run read
    the same record)."""
    from .waveform import read_intensity
    return read_intensity(file, seed_id=seed_id, response=response, bandpass=bandpass, units=units)


def record_rho(w: WaveformPulse, tl: Timeline, key: str) -> tuple[np.ndarray, np.ndarray]:
    """Model times and rho of every sample of a record."""
    rec = read_record(w.file, w.seed_id, w.response, w.bandpass, w.units)
    t = _start(w, tl, key) + w.time_scale * rec.t
    if w.rho_peak is not None:
        peak = float(np.max(rec.intensity))
        rho = w.rho_peak * rec.intensity / peak if peak > 0 else np.zeros_like(rec.intensity)
    else:
        # rho per unit acceleration amplitude; I ~ acceleration / (4 pi^2)
        rho = w.rho_per_m_s2 * 4.0 * math.pi ** 2 * rec.intensity
    return t, rho


# --- the table ----------------------------------------------------------

_NONE = np.zeros(0)


@dataclass(frozen=True)
class Schedule:
    """The timeline and the breakpoint table; with stress perturbations
    (issue 12), the static steps (``shear_steps``, ``normal_steps``: their
    times and running sums in MPa, see :func:`.stress.steps_before`) and
    the components perturbed (``stress_components``); ``end_jumps``:
    sampled forcing (records, tables) starts or ends inside the run with a
    nonzero value, a jump there (issue 21)."""
    timeline: Timeline
    table: IntervalTable
    shear_steps: tuple = (_NONE, _NONE)
    normal_steps: tuple = (_NONE, _NONE)
    stress_components: frozenset = frozenset()
    end_jumps: bool = False         # sampled forcing jumps at its first or last sample

    def strain_at(self, t):
        return self.timeline.strain_at(t)

    def time_at(self, strain):
        return self.timeline.time_at(strain)

    def rho_at(self, t) -> np.ndarray:
        """rho at times t; a repeated time (the second row at a jump, as in
        :meth:`pressure_at`) reads the interval that starts there."""
        t = np.asarray(t, dtype=float)
        return _rho_series(np.atleast_1d(t), np.atleast_1d(self._rows(t)), self.table.F).reshape(t.shape)

    def _rows(self, t: np.ndarray, after=None) -> np.ndarray:
        """The interval of each time of ``t``: the one a breakpoint ends,
        the one it starts where ``after`` (or, by default, where a time
        repeats: the second row at a jump)."""
        idx = self.table.interval_of(t)
        if after is None:
            after = _repeated(t)
        if after is not None:
            idx = np.where(after, self.table.interval_of(t, ends=False), idx)
        return idx

    def initial_state(self, exp) -> np.ndarray:
        """``exp``'s initial state with whatever perturbation there is at
        t = 0 applied (a step at 0, a record, table or pulse already under
        way): the law's jump from the unperturbed row to the first.  The
        run starts after that jump; the trajectory's first row shows it."""
        law = exp.law
        y = law.initial_state(exp)
        if self.stress_components:
            from ..solvers.calls import FN_JUMP, jump_state     # the law's callback, compiled once
            jump_state(law.callbacks.addresses[FN_JUMP], y, law.pack(exp, float(self.timeline.pressure[0])),
                       self.table.P[0])
        return y

    def row_at(self, t: float) -> int:
        """Index of the breakpoint at time t (the interval starting there)."""
        return int(np.searchsorted(self.table.t_edges, t, side="left"))

    def rows_at(self, times) -> list[int]:
        """:meth:`row_at` of each of ``times``."""
        return np.searchsorted(self.table.t_edges, np.asarray(times, dtype=float), side="left").tolist()

    def constant_from(self) -> np.ndarray:
        """Per interval: the forcing and parameters do not change from its
        start to the end of the run."""
        tb = self.table
        F = tb.F[:, 1:]                   # FT_T0 (column 0) differs by construction
        step_same = np.ones(len(tb), dtype=bool)
        step_same[:-1] = np.all(F[:-1] == F[1:], axis=1) & np.all(tb.P[:-1] == tb.P[1:], axis=1)
        ok = step_same & (tb.tscale == 0)
        return np.logical_and.accumulate(ok[::-1])[::-1]   # ok here and at every later row

    def pressure_at(self, t) -> np.ndarray:
        """Pressure (the normal stress, for rate and state) at times t,
        perturbations included; a time on a breakpoint has the pressure of
        the interval it ends (the state there is the one before any step),
        except where it repeats in ``t``: a log or trajectory holds a state
        jump as two rows at one time, the second after the jump."""
        t = np.asarray(t, dtype=float)
        after = _repeated(t) if self.jumps else None
        p = self.timeline.pressure_at(t, ends=True)
        if after is not None:
            p = np.where(after, self.timeline.pressure_at(t, ends=False), p)
        if "normal" not in self.stress_components:
            return p
        return p + self.stress_perturbation_at(t)[1]

    @once
    def jumps(self) -> bool:
        """The state may jump at a breakpoint (pressure or stress steps, the
        ends of sampled forcing)."""
        return bool(len(self.shear_steps[0]) or len(self.normal_steps[0])
                    or not self.timeline.one_pressure or self.end_jumps)

    def stress_perturbation_at(self, t) -> tuple[np.ndarray, np.ndarray]:
        """(shear, normal) stress perturbation (MPa) at times t: the steps
        so far plus the transients; zeros where there are none."""
        from .stress import steps_before
        t = np.asarray(t, dtype=float)
        if not self.stress_components:
            return np.zeros(t.shape), np.zeros(t.shape)
        # the second row at a jump's time is after it (pressure_at), and so
        # is the run's start: jumps at t = 0 are in the initial state
        after = _repeated(t)
        start = t == self.table.t_edges[0]
        if np.any(start):
            after = start if after is None else after | start
        tau, sig = _stress_series(np.atleast_1d(t), np.atleast_1d(self._rows(t, after)), self.table.F)
        tau = tau + steps_before(t.ravel(), *self.shear_steps, after)
        sig = sig + steps_before(t.ravel(), *self.normal_steps, after)
        return tau.reshape(t.shape), sig.reshape(t.shape)

    def stress_columns(self, t) -> dict:
        """The trajectory's perturbation columns (only those perturbed)."""
        if not self.stress_components:
            return {}
        tau, sig = self.stress_perturbation_at(t)
        out = {}
        if "shear" in self.stress_components:
            out["shear_stress_perturbation_MPa"] = tau
        if "normal" in self.stress_components:
            out["normal_stress_perturbation_MPa"] = sig
        return out


@njit(cache=True)
def _rho_series(t, idx, Fs):
    out = np.empty(t.shape[0])
    for i in range(t.shape[0]):
        out[i] = forcing_at(t[i], Fs[idx[i]])[1]
    return out


def _repeated(t: np.ndarray) -> np.ndarray | None:
    """Where a series of times repeats the previous one (None: nowhere)."""
    if t.ndim != 1 or t.size < 2:
        return None
    rep = np.empty(t.size, dtype=bool)
    rep[0] = False
    np.equal(t[1:], t[:-1], out=rep[1:])
    return rep if rep.any() else None


@njit(cache=True)
def _stress_series(t, idx, Fs):
    """The transient (shear, normal) stress perturbations at times t."""
    tau = np.empty(t.shape[0])
    sig = np.empty(t.shape[0])
    for i in range(t.shape[0]):
        tau[i], _, sig[i], _ = stress_perturbation(t[i], Fs[idx[i]])
    return tau, sig


def build_schedule(exp: Experiment, extra_times=(), timeline: Timeline | None = None) -> Schedule:
    """The breakpoint table of ``exp``; ``extra_times`` (s) are added as
    breakpoints (places where a run may pause: chunk ends, branch points,
    trajectory samples).  ``timeline``: ``exp``'s, if already built.

    Pulses are placed here (in Python, where a misplaced one is reported by
    its key); the table itself is assembled by :func:`_assemble`."""
    tl = build_timeline(exp) if timeline is None else timeline
    t_end = tl.t_end
    cuts = [tl.t, np.asarray(extra_times, dtype=float)]
    windows, pulses, rec_t, rec_rho, rec_inv_ct = [], [], [], [], []
    for i, v in enumerate(exp.vibration):
        key = f"vibration[{i}]"
        inv_ct = 1.0 / v.chi_tilde
        if isinstance(v, WaveformPulse):
            tr, rr = record_rho(v, tl, key)
            rec_t.append(tr)
            rec_rho.append(rr)
            rec_inv_ct.append(inv_ct)
            cuts.append(tr[(tr > 0) & (tr < t_end)])
            continue
        for a, b in pulse_times(v, tl, key):
            if v.kind == "window":
                windows.append((a, b, v.rho, inv_ct))
                cuts.append(np.array([a, b]))
            else:
                kind, shape, scale, joints = pulse_shape(v, a, b)
                pulses.append((kind, a, b, v.rho, shape, inv_ct, scale))
                cuts.append(joints)
    # one parameter row per loading segment (pack once per distinct pressure)
    law = exp.law
    pressures = tl.pressure.tolist()
    rows = {pr: law.pack(exp, pr) for pr in dict.fromkeys(pressures)}
    P_seg = np.array([rows[pr] for pr in pressures])
    placed = None
    if exp.stress:
        from .stress import place_stress
        placed = place_stress(exp.stress, tl, t_end)
        cuts += placed.cuts
    srec = placed.records if placed else []
    candidates = np.concatenate(cuts)
    candidates.sort()                    # in place: np.sort copies, through a Python wrapper
    bp, F, P, thr, tscale = _assemble(
        candidates, t_end, tl.t, tl.rate0, tl.slope, tl.ref_rate, P_seg,
        np.array(windows, dtype=float).reshape(-1, 4) if windows else _NO_WINDOWS,
        np.array(pulses, dtype=float).reshape(-1, 7) if pulses else _NO_PULSES,
        *_records(rec_t, rec_rho, rec_inv_ct), float(exp.events.on), float(exp.events.off),
        placed.pulse_array() if placed else _NO_PULSES,
        *_records([r[0] for r in srec], [r[1] for r in srec], [r[2] for r in srec]))
    # sampled forcing jumps at its first and last samples (issue 21): flag those rows
    ends = [j for tr, rr in zip(rec_t, rec_rho) for j in _end_jumps(tr, rr, t_end)]
    ends += [j for r in srec for j in _end_jumps(r[0], r[1], t_end)]
    if ends:
        P = P.copy()
        P[_rows_starting(bp, [j[0] for j in ends]), exp.law.stress_slots[3]] = 1.0
    if placed is None:
        return Schedule(tl, AssembledTable(bp, F, P, thr, tscale), end_jumps=bool(ends))
    shear, normal = placed.step_arrays("shear"), placed.step_arrays("normal")
    P = _stress_rows(exp, tl, bp, F, P, shear, normal, placed)
    return Schedule(tl, AssembledTable(bp, F, P, thr, tscale), shear, normal,
                    frozenset(placed.components), bool(ends))


def _end_jumps(t: np.ndarray, v: np.ndarray, t_end: float) -> list[tuple[float, float]]:
    """(time, jump) of a sampled forcing (times ``t``, values ``v``) at its
    first and last samples where they fall inside the run (0, t_end): up by
    its first value, down by its last.  One that starts at or before 0 is
    in the initial state (:meth:`Schedule.initial_state`)."""
    out = []
    if 0.0 < t[0] < t_end and v[0] != 0.0:
        out.append((float(t[0]), float(v[0])))
    if 0.0 < t[-1] < t_end and v[-1] != 0.0:
        out.append((float(t[-1]), -float(v[-1])))
    return out


def _rows_starting(bp: np.ndarray, times) -> np.ndarray:
    """The interval that starts at each of ``times`` (breakpoints, or
    within round-off of one it was merged with)."""
    mid = 0.5 * (bp[:-1] + bp[1:])
    return np.minimum(np.searchsorted(mid, np.asarray(times, dtype=float)), len(mid) - 1)


class AssembledTable(IntervalTable):
    """An :class:`~triggering.solvers.base.IntervalTable` as
    :func:`_assemble` makes it: increasing breakpoints and one row per
    interval by construction, so not checked again (every run builds one)."""

    def _check(self):
        pass


# no vibration or stress: the empty arrays _assemble is given (made once, not per run)
_NO_WINDOWS, _NO_PULSES = np.zeros((0, 4)), np.zeros((0, 7))
_NO_RECORDS = np.zeros(1, dtype=np.int64)      # the offsets of no record


def _records(times, values, codes):
    """Sampled records as _assemble takes them: concatenated times and
    values, the offsets that split them, one code each."""
    if not times:
        return _NONE, _NONE, _NO_RECORDS, _NONE
    off = np.array([0, *itertools.accumulate(len(r) for r in times)], dtype=np.int64)
    return np.concatenate(times), np.concatenate(values), off, np.array(codes, dtype=float)


def _stress_rows(exp, tl, bp, F, P, shear, normal, placed) -> np.ndarray:
    """The parameter rows with the static stress: normal steps change the
    row's pressure (packed anew), and the law's stress slots get the static
    shear stress (the steps, the jumps of sampled stress at its ends, and
    the transient shear at t = 0, which the initial state takes), the
    transient normal stress at each interval's start and its jump there
    (what ``jump`` needs).  Refuses a normal stress that could reach zero
    (a bound: the steps, the records' ends and every negative pulse
    overlapping an interval at its peak)."""
    from .stress import COMPONENT_CODE, steps_before
    law = exp.law
    a, b = bp[:-1], bp[1:]
    mid = 0.5 * (a + b)
    i_tau, i_sig, i_sig_jump, i_flag = law.stress_slots
    flags = P[:, i_flag].copy()
    P = P.copy()
    pressure = tl.pressure_at(mid)
    if len(normal[0]):
        pressure = pressure + steps_before(mid, *normal)
        packed = {}
        for k, pr in enumerate(pressure.tolist()):
            if pr > 0 and pr not in packed:
                packed[pr] = law.pack(exp, pr)
            if pr > 0:
                P[k] = packed[pr]
    idx = np.arange(len(a))
    tau_a, sig_a = _stress_series(a, idx, F)
    # the ends of sampled stress: jumps of its value, which the rates do not carry
    ends = {c: sorted(j for t, v, code in placed.records if code == COMPONENT_CODE[c]
                      for j in _end_jumps(t, v, float(bp[-1])))
            for c in ("shear", "normal")}
    ends_t = np.array([j[0] for j in ends["shear"]], dtype=float)
    P[:, i_tau] = (tau_a[0] + steps_before(mid, *shear)
                   + steps_before(mid, ends_t, np.cumsum([j[1] for j in ends["shear"]])))
    P[:, i_flag] = flags
    if "normal" in placed.components:
        P[:, i_sig] = sig_a
        P[0, i_sig_jump] = sig_a[0]        # the initial state takes what is there at t = 0
        for t, v in ends["normal"]:
            P[_rows_starting(bp, [t])[0], i_sig_jump] += v
        floor = pressure + _normal_floor(F, b - a)
        k = int(np.argmin(floor))
        if not floor[k] > 0:
            t_bad = float(a[k])
            key = next((key for key, t0, t1, c in placed.spans if c == "normal" and t0 <= b[k]
                        and t1 >= t_bad), "stress")
            loading = float(tl.pressure_at(mid[k]))
            raise ScheduleError(_amplitude_key(exp, key),
                                f"the normal stress could fall to {floor[k]:.6g} MPa near t = "
                                f"{t_bad:.9g} s ({loading:.6g} MPa of the loading, "
                                f"{floor[k] - loading:+.6g} MPa of perturbations); expected it to stay > 0")
    return P


def _amplitude_key(exp, key: str) -> str:
    """The key that sets the size of the stress entry ``key`` (stress[i])."""
    if key == "stress":
        return key
    p = exp.stress[int(key[len("stress["):-1])]
    if p.kind == "table":
        return f"{key}.file"
    if p.kind == "waveform":
        return f"{key}.{'amplitude_peak' if p.amplitude_peak is not None else 'shear_modulus'}"
    return f"{key}.amplitude"


@njit(cache=True)
def _normal_floor(F, length):
    """Per row: a lower bound of its transient normal stress perturbation,
    the smaller end of its linear part plus the negative peak of each of
    its analytic normal-stress pulses."""
    out = np.zeros(F.shape[0])
    for i in range(F.shape[0]):
        out[i] = min(F[i, FT_SIG], F[i, FT_SIG] + F[i, FT_SIG_SLOPE] * length[i])
        base = FT_PULSE0 + PULSE_STRIDE * int(F[i, FT_NPULSE])
        for k in range(int(F[i, FT_NSTRESS])):
            j = base + k * PULSE_STRIDE
            if F[i, j + PK_AUX] == COMPONENT_NORMAL and F[i, j + PK_AMP] < 0.0:
                out[i] += F[i, j + PK_AMP]
    return out


@njit(cache=True)
def _interp_at(x, xp, fp, j):
    """np.interp(x, xp, fp) for xp[0] <= x <= xp[-1], searching up from
    index ``j`` (x increasing from call to call): numpy's arithmetic, to the
    bit.  Returns (value, j)."""
    n = xp.shape[0]
    if x >= xp[n - 1]:
        return fp[n - 1], j
    while j + 2 < n and xp[j + 1] <= x:
        j += 1
    if xp[j] == x:
        return fp[j], j
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    v = slope * (x - xp[j]) + fp[j]
    if math.isnan(v):
        v = slope * (x - xp[j + 1]) + fp[j + 1]
        if math.isnan(v) and fp[j] == fp[j + 1]:
            v = fp[j]
    return v, j


@njit(cache=True)
def _record_pieces(tr, vr, a, b, mid):
    """The intervals [a, b] a sampled record covers (midpoint inside it),
    its value at each one's start and its slope there (linear between
    samples, which are breakpoints).  a, b and mid increase: one sweep
    (np.interp and boolean indexing would cost seconds of compilation)."""
    rows = np.empty(a.shape[0], dtype=np.int64)
    va = np.empty(a.shape[0])
    sl = np.empty(a.shape[0])
    k = 0
    ja = 0
    jb = 0
    for i in range(a.shape[0]):
        if mid[i] > tr[0] and mid[i] < tr[-1]:
            v0, ja = _interp_at(a[i], tr, vr, ja)
            v1, jb = _interp_at(b[i], tr, vr, jb)
            rows[k] = i
            va[k] = v0
            sl[k] = (v1 - v0) / (b[i] - a[i])
            k += 1
    return rows[:k], va[:k], sl[:k]


@njit(cache=True)
def _assemble(cuts, t_end, seg_t, seg_rate0, seg_slope, seg_ref, P_seg, windows, pulses,
              rec_t, rec_rho, rec_off, rec_inv_ct, on, off, spulses, srec_t, srec_v, srec_off,
              srec_comp):
    """The table's arrays (t_edges, F, P, thresholds, tscale) from the
    breakpoint candidates ``cuts`` and the placed forcing: the loading
    segments (start times ``seg_t``, rates, reference rates, parameter
    rows), ``windows`` (start, end, rho, 1/chi_tilde), analytic ``pulses``
    (the six PK_* values, then their time scale) and sampled records
    (concatenated times and rho, split at ``rec_off``); the analytic stress
    pulses ``spulses`` (as ``pulses``, the component in PK_AUX) and the
    stress records (times, MPa, split at ``srec_off``, component codes
    ``srec_comp``).  Compiled: it is
    most of the fixed cost of a short run, in many small array steps."""
    # the candidates in [0, t_end], without repeats and those closer than
    # round-off to a neighbour (loops: numpy's sort and boolean indexing
    # cost seconds of compilation here; the caller sorts)
    bp = np.empty(len(cuts))
    nb = 0
    prev = np.nan               # the previous candidate in range, kept or not
    for i in range(len(cuts)):
        c = cuts[i]
        if 0.0 <= c <= t_end:
            if nb == 0 or c - prev > _EPS4 * max(1.0, c):
                bp[nb] = c
                nb += 1
            prev = c
    bp = bp[:nb]
    bp[-1] = t_end
    # a loading segment's start that lost the dedup to a candidate within
    # round-off of it (a pulse's centre, say) takes its place: the state
    # jump at a pressure step then falls on the timeline's own time, where
    # the reported pressure changes too
    j = 0
    for g in range(len(seg_t)):
        ts = seg_t[g]
        if not 0.0 < ts < t_end:
            continue
        while j + 1 < nb and bp[j + 1] <= ts:
            j += 1
        for c in (j, j + 1):
            if c < nb - 1 and bp[c] != ts and abs(bp[c] - ts) <= _EPS4 * max(1.0, ts):
                bp[c] = ts
    n = len(bp) - 1
    a, b = bp[:-1], bp[1:]
    mid = 0.5 * (a + b)
    # the loading segment of each interval (that of its midpoint)
    nseg = len(seg_rate0)
    seg = np.zeros(n, dtype=np.int64)
    if nseg > 1:
        # searchsorted(seg_t, mid) - 1, clipped: mid increases, so one sweep
        g = 0
        for i in range(n):
            while g < nseg and seg_t[g] < mid[i]:
                g += 1
            seg[i] = min(max(g - 1, 0), nseg - 1)

    count = 0
    if len(pulses) or len(spulses):
        for i in range(n):
            c = 0
            for k in range(len(pulses)):
                if pulses[k, PK_START] < b[i] and pulses[k, PK_END] > a[i]:
                    c += 1
            for k in range(len(spulses)):
                if spulses[k, PK_START] < b[i] and spulses[k, PK_END] > a[i]:
                    c += 1
            count = max(count, c)
    F = np.zeros((n, FT_PULSE0 + PULSE_STRIDE * count))
    tscale = b - a
    thr = np.empty((n, 3))
    P = np.empty((n, P_seg.shape[1]))
    for i in range(n):
        k = seg[i]
        gdot_a = seg_rate0[k] + seg_slope[k] * (a[i] - seg_t[k])
        F[i, FT_T0] = a[i]
        F[i, FT_GDOT] = gdot_a
        F[i, FT_GDOT_SLOPE] = seg_slope[k]
        for j in range(len(windows)):
            if windows[j, 0] < mid[i] and mid[i] < windows[j, 1]:
                F[i, FT_RHO] += windows[j, 2]
                F[i, FT_W] += windows[j, 2] * windows[j, 3]
        for j in range(P.shape[1]):
            P[i, j] = P_seg[k, j]
        thr[i, 0] = on * seg_ref[k]
        thr[i, 1] = off * seg_ref[k]
        thr[i, 2] = gdot_a if seg_slope[k] == 0.0 else 0.0   # stress extrema only at constant rate
    # records: linear between samples (every sample is a breakpoint)
    for r in range(len(rec_inv_ct)):
        rows, ra, sl = _record_pieces(rec_t[rec_off[r]:rec_off[r + 1]], rec_rho[rec_off[r]:rec_off[r + 1]],
                                      a, b, mid)
        for j in range(len(rows)):
            i = rows[j]
            F[i, FT_RHO] += ra[j]
            F[i, FT_RHO_SLOPE] += sl[j]
            F[i, FT_W] += ra[j] * rec_inv_ct[r]
            F[i, FT_W_SLOPE] += sl[j] * rec_inv_ct[r]
    # analytic pulses: each overlapping one in the next free slot of the row
    for k in range(len(pulses)):
        for i in range(n):
            if pulses[k, PK_START] < b[i] and pulses[k, PK_END] > a[i]:
                base = FT_PULSE0 + PULSE_STRIDE * int(F[i, FT_NPULSE])
                for j in range(PULSE_STRIDE):
                    F[i, base + j] = pulses[k, j]
                tscale[i] = min(tscale[i], pulses[k, PULSE_STRIDE])
                F[i, FT_NPULSE] += 1.0
    # stress records (linear between samples) and analytic stress pulses,
    # the latter after the row's vibration pulses
    for r in range(len(srec_comp)):
        rows, va, sl = _record_pieces(srec_t[srec_off[r]:srec_off[r + 1]], srec_v[srec_off[r]:srec_off[r + 1]],
                                      a, b, mid)
        for j in range(len(rows)):
            i = rows[j]
            if srec_comp[r] == COMPONENT_SHEAR:
                F[i, FT_TAU] += va[j]
                F[i, FT_TAU_RATE] += sl[j]
            else:
                F[i, FT_SIG] += va[j]
                F[i, FT_SIG_SLOPE] += sl[j]
            F[i, FT_STRESS] = 1.0
    for k in range(len(spulses)):
        for i in range(n):
            if spulses[k, PK_START] < b[i] and spulses[k, PK_END] > a[i]:
                base = FT_PULSE0 + PULSE_STRIDE * int(F[i, FT_NPULSE] + F[i, FT_NSTRESS])
                for j in range(PULSE_STRIDE):
                    F[i, base + j] = spulses[k, j]
                tscale[i] = min(tscale[i], spulses[k, PULSE_STRIDE])
                F[i, FT_NSTRESS] += 1.0
                F[i, FT_STRESS] = 1.0
    for i in range(n):
        if (F[i, FT_GDOT_SLOPE] == 0.0 and F[i, FT_RHO_SLOPE] == 0.0 and F[i, FT_NPULSE] == 0.0
                and F[i, FT_NSTRESS] == 0.0 and F[i, FT_SIG_SLOPE] == 0.0):
            tscale[i] = 0.0      # constant forcing: df/dt = 0
    return bp, F, P, thr, tscale


def stress_schedule(stress, t_end: float, extra_times=()) -> Schedule:
    """The schedule of a stress history alone, on [0, t_end], for a model
    with no law to integrate (``model: seismicity-rate``): the ``stress:``
    entries placed and assembled as :func:`build_schedule` does (no loading,
    no vibration; entries placed by time), so that its
    :meth:`Schedule.stress_perturbation_at` is the history a single-fault
    run with the same entries applies and reports.  ``extra_times``: more
    breakpoints (the trajectory samples)."""
    from .stress import place_stress
    tl = Timeline(np.array([0.0, t_end]), np.zeros(2), np.zeros(1), np.zeros(1), np.zeros(1),
                  np.ones(1), True)
    placed = place_stress(stress, tl, t_end)
    cuts = [tl.t, np.asarray(extra_times, dtype=float), *placed.cuts]
    srec = placed.records
    bp, F, P, thr, tscale = _assemble(
        np.sort(np.concatenate(cuts)), t_end, tl.t, tl.rate0, tl.slope, tl.ref_rate, np.zeros((1, 1)),
        _NO_WINDOWS, _NO_PULSES, *_records([], [], []), 10.0, 2.0, placed.pulse_array(),
        *_records([r[0] for r in srec], [r[1] for r in srec], [r[2] for r in srec]))
    return Schedule(tl, AssembledTable(bp, F, P, thr, tscale), placed.step_arrays("shear"),
                    placed.step_arrays("normal"), frozenset(placed.components))
