"""Quantities with units in specs: ``"60 MPa"``, ``"2 ms"``, ``"240 /s"``.

Plain numbers are taken in the canonical unit of their key (pressure MPa,
shear rate 1/s, time s).  A string is parsed by pint and converted; pint is
imported only when a spec uses one.  pint parses a unit string in ~0.1 ms,
so each distinct (unit, canonical unit) pair is parsed once and its factor
kept (:func:`_factor`): a spec read in a loop pays the parse once.
"""
from __future__ import annotations

import functools
import re

# A quantity is a number and a unit, and nothing pint would compute: given
# the whole text, pint evaluates arithmetic ("10**10**10 MPa" never returns)
_NUMBER = re.compile(r"\s*([-+]?(?:\d[\d_]*\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")
_NAME = r"[^\W\d]\w*"
_FACTOR = rf"{_NAME}(?:\s*(?:\*\*|\^)\s*-?\d{{1,2}})?"
_UNIT = re.compile(rf"(?:1\s*)?/?\s*{_FACTOR}(?:\s*[*/ ]\s*{_FACTOR})*")
MAX_LENGTH = 64


@functools.lru_cache(maxsize=1)
def _registry():
    import pint
    return pint.UnitRegistry()


@functools.lru_cache(maxsize=1024)
def _factor(units: str, unit: str) -> float | None:
    """The factor pint converts a magnitude in ``units`` to ``unit`` by, or
    None if the conversion is not a product (an offset or logarithmic unit,
    or pint's test for one moved) or fails (the caller then asks pint
    itself, for its exception).  Cached: a float, nothing a caller could
    change.  For a multiplicative unit pint's ``to`` returns ``value *
    factor`` (or ``value`` where the units are the same and the factor 1),
    so ``float(number) * factor`` is its result to the bit."""
    try:
        q = _registry().Quantity(1.0, units)
        if getattr(q, "_is_multiplicative", False) is not True:
            return None
        f = q.to(unit).magnitude
    except Exception:      # pint raises several unrelated types
        return None
    return f if type(f) is float else None


@functools.lru_cache(maxsize=4096)
def to_canonical(text: str, unit: str) -> float:
    """``text`` (e.g. "2 ms") in ``unit`` (e.g. "s"); ValueError if it is not
    a quantity of that dimension.  Cached on the text too (a spec repeats
    its quantities: "1 um/s" three times in the velocity step); a text
    that fails raises anew each time."""
    m = _NUMBER.fullmatch(text) if len(text) <= MAX_LENGTH else None
    if m is None or (m.group(2) and not _UNIT.fullmatch(m.group(2))):
        raise ValueError(f"{text[:MAX_LENGTH]!r}{'...' if len(text) > MAX_LENGTH else ''} is not a "
                         f"number followed by a unit such as {unit or 'm/s'}")
    number, units = m.group(1), m.group(2)
    if units.startswith("/"):
        units = "1" + units
    factor = _factor(units or "dimensionless", unit if unit not in ("", "1") else "dimensionless")
    if factor is not None and "_" not in number:      # "1__0" is pint's ValueError, below
        return _typed(float(number) * factor)
    return _convert(text, number, units, unit)


def _typed(x: float) -> float:
    """x to the 15 significant digits a value typed in decimal has: a unit's
    factor leaves binary noise ("20 um" -> 1.9999999999999998e-05), which a
    written spec would show."""
    return float(f"{x:.15g}")


def _convert(text: str, number: str, units: str, unit: str) -> float:
    """``number`` in ``units`` converted to ``unit`` by pint, uncached."""
    ureg = _registry()
    try:
        q = ureg.Quantity(float(number), units or "dimensionless")
        x = float(q.to(unit if unit not in ("", "1") else "dimensionless").magnitude)
    except Exception as exc:   # pint raises several unrelated types
        raise ValueError(f"{text!r} is not a quantity in {unit or 'dimensionless units'}"
                         f"{_dimension(q) if 'q' in locals() else ''} ({exc.__class__.__name__})") from None
    return _typed(x)


def _dimension(q) -> str:
    """What ``q`` is instead, for the message: ": it is a [length]"."""
    try:
        dim = str(q.dimensionality)
    except Exception:
        return ""
    return f": it is a {dim}" if dim and dim != "dimensionless" else ": it has no dimension"
