"""Read an experiment spec (YAML file, YAML text or dict) into an
:class:`~triggering.experiment.spec.Experiment`, checking it once.

Every problem is a :class:`SpecError` whose message names the file, the
line, the key path and what was expected, e.g.::

    fig3.yaml:7: loading[0].rate: expected a number > 0 (1/s), got -100
"""
from __future__ import annotations

import dataclasses
import difflib
import functools
import math
import re
from pathlib import Path
from typing import Any

import yaml

from ..laws import DEFAULT as DEFAULT_MODEL
from ..laws import MODELS
from ..laws import spec as law_spec
from . import units
from .limits import DEFAULT as DEFAULT_LIMITS
from .limits import Limits
from .load_stress import stress_list
from .plausible import warn_implausible       # a unit slip runs, with a warning
from .spec import (DEFAULT_OUTPUTS, METHODS, OUTPUTS, PULSE_KINDS, ClockAdvance, EventOptions,
                   Experiment, LoadingSegment, Pulse, RegimeOptions, SolverOptions, StressPulse,
                   ThresholdSearch, WaveformPulse, default_chi_tilde, schedule_module)

__all__ = ["SpecError", "load", "parse", "from_dict", "read_yaml"]

# Units a quantity with units may be converted to (plain numbers are taken in them).
CANONICAL_UNITS = ("MPa", "1/s", "s", "m", "m/s", "MPa/m", "MPa*s/m")


class SpecError(ValueError):
    """An invalid experiment spec: where (file, line, key) and what was expected."""

    def __init__(self, source: str, key: str, message: str, line: int | None = None):
        self.source, self.key, self.line, self.detail = source, key, line, message
        where = f"{source}:{line}" if line else source
        super().__init__(f"{where}: {key or '<top>'}: {message}")


class _Ctx:
    """Source name and the line of every key path, for error messages; the
    caps the spec is held to."""

    def __init__(self, source: str, lines: dict[str, int], base: Path | None = None,
                 limits: Limits | None = None):
        self.source, self.lines = source, lines
        self._base = base
        self.limits = limits or DEFAULT_LIMITS

    @property
    def base(self) -> Path:
        """Where relative paths resolve: the spec's folder, or the working
        directory (asked only by a spec that names a file)."""
        if self._base is None:
            self._base = Path.cwd()
        return self._base

    def error(self, key: str, message: str) -> SpecError:
        line = self.lines.get(key)
        parent = key
        while line is None and parent:
            parent = parent.rpartition(".")[0] if "." in parent else ""
            line = self.lines.get(parent)
        return SpecError(self.source, key, message, line)


def _line_map(node, path: str, out: dict[str, int], source: str) -> None:
    """The line of every key path under ``node``; a key given twice in one
    mapping is an error (YAML 1.2: keys are unique; PyYAML keeps the last).
    Aliases are walked as copies: call it after :func:`_check_size`."""
    out.setdefault(path, node.start_mark.line + 1)
    if isinstance(node, yaml.MappingNode):
        first: dict = {}
        for k, v in node.value:
            if isinstance(k, yaml.ScalarNode) and k.tag != "tag:yaml.org,2002:merge":
                line = k.start_mark.line + 1
                if k.value in first:
                    raise SpecError(source, f"{path}.{k.value}" if path else str(k.value),
                                    f"duplicate key {k.value!r}: given at line {first[k.value]} and "
                                    f"again at line {line} (keys of a mapping are unique)", line)
                first[k.value] = line
            sub = f"{path}.{k.value}" if path else str(k.value)
            out[sub] = k.start_mark.line + 1
            _line_map(v, sub, out, source)
    elif isinstance(node, yaml.SequenceNode):
        for i, v in enumerate(node.value):
            _line_map(v, f"{path}[{i}]", out, source)


def _check_size(node, source: str, limits: Limits) -> None:
    """The number of values ``node`` stands for with every alias expanded,
    counted without expanding (each node once, memoised), against
    ``limits.yaml_nodes``; an alias inside its own anchor is an error."""
    size: dict[int, int] = {}
    open_: set[int] = set()

    def count(n) -> int:
        if id(n) in size:
            return size[id(n)]
        if id(n) in open_:
            raise SpecError(source, "", "not valid YAML for a spec: an alias refers to a value that "
                            "contains it (a recursive structure)", n.start_mark.line + 1)
        open_.add(id(n))
        total = 1
        if isinstance(n, yaml.MappingNode):
            total += sum(count(k) + count(v) for k, v in n.value)
        elif isinstance(n, yaml.SequenceNode):
            total += sum(count(v) for v in n.value)
        open_.discard(id(n))
        size[id(n)] = total
        if total > limits.yaml_nodes:
            raise SpecError(source, "", limits.exceeded("yaml_nodes", "values, aliases expanded", total),
                            n.start_mark.line + 1)
        return total

    count(node)


class _SpecLoader(yaml.SafeLoader):
    """YAML with the YAML 1.2 core schema's scalars where 1.1 surprises:
    ``5e-4`` is a float (1.1 wants ``5.0e-4``), and only true/false are
    booleans (1.1 also reads on/off/yes/no, and ``events: {on: 10}``
    would lose its key).  Nesting deeper than ``limits.yaml_depth`` and
    more than ``limits.yaml_nodes`` values stop the composer (recursive:
    a deep enough list would end in a RecursionError)."""

    limits: Limits = DEFAULT_LIMITS
    _depth = 0
    _nodes = 0

    def compose_node(self, parent, index):
        self._depth += 1
        self._nodes += 1
        try:
            if self._depth > self.limits.yaml_depth or self._nodes > self.limits.yaml_nodes:
                mark = self.peek_event().start_mark
                deep = self._depth > self.limits.yaml_depth
                raise _TooLarge(self.limits.exceeded("yaml_depth", "levels of nesting", self._depth)
                                if deep else self.limits.exceeded("yaml_nodes", "values", self._nodes),
                                mark.line + 1)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


class _TooLarge(Exception):
    def __init__(self, message: str, line: int):
        super().__init__(message)
        self.line = line


_SpecLoader.yaml_implicit_resolvers = {
    k: [(tag, rx) for tag, rx in v if tag != "tag:yaml.org,2002:bool"]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_SpecLoader.add_implicit_resolver(
    "tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF"))
_SpecLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"), list("-+0123456789"))


def parse(text: str, source: str = "<string>", base: Path | None = None,
          limits: Limits | None = None) -> Experiment:
    data, lines = read_yaml(text, source, limits)
    return from_dict(data, source, lines, base, limits)


def read_yaml(text: str, source: str = "<string>",
              limits: Limits | None = None) -> tuple[Any, dict[str, int]]:
    """The YAML document in ``text`` (YAML 1.2 scalars) and the line of
    each key path in it (``loading[0].shear_rate`` -> line number).  Its
    size with aliases expanded, its depth and its keys (unique) are
    checked before the document is built."""
    limits = limits or DEFAULT_LIMITS
    loader = None
    try:
        loader = _SpecLoader(text)        # its reader refuses control characters already
        loader.limits = limits
        node = loader.get_single_node()
        if node is not None:
            _check_size(node, source, limits)
        lines: dict[str, int] = {}
        if node is not None:
            _line_map(node, "", lines, source)
        data = loader.construct_document(node) if node is not None else None
    except SpecError:
        raise
    except _TooLarge as exc:
        raise SpecError(source, "", str(exc), exc.line) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark is not None else None
        if line is None and isinstance(getattr(exc, "position", None), int):
            line = text.count("\n", 0, exc.position) + 1       # a ReaderError (e.g. a NUL byte)
        problem = getattr(exc, "problem", None) or getattr(exc, "reason", None) or str(exc)
        raise SpecError(source, "", f"not valid YAML: {_one_line(problem)}", line) from None
    except (ValueError, OverflowError) as exc:      # a scalar Python will not hold (an int of 5000 digits)
        raise SpecError(source, "", f"not valid YAML for a spec: {_one_line(str(exc))}") from None
    finally:
        if loader is not None:
            loader.dispose()
    return data, lines


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def read_spec_file(path: str | Path, what: str = "spec", limits: Limits | None = None) -> str:
    """The text of a spec file (UTF-8, at most ``limits.spec_bytes``), or a
    SpecError naming it."""
    limits = limits or DEFAULT_LIMITS
    try:
        with open(path, "rb") as f:       # a bounded read: /dev/zero is a "file" too
            raw = f.read(limits.spec_bytes + 1)
    except OSError as exc:
        raise SpecError(str(path), "", f"cannot read the {what} file: {exc.strerror}") from None
    if len(raw) > limits.spec_bytes:
        raise SpecError(str(path), "", f"the {what} file is too large: "
                        + limits.exceeded("spec_bytes", "bytes", len(raw)).replace(
                            f"got {len(raw):,}", "got more"))
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        raise SpecError(str(path), "", f"not a text file (YAML in UTF-8): byte 0x{raw[exc.start]:02x} "
                        f"at offset {exc.start} is not UTF-8", line) from None


def load(path: str | Path, limits: Limits | None = None) -> Experiment:
    path = Path(path)
    exp = parse(read_spec_file(path, limits=limits), str(path), path.resolve().parent, limits)
    if exp.name == "":
        why = name_problem(path.stem)
        if why:
            raise SpecError(str(path), "name", f"the file name {path.stem!r} is not a usable name "
                            f"({why}); give the spec a name:")
        exp = _with_name(exp, path.stem)
    return exp


def _with_name(exp: Experiment, name: str) -> Experiment:
    return dataclasses.replace(exp, name=name)


MAX_NAME = 200        # a file name is at most 255 bytes; the staging folder adds a suffix
_CONTROL = re.compile("[\x00-\x1f\x7f]")


def name_problem(name: str) -> str | None:
    """Why ``name`` cannot name a run (it becomes the folder results/<name>),
    or None.  A name is a label, not a path."""
    if name in (".", ".."):
        return f"{name!r} is a path, not a label"
    if "/" in name or "\\" in name:
        return "a name is a label, not a path: no / or \\"
    if _CONTROL.search(name):
        return "no control characters"
    if len(name.encode()) > MAX_NAME:
        return f"at most {MAX_NAME} bytes"
    return None


# --- checks -------------------------------------------------------------

def _describe(v: Any) -> str:
    if isinstance(v, (dict, list)) and not v:
        return "an empty list" if isinstance(v, list) else "an empty mapping"
    return f"{v!r}" if not isinstance(v, (dict, list)) else type(v).__name__


_SCALARS = (str, int, float, bool, type(None))


def _content_key(v: Any):
    """A spec value as a hashable key that tells its types apart (True is
    not 1, 1 is not 1.0: they validate differently); TypeError for what a
    spec read from YAML does not hold."""
    t = type(v)
    if t in _SCALARS:
        # -0.0 == 0.0, yet a sign is read as given
        return (t, v) if t is not float or v != 0.0 else (t, v, math.copysign(1.0, v))
    if t is dict:
        return dict, tuple((k, _content_key(x)) for k, x in v.items())
    if t is list or t is tuple:
        return t, tuple(_content_key(x) for x in v)
    raise TypeError(t)


def _by_content(read):
    """``read(ctx, v, *args)`` of a spec section, remembered per distinct
    content of ``v`` and ``args``: a pure function of them (it reads no
    file, no cap of ``ctx.limits``, and warns of nothing), whose result is
    frozen.  A user looping over dicts changes a number or two: the
    sections left alone (solver, events, regime, loading, ...) are read
    once.  A bad section raises, and nothing is remembered."""
    memo: dict = {}

    @functools.wraps(read)
    def cached(ctx, v, *args):
        try:
            key = (_content_key(v), args)
            hit = memo.get(key)
        except TypeError:                   # something a YAML reader does not make: read it each time
            return read(ctx, v, *args)
        if hit is None:
            hit = read(ctx, v, *args)
            if len(memo) >= 512:
                memo.clear()
            memo[key] = hit
        return hit

    cached.uncached = read
    return cached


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
    v = d.get(k)
    if v is None:
        if required:
            raise ctx.error(f"{key}.{k}" if key else k,
                            f"required key is missing (a number{' in ' + unit if unit else ''})")
        return default
    if isinstance(v, str) and not integer:
        try:
            v = units.to_canonical(v, unit if unit in CANONICAL_UNITS else "")
        except ValueError as exc:
            raise ctx.error(f"{key}.{k}" if key else k, f"expected a number{' in ' + unit if unit else ''} "
                            f"or a quantity with units; {exc}") from None
    # a plain int or float within its bounds (most values): no message built
    t = type(v)
    if ((t is float or (t is int and -2 ** 63 < v < 2 ** 63)) and math.isfinite(v)
            and (not integer or (float(v).is_integer() and (hi is not None or abs(v) <= MAX_INTEGER)))
            and (lo is None or (v > lo if lo_open else v >= lo)) and (hi is None or v <= hi)):
        return int(v) if integer else float(v)
    return _number_error(ctx, v, f"{key}.{k}" if key else k, unit, lo, lo_open, hi, integer)


def _number_error(ctx: _Ctx, v, path: str, unit: str, lo, lo_open: bool, hi, integer: bool):
    """The check of :func:`_number` in full, with its messages, for a value
    its fast path did not take (a bool, another type, out of bounds)."""
    bound = ""
    if lo is not None:
        bound = f" {'>' if lo_open else '>='} {lo:g}"
    if hi is not None:
        bound += f"{' and' if bound else ''} <= {hi:g}"
    what = f"{'an integer' if integer else 'a number'}{bound}{' (' + unit + ')' if unit else ''}"
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ctx.error(path, f"expected {what}, got {_describe(v)}")
    if isinstance(v, int) and not -2 ** 63 < v < 2 ** 63:
        raise ctx.error(path, f"expected {what}, got an integer of {len(str(abs(v)))} digits")
    if integer and not float(v).is_integer():
        raise ctx.error(path, f"expected {what}, got {v!r}")
    if not math.isfinite(v):
        raise ctx.error(path, f"expected {what}, got {v!r}")
    if integer and hi is None and abs(v) > MAX_INTEGER:
        raise ctx.error(path, f"expected {what} and <= {MAX_INTEGER:g}, got {v!r}")
    if lo is not None and (v <= lo if lo_open else v < lo):
        raise ctx.error(path, f"expected {what}, got {v!r}")
    if hi is not None and v > hi:
        raise ctx.error(path, f"expected {what}, got {v!r}")
    return int(v) if integer else float(v)


MAX_INTEGER = 1e9        # counts, cycles, steps: beyond this a run would not end anyway


def _list(ctx: _Ctx, v: Any, key: str, allow_empty: bool = False) -> list:
    if isinstance(v, dict):
        v = [v]            # a single segment need not be wrapped in a list
    if not isinstance(v, list) or (not v and not allow_empty):
        raise ctx.error(key, f"expected a {'' if allow_empty else 'non-empty '}list, got {_describe(v)}")
    return v


# --- sections -----------------------------------------------------------

def _one_of(ctx: _Ctx, d: dict, key: str, names: tuple[str, ...], what: str) -> str:
    given = [n for n in names if d.get(n) is not None]
    if len(given) != 1:
        found = f"got {', '.join(given)}" if given else "got none"
        raise ctx.error(key if not given else f"{key}.{given[-1]}",
                        f"expected exactly one of {', '.join(names)} ({what}), {found}")
    return given[0]


def _foreign_key(ctx: _Ctx, d: dict, key: str, model: str, own) -> None:
    """A key of another law in a section of this one: named, with the law
    (the first registered that has it, and any other)."""
    for k in d:
        if k in own:
            continue
        others = [m for m in MODELS if m != model and k in _section_keys(m, key)]
        if others:
            also = f"; {' and '.join(others[1:])} {'has' if len(others) == 2 else 'have'} it too" \
                if len(others) > 1 else ""
            raise ctx.error(f"{key}.{k}" if key else str(k),
                            f"a key of the {others[0]} model, not of {model} (model: {model}{also}); "
                            f"{model} takes {', '.join(own)}")


def _section_keys(model: str, section: str) -> tuple[str, ...]:
    """The keys a law's spec takes in a section ("" for the top level)."""
    spec = law_spec(model)
    if section.startswith("loading"):
        rate, rate_end, until = spec.loading_keys
        return (rate, rate_end, until, "until_time", "duration", "pressure")
    if section == "":
        return spec.top_keys
    if section == "regime":
        return REGIME_KEYS + (spec.chunk_key,)
    return spec.sections.get(section, ())


@_by_content
def _loading(ctx: _Ctx, v: Any, model: str = DEFAULT_MODEL) -> tuple[LoadingSegment, ...]:
    spec = law_spec(model)
    rate, rate_end, until = spec.loading_keys
    rate_unit, drive_unit = spec.drive_units
    if v is None:
        raise ctx.error("loading", f"required key is missing (a list of segments such as "
                        f"{spec.loading_example})")
    segs = []
    own = _section_keys(model, "loading")
    for i, item in enumerate(_list(ctx, v, "loading")):
        key = f"loading[{i}]"
        d = _mapping(ctx, item, key)
        _foreign_key(ctx, d, key, model, own)
        _check_keys(ctx, d, own, key, required=(rate,))
        _one_of(ctx, d, key, (until, "until_time", "duration"), "where the segment ends")
        seg = LoadingSegment(
            rate=_number(ctx, d, rate, key, unit=rate_unit, lo=0.0, required=True),
            rate_end=_number(ctx, d, rate_end, key, unit=rate_unit, lo=0.0),
            until_drive=_number(ctx, d, until, key, unit=drive_unit, lo=0.0, lo_open=True),
            until_time=_number(ctx, d, "until_time", key, unit="s", lo=0.0, lo_open=True),
            duration=_number(ctx, d, "duration", key, unit="s", lo=0.0, lo_open=True),
            pressure=_number(ctx, d, "pressure", key, unit="MPa", lo=0.0, lo_open=True),
        )
        segs.append(seg)
    return tuple(segs)


PULSE_KEYS = {
    "window": ("rho", "chi_tilde", "start_time", "start_strain", "end_time", "end_strain",
               "duration", "count", "period"),
    "hann": ("rho", "chi_tilde", "start_time", "start_strain", "end_time", "end_strain",
             "duration", "count", "period"),
    "tukey": ("rho", "chi_tilde", "start_time", "start_strain", "end_time", "end_strain",
              "duration", "taper", "count", "period"),
    "gaussian": ("rho", "chi_tilde", "center_time", "center_strain", "sigma", "count", "period"),
    "waveform": ("file", "seed_id", "response", "bandpass", "units", "rho_peak", "rho_per_m_s2",
                 "time_scale", "start_time", "start_strain", "chi_tilde"),
}
UNITS_IN = ("displacement", "velocity", "acceleration")


def _path(ctx: _Ctx, d: dict, k: str, key: str, required: bool = False) -> str | None:
    v = d.get(k)
    if v is None:
        if required:
            raise ctx.error(f"{key}.{k}", "required key is missing (a file path)")
        return None
    if not isinstance(v, str):
        raise ctx.error(f"{key}.{k}", f"expected a file path, got {_describe(v)}")
    p = Path(v).expanduser()
    p = p if p.is_absolute() else ctx.base / p
    if not p.is_file():
        raise ctx.error(f"{key}.{k}", f"no such file: {v} (looked for {p})")
    return str(p)


def _pulse(ctx: _Ctx, d: dict, key: str, kind: str) -> Pulse:
    rho = _number(ctx, d, "rho", key, lo=0.0, required=True)
    return Pulse(kind=kind, rho=rho,
                 chi_tilde=_number(ctx, d, "chi_tilde", key, lo=0.0, lo_open=True,
                                   default=default_chi_tilde(rho) if rho > 0 else None),
                 **_placement(ctx, d, key, kind))


def _placement(ctx: _Ctx, d: dict, key: str, kind: str) -> dict:
    """Where a pulse of ``kind`` is (start, end or duration, or centre and
    sigma for a Gaussian; a step has a start only), its shape parameter and
    its repetition (count, period): the fields :class:`Pulse` and
    :class:`StressPulse` share."""
    if kind == "gaussian":
        _one_of(ctx, d, key, ("center_time", "center_strain"), "where the pulse peaks")
    else:
        _one_of(ctx, d, key, ("start_time", "start_strain"), "where the pulse starts")
        if kind != "step":
            _one_of(ctx, d, key, ("end_time", "end_strain", "duration"), "where the pulse ends")
    for a, b in (("start_strain", "end_strain"), ("start_time", "end_time")):
        if isinstance(d.get(a), (int, float)) and isinstance(d.get(b), (int, float)) and d[b] <= d[a]:
            raise ctx.error(f"{key}.{b}", f"expected a value > {a} ({d[a]:g}), got {d[b]:g}")
    count = _number(ctx, d, "count", key, lo=1, integer=True, default=1)
    if count > ctx.limits.pulses:        # before the train is laid out
        raise ctx.error(f"{key}.count", ctx.limits.exceeded("pulses", "pulses in a train", count))
    period = _number(ctx, d, "period", key, unit="s", lo=0.0, lo_open=True)
    if count > 1 and period is None:
        raise ctx.error(f"{key}.period", "required key is missing: a train (count > 1) needs a period (s)")
    p = dict(
        start_time=_number(ctx, d, "start_time", key, unit="s"),
        start_strain=_number(ctx, d, "start_strain", key, lo=0.0),
        end_time=_number(ctx, d, "end_time", key, unit="s"),
        end_strain=_number(ctx, d, "end_strain", key, lo=0.0),
        duration=_number(ctx, d, "duration", key, unit="s", lo=0.0, lo_open=True),
        taper=_number(ctx, d, "taper", key, lo=0.0, hi=1.0, required=kind == "tukey"),
        sigma=_number(ctx, d, "sigma", key, unit="s", lo=0.0, lo_open=True, required=kind == "gaussian"),
        center_time=_number(ctx, d, "center_time", key, unit="s"),
        center_strain=_number(ctx, d, "center_strain", key, lo=0.0),
        count=count, period=period)
    if count > 1:
        length = (2 * 8.0 * p["sigma"]) if kind == "gaussian" else None
        if length is not None and period < length:
            raise ctx.error(f"{key}.period", f"expected a period >= the pulse length ({length:g} s), got {period:g}")
    return p


def _record_source(ctx: _Ctx, d: dict, key: str) -> dict:
    """The keys that say which record and how it is read (file, response,
    seed_id, units, bandpass), checked."""
    file = _path(ctx, d, "file", key, required=True)
    response = _path(ctx, d, "response", key)
    seed_id = d.get("seed_id")
    if seed_id is not None and not isinstance(seed_id, str):
        raise ctx.error(f"{key}.seed_id", f"expected a SEED id NET.STA.LOC.CHA, got {_describe(seed_id)}")
    units = d.get("units")
    if units is not None and units not in UNITS_IN:
        raise ctx.error(f"{key}.units", f"expected one of {', '.join(UNITS_IN)}, got {_describe(units)}")
    bp = d.get("bandpass")
    if bp is not None:
        if not (isinstance(bp, list) and len(bp) == 2 and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in bp)
                and 0 < bp[0] < bp[1]):
            raise ctx.error(f"{key}.bandpass", f"expected [fmin, fmax] in Hz with 0 < fmin < fmax, got {_describe(bp) if not isinstance(bp, list) else bp}")
        bp = (float(bp[0]), float(bp[1]))
    if d.get("start_time") is not None and d.get("start_strain") is not None:
        raise ctx.error(f"{key}.start_strain", "expected one of start_time, start_strain, got both")
    start_time = _number(ctx, d, "start_time", key, unit="s", default=None)
    start_strain = _number(ctx, d, "start_strain", key, lo=0.0)
    return dict(file=file, seed_id=seed_id, response=response, bandpass=bp, units=units,
                time_scale=_number(ctx, d, "time_scale", key, lo=0.0, lo_open=True, default=1.0),
                start_strain=start_strain,
                # neither given: the record's first sample at t = 0
                start_time=0.0 if start_time is None and start_strain is None else start_time)


def _read_now(ctx: _Ctx, key: str, read, w):
    """Read the record of ``w`` with ``read`` (memoised: the run reads the
    same) now, so that a bad trace id or response is a spec error, found
    before running."""
    from .waveform import WaveformError
    try:
        return read(w.file, w.seed_id, w.response, w.bandpass, w.units)
    except WaveformError as exc:
        raise ctx.error(f"{key}.{exc.key}", str(exc.args[0])) from None


def _waveform(ctx: _Ctx, d: dict, key: str) -> WaveformPulse:
    source = _record_source(ctx, d, key)
    file = source["file"]
    _one_of(ctx, d, key, ("rho_peak", "rho_per_m_s2"), "how the intensity is scaled to rho")
    w = WaveformPulse(
        chi_tilde=0.0, **source,
        rho_peak=_number(ctx, d, "rho_peak", key, lo=0.0, lo_open=True),
        rho_per_m_s2=_number(ctx, d, "rho_per_m_s2", key, unit="", lo=0.0, lo_open=True))
    from .schedule import read_record
    rec = _read_now(ctx, key, read_record, w)
    import numpy as np
    top = float(np.max(rec.intensity)) if len(rec.intensity) else 0.0
    if not np.all(np.isfinite(rec.intensity)):
        raise ctx.error(f"{key}.file", f"the record {Path(file).name} has samples that are not finite numbers")
    if not top > 0:
        raise ctx.error(f"{key}.file", f"the record {Path(file).name} has no signal (its intensity is zero "
                        "throughout): nothing to scale to rho")
    if w.rho_peak is not None:
        peak = w.rho_peak
    else:
        peak = w.rho_per_m_s2 * 4 * math.pi ** 2 * top
    ct = _number(ctx, d, "chi_tilde", key, lo=0.0, lo_open=True,
                 default=default_chi_tilde(peak) if peak > 0 else 0.2)
    return dataclasses.replace(w, chi_tilde=ct)


def _numbers(ctx: _Ctx, d: dict, k: str, key: str, **bounds) -> tuple[float, ...] | None:
    """A number or a list of numbers (a sweep) under key ``k``."""
    v = d.get(k)
    if v is None:
        return None
    items = v if isinstance(v, list) else [v]
    if not items:
        raise ctx.error(f"{key}.{k}", "expected a number or a non-empty list of numbers")
    return tuple(_number(ctx, {k: x}, k, key, **bounds) for x in items)


def _clock_advance(ctx: _Ctx, v: Any, model: str = DEFAULT_MODEL) -> ClockAdvance | None:
    """The clock-advance block: one mechanism, a vibration ``pulse`` (STZ)
    with its ``rho`` list, or a ``stress`` pulse with its ``amplitude``
    list; placement is set by the phase."""
    if v is None:
        return None
    key = "clock_advance"
    d = _mapping(ctx, v, key)
    _check_keys(ctx, d, ("pulse", "stress", "cycle", "phase", "rho", "amplitude", "events_after",
                         "threshold"), key, required=("phase",))
    if ("pulse" in d) == ("stress" in d):
        raise ctx.error(f"{key}.pulse" if "pulse" in d else f"{key}.stress",
                        "expected one mechanism: a vibration pulse (pulse:) or a stress pulse (stress:), "
                        + ("got both" if "pulse" in d else "got neither"))
    if "pulse" in d:
        if not law_spec(model).vibration:
            shaken = " and ".join(m for m in MODELS if law_spec(m).vibration)
            raise ctx.error(f"{key}.pulse", f"vibration acts through the {shaken} model only, not {model}; "
                            "shake it with a stress pulse (clock_advance.stress)")
        if "amplitude" in d:
            raise ctx.error(f"{key}.amplitude", "a vibration pulse's amplitudes are its rho: "
                            "give them as clock_advance.rho")
        pulse, amps, unit = _clock_vibration(ctx, d, key), _numbers(ctx, d, "rho", key, lo=0.0, lo_open=True), ""
    else:
        if "rho" in d:
            raise ctx.error(f"{key}.rho", "a stress pulse's amplitudes are in MPa: give them as "
                            "clock_advance.amplitude")
        pulse, amps, unit = _clock_stress(ctx, d, key, model), _numbers(ctx, d, "amplitude", key, unit="MPa"), "MPa"
    n_phase = len(d["phase"]) if isinstance(d["phase"], list) else 1
    if n_phase * len(amps or (1,)) > ctx.limits.clock_points:
        raise ctx.error(f"{key}.phase", ctx.limits.exceeded(
            "clock_points", "perturbed runs (phases x amplitudes)", n_phase * len(amps or (1,))))
    return ClockAdvance(
        pulse=pulse,
        phases=_numbers(ctx, d, "phase", key, lo=0.0, hi=1.0),
        cycle=_number(ctx, d, "cycle", key, lo=1, integer=True, default=3),
        amplitudes=amps,
        events_after=_number(ctx, d, "events_after", key, lo=1, integer=True, default=3),
        threshold=_threshold(ctx, d.get("threshold"), f"{key}.threshold", unit, n_phase))


def _clock_vibration(ctx: _Ctx, d: dict, key: str) -> Pulse:
    pd_ = _mapping(ctx, d["pulse"], f"{key}.pulse")
    kind = pd_.get("kind", "hann")
    if kind not in ("window", "hann", "tukey", "gaussian"):
        raise ctx.error(f"{key}.pulse.kind", f"expected one of window, hann, tukey, gaussian, got {_describe(kind)}")
    allowed = ("kind", "rho", "chi_tilde", "duration", "taper", "sigma")
    _check_keys(ctx, pd_, allowed, f"{key}.pulse")
    if kind != "gaussian" and pd_.get("duration") is None:
        raise ctx.error(f"{key}.pulse.duration", "required key is missing (the pulse length, s); "
                        "the start is set by the phase")
    rhos = _numbers(ctx, d, "rho", key, lo=0.0, lo_open=True)
    if pd_.get("rho") is None and rhos is None:
        raise ctx.error(f"{key}.pulse.rho", "required key is missing: the pulse's peak rho, "
                        "or a list of them as clock_advance.rho")
    placed = {"rho": rhos[0] if rhos else None, **{k: x for k, x in pd_.items() if x is not None}}
    placed.update({"kind": kind, "start_time": 0.0} if kind != "gaussian" else {"center_time": 0.0})
    pulse = _pulse(ctx, placed, f"{key}.pulse", kind)
    return dataclasses.replace(pulse, start_time=None, center_time=None)


def _clock_stress(ctx: _Ctx, d: dict, key: str, model: str):
    from .load_stress import stress_entry
    sd = _mapping(ctx, d["stress"], f"{key}.stress")
    kinds = ("step", "window", "hann", "tukey", "gaussian")
    if sd.get("kind") in ("waveform", "table"):
        raise ctx.error(f"{key}.stress.kind", f"expected one of {', '.join(kinds)} (a record or a table "
                        f"has its own times, not a phase), got {sd.get('kind')!r}")
    for k in ("start_time", "start_strain", "end_time", "end_strain", "center_time", "center_strain", "count", "period"):
        if k in sd:
            raise ctx.error(f"{key}.stress.{k}", "the start is set by the phase; give the pulse's shape only")
    if sd.get("kind") not in ("step", "gaussian") and sd.get("duration") is None and sd.get("kind") in kinds:
        raise ctx.error(f"{key}.stress.duration", "required key is missing (the pulse length, s); "
                        "the start is set by the phase")
    amps = _numbers(ctx, d, "amplitude", key, unit="MPa")
    if sd.get("amplitude") is None and amps is None:
        raise ctx.error(f"{key}.stress.amplitude", "required key is missing: the pulse's amplitude "
                        "(MPa), or a list of them as clock_advance.amplitude")
    placed = {"amplitude": amps[0] if amps else None, **{k: x for k, x in sd.items() if x is not None}}
    placed.update({"center_time": 0.0} if sd.get("kind") == "gaussian" else {"start_time": 0.0})
    pulse = stress_entry(ctx, placed, f"{key}.stress", model)
    return dataclasses.replace(pulse, start_time=None, center_time=None)


def _threshold(ctx: _Ctx, v: Any, key: str, unit: str, n_phase: int) -> ThresholdSearch | None:
    if v is None:
        return None
    d = _mapping(ctx, v, key)
    _check_keys(ctx, d, ("max", "rtol"), key, required=("max",))
    rtol = _number(ctx, d, "rtol", key, lo=1e-6, hi=0.5, default=1e-2)
    # each phase takes about log2(1/rtol) bisection runs
    trials = n_phase * math.ceil(math.log2(1.0 / rtol) + 1)
    if trials > ctx.limits.clock_points:
        raise ctx.error(f"{key}.rtol", ctx.limits.exceeded(
            "clock_points", "threshold-search runs (phases x log2(1/rtol))", trials))
    # the maximum in the mechanism's unit: rho (none) or MPa
    return ThresholdSearch(max=_number(ctx, d, "max", key, unit=unit, lo=0.0, lo_open=True, required=True),
                           rtol=rtol)


def _vibration(ctx: _Ctx, v: Any) -> tuple:
    if v is None:
        return ()
    out = []
    for i, item in enumerate(_list(ctx, v, "vibration", allow_empty=True)):
        key = f"vibration[{i}]"
        d = _mapping(ctx, item, key)
        kind = d.get("kind", "window")
        if kind not in PULSE_KINDS:
            near = difflib.get_close_matches(str(kind), PULSE_KINDS, n=1)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            raise ctx.error(f"{key}.kind", f"expected one of {', '.join(PULSE_KINDS)}, got {_describe(kind)}{hint}")
        _check_keys(ctx, d, ("kind", *PULSE_KEYS[kind]), key)
        pulse = _waveform(ctx, d, key) if kind == "waveform" else _pulse(ctx, d, key, kind)
        if kind == "waveform" or pulse.rho > 0:
            out.append(pulse)   # rho = 0 is no vibration (a sweep's zero point): no terms at all
    return tuple(out)


@_by_content
def _solver(ctx: _Ctx, v: Any) -> SolverOptions:
    d = _mapping(ctx, v if v is not None else {}, "solver")
    _check_keys(ctx, d, ("method", "rtol", "atol", "max_steps", "max_step", "first_step"), "solver")
    method = d.get("method", SolverOptions.method)
    if method not in METHODS:
        near = difflib.get_close_matches(str(method), METHODS, n=1)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        raise ctx.error("solver.method", f"expected one of {', '.join(METHODS)}, got {_describe(method)}{hint}")
    rtol = _number(ctx, d, "rtol", "solver", lo=1e-14, hi=0.1, default=1e-6)
    return SolverOptions(
        method=method,
        rtol=rtol,
        atol=_number(ctx, d, "atol", "solver", lo=0.0, lo_open=True, default=_default_atol(rtol)),
        max_steps=_number(ctx, d, "max_steps", "solver", lo=1, hi=MAX_INTEGER, integer=True,
                          default=2_000_000),
        max_step=_number(ctx, d, "max_step", "solver", unit="s", lo=0.0, lo_open=True),
        first_step=_number(ctx, d, "first_step", "solver", unit="s", lo=0.0, lo_open=True),
    )


@functools.lru_cache(maxsize=256)
def _default_atol(rtol: float) -> float:
    """1e-3 rtol rounded as if typed: 1e-3 * 1e-8 is 1.0000000000000001e-11,
    noise in a written spec (kept per rtol: the formatting costs a
    microsecond at every load)."""
    return float(f"{1e-3 * rtol:.15g}")


@_by_content
def _events(ctx: _Ctx, v: Any, model: str = DEFAULT_MODEL) -> EventOptions:
    if v is None:
        return EventOptions()
    d = _mapping(ctx, v, "events")
    _check_keys(ctx, d, ("on", "off", "min_duration"), "events")
    of = f"multiple of the {law_spec(model).rate_name}"
    on = _number(ctx, d, "on", "events", unit=of, lo=1.0, lo_open=True, default=10.0)
    off = _number(ctx, d, "off", "events", unit=of, lo=1.0, lo_open=True, default=2.0)
    if off >= on:
        raise ctx.error("events.off", f"expected a threshold below events.on ({on:g}), got {off:g}")
    return EventOptions(on, off, _number(ctx, d, "min_duration", "events", unit="s", lo=0.0, default=0.0))


REGIME_KEYS = ("cycles", "spread", "settle")


@_by_content
def _regime(ctx: _Ctx, v: Any, model: str, chunk_default: float) -> RegimeOptions:
    """``chunk_default``: the drive between regime checks (the law's
    :attr:`~triggering.model.base.SpecSchema.chunk_default`)."""
    spec = law_spec(model)
    d = _mapping(ctx, v if v is not None else {}, "regime")
    chunk = spec.chunk_key
    own = _section_keys(model, "regime")
    _foreign_key(ctx, d, "regime", model, own)
    _check_keys(ctx, d, own, "regime")
    return RegimeOptions(
        cycles=_number(ctx, d, "cycles", "regime", lo=2, integer=True, default=5),
        spread=_number(ctx, d, "spread", "regime", lo=0.0, lo_open=True, default=1e-2),
        settle=_number(ctx, d, "settle", "regime", lo=0.0, lo_open=True, default=1e-4),
        chunk=_number(ctx, d, chunk, "regime", unit=spec.drive_units[1], lo=0.0, lo_open=True,
                      default=chunk_default))


@_by_content
def _trajectory_every(ctx: _Ctx, v: Any) -> float | None:
    """``trajectory: {every: dt}``: the trajectory at t = 0, dt, 2 dt, ...
    (on the steps' continuous extension, or each a breakpoint the
    integrator steps to: per method, docs/choices.md), not at every step."""
    if v is None:
        return None
    d = _mapping(ctx, v, "trajectory")
    _check_keys(ctx, d, ("every",), "trajectory", required=("every",))
    return _number(ctx, d, "every", "trajectory", unit="s", lo=0.0, lo_open=True)


def _check_samples(ctx: _Ctx, exp: Experiment, t_end: float) -> None:
    """Trajectory samples (breakpoints, or rows of the kernel's trajectory
    under a method that samples its dense output) within ``limits.breakpoints``."""
    if exp.trajectory_every is not None and t_end / exp.trajectory_every > ctx.limits.breakpoints:
        raise ctx.error("trajectory.every", ctx.limits.exceeded(
            "breakpoints", f"trajectory samples over the run's {t_end:.6g} s",
            math.ceil(t_end / exp.trajectory_every)))


@_by_content
def _outputs(ctx: _Ctx, v: Any) -> tuple[str, ...]:
    if v is None:
        return DEFAULT_OUTPUTS
    items = [v] if isinstance(v, str) else v
    if not isinstance(items, list):
        raise ctx.error("outputs", f"expected a list drawn from {', '.join(OUTPUTS)}, got {_describe(v)}")
    for i, o in enumerate(items):
        if o not in OUTPUTS:
            near = difflib.get_close_matches(str(o), OUTPUTS, n=1)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            raise ctx.error(f"outputs[{i}]", f"expected one of {', '.join(OUTPUTS)}, got {_describe(o)}{hint}")
    return tuple(o for o in OUTPUTS if o in items)


def _name(ctx: _Ctx, d: dict) -> str:
    """The spec's ``name``: a label (it names the folder results/<name>), not a path."""
    name = d.get("name", "")
    if not isinstance(name, str):
        raise ctx.error("name", f"expected a string, got {_describe(name)}")
    why = name_problem(name) if name else None
    if why:
        raise ctx.error("name", f"expected a label for the run (it names the folder results/<name>): "
                        f"{why}, got {name!r}")
    return name


def from_dict(data: Any, source: str = "<dict>", lines: dict[str, int] | None = None,
              base: Path | None = None, limits: Limits | None = None) -> Experiment:
    ctx = _Ctx(source, lines or {}, base, limits)
    d = _mapping(ctx, data, "")
    if "population" in d:
        # a population of the spec's fault: the fault first, then the block against it
        block = d["population"]
        exp = from_dict({k: v for k, v in d.items() if k != "population"}, source, lines, base, limits)
        from ..population.spec import population_block
        return dataclasses.replace(exp, population=population_block(ctx, block, exp))
    model = d.get("model", DEFAULT_MODEL)
    if model == "seismicity-rate":            # no law to integrate: its own schema
        from ..seismicity.spec import seismicity_experiment
        return seismicity_experiment(ctx, d)
    if model not in MODELS:
        known = (*MODELS, "seismicity-rate")
        near = difflib.get_close_matches(str(model), known, n=1)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        raise ctx.error("model", f"expected one of {', '.join(known)}, got {_describe(model)}{hint}")
    spec = law_spec(model)
    _foreign_key(ctx, d, "", model, spec.top_keys)
    _check_keys(ctx, d, spec.top_keys, "", required=spec.required)
    name = _name(ctx, d)
    pressure = _number(ctx, d, "pressure", "", unit="MPa", lo=0.0, lo_open=True, required=True)
    loading = _loading(ctx, d.get("loading"), model)
    own = spec.read(ctx, d, pressure, loading)       # material, initial, spring, ...
    exp = Experiment(
        name=name, model=model, pressure=pressure, loading=loading, **own,
        vibration=_vibration(ctx, d.get("vibration")),
        stress=stress_list(ctx, d.get("stress"), model),
        solver=_solver(ctx, d.get("solver")), events=_events(ctx, d.get("events"), model),
        regime=_regime(ctx, d.get("regime"), model, spec.chunk_default(own["material"])),
        clock_advance=_clock_advance(ctx, d.get("clock_advance"), model),
        outputs=_outputs(ctx, d.get("outputs")), source=source,
        trajectory_every=_trajectory_every(ctx, d.get("trajectory")),
    )
    _check_placement(ctx, exp)
    return warn_implausible(exp, ctx.source)


def _train_total(ctx: _Ctx, exp: Experiment) -> None:
    """All trains together within ``limits.pulses`` (before any is laid out)."""
    total = 0
    entries = [(f"vibration[{i}]", v) for i, v in enumerate(exp.vibration)]
    entries += [(f"stress[{i}]", v) for i, v in enumerate(exp.stress)]
    for key, v in entries:
        if isinstance(v, (Pulse, StressPulse)):
            total += v.count
            if total > ctx.limits.pulses:
                raise ctx.error(f"{key}.count", ctx.limits.exceeded(
                    "pulses", "pulses in all trains of a run", total))


def _check_placement(ctx: _Ctx, exp: Experiment) -> None:
    """Loading that cannot be laid on the time axis, pulses and records that
    cannot be placed on it, and a forcing whose breakpoint table would
    exceed the caps: found here, with their key, rather than during a run
    (or as a run that never starts)."""
    sched = schedule_module()        # numba: imported on first use, then kept
    ScheduleError, pulse_times, record_rho = sched.ScheduleError, sched.pulse_times, sched.record_rho
    if exp.vibration or exp.stress:
        _train_total(ctx, exp)
    lim = ctx.limits
    try:
        tl = exp.timeline
        _check_samples(ctx, exp, tl.t_end)
        n_bp = len(tl.t)
        spans = []                           # (start, end) of every analytic pulse: they take table slots
        for i, v in enumerate(exp.vibration):
            key = f"vibration[{i}]"
            if isinstance(v, WaveformPulse):
                t, _ = record_rho(v, tl, key)
                if not len(t) or t[0] >= tl.t_end:
                    where = "start_strain" if v.start_strain is not None else "start_time"
                    raise ScheduleError(f"{key}.{where}", f"the record starts after the loading ends "
                                        f"(t = {tl.t_end:.9g} s, strain {tl.final_strain:.6g}): "
                                        "it would never shake the run")
                n_bp += int(((t > 0) & (t < tl.t_end)).sum())
                continue
            times = pulse_times(v, tl, key)
            if times[0][0] >= tl.t_end:
                where = "start_strain" if v.start_strain is not None else "start_time"
                where = where if v.kind != "gaussian" else ("center_strain" if v.center_strain is not None else "center_time")
                raise ScheduleError(f"{key}.{where}", f"the pulse starts after the loading "
                                    f"ends (t = {tl.t_end:.9g} s, strain {tl.final_strain:.6g})")
            n_bp += {"window": 2, "gaussian": 3}.get(v.kind, 4) * len(times)
            if v.kind != "window":
                spans += [(a, b, key) for a, b in times if a < tl.t_end]
        if exp.stress:
            n_bp += _check_stress(exp, tl, spans)
    except ScheduleError as exc:
        raise ctx.error(exc.key, str(exc)) from None
    if exp.stops_when_classified:            # the runner pauses at every chunk to classify
        n_chunks = tl.final_strain / exp.regime.chunk
        chunk = f"regime.{exp.schema.chunk_key}"
        if n_chunks > lim.breakpoints:
            raise ctx.error(chunk, lim.exceeded(
                "breakpoints", f"regime checks (the final drive / {chunk})", math.ceil(n_chunks)))
        n_bp += int(n_chunks)
    if n_bp > lim.breakpoints:
        raise ctx.error("vibration" if exp.vibration else "loading", lim.exceeded(
            "breakpoints", "breakpoints of the integrator (segment ends, pulse joints, record "
            "samples, regime checks)", n_bp))
    if exp.clock_advance is not None:
        _check_clock_normal(ctx, exp)
    overlap, key = _max_overlap(spans) if spans else (0, "")
    if overlap > lim.overlapping_pulses:
        raise ctx.error(key, lim.exceeded("overlapping_pulses", "hann, tukey or gaussian pulses at "
                                          "one moment", overlap))


def _check_stress(exp: Experiment, tl, spans: list) -> int:
    """Stress perturbations placed (errors by key): none may start after
    the loading ends, and the normal stress must stay > 0 (checked on the
    table itself).  Adds their analytic pulses to ``spans``; returns the
    breakpoints they add."""
    import numpy as np

    from .schedule import ScheduleError, build_schedule
    from .stress import place_stress
    placed = place_stress(exp.stress, tl, tl.t_end)
    for key, t0, t1, _ in placed.spans:
        if t0 >= tl.t_end:
            p = exp.stress[int(key[7:-1])]
            where = next((k for k in ("start_strain", "center_strain", "center_time") if getattr(p, k, None)
                          is not None), "start_time")
            raise ScheduleError(f"{key}.{where}", f"the perturbation starts after the loading ends "
                                f"(t = {tl.t_end:.9g} s): it would never act on the run")
    spans += [(a, b, "stress") for _, a, b, _, _, _, _ in placed.pulses if a < tl.t_end]
    if "normal" in placed.components:
        build_schedule(exp, timeline=tl)        # raises where sigma could reach 0
    return int(sum(np.size(c) for c in placed.cuts))


def _check_clock_normal(ctx: _Ctx, exp: Experiment) -> None:
    """A normal-stress clock-advance pulse (its amplitudes, and the
    threshold search's maximum in their direction) must leave the normal
    stress > 0 wherever it may start."""
    ca = exp.clock_advance
    if ca.mechanism != "normal stress":
        return
    lowest = min([exp.pressure] + [s.pressure for s in exp.loading if s.pressure is not None])
    sign = -1.0 if ca.pulse.amplitude < 0 else 1.0
    checks = [("clock_advance.amplitude" if ca.amplitudes else "clock_advance.stress.amplitude", a)
              for a in (ca.amplitudes or (ca.pulse.amplitude,))]
    if ca.threshold is not None:
        checks.append(("clock_advance.threshold.max", sign * ca.threshold.max))
    for key, amp in checks:
        if not lowest + amp > 0:
            raise ctx.error(key, f"expected a normal stress change that leaves it > 0 (the lowest "
                            f"normal stress of the loading is {lowest:g} MPa), got {amp:g} MPa")


def _max_overlap(spans) -> tuple[int, str]:
    """Most intervals open at one moment, and the key of the one that reached it."""
    events = sorted([(a, 1, k) for a, b, k in spans] + [(b, -1, k) for a, b, k in spans],
                    key=lambda e: (e[0], e[1]))            # an end before a start at the same time
    best, now, where = 0, 0, "vibration"
    for _, step, k in events:
        now += step
        if now > best:
            best, where = now, k
    return best, where
