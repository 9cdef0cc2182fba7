"""A newcomer's first minutes: the first run, a later run, a small sweep.

What is measured
----------------
From a fresh ``git clone`` of this checkout's commit (``--commit`` for
another one) into a temporary folder, so that numba's caches are cold, with
that clone's package imported (``PYTHONPATH``, as ``pip install -e .`` in
it would) and Python writing its bytecode caches as it does by default:

a. the first run of the README's first command, ``triggering run
   experiments/paper/fig3-frictional-60MPa.yaml -o OUTDIR``: compiling the
   integrator included (what it prints on stderr meanwhile is shown);
   a2. the same scene with no method named (``auto``, the default), and
   a3. a second law's first run (``experiments/cns/cns-stick-slip.yaml``),
   each with an empty numba cache of its own (``NUMBA_CACHE_DIR``);
b. a later run of the same command in a new process (best and median of
   ``--repeat``);
c. ``triggering sweep experiments/sweeps/small-20.yaml -o OUTDIR -q``: 20
   points in local worker processes, from a new process, into a fresh
   folder each time (best and median of ``--repeat``).

Each time is the wall time of the whole command as a user runs it
(``python -m triggering.cli``).  The machine has 2 cores, shared: the
load average is printed with the table.

Usage::

    python benchmarks/first_run.py                 # ~ 3-5 min

The table is printed and written to ``benchmarks/results/first_run.md``.
"""
from __future__ import annotations

import _checkout  # noqa: F401  (first: this checkout's triggering)
import argparse
import datetime
import os
import platform
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = _checkout.ROOT
COMMAND = ["run", "experiments/paper/fig3-frictional-60MPa.yaml"]      # the README's first command
SWEEP = "experiments/sweeps/small-20.yaml"
TARGETS = {"a": 30.0, "a2": 30.0, "a3": 30.0, "b": 1.5, "c": 3.0}

def clone(commit: str, into: Path) -> Path:
    dest = into / "triggering"
    subprocess.run(["git", "clone", "--quiet", "--no-hardlinks", str(ROOT), str(dest)], check=True)
    subprocess.run(["git", "-C", str(dest), "checkout", "--quiet", "--detach", commit], check=True)
    spec = dest / SWEEP
    if not spec.exists():                   # an older commit: time the same sweep
        spec.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / SWEEP, spec)
    return dest


def env_for(checkout: Path, cache: Path | None = None) -> dict:
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONDONTWRITEBYTECODE", "NUMBA_CACHE_DIR", "NUMBA_DISABLE_JIT")}
    env["PYTHONPATH"] = str(checkout)
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = str(cache)
    return env


def timed(argv: list[str], checkout: Path, *, code: str | None = None,
          cache: Path | None = None) -> tuple[float, float, str]:
    """Wall time of ``python -m triggering.cli ARGV`` (or ``python -c CODE``)
    in ``checkout`` (``cache``: numba's cache folder, default the clone's
    own), the CPU time (user + system) of that process and the processes it
    waited for (a kernel compiled ahead, :mod:`triggering.solvers.ahead`),
    and what it wrote on stderr."""
    cmd = [sys.executable, "-c", code] if code else [sys.executable, "-m", "triggering.cli", *argv]
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run(cmd, cwd=checkout, env=env_for(checkout, cache), capture_output=True, text=True)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed ({p.returncode}):\n{p.stdout}\n{p.stderr}")
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime), p.stderr


def repeat(argv_for, checkout: Path, n: int) -> tuple[list[float], list[float]]:
    walls, cpus = [], []
    for i in range(n):
        wall, cpu, _ = timed(argv_for(i), checkout)
        walls.append(wall)
        cpus.append(cpu)
    return walls, cpus


def machine() -> str:
    cpu = "unknown"
    for line in Path("/proc/cpuinfo").read_text().splitlines() if Path("/proc/cpuinfo").exists() else []:
        if line.startswith("model name"):
            cpu = line.split(":", 1)[1].strip()
            break
    import numba
    import numpy
    return (f"date: {datetime.datetime.now().astimezone().isoformat(timespec='seconds')}; cpu: {cpu} "
            f"({os.cpu_count()} logical CPUs); python: {platform.python_version()}; numpy: "
            f"{numpy.__version__}; numba: {numba.__version__}")


def load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--commit", default="HEAD", help="commit to clone (default: this checkout's HEAD)")
    ap.add_argument("--repeat", type=int, default=5, help="runs of (b) and (c) (default 5)")
    ap.add_argument("--output", default=str(HERE / "results" / "first_run.md"),
                    help="where to write the table (default benchmarks/results/first_run.md)")
    args = ap.parse_args()
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", args.commit],
                            check=True, capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--untracked-files=no"],
                           capture_output=True, text=True).stdout.strip()
    lines = [f"# First run, later runs, a small sweep (git {commit}, a fresh clone)", "",
             "Run: `python benchmarks/first_run.py`.", "", "Machine: " + machine(), ""]
    if dirty and args.commit == "HEAD":
        lines += ["(The checkout has uncommitted changes; the clone measures the commit without them.)", ""]
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench-first-run-") as tmp:
        tmp = Path(tmp)
        co = clone(commit, tmp / "a")
        where = subprocess.run([sys.executable, "-c", "import triggering; print(triggering.__file__)"],
                               cwd=co, env=env_for(co), capture_output=True, text=True).stdout
        assert Path(where.strip()).is_relative_to(co), where       # the clone's package, not another
        load_a = load()
        t_a, c_a, err_a = timed([*COMMAND, "-o", str(tmp / "out-a")], co)
        rows.append(("a", "first run of the README's first command (cold numba cache)", [t_a], [c_a],
                     load_a))
        auto_spec = tmp / "fig3-auto.yaml"      # the same scene, no method named: the default
        auto_spec.write_text((co / COMMAND[1]).read_text().replace("method: rodas, ", ""))
        for key, what, spec in (("a2", "the same with no method named (`auto`), its own empty cache",
                                 str(auto_spec)),
                                ("a3", "a second law's first run (`experiments/cns/cns-stick-slip.yaml`), "
                                 "its own empty cache", "experiments/cns/cns-stick-slip.yaml")):
            ld = load()
            t, c, _ = timed(["run", spec, "-o", str(tmp / f"out-{key}"), "-q"], co,
                            cache=Path(tempfile.mkdtemp(dir=tmp)))
            rows.append((key, what, [t], [c], ld))
        load_b = load()
        t_b = repeat(lambda i: [*COMMAND, "-o", str(tmp / f"out-b{i}"), "-q"], co, args.repeat)
        rows.append(("b", "a later run, new process (`-q`)", *t_b, load_b))
        # untimed: compiles the few functions a vibration adds to the first run's
        timed(["sweep", SWEEP, "-o", str(tmp / "sweep-warm"), "-q"], co)
        load_c = load()
        t_c = repeat(lambda i: ["sweep", SWEEP, "-o", str(tmp / f"sweep-{i}"), "-q"], co, args.repeat)
        rows.append(("c", f"`triggering sweep {SWEEP} -q`: 20 points, local workers", *t_c, load_c))

    lines += ["| | what | wall time (s), each | best | median | target (best) | | CPU s, best | "
              "load avg at start |",
              "|---|---|---|---:|---:|---|---|---:|---|"]
    for key, what, times, cpus, ld in rows:
        target = TARGETS[key]
        best, med = min(times), statistics.median(times)
        lines.append(f"| {key} | {what} | {', '.join(f'{t:.2f}' for t in times)} | {best:.2f} | "
                     f"{med:.2f} | < {target:g} s | {'PASS' if best < target else 'FAIL'} | "
                     f"{min(cpus):.2f} | {ld} |")
    lines += ["", "CPU s: user + system time of the command's process and of the child that "
              "compiles a cold kernel meanwhile on the second core (for the sweep, not its workers); "
              "on two free cores a first run takes about the larger of the two processes' CPU."]
    notice = [ln for ln in err_a.splitlines() if ln.strip()]
    lines += ["", "What (a) printed on stderr before its result:", "", "```",
              *(notice or ["(nothing)"]), "```", ""]
    text = "\n".join(lines)
    print(text)
    Path(args.output).write_text(text)


if __name__ == "__main__":
    main()
