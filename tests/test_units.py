"""Quantities with units in specs (triggering.experiment.units): the cached
conversion against pint itself (rounded, as the reader rounds every
converted value, to the 15 significant digits of a typed decimal), to the
bit, and the same messages."""
from __future__ import annotations

import random
import struct

import pint
import pytest

from triggering.experiment import units

UREG = pint.UnitRegistry()      # the reference: a registry of its own, nothing cached by us

SOURCE_UNITS = ["um", "mm", "km", "MPa/um", "GPa", "kPa", "bar", "um/s", "mm/yr", "cm/s", "m/s",
                "ms", "hour", "min", "1/s", "/s", "Hz", "kHz", "MPa*s/m", "Pa*s/m", "percent",
                "MPa", "s", "m", "MPa/m", "s^-1", "s**-1", "m / s"]
CANONICAL = ["MPa", "1/s", "s", "m", "m/s", "MPa/m", "MPa*s/m", ""]


def _pint(number: float, unit_text: str, unit: str) -> float:
    """What the spec reader must return: pint's conversion, uncached, to 15
    significant digits (no binary noise of a unit's factor in a written spec)."""
    u = "1" + unit_text if unit_text.startswith("/") else unit_text
    return float(f"{float(UREG.Quantity(number, u).to(unit or 'dimensionless').magnitude):.15g}")


def _bits(x: float) -> bytes:
    return struct.pack("<d", x)


def test_cached_conversion_is_pint_to_the_bit():
    """Every (unit, canonical unit) pair of one dimension, at numbers over
    the whole range of doubles (and 0, -0), read twice: the first call
    parses, the second uses the cached factor; both equal pint's own
    conversion bit for bit."""
    rng = random.Random(17)
    numbers = [0.0, -0.0, 1.0, 10.0, 1e-3, 2.5e-300, 7.7e300, -123.456]
    numbers += [rng.choice((-1, 1)) * 10 ** rng.uniform(-300, 300) for _ in range(40)]
    numbers += [rng.uniform(-1e3, 1e3) for _ in range(40)]
    pairs = 0
    for src in SOURCE_UNITS:
        for unit in CANONICAL:
            try:
                _pint(1.0, src, unit)
            except pint.errors.DimensionalityError:
                continue
            pairs += 1
            for x in numbers:
                text = f"{x!r} {src}"
                want = _pint(x, src, unit)
                for _ in range(2):
                    assert _bits(units.to_canonical(text, unit)) == _bits(want), (text, unit)
    assert pairs >= 25


def test_offset_and_logarithmic_units_are_not_a_factor():
    """A unit whose conversion is not a product gets no cached factor."""
    assert units._factor("degC", "dimensionless") is None
    assert units._factor("dB", "dimensionless") is None
    assert units._factor("um", "m") == pytest.approx(1e-6, rel=1e-15)


@pytest.mark.parametrize("text, unit, message", [
    ("60 m/s", "MPa", "'60 m/s' is not a quantity in MPa: it is a [length] / [time] (DimensionalityError)"),
    ("1 foo", "s", "'1 foo' is not a quantity in s (UndefinedUnitError)"),
    ("3 degC", "", "'3 degC' is not a quantity in dimensionless units: it is a [temperature] "
                   "(DimensionalityError)"),
    ("1__0 MPa", "MPa", "'1__0 MPa' is not a quantity in MPa (ValueError)"),
    ("sixty", "MPa", "'sixty' is not a number followed by a unit such as MPa"),
    ("10**10**10 MPa", "MPa", "'10**10**10 MPa' is not a number followed by a unit such as MPa"),
])
def test_bad_quantities_keep_their_message(text, unit, message):
    """The same one-line message on the first call and on a later one (a
    failure is not cached; the factor of a good unit does not mask it)."""
    units.to_canonical("1 m/s", "m/s")
    for _ in range(2):
        with pytest.raises(ValueError) as e:
            units.to_canonical(text, unit)
        assert str(e.value) == message
