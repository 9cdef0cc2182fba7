"""A first run's impression: what a run imports, the compile notice, the
progress hook.  (How long things take is measured by
benchmarks/first_run.py, not here.)"""
from __future__ import annotations

import subprocess
import sys

from conftest import ROOT

HEAVY = ("pandas", "pyarrow", "obspy", "matplotlib", "pint", "tqdm")


def test_a_run_that_writes_nothing_imports_no_heavy_package():
    code = ("import sys, triggering\n"
            "r = triggering.run({'pressure': 50, 'loading': [{'shear_rate': 30, 'until_strain': 3}],"
            " 'outputs': ['regime', 'summary']})\n"
            "assert r.summary['status'] == 'success'\n"
            f"print(sorted(set({HEAVY!r}) & set(sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr


def test_progress_is_told_while_the_kernel_runs_and_changes_nothing():
    """A thread reads the kernel's time reached while it runs (one interval
    here: nothing to pause at); the integration is bit-identical."""
    import triggering
    calls = []
    spec = {"pressure": 60, "loading": [{"shear_rate": 100, "until_strain": 1500}],
            "outputs": ["events", "summary"]}
    plain = triggering.run(spec)
    told = triggering.run(spec, progress=lambda **kw: calls.append(kw))
    times = [c["time_s"] for c in calls]
    assert len(calls) >= 3 and 0.0 < times[1] < times[-1], calls     # during the run, too
    assert times[0] == 0.0 and times[-1] == calls[-1]["end_time_s"] and times == sorted(times)
    assert calls[-1]["n_events"] == plain.summary["n_events"] and calls[-1]["strain"] == 1500.0
    assert told.events.equals(plain.events)
    assert {k: v for k, v in told.summary["solver"].items() if k != "wall_time_s"} == \
        {k: v for k, v in plain.summary["solver"].items() if k != "wall_time_s"}


def test_ctrl_c_stops_a_running_kernel_at_once():
    """SIGINT while the main thread is inside a kernel that would run for
    seconds: the watch thread stops it at its next step."""
    import os
    import signal
    import threading
    import time

    import pytest

    import triggering
    spec = {"pressure": 60, "loading": [{"shear_rate": 100, "until_strain": 1e5}],
            "outputs": ["events", "summary"]}
    # Ctrl-C as in a user's shell: a test worker process (pytest-xdist)
    # ignores SIGINT, which leaves its parent to stop it
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT)).start()
        t0 = time.perf_counter()
        with pytest.raises(KeyboardInterrupt):
            triggering.run(spec, progress=lambda **kw: None)
        assert time.perf_counter() - t0 < 2.0       # the whole run: about a minute
    finally:
        signal.signal(signal.SIGINT, previous)


def test_progress_of_a_run_that_stops_early():
    import triggering
    calls = []
    spec = {"pressure": 60, "loading": [{"shear_rate": 100, "until_strain": 10}], "outputs": ["regime"]}
    r = triggering.run(spec, progress=lambda **kw: calls.append(kw))
    assert r.summary["final_strain"] < 10 and calls[-1]["strain"] <= r.summary["final_strain"]
    assert [c["strain"] for c in calls] == sorted(c["strain"] for c in calls)


def test_the_run_bar_opens_only_on_a_terminal_after_a_while(capsys, monkeypatch):
    from triggering.cli import _RunProgress
    kw = dict(end_time_s=1.0, strain=0.5, n_events=3)
    quiet = _RunProgress(show=True)          # stderr is not a terminal here
    quiet(time_s=0.0, **kw), quiet(time_s=0.5, **kw)
    quiet.close()
    assert quiet.bar is None
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    slow = _RunProgress(show=True, after_s=3600)
    slow(time_s=0.0, **kw), slow(time_s=0.5, **kw)
    assert slow.bar is None                  # a run shorter than after_s shows nothing
    bar = _RunProgress(show=True, after_s=0.0)
    bar(time_s=0.0, **kw), bar(time_s=0.5, **kw)
    bar.close()
    assert "strain 0.5, 3 events" in capsys.readouterr().err
    assert _RunProgress(show=False).show is False


def test_a_cold_kernel_is_announced_before_compiling_unless_quiet(capsys, monkeypatch, tmp_path):
    import triggering.jitcache
    from triggering.cli import main
    monkeypatch.setattr(triggering.jitcache, "is_cached", lambda dispatcher: False)
    spec = str(ROOT / "experiments" / "paper" / "fig3-frictionless-60MPa.yaml")
    assert main(["run", spec, "-o", str(tmp_path / "a")]) == 0
    assert "compiling the rodas integrator" in capsys.readouterr().err
    assert main(["run", spec, "-o", str(tmp_path / "b"), "-q"]) == 0
    assert capsys.readouterr() == ("", "")


def test_is_cached_reads_numba_s_cache_index(tmp_path, monkeypatch):
    import importlib
    from triggering.jitcache import is_cached
    (tmp_path / "jitprobe.py").write_text(
        "from numba import njit\n\n@njit(cache=True)\ndef f(x):\n    return x + 1.0\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    mod = importlib.import_module("jitprobe")
    assert is_cached(mod.f) is False
    mod.f(1.0)
    assert is_cached(mod.f) is True
    assert is_cached(len) is None            # not a numba function: can't tell


def test_local_sweep_workers_start_with_the_kernels_loaded():
    from triggering.sweeps.execute import _pool
    probe = ("(bool(__import__('sys').modules['triggering.solvers.bound'].KERNELS.warm), "
             "'triggering.sweeps.execute' in __import__('sys').modules, "
             "'pandas' in __import__('sys').modules)")
    pool = _pool(1)
    try:
        warm, has_execute, has_pandas = pool.submit(eval, probe).result(timeout=600)
    finally:
        pool.shutdown()
    # forked from the preloaded server: nothing to import or load before a point
    assert warm and has_execute and not has_pandas


def test_steady_sliding_has_amplitude_0_and_no_period_in_strict_json(tmp_path):
    import json

    import triggering
    r = triggering.run({"pressure": 50, "loading": [{"shear_rate": 30, "until_strain": 12}],
                        "outputs": ["regime", "summary"]})
    assert r.summary["regime"] == "steady sliding"
    assert r.summary["cycle_amplitude_MPa"] == 0.0 and r.summary["cycle_period_s"] is None
    r.write(tmp_path)
    def no_nan(name):
        raise AssertionError(f"summary.json holds {name}")
    s = json.loads((tmp_path / "summary.json").read_text(), parse_constant=no_nan)
    assert s["cycle_period_s"] is None


def test_a_run_written_by_the_cli_imports_no_pandas(tmp_path):
    """``triggering run`` writes its Parquet and CSV tables from the run's
    columns (:mod:`triggering.tables`): pyarrow, never pandas."""
    code = ("import sys\nfrom triggering.cli import main\n"
            f"assert main(['run', 'experiments/paper/fig3-frictional-60MPa.yaml', '-o', {str(tmp_path)!r}]) == 0\n"
            f"print(sorted(set({HEAVY!r}) & set(sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert out.stdout.strip().splitlines()[-1] == "['pyarrow']", out.stdout + out.stderr
    assert "peak stress 75.48 MPa" in out.stdout         # the line the catalog's DataFrame gave


def test_the_tables_are_the_files_pandas_writes(tmp_path):
    """A run's event catalog (NaN in its first recurrence, an integer
    column) as CSV byte for byte as pandas' ``to_csv``, and its trajectory
    as a Parquet table equal to pandas' ``to_parquet`` one (less pandas'
    schema metadata), read back by pandas to the same frame; an empty
    catalog too."""
    import pandas as pd
    import pyarrow.parquet as pq

    import triggering
    from triggering.tables import write_csv, write_parquet
    r = triggering.run(ROOT / "experiments" / "paper" / "fig3-frictional-60MPa.yaml")
    events, traj = r.event_columns, r.trajectory_columns
    assert len(events["event"]) == 19 and events["event"].dtype.kind == "i"
    assert pd.isna(events["recurrence_s"][0])
    empty = {k: v[:0] for k, v in events.items()}
    for name, cols in (("events", events), ("empty", empty)):
        write_csv(cols, tmp_path / f"{name}.csv")
        pd.DataFrame(cols).to_csv(tmp_path / f"{name}-pandas.csv", index=False)
        assert (tmp_path / f"{name}.csv").read_bytes() == (tmp_path / f"{name}-pandas.csv").read_bytes()
    nan = {**traj, "mu": traj["mu"].copy()}
    nan["mu"][3] = float("nan")                       # pandas writes NaN as a null
    for name, cols in (("trajectory", traj), ("nan", nan)):
        write_parquet(cols, tmp_path / f"{name}.parquet")
        pd.DataFrame(cols).to_parquet(tmp_path / f"{name}-pandas.parquet", index=False)
        ours, theirs = (pq.read_table(tmp_path / f"{name}{s}.parquet") for s in ("", "-pandas"))
        assert ours.equals(theirs.replace_schema_metadata(None))
        pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / f"{name}.parquet"), pd.DataFrame(cols),
                                      check_exact=True)


def test_the_kernel_compiled_ahead_is_the_one_a_run_calls():
    """:mod:`triggering.solvers.ahead` compiles a kernel for
    :func:`~triggering.solvers.bound.kernel_signature`, with no run at hand;
    a run must call it with that signature and no other (else the child's
    work is lost and the run compiles again), as must the catalog pass
    compiled meanwhile."""
    import triggering
    from triggering.analysis.events import compile_catalog_pass
    from triggering.analysis.scan import scan
    from triggering.solvers.bound import KERNELS, kernel_signature
    from triggering.solvers.methods import METHODS

    for name in ("rodas", "auto"):
        triggering.run({"pressure": 60, "loading": [{"shear_rate": 100, "until_strain": 0.5}],
                        "solver": {"method": name}, "outputs": ["events", "summary"]})
        assert KERNELS.dispatcher(METHODS[name]).signatures == [kernel_signature(METHODS[name])]
    compile_catalog_pass()
    assert len(scan.signatures) == 1


def test_a_child_compiling_ahead_finds_a_cached_kernel_and_leaves_it(monkeypatch):
    """The child's second look under its lock: a kernel cached meanwhile
    (by another process) is not compiled again; and no child is started
    for a cached kernel, or when switched off."""
    import glob
    import os

    import triggering
    from triggering.solvers import ahead
    from triggering.solvers.bound import KERNELS
    from triggering.solvers.methods import METHODS

    m = METHODS["rodas"]
    triggering.run({"pressure": 60, "loading": [{"shear_rate": 100, "until_strain": 0.5}],
                    "solver": {"method": "rodas"}, "outputs": ["summary"]})
    d = KERNELS.dispatcher(m)
    index = glob.glob(os.path.join(d._cache._cache_path, f"*{d.__qualname__}-*.nbi"))
    stamps = {p: os.stat(p).st_mtime_ns for p in index}
    # its stdin a pipe held open, as its parent holds it (at EOF the child ends: orphaned)
    child = subprocess.Popen([sys.executable, "-P", "-m", "triggering.solvers.ahead", "kernel", "rodas"],
                             cwd=ROOT, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    rc = child.wait(timeout=120)
    child.stdin.close()
    err = child.stderr.read()
    assert rc == 0 and not err, err
    assert stamps and {p: os.stat(p).st_mtime_ns for p in index} == stamps
    assert ahead.start("kernel", m) is None                # cached: nothing to do
    monkeypatch.setenv(ahead.ENV_SWITCH, "0")
    assert not ahead.wanted()


def test_the_population_kernel_compiled_ahead_is_the_one_a_population_calls():
    """As for a single run's kernel: a population calls its kernel and its
    catalog pass with the signatures compiled ahead, and no other."""
    from triggering.analysis.scan import scan_population
    from triggering.experiment.load import load
    from triggering.population.kernel import _dispatcher, population_signature
    from triggering.population.run import compile_catalog_pass, run_population
    from triggering.solvers.methods import METHODS

    exp = load(ROOT / "experiments" / "population" / "step-magnitudes.yaml")
    m = METHODS[exp.solver.method]
    run_population(exp)
    assert _dispatcher(m).signatures == [population_signature(m)]
    compile_catalog_pass()
    assert len(scan_population.signatures) == 1
