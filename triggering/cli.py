"""Command line: ``triggering run SPEC.yaml -o OUTDIR``, ``triggering validate SPEC.yaml``,
``triggering report OUTDIR``, ``triggering stats OUTDIR... -o FILE``,
``triggering sweep SPEC.yaml -o OUTDIR``, ``triggering figures -o DIR``,
``triggering figure FIGSPEC.yaml -o DIR``.

Exit codes: 0 success; 1 the integration failed (what was computed is
still written, and summary.json says where and why; figures: a run of a
figure failed; sweep: a point failed, the others are finished and
written); 2 bad input: an invalid spec or option, an output folder that
cannot take the result, (report) nothing to plot in OUTDIR, (figures) a
figure asked for with --only is not available; 130 interrupted (Ctrl-C):
the output folder holds the previous result or the new one, whole.
Every error is one line, ``error: ...``, on stderr.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

MAX_DPI = 2400                 # a 7 in wide figure at 2400 dpi is 17k pixels: enough for print
MAX_WORKERS = 256
MAX_N_BOOT = 100_000


class _Parser(argparse.ArgumentParser):
    """Usage errors on one line, as every other error (exit 2)."""

    def error(self, message):
        self.exit(2, f"error: {self.prog}: {message} (see {self.prog} --help)\n")


def _int_in(lo: int, hi: int):
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"expected an integer from {lo} to {hi}, got {v}")
        return v
    return parse


def _limit_option(p) -> None:
    p.add_argument("--limit", action="append", metavar="NAME=N",
                   help="raise a cap on what a spec may expand to (triggering.experiment.limits), "
                        "e.g. --limit pulses=20000")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="triggering", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run one experiment and write its outputs")
    r.add_argument("spec", help="experiment spec (YAML)")
    r.add_argument("-o", "--outdir", help="output folder (default: results/<name>)")
    r.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    _limit_option(r)
    v = sub.add_parser("validate", help="check a spec and print it as it would run")
    v.add_argument("spec", nargs="+", help="experiment spec(s) (YAML)")
    _limit_option(v)
    rp = sub.add_parser("report", help="PNG figures of a run's output folder (into OUTDIR/figures/)")
    rp.add_argument("outdir", help="output folder of `triggering run`")
    rp.add_argument("--dpi", type=_int_in(1, MAX_DPI), default=300,
                    help="resolution of the PNG files (default 300)")
    rp.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    st = sub.add_parser("stats", help="stick-slip statistics of a catalog of run folders")
    st.add_argument("outdirs", nargs="+", help="output folders of `triggering run` (events.csv)")
    st.add_argument("-o", "--output", default="catalog_statistics",
                    help="table to write, as .parquet and .csv (default: catalog_statistics)")
    st.add_argument("--n-boot", type=_int_in(1, MAX_N_BOOT), default=2000,
                    help="bootstrap resamples (default 2000)")
    sw = sub.add_parser("sweep", help="run every point of a spec's sweep: block (resumable)")
    sw.add_argument("spec", help="experiment spec with a sweep: block (YAML)")
    sw.add_argument("-o", "--outdir", help="output folder (default: results/<name>); a rerun into "
                    "it skips finished points")
    sw.add_argument("-j", "--workers", type=_int_in(1, MAX_WORKERS),
                    help="local worker processes (default: all cores)")
    sw.add_argument("--scheduler", metavar="ADDRESS", help="run on this Dask scheduler instead")
    sw.add_argument("--dask-local", type=_int_in(1, MAX_WORKERS), metavar="N",
                    help="start a Dask LocalCluster of N worker processes and run on it")
    sw.add_argument("--retry-failed", action="store_true", help="rerun points that failed before")
    sw.add_argument("--batch", type=_int_in(1, 1_000_000), help="points per task (default: automatic)")
    sw.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")
    _limit_option(sw)
    _figures_parser(sub)
    return p


def _error(message) -> int:
    print(f"error: {message}", file=sys.stderr)
    return 2


def _limits(args):
    from .experiment.limits import parse_limits
    return parse_limits(getattr(args, "limit", None))


SCHEDULER_TIMEOUT_S = 5


def _sweep(args) -> int:
    if not (args.scheduler or args.dask_local):
        from .sweeps import workers
        workers.start()          # warms up on the other core while this process reads the spec
    from .outdir import check_writable
    from .sweeps import load_sweep, run_sweep

    sweep = load_sweep(args.spec, _limits(args))
    if args.scheduler and args.dask_local:
        return _error("give --scheduler or --dask-local, not both")
    outdir = Path(args.outdir) if args.outdir else Path("results") / sweep.name
    check_writable(outdir)
    if (outdir / "sweep.parquet").exists() and not (outdir / "points").is_dir():
        return _error(f"{outdir}: holds a sweep.parquet but no points/ journal: not the folder of a "
                      "sweep by triggering; choose another output folder")
    client = None
    if args.scheduler:
        try:
            from distributed import Client
        except ImportError:
            return _error("--scheduler needs Dask: pip install -e \".[dask]\"")
        try:
            client = Client(args.scheduler, timeout=SCHEDULER_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            return _error(f"--scheduler {args.scheduler}: cannot reach it within "
                          f"{SCHEDULER_TIMEOUT_S} s ({type(exc).__name__}: {_first_line(exc)})")
    if not args.quiet and sweep.points:
        _compile_notice_if_cold(sweep.points[0].experiment)
    try:
        res = run_sweep(sweep, outdir, workers=args.workers, client=client,
                        dask_local=args.dask_local, retry_failed=args.retry_failed, batch=args.batch,
                        progress=not args.quiet)
    except KeyboardInterrupt:
        print(f"error: interrupted; the finished points are journaled in {outdir / 'points'} and "
              "the same command resumes from them", file=sys.stderr)
        return 130
    finally:
        if client is not None:
            client.close()
    failed = res.failed
    if not args.quiet:
        t = res.table
        counts = t["regime"].value_counts(dropna=True) if "regime" in t else {}
        tally = ", ".join(f"{k}: {v}" for k, v in counts.items())
        if "triggered" in t:            # an ensemble of records
            ok = t[t["status"] == "success"]
            tally = ", ".join(f"{m}: {int(g['triggered'].sum())} of {len(g)} triggered"
                              for m, g in ok.groupby("mechanism")) + (f"; {tally}" if tally else "")
        print(f"{sweep.name}: {len(t)} of {len(sweep.points)} points ({res.n_run} run now, "
              f"{res.n_skipped} finished before) in {res.wall_time_s:.1f} s; " + tally)
        print(f"  wrote {outdir / 'sweep.parquet'} (journal: {outdir / 'points'})")
    for _, row in failed.head(10).iterrows():
        label = ", ".join(f"{k}={row[k]}" for k in sweep.keys)
        print(f"error: point {row['point']} ({label}): {row['status']}: {row['message']}", file=sys.stderr)
    if len(failed):
        print(f"error: {len(failed)} point(s) failed (status != success in sweep.parquet); "
              "`--retry-failed` reruns them", file=sys.stderr)
    return 1 if len(failed) else 0


def _is_sweep(path: str) -> bool:
    """A first look (the loaders check the file properly): a top-level sweep: key."""
    from .experiment.limits import DEFAULT
    try:
        with open(path, "rb") as f:
            head = f.read(DEFAULT.spec_bytes)
    except OSError:
        return False
    return head.startswith(b"sweep:") or b"\nsweep:" in head


def _figures_parser(sub) -> None:
    f = sub.add_parser("figures", help="the paper's Figs. 1-8 as PNG files, from experiments/paper/figN.yaml")
    f.add_argument("-o", "--outdir", required=True, help="folder for figN.png")
    f.add_argument("--only", type=int, nargs="+", metavar="N", help="just these figures (default: all available)")
    f.add_argument("--dpi", type=_int_in(1, MAX_DPI), default=300,
                   help="resolution of the PNG files (default 300)")
    f.add_argument("--specs", help="folder of the figure specs (default: experiments/paper)")
    g = sub.add_parser("figure", help="static against dynamic triggering: clock advance and threshold "
                       "against phase (experiments/triggering/static-dynamic.yaml)")
    g.add_argument("spec", help="figure spec (YAML) with figure: static-dynamic")
    g.add_argument("-o", "--outdir", required=True, help="folder for NAME.png")
    g.add_argument("--dpi", type=_int_in(1, MAX_DPI), default=300,
                   help="resolution of the PNG file (default 300)")


def _figures(args) -> int:
    from . import figures
    from .experiment.load import SpecError
    from .outdir import check_writable

    wanted = args.only or list(figures.NUMBERS)
    check_writable(args.outdir)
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


def _figure(args) -> int:
    from .experiment.load import SpecError
    from .figures import static_dynamic as mod

    try:
        path = mod.render(args.spec, args.outdir, dpi=args.dpi)
    except SpecError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except RuntimeError as exc:          # a clock-advance run failed
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(f"wrote {path}: {mod.TITLE}")
    return 0


def _stats(outdirs: list[str], output: str, n_boot: int) -> int:
    import pandas as pd

    from .analysis.statistics import catalog_statistics, write_table
    from .outdir import check_writable, publish, recover
    out = Path(output)
    out = out.with_suffix("") if out.suffix in (".parquet", ".csv") else out
    names = [out.with_suffix(".parquet").name, out.with_suffix(".csv").name]
    check_writable(out.parent, names)
    catalog = {}
    for d in outdirs:
        f = Path(d) / "events.csv"
        if not f.is_file():
            return _error(f"{d}: no events.csv (expected the output folder of `triggering run`)")
        recover(d)                # a run's commit cut short: finish it before reading
        try:
            ev = pd.read_csv(f)
        except Exception as exc:  # pandas' parser errors have no common base
            return _error(f"{f}: cannot read it: {_first_line(exc)}")
        missing = [c for c in ("stress_drop_MPa", "recurrence_s") if c not in ev.columns]
        if missing:
            return _error(f"{f}: missing column(s) {', '.join(missing)} (expected the events.csv "
                          "of `triggering run`)")
        label = Path(d).name or str(d)
        catalog[label if label not in catalog else str(d)] = ev   # two folders of one name: both kept
    table = catalog_statistics(catalog, n_boot=n_boot)
    with publish(out.parent, f"stats:{out.name}") as st:
        write_table(table, st.file(names[0]).with_suffix(""))
        st.file(names[1])
    cols = ["run", "n_events", "stress_drop_mean", "stress_drop_cv", "recurrence_mean", "recurrence_cv"]
    print(table[cols].to_string(index=False))
    print("wrote " + ", ".join(str(st.final_path(n)) for n in names))
    return 0


def _first_line(exc) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _population(exp, outdir: Path, quiet: bool) -> int:
    """``triggering run`` of a spec with a ``population``: events.csv (the
    merged catalog), rate.csv and summary.json."""
    from .outdir import check_writable
    from .population.run import PopulationResult, run_population
    check_writable(outdir, PopulationResult.OUTPUT_NAMES)
    res = run_population(exp)
    res.write(outdir)
    s = res.summary
    if not quiet or s["failed_faults"]:
        print(f"{exp.name}: {s['size']} faults, {s['n_events']} events, failed: "
              f"{s['failed_faults'] or 'none'} ({s['wall_time_s']:.2f} s)")
    return 1 if s["failed_faults"] else 0


def main(argv: list[str] | None = None) -> int:
    """The command line; bad input (a spec, an option, an output folder) is
    one line on stderr and exit code 2."""
    from .experiment.load import SpecError
    from .outdir import OutputError

    args = _parser().parse_args(argv)
    try:
        return _command(args)
    except (SpecError, OutputError) as exc:
        return _error(exc)
    except ValueError as exc:
        if str(exc).startswith("--limit"):
            return _error(exc)
        raise


def _command(args) -> int:
    if args.command == "report":
        return _report(Path(args.outdir), args.dpi, args.quiet)
    if args.command == "stats":
        return _stats(args.outdirs, args.output, args.n_boot)
    if args.command == "sweep":
        return _sweep(args)
    if args.command == "figures":
        return _figures(args)
    if args.command == "figure":
        return _figure(args)
    from .experiment.load import SpecError, load

    limits = _limits(args)
    if args.command == "validate":
        import yaml
        from .experiment.spec import to_dict
        status = 0
        for spec in args.spec:
            try:
                if _is_sweep(spec):
                    from .sweeps import load_sweep
                    sw = load_sweep(spec, limits)
                    header = (f"# {spec}: valid sweep of {len(sw.points)} points over "
                              f"{', '.join(sw.keys)}; its first point:")
                    exp = sw.points[0].experiment
                else:
                    exp, header = load(spec, limits), f"# {spec}: valid"
            except SpecError as exc:
                print(f"error: {exc}", file=sys.stderr)
                status = 2
                continue
            print(header)
            print(yaml.safe_dump(to_dict(exp), sort_keys=False), end="")
        return status

    exp = load(args.spec, limits)
    outdir = Path(args.outdir) if args.outdir else Path("results") / exp.name
    from .outdir import check_writable
    if exp.clock_advance is not None:
        from .paired import ClockAdvanceResult
        check_writable(outdir, ClockAdvanceResult.OUTPUT_NAMES)     # before the runs
        return _clock_advance(exp, outdir, args.quiet)
    if exp.population is not None:
        return _population(exp, outdir, args.quiet)
    from .results import output_names
    from .runner import run

    check_writable(outdir, output_names(exp.wants("trajectory"), exp.wants("events"),
                                        exp.wants("summary") or exp.wants("regime"),
                                        exp.wants("statistics")))
    if not args.quiet:
        _compile_notice_if_cold(exp)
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
        drive = exp.law.drive
        to = (f"strain {s['final_strain']:.6g}" if drive == "strain"
              else f"load-point displacement {s['final_' + drive]:.6g} m")
        print(f"{exp.name}: {s['status']}, {s['n_events']} slip events to {to}"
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
COMPILE_TIME = "1 to 2 minutes"


def compile_notice(what: str) -> None:
    """Say, before numba compiles ``what``, why the command is silent for a
    while (a callback for code that knows it is about to compile)."""
    print(f"compiling {what} (once: numba caches it; {COMPILE_TIME} on 2 cores, later runs load it "
          "in a second or two) ...", file=sys.stderr, flush=True)


def _compile_notice_if_cold(exp) -> None:
    """:func:`compile_notice` if numba's cache lacks the kernel a run of
    ``exp`` loads (its law and method)."""
    from .jitcache import is_cached
    from .solvers.bound import kernel
    from .solvers.methods import method

    m = method(exp.solver.method)
    if m.compiled and is_cached(kernel(m)) is False:
        compile_notice(f"the {m.integrator} integrator for the {exp.law.name} model")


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
        _compile_notice_if_cold(exp)
    try:
        res = clock_advance(exp)
    except ValueError as exc:
        print(f"error: {exp.source}: {exc}", file=sys.stderr)
        return 2
    written = res.write(outdir)
    if not quiet:
        s, first = res.summary, res.table[res.table.event_after == 1]
        print(f"{exp.name}: clock advance of {s['n_points']} {s['mechanism']} pulses ({s['kind']}) in "
              f"cycle {s['cycle']} (cycle {_duration(s['cycle_length_s'])}; {s['steps_accepted']} steps, "
              f"{s['wall_time_s'] * 1e3:.1f} ms, branched)")
        print(f"  first event after the pulse: clock advance from {first.clock_advance_norm.min():.3g} "
              f"to {first.clock_advance_norm.max():.3g} mean recurrences, "
              f"{int(first.triggered.sum())} of {len(first)} triggered during the pulse")
        if res.threshold is not None:
            th = res.threshold
            found = th[th.status == "success"]
            unit = "" if s["amplitude_unit"] == "rho" else " MPa"
            span = (f"from {found.threshold.abs().min():.4g} to {found.threshold.abs().max():.4g}{unit}"
                    if len(found) else "not found")
            print(f"  triggering threshold at {len(found)} of {len(th)} phases: {span} "
                  f"({s['threshold_runs']} runs)")
        print("  wrote " + ", ".join(str(p) for p in written))
    return 0 if res.ok else 1


def _duration(seconds: float) -> str:
    """A time for a message, in the unit that suits it."""
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("us", 1e-6)):
        if abs(seconds) >= scale or unit == "us":
            return f"{seconds / scale:.4g} {unit}"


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


def _interrupted(exc: BaseException) -> bool:
    """Ctrl-C, also as numba's dispatcher reports it when it arrives inside
    a compiled kernel (a SystemError whose context is the KeyboardInterrupt)."""
    while exc is not None:
        if isinstance(exc, KeyboardInterrupt):
            return True
        exc = exc.__context__
    return False


def _entry() -> None:
    try:
        code = main()
        # The interpreter's last garbage collections walk every object numba
        # and pandas made (half a second, longer than a run); none of ours
        # needs them: the outputs are written and closed.
        import gc
        gc.freeze()
    except BrokenPipeError:          # e.g. `triggering run ... | head`
        sys.stderr.close()
        code = 0
    except (KeyboardInterrupt, SystemError) as exc:
        if not _interrupted(exc):
            raise
        # the output folder holds the previous result or the new one (triggering.outdir)
        print("error: interrupted", file=sys.stderr)
        code = 130
    sys.exit(code)


if __name__ == "__main__":
    _entry()
