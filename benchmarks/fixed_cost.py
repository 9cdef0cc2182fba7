"""The fixed cost of a run: what ``triggering.run`` spends outside the integrator.

The spec is rsfmodel's velocity step (experiments/rate-and-state/
rsf-velocity-step.yaml, read by the package's YAML reader) with
``solver.method: dop853`` named, given as a dict -- as a user looping over
specs in a notebook does.  Timed, best of ``--repeat`` round-robin passes
after a warm-up (the machine is shared: the minimum is the cost without
interference):

* ``run(dict)``: the whole ``triggering.run(spec_dict)``;
* ``run(dict), new numbers``: the same with ``material.dc`` a different
  number (same unit) at every call, so that nothing keyed on the values can
  help;
* ``run(loaded)``: ``triggering.run`` of the already loaded Experiment;
* ``load only``: ``from_dict(spec_dict)``, the spec checked into an Experiment;
* ``unit parsing``: the ``units.to_canonical`` calls a first load makes
  (a later load of the same sections asks for none), replayed past a cache
  of whole texts, if there is one (as for new numbers); its share of
  ``run(dict)`` is printed beside it;
* ``integration``: the kernel's own wall time (``summary.solver.wall_time_s``).

With ``--against REV`` the same is measured on the package as it is at git
revision REV (a copy of this checkout's ``triggering/`` with the files that
differ from REV replaced by REV's; files left alone keep their numba cache),
in a separate process, in the same run: the table has both columns.
``--profile`` prints the top of a cProfile of ``run(dict)``; ``--stages``
what each stage of it costs where it runs (the run's time less the run's
with that stage replaced by its first result: caches as cold as in a run).

    python benchmarks/fixed_cost.py --against HEAD     # ~ 20 s with warm kernels
    python benchmarks/fixed_cost.py --against e909ddc --stages > benchmarks/results/fixed_cost.md
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
SPEC = ROOT / "experiments" / "rate-and-state" / "rsf-velocity-step.yaml"
TARGET_MS = 0.25
ROWS = (("run_dict", "run(dict)"), ("run_dict_new", "run(dict), new numbers"),
        ("run_loaded", "run(loaded)"), ("load", "load only"), ("parse", "unit parsing"),
        ("kernel", "integration (kernel)"))


def measure(repeat: int, profile: bool, stages: bool = False) -> dict:
    import triggering
    from triggering.experiment import units
    from triggering.experiment.load import from_dict, read_yaml

    spec = read_yaml(SPEC.read_text(), str(SPEC))[0]
    spec["solver"] = {**spec["solver"], "method": "dop853"}

    calls = []                               # the unit conversions a first load asks for
    real = units.to_canonical
    units.to_canonical = lambda text, unit: calls.append((text, unit)) or real(text, unit)
    try:
        loaded = from_dict(spec)
    finally:
        units.to_canonical = real

    convert = getattr(real, "__wrapped__", real)     # past a cache of whole texts: each text new

    def parse():
        for text, unit in calls:
            convert(text, unit)

    counter = [0]

    def run_new():
        counter[0] += 1
        d = {**spec, "material": {**spec["material"], "dc": f"{10 + counter[0] % 1000 * 1e-9!r} um"}}
        return triggering.run(d)

    kernel = [float("inf")]

    def run_dict():
        r = triggering.run(spec)
        kernel[0] = min(kernel[0], r.summary["solver"]["wall_time_s"])

    timed = {"run_dict": run_dict, "run_dict_new": run_new, "run_loaded": lambda: triggering.run(loaded),
             "load": lambda: from_dict(spec), "parse": parse}
    for f in timed.values():                 # warm-up: kernels loaded, caches filled
        for _ in range(5):
            f()
    best = {k: float("inf") for k in timed}
    for _ in range(repeat):                  # round robin: one slow moment hits all alike
        for k, f in timed.items():
            w = time.perf_counter()
            f()
            best[k] = min(best[k], time.perf_counter() - w)
    best["kernel"] = kernel[0]
    out = {k: v * 1e3 for k, v in best.items()}
    out["n_conversions"] = len(calls)
    if stages:
        out["stages"] = _stages(spec, repeat)
    if profile:
        import cProfile
        import io
        import pstats
        pr = cProfile.Profile()
        pr.enable()
        for _ in range(300):
            triggering.run(spec)
        pr.disable()
        s = io.StringIO()
        pstats.Stats(pr, stream=s).sort_stats("cumulative").print_stats(40)
        out["profile"] = s.getvalue()
    return out


STAGES = ("_as_experiment", "build_schedule", "_sample_times", "_result", "tally", "sampled")


STAGE_LABELS = {"_as_experiment": "load (from_dict)", "build_schedule": "schedule (build_schedule)",
                "_sample_times": "trajectory sample times", "_result": "result (catalog, trajectory, "
                "regime, summary)", "tally": "  of which the catalog (tally)",
                "sampled": "trajectory rows from the log (sampled)"}


def _stages(spec: dict, repeat: int) -> dict:
    """What each stage of ``run(dict)`` costs where it runs, in sequence
    (caches as cold as the stages before leave them): the run's time less
    its time with that stage replaced by its first result (``runner``'s
    function of that name; ``_as_experiment`` is the load)."""
    import triggering
    from triggering import runner

    def best(n):
        b = float("inf")
        for _ in range(n):
            w = time.perf_counter()
            triggering.run(spec)
            b = min(b, time.perf_counter() - w)
        return b

    out = {}
    for name in STAGES:
        orig = getattr(runner, name)
        memo = []

        def once(*a, _orig=orig, _memo=memo, **k):
            if not _memo:
                _memo.append(_orig(*a, **k))
            return _memo[0]

        base = best(repeat)
        setattr(runner, name, once)
        try:
            without = best(repeat)
        finally:
            setattr(runner, name, orig)
        out[name] = (base - without) * 1e3
    return out


def baseline_tree(rev: str, into: Path) -> Path:
    """This checkout's package (with its numba caches and file times) with
    every file that differs from ``rev`` replaced by ``rev``'s."""
    dest = into / "triggering"
    shutil.copytree(ROOT / "triggering", dest, copy_function=shutil.copy2)
    git = ["git", "-C", str(ROOT)]
    changed = subprocess.run(git + ["diff", "--name-only", "--no-renames", rev, "--", "triggering"],
                             check=True, capture_output=True, text=True).stdout.split()
    untracked = subprocess.run(git + ["ls-files", "--others", "--exclude-standard", "--", "triggering"],
                               check=True, capture_output=True, text=True).stdout.split()
    for name in changed + untracked:
        target = into / name
        blob = subprocess.run(git + ["show", f"{rev}:{name}"], capture_output=True)
        if blob.returncode == 0:
            target.write_bytes(blob.stdout)
        elif target.exists():
            target.unlink()                  # not in rev
    return into


def _run_child(root: Path, args) -> dict:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", str(root), "--repeat", str(args.repeat)]
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    out = subprocess.run(cmd, check=True, capture_output=True, text=True, env=env).stdout
    return json.loads(out.strip().splitlines()[-1])


def _commit(rev: str | None = None) -> str:
    """``rev``'s short hash; without it, this checkout's (and whether its
    package has uncommitted edits)."""
    r = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", rev or "HEAD"],
                       capture_output=True, text=True)
    dirty = rev is None and subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--", "triggering"],
                                           capture_output=True, text=True).stdout.strip()
    return r.stdout.strip() + ("+edits" if dirty else "")


def table(cols: dict[str, dict]) -> list[str]:
    names = list(cols)
    lines = ["| ms, best of the passes | " + " | ".join(names) + " |",
             "|---|" + "---:|" * len(names)]
    for key, label in ROWS:
        cells = []
        for n in names:
            c = cols[n]
            cell = f"{c[key]:.3f}"
            if key == "parse":
                cell += f" ({c['parse'] / c['run_dict']:.0%} of run(dict), {c['n_conversions']} conversions)"
            cells.append(cell)
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    here = cols[names[-1]]
    lines.append("")
    lines.append(f"run(dict) {here['run_dict']:.3f} ms against the target {TARGET_MS} ms: "
                 f"{'PASS' if here['run_dict'] <= TARGET_MS else 'FAIL'}; "
                 f"outside the kernel {here['run_dict'] - here['kernel']:.3f} ms")
    if len(names) > 1:
        before = cols[names[0]]
        lines.append(f"run(dict) {before['run_dict'] / here['run_dict']:.1f}x faster, "
                     f"load {before['load'] / here['load']:.1f}x, unit parsing "
                     f"{before['parse'] / here['parse']:.1f}x than {names[0]}")
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=300, help="round-robin passes (best of)")
    ap.add_argument("--against", metavar="REV", help="also measure the package at git revision REV")
    ap.add_argument("--profile", action="store_true", help="print a cProfile of run(dict)")
    ap.add_argument("--stages", action="store_true",
                    help="also the cost of each stage of run(dict) in sequence (this checkout)")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:                            # a measurement of the package under this folder
        sys.path.insert(0, args.child)
        print(json.dumps(measure(args.repeat, False)))
        return 0
    cols = {}
    if args.against:
        with tempfile.TemporaryDirectory(prefix="fixed-cost-") as tmp:
            cols[f"at {_commit(args.against)}"] = _run_child(baseline_tree(args.against, Path(tmp)), args)
    sys.path.insert(0, str(ROOT))
    here = measure(args.repeat, args.profile, args.stages)
    cols[f"this checkout ({_commit()})"] = here
    import platform
    print(f"`python benchmarks/fixed_cost.py{''.join(' ' + a for a in (argv if argv is not None else sys.argv[1:]))}` on "
          f"{platform.node()} (Python {platform.python_version()}), load average "
          f"{os.getloadavg()[0]:.1f}, {time.strftime('%Y-%m-%d %H:%M')}\n")
    print("\n".join(table(cols)))
    if args.stages:
        print("\n| stage of run(dict), this checkout | ms in sequence |\n|---|---:|")
        for name, ms in here["stages"].items():
            print(f"| {STAGE_LABELS.get(name, name)} | {ms:.3f} |")
        print(f"| the kernel call (its wall time) | {here['kernel']:.3f} |")
    if args.profile:
        print("\n" + here["profile"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
