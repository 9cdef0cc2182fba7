"""The ``fit:`` block of a single-fault spec, read and checked once.

::

    fit:
      data: {file: velstep.csv}          # columns time_s and mu, or name them:
      # data: {file: x.txt, time: "Time(s)", mu: Friction,
      #        load_point_displacement: "Displ(microns)",   # drives the model (no loading:)
      #        units: {load_point_displacement: um}, time_offset: first, drive_tolerance: 2 um}
      parameters:                        # spec keys, each with [low, high] bounds (any unit)
        material.a: [1e-4, 0.05]
        material.dc: [0.5 um, 500 um]
        spring.stiffness: [0.002 MPa/um, 20 MPa/um]
      detrend: linear                    # none | linear (in the drive, fitted with the rest)
      weights: [{start_time: 1200, end_time: 1400, weight: 4}]
      method: least-squares              # or mcmc
      starts: 1                          # least-squares starts: the spec's values, then random
      rtol: 1.0e-8                       # the forward model's tolerance
      mcmc: {walkers: 32, steps: 2000, burn: 500, seed: 1, noise: estimate, workers: 1, rtol: 1.0e-6}

Parameter keys are the spec's own dotted keys
(:mod:`triggering.experiment.overrides`), for any law: each bound is
written into the spec and read back by the law's loader, so its unit and
range are the loader's, and a key the law does not have is refused there.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..experiment.limits import Limits
from ..experiment.load import SpecError, _describe, from_dict, read_spec_file, read_yaml
from ..experiment.overrides import OverrideError, set_key
from ..experiment.spec import Experiment
from .record import Drive, Record, piecewise_drive

FIT_KEYS = ("data", "parameters", "detrend", "weights", "method", "starts", "seed", "rtol",
            "max_evaluations", "mcmc")
DATA_KEYS = ("file", "time", "mu", "load_point_displacement", "strain", "units", "time_offset",
             "drive_tolerance", "separator")
MCMC_KEYS = ("walkers", "steps", "burn", "thin", "seed", "noise", "workers", "interval", "rtol")
METHODS = ("least-squares", "mcmc")
DETRENDS = ("none", "linear")
SLOPE = "detrend.slope"          # the fitted trend of mu per unit drive (1/m; per strain for STZ)
# a parameter whose bounds span more than this factor (both > 0) is searched in log space
LOG_SPAN = 10.0


@dataclass(frozen=True)
class Parameter:
    """A fitted parameter: its spec key, bounds and starting value (the
    spec's), in canonical units (``unit``, as the loader takes plain
    numbers; '' dimensionless); searched in log space if ``log``."""
    key: str
    lo: float
    hi: float
    start: float
    unit: str
    log: bool

    def to_unit(self, x):
        """x in (lo, hi) onto [0, 1] (log or linear)."""
        if self.lo == -math.inf:
            return np.asarray(x, dtype=float)
        if self.log:
            return (np.log(x) - math.log(self.lo)) / (math.log(self.hi) - math.log(self.lo))
        return (np.asarray(x, dtype=float) - self.lo) / (self.hi - self.lo)

    def from_unit(self, u):
        if self.lo == -math.inf:
            return np.asarray(u, dtype=float)
        if self.log:
            return np.exp(math.log(self.lo) + np.asarray(u) * (math.log(self.hi) - math.log(self.lo)))
        return self.lo + np.asarray(u) * (self.hi - self.lo)

    def dx_du(self, x):
        """d x / d u at x (the Jacobian's chain rule)."""
        if self.lo == -math.inf:
            return np.ones_like(np.asarray(x, dtype=float))
        if self.log:
            return np.asarray(x) * (math.log(self.hi) - math.log(self.lo))
        return np.full_like(np.asarray(x, dtype=float), self.hi - self.lo)


@dataclass(frozen=True)
class Window:
    start_time: float
    end_time: float
    weight: float


@dataclass(frozen=True)
class McmcOptions:
    """emcee's ensemble sampler: ``walkers`` x ``steps``, the first
    ``burn`` dropped, every ``thin``-th kept; ``noise`` the data's standard
    deviation (a number, fixed) or ``estimate`` (a parameter, log-uniform
    prior); ``workers`` processes; ``interval`` the central credible
    interval reported (ci_low, ci_high); ``rtol`` the forward model's
    tolerance (looser than least squares': no finite differences are
    taken, and an error of 1e-7 in mu is far below any record's noise)."""
    walkers: int = 32
    steps: int = 2000
    burn: int = 500
    thin: int = 1
    seed: int = 1
    noise: float | str = "estimate"
    workers: int = 1
    interval: float = 0.95
    rtol: float = 1e-6


@dataclass(frozen=True, eq=False)
class FitSpec:
    """A checked fit: the experiment (its loading the record's drive where
    the record has one), the spec mapping it was read from (for the slow,
    always-correct way of setting a parameter), the record, the fitted
    parameters and the options."""
    name: str
    source: str
    experiment: Experiment
    spec: dict
    base: Path | None
    record: Record
    drive: Drive | None
    parameters: tuple[Parameter, ...]
    detrend: str = "linear"
    windows: tuple[Window, ...] = ()
    method: str = "least-squares"
    starts: int = 1
    seed: int = 0
    rtol: float = 1e-8
    max_evaluations: int | None = None
    mcmc: McmcOptions = McmcOptions()

    @property
    def keys(self) -> tuple[str, ...]:
        """The fitted keys, the trend's slope last."""
        return tuple(p.key for p in self.parameters)

    def weights(self) -> np.ndarray:
        w = np.ones(self.record.n)
        for win in self.windows:
            w[(self.record.t >= win.start_time) & (self.record.t <= win.end_time)] = win.weight
        return w


class _Errors:
    def __init__(self, source: str, lines: dict):
        self.source, self.lines = source, lines

    def __call__(self, key: str, message: str) -> SpecError:
        line, parent = self.lines.get(key), key
        while line is None and parent:
            parent = parent.rpartition(".")[0] if "." in parent else ""
            line = self.lines.get(parent)
        return SpecError(self.source, key, message, line)


def load_fit(path: str | Path, limits: Limits | None = None, overrides: dict | None = None) -> FitSpec:
    """The fit of a spec file with a ``fit:`` block; ``overrides``: dotted
    keys of the spec set first (e.g. ``{"material.state_law": "slip"}``, or
    ``{"fit.method": "mcmc"}``), as a sweep sets them."""
    path = Path(path)
    data, lines = read_yaml(read_spec_file(path, limits=limits), str(path), limits)
    return fit_from_dict(data, str(path), lines, path.resolve().parent, path.stem, limits,
                         overrides=overrides)


def fit_from_dict(data: Any, source: str = "<dict>", lines: dict | None = None,
                  base: Path | None = None, default_name: str = "fit",
                  limits: Limits | None = None, block: dict | None = None,
                  overrides: dict | None = None) -> FitSpec:
    """The fit of a spec mapping with a ``fit:`` block (or ``block`` given
    beside a spec without one), ``overrides`` (dotted keys) set first."""
    lines = lines or {}
    err = _Errors(source, lines)
    if not isinstance(data, dict):
        raise err("", "expected a mapping: a single-fault spec with a fit: block")
    if overrides:
        data = copy.deepcopy(data)
        if block is not None:
            data["fit"] = copy.deepcopy(block)
            block = None
        for k, v in overrides.items():
            try:
                set_key(data, str(k), v)
            except OverrideError as exc:
                raise err(str(k), f"no such key in the spec: {exc}") from None
    spec = {k: v for k, v in data.items() if k != "fit"}
    if block is None:
        if "fit" not in data:
            raise err("fit", "required key is missing: what to fit, e.g. fit: {data: {file: step.csv}, "
                      "parameters: {material.a: [1e-4, 0.05]}}")
        block = data["fit"]
    for population in ("sweep", "ensemble"):
        if population in spec:
            raise err("fit", f"a fit is of one fault, and this spec has a {population}: block (a "
                      f"population of runs); fit a single-fault spec without {population}:")
    if not isinstance(block, dict):
        raise err("fit", f"expected a mapping (data, parameters, ...), got {_describe(block)}")
    _keys(err, block, FIT_KEYS, "fit", required=("data", "parameters"))
    model = spec.get("model", "stz")
    record = _record(err, block["data"], base, model)
    drive = None
    if record.drive is not None:
        if "loading" in spec:
            raise err("fit.data", "the record's drive column replays the test, and the spec has a "
                      "loading: as well; give one of them")
        tol = block["data"].get("drive_tolerance")
        tol = None if tol is None else _quantity(err, tol, "fit.data.drive_tolerance",
                                                 _drive_unit(model), positive=True)
        drive = piecewise_drive(record.t, record.drive, tol)
        spec = dict(spec, loading=_segments(drive, model))
    elif "loading" not in spec:
        raise err("loading", "required key is missing: the test's loading, or a drive column in "
                  f"fit.data ({_drive_key(model)}) to replay it")
    exp = from_dict(spec, source, lines, base, limits)
    if not (isinstance(spec.get("solver"), dict) and "method" in spec["solver"]):
        # the forward model reads mu between steps by cubic Hermite interpolation:
        # Rodas4's steps at the fit's rtol keep it within 1e-7, DOP853's (auto's)
        # order-8 steps are too long for it (docs/choices.md, fitting)
        exp = exp.with_solver(method="rodas")
    name = exp.name or default_name
    exp = _fit_experiment(exp, name)
    _check_span(err, exp, record)
    params = _parameters(err, block["parameters"], spec, exp, source, base, limits)
    detrend = block.get("detrend", "linear")
    if detrend not in DETRENDS:
        raise err("fit.detrend", f"expected one of {', '.join(DETRENDS)}, got {_describe(detrend)}")
    if detrend == "linear":
        unit = f"1/{_drive_unit(model)}" if _drive_unit(model) else ""     # per m, or per unit strain
        params = params + (Parameter(SLOPE, -math.inf, math.inf, 0.0, unit, False),)
    n_min = max(10, 3 * len(params))
    if record.n < n_min:
        raise err("fit.data.file", f"expected at least {n_min} rows (3 per fitted parameter, 10 at "
                  f"least), got {record.n}")
    method = block.get("method", "least-squares")
    if method not in METHODS:
        raise err("fit.method", f"expected one of {', '.join(METHODS)}, got {_describe(method)}")
    return FitSpec(
        name=name, source=source, experiment=exp, spec=spec, base=base, record=record, drive=drive,
        parameters=params, detrend=detrend, windows=_windows(err, block.get("weights"), record),
        method=method, starts=_integer(err, block, "starts", "fit", 1, lo=1, hi=1000),
        seed=_integer(err, block, "seed", "fit", 0, lo=0, hi=2 ** 32 - 1),
        rtol=_positive(err, block, "rtol", "fit", 1e-8, hi=1e-3),
        max_evaluations=_integer(err, block, "max_evaluations", "fit", None, lo=1, hi=10 ** 7),
        mcmc=_mcmc(err, block.get("mcmc"), len(params)))


def _fit_experiment(exp: Experiment, name: str) -> Experiment:
    """The experiment as each forward run runs it: the trajectory at every
    step (interpolated at the data times), no sampled trajectory."""
    import dataclasses
    return dataclasses.replace(exp, name=name, outputs=("trajectory",), trajectory_every=None,
                               clock_advance=None)


def _keys(err, d: dict, allowed, where: str, required=()) -> None:
    import difflib
    for k in d:
        if k not in allowed:
            near = difflib.get_close_matches(str(k), list(allowed), n=1)
            hint = f"; did you mean {near[0]!r}?" if near else f"; valid keys: {', '.join(allowed)}"
            raise err(f"{where}.{k}", f"unknown key {k!r}{hint}")
    for k in required:
        if k not in d:
            raise err(f"{where}.{k}", "required key is missing")


def _drive_key(model: str) -> str:
    return "strain" if model == "stz" else "load_point_displacement"


def _drive_unit(model: str) -> str:
    return "" if model == "stz" else "m"


def _quantity(err, v, key: str, unit: str, positive: bool = False) -> float:
    from .. experiment.units import to_canonical
    if isinstance(v, str):
        try:
            v = to_canonical(v, unit)
        except ValueError as exc:
            raise err(key, f"expected a number{' in ' + unit if unit else ''} or a quantity with "
                      f"units, got {exc}") from None
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or (positive and v <= 0):
        raise err(key, f"expected a {'positive ' if positive else ''}number{' (' + unit + ')' if unit else ''}, "
                  f"got {_describe(v)}")
    return float(v)


def _integer(err, d: dict, k: str, where: str, default, lo: int, hi: int):
    v = d.get(k)
    if v is None:
        return default
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise err(f"{where}.{k}", f"expected an integer from {lo} to {hi}, got {_describe(v)}")
    return v


def _positive(err, d: dict, k: str, where: str, default: float, hi: float) -> float:
    v = d.get(k)
    if v is None:
        return default
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 < v <= hi:
        raise err(f"{where}.{k}", f"expected a number > 0 and <= {hi:g}, got {_describe(v)}")
    return float(v)


# --- the record -----------------------------------------------------------

def _record(err, d: Any, base: Path | None, model: str) -> Record:
    import pandas as pd
    if isinstance(d, str):
        d = {"file": d}
    if not isinstance(d, dict):
        raise err("fit.data", f"expected a mapping such as {{file: step.csv}}, got {_describe(d)}")
    _keys(err, d, DATA_KEYS, "fit.data", required=("file",))
    own = _drive_key(model)
    other = "strain" if own != "strain" else "load_point_displacement"
    if other in d:
        raise err(f"fit.data.{other}", f"the drive of the {model} model is its {own}, not {other}")
    f = d["file"]
    if not isinstance(f, str):
        raise err("fit.data.file", f"expected a file path, got {_describe(f)}")
    path = Path(f).expanduser()
    path = path if path.is_absolute() else (base or Path.cwd()) / path
    if not path.is_file():
        raise err("fit.data.file", f"no such file: {f} (looked for {path})")
    sep = d.get("separator")
    if sep is not None and not isinstance(sep, str):
        raise err("fit.data.separator", f"expected a string such as ',' or '\\t', got {_describe(sep)}")
    try:
        table = pd.read_csv(path, sep=sep if sep is not None else _separator(path))
    except Exception as exc:         # pandas' parser errors have no common base
        raise err("fit.data.file", f"cannot read {path.name} as a table: {' '.join(str(exc).split())}") from None
    names = {"time": d.get("time", "time_s"), "mu": d.get("mu", "mu")}
    if d.get(own) is not None:
        names[own] = d[own]
    units = d.get("units") or {}
    if not isinstance(units, dict):
        raise err("fit.data.units", f"expected a mapping of column to unit, got {_describe(units)}")
    columns = {}
    for role, col in names.items():
        if col not in table.columns:
            raise err(f"fit.data.{role}" if role in d else "fit.data.file",
                      f"{path.name} has no column {col!r} (its columns: {', '.join(map(str, table.columns))})")
        values = pd.to_numeric(table[col], errors="coerce").to_numpy(dtype=float)
        bad = np.flatnonzero(~np.isfinite(values))
        if len(bad):
            raise err("fit.data.file", f"{path.name}: column {col!r} row {bad[0] + 1} is not a finite "
                      f"number ({_describe(table[col].iloc[bad[0]])})")
        columns[role] = values
    for role in units:
        if role not in names:
            raise err(f"fit.data.units.{role}", f"expected units of the columns {', '.join(names)}")
    canonical = {"time": "s", "mu": "", own: _drive_unit(model)}
    for role, u in units.items():
        scale = _quantity(err, f"1 {u}" if isinstance(u, str) else u, f"fit.data.units.{role}",
                          canonical[role], positive=True)
        columns[role] = columns[role] * scale
    t = columns["time"]
    steps = np.diff(t)
    if len(steps) and not np.all(steps > 0):
        i = int(np.flatnonzero(steps <= 0)[0])
        raise err("fit.data.time", f"{path.name}: time must increase from row to row, and row {i + 2} "
                  f"({t[i + 1]:g} s) is not after row {i + 1} ({t[i]:g} s)")
    off = d.get("time_offset", "first")
    offset = float(t[0]) if off == "first" else _quantity(err, off, "fit.data.time_offset", "s")
    return Record(file=str(path), t=t - offset, mu=columns["mu"], drive=columns.get(own),
                  time_offset=offset, columns={k: str(v) for k, v in names.items()})


def _separator(path: Path) -> str:
    """The column separator of a text table, from its header line: a tab,
    a comma, a semicolon, or else runs of blanks."""
    with open(path, encoding="utf-8", errors="replace") as f:
        head = f.readline()
    for sep in ("\t", ",", ";"):
        if sep in head:
            return sep
    return r"\s+"


def _segments(drive: Drive, model: str) -> list[dict]:
    """The record's drive as the spec's loading segments."""
    from ..laws import spec
    rate = spec(model).loading_keys[0]
    return [{rate: float(v), "until_time": float(t)} for v, t in zip(drive.rates, drive.knots[1:])]


def _check_span(err, exp: Experiment, record: Record) -> None:
    from ..experiment.schedule import build_timeline
    t_end = build_timeline(exp).t_end
    if record.t[0] < 0 or record.t[-1] > t_end * (1 + 1e-12):
        raise err("fit.data.time_offset", f"the record runs from {record.t[0]:g} to {record.t[-1]:g} s "
                  f"(its time minus the offset {record.time_offset:g} s), beyond the loading "
                  f"(0 to {t_end:g} s)")


def _windows(err, v: Any, record: Record) -> tuple[Window, ...]:
    if v is None:
        return ()
    items = [v] if isinstance(v, dict) else v
    if not isinstance(items, list):
        raise err("fit.weights", f"expected a list of windows {{start_time, end_time, weight}}, got {_describe(v)}")
    out = []
    for i, w in enumerate(items):
        key = f"fit.weights[{i}]"
        if not isinstance(w, dict):
            raise err(key, f"expected a mapping {{start_time, end_time, weight}}, got {_describe(w)}")
        _keys(err, w, ("start_time", "end_time", "weight"), key, required=("weight",))
        # an open end: the record's end (a bound beyond any record, finite for the checks)
        a = _quantity(err, w["start_time"], f"{key}.start_time", "s") if w.get("start_time") is not None else -1e300
        b = _quantity(err, w["end_time"], f"{key}.end_time", "s") if w.get("end_time") is not None else 1e300
        if b <= a:
            raise err(f"{key}.end_time", f"expected a time after start_time ({a:g} s), got {b:g}")
        wt = w["weight"]
        if isinstance(wt, bool) or not isinstance(wt, (int, float)) or not (wt >= 0 and math.isfinite(wt)):
            raise err(f"{key}.weight", f"expected a number >= 0, got {_describe(wt)}")
        out.append(Window(a, b, float(wt)))
    return tuple(out)


def _mcmc(err, v: Any, n_params: int) -> McmcOptions:
    if v is None:
        return McmcOptions(walkers=max(32, 2 * (n_params + 1) + 2))
    if not isinstance(v, dict):
        raise err("fit.mcmc", f"expected a mapping (walkers, steps, burn, seed, noise), got {_describe(v)}")
    _keys(err, v, MCMC_KEYS, "fit.mcmc")
    ndim = n_params + (1 if v.get("noise", "estimate") == "estimate" else 0)
    walkers = _integer(err, v, "walkers", "fit.mcmc", max(32, 2 * ndim + 2), lo=2 * ndim + 2, hi=100_000)
    steps = _integer(err, v, "steps", "fit.mcmc", 2000, lo=1, hi=10 ** 8)
    burn = _integer(err, v, "burn", "fit.mcmc", min(500, steps // 4), lo=0, hi=10 ** 8)
    if burn >= steps:
        raise err("fit.mcmc.burn", f"expected fewer burn-in steps than steps ({steps}), got {burn}")
    noise = v.get("noise", "estimate")
    if noise != "estimate":
        if isinstance(noise, bool) or not isinstance(noise, (int, float)) or not (noise > 0 and math.isfinite(noise)):
            raise err("fit.mcmc.noise", f"expected estimate or the data's standard deviation (a number "
                      f"> 0, in mu), got {_describe(noise)}")
        noise = float(noise)
    interval = v.get("interval", 0.95)
    if isinstance(interval, bool) or not isinstance(interval, (int, float)) or not 0 < interval < 1:
        raise err("fit.mcmc.interval", f"expected a fraction between 0 and 1, got {_describe(interval)}")
    return McmcOptions(walkers=walkers, steps=steps, burn=burn,
                       thin=_integer(err, v, "thin", "fit.mcmc", 1, lo=1, hi=10 ** 6),
                       seed=_integer(err, v, "seed", "fit.mcmc", 1, lo=0, hi=2 ** 32 - 1),
                       noise=noise, workers=_integer(err, v, "workers", "fit.mcmc", 1, lo=1, hi=256),
                       interval=float(interval), rtol=_positive(err, v, "rtol", "fit.mcmc", 1e-6, hi=1e-3))


# --- parameters -------------------------------------------------------------

def typed_get(exp: Experiment, key: str) -> float:
    """The value at the spec key ``key`` in the typed experiment (the
    loader's field names are the spec's, loading segments apart)."""
    node: Any = exp
    for part in _typed_path(exp, key):
        node = node[part] if isinstance(part, int) else getattr(node, part)
    if isinstance(node, bool) or not isinstance(node, (int, float)):
        raise AttributeError(key)
    return float(node)


def typed_set(exp: Experiment, key: str, value: float) -> Experiment:
    """A copy of ``exp`` with the value at ``key`` replaced (dataclasses.replace
    down the path; no validation: the fast way of :mod:`.forward`)."""
    import dataclasses
    path = _typed_path(exp, key)

    def put(node, parts):
        head = parts[0]
        if len(parts) == 1:
            new = value
        else:
            new = put(node[head] if isinstance(head, int) else getattr(node, head), parts[1:])
        if isinstance(head, int):
            items = list(node)
            items[head] = new
            return tuple(items)
        return dataclasses.replace(node, **{head: new})
    return put(exp, path)


def _typed_path(exp: Experiment, key: str) -> list:
    parts: list = key.split(".")
    out: list = []
    rate, rate_end, until = exp.loading_keys
    names = {rate: "rate", rate_end: "rate_end", until: "until_drive"}
    for i, p in enumerate(parts):
        if p.isdigit():
            out.append(int(p))
        elif i > 0 and parts[0] == "loading":
            out.append(names.get(p, p))
        else:
            out.append(p)
    return out


def _unit_of(spec: dict, key: str, source, base, limits) -> str:
    """The canonical unit the loader takes a plain number at ``key`` in:
    the one of :data:`~triggering.experiment.load.CANONICAL_UNITS` it
    accepts "1 <unit>" for as 1 (a probe: the law's loader knows)."""
    from ..experiment.load import CANONICAL_UNITS
    for unit in ("", *CANONICAL_UNITS):
        d = copy.deepcopy(spec)
        try:
            set_key(d, key, f"1 {unit}".strip() if unit else "1")
            exp = from_dict(d, source, {}, base, limits)
            if math.isclose(typed_get(exp, key), 1.0, rel_tol=1e-12):
                return unit
        except (SpecError, OverrideError, AttributeError, ValueError, TypeError, IndexError, KeyError):
            continue
    return ""


def _parameters(err, v: Any, spec: dict, exp: Experiment, source, base, limits) -> tuple[Parameter, ...]:
    if not isinstance(v, dict) or not v:
        raise err("fit.parameters", f"expected a mapping of spec keys to [low, high] bounds, such as "
                  f"{{material.a: [1e-4, 0.05]}}, got {_describe(v)}")
    out = []
    for key, bounds in v.items():
        where = f"fit.parameters.{key}"
        key = str(key)
        if key == SLOPE:
            raise err(where, "the trend's slope is fitted by detrend: linear, not listed here")
        if not isinstance(bounds, list) or len(bounds) != 2:
            raise err(where, f"expected [low, high] bounds (numbers in the key's unit, or quantities "
                      f"with units), got {_describe(bounds)}")
        try:
            start = typed_get(exp, key)
        except (AttributeError, IndexError, TypeError, ValueError):
            start = None
        values = []
        for j, b in enumerate(bounds):
            d = copy.deepcopy(spec)
            try:
                set_key(d, key, b)
            except OverrideError as exc:
                raise err(where, f"not a key of this spec: {exc}") from None
            try:
                probe = from_dict(d, source, {}, base, limits)
            except SpecError as exc:
                what = "low" if j == 0 else "high"
                if exc.key == _bracket(key) or exc.key.startswith(_bracket(key)):
                    raise err(where, f"{what} bound {_describe(b)}: {exc.detail}") from None
                raise err(where, f"{what} bound {_describe(b)}: {exc.key}: {exc.detail}") from None
            try:
                values.append(typed_get(probe, key))
            except (AttributeError, IndexError, TypeError, ValueError):
                raise err(where, f"not a number of the {exp.model} model's spec (a parameter must be a "
                          "number such as material.a or spring.stiffness)") from None
        lo, hi = values
        if not lo < hi:
            raise err(where, f"expected bounds [low, high] with low < high, got {bounds[0]!r} "
                      f"({lo:g}) and {bounds[1]!r} ({hi:g}) in canonical units")
        if start is None:
            raise err(where, "the spec gives no value here to start from: set it in the spec")
        if not lo <= start <= hi:
            raise err(where, f"the spec's value {start:g} (the starting point) is outside the bounds "
                      f"[{lo:g}, {hi:g}]")
        out.append(Parameter(key, lo, hi, start, _unit_of(spec, key, source, base, limits),
                             lo > 0 and hi / lo > LOG_SPAN))
    return tuple(out)


def _bracket(dotted: str) -> str:
    import re
    return re.sub(r"\.(\d+)(?=\.|$)", r"[\1]", dotted)

