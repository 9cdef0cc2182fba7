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
* ``waveform``: a record's stress (:func:`record_stress`), linear between
  its samples, every sample a breakpoint.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from ..model.forcing import COMPONENT_NORMAL, COMPONENT_SHEAR
from .spec import StressWaveform

COMPONENT_CODE = {"shear": COMPONENT_SHEAR, "normal": COMPONENT_NORMAL}


@dataclass
class StressPlacement:
    """The stress perturbations of one experiment, placed in time (s).

    ``steps``: (time, component code, amplitude MPa) of every jump;
    ``pulses``: one row per analytic pulse (kind, start, end, amplitude,
    shape, component code, time scale); ``records``: (times, stress MPa,
    component code) of every sampled record; ``spans``: (key, start, end,
    component) of every entry, to name the one at fault; ``cuts``: the
    breakpoints they need."""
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


@functools.lru_cache(maxsize=32)
def read_velocity_record(file: str, seed_id, response, bandpass, units):
    """Memoised :func:`.waveform.read_velocity` (validation and the run read
    the same record)."""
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
        if isinstance(p, StressWaveform):
            t, s = record_stress(p, _start(p, tl, key))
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
