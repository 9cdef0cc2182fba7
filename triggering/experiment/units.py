"""Quantities with units in specs: ``"60 MPa"``, ``"2 ms"``, ``"240 /s"``.

Plain numbers are taken in the canonical unit of their key (pressure MPa,
shear rate 1/s, time s).  A string is parsed by pint and converted; pint is
imported only when a spec uses one.
"""
from __future__ import annotations

import functools


@functools.lru_cache(maxsize=1)
def _registry():
    import pint
    return pint.UnitRegistry()


def to_canonical(text: str, unit: str) -> float:
    """``text`` (e.g. "2 ms") in ``unit`` (e.g. "s"); ValueError if it is not
    a quantity of that dimension."""
    ureg = _registry()
    try:
        q = ureg.Quantity(text)
        if unit in ("", "1"):
            return float(q.to("dimensionless").magnitude)
        return float(q.to(unit).magnitude)
    except Exception as exc:   # pint raises several unrelated types
        raise ValueError(f"{text!r} is not a quantity in {unit or 'dimensionless units'} ({exc.__class__.__name__})") from None
