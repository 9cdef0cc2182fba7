"""Run a population: initial states, the batched kernel on every core, the
merged catalog and its rate.

Physics (the generators) is in :func:`dieterich_velocity` and
:func:`dieterich_count`; numerics (shards, the kernel) in :func:`integrate`.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..model import rate_state as rs
from ..solvers.base import L_T, STATUS_NAMES, SUCCESS, log_width
from .kernel import compile_ahead, compiling_ahead, population_kernel
from .magnitude import first_events, patch_radii, stop_rule, with_magnitudes
from .spec import CycleInitial, DieterichInitial, nucleation_h

# faults whose initial states are computed at once (temporaries of ~100 B a fault)
_BLOCK = 65_536
# parameter slots of the rate-and-state row a population varies
_RS_SLOTS = {"material.a": rs.R_A, "material.b": rs.R_B, "material.dc": rs.R_DC,
             "material.v0": rs.R_V0, "material.mu0": rs.R_MU0, "spring.stiffness": rs.R_K_OVER_SIGMA,
             "spring.radiation_damping": rs.R_ETA_OVER_SIGMA}


def dieterich_velocity(t_f, a, h, sigma, tau_dot):
    """The slip speed V (m/s) of a fault whose time to instability under
    constant stressing tau_dot (MPa/s) is t_f (s), from Dieterich (1992,
    Tectonophysics 211, 115, eq. 13 with the aging law's no-healing limit):
    t_f = t_a ln(1 + tau_dot/(H sigma V)), t_a = a sigma/tau_dot, H = b/Dc - K/sigma."""
    t_a = a * sigma / tau_dot
    return tau_dot / (h * sigma * np.expm1(np.asarray(t_f) / t_a))


def dieterich_count(t, r, t_a, x):
    """The cumulative count N(t) = r t_a ln(1 + e^x (e^{t/t_a} - 1)) after a
    stress step x = dtau/(A sigma) at t = 0 on a population of background
    rate r (Dieterich 1994, JGR 99, 2601, eq. 12 integrated); without
    cancellation for t << t_a."""
    t = np.asarray(t, dtype=float)
    return r * t_a * np.log1p(math.exp(x) * np.expm1(t / t_a))


def dieterich_rate(t, r, t_a, x):
    """R(t) = r / (1 + (e^{-x} - 1) e^{-t/t_a}) (Dieterich 1994, eq. 12)."""
    t = np.asarray(t, dtype=float)
    return r / (1.0 + math.expm1(-x) * np.exp(-t / t_a))


@dataclass
class PopulationInputs:
    """What the kernel takes beside the table: one row per fault."""
    Y0: np.ndarray            # (size, n) initial states
    slots: np.ndarray         # varied slots of the parameter row
    values: np.ndarray        # (size, len(slots)) their values per fault


def inputs(exp, schedule) -> PopulationInputs:
    """Initial states and parameter values of ``exp``'s population, seeded."""
    pop = exp.population
    if isinstance(pop.initial, CycleInitial):      # any law: states at phases of its cycle, nothing varied
        from .cycle import draw_phases, phase_states
        Y0 = phase_states(exp, pop.initial.cycle, draw_phases(pop.initial, pop.size, pop.seed))
        return PopulationInputs(Y0, np.zeros(0, dtype=np.int64), np.zeros((pop.size, 0)))
    rng = np.random.default_rng(pop.seed)
    if exp.model != "rate-and-state":
        # a table of the law's own initial keys (STZ: mu, chi)
        Y0 = np.tile(exp.law.initial_state(exp), (pop.size, 1))
        for j, name in enumerate(exp.law.state_names):
            if name in pop.initial.columns:
                Y0[:, j] = pop.initial.columns[name]
        slots, vals = packed_slots(exp, {k: d.draw(rng, pop.size) for k, d in pop.vary}, pop.size)
        return PopulationInputs(np.ascontiguousarray(Y0), slots, vals)
    keys = [k for k, _ in pop.vary]
    values = {k: d.draw(rng, pop.size) for k, d in pop.vary}
    ini = pop.initial
    if not isinstance(ini, DieterichInitial):
        for c, v in ini.columns.items():
            k = c.replace("_", ".", 1)
            if k in _RS_SLOTS:
                values[k] = v
                keys.append(k) if k not in keys else None
    sigma = exp.pressure

    def param(key, rows=slice(None)):
        """Per fault (the rows of a varied one), in the spec's units; an
        unvaried one as its number, which broadcasts to the same values."""
        if key in values:
            return values[key][rows]
        sec, name = key.split(".")
        return getattr(exp.material if sec == "material" else exp.spring, name)

    for name in ("material.a", "material.dc", "material.v0", "spring.stiffness"):
        v = param(name)
        if not np.all(v > 0):
            raise ValueError(f"population.vary.{name}: drew {np.min(v):.4g} <= 0 (a {name} must be > 0): "
                             "narrow the distribution")
    blocks = [slice(lo, min(lo + _BLOCK, pop.size)) for lo in range(0, pop.size, _BLOCK)]
    if isinstance(ini, DieterichInitial):
        for r in blocks:
            h = nucleation_h(param("material.b", r), param("material.dc", r), param("spring.stiffness", r), sigma)
            if not np.all(h > 0):
                raise ValueError("population.vary: some faults drew H = b/Dc - K/sigma <= 0 (they never "
                                 "nucleate); narrow the distributions of b, dc or the stiffness")
        t_f = ini.time_to_failure.draw(rng, pop.size, regular=ini.spacing == "regular")
    Y0 = np.zeros((pop.size, 4))
    # block by block (elementwise: the same values), so that the temporaries
    # are a block's, not 100 B a fault of a 1e7-fault population's driver
    for r in blocks:
        a, b, dc, v0, mu0 = (param(f"material.{k}", r) for k in ("a", "b", "dc", "v0", "mu0"))
        k_spring, eta = param("spring.stiffness", r), param("spring.radiation_damping", r)
        if isinstance(ini, DieterichInitial):
            tau_dot = k_spring * exp.loading[0].rate
            vel = dieterich_velocity(t_f[r], a, nucleation_h(b, dc, k_spring, sigma), sigma, tau_dot)
            theta = ini.omega * dc / vel
        else:
            vel, theta = ini.columns["velocity_m_s"][r], ini.columns["theta_s"][r]
        # rsf:friction (or rsf:regularized) and rsf:balance give mu
        psi = np.log(v0 * theta / dc)
        if exp.material.regularized:
            f = a * np.arcsinh(vel / (2 * v0) * np.exp((mu0 + b * psi) / a))
        else:
            f = mu0 + a * np.log(vel / v0) + b * psi
        Y0[r, 0] = f + eta / sigma * vel
        Y0[r, 1] = psi
    slot_vals = []
    slots = []
    for k in keys:
        v = values[k]
        if k == "spring.stiffness" or k == "spring.radiation_damping":
            v = v / sigma
        slots.append(_RS_SLOTS[k])
        slot_vals.append(v)
    vals = np.ascontiguousarray(np.stack(slot_vals, axis=1) if slots else np.zeros((pop.size, 0)))
    return PopulationInputs(np.ascontiguousarray(Y0), np.array(slots, dtype=np.int64), vals)


def packed_slots(exp, values: dict, size: int):
    """(slots, values) of the law's parameter row that the varied
    parameters ``values`` (key -> one value per fault) set, each fault's
    row packed by the law itself (its own checks, its derived slots: STZ's
    eps0/epsZ, a sqrt(rho/p)): all faults at once where the law has
    ``pack_rows`` (numpy over the faults, each row ``pack``'s to the bit),
    else fault by fault; the slots are those any fault changes."""
    if not values:
        return np.zeros(0, dtype=np.int64), np.zeros((size, 0))
    law, p = exp.law, exp.pressure
    base = law.pack(exp, p)
    if law.pack_rows is not None:
        rows, bad = law.pack_rows(exp, values, p)
        if bad.any():      # the first fault that breaks a check: the law's own message
            i = int(np.flatnonzero(bad)[0])
            _pack_one(exp, values, i)
            raise ValueError(f"population.vary: fault {i} drew {_drew(values, i)}, outside the law's range; "
                             "narrow the distribution")
    else:
        rows = np.empty((size, len(base)))
        for i in range(size):
            rows[i] = _pack_one(exp, values, i)
    slots = np.flatnonzero((rows != base).any(axis=0))
    return slots.astype(np.int64), np.ascontiguousarray(rows[:, slots])


def _drew(values: dict, i: int) -> str:
    return ", ".join(f"{k} = {v[i]:.6g}" for k, v in values.items())


def _pack_one(exp, values: dict, i: int) -> np.ndarray:
    """Fault i's row by the law's ``pack``; a check it breaks is one line
    naming the fault and its draw."""
    from .spec import with_values
    try:
        return exp.law.pack(with_values(exp, {k: v[i] for k, v in values.items()}), exp.pressure)
    except ValueError as exc:
        raise ValueError(f"population.vary: fault {i} drew {_drew(values, i)}: {exc}; narrow the "
                         "distribution") from None


def integrate(exp, schedule, inp: PopulationInputs, method, threads: int = 2):
    """All faults through ``schedule.table``: ``threads`` shards run the
    kernel at once (it releases the GIL), each fault ending with the step
    of its ``events_per_slider``-th onset (with magnitudes, of the stress
    minimum after that event: :func:`~.magnitude.stop_rule`).  Returns (log, offsets, status,
    t_reached, Y_end, stats) with the shards' logs joined."""
    from concurrent.futures import ThreadPoolExecutor

    from ..solvers.base import K_N_STOP, K_STOP_WAIT, K_T, N_STATS
    from ..solvers.step import new_carry
    law = exp.law
    kern = population_kernel(method)
    tb = schedule.table
    fn = law.callbacks.addresses
    tab = method.tableau.as_tuple()
    o = exp.solver
    # a writable copy: broadcast_to's view is read-only, another signature than population_signature's
    atol = np.array(np.broadcast_to(o.atol_value * law.atol_scale(exp), (law.n,)), dtype=float)
    hmax = math.inf if o.max_step is None else float(o.max_step)
    carry0 = new_carry(0.0 if o.first_step is None else float(o.first_step), law.obs_rate_index)
    carry0[K_T] = tb.t_edges[0]
    carry0[K_N_STOP], carry0[K_STOP_WAIT] = stop_rule(exp.population)   # and what magnitudes await
    size = inp.Y0.shape[0]
    edges = np.linspace(0, size, max(1, min(threads, size)) + 1).astype(int)

    def shard(lo, hi):
        log = np.empty((max(16, 6 * (hi - lo)), log_width(law.n)))
        offsets = np.zeros(hi - lo + 1, dtype=np.int64)
        status = np.zeros(hi - lo, dtype=np.int64)
        t_reached = np.zeros(hi - lo)
        Y_end = np.zeros((hi - lo, law.n))
        stats = np.zeros(N_STATS, dtype=np.int64)
        log, nlog = kern(fn, tab, tb.t_edges, tb.F, tb.P, tb.thresholds, tb.tscale, inp.Y0, inp.slots,
                         inp.values, law.new_workspace(), carry0, float(o.rtol), atol, hmax,
                         int(o.max_steps), lo, hi, log, offsets, status, t_reached, Y_end, stats)
        return log[:nlog], offsets, status, t_reached, Y_end, stats

    if len(edges) == 2:
        parts = [shard(0, size)]
    else:
        with ThreadPoolExecutor(len(edges) - 1) as pool:
            parts = list(pool.map(shard, edges[:-1], edges[1:]))
    if len(parts) == 1:
        return parts[0]
    base = np.cumsum([0] + [len(p[0]) for p in parts])
    offsets = np.concatenate([p[1][:-1] + b for p, b in zip(parts, base)] + [[base[-1]]])
    return (np.concatenate([p[0] for p in parts]), offsets, np.concatenate([p[2] for p in parts]),
            np.concatenate([p[3] for p in parts]), np.concatenate([p[4] for p in parts]),
            sum(p[5] for p in parts))


def compile_catalog_pass() -> None:
    """Compile (or load from numba's cache) the population's catalog pass
    for the one signature :func:`catalog` calls it with."""
    from ..analysis.scan import scan_population
    from ..solvers.ahead import signature

    table, vector, index = np.zeros((1, 2)), np.zeros(1), np.zeros(2, dtype=np.int64)
    scan_population.compile(signature(table, index, vector, vector, 0.0, 0, 0.0))


def build_schedule_for(exp):
    """The shared breakpoint table: the single run's (the stop rule is
    tested at every step, so no law needs rows of its own for it)."""
    from ..experiment.schedule import build_schedule
    return build_schedule(exp)


def compiled_method(exp):
    """The population's compiled method, with its law's callbacks compiled
    (the population kernel compiles on its first call; the single-run
    kernel, which :func:`~triggering.solvers.bound.warm_up` would compile,
    a population does not use)."""
    from ..solvers.methods import method as method_of

    m = method_of(exp.solver.method)
    if not m.compiled:
        raise ValueError(f"solver.method: a population runs a compiled method (auto, rodas, radau5, dop853), "
                         f"not {exp.solver.method}")
    compile_ahead(m)                # a cold kernel: compiled by a child on the second core ...
    exp.law.callbacks.addresses     # ... while this process compiles the law's callbacks
    return m


def run_population(exp, *, threads: int = 2):
    """The :class:`PopulationResult` of ``exp`` (an experiment with a
    ``population``)."""
    m = compiled_method(exp)
    schedule = build_schedule_for(exp)
    inp = inputs(exp, schedule)
    if compiling_ahead(m):
        compile_catalog_pass()      # what comes after the kernel, compiled while a child compiles it
    wall = time.perf_counter()
    events, n_ev, status, t_reached, Y_end, stats, wall_kernel = faults(exp, schedule, inp, m, threads)
    wall = time.perf_counter() - wall
    return PopulationResult(exp, schedule, events, status, t_reached, Y_end, n_ev,
                            {"wall_time_s": wall, "kernel_wall_time_s": wall_kernel,
                             "steps_accepted": int(stats[0]), "steps_rejected": int(stats[1])})


def faults(exp, schedule, inp: PopulationInputs, m, threads: int = 2):
    """The faults of ``inp`` (all, or a shard's rows) integrated and
    tabulated: (event columns with ``slider`` the row in ``inp``, events
    per fault, status, time and state reached, step counters, the kernel's
    wall time).  A fault's outcome depends on its row only, so shards
    joined in order are the whole population's, to the bit."""
    wall = time.perf_counter()
    log, offsets, status, t_reached, Y_end, stats = integrate(exp, schedule, inp, m, threads)
    wall_kernel = time.perf_counter() - wall
    events, n_ev = catalog(log, offsets, exp, schedule)
    n_keep = exp.population.events_per_slider
    if len(n_ev) and n_ev.max() > n_keep:     # faults that met no stress minimum: their next onset
        events, n_ev = first_events(events, n_ev, n_keep)
    return events, n_ev, status, t_reached, Y_end, stats, wall_kernel


# what a cut event (stopped at its onset by the stop rule) has not reached
CUT_COLUMNS = ("min_stress_MPa", "stress_drop_MPa", "stress_drop_over_p")


def catalog(log, offsets, exp, schedule):
    """The merged catalog of the flat log (a single run's columns and
    ``slider``, in fault order) and the number of events per fault, from
    one compiled pass over every fault
    (:func:`~triggering.analysis.scan.scan_population`); the pressure and
    drive of every row are computed once for all faults.  An event without
    an end (the stop rule cut it at its onset) has no stress drop, minimum
    stress or peak rate (they would be those of the step after the
    onset)."""
    from ..analysis.events import named_columns
    from ..analysis.scan import scan_population
    from ..runner import _criteria
    law = exp.law
    crit = _criteria(exp.regime)
    t = log[:, L_T]
    p = np.ascontiguousarray(schedule.pressure_at(t), dtype=float)
    drive = np.ascontiguousarray(schedule.timeline.strain_at(t), dtype=float)
    n_fault = len(offsets) - 1
    C, fault, number, m = scan_population(np.ascontiguousarray(log), offsets, p, drive,
                                          float(exp.events.min_duration), int(crit.cycles),
                                          float(crit.settle))
    n_ev = np.bincount(fault[:m], minlength=n_fault)
    if m == 0:
        return {}, n_ev
    events = named_columns(np.ascontiguousarray(C[:, :m]), law, number[:m])
    events["slider"] = fault[:m]
    cut = ~np.isfinite(events["end_time_s"])
    for c in (*CUT_COLUMNS, law.peak_rate_column):
        events[c] = np.where(cut, np.nan, events[c])
    return events, n_ev


class PopulationResult:
    """A population's outcome: ``.events`` (the merged catalog: a single
    run's columns and ``slider``, sorted by onset), ``.rate`` (counts and
    rates in time bins, with Garwood intervals and, where the law allows, the
    Dieterich (1994) rate of a stress step) and ``.summary``."""

    def __init__(self, exp, schedule, event_columns, status, t_reached, Y_end, n_events, timing):
        self.experiment, self.schedule = exp, schedule
        self.event_columns = event_columns
        self.status, self.t_reached, self.y_reached, self.n_events = status, t_reached, Y_end, n_events
        self.timing = timing

    OUTPUT_NAMES = ("events.csv", "rate.csv", "summary.json", "spec.yaml")

    def write(self, outdir) -> list:
        """events.csv, rate.csv, summary.json and spec.yaml (the spec as
        run, the population's block with it) into ``outdir``, staged and
        committed whole (:func:`triggering.outdir.publish`); above
        :data:`~.stream.STREAM_ABOVE` faults events.parquet for events.csv,
        as a sharded run writes it (:func:`~.stream.write_catalog`: fault
        order, ``event`` the rank by onset)."""
        import json

        import yaml

        from ..experiment.spec import to_dict
        from ..outdir import publish
        from ..results import RUN_CLEARS, RUN_SLOT
        from .stream import onset_ranks, streams, write_catalog
        with publish(outdir, RUN_SLOT, clears=RUN_CLEARS) as st:
            if streams(len(self.status)):
                cols = self.event_columns
                write_catalog(st.file("events.parquet"), [(0, cols)] if cols else [],
                              onset_ranks(cols.get("onset_time_s", np.zeros(0))),
                              patch_radii(self.experiment.population))
            else:
                self.events.to_csv(st.file("events.csv"), index=False)
            self.rate.to_csv(st.file("rate.csv"), index=False)
            st.file("summary.json").write_text(json.dumps(self.summary, indent=2) + "\n")
            st.file("spec.yaml").write_text(yaml.safe_dump(to_dict(self.experiment), sort_keys=False))
        return [st.final_path(n) for n in st.names]

    @property
    def events(self):
        import pandas as pd
        if "_events" not in self.__dict__:
            df = pd.DataFrame(self.event_columns)
            if len(df):
                df = df.sort_values("onset_time_s", kind="stable").reset_index(drop=True)
                df["event"] = np.arange(len(df))
            radii = patch_radii(self.experiment.population)
            if radii is not None:
                df = with_magnitudes(df, radii)
            self.__dict__["_events"] = df
        return self.__dict__["_events"]

    @property
    def rate(self):
        from .rate import rate_with_theory
        return rate_with_theory(self)

    @property
    def summary(self) -> dict:
        bad = self.status != SUCCESS
        return population_summary(self.experiment, self.schedule, len(self.status), int(self.n_events.sum()),
                                  int(np.count_nonzero(self.n_events)),
                                  {int(s): int(np.count_nonzero(self.status == s))
                                   for s in np.unique(self.status[bad])}, self.timing)


def population_summary(exp, schedule, size: int, n_events: int, faults_with_events: int, failed: dict,
                       timing: dict) -> dict:
    """summary.json of a population: its counts (``failed``: status code
    -> faults, the failures only), its span, its perturbations and
    ``timing``."""
    from .mechanism import perturbations
    tl = schedule.timeline
    return {"name": exp.name, "model": exp.model, "size": size, "n_events": n_events,
            "faults_with_events": faults_with_events,
            "failed_faults": {STATUS_NAMES[s]: n for s, n in sorted(failed.items())},
            "start_time_s": float(tl.t[0]), "end_time_s": float(tl.t_end),
            "perturbations": perturbations(exp, tl), **timing}
