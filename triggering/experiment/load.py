"""Read an experiment spec (YAML file, YAML text or dict) into an
:class:`~triggering.experiment.spec.Experiment`, checking it once.

Every problem is a :class:`SpecError` whose message names the file, the
line, the key path and what was expected, e.g.::

    fig3.yaml:7: loading[0].shear_rate: expected a number > 0 (1/s), got -100
"""
from __future__ import annotations

import difflib
import math
from dataclasses import fields
from pathlib import Path
from typing import Any

import yaml

from ..model.parameters import PRESETS, Material
from .spec import (METHODS, OUTPUTS, EventOptions, Experiment, InitialState, LoadingSegment,
                   SolverOptions, VibrationWindow, default_chi_tilde)

__all__ = ["SpecError", "load", "parse", "from_dict"]

TOP_KEYS = ("name", "description", "material", "friction", "pressure", "initial", "loading",
            "vibration", "solver", "events", "outputs")


class SpecError(ValueError):
    """An invalid experiment spec: where (file, line, key) and what was expected."""

    def __init__(self, source: str, key: str, message: str, line: int | None = None):
        self.source, self.key, self.line, self.detail = source, key, line, message
        where = f"{source}:{line}" if line else source
        super().__init__(f"{where}: {key or '<top>'}: {message}")


class _Ctx:
    """Source name and the line of every key path, for error messages."""

    def __init__(self, source: str, lines: dict[str, int]):
        self.source, self.lines = source, lines

    def error(self, key: str, message: str) -> SpecError:
        line = self.lines.get(key)
        parent = key
        while line is None and parent:
            parent = parent.rpartition(".")[0] if "." in parent else ""
            line = self.lines.get(parent)
        return SpecError(self.source, key, message, line)


def _line_map(node, path: str, out: dict[str, int]) -> None:
    out.setdefault(path, node.start_mark.line + 1)
    if isinstance(node, yaml.MappingNode):
        for k, v in node.value:
            sub = f"{path}.{k.value}" if path else str(k.value)
            out[sub] = k.start_mark.line + 1
            _line_map(v, sub, out)
    elif isinstance(node, yaml.SequenceNode):
        for i, v in enumerate(node.value):
            _line_map(v, f"{path}[{i}]", out)


def parse(text: str, source: str = "<string>") -> Experiment:
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        data = loader.construct_document(node) if node is not None else None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark is not None else None
        raise SpecError(source, "", f"not valid YAML: {getattr(exc, 'problem', exc)}", line) from None
    finally:
        loader.dispose()
    lines: dict[str, int] = {}
    if node is not None:
        _line_map(node, "", lines)
    return from_dict(data, source, lines)


def load(path: str | Path) -> Experiment:
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise SpecError(str(path), "", f"cannot read the spec file: {exc.strerror}") from None
    exp = parse(text, str(path))
    if exp.name == "":
        exp = _with_name(exp, path.stem)
    return exp


def _with_name(exp: Experiment, name: str) -> Experiment:
    import dataclasses
    return dataclasses.replace(exp, name=name)


# --- checks -------------------------------------------------------------

def _describe(v: Any) -> str:
    return f"{v!r}" if not isinstance(v, (dict, list)) else type(v).__name__


def _mapping(ctx: _Ctx, v: Any, key: str) -> dict:
    if not isinstance(v, dict):
        raise ctx.error(key, f"expected a mapping of keys to values, got {_describe(v)}")
    return v


def _check_keys(ctx: _Ctx, d: dict, allowed, key: str, required=()) -> None:
    for k in d:
        if k not in allowed:
            sub = f"{key}.{k}" if key else str(k)
            near = difflib.get_close_matches(str(k), list(allowed), n=1)
            hint = f"; did you mean {near[0]!r}?" if near else f"; valid keys: {', '.join(allowed)}"
            raise ctx.error(sub, f"unknown key {k!r}{hint}")
    for k in required:
        if k not in d:
            raise ctx.error(f"{key}.{k}" if key else k, "required key is missing")


def _number(ctx: _Ctx, d: dict, k: str, key: str, *, unit: str = "", default=None,
            lo: float | None = None, lo_open: bool = False, hi: float | None = None,
            required: bool = False, integer: bool = False):
    path = f"{key}.{k}" if key else k
    if k not in d or d[k] is None:
        if required:
            raise ctx.error(path, f"required key is missing (a number{' in ' + unit if unit else ''})")
        return default
    v = d[k]
    bound = ""
    if lo is not None:
        bound = f" {'>' if lo_open else '>='} {lo:g}"
    if hi is not None:
        bound += f"{' and' if bound else ''} <= {hi:g}"
    what = f"{'an integer' if integer else 'a number'}{bound}{' (' + unit + ')' if unit else ''}"
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ctx.error(path, f"expected {what}, got {_describe(v)}")
    if integer and not float(v).is_integer():
        raise ctx.error(path, f"expected {what}, got {v!r}")
    if not math.isfinite(v):
        raise ctx.error(path, f"expected {what}, got {v!r}")
    if lo is not None and (v <= lo if lo_open else v < lo):
        raise ctx.error(path, f"expected {what}, got {v!r}")
    if hi is not None and v > hi:
        raise ctx.error(path, f"expected {what}, got {v!r}")
    return int(v) if integer else float(v)


def _list(ctx: _Ctx, v: Any, key: str, allow_empty: bool = False) -> list:
    if isinstance(v, dict):
        v = [v]            # a single segment need not be wrapped in a list
    if not isinstance(v, list) or (not v and not allow_empty):
        raise ctx.error(key, f"expected a {'' if allow_empty else 'non-empty '}list, got {_describe(v)}")
    return v


# --- sections -----------------------------------------------------------

def _material(ctx: _Ctx, v: Any) -> tuple[Material, str]:
    if v is None:
        v = "angular-quartz-sand"
    if isinstance(v, str):
        if v not in PRESETS:
            near = difflib.get_close_matches(v, list(PRESETS), n=1)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            raise ctx.error("material", f"unknown preset {v!r}{hint} (known: {', '.join(PRESETS)})")
        return PRESETS[v], v
    d = _mapping(ctx, v, "material")
    names = [f.name for f in fields(Material)]
    _check_keys(ctx, d, ["preset", *names], "material")
    base_name = d.get("preset", "angular-quartz-sand")
    if not isinstance(base_name, str) or base_name not in PRESETS:
        raise ctx.error("material.preset", f"expected one of {', '.join(PRESETS)}, got {_describe(base_name)}")
    base = PRESETS[base_name]
    changes = {k: _number(ctx, d, k, "material") for k in names if k in d}
    changes = {k: x for k, x in changes.items() if x != getattr(base, k)}
    try:
        mat = base.replace(**changes)
    except ValueError as exc:
        raise ctx.error("material", str(exc)) from None
    label = base_name + ("" if not changes else " (" + ", ".join(f"{k}={x:g}" for k, x in changes.items()) + ")")
    return mat, label


def _loading(ctx: _Ctx, v: Any) -> tuple[LoadingSegment, ...]:
    if v is None:
        raise ctx.error("loading", "required key is missing (a list of {shear_rate, until_strain} segments)")
    segs = []
    prev = 0.0
    for i, item in enumerate(_list(ctx, v, "loading")):
        key = f"loading[{i}]"
        d = _mapping(ctx, item, key)
        _check_keys(ctx, d, ("shear_rate", "until_strain"), key, required=("shear_rate", "until_strain"))
        rate = _number(ctx, d, "shear_rate", key, unit="1/s", lo=0.0, lo_open=True, required=True)
        until = _number(ctx, d, "until_strain", key, lo=prev, lo_open=True, required=True)
        segs.append(LoadingSegment(rate, until))
        prev = until
    return tuple(segs)


def _vibration(ctx: _Ctx, v: Any, final_strain: float) -> tuple[VibrationWindow, ...]:
    if v is None:
        return ()
    out = []
    for i, item in enumerate(_list(ctx, v, "vibration", allow_empty=True)):
        key = f"vibration[{i}]"
        d = _mapping(ctx, item, key)
        _check_keys(ctx, d, ("kind", "rho", "chi_tilde", "start_strain", "end_strain"), key,
                    required=("rho", "start_strain", "end_strain"))
        kind = d.get("kind", "window")
        if kind != "window":
            raise ctx.error(f"{key}.kind", f"expected 'window', got {_describe(kind)}")
        rho = _number(ctx, d, "rho", key, lo=0.0, required=True)
        ct = _number(ctx, d, "chi_tilde", key, lo=0.0, lo_open=True,
                     default=default_chi_tilde(rho) if rho > 0 else 0.2)
        s0 = _number(ctx, d, "start_strain", key, lo=0.0, required=True)
        s1 = _number(ctx, d, "end_strain", key, lo=s0, lo_open=True, required=True)
        out.append(VibrationWindow(rho, ct, s0, s1))
    return tuple(out)


def _solver(ctx: _Ctx, v: Any) -> SolverOptions:
    if v is None:
        return SolverOptions()
    d = _mapping(ctx, v, "solver")
    _check_keys(ctx, d, ("method", "rtol", "atol", "max_steps", "max_step", "first_step"), "solver")
    method = d.get("method", "rodas")
    if method not in METHODS:
        near = difflib.get_close_matches(str(method), METHODS, n=1)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        raise ctx.error("solver.method", f"expected one of {', '.join(METHODS)}, got {_describe(method)}{hint}")
    return SolverOptions(
        method=method,
        rtol=_number(ctx, d, "rtol", "solver", lo=1e-14, hi=0.1, default=1e-6),
        atol=_number(ctx, d, "atol", "solver", lo=0.0, lo_open=True),
        max_steps=_number(ctx, d, "max_steps", "solver", lo=1, integer=True, default=2_000_000),
        max_step=_number(ctx, d, "max_step", "solver", unit="s", lo=0.0, lo_open=True),
        first_step=_number(ctx, d, "first_step", "solver", unit="s", lo=0.0, lo_open=True),
    )


def _events(ctx: _Ctx, v: Any) -> EventOptions:
    if v is None:
        return EventOptions()
    d = _mapping(ctx, v, "events")
    _check_keys(ctx, d, ("on", "off"), "events")
    on = _number(ctx, d, "on", "events", unit="multiple of the shear rate", lo=1.0, lo_open=True, default=10.0)
    off = _number(ctx, d, "off", "events", unit="multiple of the shear rate", lo=1.0, lo_open=True, default=2.0)
    if off >= on:
        raise ctx.error("events.off", f"expected a threshold below events.on ({on:g}), got {off:g}")
    return EventOptions(on, off)


def _outputs(ctx: _Ctx, v: Any) -> tuple[str, ...]:
    if v is None:
        return OUTPUTS
    items = [v] if isinstance(v, str) else v
    if not isinstance(items, list):
        raise ctx.error("outputs", f"expected a list drawn from {', '.join(OUTPUTS)}, got {_describe(v)}")
    for i, o in enumerate(items):
        if o not in OUTPUTS:
            near = difflib.get_close_matches(str(o), OUTPUTS, n=1)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            raise ctx.error(f"outputs[{i}]", f"expected one of {', '.join(OUTPUTS)}, got {_describe(o)}{hint}")
    return tuple(o for o in OUTPUTS if o in items)


def from_dict(data: Any, source: str = "<dict>", lines: dict[str, int] | None = None) -> Experiment:
    ctx = _Ctx(source, lines or {})
    d = _mapping(ctx, data, "")
    _check_keys(ctx, d, TOP_KEYS, "", required=("pressure", "loading"))
    name = d.get("name", "")
    if not isinstance(name, str):
        raise ctx.error("name", f"expected a string, got {_describe(name)}")
    material, label = _material(ctx, d.get("material"))
    friction = d.get("friction", True)
    if not isinstance(friction, bool):
        raise ctx.error("friction", f"expected true or false, got {_describe(friction)}")
    if not friction:
        material = material.replace(xi0=0.0)
        label += ", frictionless"
    pressure = _number(ctx, d, "pressure", "", unit="MPa", lo=0.0, lo_open=True, required=True)
    ini = d.get("initial")
    if ini is None:
        initial = InitialState()
    else:
        di = _mapping(ctx, ini, "initial")
        _check_keys(ctx, di, ("mu", "chi"), "initial")
        initial = InitialState(_number(ctx, di, "mu", "initial", default=1e-4),
                               _number(ctx, di, "chi", "initial", lo=0.0, lo_open=True, default=0.18))
    loading = _loading(ctx, d.get("loading"))
    return Experiment(
        name=name, material=material, material_name=label, pressure=pressure,
        loading=loading, initial=initial,
        vibration=_vibration(ctx, d.get("vibration"), loading[-1].until_strain),
        solver=_solver(ctx, d.get("solver")), events=_events(ctx, d.get("events")),
        outputs=_outputs(ctx, d.get("outputs")), friction=friction, source=source,
    )
