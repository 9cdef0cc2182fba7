"""The stress perturbations of a population's run, by mechanism: for the
summary (``perturbations``) and the report's rate change per mechanism.

A step of the shear or normal stress is **static** (a permanent change);
a pulse (window, hann, tukey, gaussian), a record (``kind: waveform``,
a table) and vibration are **dynamic** (transient).  Each entry is placed
on the run's timeline as the schedule places it; its time is its start,
a Gaussian's its centre, and a Gaussian spans centre -+ 2 sigma (95 % of
its area: the schedule's cut at GAUSS_CUT sigma is where it has no effect
left).
"""
from __future__ import annotations

import math


def perturbations(exp, timeline) -> list[dict]:
    """One dict per entry of ``exp.stress`` and ``exp.vibration`` (each
    repetition of a train its own): ``entry``, ``kind``, ``component``,
    ``mechanism`` (static or dynamic), ``time_s``, ``start_time_s`` and
    ``end_time_s`` (None: permanent)."""
    from ..experiment.schedule import _start, pulse_times
    from ..experiment.spec import Pulse, StressPulse
    t_end = float(timeline.t_end)
    out = []

    def add(entry, kind, component, a, b, t=None):
        out.append({"entry": entry, "kind": kind, "component": component,
                    "mechanism": "static" if kind == "step" else "dynamic",
                    "time_s": float(a if t is None else t), "start_time_s": float(a),
                    "end_time_s": None if not math.isfinite(b) else float(b)})

    for sec in ("stress", "vibration"):
        for i, p in enumerate(getattr(exp, sec)):
            key = f"{sec}[{i}]"
            component = getattr(p, "component", "vibration")
            if isinstance(p, StressPulse) and p.kind == "step":
                a = _start(p, timeline, key)
                for k in range(p.count):
                    add(key, "step", component, a + k * (p.period or 0.0), math.inf)
            elif isinstance(p, (StressPulse, Pulse)):
                for a, b in pulse_times(p, timeline, key):
                    if p.kind == "gaussian":
                        c = 0.5 * (a + b)
                        add(key, p.kind, component, c - 2 * p.sigma, c + 2 * p.sigma, c)
                    else:
                        add(key, p.kind, component, a, b)
            else:        # a record or a table: its first sample (a table's from its file)
                a = _record_start(p, timeline, key)
                if a is not None:
                    add(key, "record", component, a, t_end)
    return sorted(out, key=lambda d: d["time_s"])


def _record_start(p, timeline, key):
    from ..experiment.schedule import _start
    if getattr(p, "start_time", None) is not None or getattr(p, "start_strain", None) is not None:
        return _start(p, timeline, key)
    f = getattr(p, "file", None)
    if f is None:
        return None
    try:
        from ..experiment.stress import read_stress_table
        return float(read_stress_table(f)[0][0])
    except (OSError, ValueError):      # unreadable now: not drawn (the run read it)
        return None
