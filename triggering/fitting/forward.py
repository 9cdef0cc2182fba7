"""The forward model of a fit: friction at the record's times for one set
of parameter values, on the package's compiled solver.

Each trial is the loaded experiment with the fitted keys replaced
(:func:`.spec.typed_set`, checked once against the loader, which sets the
same keys through the spec mapping and validates them), integrated with
its trajectory stored at every step and without the event catalog (the
event thresholds are switched off: no crossing is located, nothing is
tallied).  mu at the data times comes from the solver's step points by
cubic Hermite interpolation with the exact slope of every law,
d mu/dt = P[elastic] (drive rate - obs) (the contract of
:class:`triggering.model.base.Law`), so the interpolation error is of the
fourth order in the step, like the integrator's own dense output; with
stress perturbations (whose rates add to that slope) a cubic spline
through the step points of each interval is used instead.
"""
from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from ..experiment.load import SpecError, from_dict
from ..experiment.overrides import with_overrides
from ..experiment.schedule import AssembledTable, build_schedule, build_timeline
from ..experiment.spec import Experiment
from ..solvers.base import STATUS_WHY, SUCCESS, T_Y0
from .spec import FitSpec, typed_get, typed_set


@dataclasses.dataclass
class Trial:
    """One forward run: mu of the model at the data times (None if the
    integration failed, with ``message`` saying where and why) and the
    drive there."""
    mu: np.ndarray | None
    drive: np.ndarray
    message: str = ""
    steps: int = 0

    @property
    def ok(self) -> bool:
        return self.mu is not None


class Forward:
    """mu(t_data; theta) for the fitted keys of ``fs`` (without the trend:
    see :meth:`residuals` for the model the data are compared with)."""

    def __init__(self, fs: FitSpec, fast: bool | None = None):
        from ..solvers.bound import warm_up
        from ..solvers.methods import method

        self.fs = fs
        self.keys = tuple(p.key for p in fs.parameters if p.key != "detrend.slope")
        self.base = fs.experiment.with_solver(rtol=fs.rtol)
        m = method(self.base.solver.method)
        if not (m.compiled and m.resumable):
            raise SpecError(fs.source, "solver.method", f"a fit runs the compiled solver: expected one "
                            f"of auto, rodas, rodas5p, radau5, dop853, got {self.base.solver.method!r}")
        warm_up(self.base.law, m)
        self.t = fs.record.t
        self.calls = 0
        self.seconds = 0.0
        self.failures = 0
        # the timeline is the loading's: fixed unless a fitted key changes the loading or pressure
        self.loading_fixed = not any(k.startswith(("loading", "pressure")) for k in self.keys)
        self._timeline = build_timeline(self.base) if self.loading_fixed else None
        self._drive = self._timeline.strain_at(self.t) if self.loading_fixed else None
        self.fast = self._fast_agrees() if fast is None else fast
        self._table = self._table_cache()

    # --- experiments at parameter values ---------------------------------

    def experiment(self, values) -> Experiment:
        """The experiment with the fitted keys set to ``values`` (canonical)."""
        if self.fast:
            exp = self.base
            for k, v in zip(self.keys, values):
                exp = typed_set(exp, k, float(v))
            return exp
        return self._validated(values)

    def _validated(self, values) -> Experiment:
        """The slow, always-right way: the spec mapping with the keys set,
        read by the loader."""
        d = with_overrides(self.fs.spec, {k: float(v) for k, v in zip(self.keys, values)})
        exp = from_dict(d, self.fs.source, {}, self.fs.base)
        return dataclasses.replace(exp, name=self.base.name, outputs=self.base.outputs,
                                   trajectory_every=None, clock_advance=None,
                                   solver=self.base.solver)

    def _fast_agrees(self) -> bool:
        """Whether setting the typed fields gives the loader's experiment, at
        the start and at the middle of the bounds (the regime options are
        left out: a fit never classifies; their defaults may follow a
        parameter, e.g. 20 Dc)."""
        ps = [p for p in self.fs.parameters if p.key in self.keys]
        for values in ([p.start for p in ps], [float(p.from_unit(0.5)) for p in ps]):
            try:
                slow = self._validated(values)
            except SpecError:
                continue
            fast = self.base
            try:
                for k, v in zip(self.keys, values):
                    fast = typed_set(fast, k, float(v))
            except (AttributeError, TypeError, ValueError, IndexError):
                return False
            if dataclasses.replace(slow, regime=fast.regime) != fast:
                return False
            if any(not math.isclose(typed_get(fast, k), v, rel_tol=1e-14) for k, v in zip(self.keys, values)):
                return False
        return True

    def _table_cache(self):
        """The base run's schedule, with the thresholds off and the rows of
        each pressure, if a trial's table differs from it only by its
        parameter rows (no fitted key moves a breakpoint or a forcing
        row, and no stress perturbation writes per-row slots): checked
        against a full build at the middle of the bounds.  None otherwise."""
        if not (self.fast and self.loading_fixed) or self.base.stress:
            return None
        law, tl = self.base.law, self._timeline
        sched = _quiet(build_schedule(self.base, timeline=tl))
        masks = []
        for pr in dict.fromkeys(tl.pressure.tolist()):
            masks.append((pr, np.all(sched.table.P == law.pack(self.base, pr), axis=1)))
        if not np.all(np.logical_or.reduce([m for _, m in masks])):
            return None
        cached = (sched, masks)
        ps = [p for p in self.fs.parameters if p.key in self.keys]
        exp = self.experiment([float(p.from_unit(0.5)) for p in ps])
        full, mine = _quiet(build_schedule(exp, timeline=tl)), self._schedule(exp, cached)
        a, b = full.table, mine.table
        same = (np.array_equal(a.t_edges, b.t_edges) and np.array_equal(a.F, b.F)
                and np.array_equal(a.P, b.P) and np.array_equal(a.thresholds, b.thresholds))
        return cached if same else None

    def _schedule(self, exp, cached=None):
        cached = cached or self._table
        if cached is None:
            tl = self._timeline if self.loading_fixed else build_timeline(exp)
            return _quiet(build_schedule(exp, timeline=tl))
        sched, masks = cached
        tb = sched.table
        P = np.empty_like(tb.P)
        for pr, m in masks:
            P[m] = exp.law.pack(exp, pr)
        return dataclasses.replace(sched, table=AssembledTable(tb.t_edges, tb.F, P, tb.thresholds,
                                                               tb.tscale))

    # --- one run ------------------------------------------------------------

    def __call__(self, values) -> Trial:
        wall = time.perf_counter()
        try:
            return self._run(values)
        finally:
            self.calls += 1
            self.seconds += time.perf_counter() - wall

    def _run(self, values) -> Trial:
        from ..runner import start
        try:
            exp = self.experiment(values)
        except (ValueError, SpecError) as exc:      # a value the law refuses (e.g. a <= 0)
            self.failures += 1
            return Trial(None, self._drive, f"parameters refused: {exc}")
        sched = self._schedule(exp)
        drive = self._drive if self.loading_fixed else sched.timeline.strain_at(self.t)
        integ = start(exp, sched)
        integ.advance()
        out = integ.output()
        steps = out.stats["steps_accepted"]
        if out.status != SUCCESS:
            self.failures += 1
            return Trial(None, drive, f"{STATUS_WHY[out.status]} (at t = {out.t_reached:.6g} s, "
                         f"parameters {dict(zip(self.keys, map(float, values)))})", steps)
        mu = (hermite_mu(out.trajectory, self.t, exp, sched) if not exp.stress
              else spline_mu(out.trajectory, self.t, sched))
        return Trial(mu, drive, "", steps)

    @property
    def fixed_drive(self) -> np.ndarray | None:
        """The drive at the data times when no fitted key changes it."""
        return self._drive

    @property
    def seconds_per_run(self) -> float:
        return self.seconds / max(self.calls, 1)


def _quiet(sched):
    """A schedule with its event thresholds off: no event opens, no stress
    extremum is located (a fit needs neither)."""
    tb = sched.table
    thr = tb.thresholds.copy()
    thr[:, 0] = np.inf
    thr[:, 2] = 0.0
    return dataclasses.replace(sched, table=AssembledTable(tb.t_edges, tb.F, tb.P, thr, tb.tscale))


def hermite_mu(traj: np.ndarray, tq: np.ndarray, exp: Experiment, sched) -> np.ndarray:
    """mu at ``tq`` from the stored step points (t, y, obs): a cubic
    Hermite between consecutive points with the slope
    d mu/dt = P[elastic] (drive rate - obs) at each end, the drive rate
    and P of the interval the step lies in (steps stop at breakpoints, so
    each lies in one).  The cubic's coefficients are made per step, then
    gathered at the data times."""
    t, mu, obs = traj[:, 0], traj[:, T_Y0], traj[:, -1]
    t0, t1 = t[:-1], t[1:]
    h = t1 - t0
    tl, tb = sched.timeline, sched.table
    mid = 0.5 * (t0 + t1)
    seg = tl.segment_of(mid)
    E = tb.P[tb.interval_of(mid), exp.law.elastic_index]
    r0 = tl.rate0[seg] + tl.slope[seg] * (t0 - tl.t[seg])
    r1 = tl.rate0[seg] + tl.slope[seg] * (t1 - tl.t[seg])
    hd0, hd1 = h * E * (r0 - obs[:-1]), h * E * (r1 - obs[1:])
    m0, m1 = mu[:-1], mu[1:]
    c2 = 3.0 * (m1 - m0) - 2.0 * hd0 - hd1
    c3 = 2.0 * (m0 - m1) + hd0 + hd1
    with np.errstate(divide="ignore"):
        inv_h = np.where(h > 0, 1.0 / np.where(h > 0, h, 1.0), 0.0)   # 0: after a jump at the end
    # the step interval of each data time, from where the (few) step points fall among
    # the (many, sorted) data times; a jump's zero-length interval holds none
    pos = np.searchsorted(tq, t, side="left")
    counts = np.diff(pos)
    counts[0] += pos[0]                       # before the first point: the first interval
    counts[-1] += len(tq) - pos[-1]           # at or after the last: the last
    i = np.repeat(np.arange(len(h)), counts)
    s = (tq - t0[i]) * inv_h[i]
    return m0[i] + s * (hd0[i] + s * (c2[i] + s * c3[i]))


def spline_mu(traj: np.ndarray, tq: np.ndarray, sched) -> np.ndarray:
    """mu at ``tq``: a cubic spline through the step points of each interval
    between breakpoints (linear where an interval has two points)."""
    from scipy.interpolate import CubicSpline
    t, mu = traj[:, 0], traj[:, T_Y0]
    out = np.empty_like(tq, dtype=float)
    edges = sched.table.t_edges
    k = np.clip(np.searchsorted(edges, tq, side="right") - 1, 0, len(edges) - 2)
    for j in np.unique(k):
        a, b = edges[j], edges[j + 1]
        lo = np.searchsorted(t, a, side="right") - 1      # the point after a jump at a
        hi = np.searchsorted(t, b, side="left")            # the point before a jump at b
        ts, ms = t[lo:hi + 1], mu[lo:hi + 1]
        q = k == j
        out[q] = CubicSpline(ts, ms)(tq[q]) if len(ts) > 2 else np.interp(tq[q], ts, ms)
    return out
