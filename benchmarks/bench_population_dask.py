"""A population in shards on a local Dask cluster: 1 worker against 2,
with the one-process run (one thread) as the baseline, side by side.

The scene is bench_population.py's (nucleating rate-and-state faults, a
stress step at 1 s, each fault stopped after its first event, Rodas at rtol
1e-6), ``--size`` faults in shards of ``--shard-size``.  For each cluster
size: a fresh LocalCluster (its start timed apart), one warm-up shard on
every worker (each worker process loads the kernels from numba's cache once),
then the population, best of ``--repeat`` (each into an empty folder).
The merged catalog is checked equal to the one-process run's, to the bit.

Times are wall clock (the workers are other processes) on a shared machine,
the load average printed beside them; speed-ups are ratios to the
one-process run measured in the same invocation.  The CPU column is the
process time of the one-process run, and of the tasks summed (each shard's
schedule, integration and catalog, in its worker): their ratio is the
sharding's cost in work, which a loaded machine does not blur.

Usage::

    python benchmarks/bench_population_dask.py --size 4000 --shard-size 250
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

A, B, DC, V0, MU0 = 0.005, 0.01, 1e-5, 1e-6, 0.6
SIGMA, K, ETA, VLP = 10.0, 1e3, 5.0, 1e-6
T_A = A * SIGMA / (K * VLP)


def spec(size: int) -> dict:
    return dict(
        name="pop-dask", model="rate-and-state", material=dict(a=A, b=B, dc=DC, v0=V0, mu0=MU0),
        pressure=SIGMA, spring=dict(stiffness=K, radiation_damping=ETA),
        loading=[dict(velocity=VLP, until_time=7 * T_A)],
        stress=[dict(kind="step", component="shear", amplitude=2 * A * SIGMA, start_time=1.0)],
        events=dict(on=100.0, off=2), solver=dict(method="rodas", rtol=1e-6),
        population=dict(size=size, seed=1, events_per_slider=1,
                        initial=dict(kind="dieterich", time_to_failure={"uniform": [0, 6 * T_A]})))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=int, default=4000)
    ap.add_argument("--shard-size", type=int, default=250)
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    import distributed
    import pandas as pd

    import triggering
    from triggering.experiment.load import from_dict
    from triggering.population.run import run_population
    from triggering.population.shards import run_sharded, run_shard
    d = spec(args.size)
    triggering.run(from_dict(spec(8)))                     # kernels loaded
    best, cpu1 = float("inf"), float("inf")
    for _ in range(args.repeat):
        t, c = time.perf_counter(), time.process_time()
        one = run_population(from_dict(d), threads=1)
        best, cpu1 = min(best, time.perf_counter() - t), min(cpu1, time.process_time() - c)
    rows = [("one process, 1 thread", "", best, 1.0, cpu1, os.getloadavg()[0])]
    for n in (1, 2):
        t = time.perf_counter()
        with distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                      dashboard_address=None) as cluster, \
                distributed.Client(cluster) as client:
            start = time.perf_counter() - t
            small = from_dict(spec(2))
            from triggering.population.run import build_schedule_for, inputs
            inp = inputs(small, build_schedule_for(small))
            small.__dict__.pop("law", None)
            client.run(lambda: None)
            # one warm-up shard per worker (numba's cache loaded in each process)
            for w in client.scheduler_info()["workers"]:
                client.submit(run_shard, small, inp.Y0, inp.slots, inp.values, workers=[w],
                              pure=False).result()
            wall, kernel = float("inf"), None
            for _ in range(args.repeat):
                with tempfile.TemporaryDirectory() as tmp:
                    t = time.perf_counter()
                    res = run_sharded(from_dict(d), tmp, client, shard_size=args.shard_size)
                    if time.perf_counter() - t < wall:
                        wall, kernel = time.perf_counter() - t, res.timing["tasks_cpu_time_s"]
            pd.testing.assert_frame_equal(res.events, one.events, check_exact=True)
        rows.append((f"Dask LocalCluster, {n} worker{'s' * (n > 1)}", f"{start:.1f}", wall, best / wall,
                     kernel, os.getloadavg()[0]))
    out = [f"{args.size} faults, shards of {args.shard_size} ({-(-args.size // args.shard_size)} tasks); "
           "wall clock, best of " f"{args.repeat}; catalog equal to the one-process run's to the bit", "",
           "| run | cluster start (s) | wall (s) | speed-up | ms/fault | CPU (s; Dask: summed over its tasks) "
           "| load avg (1 min) |", "|---|---:|---:|---:|---:|---:|---:|"]
    for name, start, wall, speed, kernel, load in rows:
        out.append(f"| {name} | {start} | {wall:.2f} | {speed:.2f} | {1e3 * wall / args.size:.3f} | "
                   f"{kernel:.2f} | {load:.1f} |")
    text = "\n".join(out)
    print(text)
    (ROOT / "benchmarks" / "results").mkdir(exist_ok=True)
    (ROOT / "benchmarks" / "results" / "bench_population_dask.md").write_text(text + "\n")


if __name__ == "__main__":
    main()
