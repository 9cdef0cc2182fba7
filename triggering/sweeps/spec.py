"""A sweep: an experiment spec with a ``sweep:`` block, read once into points.

::

    pressure: 50
    loading: [{shear_rate: 100, until_strain: 20}]
    vibration: [{kind: window, rho: 0, start_strain: 0, end_strain: 20}]
    outputs: [regime, summary]
    sweep:
      vibration.0.rho: [0, 5.0e-4, 2.0e-3]           # a list of values
      loading.0.shear_rate: {log: [10, 1.0e4], n: 40}  # n values, geometric
      pressure: {lin: [10, 100], n: 10}                # n values, arithmetic

The axes of a mapping form a product (every combination); a list of such
mappings is the union of their products.  Keys are dotted paths into the
spec (:mod:`triggering.experiment.overrides`), values are what the spec
would hold there (numbers in its canonical units, or quantities with units,
strings, booleans).  Every point is validated here, so a value out of range
is reported with the line of its axis before anything runs.

A sweep writes one row per point (its regime and summary); ``outputs`` may
hold only ``regime`` and ``summary``, and defaults to both, so a point
stops as soon as its regime is certain.
"""
from __future__ import annotations

import copy
import dataclasses
import hashlib
import itertools
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..experiment.limits import DEFAULT as DEFAULT_LIMITS
from ..experiment.limits import Limits
from ..experiment.load import SpecError, from_dict, name_problem, read_spec_file, read_yaml
from ..experiment.overrides import OverrideError, set_key
from ..experiment.spec import Experiment

SWEEP_OUTPUTS = ("regime", "summary")


@dataclass(frozen=True)
class Axis:
    key: str                      # dotted path, e.g. loading.0.shear_rate
    values: tuple[Any, ...]


@dataclass(frozen=True)
class Point:
    index: int                    # position in the sweep's order
    values: dict[str, Any]        # dotted key -> value
    key: str                      # content hash of the point's full spec: finished results match on it
    experiment: Experiment


@dataclass(frozen=True)
class Sweep:
    name: str
    source: str
    axes: tuple[tuple[Axis, ...], ...]     # one product per item of the sweep block
    points: tuple[Point, ...]

    @property
    def keys(self) -> tuple[str, ...]:
        """The swept keys, in order of first appearance."""
        return tuple(dict.fromkeys(a.key for grid in self.axes for a in grid))


def load_sweep(path: str | Path, limits: Limits | None = None) -> Sweep:
    path = Path(path)
    return parse_sweep(read_spec_file(path, "sweep", limits), str(path), path.resolve().parent,
                       default_name=path.stem, limits=limits)


def parse_sweep(text: str, source: str = "<string>", base: Path | None = None,
                default_name: str = "sweep", limits: Limits | None = None) -> Sweep:
    data, lines = read_yaml(text, source, limits)
    return sweep_from_dict(data, source, lines, base, default_name, limits)


def sweep_from_dict(data: Any, source: str = "<dict>", lines: dict[str, int] | None = None,
                    base: Path | None = None, default_name: str = "sweep",
                    limits: Limits | None = None) -> Sweep:
    """The sweep in ``data``; its size (each axis, and each product) is
    checked against ``limits.sweep_points`` before any point is built."""
    lines = lines or {}
    limits = limits or DEFAULT_LIMITS
    if not isinstance(data, dict):
        raise SpecError(source, "", "expected a mapping: an experiment spec with a sweep: block", 1)
    if "sweep" not in data:
        raise SpecError(source, "sweep", "required key is missing: the keys to sweep and their values "
                        "(e.g. sweep: {pressure: {lin: [10, 100], n: 10}})", 1)
    spec = {k: v for k, v in data.items() if k != "sweep"}
    outputs = spec.setdefault("outputs", list(SWEEP_OUTPUTS))
    items = [outputs] if isinstance(outputs, str) else outputs
    if isinstance(items, list):
        extra = [o for o in items if o not in SWEEP_OUTPUTS]
        if extra:
            raise SpecError(source, "outputs", f"a sweep writes one row per point (its regime and "
                            f"summary): expected outputs drawn from {', '.join(SWEEP_OUTPUTS)}, got "
                            f"{extra[0]!r}; run single points with `triggering run` for events or "
                            "trajectories", lines.get("outputs"))
    base_exp = from_dict(spec, source, lines, base, limits)   # the spec without the sweep, checked
    name = base_exp.name or default_name
    if name_problem(name):
        raise SpecError(source, "name", f"the file name {name!r} is not a usable name "
                        f"({name_problem(name)}); give the spec a name:", 1)
    grids = _grids(data["sweep"], source, lines, limits)
    total = 0
    for i, grid in enumerate(grids):
        total += math.prod(len(a.values) for a in grid)
        if total > limits.sweep_points:
            where = "sweep" if not isinstance(data["sweep"], list) else f"sweep[{i}]"
            raise SpecError(source, where, limits.exceeded("sweep_points", "points in a sweep", total),
                            lines.get(where))
    points, seen = [], set()
    for grid in grids:
        for combo in itertools.product(*(a.values for a in grid)):
            values = {a.key: v for a, v in zip(grid, combo)}
            h = _point_key(spec, values)
            if h in seen:
                continue                                # the same point from two products
            seen.add(h)
            exp = _point_experiment(spec, values, source, lines, base, name, limits)
            points.append(Point(len(points), values, h, exp))
    return Sweep(name, source, tuple(tuple(g) for g in grids), tuple(points))


def _grids(block: Any, source: str, lines: dict, limits: Limits) -> list[list[Axis]]:
    items = block if isinstance(block, list) else [block]
    if not items:
        raise SpecError(source, "sweep", "expected a mapping of keys to values, or a list of them, "
                        "got an empty list", lines.get("sweep"))
    grids = []
    for i, item in enumerate(items):
        where = "sweep" if not isinstance(block, list) else f"sweep[{i}]"
        if not isinstance(item, dict) or not item:
            raise SpecError(source, where, "expected a mapping of dotted keys to values (a list, "
                            "{lin: [a, b], n: N} or {log: [a, b], n: N})", lines.get(where))
        grids.append([Axis(str(k), _axis_values(v, f"{where}.{k}", source, lines, limits))
                      for k, v in item.items()])
    return grids


def _axis_values(v: Any, where: str, source: str, lines: dict, limits: Limits) -> tuple:
    def err(msg):
        return SpecError(source, where, msg, lines.get(where))
    if isinstance(v, list):
        if not v:
            raise err("expected a non-empty list of values")
        for x in v:
            if isinstance(x, (list, dict)) or x is None:
                raise err(f"expected scalar values (numbers, strings, booleans), got {x!r}")
        return tuple(v)
    if isinstance(v, dict):
        kinds = [k for k in ("lin", "log") if k in v]
        unknown = [k for k in v if k not in ("lin", "log", "n")]
        if len(kinds) != 1 or unknown or "n" not in v:
            raise err("expected {lin: [a, b], n: N} or {log: [a, b], n: N}, got keys "
                      f"{', '.join(map(str, v))}")
        kind, ends, n = kinds[0], v[kinds[0]], v["n"]
        if isinstance(ends, list):
            ends = [_as_number(x) for x in ends]     # "1.0e4" from a YAML 1.1 reader is a number
        if (not isinstance(ends, list) or len(ends) != 2
                or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
                           for x in ends)):
            raise err(f"{kind}: expected two numbers [first, last] in the key's canonical unit, got {ends!r}")
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise err(f"n: expected an integer >= 1, got {n!r}")
        if n > limits.sweep_points:          # before the values are made
            raise err("n: " + limits.exceeded("sweep_points", "points in a sweep", n))
        a, b = float(ends[0]), float(ends[1])
        if kind == "log" and (a <= 0 or b <= 0):
            raise err(f"log: expected two numbers > 0, got {ends!r}")
        if n == 1:
            return (a,)
        if kind == "lin":
            return tuple(a + (b - a) * i / (n - 1) for i in range(n))
        la, lb = math.log10(a), math.log10(b)
        return tuple(10.0 ** (la + (lb - la) * i / (n - 1)) for i in range(n))
    if isinstance(v, (int, float, str, bool)):
        return (v,)
    raise err(f"expected a list of values, {{lin: [a, b], n: N}} or {{log: [a, b], n: N}}, got {v!r}")


def _as_number(x: Any) -> Any:
    if isinstance(x, str):
        try:
            return float(x)
        except ValueError:
            return x
    return x


def _point_key(spec: dict, values: dict) -> str:
    blob = json.dumps({"spec": spec, "point": values}, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _bracketed(dotted: str) -> str:
    """loading.0.shear_rate -> loading[0].shear_rate (the loader's key paths)."""
    return re.sub(r"\.(\d+)(?=\.|$)", r"[\1]", dotted)


def _point_experiment(spec, values, source, lines, base, name, limits) -> Experiment:
    label = ", ".join(f"{k}={_fmt(v)}" for k, v in values.items())
    data = copy.deepcopy(spec)
    for axis, value in values.items():
        try:
            set_key(data, axis, value)
        except OverrideError as exc:
            raise SpecError(source, f"sweep.{axis}", f"no such key in the spec: {exc}",
                            lines.get(f"sweep.{axis}")) from None
    data["name"] = name
    try:
        exp = from_dict(data, f"{source} (point {label})", {}, base, limits)
        # the label may hold a / (a value "240 /s"): it names no folder
        return dataclasses.replace(exp, name=f"{name} [{label}]")
    except SpecError as exc:
        # name the axis whose value the loader rejected, at the axis' line
        hit = next((k for k in values if exc.key == _bracketed(k) or exc.key.startswith(_bracketed(k) + ".")),
                   None)
        where = f"sweep.{hit}" if hit else exc.key
        raise SpecError(source, where, f"at the point {label}: {exc.key}: {exc.detail}",
                        lines.get(where, lines.get("sweep"))) from None


def _fmt(v: Any) -> str:
    return f"{v:.6g}" if isinstance(v, float) else str(v)
