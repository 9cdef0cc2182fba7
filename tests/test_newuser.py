"""What a new user trips on (issue 19): scripts that sweep without a
``__main__`` guard, sweeps that must not hang, specs that must run again
as written, one API shape, honest labels and messages."""
from __future__ import annotations

import functools
import os
import subprocess
import sys
import textwrap
from concurrent.futures import Future
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

SWEEP = {"name": "plain", "pressure": 50, "loading": [{"shear_rate": 100, "until_strain": 2}],
         "outputs": ["regime", "summary"], "sweep": {"pressure": [40, 60, 80]}}


def _script(tmp_path, body: str) -> subprocess.CompletedProcess:
    path = tmp_path / "plain_script.py"
    path.write_text(textwrap.dedent(body))
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, str(path), str(tmp_path / "out")], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=600)


# --- sweeps from a plain script ---------------------------------------------

def test_a_plain_script_sweeps_once_without_a_main_guard(tmp_path):
    """Before: every worker re-ran the script (its prints, its sweep), the
    points were recorded as BrokenProcessPool errors, exit 0.  After: the
    workers do not import __main__; the top level runs once."""
    proc = _script(tmp_path, f"""\
        import sys
        import triggering
        print("top level ran", flush=True)
        res = triggering.sweep({SWEEP!r}, sys.argv[1], workers=2, progress=False)
        print("statuses", sorted(set(res.table.status)), len(res.table))
        """)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.count("top level ran") == 1, proc.stdout
    assert "statuses ['success'] 3" in proc.stdout
    assert "Traceback" not in proc.stderr, proc.stderr


def test_workers_that_cannot_start_are_one_error_and_nothing_journaled(tmp_path):
    """Where workers must import __main__ (spawn, as on Windows), a top-level
    sweep stops there; the parent says so once and journals nothing (before:
    every point was recorded as failed and a rerun skipped them)."""
    proc = _script(tmp_path, f"""\
        import multiprocessing, sys
        import triggering
        import triggering.sweeps.workers as w
        w.context = lambda: multiprocessing.get_context("spawn")     # no fork server
        from triggering.sweeps.execute import SweepStartError
        try:
            triggering.sweep({SWEEP!r}, sys.argv[1], workers=2, progress=False)
        except SweepStartError as exc:          # in the parent; a worker ends with its own error
            print("raised", type(exc).__name__, exc)
        """)
    assert proc.returncode == 0, proc.stderr
    parent = [ln for ln in proc.stdout.splitlines() if ln.startswith("raised")]
    assert len(parent) == 1 and "SweepStartError" in parent[0] and "no point was run" in parent[0], \
        proc.stdout
    assert not list((tmp_path / "out").glob("points/part-*"))
    assert "__name__" in proc.stderr          # the worker's own reason


# --- sweeps never hang --------------------------------------------------------

def _points(n):
    from triggering.sweeps import sweep_from_dict
    return list(sweep_from_dict({**SWEEP, "sweep": {"pressure": [10 + i for i in range(n)]}}).points)


def _ok(batch):
    return [{"point": p.index, "key": p.key, "status": "success", "message": ""} for p in batch]


def _drain_with(tmp_path, submit, points, **kw):
    from triggering.sweeps.execute import _drain, _progress
    from triggering.sweeps.store import Store
    pools = []

    def replace():
        pools.append(1)
        return submit
    store = Store(tmp_path)
    _drain([points[:2], points[2:]], submit, replace, store, 4, _progress(len(points), False), **kw)
    return store.finished().set_index("point"), len(pools)


def test_a_future_that_never_comes_back_is_retried_then_recorded(tmp_path):
    """Before: _drain waited forever on a lost future.  After: a task not
    back within its bound runs again point by point; a point late twice is
    recorded as timed out; the others finish."""
    points = _points(4)

    def submit(task, batch):
        f = Future()
        if not any(p.index == 1 for p in batch):
            f.set_result(_ok(batch))
        return f                 # point 1's task never returns
    rows, pools = _drain_with(tmp_path, submit, points, n_workers=2, point_timeout_s=0.05)
    assert sorted(rows.index) == [0, 1, 2, 3]
    assert rows.loc[1, "status"] == "error" and "timed out" in rows.loc[1, "message"]
    assert "point_timeout_s = 0.05 s" in rows.loc[1, "message"]
    assert (rows.drop(index=1)["status"] == "success").all()
    assert pools == 2            # local: the pool ended after each time out (a stuck worker)


def test_a_lost_future_that_comes_back_on_retry_is_a_success(tmp_path):
    points = _points(4)
    seen = set()

    def submit(task, batch):
        f = Future()
        if any(p.index == 3 for p in batch) and 3 not in seen:
            seen.add(3)
            return f             # lost once
        f.set_result(_ok(batch))
        return f
    rows, pools = _drain_with(tmp_path, submit, points, n_workers=1, point_timeout_s=0.05,
                              drops_in_flight=False)
    assert (rows["status"] == "success").all() and sorted(rows.index) == [0, 1, 2, 3]
    assert pools == 0            # Dask: nothing to restart


def test_an_error_of_the_task_itself_is_raised_not_recorded(tmp_path):
    """A task that fails for another reason than a lost worker (a bug, a
    pickling error) stops the sweep; before, it counted as a dead worker and
    its points were recorded as failed."""
    points = _points(4)

    def submit(task, batch):
        f = Future()
        f.set_exception(TypeError("cannot pickle 'generator' object"))
        return f
    with pytest.raises(TypeError, match="pickle"):
        _drain_with(tmp_path, submit, points)
    from triggering.sweeps.store import Store
    assert len(Store(tmp_path).finished()) == 0


def test_a_pool_broken_at_submission_is_replaced(tmp_path):
    points = _points(4)
    state = {"broken": True}

    def submit(task, batch):
        if state.pop("broken", False):
            raise BrokenProcessPool("a worker died since the last look")
        f = Future()
        f.set_result(_ok(batch))
        return f
    rows, pools = _drain_with(tmp_path, submit, points)
    assert (rows["status"] == "success").all() and len(rows) == 4 and pools == 1


def test_the_point_timeout_is_an_option_of_the_cli():
    from triggering.cli import _parser
    args = _parser().parse_args(["sweep", "x.yaml", "--point-timeout", "30"])
    assert args.point_timeout == 30.0
    with pytest.raises(SystemExit):
        _parser().parse_args(["sweep", "x.yaml", "--point-timeout", "-1"])


# --- round trips: a written spec runs again to the same result -------------------

SPECS = sorted(p for p in (ROOT / "experiments").rglob("*.yaml") if "\nfigure:" not in "\n" + p.read_text())


@functools.lru_cache(maxsize=1)
def _shipped():
    """(file, experiment) of every shipped experiment (a sweep's first
    points), and the implausible-value warnings loading them gave: loaded
    once (the records are read with ObsPy, the sweeps expanded)."""
    import warnings

    from triggering.experiment.load import load
    from triggering.experiment.plausible import ImplausibleValue
    from triggering.sweeps import load_sweep
    out = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ImplausibleValue)
        for f in SPECS:
            if "\nsweep:" in "\n" + f.read_text():
                out += [(f, p.experiment) for p in load_sweep(f).points[:2]]
            elif "\nfit:" in "\n" + f.read_text():      # the experiment a fit starts from
                from triggering.fitting.spec import load_fit
                out.append((f, load_fit(f).experiment))
            else:
                out.append((f, load(f)))
    return out, [str(w.message) for w in caught if issubclass(w.category, ImplausibleValue)]


def _written(exp) -> str:
    import yaml

    from triggering.experiment.spec import to_dict
    return yaml.safe_dump(to_dict(exp), sort_keys=False)


def test_every_shipped_spec_as_written_loads_back_to_the_same_experiment(tmp_path):
    """Before: the frictionless specs wrote `preset: angular-quartz-sand,`
    and were refused; "10 um" was written as 9.999999999999999e-06."""
    import re

    from triggering.experiment.load import parse
    noisy = re.compile(r"\.\d*(?:0{6,}[1-9]|9{6,})")      # 1.9999999999999998e-05
    for f, exp in _shipped()[0]:
        text = _written(exp)
        back = parse(text, f"{f.name} as written", tmp_path)       # from another folder
        assert back == exp, f
        assert exp.model != "stz" or back.material_name == exp.material_name, f
        # a sweep's grid values and a fit's drive segments (from its record) are as computed
        if not any(b in "\n" + f.read_text() for b in ("\nsweep:", "\nfit:")):
            assert not [ln for ln in text.splitlines() if noisy.search(ln)], (f, text)


def test_validate_prints_specs_that_load_back_to_the_same_experiment(capsys, tmp_path):
    from triggering.cli import main
    from triggering.experiment.load import load, parse
    plain = [f for f in SPECS if "\nsweep:" not in "\n" + f.read_text()]
    assert main(["validate", *map(str, plain)]) == 0
    docs = capsys.readouterr().out.split("# ")[1:]
    assert len(docs) == len(plain)
    for f, doc in zip(plain, docs):
        header, _, text = doc.partition("\n")
        if "\nfit:" in "\n" + f.read_text():           # a fit prints the experiment it starts from
            from triggering.fitting.spec import load_fit
            assert header.startswith(f"{f}: valid fit of ")
            assert parse(text, "validated", tmp_path) == load_fit(f).experiment, f
            continue
        assert header == f"{f}: valid"
        assert parse(text, "validated", tmp_path) == load(f), f


@pytest.mark.parametrize("spec", [
    {"name": "sand-frictionless", "material": "angular-quartz-sand", "friction": False, "pressure": 40,
     "loading": [{"shear_rate": 100, "until_strain": 1.5}]},
    ROOT / "experiments" / "rate-and-state" / "rsf-velocity-step.yaml",
], ids=["stz-frictionless", "rsf-velocity-step"])
def test_a_run_folder_spec_runs_again_to_the_same_result(spec, tmp_path):
    import pandas as pd

    import triggering
    first = triggering.run(spec)
    first.write(tmp_path / "first")
    again = triggering.run(tmp_path / "first" / "spec.yaml")
    assert again.experiment == first.experiment
    pd.testing.assert_frame_equal(again.events, first.events)
    if first.trajectory is not None:
        pd.testing.assert_frame_equal(again.trajectory, first.trajectory)
    drop = ("solver", "wall_time_s")
    assert {k: v for k, v in again.summary.items() if k not in drop} == \
        {k: v for k, v in first.summary.items() if k not in drop}


# --- one API shape ------------------------------------------------------------------

def _rsf_dynamic(phases):
    from triggering.experiment.load import read_yaml     # YAML 1.1 would read `on:` as True
    d, _ = read_yaml((ROOT / "experiments" / "triggering" / "rsf-dynamic-gaussian.yaml").read_text())
    d["clock_advance"].pop("threshold")
    d["clock_advance"]["phase"] = phases
    return d


def test_each_public_function_takes_a_path_a_mapping_or_an_experiment(tmp_path):
    """Before: triggering.clock_advance(path) raised AttributeError ('str'
    object has no attribute 'clock_advance') and triggering.load(mapping)
    TypeError (expected str, bytes or os.PathLike object, not dict)."""
    import yaml

    import triggering
    spec = _rsf_dynamic([0.5])
    path = tmp_path / "ca.yaml"
    path.write_text(yaml.safe_dump(spec))
    exp = triggering.load(path)
    assert triggering.load(spec) == exp and triggering.load(exp) is exp and triggering.load(str(path)) == exp
    tables = [triggering.clock_advance(s).table for s in (path, str(path), spec, exp)]
    for t in tables[1:]:
        assert t.equals(tables[0])
    with pytest.raises(TypeError, match="a path to a YAML spec, a spec mapping or an Experiment"):
        triggering.load(42)
    with pytest.raises(ValueError, match="no clock_advance: block"):
        triggering.clock_advance({k: v for k, v in spec.items() if k != "clock_advance"})
    assert callable(triggering.report) and "report" in triggering.__all__


# --- honest labels ---------------------------------------------------------------------

def test_a_slip_the_baseline_has_in_the_window_anyway_is_not_triggered():
    """Before: on rsf-dynamic-gaussian, the row at phase 0.99 said triggered
    with a clock advance of 3.6e-10 s: the baseline's own slip falls in the
    16-sigma window.  After: baseline_in_window, and triggered only if the
    slip leads the baseline's by more than the time resolution."""
    import triggering
    t = triggering.clock_advance(_rsf_dynamic([0.5, 0.99])).table.set_index("phase")
    late, mid = t.loc[0.99], t.loc[0.5]
    assert late["baseline_in_window"] and not late["triggered"]
    assert abs(late["clock_advance_s"]) <= late["time_resolution_s"]
    assert late["time_resolution_s"] > 0          # the solver step that ends at the onset
    assert not mid["baseline_in_window"]
    assert mid["triggered"] == (mid["lag_s"] <= 16 * 2.0 and mid["clock_advance_s"] > mid["time_resolution_s"])


def _rsf_stick_slip(**changes):
    from triggering.experiment.load import read_yaml
    d, _ = read_yaml((ROOT / "experiments" / "rate-and-state" / "rsf-stick-slip.yaml").read_text())
    d.update(changes)
    return d


def test_steady_sliding_below_kc_is_an_unstable_fixed_point_not_certain():
    """Before: K = K_c/2 started exactly at steady state took 7 steps and
    was reported steady sliding with regime_certain True."""
    import triggering
    spec = _rsf_stick_slip(initial={"velocity": "1 um/s"}, outputs=["regime", "summary"],
                           loading=[{"velocity": "1 um/s", "until_time": 300}])
    with pytest.warns(UserWarning, match="unstable fixed point: K = 2500 < K_c = 5000 MPa/m"):
        s = triggering.run(spec).summary
    assert s["regime"] == "steady sliding" and s["regime_certain"] is False
    assert "unstable fixed point" in s["regime_reason"]


def test_stz_loaded_elastically_is_not_steady_sliding():
    """Before: pressure 60000 MPa (no plastic flow at all) was steady sliding."""
    import triggering
    with pytest.warns(UserWarning, match="pressure: 60000 MPa is outside the plausible"):
        s = triggering.run({"pressure": 60000, "loading": [{"shear_rate": 100, "until_strain": 2}],
                            "outputs": ["summary"]}).summary
    assert s["regime"] == "elastic loading" and not s["regime_certain"]
    assert "no plastic flow" in s["regime_reason"] and s["n_events"] == 0


@pytest.mark.parametrize("spec, match", [
    ({"pressure": 20e6, "loading": [{"shear_rate": 100, "until_strain": 2}]},
     r"pressure: 2e\+07 MPa is outside the plausible 0.1 to 2000 MPa \(a pressure in Pa"),
    (_rsf_stick_slip(material={"a": 0.005, "b": 0.01, "dc": 5, "v0": "1 um/s", "mu0": 0.6}),
     r"material.dc: 5 m is outside the plausible 1e-07 to 1 m \(a length in um or mm typed without"),
], ids=["pressure-in-Pa", "dc-without-unit"])
def test_implausible_magnitudes_warn_at_load(spec, match):
    """Before: silence (20e6 'MPa' gave one event with 215 m of slip)."""
    import triggering
    with pytest.warns(UserWarning, match=match):
        triggering.load(spec)


def test_no_shipped_spec_is_implausible():
    assert _shipped()[1] == []


def test_the_cli_prints_a_warning_as_one_line(tmp_path):
    spec = tmp_path / "pa.yaml"
    spec.write_text("pressure: 20.0e+6\nloading: [{shear_rate: 100, until_strain: 1}]\n")
    proc = subprocess.run([sys.executable, "-m", "triggering.cli", "validate", str(spec)], cwd=ROOT,
                          capture_output=True, text=True)
    assert proc.returncode == 0
    assert proc.stderr.startswith(f"warning: {spec}: pressure: 2e+07 MPa") and proc.stderr.count("\n") == 1


# --- smaller messages --------------------------------------------------------------

RSF = {"model": "rate-and-state", "pressure": 10, "spring": {"stiffness": "1e-3 MPa/um"},
       "material": {"a": 0.005, "b": 0.01, "dc": "10 um", "v0": "1 um/s", "mu0": 0.6},
       "loading": [{"velocity": "1 um/s", "until_time": 10}]}


@pytest.mark.parametrize("spec, message", [
    ({"pressure": 50, "loading": []}, "loading: expected a non-empty list, got an empty list"),
    ({**RSF, "material": {**RSF["material"], "state_law": "ageing"}},
     "material.state_law: expected one of aging, slip, got 'ageing'; did you mean 'aging'?"),
    ({**RSF, "loading": [{"velocity": "3 um", "until_time": 10}]},
     "loading[0].velocity: expected a number in m/s or a quantity with units; '3 um' is not a "
     "quantity in m/s: it is a [length]"),
], ids=["empty-list", "ageing", "3-um"])
def test_messages_say_what_was_given(spec, message):
    """Before: "got list", no did-you-mean, and "got '3 um' is not a
    quantity in m/s"."""
    import triggering
    with pytest.raises(triggering.SpecError) as exc:
        triggering.load(spec)
    assert message in str(exc.value)


# --- figures ---------------------------------------------------------------------------

def _legend_texts(fig):
    return [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]


def test_static_dynamic_without_thresholds_draws_no_empty_panel_and_its_title(tmp_path):
    """Before: specs without threshold: drew an empty threshold panel (and
    matplotlib warned of a legend with no artists); the spec's title was
    only PNG metadata."""
    import warnings

    import yaml

    from triggering.figures.common import save
    from triggering.figures.static_dynamic import compute, draw, load_spec
    for name in ("rsf-static-step", "rsf-dynamic-gaussian"):
        from triggering.experiment.load import read_yaml
        d, _ = read_yaml((ROOT / "experiments" / "triggering" / f"{name}.yaml").read_text())
        d["clock_advance"].pop("threshold")
        d["clock_advance"]["phase"] = [0.3, 0.7]
        (tmp_path / f"{name}.yaml").write_text(yaml.safe_dump(d))
    (tmp_path / "fig.yaml").write_text("figure: static-dynamic\ntitle: my two pulses\n"
                                       "static: rsf-static-step.yaml\ndynamic: rsf-dynamic-gaussian.yaml\n")
    data = compute(load_spec(tmp_path / "fig.yaml"))
    figs = []
    with warnings.catch_warnings():
        warnings.simplefilter("error")           # "No artists with labels found to put in legend"
        save(lambda d, f: (draw(d, f), figs.append(f)), data, tmp_path / "x.png", dpi=60, title="t",
             heading=data["title"])
    fig = figs[0]
    assert len(fig.axes) == 1 and fig.get_suptitle() == "my two pulses"
    assert any("Gaussian" in t for t in _legend_texts(fig)) and "step" in _legend_texts(fig)


def test_the_clock_advance_legend_names_the_pulse_kind():
    """Before: "0.05 MPa" only."""
    import triggering
    from triggering.report import _clock_advance, _figure
    res = triggering.clock_advance(_rsf_dynamic([0.3, 0.6]))
    fig = _figure()
    _clock_advance(fig, res.table, res.summary)
    assert "Gaussian, 0.05 MPa" in _legend_texts(fig)


def test_rate_and_state_stress_figure_is_named_for_displacement_and_fits_its_data(tmp_path):
    """Before: stress_strain.png, and a 0-3.3 MPa axis on which the 0.1 MPa
    velocity-step excursion was invisible."""
    import triggering
    from triggering.report import _figure, _inputs, _stress_strain, report
    res = triggering.run(ROOT / "experiments" / "rate-and-state" / "rsf-velocity-step.yaml")
    res.write(tmp_path)
    assert [p.name for p in report(tmp_path)][0] == "stress_displacement.png"
    data = _inputs(tmp_path)
    fig = _figure()
    _stress_strain(fig, data["trajectory"], data["events"], data["law"])
    lo, hi = fig.axes[0].get_ylim()
    s = data["trajectory"]["shear_stress_MPa"]
    assert lo > 0.5 * s.max() and lo <= s.min() and hi >= s.max()
    assert "displacement" in fig.axes[-1].get_xlabel()


def test_an_output_folder_inside_the_installed_package_is_refused(capsys):
    """Before: `-o` inside the package source tree wrote results among the modules."""
    import triggering
    from triggering.cli import main
    inside = Path(triggering.__file__).parent / "experiment" / "my-results"
    spec = ROOT / "experiments" / "rate-and-state" / "rsf-velocity-step.yaml"
    assert main(["run", str(spec), "-o", str(inside)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {inside}: is inside the installed triggering package") and err.count("\n") == 1
    assert not inside.exists()
