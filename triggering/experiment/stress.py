"""Stress perturbations on the time axis: from the spec's ``stress:`` list
to what the breakpoint table holds (issue 12).

A passing wave acts on the fault through its dynamic stress (Gomberg et
al., JGR 103, 24411, 1998; Perfettini, Schmittbuhl & Cochard, JGR 108,
2409, 2003; van der Elst & Savage, JGR 120, 2015), a shear perturbation
tau_ext(t) adding to the loading stress and a normal one sigma_ext(t)
adding to the normal stress (the pressure, for STZ).  Sign convention:
positive shear loads the fault, positive normal clamps it.

What each kind becomes:

* ``step`` (a permanent change at its start) and ``window`` (a rectangular
  pulse: a step up at its start and down at its end; so is a Tukey pulse
  of taper 0): jumps of the static stress, applied as state jumps at
  breakpoints (the parameter rows carry the sum of the shear steps and
  the normal stress; the law's ``jump`` maps the state);
* ``hann``, ``tukey``, ``gaussian``: analytic pulses in the forcing rows
  (:func:`triggering.model.forcing.stress_perturbation`), with the same
  breakpoints as the vibration pulses of the same shape;
* ``waveform``: a record's stress (:func:`record_stress`), and ``table``:
  a stress history from a CSV file (:func:`read_stress_table`); both
  linear between their samples, every sample a breakpoint, and zero
  outside them.

Forcing read from samples (these records and tables, and STZ's rho
records) starts and ends with the values of its first and last samples,
whatever they are (a filtered record is not exactly zero at its ends; a
table is what its author wrote).  The rule (issue 21; docs/choices.md):
those jumps are applied as state jumps at their breakpoints, as a step
is.  A shear jump adds to the static shear stress of the parameter rows
(the shear transient enters the equations only through its rate, so a jump
of its value would otherwise be lost), a normal jump goes to the row's
normal-jump slot (the law's ``jump`` maps the state with sigma on both
sides), and any jump sets the row's forcing-jump flag: the integrator
checks the event thresholds there and the trajectory holds two rows, the
second after it.  What the run reports is then what it applied.  Whatever
is nonzero at t = 0 (a record or table that starts before the run, a pulse
overlapping its start, a step at 0) is applied to the initial state
(:meth:`.schedule.Schedule.initial_state`).
"""
from __future__ import annotations

import functools
import math
import os
from dataclasses import dataclass, field

import numpy as np

from ..model.forcing import COMPONENT_NORMAL, COMPONENT_SHEAR
from .spec import StressTable, StressWaveform

TABLE_COLUMNS = ("time_s", "stress_MPa")

COMPONENT_CODE = {"shear": COMPONENT_SHEAR, "normal": COMPONENT_NORMAL}


@dataclass
class StressPlacement:
    """The stress perturbations of one experiment, placed in time (s).

    ``steps``: (time, component code, amplitude MPa) of every jump;
    ``pulses``: one row per analytic pulse (kind, start, end, amplitude,
    shape, component code, time scale); ``records``: (times, stress MPa,
    component code) of every sampled record and table; ``spans``: (key,
    start, end, component) of every entry, to name the one at fault;
    ``cuts``: the breakpoints they need."""
    steps: list = field(default_factory=list)
    pulses: list = field(default_factory=list)
    records: list = field(default_factory=list)
    spans: list = field(default_factory=list)
    cuts: list = field(default_factory=list)

    @property
    def components(self) -> set[str]:
        return {s[3] for s in self.spans}

    def step_arrays(self, component: str) -> tuple[np.ndarray, np.ndarray]:
        """Times (sorted) of the steps of ``component`` and the sum of the
        amplitudes up to and including each."""
        code = COMPONENT_CODE[component]
        st = sorted((t, a) for t, c, a in self.steps if c == code)
        t = np.array([s[0] for s in st], dtype=float)
        return t, np.cumsum([s[1] for s in st]) if st else np.zeros(0)

    def pulse_array(self) -> np.ndarray:
        return np.array(self.pulses, dtype=float).reshape(-1, 7)


def steps_before(t, step_t: np.ndarray, step_sum: np.ndarray, after=None) -> np.ndarray:
    """The sum of the steps strictly before each time of ``t`` (at a step's
    own time: the value before it, as a breakpoint has the state of the
    interval it ends), or up to and including it where ``after`` is True."""
    t = np.asarray(t, dtype=float)
    k = np.searchsorted(step_t, t, side="left")
    if after is not None:
        k = np.where(after, np.searchsorted(step_t, t, side="right"), k)
    return np.r_[0.0, step_sum][k]


class StressTableError(ValueError):
    """A ``kind: table`` file that cannot be used (the message names it)."""


def _stamp(file: str):
    """What identifies a file's contents for the memos below: a file
    rewritten in the same process (a notebook's loop) is read anew."""
    try:
        st = os.stat(file)
    except OSError:
        return None                   # the read below says what is wrong
    return st.st_mtime_ns, st.st_size


def read_stress_table(file: str) -> tuple[np.ndarray, np.ndarray]:
    """Times (s) and stress (MPa) of a ``kind: table`` CSV file: columns
    ``time_s`` and ``stress_MPa`` (others ignored), at least two rows,
    times strictly increasing, every value finite.  Memoised on the file's
    path, time stamp and size (validation and the run read the same file).
    Raises :class:`StressTableError`."""
    return _read_stress_table(file, _stamp(file))


@functools.lru_cache(maxsize=32)
def _read_stress_table(file: str, stamp) -> tuple[np.ndarray, np.ndarray]:
    import pandas as pd

    name = os.path.basename(file)
    try:
        df = pd.read_csv(file)
    except Exception as exc:   # pandas raises ParserError, UnicodeDecodeError, EmptyDataError ...
        raise StressTableError(f"expected a CSV table with columns {', '.join(TABLE_COLUMNS)}, could "
                               f"not read {name}: {exc}") from None
    missing = [c for c in TABLE_COLUMNS if c not in df.columns]
    if missing:
        raise StressTableError(f"{name} has no column {', '.join(missing)}; expected columns "
                               f"{', '.join(TABLE_COLUMNS)}, found {', '.join(map(str, df.columns)) or 'none'}")
    cols = []
    for c in TABLE_COLUMNS:
        x = pd.to_numeric(df[c], errors="coerce").to_numpy(dtype=float)
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size:
            raise StressTableError(f"{name}: expected finite numbers in column {c}, row {bad[0] + 1} "
                                   f"holds {df[c].iloc[bad[0]]!r} ({bad.size} such rows)")
        cols.append(x)
    t, s = cols
    if t.size < 2:
        raise StressTableError(f"{name}: expected at least 2 rows (a history linear between its "
                               f"samples), got {t.size}")
    k = np.flatnonzero(np.diff(t) <= 0)
    if k.size:
        i = int(k[0])
        what = "repeats" if t[i + 1] == t[i] else "goes back to"
        raise StressTableError(f"{name}: expected strictly increasing time_s, row {i + 2} {what} "
                               f"{t[i + 1]:.9g} s after {t[i]:.9g} s (sort the rows, one per time)")
    t.flags.writeable = s.flags.writeable = False     # shared by the memo
    return t, s


def read_velocity_record(file: str, seed_id, response, bandpass, units):
    """Memoised :func:`.waveform.read_velocity` (validation and the run read
    the same record), on the file's path, time stamp and size."""
    return _read_velocity_record(file, _stamp(file), seed_id, response, bandpass, units)


@functools.lru_cache(maxsize=32)
def _read_velocity_record(file: str, stamp, seed_id, response, bandpass, units):
    from .waveform import read_velocity
    return read_velocity(file, seed_id=seed_id, response=response, bandpass=bandpass, units=units)


def record_stress(w: StressWaveform, t0: float) -> tuple[np.ndarray, np.ndarray]:
    """Model times (first sample at ``t0``) and stress (MPa) of every
    sample of a record: the plane-wave stress of its ground velocity, or
    the velocity scaled to ``amplitude_peak``."""
    from .waveform import plane_wave_stress
    rec = read_velocity_record(w.file, w.seed_id, w.response, w.bandpass, w.units)
    t = t0 + w.time_scale * rec.t
    if w.mapping == "plane-wave":
        s = plane_wave_stress(rec.velocity, w.component, w.shear_modulus,
                              shear_wave_speed=w.shear_wave_speed, p_wave_speed=w.p_wave_speed,
                              lame_lambda=w.lame_lambda)
    else:
        peak = float(np.max(np.abs(rec.velocity)))
        s = w.amplitude_peak * rec.velocity / peak if peak > 0 else np.zeros_like(rec.velocity)
    return t, np.asarray(s, dtype=float)


def place_stress(stress, tl, t_end: float) -> StressPlacement:
    """Place every entry of ``stress`` (the experiment's list) on the
    timeline ``tl``; errors are :class:`.schedule.ScheduleError` with the
    entry's key."""
    from .schedule import _start, pulse_shape, pulse_times

    out = StressPlacement()
    for i, p in enumerate(stress):
        key = f"stress[{i}]"
        code = COMPONENT_CODE[p.component]
        if isinstance(p, (StressWaveform, StressTable)):
            if isinstance(p, StressWaveform):
                t, s = record_stress(p, _start(p, tl, key))
            else:
                t, s = read_stress_table(p.file)
            out.records.append((t, s, code))
            out.cuts.append(t[(t > 0) & (t < t_end)])
            out.spans.append((key, float(t[0]), float(t[-1]), p.component))
            continue
        if p.kind == "step":
            a = _start(p, tl, key)
            for k in range(p.count):
                out.steps.append((a + k * (p.period or 0.0), code, p.amplitude))
            out.cuts.append(np.array([s[0] for s in out.steps[-p.count:]]))
            out.spans.append((key, a, math.inf, p.component))
            continue
        times = pulse_times(p, tl, key)
        out.spans.append((key, times[0][0], times[-1][1], p.component))
        for a, b in times:
            if p.kind == "window" or (p.kind == "tukey" and p.taper == 0.0):
                out.steps += [(a, code, p.amplitude)] + ([(b, code, -p.amplitude)] if b < t_end else [])
                out.cuts.append(np.array([a, b]))
            else:
                kind, shape, scale, joints = pulse_shape(p, a, b)
                out.pulses.append((kind, a, b, p.amplitude, shape, code, scale))
                out.cuts.append(joints)
    return out
