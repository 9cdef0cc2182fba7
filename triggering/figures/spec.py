"""Figure specs (``experiments/paper/figN.yaml``), read and checked once.

Two kinds, both with ``figure`` (its number), an optional ``title`` and a
list of ``curves``, each with a ``label``, a ``color`` (a name of the
palette below or ``#rrggbb``) and a line ``style`` (solid, dashed, dotted,
dashdot):

* **time series** (Figs. 3-7): a ``base`` experiment (a spec file, relative
  to the figure spec, or a mapping) and per curve dotted-key overrides
  ``set: {pressure: 50, vibration.0.rho: 0}`` (see
  :mod:`triggering.experiment.overrides`); a curve may name its own
  ``base``; a top-level ``set`` applies to every curve first.  Every curve
  becomes a validated :class:`~triggering.experiment.spec.Experiment`.
* **steady state** (Figs. 1, 2): a ``material``, a ``pressure`` and a
  sweep (``shear_rate`` or ``chi``: ``{min, max, points}``, logarithmic
  for the shear rate); curves give ``friction``, ``rho``, ``chi_tilde``.

Figure-specific keys (``strain_window``, ``phase_window``, ...) are named
by the figure module and checked here.  Errors are
:class:`~triggering.experiment.load.SpecError`: file, line, key, what was
expected.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..experiment.load import (SpecError, _Ctx, _check_keys, _mapping, _number, from_dict,
                               read_spec_file, read_yaml)
from ..experiment.overrides import OverrideError, with_overrides
from ..experiment.spec import Experiment, default_chi_tilde
from ..model.parameters import Material

__all__ = ["Curve", "SeriesSpec", "SteadySpec", "load_series", "load_steady", "PALETTE", "STYLES"]

# Okabe & Ito (the palette of triggering.report), by name
PALETTE = {"blue": "#0072B2", "red": "#D55E00", "green": "#009E73", "purple": "#CC79A7",
           "orange": "#E69F00", "sky": "#56B4E9", "yellow": "#F0E442", "black": "#000000",
           "gray": "#777777"}
STYLES = {"solid": "-", "dashed": "--", "dotted": ":", "dashdot": "-."}
CURVE_KEYS = ("label", "color", "style")


@dataclass(frozen=True)
class Curve:
    """One curve: its label and look, and what it is computed from: an
    experiment (time series) or (friction, rho, chi_tilde) (steady state)."""
    label: str
    color: str
    style: str                                # matplotlib line style
    experiment: Experiment | None = None
    friction: bool = True
    rho: float = 0.0
    chi_tilde: float | None = None
    offset: float = 0.0                       # MPa added to the stress when drawn


@dataclass(frozen=True)
class SeriesSpec:
    figure: int
    title: str
    curves: tuple[Curve, ...]
    options: dict                             # the figure's own keys, checked
    source: str


@dataclass(frozen=True)
class SteadySpec:
    figure: int
    title: str
    material: Material
    pressure: float | None
    sweep: str                                # "shear_rate" or "chi"
    lo: float
    hi: float
    points: int
    curves: tuple[Curve, ...]
    options: dict
    source: str


def _read(path) -> tuple[dict, _Ctx, Path]:
    path = Path(path)
    data, lines = read_yaml(read_spec_file(path, "figure spec"), str(path))
    ctx = _Ctx(str(path), lines, path.resolve().parent)
    return _mapping(ctx, data, ""), ctx, path


def _figure_number(ctx, d) -> int:
    return _number(ctx, d, "figure", "", lo=1, integer=True, required=True)


def _title(ctx, d) -> str:
    t = d.get("title", "")
    if not isinstance(t, str):
        raise ctx.error("title", f"expected a string, got {t!r}")
    return t


def _look(ctx, c: dict, key: str, i: int) -> tuple[str, str, str]:
    label = c.get("label")
    if not isinstance(label, str) or not label:
        raise ctx.error(f"{key}.label", f"expected the curve's legend label (a string), got {label!r}")
    color = c.get("color", list(PALETTE)[i % len(PALETTE)])
    if not (isinstance(color, str) and (color in PALETTE or re.fullmatch(r"#[0-9a-fA-F]{6}", color))):
        raise ctx.error(f"{key}.color", f"expected one of {', '.join(PALETTE)} or #rrggbb, got {color!r}")
    style = c.get("style", "solid")
    if style not in STYLES:
        raise ctx.error(f"{key}.style", f"expected one of {', '.join(STYLES)}, got {style!r}")
    return label, PALETTE.get(color, color), STYLES[style]


def _options(ctx, d: dict, options: dict) -> dict:
    """Figure-specific keys: ``options`` maps each to its kind: ``"number"``,
    ``"window"`` (a [lo, hi] pair of numbers, lo < hi) or ``"bool"``."""
    out = {}
    for k, kind in options.items():
        v = d.get(k)
        if v is None:
            continue
        if kind == "number":
            out[k] = _number(ctx, d, k, "", lo=0.0)
        elif kind == "bool":
            if not isinstance(v, bool):
                raise ctx.error(k, f"expected true or false, got {v!r}")
            out[k] = v
        elif kind == "window":
            ok = (isinstance(v, list) and len(v) == 2
                  and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v) and v[0] < v[1])
            if not ok:
                raise ctx.error(k, f"expected [lo, hi] with lo < hi (strain), got {v!r}")
            out[k] = (float(v[0]), float(v[1]))
        else:                                                    # pragma: no cover
            raise ValueError(f"unknown option kind {kind!r}")
    return out


def _dotted(key: str) -> str:
    return re.sub(r"\[(\d+)\]", r".\1", key)


def _base(ctx: _Ctx, v: Any, key: str) -> tuple[dict, str, dict, Path]:
    """The base experiment mapping, where it was written, its line map and
    the folder its relative paths resolve in; validated as it is."""
    if isinstance(v, str):
        p = Path(v)
        p = p if p.is_absolute() else ctx.base / p
        if not p.is_file():
            raise ctx.error(key, f"no such experiment spec: {v} (looked for {p})")
        data, lines = read_yaml(read_spec_file(p), str(p))
        source, where = str(p), p.parent
    elif isinstance(v, dict):
        data, source, where = v, ctx.source, ctx.base
        lines = {k[len(key) + 1:]: n for k, n in ctx.lines.items() if k.startswith(key + ".")}
    else:
        raise ctx.error(key, f"expected an experiment spec file or mapping, got {v!r}")
    try:
        from_dict(data, source, lines, where)
    except SpecError as exc:
        if isinstance(v, str):
            raise
        raise SpecError(ctx.source, f"{key}.{exc.key}", exc.detail, exc.line) from None
    return data, source, lines, where


def _overrides(ctx, s: Any, key: str) -> dict:
    """The mapping of dotted keys to values at ``key`` (a ``set:``)."""
    if s is None:
        return {}
    if not isinstance(s, dict):
        raise ctx.error(key, f"expected a mapping of dotted keys to values, got {s!r}")
    for k in s:
        if not isinstance(k, str):
            raise ctx.error(key, f"expected dotted keys such as pressure or vibration.0.rho, got {k!r}")
    return s


def _experiment(ctx, base, sets: list[tuple[str, dict]], name: str, outputs) -> Experiment:
    """The base with each (key, overrides) applied in turn, validated; an
    error in an override is reported at its line in the figure spec."""
    data, source, lines, where = base
    data = dict(data)
    for set_key, s in sets:
        for k, v in s.items():
            try:
                data = with_overrides(data, {k: v})
            except OverrideError as exc:
                raise ctx.error(f"{set_key}.{k}", str(exc)) from None
    data["name"] = name
    data["outputs"] = list(outputs)
    try:
        return from_dict(data, source, lines, where)
    except SpecError as exc:
        dotted = _dotted(exc.key)
        for set_key, s in reversed(sets):
            for k in s:
                if dotted == k or dotted.startswith(k + ".") or k.startswith(dotted + "."):
                    raise ctx.error(f"{set_key}.{k}", exc.detail) from None
        if sets and sets[-1][1]:
            raise ctx.error(sets[-1][0], f"with these overrides, {exc.key}: {exc.detail}") from None
        raise


def load_series(path, *, outputs=("trajectory", "events", "summary"), options=None) -> SeriesSpec:
    """A time-series figure spec (see the module doc); each curve's
    experiment computes only ``outputs``."""
    options = options or {}
    d, ctx, path = _read(path)
    _check_keys(ctx, d, ("figure", "title", "base", "set", "curves", *options), "",
                required=("figure", "curves"))
    top = _overrides(ctx, d.get("set"), "set")
    base = _base(ctx, d["base"], "base") if "base" in d else None
    curves_raw = d["curves"]
    if not isinstance(curves_raw, list) or not curves_raw:
        raise ctx.error("curves", f"expected a non-empty list of curves, got {curves_raw!r}")
    curves = []
    for i, c in enumerate(curves_raw):
        key = f"curves[{i}]"
        c = _mapping(ctx, c, key)
        _check_keys(ctx, c, (*CURVE_KEYS, "base", "set", "offset"), key, required=("label",))
        label, color, style = _look(ctx, c, key, i)
        b = _base(ctx, c["base"], f"{key}.base") if "base" in c else base
        if b is None:
            raise ctx.error(f"{key}.base", "required key is missing: no top-level base either "
                            "(an experiment spec file or mapping)")
        own = _overrides(ctx, c.get("set"), f"{key}.set")
        exp = _experiment(ctx, b, [("set", top), (f"{key}.set", own)],
                          f"{path.stem}-{i}", outputs)
        curves.append(Curve(label, color, style, experiment=exp,
                            offset=_number(ctx, c, "offset", key, unit="MPa", default=0.0)))
    return SeriesSpec(_figure_number(ctx, d), _title(ctx, d), tuple(curves),
                      _options(ctx, d, options), str(path))


def load_steady(path, *, sweep: str, options=None) -> SteadySpec:
    """A steady-state figure spec: ``sweep`` is ``shear_rate`` (1/s,
    logarithmic points; needs a ``pressure``) or ``chi``."""
    options = options or {}
    d, ctx, path = _read(path)
    _check_keys(ctx, d, ("figure", "title", "material", "pressure", sweep, "curves", *options), "",
                required=("figure", sweep, *(("pressure",) if sweep == "shear_rate" else ())))
    from ..laws.stz import read_material
    material, _ = read_material(ctx, d.get("material"))
    pressure = _number(ctx, d, "pressure", "", unit="MPa", lo=0.0, lo_open=True)
    unit = "1/s" if sweep == "shear_rate" else ""
    s = _mapping(ctx, d[sweep], sweep)
    _check_keys(ctx, s, ("min", "max", "points"), sweep, required=("min", "max"))
    lo = _number(ctx, s, "min", sweep, unit=unit, lo=0.0, lo_open=True, required=True)
    hi = _number(ctx, s, "max", sweep, unit=unit, lo=0.0, lo_open=True, required=True)
    if hi <= lo:
        raise ctx.error(f"{sweep}.max", f"expected a value > min ({lo:g}), got {hi:g}")
    points = _number(ctx, s, "points", sweep, lo=2, integer=True, default=101)
    curves = []
    raw = d.get("curves", [{"label": sweep}])
    if not isinstance(raw, list) or not raw:
        raise ctx.error("curves", f"expected a non-empty list of curves, got {raw!r}")
    for i, c in enumerate(raw):
        key = f"curves[{i}]"
        c = _mapping(ctx, c, key)
        _check_keys(ctx, c, (*CURVE_KEYS, "friction", "rho", "chi_tilde"), key, required=("label",))
        label, color, style = _look(ctx, c, key, i)
        friction = c.get("friction", True)
        if not isinstance(friction, bool):
            raise ctx.error(f"{key}.friction", f"expected true or false, got {friction!r}")
        rho = _number(ctx, c, "rho", key, lo=0.0, default=0.0)
        ct = _number(ctx, c, "chi_tilde", key, lo=0.0, lo_open=True,
                     default=default_chi_tilde(rho) if rho > 0 else None)
        curves.append(Curve(label, color, style, friction=friction, rho=rho, chi_tilde=ct))
    return SteadySpec(_figure_number(ctx, d), _title(ctx, d), material, pressure, sweep, lo, hi,
                      points, tuple(curves), _options(ctx, d, options), str(path))
