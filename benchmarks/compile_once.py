"""What compiling once costs and saves: a cold first run, and the time per step.

For this checkout and for another revision (``--against``, default the
last commit before the compile-once kernels), each exported with ``git
archive`` into a temporary folder and imported from there:

a. the first run of the README's command (``triggering run
   experiments/paper/fig3-frictional-60MPa.yaml``) in a new process with an
   empty numba cache (``NUMBA_CACHE_DIR``): wall and CPU time, compiling
   included;
b. a first run of a second law (``experiments/cns/cns-stick-slip.yaml``,
   this checkout only: the other revision has no CNS law) with the first
   law's kernel already cached, then with an empty cache;
c. the kernel's time per step (``summary.solver.wall_time_s`` over accepted
   plus rejected steps) of four scenes and methods, best of ``--repeat`` runs
   in one process after a warm-up: the cost of calling a law through its C
   callbacks instead of inlining it.

The machine has 2 cores and is shared: CPU time is the honest figure for
(a) and (b), the best of many runs for (c); the load average is printed.

    python benchmarks/compile_once.py                # ~ 6 min
"""
from __future__ import annotations

import _checkout  # noqa: F401
import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = _checkout.ROOT
FIRST = "experiments/paper/fig3-frictional-60MPa.yaml"
SECOND = "experiments/cns/cns-stick-slip.yaml"
SCENES = [("experiments/paper/fig3-frictional-60MPa.yaml", "rodas"),
          ("experiments/rate-and-state/rsf-stick-slip.yaml", "rodas"),
          ("experiments/rate-and-state/rsf-velocity-step.yaml", "dop853"),
          ("experiments/paper/fig3-frictional-60MPa.yaml", "radau5")]
STEP_CHILD = """
import json, sys, triggering
from triggering.experiment.load import read_yaml, from_dict
out = []
for path, m in json.loads(sys.argv[1]):
    d = read_yaml(open(path).read(), path)[0]
    d.setdefault("solver", {})["method"] = m
    d["outputs"] = ["summary"]
    exp = from_dict(d, path)
    triggering.run(exp)
    best = float("inf")
    for _ in range(int(sys.argv[2])):
        s = triggering.run(exp).summary["solver"]
        best = min(best, s["wall_time_s"] / (s["steps_accepted"] + s["steps_rejected"]))
    out.append(best)
print(json.dumps(out))
"""


def export(rev: str, into: Path) -> Path:
    """The tree of ``rev`` (package, experiments, data) in ``into``."""
    into.mkdir(parents=True)
    tar = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "triggering", "experiments", "data"],
                         check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(into)], input=tar, check=True)
    return into


def timed(cmd, cwd: Path, cache: Path) -> tuple[float, float]:
    """Wall and CPU time (s) of ``cmd`` run in ``cwd`` with numba's cache in ``cache``."""
    env = {**os.environ, "PYTHONPATH": str(cwd), "NUMBA_CACHE_DIR": str(cache)}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=cwd, env=env, check=True, capture_output=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def first_run(tree: Path, spec: str, cache: Path) -> tuple[float, float]:
    return timed([sys.executable, "-m", "triggering.cli", "run", spec, "-o", str(cache / "out"), "-q"],
                 tree, cache)


def per_step(tree: Path, cache: Path, repeat: int) -> list[float]:
    env = {**os.environ, "PYTHONPATH": str(tree), "NUMBA_CACHE_DIR": str(cache)}
    out = subprocess.run([sys.executable, "-c", STEP_CHILD, json.dumps(SCENES), str(repeat)], cwd=tree,
                         env=env, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--against", default="e909ddc", help="the other revision (default: %(default)s)")
    ap.add_argument("--repeat", type=int, default=30)
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        here = export("HEAD", tmp / "here")
        other = export(args.against, tmp / "other")
        load = os.getloadavg()
        a_here = first_run(here, FIRST, tmp / "c1")
        a_other = first_run(other, FIRST, tmp / "c2")
        b_warm = first_run(here, SECOND, tmp / "c1")          # the rodas kernel is cached
        b_cold = first_run(here, SECOND, tmp / "c3")
        steps_here = per_step(here, tmp / "c1", args.repeat)
        steps_other = per_step(other, tmp / "c2", args.repeat)
    rows.append(("a", f"first run of `{FIRST}`, empty cache: wall s", a_here[0], a_other[0]))
    rows.append(("a", "the same: CPU s", a_here[1], a_other[1]))
    rows.append(("b", f"first run of `{SECOND}` (a second law), its kernel cached: CPU s", b_warm[1], None))
    rows.append(("b", "the same, empty cache: CPU s", b_cold[1], None))
    for (path, m), x, y in zip(SCENES, steps_here, steps_other):
        rows.append(("c", f"{Path(path).stem}, {m}: us per step", x * 1e6, y * 1e6))
    print(f"# Compiled once (HEAD against {args.against})\n\nload average at start: "
          f"{' '.join(f'{v:.2f}' for v in load)}\n")
    print(f"| | what | HEAD | {args.against} | ratio |\n|---|---|---:|---:|---:|")
    for key, what, x, y in rows:
        ratio = f"{x / y:.2f}" if y else ""
        print(f"| {key} | {what} | {x:.3f} | {'' if y is None else f'{y:.3f}'} | {ratio} |")


if __name__ == "__main__":
    main()
