"""Plausible magnitudes: a value far outside what experiments and faults
show is most often a unit slip (a pressure in Pa typed as MPa, a critical
slip distance in um typed without a unit, which is metres).  Such values
are run as given, with a warning (:class:`ImplausibleValue`) naming the
key, the value, the range and the likely slip.

The ranges (canonical units), generous on purpose:

========================  ==================  ==========================================
key                       range               from
========================  ==================  ==========================================
pressure (STZ)            0.1 -- 2000 MPa     lab gouge 1-200 MPa; faults to ~50 km depth
pressure (rate-and-state) 1e-3 -- 2000 MPa    the same, and low-stress lab sliding
material.dc               1e-7 -- 1 m         lab 1-100 um; faults up to ~0.1 m
material.v0, velocities   1e-13 -- 10 m/s     plate rates ~1e-9 m/s; seismic slip ~1 m/s
shear_rate (STZ)          1e-6 -- 1e6 /s      the paper: 10-1e4 /s
========================  ==================  ==========================================
"""
from __future__ import annotations

import warnings

from .spec import Experiment

RANGES = {
    ("stz", "pressure"): (0.1, 2000.0, "MPa"),
    ("rate-and-state", "pressure"): (1e-3, 2000.0, "MPa"),
    ("rate-and-state", "material.dc"): (1e-7, 1.0, "m"),
    ("rate-and-state", "material.v0"): (1e-13, 10.0, "m/s"),
    ("rate-and-state", "velocity"): (1e-13, 10.0, "m/s"),
    ("stz", "shear_rate"): (1e-6, 1e6, "1/s"),
}

# the slips that give such values, for the message
_LIKELY = {"MPa": "a pressure in Pa or kPa typed as MPa? write e.g. '20 MPa'",
           "m": "a length in um or mm typed without its unit? plain numbers are metres: write e.g. '10 um'",
           "m/s": "a velocity in um/s typed without its unit? plain numbers are m/s: write e.g. '1 um/s'",
           "1/s": "plain numbers are 1/s"}


class ImplausibleValue(UserWarning):
    """A spec value far outside the range experiments and faults show."""


def implausible(exp: Experiment) -> list[str]:
    """``key: what is odd`` for each value of ``exp`` outside :data:`RANGES`."""
    out = []

    def check(key, value, rkey=None):
        lo, hi, unit = RANGES[exp.model, rkey or key]
        if value is not None and value != 0 and not lo <= abs(value) <= hi:
            out.append(f"{key}: {value:g} {unit} is outside the plausible {lo:g} to {hi:g} {unit} "
                       f"({_LIKELY[unit]})")
    if (exp.model, "pressure") in RANGES:
        check("pressure", exp.pressure)
    if exp.model == "rate-and-state":
        check("material.dc", exp.material.dc)
        check("material.v0", exp.material.v0)
        for i, s in enumerate(exp.loading):
            check(f"loading[{i}].velocity", s.rate, "velocity")
    elif exp.model == "stz":
        for i, s in enumerate(exp.loading):
            check(f"loading[{i}].shear_rate", s.rate, "shear_rate")
    return out


def warn_implausible(exp: Experiment, source: str) -> Experiment:
    for what in implausible(exp):
        warnings.warn(f"{source}: {what}", ImplausibleValue, stacklevel=3)
    return exp
