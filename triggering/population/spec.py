"""The ``population:`` block of a spec, read and checked once, at load::

    population:
      size: 10000
      seed: 1
      initial: {kind: dieterich, time_to_failure: {uniform: [0, 2e6 s]}, spacing: regular, omega: 1000}
      #   or {table: sliders.csv}  (velocity_m_s, theta_s; a parameter column overrides it per fault)
      #   or {kind: cycle-phase, phase: {uniform: [0, 1]}, spacing: regular, tolerance: 1e-4}
      vary: {material.a: {normal: [0.01, 0.001]}, material.dc: {lognormal: [10 um, 0.5]}}
      events_per_slider: 1       # stop a fault after its first N events
      patch_radius: {pareto: [100 m, 2]}   # or "100 m": each event's moment and Mw

Every fault shares the spec's loading, stress history and event thresholds.
:func:`population_dict` writes the block back (``spec.yaml``, ``validate``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

POP_KEYS = ("size", "seed", "initial", "vary", "events_per_slider", "rate", "patch_radius")
DISTRIBUTIONS = ("normal", "lognormal", "uniform", "pareto")
# the parameters a rate-and-state fault may vary: the spec's key -> (section, field)
RS_VARY = ("material.a", "material.b", "material.dc", "material.v0", "material.mu0",
           "spring.stiffness", "spring.radiation_damping")


@dataclass(frozen=True)
class Distribution:
    kind: str                  # one of DISTRIBUTIONS
    params: tuple[float, float]  # normal: mean, sd; lognormal: median, sigma of ln; uniform: lo, hi;
    #                              pareto: x_min, alpha (P(X > x) = (x / x_min)^-alpha)

    def draw(self, rng, size: int, regular: bool = False):
        import numpy as np
        p, q = self.params
        if self.kind == "uniform":
            if regular:        # t_i = lo + (i + 1/2)(hi - lo)/N
                return p + (np.arange(size) + 0.5) * (q - p) / size
            return rng.uniform(p, q, size)
        if self.kind == "normal":
            return rng.normal(p, q, size)
        if self.kind == "pareto":       # numpy's pareto is Lomax's: shifted by one
            return p * (1.0 + rng.pareto(q, size))
        return p * np.exp(rng.normal(0.0, q, size))

    def as_dict(self) -> dict:
        """The spec's mapping (canonical units, read back equal)."""
        return {self.kind: [float(x) for x in self.params]}


@dataclass(frozen=True)
class DieterichInitial:
    """Faults in the nucleation regime with times to instability drawn from
    ``time_to_failure`` (Dieterich 1992)."""
    time_to_failure: Distribution
    spacing: str = "regular"
    omega: float = 1000.0


@dataclass(frozen=True)
class CycleInitial:
    """Faults at phases drawn from ``phase`` (in [0, 1)) of the law's own
    limit cycle under the first loading segment (any law;
    :mod:`.cycle`): found at load, once the baseline's last periods agree
    to ``tolerance`` relative."""
    phase: Distribution
    spacing: str = "regular"
    tolerance: float = 1e-4
    cycle: Any = field(default=None, compare=False)      # the .cycle.LimitCycle found at load


@dataclass(frozen=True, eq=False)
class TableInitial:
    file: str                  # resolved: the written spec reads it from any folder
    columns: dict              # column name -> numpy array (one row per fault)

    def __eq__(self, other):
        import numpy as np
        return (isinstance(other, TableInitial) and self.file == other.file
                and self.columns.keys() == other.columns.keys()
                and all(np.array_equal(v, other.columns[c]) for c, v in self.columns.items()))


@dataclass(frozen=True)
class RateBins:
    bins: int = 50
    log: bool = False


@dataclass(frozen=True)
class Population:
    size: int
    seed: int
    initial: DieterichInitial | CycleInitial | TableInitial
    vary: tuple[tuple[str, Distribution], ...] = ()
    events_per_slider: int = 1
    rate: RateBins = RateBins()
    # a fault's circular patch (m), for each event's moment: a value or a distribution
    patch_radius: float | Distribution | None = None


def _distribution(ctx, v: Any, key: str, unit: str = "") -> Distribution:
    from ..experiment.load import _describe, _mapping
    from ..experiment.units import to_canonical
    d = _mapping(ctx, v, key)
    if len(d) != 1 or next(iter(d)) not in DISTRIBUTIONS:
        raise ctx.error(key, f"expected one of {{normal: [mean, sd]}}, {{lognormal: [median, sigma]}}, "
                        f"{{uniform: [low, high]}}, got {_describe(v)}")
    kind, p = next(iter(d.items()))
    if not (isinstance(p, list) and len(p) == 2):
        raise ctx.error(f"{key}.{kind}", f"expected two values [..., ...], got {_describe(p)}")
    vals = []
    for i, x in enumerate(p):
        try:
            vals.append(float(x) if isinstance(x, (int, float)) and not isinstance(x, bool)
                        else to_canonical(str(x), unit))
        except Exception as exc:     # a unit error: one line with the key
            raise ctx.error(f"{key}.{kind}", f"expected a number{' in ' + unit if unit else ''}, "
                            f"got {_describe(x)} ({exc})") from None
    a, b = vals
    if not all(math.isfinite(x) for x in vals):
        raise ctx.error(f"{key}.{kind}", f"expected finite values, got {p}")
    if kind == "uniform" and not b > a:
        raise ctx.error(f"{key}.{kind}", f"expected low < high, got [{a:g}, {b:g}]")
    if kind in ("normal", "lognormal") and not b >= 0:
        raise ctx.error(f"{key}.{kind}", f"expected a spread >= 0, got {b:g}")
    if kind == "lognormal" and not a > 0:
        raise ctx.error(f"{key}.{kind}", f"expected a median > 0, got {a:g}")
    if kind == "pareto" and not (a > 0 and b > 0):
        raise ctx.error(f"{key}.{kind}", f"expected [x_min > 0, alpha > 0], got [{a:g}, {b:g}]")
    return Distribution(kind, (a, b))


def _table(ctx, d: dict, exp) -> TableInitial:
    import numpy as np
    import pandas as pd
    from ..experiment.load import _check_keys
    _check_keys(ctx, d, ("table",), "population.initial")
    f = d["table"]
    if not isinstance(f, str):
        raise ctx.error("population.initial.table", f"expected a CSV file name, got {f!r}")
    path = Path(f) if Path(f).is_absolute() else ctx.base / f
    try:
        df = pd.read_csv(path)
    except (OSError, ValueError) as exc:
        raise ctx.error("population.initial.table", f"cannot read {path}: {exc}".splitlines()[0]) from None
    path = path.resolve()
    model = exp.model
    # a law's first two states are its dynamical ones (STZ: mu, chi; CNS: mu, phi); the
    # others (plastic strain, slip, load point) are accumulators that start at 0
    need = ("velocity_m_s", "theta_s") if model == "rate-and-state" else tuple(exp.law.state_names[:2])
    missing = [c for c in need if c not in df.columns]
    if missing:
        raise ctx.error("population.initial.table", f"{path.name} lacks the column(s) "
                        f"{', '.join(missing)} (a {model} fault needs {', '.join(need)}; has "
                        f"{', '.join(map(str, df.columns))})")
    allowed = set(need) | ({k.replace('.', '_') for k in RS_VARY} if model == "rate-and-state" else set())
    extra = [c for c in df.columns if c not in allowed]
    if extra:
        raise ctx.error("population.initial.table", f"{path.name}: unknown column(s) {', '.join(extra)} "
                        f"(expected {', '.join(sorted(allowed))})")
    cols = {c: df[c].to_numpy(dtype=float) for c in df.columns}
    for c, v in cols.items():
        if not (np.isfinite(v).all() and (v > 0).all() if c in ("velocity_m_s", "theta_s")
                else np.isfinite(v).all()):
            raise ctx.error("population.initial.table", f"{path.name}: column {c} must be finite"
                            f"{' and > 0' if c in ('velocity_m_s', 'theta_s') else ''}")
    return TableInitial(str(path), cols)


def population_block(ctx, v: Any, exp) -> Population:
    """The :class:`Population` of a spec's ``population`` mapping ``v``,
    checked against the experiment ``exp`` it runs (its law's parameters)."""
    from ..experiment.load import _check_keys, _describe, _mapping, _number
    d = _mapping(ctx, v, "population")
    _check_keys(ctx, d, POP_KEYS, "population", required=("size", "initial"))
    size = _number(ctx, d, "size", "population", lo=1.0, required=True)
    if not float(size).is_integer():
        raise ctx.error("population.size", f"expected a whole number of faults, got {size:g}")
    cap = ctx.limits.population
    if size > cap:
        raise ctx.error("population.size", f"expected at most {cap:,} faults, got {int(size):,} (the cap "
                        "limits.population; raise it with --limit population=N on the command line, "
                        "or limits=Limits(population=N) from Python)")
    seed = d.get("seed", 0)
    if not (isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0):
        raise ctx.error("population.seed", f"expected a whole number >= 0, got {_describe(seed)}")
    n_stop = d.get("events_per_slider")
    if n_stop is None:
        raise ctx.error("population.events_per_slider", "required key is missing: a population needs a "
                        "stop rule (stop each fault after its first N events), or its faults would run "
                        "to the end of the loading, cycle after cycle")
    if not (isinstance(n_stop, int) and not isinstance(n_stop, bool) and n_stop >= 1):
        raise ctx.error("population.events_per_slider", f"expected a whole number >= 1, got "
                        f"{_describe(n_stop)}")
    ini = _mapping(ctx, d["initial"], "population.initial")
    if "table" in ini:
        initial = _table(ctx, ini, exp)
        if len(next(iter(initial.columns.values()))) != int(size):
            raise ctx.error("population.initial.table", f"{Path(initial.file).name} has "
                            f"{len(next(iter(initial.columns.values())))} rows, population.size is "
                            f"{int(size)}")
    elif ini.get("kind") == "cycle-phase":
        initial = _cycle_initial(ctx, ini, exp, d.get("vary"))
    else:
        kind = ini.get("kind")
        if kind != "dieterich":
            raise ctx.error("population.initial.kind", f"expected dieterich or cycle-phase (or initial: "
                            f"{{table: file.csv}}), got {_describe(kind)}")
        if exp.model != "rate-and-state":
            raise ctx.error("population.initial.kind", f"kind dieterich sets rate-and-state faults "
                            f"(a, b, Dc, K); the {exp.model} law has no such parameters")
        _check_keys(ctx, ini, ("kind", "time_to_failure", "spacing", "omega"), "population.initial",
                    required=("time_to_failure",))
        ttf = _distribution(ctx, ini["time_to_failure"], "population.initial.time_to_failure", "s")
        if ttf.kind != "uniform" or ttf.params[0] < 0:
            raise ctx.error("population.initial.time_to_failure", "expected {uniform: [t_min, t_max]} "
                            "with t_min >= 0 s")
        spacing = _spacing(ctx, ini)
        omega = _number(ctx, ini, "omega", "population.initial", lo=1.0, lo_open=True, default=1000.0)
        initial = DieterichInitial(ttf, spacing, omega)
        _check_nucleation(ctx, exp)
    vary = []
    for k, spec in (_mapping(ctx, d.get("vary") or {}, "population.vary")).items():
        vary.append((k, _distribution(ctx, spec, f"population.vary.{k}", vary_unit(ctx, exp, k))))
    for k, dist in vary:
        _check_one_pressure(ctx, exp, k, dist)
    r = _mapping(ctx, d.get("rate") or {}, "population.rate")
    _check_keys(ctx, r, ("bins", "log"), "population.rate")
    bins = r.get("bins", 50)
    if not (isinstance(bins, int) and not isinstance(bins, bool) and bins >= 1):
        raise ctx.error("population.rate.bins", f"expected a whole number >= 1, got {_describe(bins)}")
    if not isinstance(r.get("log", False), bool):
        raise ctx.error("population.rate.log", f"expected true or false, got {_describe(r['log'])}")
    return Population(int(size), seed, initial, tuple(vary), n_stop, RateBins(bins, r.get("log", False)),
                      _patch_radius(ctx, d.get("patch_radius")))


def _patch_radius(ctx, v: Any) -> float | Distribution | None:
    """``patch_radius``: a length ("100 m", a number in m) or a
    distribution of lengths, every value > 0."""
    from ..experiment.load import _number
    if v is None:
        return None
    if isinstance(v, dict):
        dist = _distribution(ctx, v, "population.patch_radius", "m")
        if dist.kind in ("normal", "uniform"):
            raise ctx.error("population.patch_radius", f"expected a distribution of positive radii "
                            f"(lognormal or pareto), got {dist.kind}, which can draw r <= 0")
        return dist
    return _number(ctx, {"patch_radius": v}, "patch_radius", "population", unit="m", lo=0.0,
                   lo_open=True)


def population_dict(pop: Population) -> dict:
    """The ``population:`` block of ``pop`` as a spec mapping that
    :func:`population_block` reads back to an equal :class:`Population`
    (every default explicit, canonical units; a table by its resolved path)."""
    ini = pop.initial
    if isinstance(ini, TableInitial):
        initial = {"table": ini.file}
    elif isinstance(ini, CycleInitial):
        initial = {"kind": "cycle-phase", "phase": ini.phase.as_dict(), "spacing": ini.spacing,
                   "tolerance": ini.tolerance}
    else:
        initial = {"kind": "dieterich", "time_to_failure": ini.time_to_failure.as_dict(),
                   "spacing": ini.spacing, "omega": ini.omega}
    out = {"size": pop.size, "seed": pop.seed, "initial": initial,
           "vary": {k: d.as_dict() for k, d in pop.vary}, "events_per_slider": pop.events_per_slider,
           "rate": {"bins": pop.rate.bins, "log": pop.rate.log}}
    if pop.patch_radius is not None:
        r = pop.patch_radius
        out["patch_radius"] = r.as_dict() if isinstance(r, Distribution) else float(r)
    return out


# canonical units of the varied parameters whose field metadata has none
_VARY_UNITS = {"dc": "m", "v0": "m/s", "stiffness": "MPa/m", "radiation_damping": "MPa*s/m",
               "gamma_dot_star": "1/s", "thickness": "m"}


def vary_unit(ctx, exp, key: str) -> str:
    """The canonical unit of a varied parameter ``key`` (``section.field``:
    a number of the law's ``material`` or ``spring``); refuses, with the
    key, one the law lacks."""
    from dataclasses import fields, is_dataclass

    from ..experiment.load import CANONICAL_UNITS
    sec, _, name = key.partition(".")
    obj = getattr(exp, sec, None) if sec in ("material", "spring") else None
    fs = {f.name: f for f in fields(obj)} if is_dataclass(obj) else {}
    numeric = [n for n, f in fs.items() if isinstance(getattr(obj, n), float) and not isinstance(
        getattr(obj, n), bool)]
    if exp.model == "rate-and-state":      # a row of the law's own (rsf:friction): these only
        numeric = [n for n in numeric if f"{sec}.{n}" in RS_VARY]
    if name not in numeric:
        known = ", ".join(f"{s}.{n}" for s in ("material", "spring") if is_dataclass(getattr(exp, s, None))
                          for n, f in ({f.name: f for f in fields(getattr(exp, s))}).items()
                          if isinstance(getattr(getattr(exp, s), n), float)
                          and (exp.model != "rate-and-state" or f"{s}.{n}" in RS_VARY))
        raise ctx.error(f"population.vary.{key}", f"the {exp.model} law has no parameter {key!r} a "
                        f"population can vary (expected one of {known})")
    unit = fs[name].metadata.get("unit", "") or _VARY_UNITS.get(name, "")
    return unit if unit in CANONICAL_UNITS else ""


def _check_one_pressure(ctx, exp, key: str, dist) -> None:
    """A varied parameter enters the kernel as one value per fault in every
    row; one that the law packs with the normal stress (K/sigma; STZ's
    inertial time and G/p) needs one normal stress all along: refused with
    several loading pressures or a normal stress step."""
    import numpy as np

    from ..experiment.spec import StressPulse
    pressures = {exp.pressure} | {s.pressure for s in exp.loading if s.pressure is not None}
    normal = any(isinstance(p, StressPulse) and p.kind == "step" and p.component == "normal"
                 for p in exp.stress)
    if len(pressures) == 1 and not normal:
        return
    p0 = exp.pressure
    v = dist.params[0] if dist.params[0] != 0 else 1.0
    try:
        a, b = (exp.law.pack(with_values(exp, {key: x}), p0) for x in (v, v * 1.01))
        c = exp.law.pack(with_values(exp, {key: v}), 2 * p0)
    except ValueError as exc:
        raise ctx.error(f"population.vary.{key}", f"at {v:g}: {exc}") from None
    slots = np.flatnonzero(a != b)        # the slots this parameter sets
    if (c[slots] != a[slots]).any():
        raise ctx.error(f"population.vary.{key}", "the law packs this parameter with the normal stress, "
                        "so a varied one needs one normal stress all along (no second loading pressure, "
                        "no normal stress step)")


class _With:
    """``exp`` with some sections replaced: what ``law.pack`` reads."""
    def __init__(self, exp, sections):
        self._exp, self._sections = exp, sections

    def __getattr__(self, name):
        return self._sections[name] if name in self._sections else getattr(self._exp, name)


def with_values(exp, values: dict):
    """``exp`` (for :attr:`law.pack`) with the parameters ``values``
    (``section.field`` -> number) set; the sections' own checks apply
    (ValueError)."""
    import dataclasses
    changes: dict = {}
    for k, x in values.items():
        sec, _, name = k.partition(".")
        changes.setdefault(sec, {})[name] = float(x)
    return _With(exp, {sec: dataclasses.replace(getattr(exp, sec), **ch) for sec, ch in changes.items()})


def _spacing(ctx, ini: dict) -> str:
    from ..experiment.load import _describe
    spacing = ini.get("spacing", "regular")
    if spacing not in ("regular", "random"):
        raise ctx.error("population.initial.spacing", f"expected regular or random, got "
                        f"{_describe(spacing)}")
    return spacing


def _cycle_initial(ctx, ini: dict, exp, vary) -> CycleInitial:
    """``kind: cycle-phase``: the phases checked, then the baseline run to
    its limit cycle (:func:`.cycle.limit_cycle`); a fault without one is
    refused here, with the reason."""
    from ..experiment.load import _check_keys, _number
    from .cycle import TOLERANCE, NoCycle, limit_cycle
    _check_keys(ctx, ini, ("kind", "phase", "spacing", "tolerance"), "population.initial",
                required=("phase",))
    phase = _distribution(ctx, ini["phase"], "population.initial.phase")
    if phase.kind != "uniform" or phase.params[0] < 0 or phase.params[1] > 1:
        raise ctx.error("population.initial.phase", "expected {uniform: [p_min, p_max]} with "
                        "0 <= p_min < p_max <= 1 (a fraction of the cycle's period)")
    spacing = _spacing(ctx, ini)
    tol = _number(ctx, ini, "tolerance", "population.initial", lo=0.0, lo_open=True, default=TOLERANCE)
    if vary:
        raise ctx.error("population.vary", "kind cycle-phase starts every fault on the one limit cycle "
                        "of the spec's parameters; a varied fault has a cycle of its own (not supported: "
                        "use kind dieterich, or a table of initial states)")
    seg = exp.loading[0]
    if seg.rate_end is not None or not seg.rate > 0:
        raise ctx.error("loading[0]", "kind cycle-phase takes the cycle under the first loading "
                        "segment's drive, which must be constant and > 0 (not a ramp or a hold)")
    try:
        cycle = limit_cycle(exp, tol)
    except NoCycle as exc:
        raise ctx.error("population.initial.kind", f"kind cycle-phase: {exc}") from None
    return CycleInitial(phase, spacing, tol, cycle)


def _check_nucleation(ctx, exp) -> None:
    """H = b/Dc - K/sigma > 0: the fault weakens faster with slip than the
    spring unloads it, the condition of Dieterich's (1992) nucleation
    solution; with H <= 0 no time to instability exists."""
    m = exp.material
    h = nucleation_h(m.b, m.dc, exp.spring.stiffness, exp.pressure)
    if not h > 0:
        raise ctx.error("population.initial.kind", f"kind dieterich needs H = b/Dc - K/sigma > 0, got "
                        f"{h:.4g} /m: the spring is at least as stiff as the fault's weakening "
                        f"(K >= b sigma/Dc), so a fault never nucleates and has no time to instability")


def nucleation_h(b: float, dc: float, stiffness: float, sigma: float) -> float:
    """H = b/Dc - K/sigma (1/m) of Dieterich (1992, Tectonophysics 211, 115)."""
    return b / dc - stiffness / sigma
