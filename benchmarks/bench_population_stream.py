"""The driver's memory when a sharded population is merged: the in-memory
merge (events.csv, the path of populations up to 1e6 faults) against the
streamed one (events.parquet written shard by shard, above 1e6), side by
side on the same shards.

The scene is bench_population_dask.py's (nucleating rate-and-state faults,
a stress step at 1 s, each fault stopped at its first onset, Rodas4 at
rtol 1e-6), ``--size`` faults in shards of ``--shard-size``.  The shards
are computed once on a local Dask cluster of two worker processes (timed
apart).  Then each merge runs in a fresh Python process of its own,
``--repeat`` times, the two interleaved: ``run_sharded`` on an in-process
LocalCluster finds every shard finished, so what it does is the driver's
work without the integration (draw the inputs, read the shards, merge),
and the result's ``write`` (the run folder's files).  Measured there:

- the peak of ``tracemalloc`` (Python and numpy allocations) over the
  merge and the write, and apart from it the peak before the merge (the
  inputs the driver draws, the same in both), in a run of its own (its
  bookkeeping slows the run: the times come from the runs without it);
- pyarrow's own pool's peak (``max_memory``: the Parquet writer's buffers,
  which tracemalloc does not see);
- the growth of the peak resident set (``ru_maxrss``) over the merge and
  the write, from the resident set just before it (all imports done, the
  cluster up);
- the merge and write's wall and CPU time, and the catalog file's size.

The merged catalogs are checked equal (the Parquet read back, sorted by
``event``, against the CSV read back: the CSV's 17 significant digits
round-trip) in the benchmark's own process.

Usage::

    python benchmarks/bench_population_stream.py --size 200000 --shard-size 10000
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))


def _merge(size: int, shard_size: int, outdir: str, stream: bool, dest: str, trace: bool) -> dict:
    """One merge, in this (fresh) process: the numbers of the docstring
    (``trace``: tracemalloc's peak only, its bookkeeping slows the run;
    else the times and the resident set)."""
    import resource
    import tracemalloc

    import distributed
    import pandas  # noqa: F401  what either merge imports, before the resident set is read
    import pyarrow as pa
    import pyarrow.parquet  # noqa: F401
    import scipy.stats  # noqa: F401

    from bench_population_dask import spec
    from triggering.experiment.load import from_dict
    from triggering.population import shards
    from triggering.population import stream as stream_module
    from triggering.population.shards import run_sharded
    exp = from_dict(spec(size), limits=None)
    # the merge's own peak apart from the inputs' (drawn before it): reset where it starts
    phase = {}

    def merge_starts():
        if trace:
            phase["inputs"] = tracemalloc.get_traced_memory()[1]
            tracemalloc.reset_peak()
    in_memory = shards.merge

    def merge(*a, **kw):
        merge_starts()
        return in_memory(*a, **kw)

    class Streamed(stream_module.StreamedPopulation):
        def __init__(self, *a, **kw):
            merge_starts()
            super().__init__(*a, **kw)
    shards.merge, stream_module.StreamedPopulation = merge, Streamed
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        with open("/proc/self/statm") as f:
            rss0 = int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
        if trace:
            tracemalloc.start()
        w, c = time.perf_counter(), time.process_time()
        res = run_sharded(exp, outdir, client, shard_size=shard_size, stream_above=0 if stream else None)
        assert res.timing["shards"]["run_now"] == 0, "the shards were not all there"
        res.write(dest)
        w, c = time.perf_counter() - w, time.process_time() - c
        peak = tracemalloc.get_traced_memory()[1] if trace else None
        tracemalloc.stop()
    maxrss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    name = "events.parquet" if stream else "events.csv"
    return {"tracemalloc_peak": peak, "inputs_peak": phase.get("inputs"), "arrow_peak": pa.default_memory_pool().max_memory(),
            "rss_growth": max(0, maxrss - rss0), "wall": w, "cpu": c,
            "file_bytes": (Path(dest) / name).stat().st_size, "n_events": res.summary["n_events"]}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=int, default=200_000)
    ap.add_argument("--shard-size", type=int, default=10_000)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--one", nargs=5, metavar=("OUTDIR", "STREAM", "DEST", "JSON", "TRACE"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        outdir, stream, dest, out, trace = args.one
        r = _merge(args.size, args.shard_size, outdir, stream == "1", dest, trace == "1")
        Path(out).write_text(json.dumps(r))
        return
    import distributed
    import numpy as np
    import pandas as pd

    from bench_population_dask import spec
    from triggering.experiment.load import from_dict
    from triggering.population.shards import run_sharded
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        t = time.perf_counter()
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                      dashboard_address=None) as cluster, distributed.Client(cluster) as client:
            run_sharded(from_dict(spec(args.size), limits=None), tmp / "run", client, shard_size=args.shard_size,
                        stream_above=0)
        t_shards = time.perf_counter() - t
        rows = {False: [], True: []}
        traced = {}
        for k in range(args.repeat + 1):      # the first of each: tracemalloc's
            for stream in (False, True):
                dest = tmp / f"{'parquet' if stream else 'csv'}-{k}"
                out = tmp / "r.json"
                subprocess.run([sys.executable, __file__, "--size", str(args.size), "--shard-size",
                                str(args.shard_size), "--one", str(tmp / "run"), str(int(stream)), str(dest),
                                str(out), str(int(k == 0))], check=True, stderr=subprocess.DEVNULL)
                r = json.loads(out.read_text())
                if k == 0:
                    traced[stream] = r
                else:
                    rows[stream].append(r)
        a = pd.read_csv(tmp / "csv-1" / "events.csv", float_precision="round_trip")
        b = pd.read_parquet(tmp / "parquet-1" / "events.parquet").sort_values("event").reset_index(drop=True)
        pd.testing.assert_frame_equal(a, b, check_exact=True)
        ra, rb = (pd.read_csv(tmp / f / "rate.csv", float_precision="round_trip") for f in ("csv-1", "parquet-1"))
        pd.testing.assert_frame_equal(ra, rb, check_exact=True)
    n_ev = rows[False][0]["n_events"]
    mb = 1e6

    def best(stream, key):
        return min(r[key] for r in rows[stream])
    lines = [f"{args.size:,} faults in shards of {args.shard_size:,} ({n_ev:,} events), the shards computed "
             f"once ({t_shards:.1f} s wall on 2 worker processes); each merge in a fresh process, interleaved: "
             f"tracemalloc's peak from one run under it, the rest best of {args.repeat} without it",
             "",
             "| merge | tracemalloc peak, merge and write (MB) | the same, inputs before it (MB) | "
             "pyarrow pool peak (MB) | peak RSS growth, all (MB) | wall (s) | CPU (s) | catalog file (MB) |",
             "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for stream, what in ((False, "in memory, events.csv (<= 1e6 faults)"),
                         (True, "streamed, events.parquet (> 1e6 faults)")):
        lines.append(f"| {what} | {traced[stream]['tracemalloc_peak'] / mb:.1f} | "
                     f"{traced[stream]['inputs_peak'] / mb:.1f} | {best(stream, 'arrow_peak') / mb:.1f} "
                     f"| {best(stream, 'rss_growth') / mb:.1f} | {best(stream, 'wall'):.2f} | {best(stream, 'cpu'):.2f} "
                     f"| {rows[stream][0]['file_bytes'] / mb:.1f} |")
    ratio = traced[False]["tracemalloc_peak"] / max(traced[True]["tracemalloc_peak"] + best(True, "arrow_peak"), 1)
    lines += ["", f"- in memory / streamed, merge and write, tracemalloc + pyarrow peaks: {ratio:.1f}x "
              f"({traced[False]['tracemalloc_peak'] / n_ev:.0f} B against "
              f"{(traced[True]['tracemalloc_peak'] + best(True, 'arrow_peak')) / n_ev:.0f} B an event); "
              "before the merge: the inputs the driver draws (and, in memory, every shard read back: "
              "run_sharded reads them before it calls merge); the catalogs equal "
              f"(Parquet sorted by event against the CSV read back, to the bit), rate.csv equal",
              f"- load average {load0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end (2 cores, shared)"]
    text = "\n".join(lines)
    print(text)
    res = ROOT / "benchmarks" / "results" / "bench_population_stream.md"
    tmpf = res.with_suffix(".md.tmp")
    tmpf.write_text("# bench_population_stream\n\n`python benchmarks/bench_population_stream.py --size "
                    f"{args.size} --shard-size {args.shard_size}`\n\n" + text + "\n")
    tmpf.replace(res)


if __name__ == "__main__":
    main()
