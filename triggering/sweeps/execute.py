"""Run a sweep's points: local processes, or a Dask cluster, one code path.

Both back ends are ``concurrent.futures`` executors -- a
``ProcessPoolExecutor`` on this machine, ``distributed.Client.get_executor``
on a Dask cluster -- fed batches of points through a bounded window (a few
batches per worker in flight), so memory stays flat and the journal
(:mod:`.store`) grows as batches return.  A point that raises is recorded
with its error (status ``error``) and the sweep goes on; a batch whose
worker died is run again point by point in a new pool, and a point that
kills its worker again is recorded the same way.
"""
from __future__ import annotations

import concurrent.futures as cf
import os
import random
import sys
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

from .spec import Point, Sweep

POINT_TIMEOUT_S = 600.0
"""The default bound on a point's time (``point_timeout_s``): a task of k
points not back k times this long after a worker could take it up is
treated as lost (see :func:`_drain`)."""



@dataclass
class SweepResult:
    """The table of a sweep (one row per point, sweep order) and what this
    call did."""
    sweep: Sweep
    table: pd.DataFrame
    outdir: Path
    n_run: int                 # points computed by this call
    n_skipped: int             # points found finished in the journal
    wall_time_s: float

    @property
    def failed(self) -> pd.DataFrame:
        """Rows whose point raised, or whose integration failed."""
        return self.table[self.table["status"] != "success"] if len(self.table) else self.table

    @property
    def complete(self) -> bool:
        return len(self.table) == len(self.sweep.points)


def run_point(point: Point) -> dict:
    """One point's row: its summary, or the error it raised."""
    from ..runner import run

    row = {"point": point.index, "key": point.key, **_cells(point.values)}
    t0 = time.perf_counter()
    try:
        s = run(point.experiment).summary
    except Exception as exc:       # recorded, the sweep goes on
        frame = traceback.extract_tb(exc.__traceback__)[-1]
        row.update(status="error", message=f"{type(exc).__name__}: {exc} "
                   f"(at {Path(frame.filename).name}:{frame.lineno})",
                   wall_time_s=time.perf_counter() - t0)
        return row
    row.update(status=s["status"], message=s["message"], regime=s["regime"],
               regime_certain=s["regime_certain"], regime_reason=s["regime_reason"],
               cycle_amplitude_MPa=s["cycle_amplitude_MPa"], cycle_period_s=s["cycle_period_s"],
               n_events=s["n_events"], mean_stress_drop_MPa=s["mean_stress_drop_MPa"],
               mean_recurrence_s=s["mean_recurrence_s"],
               **{k: v for k, v in s.items() if k.startswith("final_") and k != "final_time_s"
                  and k != "final_state"},
               **{f"final_{k}": v for k, v in s["final_state"].items()
                  if not k.startswith("load_point")},
               steps=s["solver"]["steps_accepted"], wall_time_s=time.perf_counter() - t0)
    return row


def _cells(values: dict) -> dict:
    """Sweep values as table cells: a mapping (a whole record) as JSON."""
    import json
    return {k: json.dumps(v, sort_keys=True) if isinstance(v, (dict, list)) else v
            for k, v in values.items()}


def run_batch(points: list[Point]) -> list[dict]:
    return [run_point(p) for p in points]


def run_sweep(sweep: Sweep, outdir: str | Path, *, workers: int | None = None,
              scheduler: str | None = None, dask_local: int | None = None, client=None,
              retry_failed: bool = False, batch: int | None = None,
              progress: bool = True, point_timeout_s: float | None = POINT_TIMEOUT_S) -> SweepResult:
    """Run every point of ``sweep`` not yet finished in ``outdir``.

    Where: ``client`` (a ``distributed.Client``), else ``scheduler`` (the
    address of a Dask scheduler), else ``dask_local`` (start a Dask
    ``LocalCluster`` of that many single-threaded worker processes), else
    ``workers`` local processes (default: all cores).  ``retry_failed``
    reruns points recorded with an error or a failed integration.
    ``batch``: points per task (default: enough for ~16 tasks per worker,
    at most 16).  ``point_timeout_s``: the bound on a point's time (default
    :data:`POINT_TIMEOUT_S`; None: none): a task not back in time is run
    again point by point, and a point late twice is recorded as failed
    (:func:`_drain`); the workers' start waits as long.  Raises
    :class:`SweepStartError`, with nothing recorded, if the workers do not
    start."""
    from .workers import refuse_in_bootstrap
    refuse_in_bootstrap("triggering.sweep")
    from .store import Store     # here: a worker, which imports this module, needs no pandas

    t0 = time.perf_counter()
    store = Store(outdir)
    done = store.finished()
    finished = set()
    if len(done):
        ok = done if not retry_failed else done[done["status"] == "success"]
        finished = set(ok["key"])
    todo = [p for p in sweep.points if p.key not in finished]
    random.Random(0).shuffle(todo)           # expensive corners spread over the run and its ETA
    for p in todo:
        # a law bound in this process (Experiment.law, cached: compiled functions and lambdas)
        # does not pickle; each worker binds its own
        p.experiment.__dict__.pop("law", None)
    n_run = len(todo)
    if todo:
        backend = _Backend(workers, scheduler, dask_local, client, point_timeout_s,
                           method=todo[0].experiment.solver.method)
        with backend as (submit, n_workers, replace):
            fn = run_batch
            if sweep.ensemble is not None:
                # an ensemble's task is the points of one baseline (or a share of them)
                from functools import partial

                from .ensemble import run_points, tasks
                fn = partial(run_points, sweep.ensemble)
                batches = tasks(todo, n_workers, max_points=batch or 64)
            else:
                size = batch or max(1, min(16, len(todo) // (16 * n_workers)))
                batches = [todo[i:i + size] for i in range(0, len(todo), size)]
            _drain(batches, submit, replace, store, 4 * n_workers, _progress(n_run, progress), fn,
                   n_workers=n_workers, point_timeout_s=point_timeout_s,
                   drops_in_flight=backend.drops_in_flight)
    table = store.table([p.key for p in sweep.points])
    if len(table):
        store.write_table(table)
    return SweepResult(sweep, table, Path(outdir), n_run, len(sweep.points) - n_run,
                       time.perf_counter() - t0)


class SweepStartError(RuntimeError):
    """The sweep's worker processes did not start: nothing was run or recorded."""


def _lost(exc: BaseException) -> bool:
    """A task lost with its worker or its connection -- not an error of its
    points, which are rows of their own (:func:`run_point`)."""
    from concurrent.futures.process import BrokenProcessPool
    return isinstance(exc, (BrokenProcessPool, cf.CancelledError)) or type(exc).__name__ in (
        "KilledWorker", "CommClosedError", "FutureCancelledError", "CancelledError")


@dataclass
class _InFlight:
    batch: list
    retry: bool                 # a point of a lost task, run alone once more
    pool: int                   # the pool (generation) it was submitted to
    since: float | None = None  # when a worker could first have taken it up


def _failed_rows(points, message: str) -> list[dict]:
    return [{"point": p.index, "key": p.key, **_cells(p.values), "status": "error", "message": message}
            for p in points]


def _drain(batches, submit, replace, store: Store, window: int, bar, fn=run_batch, *,
           n_workers: int = 1, point_timeout_s: float | None = POINT_TIMEOUT_S,
           drops_in_flight: bool = True, clock=time.monotonic) -> None:
    """Keep ``window`` batches in flight; journal each as it returns.

    A batch lost with its worker (a crash, not an exception in a point:
    those are rows already) is run again point by point, in a fresh pool
    for local runs, so that only the point that kills its worker is
    recorded as failed.  A batch not back in time is lost too: the tasks
    run first in, first out, so the ``n_workers`` oldest in flight are the
    ones that can be running, and a batch of k points is overdue
    ``k * point_timeout_s`` after it became one of them (None: no bound).
    Overdue, it is cancelled (locally its pool's processes are ended:
    ``drops_in_flight``, and the other batches in flight, innocent, go back
    to the queue as they were) and its points run again alone; a point
    overdue again is recorded as failed.  Any other exception from a task
    (a bug, not a point's failure) stops the sweep, and nothing false is
    journaled."""
    pending: dict[cf.Future, _InFlight] = {}          # in submission order
    queue = [(b, False) for b in reversed(batches)]   # (points, a retry of a lost batch)
    pool = 0

    def new_pool():
        nonlocal submit, pool
        submit = replace()
        pool += 1

    def due(f: _InFlight) -> float:
        return f.since + point_timeout_s * len(f.batch)
    try:
        while queue or pending:
            while queue and len(pending) < window:
                b, retry = queue.pop()
                try:
                    fut = submit(fn, b)
                except Exception as exc:
                    if not _lost(exc):     # a submission error is not a dead worker
                        raise
                    queue.append((b, retry))          # the pool broke since the last look
                    new_pool()
                    continue
                pending[fut] = _InFlight(b, retry, pool)
            now = clock()
            for f in list(pending.values())[:n_workers]:
                if f.since is None:
                    f.since = now
            timeout = None
            if point_timeout_s is not None:
                timeout = max(0.0, min(due(f) for f in pending.values() if f.since is not None) - now)
            finished, _ = cf.wait(pending, timeout=timeout, return_when=cf.FIRST_COMPLETED)
            broken = False
            for fut in finished:
                f = pending.pop(fut)
                try:
                    rows = fut.result()
                except (Exception, cf.CancelledError) as exc:
                    if not _lost(exc):
                        raise
                    broken |= f.pool == pool      # a task of a pool already replaced needs no new one
                    if not f.retry:
                        queue.extend(([p], True) for p in reversed(f.batch))
                        continue
                    rows = _failed_rows(f.batch, "the worker running this point died: "
                                        f"{type(exc).__name__}: {exc}")
                store.write(rows)
                bar.update(len(rows), sum(r["status"] != "success" for r in rows))
            if broken:
                new_pool()
            if point_timeout_s is None:
                continue
            now = clock()
            late = [fut for fut, f in pending.items() if f.since is not None and now >= due(f)]
            for fut in late:
                f = pending.pop(fut)
                fut.cancel()
                if not f.retry:
                    queue.extend(([p], True) for p in reversed(f.batch))
                    continue
                rows = _failed_rows(f.batch, f"timed out: not back within point_timeout_s = "
                                    f"{point_timeout_s:g} s (the bound on a point's time), twice")
                store.write(rows)
                bar.update(len(rows), len(rows))
            if late and drops_in_flight:
                # ending the pool's processes (one may be stuck) loses the other tasks in flight
                queue.extend((f.batch, f.retry) for f in reversed(list(pending.values()))
                             if f.pool == pool)
                for fut in [fut for fut, f in pending.items() if f.pool == pool]:
                    del pending[fut]
                new_pool()
    finally:
        bar.close()


class _Backend:
    """(submit, number of workers, replace) for the chosen back end;
    ``drops_in_flight``: whether ``replace`` loses the tasks in flight."""

    def __init__(self, workers, scheduler, dask_local, client, start_timeout_s=None, method=None):
        self.args = workers, scheduler, dask_local, client
        self.start_timeout_s = start_timeout_s
        self.method = method            # the points' method: the one the fork server warms up
        self._close = []
        self.drops_in_flight = True

    def __enter__(self):
        workers, scheduler, dask_local, client = self.args
        if client is None and (scheduler or dask_local):
            from distributed import Client, LocalCluster
            if scheduler:
                client = Client(scheduler)
            else:
                cluster = LocalCluster(n_workers=dask_local, threads_per_worker=1, processes=True,
                                       dashboard_address=None)
                client = Client(cluster)
                self._close.append(cluster.close)
            self._close.insert(0, client.close)
        if client is not None:
            ex = client.get_executor(pure=False)
            n = max(1, sum(w.get("nthreads", 1) for w in client.scheduler_info()["workers"].values()))
            self.drops_in_flight = False      # Dask reschedules a lost worker's tasks itself
            return ex.submit, n, lambda: ex.submit
        n = workers or os.cpu_count() or 1
        self.pool = _pool(n, self.start_timeout_s, self.method)

        def replace():
            _end(self.pool)
            self.pool = None
            self.pool = _pool(n, self.start_timeout_s, self.method)
            return self.pool.submit
        return self.pool.submit, n, replace

    def __exit__(self, exc_type, *exc):
        if getattr(self, "pool", None) is not None:
            if exc_type is not None:     # Ctrl-C, or an error: do not wait for the batches in flight
                _end(self.pool)
            self.pool.shutdown(wait=True, cancel_futures=True)
        for close in self._close:
            close()


def _end(pool: cf.ProcessPoolExecutor) -> None:
    """End a pool now: its processes too (one may be stuck in compiled code)."""
    for p in list((pool._processes or {}).values()):
        p.terminate()
    pool.shutdown(wait=False, cancel_futures=True)


def _pool(n: int, start_timeout_s: float | None = None, method: str | None = None) -> cf.ProcessPoolExecutor:
    """A pool of ``n`` warm workers, one of them seen running: a pool that
    cannot start (a worker that dies importing, a fork server that does not
    answer) raises :class:`SweepStartError` before any point is submitted,
    so that it is never recorded as the points' failure."""
    from .workers import context, start      # warm workers, forked from a preloaded fork server
    start(method)
    pool = cf.ProcessPoolExecutor(n, mp_context=context(), initializer=_ignore_sigint)
    try:
        pool.submit(os.getpid).result(timeout=start_timeout_s)
    except BaseException as exc:
        _end(pool)
        if isinstance(exc, KeyboardInterrupt):
            raise
        why = (f"none started within {start_timeout_s:g} s" if isinstance(exc, cf.TimeoutError)
               else f"{type(exc).__name__}: {exc}")
        raise SweepStartError(f"the sweep's worker processes did not start ({why}); no point was "
                              "run or recorded") from None
    return pool


def _ignore_sigint() -> None:
    """Ctrl-C reaches the whole process group: the parent stops the sweep
    and ends the workers, which would otherwise each print a traceback."""
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class _progress:
    """A tqdm bar (rate and time left) counting points and failures."""

    def __init__(self, total: int, show: bool):
        self.failed = 0
        self.bar = None
        if show and total:
            from tqdm import tqdm
            self.bar = tqdm(total=total, unit="point", file=sys.stderr, dynamic_ncols=True,
                            smoothing=0.1)

    def update(self, n: int, failed: int) -> None:
        self.failed += failed
        if self.bar is not None:
            if failed:
                self.bar.set_postfix(failed=self.failed)
            self.bar.update(n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
