"""Change single keys of a spec mapping, named by dotted paths.

A sweep (``sweep:``) and a figure's curves name the keys they vary the way
the spec writes them: ``pressure``, ``loading.0.shear_rate``,
``vibration.0.rho``, ``material.xi0``, ``solver.rtol``.  A list item is
named by its index (from 0).  The changed mapping is validated by
:func:`triggering.experiment.load.from_dict` like any other spec, so a
value out of range is reported with the key it was given for.
"""
from __future__ import annotations

import copy
from typing import Any


class OverrideError(ValueError):
    """A dotted key that does not name a place in the spec."""

    def __init__(self, key: str, message: str):
        super().__init__(f"{key}: {message}")
        self.key = key


def set_key(data: dict, key: str, value: Any) -> None:
    """Set the dotted ``key`` of the spec mapping ``data`` in place.

    Mappings on the way may gain the last key (a default being overridden);
    list indices must exist.  ``material.<param>`` on a preset name turns
    it into ``{preset: NAME, <param>: value}``."""
    parts = key.split(".")
    if not all(parts):
        raise OverrideError(key, "expected a dotted key such as loading.0.shear_rate")
    node: Any = data
    for depth, part in enumerate(parts[:-1]):
        where = ".".join(parts[:depth + 1])
        if isinstance(node, list):
            node = node[_index(node, part, where)]
            continue
        if not isinstance(node, dict):
            raise OverrideError(key, f"{'.'.join(parts[:depth])} is not a mapping or a list")
        if node.get(part) is None:
            if parts[depth + 1].isdigit():
                raise OverrideError(key, f"the spec has no list {where}")
            node[part] = {}
        elif part == "material" and isinstance(node[part], str):
            node[part] = {"preset": node[part]}
        node = node[part]
    last = parts[-1]
    if isinstance(node, list):
        node[_index(node, last, key)] = value
    elif isinstance(node, dict):
        node[last] = value
    else:
        raise OverrideError(key, f"{'.'.join(parts[:-1])} is not a mapping or a list")


def merge_key(data: dict, key: str, mapping: dict) -> None:
    """Update the mapping at the dotted ``key`` of ``data`` with ``mapping``
    (a sweep value that is a whole record: its file and what goes with
    it); a None value unsets that key, as an absent key is."""
    parts = key.split(".")
    node: Any = data
    try:
        for part in parts:
            node = node[_index(node, part, key)] if isinstance(node, list) else node[part]
    except (KeyError, TypeError):
        node = None
    if not isinstance(node, dict):
        set_key(data, key, mapping)        # nothing to merge into: the mapping is the value
        return
    for k, v in mapping.items():
        if v is None:
            node.pop(k, None)
        else:
            node[k] = v


def with_overrides(data: dict, overrides: dict[str, Any]) -> dict:
    """A deep copy of the spec mapping ``data`` with each dotted key set."""
    out = copy.deepcopy(data)
    for key, value in overrides.items():
        set_key(out, key, value)
    return out


def _index(node: list, part: str, where: str) -> int:
    if not part.isdigit():
        raise OverrideError(where, f"a list: expected an index 0..{len(node) - 1}, got {part!r}")
    i = int(part)
    if i >= len(node):
        raise OverrideError(where, f"the list has {len(node)} item(s), index {i} does not exist")
    return i
