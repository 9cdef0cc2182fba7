"""Command line: ``triggering run SPEC.yaml -o OUTDIR``, ``triggering validate SPEC.yaml``,
``triggering report OUTDIR``, ``triggering stats OUTDIR... -o FILE``,
``triggering sweep SPEC.yaml -o OUTDIR``, ``triggering figures -o DIR``.

Exit codes: 0 success; 1 the integration failed (what was computed is
still written, and summary.json says where and why; figures: a run of a
figure failed; sweep: a point failed, the others are finished and
written); 2 invalid spec, or (report) nothing to plot in OUTDIR, or
(figures) a figure asked for with --only is not available.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="triggering", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run one experiment and write its outputs")
    r.add_argument("spec", help="experiment spec (YAML)")
    r.add_argument("-o", "--outdir", help="output folder (default: results/<name>)")
    r.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    v = sub.add_parser("validate", help="check a spec and print it as it would run")
    v.add_argument("spec", nargs="+", help="experiment spec(s) (YAML)")
    rp = sub.add_parser("report", help="PNG figures of a run's output folder (into OUTDIR/figures/)")
    rp.add_argument("outdir", help="output folder of `triggering run`")
    rp.add_argument("--dpi", type=int, default=300, help="resolution of the PNG files (default 300)")
    rp.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    st = sub.add_parser("stats", help="stick-slip statistics of a catalog of run folders")
    st.add_argument("outdirs", nargs="+", help="output folders of `triggering run` (events.csv)")
    st.add_argument("-o", "--output", default="catalog_statistics",
                    help="table to write, as .parquet and .csv (default: catalog_statistics)")
    st.add_argument("--n-boot", type=int, default=2000, help="bootstrap resamples (default 2000)")
    sw = sub.add_parser("sweep", help="run every point of a spec's sweep: block (resumable)")
    sw.add_argument("spec", help="experiment spec with a sweep: block (YAML)")
    sw.add_argument("-o", "--outdir", help="output folder (default: results/<name>); a rerun into "
                    "it skips finished points")
    sw.add_argument("-j", "--workers", type=int, help="local worker processes (default: all cores)")
    sw.add_argument("--scheduler", metavar="ADDRESS", help="run on this Dask scheduler instead")
    sw.add_argument("--dask-local", type=int, metavar="N",
                    help="start a Dask LocalCluster of N worker processes and run on it")
    sw.add_argument("--retry-failed", action="store_true", help="rerun points that failed before")
    sw.add_argument("--batch", type=int, help="points per task (default: automatic)")
    sw.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")
    _figures_parser(sub)
    return p


def _sweep(args) -> int:
    if not (args.scheduler or args.dask_local):
        from .sweeps import workers
        workers.start()          # warms up on the other core while this process reads the spec
    from .experiment.load import SpecError
    from .sweeps import load_sweep, run_sweep

    try:
        sweep = load_sweep(args.spec)
    except SpecError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.scheduler and args.dask_local:
        print("error: give --scheduler or --dask-local, not both", file=sys.stderr)
        return 2
    outdir = Path(args.outdir) if args.outdir else Path("results") / sweep.name
    if not args.quiet and sweep.points:
        _compile_notice_if_cold(sweep.points[0].experiment.solver.method)
    res = run_sweep(sweep, outdir, workers=args.workers, scheduler=args.scheduler,
                    dask_local=args.dask_local, retry_failed=args.retry_failed, batch=args.batch,
                    progress=not args.quiet)
    failed = res.failed
    if not args.quiet:
        counts = res.table["regime"].value_counts(dropna=True) if len(res.table) else {}
        print(f"{sweep.name}: {len(res.table)} of {len(sweep.points)} points ({res.n_run} run now, "
              f"{res.n_skipped} finished before) in {res.wall_time_s:.1f} s; "
              + ", ".join(f"{k}: {v}" for k, v in counts.items()))
        print(f"  wrote {outdir / 'sweep.parquet'} (journal: {outdir / 'points'})")
    for _, row in failed.head(10).iterrows():
        label = ", ".join(f"{k}={row[k]}" for k in sweep.keys)
        print(f"error: point {row['point']} ({label}): {row['status']}: {row['message']}", file=sys.stderr)
    if len(failed):
        print(f"error: {len(failed)} point(s) failed (status != success in sweep.parquet); "
              "`--retry-failed` reruns them", file=sys.stderr)
    return 1 if len(failed) else 0


def _is_sweep(path: str) -> bool:
    try:
        return any(line.startswith("sweep:") for line in Path(path).read_text().splitlines())
    except OSError:
        return False


def _figures_parser(sub) -> None:
    f = sub.add_parser("figures", help="the paper's Figs. 1-8 as PNG files, from experiments/paper/figN.yaml")
    f.add_argument("-o", "--outdir", required=True, help="folder for figN.png")
    f.add_argument("--only", type=int, nargs="+", metavar="N", help="just these figures (default: all available)")
    f.add_argument("--dpi", type=int, default=300, help="resolution of the PNG files (default 300)")
    f.add_argument("--specs", help="folder of the figure specs (default: experiments/paper)")


def _figures(args) -> int:
    from . import figures
    from .experiment.load import SpecError

    wanted = args.only or list(figures.NUMBERS)
    status = 0
    for n in wanted:
        try:
            mod = figures.module(n)
        except ValueError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        if mod is None:
            print(f"fig{n}: skipped: not available yet (no module triggering.figures.fig{n})",
                  file=sys.stderr)
            status = status or (2 if args.only else 0)
            continue
        try:
            path = figures.render(n, args.outdir, spec_dir=args.specs, dpi=args.dpi)
        except SpecError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        except RuntimeError as exc:          # a curve's integration failed
            print(f"error: fig{n}: {exc}", file=sys.stderr)
            return 1
        print(f"wrote {path}: Fig. {n}, {mod.TITLE}")
    return status


def _stats(outdirs: list[str], output: str, n_boot: int) -> int:
    import pandas as pd

    from .analysis.statistics import catalog_statistics, write_table
    catalog = {}
    for d in outdirs:
        f = Path(d) / "events.csv"
        if not f.is_file():
            print(f"error: {d}: no events.csv (expected the output folder of `triggering run`)",
                  file=sys.stderr)
            return 2
        catalog[Path(d).name] = pd.read_csv(f)
    table = catalog_statistics(catalog, n_boot=n_boot)
    written = write_table(table, output)
    cols = ["run", "n_events", "stress_drop_mean", "stress_drop_cv", "recurrence_mean", "recurrence_cv"]
    print(table[cols].to_string(index=False))
    print("wrote " + ", ".join(str(p) for p in written))
    return 0


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.command == "report":
        return _report(Path(args.outdir), args.dpi, args.quiet)
    if args.command == "stats":
        return _stats(args.outdirs, args.output, args.n_boot)
    if args.command == "sweep":
        return _sweep(args)
    if args.command == "figures":
        return _figures(args)
    from .experiment.load import SpecError, load

    if args.command == "validate":
        import yaml
        from .experiment.spec import to_dict
        status = 0
        for spec in args.spec:
            try:
                if _is_sweep(spec):
                    from .sweeps import load_sweep
                    sw = load_sweep(spec)
                    header = (f"# {spec}: valid sweep of {len(sw.points)} points over "
                              f"{', '.join(sw.keys)}; its first point:")
                    exp = sw.points[0].experiment
                else:
                    exp, header = load(spec), f"# {spec}: valid"
            except SpecError as exc:
                print(f"error: {exc}", file=sys.stderr)
                status = 2
                continue
            print(header)
            print(yaml.safe_dump(to_dict(exp), sort_keys=False), end="")
        return status

    try:
        exp = load(args.spec)
    except SpecError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    outdir = Path(args.outdir) if args.outdir else Path("results") / exp.name
    if exp.clock_advance is not None:
        return _clock_advance(exp, outdir, args.quiet)
    from .runner import run

    if not args.quiet:
        _compile_notice_if_cold(exp.solver.method)
    bar = _RunProgress(show=not args.quiet)
    try:
        result = run(exp, progress=bar)
    finally:
        bar.close()
    written = result.write(outdir)
    s = result.summary
    if not result.ok:
        print(f"error: {exp.source}: integration failed: {s['message']}", file=sys.stderr)
    if not args.quiet or not result.ok:
        sv = s["solver"]
        print(f"{exp.name}: {s['status']}, {s['n_events']} slip events to strain {s['final_strain']:.6g}"
              f" ({sv['method']}, rtol {sv['rtol']:g}: {sv['steps_accepted']} steps, "
              f"{sv['wall_time_s'] * 1e3:.1f} ms)")
        if s["n_events"]:
            ev = result.events
            rec = s["mean_recurrence_s"]
            print(f"  mean recurrence {'n/a (one event)' if rec is None else f'{rec:.6g} s'}, mean stress "
                  f"drop {s['mean_stress_drop_MPa']:.4g} MPa, peak stress {ev['peak_stress_MPa'].max():.4g} "
                  f"MPa (all events, the first loading included)")
        print("  wrote " + ", ".join(str(p) for p in written))
    return 0 if result.ok else 1


# measured by benchmarks/first_run.py (benchmarks/results/first_run.md): the
# Rodas kernel alone 1.8-2.2 min, with the Radau5 kernel that warm_up compiles too 3.6-4.5
COMPILE_TIME = "2 to 5 minutes"


def compile_notice(what: str) -> None:
    """Say, before numba compiles ``what``, why the command is silent for a
    while (a callback for code that knows it is about to compile)."""
    print(f"compiling {what} (once: numba caches it; {COMPILE_TIME} on 2 cores, later runs load it "
          "in a second or two) ...", file=sys.stderr, flush=True)


def _compile_notice_if_cold(method: str) -> None:
    """:func:`compile_notice` if numba's cache lacks the kernel a run of
    ``method`` loads."""
    from .jitcache import is_cached
    from .runner import KERNELS
    from .solvers.bound import integrate_stz

    if is_cached(KERNELS.get(method, integrate_stz)) is False:
        compile_notice(f"the {method} integrator")


class _RunProgress:
    """The ``progress`` of :func:`triggering.runner.run`: a tqdm bar on a
    terminal's stderr, opened only once the integration has taken
    ``after_s`` (most runs take milliseconds: a bar would only flicker)."""

    def __init__(self, show: bool, after_s: float = 2.0):
        self.show = show and sys.stderr.isatty()
        self.after_s = after_s
        self.t0 = None
        self.bar = None

    def __call__(self, *, time_s: float, end_time_s: float, strain: float, n_events: int) -> None:
        if not self.show:
            return
        now = time.perf_counter()
        if self.t0 is None:              # the first call: integration starts (compiling is over)
            self.t0 = now
        if self.bar is None:
            if now - self.t0 < self.after_s:
                return
            from tqdm import tqdm
            # initial: the rate and time left count from here, not from t = 0
            self.bar = tqdm(total=end_time_s, initial=time_s, file=sys.stderr, dynamic_ncols=True,
                            bar_format="{l_bar}{bar}| t = {n:.4g} of {total:.4g} s "
                                       "[{elapsed}<{remaining}{postfix}]")
        self.bar.n = min(time_s, end_time_s)
        self.bar.set_postfix_str(f"strain {strain:.4g}, {n_events} events", refresh=False)
        self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _clock_advance(exp, outdir: Path, quiet: bool) -> int:
    from .paired import clock_advance

    if not quiet:
        _compile_notice_if_cold(exp.solver.method)
    try:
        res = clock_advance(exp)
    except ValueError as exc:
        print(f"error: {exp.source}: {exc}", file=sys.stderr)
        return 2
    written = res.write(outdir)
    if not quiet:
        s, first = res.summary, res.table[res.table.event_after == 1]
        print(f"{exp.name}: clock advance of {s['n_points']} pulses in cycle {s['cycle']} "
              f"(cycle {s['cycle_length_s'] * 1e3:.4g} ms; {s['steps_accepted']} steps, "
              f"{s['wall_time_s'] * 1e3:.1f} ms, branched)")
        print(f"  first event after the pulse: clock advance from {first.clock_advance_norm.min():.3g} "
              f"to {first.clock_advance_norm.max():.3g} mean recurrences, "
              f"{int(first.triggered.sum())} of {len(first)} triggered during the pulse")
        print("  wrote " + ", ".join(str(p) for p in written))
    return 0 if res.ok else 1


def _report(outdir: Path, dpi: int, quiet: bool) -> int:
    from .report import ReportError, report

    try:
        written = report(outdir, dpi=dpi)
    except ReportError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if not quiet:
        print("wrote " + ", ".join(str(p) for p in written))
    return 0


def _entry() -> None:
    try:
        status = main()
        # The interpreter's last garbage collections walk every object numba
        # and pandas made (half a second, longer than a run); none of ours
        # needs them: the outputs are written and closed.
        import gc
        gc.freeze()
        sys.exit(status)
    except BrokenPipeError:          # e.g. `triggering run ... | head`
        sys.stderr.close()
        sys.exit(0)


if __name__ == "__main__":
    _entry()
