"""Command line: ``triggering run SPEC.yaml -o OUTDIR``, ``triggering validate SPEC.yaml``,
``triggering report OUTDIR``, ``triggering stats OUTDIR... -o FILE``,
``triggering stats --catalog FILE [--split T --omori --completeness M]``,
``triggering sweep SPEC.yaml -o OUTDIR``, ``triggering figures -o DIR``,
``triggering figure FIGSPEC.yaml -o DIR``, ``triggering fit SPEC.yaml -o OUTDIR``.

Exit codes: 0 success; 1 the integration failed (what was computed is
still written, and summary.json says where and why; figures: a run of a
figure failed; sweep: a point failed, the others are finished and
written; fit: the optimisation did not converge); 2 bad input: an invalid spec or option, an output folder that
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
    r.add_argument("--scheduler", metavar="ADDRESS", help="a population: run its shards of faults on "
                   "this Dask scheduler ('local': a LocalCluster of one worker per core); resumable")
    r.add_argument("--dask-local", type=_int_in(1, MAX_WORKERS), metavar="N",
                   help="a population: start a Dask LocalCluster of N worker processes and run on it")
    r.add_argument("--shard-size", type=_int_in(1, 10_000_000), metavar="N",
                   help="faults per shard on Dask (default: 4 shards per worker, at most 10000 faults)")
    _limit_option(r)
    v = sub.add_parser("validate", help="check a spec and print it as it would run")
    v.add_argument("spec", nargs="+", help="experiment spec(s) (YAML)")
    _limit_option(v)
    rp = sub.add_parser("report", help="PNG figures of a run's output folder (into OUTDIR/figures/)")
    rp.add_argument("outdir", help="output folder of `triggering run`")
    rp.add_argument("--dpi", type=_int_in(1, MAX_DPI), default=300,
                    help="resolution of the PNG files (default 300)")
    rp.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    st = sub.add_parser("stats", help="stick-slip statistics of a catalog of run folders; with "
                        "--catalog, earthquake-catalog statistics (rate change, Omori-Utsu, b-value)")
    st.add_argument("outdirs", nargs="*", help="output folders of `triggering run` (events.csv)")
    st.add_argument("-o", "--output", help="table to write, as .parquet and .csv (default: "
                    "catalog_statistics; not with --catalog, which prints)")
    st.add_argument("--n-boot", type=_int_in(1, MAX_N_BOOT), default=2000,
                    help="bootstrap resamples (default 2000)")
    st.add_argument("--catalog", metavar="FILE", help="a catalog: CSV (onset_time_s, or time and "
                    "magnitude) or QuakeML (through ObsPy), or a run's events.csv")
    st.add_argument("--origin", metavar="TIME", help="ISO time that is t = 0 of an absolute catalog "
                    "(default: its first event)")
    st.add_argument("--split", metavar="T", help="time of the main shock or step (s after the "
                    "origin, or with units: '10 h'): the rate before against after, and Omori's t = 0")
    st.add_argument("--omori", action="store_true", help="fit Omori-Utsu to the events after --split")
    st.add_argument("--omori-start", metavar="T", default="0",
                    help="start of the fit, after --split (default 0)")
    st.add_argument("--omori-end", metavar="T", help="end of the fit, after --split (default: the "
                    "last event)")
    st.add_argument("--completeness", type=float, metavar="M",
                    help="magnitude of completeness: the b-value of the magnitudes >= M")
    st.add_argument("--bin-width", type=float, default=0.0, metavar="DM",
                    help="magnitude binning of the catalog (Utsu's correction; default 0)")
    st.add_argument("--bins", type=_int_in(1, 100_000), metavar="N",
                    help="print the rate in N time bins after --split (or t = 0), with exact Poisson "
                    "intervals")
    st.add_argument("--log-bins", action="store_true", help="geometric bins (from the first event "
                    "after --split)")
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
    sw.add_argument("--point-timeout", type=_timeout_seconds, metavar="SECONDS", default=None,
                    help="the bound on a point's time: a task not back in time runs again point by "
                    "point, a point late twice is recorded as failed; 0: no bound (default 600)")
    sw.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")
    _limit_option(sw)
    ft = sub.add_parser("fit", help="fit the law of a spec to its laboratory record (the spec's fit: block)")
    ft.add_argument("spec", help="single-fault spec with a fit: block (YAML)")
    ft.add_argument("-o", "--outdir", help="output folder (default: results/<name>-fit)")
    ft.add_argument("--method", choices=("least-squares", "mcmc"),
                    help="override the fit block's method")
    ft.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    _limit_option(ft)
    _figures_parser(sub)
    return p


def _timeout_seconds(text: str) -> float:
    """A time bound in seconds: a number >= 0 (argparse's type)."""
    import math
    try:
        x = float(text)
    except ValueError:
        x = math.nan
    if not (x >= 0 and math.isfinite(x)):
        raise argparse.ArgumentTypeError(f"expected a number of seconds >= 0, got {text!r}")
    return x


def _one_line_warnings() -> None:
    """A warning is one line, `warning: ...`, not Python's source excerpt."""
    import warnings
    warnings.formatwarning = lambda message, category, *a, **k: f"warning: {message}\n"


def _error(message) -> int:
    print(f"error: {message}", file=sys.stderr)
    return 2


def _limits(args):
    from .experiment.limits import parse_limits
    return parse_limits(getattr(args, "limit", None))


SCHEDULER_TIMEOUT_S = 5


def _peek_method(path) -> str | None:
    """``solver.method`` of a spec file as written, before it is validated
    (None if it names none or cannot be read: the loader will say why)."""
    try:
        from .experiment.load import read_yaml
        data, _ = read_yaml(Path(path).read_text(), str(path))
        method = data.get("solver", {}).get("method")
        return method if isinstance(method, str) else None
    except Exception:        # the loader reports a bad spec, with its key
        return None


def _sweep(args) -> int:
    if not (args.scheduler or args.dask_local):
        from .sweeps import workers
        # warms up on the other core (the points' kernel) while this process reads the spec
        workers.start(_peek_method(args.spec))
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
        from .sweeps.execute import POINT_TIMEOUT_S, SweepStartError
        timeout = POINT_TIMEOUT_S if args.point_timeout is None else (args.point_timeout or None)
        res = run_sweep(sweep, outdir, workers=args.workers, client=client,
                        dask_local=args.dask_local, retry_failed=args.retry_failed, batch=args.batch,
                        progress=not args.quiet, point_timeout_s=timeout)
    except SweepStartError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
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
    return _has_top_key(path, "sweep")


def _has_top_key(path: str, key: str) -> bool:
    """A first look (the loaders check the file properly): a top-level ``key:``."""
    from .experiment.limits import DEFAULT
    try:
        with open(path, "rb") as f:
            head = f.read(DEFAULT.spec_bytes)
    except OSError:
        return False
    k = key.encode() + b":"
    return head.startswith(k) or b"\n" + k in head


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


def _fit(args) -> int:
    from .fitting.result import FitResult
    from .fitting.run import fit
    from .fitting.solve import FitError
    from .fitting.spec import load_fit
    from .outdir import check_writable

    fs = load_fit(args.spec, _limits(args))
    outdir = Path(args.outdir) if args.outdir else Path("results") / f"{fs.name}-fit"
    method = args.method or fs.method
    names = ["fit.csv", "fit.json", "best_fit.parquet", "fit.png"]
    check_writable(outdir, names + (["samples.parquet", "corner.png"] if method == "mcmc" else []))
    if not args.quiet:
        _compile_notice_if_cold(fs.experiment)
    wall = time.perf_counter()
    try:
        res: FitResult = fit(fs, method=method)
    except FitError as exc:
        print(f"error: {args.spec}: {exc}", file=sys.stderr)
        return 1
    wall = time.perf_counter() - wall
    written = res.write(outdir)
    if not args.quiet:
        s = res.summary
        fw = s["forward"]
        print(f"{res.name}: {res.method} fit of the {res.model} model "
              f"({s['state_law'] + ' law, ' if s.get('state_law') else ''}{res.n} rows): rms {res.rms:.4g} "
              f"in {wall:.1f} s ({fw['runs']} forward runs, {fw['seconds_per_run'] * 1e3:.2f} ms each)")
        cols = [c for c in res.parameters.columns if c not in ("low", "high")]
        print(res.parameters[cols].to_string(float_format=lambda v: f"{v:.6g}"))
        if "mcmc" in s:
            m = s["mcmc"]
            print(f"  mcmc: {m['walkers']} walkers x {m['steps']} steps ({m['forward_runs']} runs, "
                  f"{m['wall_time_s']:.1f} s), acceptance {m['acceptance_fraction']:.3f}, "
                  f"autocorrelation time up to {max(m['autocorrelation_time'].values()):.3g} steps")
        for w in res.warnings:
            print(f"  warning: {w}")
        print("  wrote " + ", ".join(str(p) for p in written))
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


def _seconds(text: str | None, option: str) -> float | None:
    """A time option: seconds, or a quantity with units ('10 h')."""
    if text is None:
        return None
    from .experiment.units import to_canonical
    try:
        return float(text)
    except ValueError:
        pass
    try:
        return to_canonical(text, "s")
    except ValueError as exc:
        raise ValueError(f"{option}: expected a time in s or with units, got {exc}") from None


def _catalog_stats(args) -> int:
    """``triggering stats --catalog FILE``: print the rate change at
    --split, the Omori-Utsu fit after it and the b-value."""
    from .analysis.catalog import (CatalogError, b_value, omori_fit, rate_change, rate_table,
                                   read_catalog)
    if args.outdirs or args.output:
        return _error("stats --catalog prints the statistics of one catalog: no run folders or -o")
    try:
        split = _seconds(args.split, "--split")
        o_start, o_end = _seconds(args.omori_start, "--omori-start"), _seconds(args.omori_end, "--omori-end")
        cat = read_catalog(args.catalog, origin=args.origin)
        t = cat["onset_time_s"].to_numpy(dtype=float)
        if not len(t):
            return _error(f"{args.catalog}: no events")
        print(f"{args.catalog}: {len(t)} events from t = {t[0]:.6g} s to {t[-1]:.6g} s")
        if split is not None:
            rc = rate_change(t, split, t_start=min(0.0, float(t[0])))
            print(f"  rate change at t = {split:.6g} s: {rc.n_before} events before "
                  f"({rc.rate_before_per_s * 86400:.4g} /day), {rc.n_after} after "
                  f"({rc.rate_after_per_s * 86400:.4g} /day), ratio {rc.rate_ratio:.4g}; beta = "
                  f"{rc.beta:.3f} (Matthews & Reasenberg 1988), p = {rc.p_value:.3g} two-sided, "
                  f"{rc.p_increase:.3g} for an increase (exact Poisson)")
        if args.omori:
            after = t - (split or 0.0)
            end = o_end if o_end is not None else float(after[-1])
            f = omori_fit(after, o_start, end)
            print(f"  Omori-Utsu over [{o_start:.6g}, {end:.6g}] s after t = {split or 0.0:.6g} s, "
                  f"{f.n} events (Ogata 1983): p = {f.p:.4g} +- {f.p_se:.2g}, c = {f.c:.4g} +- "
                  f"{f.c_se:.2g} s, k = {f.k:.4g} +- {f.k_se:.2g} (events/s, t in s)")
        if args.completeness is not None:
            if "magnitude" not in cat.columns:
                return _error(f"{args.catalog}: no magnitude column for the b-value")
            b = b_value(cat["magnitude"], args.completeness, args.bin_width)
            print(f"  b-value of the {b.n} events with M >= {b.completeness:g}: {b.b:.4g} +- "
                  f"{b.b_se:.2g} (Aki 1965, Utsu 1966 binning {b.bin_width:g}; Shi & Bolt 1982 error)")
        if args.bins is not None:
            after = t - (split or 0.0)
            after = after[after > 0] if args.log_bins else after[after >= 0]
            if not len(after):
                return _error(f"{args.catalog}: no events after t = {split or 0.0:g} s to bin")
            tab = rate_table(after, bins=args.bins, log=args.log_bins,
                             t_start=float(after[0]) if args.log_bins else 0.0)
            print(f"  rate in {args.bins} {'geometric ' if args.log_bins else ''}bins after t = "
                  f"{split or 0.0:.6g} s (95 % Garwood intervals):")
            print(tab.to_string(index=False, float_format=lambda v: f"{v:.6g}"))
    except (CatalogError, ValueError) as exc:
        return _error(exc)
    return 0


def _first_line(exc) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _population(exp, outdir: Path, quiet: bool, args=None) -> int:
    """``triggering run`` of a spec with a ``population``: events.csv (the
    merged catalog; above 1e6 faults events.parquet, :mod:`.population.stream`),
    rate.csv, summary.json and spec.yaml; on Dask
    (``--scheduler``, ``--dask-local``) in shards written to OUTDIR/shards
    as they finish, a rerun skipping those it finds."""
    from .outdir import check_writable
    from .population.run import PopulationResult, run_population
    from .population.stream import StreamedPopulation
    check_writable(outdir, {*PopulationResult.OUTPUT_NAMES, *StreamedPopulation.OUTPUT_NAMES})
    dask = args is not None and (args.scheduler or args.dask_local)
    try:
        res = _population_on_dask(exp, outdir, args) if dask else run_population(exp)
    except ValueError as exc:        # a seeded draw out of a parameter's range: the key, one line
        if not str(exc).startswith("population."):
            raise
        return _error(f"{exp.source}: {exc}")
    except _DaskUnavailable as exc:
        return _error(exc)
    except RuntimeError as exc:
        from .population.shards import ShardError
        if not isinstance(exc, ShardError):
            raise
        print(f"error: {exp.source}: a shard failed: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        if not dask:
            raise
        print(f"error: interrupted; the finished shards are in {outdir / 'shards'} and the same "
              "command resumes from them", file=sys.stderr)
        return 130
    res.write(outdir)
    s = res.summary
    if not quiet or s["failed_faults"]:
        sh = s.get("shards")
        where = (f"; {sh['count']} shards of {sh['size']} on {sh['workers']} Dask "
                 f"worker{'s' * (sh['workers'] != 1)}, "
                 f"{sh['run_now']} run now, {sh['finished_before']} finished before" if sh else "")
        print(f"{exp.name}: {s['size']} faults, {s['n_events']} events, failed: "
              f"{s['failed_faults'] or 'none'} ({s['wall_time_s']:.2f} s{where})")
    return 1 if s["failed_faults"] else 0


class _DaskUnavailable(RuntimeError):
    """--scheduler without Dask, or a scheduler that does not answer."""


def _population_on_dask(exp, outdir: Path, args):
    """A population's shards on the Dask cluster the options name."""
    if args.scheduler and args.dask_local:
        raise _DaskUnavailable("give --scheduler or --dask-local, not both")
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise _DaskUnavailable("--scheduler needs Dask: pip install -e \".[dask]\"") from None
    from .population.shards import run_sharded
    cluster = None
    if args.dask_local or args.scheduler == "local":
        import os
        cluster = LocalCluster(n_workers=args.dask_local or os.cpu_count() or 1, threads_per_worker=1,
                               processes=True, dashboard_address=None)
        client = Client(cluster)
    else:
        try:
            client = Client(args.scheduler, timeout=SCHEDULER_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            raise _DaskUnavailable(f"--scheduler {args.scheduler}: cannot reach it within "
                                   f"{SCHEDULER_TIMEOUT_S} s ({type(exc).__name__}: {_first_line(exc)})") from None
    try:
        return run_sharded(exp, outdir, client, shard_size=args.shard_size)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def main(argv: list[str] | None = None) -> int:
    """The command line; bad input (a spec, an option, an output folder) is
    one line on stderr and exit code 2."""
    from .experiment.load import SpecError
    from .outdir import OutputError

    args = _parser().parse_args(argv)
    _one_line_warnings()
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
        if args.catalog is not None:
            return _catalog_stats(args)
        if not args.outdirs:
            return _error("stats: give run folders (OUTDIR ...) or --catalog FILE")
        return _stats(args.outdirs, args.output or "catalog_statistics", args.n_boot)
    if args.command == "sweep":
        return _sweep(args)
    if args.command == "figures":
        return _figures(args)
    if args.command == "figure":
        return _figure(args)
    if args.command == "fit":
        return _fit(args)
    from .experiment.load import SpecError, load

    limits = _limits(args)
    if args.command == "validate":
        import yaml
        from .experiment.spec import to_dict
        status = 0
        for spec in args.spec:
            try:
                if _has_top_key(spec, "fit") and not _is_sweep(spec):
                    from .fitting.spec import load_fit
                    fs = load_fit(spec, limits)
                    print(f"# {spec}: valid fit of {', '.join(fs.keys)} to {fs.record.n} rows of "
                          f"{Path(fs.record.file).name}; the experiment:")
                    print(yaml.safe_dump(to_dict(fs.experiment), sort_keys=False), end="")
                    continue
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
            spec = exp.to_dict() if exp.model == "seismicity-rate" else to_dict(exp)
            print(yaml.safe_dump(spec, sort_keys=False), end="")
        return status

    if _has_top_key(args.spec, "fit"):
        return _error(f"{args.spec}: fit: this spec fits a law to a record; run it with "
                      f"`triggering fit {args.spec}` (or remove its fit: block to run the experiment)")
    exp = load(args.spec, limits)
    if (args.scheduler or args.dask_local or args.shard_size) and getattr(exp, "population", None) is None:
        return _error(f"{args.spec}: --scheduler, --dask-local and --shard-size run a population's "
                      "shards (a spec with population:); a sweep takes them with `triggering sweep`")
    outdir = Path(args.outdir) if args.outdir else Path("results") / exp.name
    from .outdir import check_writable
    if exp.model == "seismicity-rate":
        return _seismicity_rate(exp, outdir, args.quiet)
    if exp.clock_advance is not None:
        from .paired import ClockAdvanceResult
        check_writable(outdir, ClockAdvanceResult.OUTPUT_NAMES)     # before the runs
        return _clock_advance(exp, outdir, args.quiet)
    if exp.population is not None:
        return _population(exp, outdir, args.quiet, args)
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
            import numpy as np      # the catalog's columns: its DataFrame would load pandas
            peaks = result.event_columns["peak_stress_MPa"]
            peaks = peaks[~np.isnan(peaks)]         # as pandas' max skips NaN
            peak = float(peaks.max()) if len(peaks) else float("nan")
            rec = s["mean_recurrence_s"]
            print(f"  mean recurrence {'n/a (one event)' if rec is None else f'{rec:.6g} s'}, mean stress "
                  f"drop {s['mean_stress_drop_MPa']:.4g} MPa, peak stress {peak:.4g} "
                  f"MPa (all events, the first loading included)")
        print("  wrote " + ", ".join(str(p) for p in written))
    return 0 if result.ok else 1


def _seismicity_rate(exp, outdir: Path, quiet: bool) -> int:
    from .outdir import check_writable
    from .seismicity.run import output_names, run_seismicity_rate

    check_writable(outdir, output_names(exp))
    result = run_seismicity_rate(exp)
    written = result.write(outdir)
    s = result.summary
    if not result.ok:
        print(f"error: {exp.source}: {s['message']}", file=sys.stderr)
        return 1
    if not quiet:
        print(f"{exp.name}: {s['status']}, expected count {s['expected_count']:.6g} by t = "
              f"{_span(s['final_time_s'])} (background alone {s['background_count']:.6g}); "
              f"rate ratio at the end {s['final_rate_ratio']:.4g}, peak {s['peak_sampled_rate_ratio']:.4g} "
              f"at t = {_span(s['peak_sampled_rate_ratio_time_s'])} (t_a = "
              f"{_span(s['aftershock_duration_s'])}; {s['integration']['pieces']} pieces, "
              f"{s['wall_time_s'] * 1e3:.1f} ms)")
        print("  wrote " + ", ".join(str(p) for p in written))
    return 0


def _span(seconds: float) -> str:
    """A time of hours to millennia for a message: in s, h, days or years."""
    for unit, scale in (("yr", 365.25 * 86400.0), ("d", 86400.0), ("h", 3600.0)):
        if abs(seconds) >= scale:
            return f"{seconds / scale:.4g} {unit}"
    return f"{seconds:.4g} s"


# measured by benchmarks/first_run.py (benchmarks/results/first_run.md): the
# first run's compilation, the kernel compiled ahead on the second core (20 s
# for Rodas4, 32 s for auto) and the law's callbacks included
COMPILE_TIME = "20-30 s"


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
        compile_notice(f"the {m.integrator} integrator (one for every law) and the {exp.law.name} model")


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
