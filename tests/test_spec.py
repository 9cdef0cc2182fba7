"""Specs: the shipped experiments, bad input, the CLI and the Python API."""
from __future__ import annotations

import json
import math
import re
import textwrap

import pandas as pd
import pytest

import triggering
from triggering.cli import main
from triggering.experiment.load import SpecError, load, parse

from conftest import PAPER, ROOT

GOOD = """\
name: t
material: angular-quartz-sand
friction: true
pressure: 60
initial: {mu: 1.0e-4, chi: 0.18}
loading:
  - {shear_rate: 100, until_strain: 1}
vibration:
  - {kind: window, rho: 5.0e-4, chi_tilde: 0.18, start_strain: 0.2, end_strain: 0.4}
solver: {method: rodas, rtol: 1.0e-6}
outputs: [trajectory, events, summary]
"""


# experiments/paper/figN.yaml are figure specs (tests/test_figures.py), not experiments
EXPERIMENTS = sorted(p for p in (ROOT / "experiments").rglob("*.yaml")
                     if not (p.parent.name == "paper" and re.fullmatch(r"fig\d+", p.stem)))


@pytest.mark.parametrize("path", EXPERIMENTS, ids=lambda p: p.stem)
def test_shipped_experiments_are_valid(path):
    import yaml
    data = yaml.safe_load(path.read_text()) or {}
    if "sweep" in data:
        from triggering.sweeps import load_sweep
        sw = load_sweep(path)
        assert sw.name == path.stem and len(sw.points) > 1
        return
    if "figure" in data:            # a figure spec naming experiments (static-dynamic.yaml)
        from triggering.figures.static_dynamic import load_spec
        fig = load_spec(path)
        assert data["figure"] == path.stem and fig.static.clock_advance and fig.dynamic.clock_advance
        return
    if "fit" in data:               # a fit to a record (tests/test_fitting.py)
        from triggering.fitting.spec import load_fit
        fs = load_fit(path)
        assert fs.name == path.stem and fs.record.n > 10 * len(fs.parameters)
        return
    exp = load(path)
    assert exp.name == path.stem


def test_the_issue_example_parses():
    exp = parse(GOOD, "good.yaml")
    assert exp.pressure == 60 and exp.loading[0].rate == 100
    assert exp.vibration[0].rho == 5e-4 and exp.solver.method == "rodas"


def _bad(replace_from, replace_to):
    assert replace_from in GOOD
    return GOOD.replace(replace_from, replace_to)


def _vib(line):
    """GOOD with its vibration pulse replaced by ``line``."""
    return _bad("  - {kind: window, rho: 5.0e-4, chi_tilde: 0.18, start_strain: 0.2, end_strain: 0.4}",
                "  - " + line)


def _seg(line):
    return _bad("  - {shear_rate: 100, until_strain: 1}", "  - " + line)


BAD = [
    # (spec text, key path in the message, words in the message, line)
    (_bad("pressure: 60", "pressure: -60"), "pressure", "> 0 (MPa), got -60", 4),
    (_bad("pressure: 60", "pressure: sixty"), "pressure", "or a quantity with units", 4),
    (_bad("pressure: 60", "pressure: 60 m/s"), "pressure", "not a quantity in MPa", 4),
    (_bad("pressure: 60\n", ""), "pressure", "required key is missing", None),
    (_bad("pressure: 60", "presure: 60"), "presure", "did you mean 'pressure'", 4),
    (_bad("friction: true", "friction: yes please"), "friction", "true or false", 3),
    (_bad("material: angular-quartz-sand", "material: sand"), "material", "unknown preset 'sand'", 2),
    (_bad("material: angular-quartz-sand", "material: {preset: angular-quartz-sand, xi_0: 1}"),
     "material.xi_0", "did you mean 'xi0'", 2),
    (_bad("material: angular-quartz-sand", "material: {shear_modulus: -5}"),
     "material", "shear_modulus", 2),
    (_seg("{shear_rate: -100, until_strain: 1}"), "loading[0].shear_rate", ">= 0 (1/s)", 7),
    (_seg("{shear_rate: 100}"), "loading[0]", "exactly one of until_strain, until_time, duration", 7),
    (_seg("{shear_rate: 100, until_strain: 1, duration: 2}"), "loading[0].duration",
     "exactly one of until_strain, until_time, duration", 7),
    (_seg("{shear_rate: 100, until_strain: 1}\n  - {shear_rate: 50, until_strain: 0.5}"),
     "loading[1].until_strain", "beyond the 1 reached before", 8),
    (_seg("{shear_rate: 100, until_strain: 1}\n  - {shear_rate: 0, until_strain: 2}"),
     "loading[1].until_strain", "a hold (shear rate 0) never reaches a strain", 8),
    (_seg("{shear_rate: 100, until_time: 0.02}\n  - {shear_rate: 10, until_time: 0.01}"),
     "loading[1].until_time", "after this segment's start (0.02 s)", 8),
    (_seg("{shear_rate: 100, duration: -1}"), "loading[0].duration", "> 0 (s)", 7),
    (_seg("{shear_rate: 100, shear_rate_end: -5, until_strain: 1}"), "loading[0].shear_rate_end", ">= 0", 7),
    (_seg("{shear_rate: 100, until_strain: 1, presure: 50}"), "loading[0].presure", "did you mean 'pressure'", 7),
    (_seg("{shear_rate: 0, duration: 1}"), "loading", "at least one segment with a shear rate > 0", 6),
    (_bad("loading:\n  - {shear_rate: 100, until_strain: 1}", "loading: []"), "loading", "non-empty list", 6),
    (_bad("start_strain: 0.2, end_strain: 0.4", "start_strain: 0.4, end_strain: 0.2"),
     "vibration[0].end_strain", "> start_strain (0.4)", 9),
    (_vib("{kind: window, rho: 5e-4, start_time: 0.004, end_time: 0.001}"),
     "vibration[0].end_time", "> start_time (0.004)", 9),
    (_vib("{kind: window, rho: 5e-4, start_strain: 0.4, end_time: 0.001}"),
     "vibration[0].end_time", "to end after it starts", 9),
    (_vib("{kind: window, rho: 5e-4, start_strain: 2, end_strain: 3}"),
     "vibration[0].start_strain", "reached by the loading (up to 1)", 9),
    (_vib("{kind: window, rho: 5e-4, start_time: 5, duration: 1}"),
     "vibration[0].start_time", "starts after the loading ends", 9),
    (_bad("rho: 5.0e-4", "rho: -5.0e-4"), "vibration[0].rho", ">= 0", 9),
    (_bad("kind: window", "kind: gausian"), "vibration[0].kind", "did you mean 'gaussian'", 9),
    (_vib("{kind: window, rho: 5e-4, start_strain: 0.2}"), "vibration[0]",
     "exactly one of end_time, end_strain, duration", 9),
    (_vib("{kind: window, rho: 5e-4, start_strain: 0.2, start_time: 0.01, duration: 0.001}"),
     "vibration[0].start_strain", "exactly one of start_time, start_strain", 9),
    (_vib("{kind: window, rho: 5e-4, start_strain: 0.2, duration: 1 ms, sigma: 1}"),
     "vibration[0].sigma", "unknown key 'sigma'", 9),
    (_vib("{kind: gaussian, rho: 5e-4, center_strain: 0.5}"), "vibration[0].sigma", "required key is missing", 9),
    (_vib("{kind: gaussian, rho: 5e-4, center_strain: 0.5, sigma: 0}"), "vibration[0].sigma", "> 0 (s)", 9),
    (_vib("{kind: tukey, rho: 5e-4, start_strain: 0.2, duration: 1 ms}"), "vibration[0].taper",
     "required key is missing", 9),
    (_vib("{kind: tukey, rho: 5e-4, taper: 1.5, start_strain: 0.2, duration: 1 ms}"), "vibration[0].taper",
     "<= 1", 9),
    (_vib("{kind: hann, rho: 5e-4, start_strain: 0.2, duration: 1 ms, count: 3}"), "vibration[0].period",
     "needs a period", 9),
    (_vib("{kind: hann, rho: 5e-4, start_strain: 0.2, duration: 1 ms, count: 2.5, period: 1 ms}"),
     "vibration[0].count", "an integer", 9),
    (_vib("{kind: hann, rho: 5e-4, start_strain: 0.2, duration: 2 kg}"), "vibration[0].duration",
     "not a quantity in s", 9),
    (_vib("{kind: hann, rho: 5e-4, chi_tilde: -1, start_strain: 0.2, duration: 1 ms}"),
     "vibration[0].chi_tilde", "> 0", 9),
    (_vib("{kind: waveform, rho_peak: 5e-4}"), "vibration[0].file", "required key is missing", 9),
    (_vib("{kind: waveform, file: nowhere.mseed, rho_peak: 5e-4}"), "vibration[0].file", "no such file: nowhere.mseed", 9),
    (_vib("{kind: waveform, file: " + __file__ + ", rho_peak: 5e-4, units: gal}"), "vibration[0].units",
     "expected one of displacement, velocity, acceleration", 9),
    (_vib("{kind: waveform, file: " + __file__ + ", bandpass: [5, 1], rho_peak: 5e-4}"), "vibration[0].bandpass",
     "0 < fmin < fmax", 9),
    (_vib("{kind: waveform, file: " + __file__ + "}"), "vibration[0]", "exactly one of rho_peak, rho_per_m_s2", 9),
    (_bad("method: rodas", "method: rodas5"), "solver.method", "did you mean 'rodas5p'", 10),
    (_bad("rtol: 1.0e-6", "rtol: 2"), "solver.rtol", "<= 0.1", 10),
    (_bad("rtol: 1.0e-6", "rtol: 1e-6, max_steps: 0"), "solver.max_steps", ">= 1", 10),
    (_bad("outputs: [trajectory, events, summary]", "outputs: [trajectroy]"),
     "outputs[0]", "did you mean 'trajectory'", 11),
    (_bad("outputs: [trajectory, events, summary]", "events: {on: 2, off: 5}"), "events.off",
     "below events.on (2)", 11),
    (_bad("initial: {mu: 1.0e-4, chi: 0.18}", "initial: {mu: 1.0e-4, chi: 0}"), "initial.chi", "> 0", 5),
    (_bad("name: t", "name: [t]"), "name", "expected a string", 1),
    ("pressure: [60\n", "", "not valid YAML", 2),
    ("- just\n- a list\n", "", "expected a mapping", None),
]


def test_bad_input_suite_is_large():
    assert len(BAD) >= 30


@pytest.mark.parametrize("text,key,words,line", BAD, ids=[b[1] + "|" + b[2][:20] for b in BAD])
def test_bad_input_is_named(text, key, words, line):
    with pytest.raises(SpecError) as info:
        parse(text, "bad.yaml")
    msg = str(info.value)
    assert msg.startswith("bad.yaml"), msg
    assert f": {key or '<top>'}: " in msg, msg
    assert words in msg, msg
    if line is not None:
        assert info.value.line == line, msg


def test_missing_file_is_named(tmp_path):
    with pytest.raises(SpecError, match="nope.yaml.*cannot read"):
        load(tmp_path / "nope.yaml")


def test_cli_invalid_spec_exits_2(tmp_path, capsys):
    p = tmp_path / "bad.yaml"
    p.write_text(_bad("pressure: 60", "pressure: -1"))
    assert main(["run", str(p), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "bad.yaml:4: pressure: expected a number > 0 (MPa), got -1" in err
    assert not (tmp_path / "out").exists()
    assert main(["validate", str(p)]) == 2


def test_cli_run_writes_outputs(tmp_path, capsys):
    spec = tmp_path / "t.yaml"
    spec.write_text(GOOD)
    out = tmp_path / "out"
    assert main(["run", str(spec), "-o", str(out)]) == 0
    tr = pd.read_parquet(out / "trajectory.parquet")
    assert list(tr.columns) == ["time_s", "strain", "shear_stress_MPa", "mu", "chi",
                                "plastic_strain_rate", "plastic_strain", "rho"]
    assert tr.rho.max() == 5e-4 and tr.rho.iloc[0] == 0 and tr.strain.iloc[-1] == 1.0
    ev = pd.read_csv(out / "events.csv")
    assert {"event", "onset_time_s", "onset_strain", "end_time_s", "peak_stress_MPa",
            "min_stress_MPa", "stress_drop_MPa", "peak_plastic_strain_rate",
            "recurrence_s"} <= set(ev.columns)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["n_events"] == len(ev) == 1
    for k in ("method", "steps_accepted", "steps_rejected", "rhs_evaluations",
              "jacobian_evaluations", "wall_time_s", "status"):
        assert k in summary["solver"]
    # the spec as run reads back to the same experiment
    assert load(out / "spec.yaml") == load(spec)
    assert "1 slip events" in capsys.readouterr().out


def test_outputs_select_what_is_written(tmp_path):
    spec = tmp_path / "t.yaml"
    spec.write_text(_bad("outputs: [trajectory, events, summary]", "outputs: [events]"))
    assert main(["run", str(spec), "-o", str(tmp_path / "o"), "-q"]) == 0
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == [
        ".triggering-manifest.json", "events.csv", "spec.yaml"]


def test_python_api_takes_path_dict_or_experiment():
    path = PAPER / "fig3-frictionless-60MPa.yaml"
    a = triggering.run(path)
    b = triggering.run(str(path))
    c = triggering.run(load(path))
    assert a.summary["n_events"] == b.summary["n_events"] == c.summary["n_events"] == 1
    d = triggering.run({"pressure": 60, "loading": {"shear_rate": 100, "until_strain": 2}})
    assert isinstance(d.events, pd.DataFrame) and isinstance(d.trajectory, pd.DataFrame)


def test_import_is_light():
    import subprocess
    import sys
    code = ("import sys, triggering; heavy = {'numba', 'pandas', 'obspy', 'matplotlib', 'dask'}"
            " & set(sys.modules); print(sorted(heavy))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr


def test_sections_read_once_per_content_still_tell_values_apart():
    """The loader remembers a section per distinct content
    (``load._by_content``): ``max_steps: true`` after ``max_steps: 1``
    (equal in Python, a bool refused where an integer is asked), -0.0
    after 0.0 and a changed number are read anew, and a bad section is
    refused at every read."""
    from triggering.experiment.load import from_dict, read_yaml
    base = read_yaml((ROOT / "experiments" / "rate-and-state" / "rsf-velocity-step.yaml").read_text())[0]
    assert from_dict({**base, "solver": {"max_steps": 1}}).solver.max_steps == 1
    for _ in range(2):
        with pytest.raises(SpecError, match=r"solver\.max_steps"):
            from_dict({**base, "solver": {"max_steps": True}})
    assert from_dict({**base, "solver": {"max_steps": 2}}).solver.max_steps == 2
    signs = [math.copysign(1.0, from_dict({**base, "loading": [{**base["loading"][0], "velocity_end": v},
                                                                base["loading"][1]]}).loading[0].rate_end)
             for v in (0.0, -0.0)]
    assert signs == [1.0, -1.0]
