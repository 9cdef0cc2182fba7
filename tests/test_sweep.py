"""Sweeps: the sweep: block, the journal, resuming, failures, Dask."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from triggering.experiment.load import SpecError, read_yaml
from triggering.experiment.spec import SolverOptions
from triggering.sweeps import load_sweep, parse_sweep, run_sweep
from triggering.sweeps.execute import run_point

ROOT = Path(__file__).resolve().parents[1]

BASE = """\
name: small
pressure: 50
loading: [{shear_rate: 100, until_strain: 12}]
vibration: [{kind: window, rho: 0, start_strain: 0, end_strain: 12}]
solver: {rtol: 1.0e-5}
"""
SMALL = BASE + """\
sweep:
  vibration.0.rho: [0, 5.0e-4]
  loading.0.shear_rate: {log: [30, 3000], n: 3}
  pressure: {lin: [20, 80], n: 3}
"""
# compared numbers: everything but the timing
SAME = ["point", "key", "status", "regime", "regime_certain", "n_events", "cycle_amplitude_MPa",
        "final_strain", "final_mu", "final_chi", "steps"]


def test_axes_are_lists_and_grids_and_products():
    sw = parse_sweep(SMALL, "small.yaml")
    assert sw.keys == ("vibration.0.rho", "loading.0.shear_rate", "pressure")
    assert len(sw.points) == 2 * 3 * 3
    rates = sorted({p.values["loading.0.shear_rate"] for p in sw.points})
    assert np.allclose(rates, [30, 300, 3000])
    assert sorted({p.values["pressure"] for p in sw.points}) == [20, 50, 80]
    p = sw.points[-1]
    assert p.experiment.pressure == 80 and p.experiment.loading[0].rate == pytest.approx(3000)
    assert p.experiment.vibration[0].rho == 5e-4 and p.experiment.vibration[0].chi_tilde == 0.18
    # rho = 0 is no vibration at all: no pulse, no vibration terms
    assert sw.points[0].experiment.vibration == ()
    # the points stop once classified unless the spec says otherwise
    assert p.experiment.stops_when_classified
    assert len({q.key for q in sw.points}) == len(sw.points)


def test_a_list_of_products_is_their_union_without_repeats():
    sw = parse_sweep(BASE + "sweep:\n  - {pressure: [20, 30]}\n  - {pressure: [30, 40]}\n", "u.yaml")
    assert [p.values["pressure"] for p in sw.points] == [20, 30, 40]


@pytest.mark.parametrize("block, key, expected, line", [
    ("sweep:\n  presure: [1, 2]\n", "sweep.presure", "did you mean 'pressure'", 7),
    ("sweep:\n  loading.3.shear_rate: [1, 2]\n", "sweep.loading.3.shear_rate", "index 3", 7),
    ("sweep:\n  pressure: {log: [0, 100], n: 4}\n", "sweep.pressure", "two numbers > 0", 7),
    ("sweep:\n  pressure: {lin: [10, 100]}\n", "sweep.pressure", "{lin: [a, b], n: N}", 7),
    ("sweep:\n  pressure: {lin: [10, 100], n: 0}\n", "sweep.pressure", "integer >= 1", 7),
    ("sweep:\n  pressure: [10, -5]\n", "sweep.pressure", "at the point pressure=-5", 7),
    ("sweep:\n  vibration.0.rho: [1.0e-3, -1]\n", "sweep.vibration.0.rho", ">= 0", 7),
    ("sweep:\n  pressure: []\n", "sweep.pressure", "non-empty", 7),
    ("outputs: [trajectory]\nsweep:\n  pressure: [10]\n", "outputs", "one row per point", 6),
])
def test_bad_sweeps_name_file_line_and_key(block, key, expected, line):
    with pytest.raises(SpecError) as e:
        parse_sweep(BASE + block, "bad.yaml")
    assert e.value.key == key, str(e.value)
    assert expected in str(e.value)
    assert str(e.value).startswith("bad.yaml")
    if line is not None:
        assert e.value.line == line, str(e.value)


def test_an_unknown_key_is_caught_by_the_loader():
    with pytest.raises(SpecError) as e:
        parse_sweep(BASE + "sweep:\n  presure: [1, 2]\n", "bad.yaml")
    assert "unknown key 'presure'" in str(e.value) and "did you mean 'pressure'" in str(e.value)


def test_the_fig8_sweep_is_the_issue_grid():
    sw = load_sweep(ROOT / "experiments" / "paper" / "fig8.yaml")
    assert len(sw.points) == 3 * 40 * 40
    rates = sorted({p.values["loading.0.shear_rate"] for p in sw.points})
    assert rates[0] == pytest.approx(10) and rates[-1] == pytest.approx(1e4)
    assert sorted({p.experiment.vibration[0].chi_tilde for p in sw.points if p.experiment.vibration}) \
        == [0.16, 0.18]


def test_the_held_out_grid_lies_between_the_fig8_nodes():
    """benchmarks/bench_grid.py's grid: 3 x 11 x 13 = 429 points of the
    Fig. 8 plane at the default solver options, every rate a quarter and
    every pressure half a cell of fig8.yaml's log grid away from its nodes."""
    sw = load_sweep(ROOT / "experiments" / "benchmarks" / "stz-grid-429.yaml")
    assert len(sw.points) == 429
    fig8 = read_yaml((ROOT / "experiments" / "paper" / "fig8.yaml").read_text())[0]["sweep"]
    for key, n, offset in (("loading.0.shear_rate", 11, 0.25), ("pressure", 13, 0.5)):
        held_out = np.log10(sorted({p.values[key] for p in sw.points}))
        nodes = np.linspace(*np.log10(fig8[key]["log"]), fig8[key]["n"])
        assert len(held_out) == n
        gap = np.abs(held_out[:, None] - nodes[None, :]).min(axis=1) / (nodes[1] - nodes[0])
        np.testing.assert_allclose(gap, offset, atol=1e-9)
    assert sorted({p.values["vibration.0.rho"] for p in sw.points}) == fig8["vibration.0.rho"]
    default = SolverOptions()
    assert {(p.experiment.solver.method, p.experiment.solver.rtol) for p in sw.points} \
        == {(default.method, default.rtol)}


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    return run_sweep(parse_sweep(SMALL, "small.yaml"), out, workers=2, progress=False)


def test_a_local_sweep_writes_every_point_once(local):
    assert local.complete and local.n_run == 18 and local.n_skipped == 0
    t = pd.read_parquet(local.outdir / "sweep.parquet")
    assert list(t["point"]) == list(range(18))
    assert (t["status"] == "success").all()
    assert set(t["regime"]) <= {"stick-slip", "steady sliding", "decaying oscillation", "irregular"}
    assert "stick-slip" in set(t["regime"]) and "steady sliding" in set(t["regime"])
    journal = pd.concat(pd.read_parquet(f) for f in (local.outdir / "points").glob("part-*.parquet"))
    assert sorted(journal["point"]) == list(range(18))


def test_a_rerun_skips_finished_points(local):
    again = run_sweep(parse_sweep(SMALL, "small.yaml"), local.outdir, workers=1, progress=False)
    assert again.n_run == 0 and again.n_skipped == 18
    pd.testing.assert_frame_equal(again.table[SAME], local.table[SAME])


def test_dask_local_cluster_gives_the_same_table(local, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        res = run_sweep(parse_sweep(SMALL, "small.yaml"), tmp_path, client=client, progress=False)
    assert res.complete and res.n_run == 18
    pd.testing.assert_frame_equal(res.table[SAME], local.table[SAME])


def test_a_failed_point_is_recorded_and_the_others_finish(tmp_path):
    spec = BASE + "sweep:\n  solver.max_steps: [20, 100000]\n  pressure: [40, 60]\n"
    path = tmp_path / "fails.yaml"
    path.write_text(spec)
    proc = subprocess.run([sys.executable, "-m", "triggering.cli", "sweep", str(path), "-o",
                           str(tmp_path / "out"), "-j", "2", "-q"], capture_output=True, text=True)
    assert proc.returncode == 1, proc.stderr
    t = pd.read_parquet(tmp_path / "out" / "sweep.parquet")
    assert len(t) == 4
    bad = t[t["solver.max_steps"] == 20]
    assert (bad["status"] != "success").all() and bad["message"].str.contains("steps").all()
    assert (t[t["solver.max_steps"] == 100000]["status"] == "success").all()
    assert "2 point(s) failed" in proc.stderr and "solver.max_steps=20" in proc.stderr
    # --retry-failed runs just those again
    res = run_sweep(load_sweep(path), tmp_path / "out", workers=1, retry_failed=True, progress=False)
    assert res.n_run == 2 and len(res.table) == 4


def test_a_point_that_raises_is_recorded_with_its_error(monkeypatch):
    import triggering.runner
    sw = parse_sweep(SMALL, "small.yaml")

    def boom(exp):
        raise FloatingPointError("overflow in eq:m_eq")
    monkeypatch.setattr(triggering.runner, "run", boom)
    row = run_point(sw.points[3])
    assert row["status"] == "error" and row["point"] == 3 and row["key"] == sw.points[3].key
    assert "FloatingPointError: overflow in eq:m_eq" in row["message"]
    assert row["pressure"] == sw.points[3].values["pressure"]


def test_a_killed_sweep_restarts_and_ends_with_every_point_once(tmp_path):
    spec = BASE + "sweep:\n  loading.0.shear_rate: {log: [30, 3000], n: 8}\n  pressure: {lin: [20, 80], n: 5}\n"
    path, out = tmp_path / "kill.yaml", tmp_path / "out"
    path.write_text(spec)
    cmd = [sys.executable, "-m", "triggering.cli", "sweep", str(path), "-o", str(out), "-j", "1",
           "--batch", "1", "-q"]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.time() + 120
    while len(list((out / "points").glob("part-*.parquet"))) < 4:
        assert proc.poll() is None, "the sweep ended before it could be killed"
        assert time.time() < deadline
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)         # the CLI and its workers, mid-run
    proc.wait()
    assert not (out / "sweep.parquet").exists()
    before = len(list((out / "points").glob("part-*.parquet")))
    assert 4 <= before < 40
    res = run_sweep(load_sweep(path), out, workers=2, progress=False)
    assert res.complete and res.n_skipped >= before and res.n_run == 40 - res.n_skipped
    journal = pd.concat(pd.read_parquet(f) for f in (out / "points").glob("part-*.parquet"))
    assert sorted(journal["point"]) == list(range(40))       # each point computed once
    assert list(res.table["point"]) == list(range(40))


def test_a_point_that_kills_its_worker_is_isolated_and_recorded(tmp_path):
    """A batch lost with its worker runs again point by point; only the
    point that kills the worker again is recorded as failed."""
    from concurrent.futures import Future
    from concurrent.futures.process import BrokenProcessPool

    from triggering.sweeps.execute import _drain, _progress
    from triggering.sweeps.store import Store

    sw = parse_sweep(SMALL, "small.yaml")
    points = list(sw.points[:6])
    pools = []

    def submit(task, batch):
        f = Future()
        if any(p.index == 2 for p in batch):
            f.set_exception(BrokenProcessPool("a worker died"))
        else:
            f.set_result([{"point": p.index, "key": p.key, "status": "success", "message": ""}
                          for p in batch])
        return f

    def replace():
        pools.append(1)
        return submit
    store = Store(tmp_path)
    _drain([points[:3], points[3:]], submit, replace, store, 2, _progress(6, False))
    rows = store.finished().set_index("point")
    assert sorted(rows.index) == list(range(6))
    assert rows.loc[2, "status"] == "error" and "died" in rows.loc[2, "message"]
    assert (rows.drop(index=2)["status"] == "success").all()
    assert len(pools) == 2          # replaced after the lost batch, and after its lost point


def test_a_journal_part_keeps_the_columns_of_every_row(tmp_path):
    """A batch whose first row is a failed point's (status and message only)
    still journals the results of the rows after it."""
    from triggering.sweeps.store import Store

    st = Store(tmp_path)
    st.write([{"point": 0, "key": "a", "status": "error", "message": "boom"},
              {"point": 1, "key": "b", "status": "success", "message": "", "n_events": 7,
               "regime": "stick-slip"}])
    t = st.table(["a", "b"])
    assert list(t["key"]) == ["a", "b"] and t["n_events"].iloc[1] == 7
    assert t["regime"].iloc[1] == "stick-slip" and pd.isna(t["n_events"].iloc[0])


def test_an_axis_of_mappings_merges_whole_records_into_their_entry():
    """Each value of a mapping axis updates the entry at its key; null
    unsets a key (the K-NET record has no response of the other's)."""
    uln = ROOT / "data" / "IU.ULN.00.LH1.2015-07-18.mseed"
    akt = ROOT / "data" / "BO.AKT013..EW.1996-08-11.knet"
    text = BASE.replace("vibration: [{kind: window, rho: 0, start_strain: 0, end_strain: 12}]\n", f"""\
vibration:
  - {{kind: window, rho: 1.0e-4, start_strain: 0, end_strain: 12}}
  - {{kind: waveform, file: {uln}, response: {ROOT / 'data' / 'IU.ULN.00.LH1.xml'},
     rho_peak: 5.0e-4, start_strain: 1}}
""") + f"""\
sweep:
  vibration.1:
    - {{time_scale: 1.0e-7}}
    - {{file: {akt}, response: null, units: acceleration, time_scale: 1.0e-5}}
  vibration.1.rho_peak: [5.0e-4, 1.0e-3]
"""
    sw = parse_sweep(text, "m.yaml")
    assert len(sw.points) == 4
    recs = [p.experiment.vibration[1] for p in sw.points]
    assert [r.file.endswith(".knet") for r in recs] == [False, False, True, True]
    assert [r.response is None for r in recs] == [False, False, True, True]
    assert [r.time_scale for r in recs] == [1e-7, 1e-7, 1e-5, 1e-5]
    assert [r.rho_peak for r in recs] == [5e-4, 1e-3, 5e-4, 1e-3]
    assert recs[0].start_strain == 1                   # kept from the spec's entry
    assert "BO.AKT013..EW.1996-08-11.knet" in sw.points[2].experiment.name
