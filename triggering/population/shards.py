"""A population on a Dask cluster: shards of faults, each a task, each
written to the run folder as it arrives.

The driver draws every fault's initial state and parameters once
(:func:`~.run.inputs`, seeded), cuts the rows into shards of
``shard_size`` faults and submits one task per shard (its rows of the
inputs go with it); a worker builds the schedule, integrates its faults
and tabulates their catalog (:func:`~.run.faults`).  As each shard comes
back the driver writes it to ``OUTDIR/shards/<key>-<first>-<end>.npz``
atomically (a temporary file renamed into place), so a run stopped at any
instant leaves only whole shards; ``<key>`` is a hash of the spec as run,
so a rerun of the same spec skips the shards it finds (in their shard
size, unless another is given), and shards of another spec are ignored
(never deleted).  A worker that dies loses only
its task: Dask runs it again on another worker (the experiment goes to the
workers as a task's result, which Dask can recompute, not as scattered
data, which a dead worker loses for good).  When every shard is
there, the merged catalog (the shards in fault order: each fault's outcome
depends on its own row only) is the one-process run's to the bit, and the
folder gets events.csv, rate.csv, summary.json and spec.yaml as
``triggering run`` writes them without a cluster; above
:data:`~.stream.STREAM_ABOVE` faults events.parquet instead, streamed from
the shards (:mod:`.stream`).
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import time
from pathlib import Path

import numpy as np

SHARD_DIR = "shards"
MAX_SHARD = 10_000          # faults per shard by default at most (a few MB of results)
TASKS_PER_WORKER = 4        # by default: enough shards to balance the load


def population_key(exp) -> str:
    """A content hash of the population's spec as run and of its table's
    values (an edited table is another population): the shards' names."""
    from ..experiment.spec import to_dict
    from .spec import TableInitial
    h = hashlib.sha256(json.dumps(to_dict(exp), sort_keys=True, default=str).encode())
    if isinstance(exp.population.initial, TableInitial):
        for c, v in sorted(exp.population.initial.columns.items()):
            h.update(c.encode() + np.ascontiguousarray(v, dtype=float).tobytes())
    return h.hexdigest()[:16]


def shard_bounds(size: int, shard_size: int) -> list[tuple[int, int]]:
    return [(lo, min(size, lo + shard_size)) for lo in range(0, size, shard_size)]


def default_shard_size(size: int, n_workers: int) -> int:
    return max(1, min(MAX_SHARD, math.ceil(size / (TASKS_PER_WORKER * max(1, n_workers)))))


def run_shard(exp, Y0, slots, values) -> dict:
    """A worker's task: the faults of these rows (``slider`` counted from
    the shard's first row) as arrays."""
    import copy

    from .run import PopulationInputs, build_schedule_for, compiled_method, faults
    # a copy binds the law: the shared one must stay picklable, the scheduler
    # may copy it from this worker to another
    exp = copy.copy(exp)
    cpu = time.process_time()
    m = compiled_method(exp)
    schedule = build_schedule_for(exp)
    events, n_ev, status, t_reached, Y_end, stats, wall = faults(
        exp, schedule, PopulationInputs(Y0, slots, values), m, threads=1)
    return {**{f"ev:{c}": v for c, v in events.items()}, "n_events": n_ev, "status": status,
            "t_reached": t_reached, "y_reached": Y_end, "stats": stats,
            "kernel_wall_time_s": np.array(wall), "cpu_time_s": np.array(time.process_time() - cpu)}


class ShardError(RuntimeError):
    """A shard that failed (its task raised, or Dask gave it up)."""


def _same(x):
    return x


class ShardStore:
    """The shards of one population (``key``) in ``outdir/shards``."""

    def __init__(self, outdir, key: str):
        self.dir = Path(outdir) / SHARD_DIR
        self.key = key

    def path(self, lo: int, hi: int) -> Path:
        return self.dir / f"{self.key}-{lo:010d}-{hi:010d}.npz"

    def shard_size(self) -> int | None:
        """The shard size of this population's shards already here (its
        first shard's), so a rerun on another cluster resumes them."""
        first = sorted(self.dir.glob(f"{self.key}-0000000000-*.npz")) if self.dir.is_dir() else []
        return int(first[0].stem.rsplit("-", 1)[1]) if first else None

    def finished(self, bounds) -> set:
        return {b for b in bounds if self.path(*b).is_file()}

    def write(self, lo: int, hi: int, part: dict) -> Path:
        self.dir.mkdir(parents=True, exist_ok=True)
        final = self.path(lo, hi)
        tmp = final.with_name(f".{final.name}.{os.getpid()}.tmp")
        with open(tmp, "wb") as f:
            np.savez(f, **part)
        os.replace(tmp, final)
        return final

    def read(self, lo: int, hi: int, keys=None, prefix: str | None = None) -> dict:
        """The shard's arrays: all, or those named in ``keys``, or those
        whose name starts with ``prefix`` (only these are read)."""
        with np.load(self.path(lo, hi), allow_pickle=False) as z:
            return {k: z[k] for k in z.files
                    if (keys is None or k in keys) and (prefix is None or k.startswith(prefix))}


def run_sharded(exp, outdir, client, *, shard_size: int | None = None, progress=None,
                stream_above: int | None = None):
    """Run the population ``exp`` on the Dask ``client`` in shards,
    resuming from the shards already in ``outdir``; returns the merged
    :class:`~.run.PopulationResult` (its ``timing`` says how many shards
    ran now), or above ``stream_above`` faults (default
    :data:`~.stream.STREAM_ABOVE`) a :class:`~.stream.StreamedPopulation`,
    which reads the shards one at a time and writes events.parquet.  A shard that fails on every worker Dask tries raises; the
    shards finished are kept for the rerun."""
    from distributed import as_completed

    from .run import build_schedule_for, inputs
    from .stream import StreamedPopulation, streams
    t0 = time.perf_counter()
    schedule = build_schedule_for(exp)
    inp = inputs(exp, schedule)
    size = inp.Y0.shape[0]
    n_workers = max(1, sum(w.get("nthreads", 1) for w in client.scheduler_info()["workers"].values()))
    store = ShardStore(outdir, population_key(exp))
    shard_size = shard_size or store.shard_size() or default_shard_size(size, n_workers)
    bounds = shard_bounds(size, shard_size)
    done = store.finished(bounds)
    todo = [b for b in bounds if b not in done]
    exp.__dict__.pop("law", None)        # a bound law does not pickle: each worker binds its own
    # the experiment as a task's result, not scattered: Dask recomputes a
    # result lost with its worker, but scattered data it cannot
    exp_f = client.submit(_same, exp, pure=False)
    window = TASKS_PER_WORKER * n_workers
    queue = list(reversed(todo))
    futures = {}
    ac = as_completed()

    def submit():
        lo, hi = queue.pop()
        f = client.submit(run_shard, exp_f, inp.Y0[lo:hi], inp.slots, inp.values[lo:hi], pure=False)
        futures[f] = (lo, hi)
        ac.add(f)

    for _ in range(min(window, len(queue))):
        submit()
    for f in ac:
        lo, hi = futures.pop(f)
        try:
            part = f.result()
        except Exception as exc:      # the task raised, or Dask gave it up (KilledWorker ...)
            for other in futures:
                other.cancel()
            n = len(store.finished(bounds))
            raise ShardError(f"faults {lo} to {hi - 1}: {type(exc).__name__}: {' '.join(str(exc).split())}; "
                             f"{n} of {len(bounds)} shards are finished in {store.dir} and the same "
                             "command resumes from them") from exc
        store.write(lo, hi, part)
        f.release()
        if progress is not None:
            progress(hi - lo)
        if queue:
            submit()
    del inp, exp_f       # the inputs are done with: not held through the merge
    if streams(size, stream_above):      # events.parquet, shard by shard
        result = StreamedPopulation(exp, schedule, store, bounds)
    else:
        result = merge(exp, schedule, bounds, [store.read(*b) for b in bounds])
    result.timing.update(wall_time_s=time.perf_counter() - t0,
                         shards={"size": shard_size, "count": len(bounds), "run_now": len(todo),
                                 "finished_before": len(done), "workers": n_workers})
    return result


def merge(exp, schedule, bounds, parts):
    """The :class:`~.run.PopulationResult` of the shards ``parts`` (in the
    order of ``bounds``): their catalogs joined in fault order."""
    from .run import PopulationResult
    with_events = [(p, lo) for p, (lo, _) in zip(parts, bounds) if any(k.startswith("ev:") for k in p)]
    events = {}
    if with_events:      # every shard with events has the same columns, in the catalog's order
        cols = [k[3:] for k in with_events[0][0] if k.startswith("ev:")]
        events = {c: np.concatenate([p[f"ev:{c}"] + (lo if c == "slider" else 0) for p, lo in with_events])
                  for c in cols}
    cat = lambda k: np.concatenate([p[k] for p in parts])         # noqa: E731
    stats = sum(p["stats"] for p in parts)
    return PopulationResult(exp, schedule, events, cat("status"), cat("t_reached"), cat("y_reached"),
                            cat("n_events"), {"wall_time_s": math.nan,
                                              "kernel_wall_time_s": float(sum(float(p["kernel_wall_time_s"])
                                                                              for p in parts)),
                                              "tasks_cpu_time_s": float(sum(float(p["cpu_time_s"])
                                                                            for p in parts)),
                                              "steps_accepted": int(stats[0]),
                                              "steps_rejected": int(stats[1])})
