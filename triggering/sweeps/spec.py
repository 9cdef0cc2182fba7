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

An axis value may be a mapping: it is merged into the mapping at the axis'
key, so that one axis lists whole records with what goes with each file
(``stress.0: [{file: a.mseed, response: a.xml}, {file: b.knet, response:
null, units: acceleration}]``; null unsets a key).  A spec with an
``ensemble:`` block is an ensemble of records (:mod:`.ensemble`): its
points' records are compared with their baseline, and ``ensemble.phase``
(or ``ensemble.cycle``) may be an axis.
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
from ..experiment.overrides import OverrideError, merge_key, set_key
from ..experiment.spec import Experiment
from .ensemble import Ensemble, check_value, parse_ensemble, records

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
    ensemble: Ensemble | None = None       # an ensemble of records (:mod:`.ensemble`)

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
    spec = {k: v for k, v in data.items() if k not in ("sweep", "ensemble")}
    if spec.get("model") == "seismicity-rate":     # its rows are no law's regime and summary
        raise SpecError(source, "model", "a sweep of model: seismicity-rate is not supported yet; "
                        "run each point with `triggering run`", lines.get("model"))
    ensemble = None
    if "ensemble" in data:
        ensemble = parse_ensemble(data["ensemble"], lambda key, msg: SpecError(
            source, key, msg, lines.get(key, lines.get("ensemble"))))
        # outputs given: each point runs on to the end and its row has the summary columns too
        ensemble = dataclasses.replace(ensemble, to_end="outputs" in data)
        spec.setdefault("outputs", ["summary"])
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
    for i, grid in enumerate(grids):
        where = "sweep" if not isinstance(data["sweep"], list) else f"sweep[{i}]"
        for a in grid:
            if a.key.startswith("ensemble."):
                _check_ensemble_axis(a, f"{where}.{a.key}", ensemble, source, lines)
    total = 0
    for i, grid in enumerate(grids):
        total += math.prod(len(a.values) for a in grid)
        if total > limits.sweep_points:
            where = "sweep" if not isinstance(data["sweep"], list) else f"sweep[{i}]"
            raise SpecError(source, where, limits.exceeded("sweep_points", "points in a sweep", total),
                            lines.get(where))
    keyed = spec if ensemble is None else {**spec, "ensemble": data["ensemble"]}
    points, seen = [], set()
    for i, grid in enumerate(grids):
        where = "sweep" if not isinstance(data["sweep"], list) else f"sweep[{i}]"
        for combo in itertools.product(*(a.values for a in grid)):
            values = {a.key: v for a, v in zip(grid, combo)}
            h = _point_key(keyed, values)
            if h in seen:
                continue                                # the same point from two products
            seen.add(h)
            exp = _point_experiment(spec, values, source, lines, base, name, limits, grid, where)
            if ensemble is not None and not records(exp):
                raise SpecError(source, "ensemble", "an ensemble compares each point's records with its "
                                f"baseline, and the point {_label(values)} has none: give it a waveform "
                                "entry in stress: or vibration:", lines.get("ensemble"))
            points.append(Point(len(points), values, h, exp))
    return Sweep(name, source, tuple(tuple(g) for g in grids), tuple(points), ensemble)


def _check_ensemble_axis(axis: Axis, where: str, ensemble, source: str, lines: dict) -> None:
    if ensemble is None:
        raise SpecError(source, where, "an ensemble.<key> axis needs an ensemble: block beside the "
                        "sweep: block (e.g. ensemble: {cycle: 3})", lines.get(where))
    key = axis.key.split(".", 1)[1]
    for j, v in enumerate(axis.values):
        check_value(key, v, lambda m: SpecError(source, where, m, lines.get(f"{where}[{j}]",
                                                                            lines.get(where))))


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
            if isinstance(x, list) or x is None or (isinstance(x, dict) and not x):
                raise err(f"expected scalar values (numbers, strings, booleans) or mappings (merged "
                          f"into the mapping at the key), got {x!r}")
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


def _label(values: dict) -> str:
    return ", ".join(f"{k}={_fmt(v)}" for k, v in values.items())


def _point_experiment(spec, values, source, lines, base, name, limits, grid=(),
                      where_block="sweep") -> Experiment:
    label = _label(values)
    data = copy.deepcopy(spec)
    for axis, value in values.items():
        if axis.startswith("ensemble."):
            continue                        # the ensemble's, not the spec's
        try:
            if isinstance(value, dict):
                merge_key(data, axis, copy.deepcopy(value))
            else:
                set_key(data, axis, value)
        except OverrideError as exc:
            raise SpecError(source, f"{where_block}.{axis}", f"no such key in the spec: {exc}",
                            lines.get(f"{where_block}.{axis}")) from None
    data["name"] = name
    try:
        exp = from_dict(data, f"{source} (point {label})", {}, base, limits)
        # the label may hold a / (a value "240 /s"): it names no folder
        return dataclasses.replace(exp, name=f"{name} [{label}]")
    except SpecError as exc:
        # name the axis whose value the loader rejected (the most specific one), at
        # the line of that value in the axis' list, or of the axis
        hits = [k for k in values if exc.key == _bracketed(k) or exc.key.startswith(_bracketed(k) + ".")]
        hit = max(hits, key=len) if hits else None
        where = f"{where_block}.{hit}" if hit else exc.key
        line = lines.get(where, lines.get(where_block))
        axis = next((a for a in grid if a.key == hit), None)
        if axis is not None and len(axis.values) > 1:
            j = next(j for j, v in enumerate(axis.values) if v is values[hit])
            line = lines.get(f"{where}[{j}]", line)
        raise SpecError(source, where, f"at the point {label}: {exc.key}: {exc.detail}", line) from None


def _fmt(v: Any) -> str:
    if isinstance(v, dict):       # a record: its file names it
        inner = v.get("file")
        return Path(inner).name if isinstance(inner, str) else "{" + ", ".join(f"{k}: {_fmt(x)}" for k, x in v.items()) + "}"
    return f"{v:.6g}" if isinstance(v, float) else str(v)
