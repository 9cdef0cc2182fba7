"""Ensembles of records (triggering/sweeps/ensemble.py): the sweep spec,
the rows' definitions checked against independent runs and the records
themselves, the journal, and the figure of `triggering report`."""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from conftest import ROOT
from triggering.experiment.load import SpecError
from triggering.sweeps import load_sweep, parse_sweep, run_sweep

DATA = ROOT / "data"
ULN = {"file": str(DATA / "IU.ULN.00.LH1.2015-07-18.mseed"), "seed_id": "IU.ULN.00.LH1",
       "response": str(DATA / "IU.ULN.00.LH1.xml"), "bandpass": [0.01, 0.1], "time_scale": 0.0125}
AKT = {"file": str(DATA / "BO.AKT013..EW.1996-08-11.knet"), "seed_id": "BO.AKT013..EW",
       "units": "acceleration", "bandpass": [0.1, 10], "time_scale": 1.2}

# the slider of experiments/rate-and-state/rsf-stick-slip.yaml (recurrence 310 s), to 1800 s
RSF = f"""\
name: ens
model: rate-and-state
material: {{a: 0.005, b: 0.01, dc: 10 um, v0: 1 um/s, mu0: 0.6, state_law: aging}}
pressure: 10
spring: {{stiffness: 2.5e-3 MPa/um, radiation_damping: 5 MPa*s/m}}
initial: {{velocity: 1 um/s, theta: 20}}
loading:
  - {{velocity: 1 um/s, until_time: 1800}}
events: {{on: 100, off: 2}}
stress:
  - {{kind: waveform, component: shear, file: {AKT['file']}, seed_id: BO.AKT013..EW,
     units: acceleration, bandpass: [0.1, 10], amplitude_peak: 0.1, time_scale: 1.2}}
"""
SMALL = RSF + """\
ensemble: {cycle: 3}
sweep:
  stress.0.amplitude_peak: [0.03, 1.0]
  ensemble.phase: [0.2, 0.8]
"""


# --- the spec ----------------------------------------------------------------

def test_the_examples_load_with_records_resolved_next_to_the_spec():
    for name, n, section in (("records-rsf", 48, "stress"), ("records-stz", 18, "vibration")):
        sw = load_sweep(ROOT / "experiments" / "sweeps" / f"{name}.yaml")
        assert sw.ensemble is not None and sw.ensemble.cycle == 3 and len(sw.points) == n
        files = {getattr(p.experiment, section)[0].file for p in sw.points}
        # relative to experiments/sweeps/, not to the working directory
        assert {f.split("/")[-1] for f in files} == {"IU.ULN.00.LH1.2015-07-18.mseed",
                                                     "BO.AKT013..EW.1996-08-11.knet"}
        assert all(Path(f).resolve().parent == (ROOT / "data").resolve() for f in files)
        # a whole record per value: the K-NET one has no response, the ULN one has its own
        for p in sw.points:
            rec = getattr(p.experiment, section)[0]
            assert (rec.response is None) == rec.file.endswith(".knet")
        from triggering.sweeps.ensemble import tasks
        assert len(tasks(sw.points, 1)) == 1           # one baseline: one task on one worker
        assert len(tasks(sw.points, 2)) == 2           # shared out when the workers are more


def test_a_bad_file_in_a_list_of_records_is_reported_at_its_line():
    text = RSF + """\
ensemble: {cycle: 3}
sweep:
  stress.0.file:
    - %s
    - no-such-record.knet
""" % AKT["file"]
    with pytest.raises(SpecError) as e:
        parse_sweep(text, "bad.yaml", ROOT)
    assert e.value.key == "sweep.stress.0.file"
    assert "no such file: no-such-record.knet" in str(e.value)
    assert e.value.line == text.splitlines().index("    - no-such-record.knet") + 1


def test_a_record_mapping_with_a_bad_key_names_the_axis_and_the_value_line():
    text = RSF + """\
ensemble: {cycle: 3}
sweep:
  stress.0:
    - {file: %s, units: acceleration}
    - {file: %s, units: furlongs}
""" % (AKT["file"], AKT["file"])
    with pytest.raises(SpecError) as e:
        parse_sweep(text, "bad.yaml", ROOT)
    assert e.value.key == "sweep.stress.0" and "furlongs" in str(e.value)
    assert e.value.line == len(text.splitlines())


@pytest.mark.parametrize("tail, key, expected", [
    ("ensemble: {cycle: 3}\nsweep:\n  ensemble.phase: [0.2, 1.5]\n", "sweep.ensemble.phase", "[0, 1)"),
    ("ensemble: {cycle: 0}\nsweep:\n  ensemble.phase: [0.2]\n", "ensemble.cycle", "integer >= 1"),
    ("ensemble: {cycles: 3}\nsweep:\n  ensemble.phase: [0.2]\n", "ensemble.cycles", "unknown key"),
    ("sweep:\n  ensemble.phase: [0.2]\n", "sweep.ensemble.phase", "needs an ensemble: block"),
])
def test_bad_ensemble_options_are_refused_with_their_key(tail, key, expected):
    with pytest.raises(SpecError) as e:
        parse_sweep(RSF + tail, "bad.yaml", ROOT)
    assert e.value.key == key and expected in str(e.value), str(e.value)
    assert e.value.line is not None


def test_an_ensemble_without_records_is_refused():
    text = RSF.split("stress:")[0] + "ensemble: {cycle: 3}\nsweep:\n  pressure: [10, 12]\n"
    with pytest.raises(SpecError) as e:
        parse_sweep(text, "bad.yaml", ROOT)
    assert e.value.key == "ensemble" and "has none" in str(e.value)


# --- the rows against independent runs -------------------------------------------

@pytest.fixture(scope="module")
def small(tmp_path_factory):
    out = tmp_path_factory.mktemp("ens")
    sw = parse_sweep(SMALL, "small.yaml", ROOT)
    # bound here, as the command line's compile notice does: the points must still reach the workers
    assert sw.points[0].experiment.law.name == "rate-and-state"
    return run_sweep(sw, out, workers=2, progress=False)


def _onsets(exp):
    import triggering
    return triggering.run(dataclasses.replace(exp, outputs=("events", "summary"))).events \
        .onset_time_s.to_numpy()


def test_rows_match_independent_runs_and_the_records(small):
    """Every number of a row from its own definition: the baseline and the
    perturbed experiment run from t = 0 on their own, the window from the
    record's stress, the peaks from the record."""
    from triggering.experiment.schedule import build_timeline
    from triggering.experiment.stress import read_velocity_record, record_stress
    from triggering.experiment.waveform import peak_ground_velocity
    from triggering.sweeps.ensemble import baseline_of, forcing, placed

    t = small.table
    assert small.complete and (t["status"] == "success").all() and len(t) == 4
    base = baseline_of(small.sweep.points[0].experiment, "baseline")
    assert base.stress == ()
    ob = _onsets(base)
    T = float(np.mean(np.diff(ob[1:])))
    assert T == pytest.approx(309.709, abs=1e-3)
    rec = read_velocity_record(AKT["file"], "BO.AKT013..EW", None, (0.1, 10.0), "acceleration")
    s_t, s = record_stress(small.sweep.points[0].experiment.stress[0], 0.0)
    e = np.concatenate([[0], np.cumsum(0.5 * (s[1:] ** 2 + s[:-1] ** 2) * np.diff(s_t))])
    t5, t95 = np.interp([0.05 * e[-1], 0.95 * e[-1]], e, s_t)
    assert 20 < t5 < t95 < 70                      # the S waves of the 59 s record, x 1.2
    for p, row in zip(small.sweep.points, t.itertuples()):
        phase, amp = p.values["ensemble.phase"], p.values["stress.0.amplitude_peak"]
        assert row.mechanism == "shear stress" and row.record == "BO.AKT013..EW"
        assert row.pgv_m_s == pytest.approx(peak_ground_velocity(rec.velocity), rel=1e-12)
        assert row.peak_stress_MPa == pytest.approx(amp, rel=1e-12) and math.isnan(row.peak_rho)
        # the strong motion arrives at the phase of the baseline's third cycle
        assert row.arrival_s == pytest.approx(ob[2] + phase * (ob[3] - ob[2]), rel=1e-9)
        assert row.arrival_s - row.record_start_s == pytest.approx(t5, rel=1e-9)
        assert row.strong_motion_end_s - row.record_start_s == pytest.approx(t95, rel=1e-9)
        assert row.arrival_phase == pytest.approx(phase, abs=1e-6)
        # the branched numbers against the point run from t = 0 on its own
        f = forcing(p.experiment, build_timeline(p.experiment))
        op = _onsets(placed(p.experiment, row.record_start_s, f))
        tp = op[op > row.record_start_s][0]
        tb = ob[ob > row.record_start_s][0]
        assert row.baseline_onset_s == pytest.approx(tb, abs=1e-5 * T)
        assert row.perturbed_onset_s == pytest.approx(tp, abs=1e-5 * T)
        assert row.clock_advance_norm == pytest.approx((tb - tp) / T, abs=2e-5)
        assert row.triggered == (tp <= row.record_start_s + t95)
        assert row.baseline_in_window == (tb <= row.record_start_s + t95)
        assert row.lag_s == pytest.approx(row.perturbed_onset_s - row.arrival_s)
    by = t.set_index(["stress.0.amplitude_peak", "ensemble.phase"])
    # 1 MPa (more than the 0.73 MPa stress drop) fails the fault at once, 0.03 MPa does nothing
    for phase in (0.2, 0.8):
        assert by.loc[(1.0, phase), "triggered"] and 0.75 < by.loc[(1.0, phase), "clock_advance_norm"] \
            + phase < 1.0
        assert not by.loc[(0.03, phase), "triggered"]
        assert abs(by.loc[(0.03, phase), "clock_advance_norm"]) < 1e-3
    assert not t["baseline_in_window"].any()


def test_the_command_line_runs_an_ensemble_and_counts_the_triggered(tmp_path, capsys):
    from triggering.cli import main
    spec = tmp_path / "cli.yaml"
    spec.write_text(SMALL.replace("ensemble.phase: [0.2, 0.8]", "ensemble.phase: [0.8]"))
    assert main(["sweep", str(spec), "-o", str(tmp_path / "out"), "-j", "2"]) == 0
    out = capsys.readouterr().out
    assert "ens: 2 of 2 points (2 run now, 0 finished before)" in out
    assert "shear stress: 1 of 2 triggered" in out


def test_a_rerun_runs_nothing_and_a_failed_point_keeps_the_others(small, tmp_path):
    again = run_sweep(small.sweep, small.outdir, workers=1, progress=False)
    assert again.n_run == 0 and again.table.equals(small.table)
    # cycle 1, phase 0: the record would have to start before t = 0 (its strong motion
    # comes 29 s after its first sample, the first slip at 9.6 s)
    text = RSF + "ensemble: {cycle: 1}\nsweep:\n  stress.0.amplitude_peak: [0.03]\n" \
        "  ensemble.phase: [0.0, 0.5]\n"
    res = run_sweep(parse_sweep(text, "f.yaml", ROOT), tmp_path / "f", workers=1, progress=False)
    bad, good = res.table.iloc[0], res.table.iloc[1]
    assert bad.status == "error" and "before the run" in bad.message
    assert good.status == "success" and np.isfinite(good.clock_advance_s)
    assert len(list((tmp_path / "f" / "points").glob("part-*.parquet"))) >= 1
    again = run_sweep(parse_sweep(text, "f.yaml", ROOT), tmp_path / "f", workers=1, progress=False,
                      retry_failed=True)
    assert again.n_run == 1


def test_an_interrupted_ensemble_resumes_with_only_the_missing_points(small, tmp_path):
    """Half the points journaled (as a sweep cut short leaves them): the
    same sweep again runs only the other half, and gives the same rows."""
    half = dataclasses.replace(small.sweep, points=small.sweep.points[:2])
    first = run_sweep(half, tmp_path / "r", workers=1, progress=False)
    assert first.n_run == 2 and len(first.table) == 2
    rest = run_sweep(small.sweep, tmp_path / "r", workers=1, progress=False)
    assert rest.n_run == 2 and rest.n_skipped == 2 and rest.complete
    a, b = rest.table, small.table
    assert list(a["key"]) == list(b["key"]) and list(a["triggered"]) == list(b["triggered"])
    # other tasks pause the baseline at other record starts: the same numbers to the tolerance
    assert np.allclose(a["clock_advance_norm"], b["clock_advance_norm"], atol=1e-5)


def test_an_ensemble_on_a_dask_cluster_survives_a_killed_worker(small, tmp_path):
    """Ensembles run on Dask as sweeps do: a real scheduler and two worker
    processes, one killed (SIGKILL) while it holds a task; its task runs
    again elsewhere and the table is the local run's (issue 19)."""
    import os
    import signal
    import threading
    import time
    distributed = pytest.importorskip("distributed")
    killed = []
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        pids = client.run(os.getpid)          # worker address -> its process

        def kill_a_busy_worker():
            deadline = time.time() + 120
            while time.time() < deadline and not killed:
                busy = [w for w, tasks in client.processing().items() if tasks and w in pids]
                if busy:
                    pid = pids[busy[0]]
                    os.kill(pid, signal.SIGKILL)
                    killed.append(pid)
                time.sleep(0.05)
        killer = threading.Thread(target=kill_a_busy_worker, daemon=True)
        killer.start()
        res = run_sweep(small.sweep, tmp_path, client=client, batch=1, progress=False)
        killer.join()
    assert killed and res.complete and (res.table["status"] == "success").all()
    a, b = res.table, small.table
    assert list(a["key"]) == list(b["key"]) and list(a["triggered"]) == list(b["triggered"])
    assert np.allclose(a["clock_advance_norm"], b["clock_advance_norm"], atol=1e-5)


def test_outputs_run_each_point_to_the_end_with_its_summary(tmp_path):
    """With outputs, a point runs to the end of the loading: its row has a
    plain sweep row's columns, equal to those of the point run on its own."""
    import triggering
    from triggering.experiment.schedule import build_timeline
    from triggering.sweeps.ensemble import forcing, placed

    text = RSF + "outputs: [summary]\nensemble: {cycle: 3, phase: 0.8}\nsweep:\n" \
        "  stress.0.amplitude_peak: [0.3]\n"
    res = run_sweep(parse_sweep(text, "e.yaml", ROOT), tmp_path / "e", workers=1, progress=False)
    row = res.table.iloc[0]
    p = res.sweep.points[0]
    exp = placed(p.experiment, row.record_start_s, forcing(p.experiment, build_timeline(p.experiment)))
    alone = triggering.run(dataclasses.replace(exp, outputs=("events", "summary"))).summary
    assert row.n_events == alone["n_events"] == 6
    assert row.mean_recurrence_s == pytest.approx(alone["mean_recurrence_s"], rel=1e-5)
    assert row.regime == alone["regime"]


def test_vibration_of_the_stz_gouge(tmp_path):
    """The STZ mechanism: peak rho is the spec's rho_peak, the window is rho's."""
    text = f"""\
name: stz
pressure: 50
loading: [{{shear_rate: 240, until_strain: 2}}]
vibration:
  - {{kind: waveform, file: {AKT['file']}, units: acceleration, bandpass: [0.1, 20],
     rho_peak: 1.0e-3, time_scale: 2.9e-6}}
ensemble: {{cycle: 3}}
sweep:
  vibration.0.rho_peak: [2.5e-4, 4.0e-3]
  ensemble.phase: [0.9]
"""
    res = run_sweep(parse_sweep(text, "s.yaml", ROOT), tmp_path / "s", workers=1, progress=False)
    t = res.table
    assert (t["status"] == "success").all() and (t["mechanism"] == "vibration").all()
    assert np.allclose(t["peak_rho"], [2.5e-4, 4.0e-3], rtol=1e-12) and t["peak_stress_MPa"].isna().all()
    # in this model vibration lengthens the cycle unless the gouge is about to fail:
    # the weak record delays the slip by most of a cycle, the strong one triggers it
    weak, strong = t.iloc[0], t.iloc[1]
    assert not weak.triggered and weak.clock_advance_norm < -0.5
    assert strong.triggered and 0 < strong.clock_advance_norm < 0.1


# --- the figure --------------------------------------------------------------

def test_report_of_an_ensemble_draws_probability_and_clock_advance(small):
    from triggering.cli import main
    from triggering.report import triggering_probability

    prob = triggering_probability(small.table, "peak_stress_MPa")
    # two amplitudes: one bin each, 1 MPa triggers at both phases, 0.03 MPa at neither
    assert list(prob["x"]) == pytest.approx([0.03, 1.0])
    assert list(prob["n"]) == [2, 2] and list(prob["triggered"]) == [0, 2]
    assert list(prob["probability"]) == [0.0, 1.0] and list(prob["baseline_probability"]) == [0, 0]
    assert main(["report", str(small.outdir), "-q"]) == 0
    from test_report import check_png
    check_png(small.outdir / "figures" / "ensemble.png", min_width=900)


def test_probability_bins_of_many_values_count_every_point():
    from triggering.report import triggering_probability
    rng = np.random.default_rng(1)
    x = 10 ** rng.uniform(-2, 0, 40)
    t = pd.DataFrame({"status": "success", "mechanism": "shear stress", "peak_stress_MPa": x,
                      "triggered": x > 0.1, "baseline_in_window": False})
    prob = triggering_probability(t, "peak_stress_MPa")
    assert len(prob) == 6 and prob["n"].sum() == 40 and prob["triggered"].sum() == (x > 0.1).sum()
    assert prob["probability"].iloc[0] == 0 and prob["probability"].iloc[-1] == 1
    assert (np.diff(prob["x"]) > 0).all()


# --- the notebook ---------------------------------------------------------

NOTEBOOK = ROOT / "notebooks" / "mechanisms.ipynb"


def test_mechanisms_notebook_is_committed_without_outputs():
    from conftest import assert_committed_without_outputs
    assert_committed_without_outputs(NOTEBOOK)


def test_mechanisms_notebook_runs(tmp_path):
    """Executed as a user would, in a copy of the layout it expects
    (notebooks/ beside data/ and experiments/sweeps/)."""
    import shutil

    import nbformat
    from nbclient import NotebookClient

    (tmp_path / "notebooks").mkdir()
    shutil.copytree(ROOT / "data", tmp_path / "data")
    shutil.copytree(ROOT / "experiments" / "sweeps", tmp_path / "experiments" / "sweeps")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = NotebookClient(nb, kernel_name="python3", timeout=600,
                            resources={"metadata": {"path": str(tmp_path / "notebooks")}})
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    assert len([o for o in outputs if "image/png" in o.get("data", {})]) == 3
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "records-rsf: 48 points (48 run now)" in text and "records-stz: 18 points (18 run now)" in text
    rsf = pd.read_parquet(tmp_path / "results" / "mechanisms" / "records-rsf" / "sweep.parquet")
    stz = pd.read_parquet(tmp_path / "results" / "mechanisms" / "records-stz" / "sweep.parquet")
    # the notebook's claims: 1 MPa of shear triggers at every phase, with the rest of the cycle
    # as clock advance; normal stress of the same peak less often; vibration delays the slip
    # wherever it does not trigger it
    big = rsf[(rsf.mechanism == "shear stress") & (rsf["stress.0.amplitude_peak"] == 1.0)]
    assert big.triggered.all()
    assert np.allclose(big.clock_advance_norm, 1 - big["ensemble.phase"], atol=0.02)
    normal = rsf[(rsf.mechanism == "normal stress") & (rsf["stress.0.amplitude_peak"] == 1.0)]
    assert normal.triggered.sum() < big.triggered.sum()
    assert (rsf[rsf["stress.0.amplitude_peak"] <= 0.1].clock_advance_norm.abs() < 0.02).all()
    assert (stz[~stz.triggered].clock_advance_norm < 0).all()
    assert set(stz[stz.triggered]["vibration.0.rho_peak"]) == {4.0e-3}
    assert (tmp_path / "results" / "mechanisms" / "records-rsf" / "figures" / "ensemble.png").is_file()
