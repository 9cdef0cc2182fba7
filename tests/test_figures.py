"""The paper's figures (`triggering figures`): the numbers behind Figs. 1-7
against the paper's claims, the PNG files, the figure specs' errors, and
the figure registry (Fig. 8 plugs in as a module)."""
from __future__ import annotations

import math
import re
import subprocess
import sys
import types

import numpy as np
import pytest

from conftest import PAPER, ROOT
from test_report import check_png
from triggering import figures
from triggering.cli import main
from triggering.experiment.load import SpecError


@pytest.fixture(scope="module")
def data():
    """The numbers behind each figure, computed once from experiments/paper."""
    cache = {}

    def get(n):
        if n not in cache:
            cache[n] = figures.compute(n, PAPER)
        return cache[n]
    return get


# --- the numbers behind the figures --------------------------------------

def _curve(d, label):
    return next(t for c, t in d["curves"] if c.label == label)


def test_fig1_chi_ss_nonmonotonic_for_frictional_grains(data):
    d = data(1)
    fr, nf = _curve(d, "frictional"), _curve(d, "frictionless")
    fv, nv = _curve(d, "frictional, vibrated"), _curve(d, "frictionless, vibrated")
    assert d["pressure"] == 10
    for t in (fr, nf, fv, nv):
        assert (t.n_roots == 1).all()
    # frictional: down below chi_hat0 = 0.3 at intermediate rates, then up
    i = int(fr.chi.idxmin())
    assert fr.chi[i] < 0.25 and 30 < fr.shear_rate[i] < 300
    assert fr.chi.iloc[0] == pytest.approx(0.3015, abs=1e-3)
    assert fr.chi.iloc[-1] > 0.3
    # frictionless: monotonic, never below chi_hat0
    assert (np.diff(nf.chi) >= -1e-12).all() and (nf.chi >= 0.3).all()
    # vibration compacts at slow rates (chi_ss -> chi_tilde = 0.18) and loses its
    # effect at fast ones (r = exp(-q^2/rho) -> 0)
    assert fv.chi.iloc[0] == pytest.approx(0.18, abs=1e-3) and nv.chi.iloc[0] == pytest.approx(0.18, abs=1e-3)
    fast = fr.shear_rate > 5e3
    assert np.allclose(fv.chi[fast], fr.chi[fast], rtol=2e-3)
    # friction lowers chi_ss everywhere
    assert (fr.chi <= nf.chi + 1e-12).all()
    # 10 MPa is below the stick-slip pressure: every fixed point is stable
    assert all(t.stable.all() for t in (fr, nf, fv, nv))


def test_fig2_mu0(data):
    t = data(2)["table"]
    assert (np.diff(t.mu0) < 0).all()
    at = lambda x: float(np.interp(x, t.chi, t.mu0))   # noqa: E731
    assert at(0.3) == pytest.approx(0.3 + 3.7e-3 * math.exp(1 / 0.3), rel=1e-6)
    # steep below chi_hat0, nearly flat above: mean slopes 4.5 against 0.38
    assert (at(0.2) - at(0.3)) / 0.1 > 10 * (at(0.3) - at(0.5)) / 0.2


def test_fig3_friction_stick_slip_frictionless_steady(data):
    d = data(3)
    by = {c["curve"].label: c for c in d["curves"]}
    for p in (40, 60):
        fr, nf = by[f"{p} MPa, frictional"], by[f"{p} MPa, frictionless"]
        assert len(fr["events"]) >= 7 and len(nf["events"]) == 1
        late = fr["events"].iloc[-3:]
        assert late.stress_drop_MPa.min() > 0.1 * p
        tail = nf["trajectory"][nf["trajectory"].strain > 3]
        assert tail.shear_stress_MPa.std() < 1e-4 * tail.shear_stress_MPa.mean()
        assert fr["trajectory"].chi[fr["trajectory"].strain > 1].min() < 0.3 < tail.chi.min()
    # the trajectory alone was computed (no regime, statistics)
    assert by["40 MPa, frictional"]["curve"].experiment.outputs == ("trajectory", "events", "summary")


def test_fig4_fixed_points_are_where_frictionless_runs_end(data):
    d = data(4)
    for c in d["curves"]:
        fp, t = c["fixed_point"], c["trajectory"]
        if c["curve"].experiment.friction:
            assert fp is None                                  # unstable: a limit cycle
        else:
            assert fp.shear_rate == 100.0
            assert t.shear_stress_MPa.iloc[-1] == pytest.approx(fp.shear_stress, rel=1e-5)
            assert t.chi.iloc[-1] == pytest.approx(fp.chi, rel=1e-5)
    chis = [c["fixed_point"].chi for c in d["curves"] if c["fixed_point"] is not None]
    assert abs(chis[0] - chis[1]) < 1e-3                       # "overlap with one another"
    # Sec. V.C: the stick-slip limit cycles are traversed clockwise in (a):
    # negative signed area in the (log gdot_pl, s) plane over the last cycle
    for c in d["curves"]:
        if c["curve"].experiment.friction:
            ev, t = c["events"], c["trajectory"]
            lap = t[(t.time_s >= ev.onset_time_s.iloc[-2]) & (t.time_s <= ev.onset_time_s.iloc[-1])]
            x, y = np.log10(lap.plastic_strain_rate.to_numpy()), lap.shear_stress_MPa.to_numpy()
            assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) < 0


def test_fig5_creep_during_stick(data):
    d = data(5)
    t, ev = d["curves"][0]["trajectory"], d["curves"][0]["events"]
    assert len(ev) >= 4
    # between two slips: plastic flow below the imposed rate but nonzero, and rising
    a, b = ev.end_time_s.iloc[1], ev.onset_time_s.iloc[2]
    stick = t[(t.time_s > a) & (t.time_s < b)]
    g = stick.plastic_strain_rate.to_numpy()
    assert 0 < g.min() < 100 and g[-1] > 1.5 * g.min()
    assert stick.plastic_strain.iloc[-1] - stick.plastic_strain.iloc[0] > 0.05
    # slip rates a few orders of magnitude above the imposed rate
    assert ev.peak_plastic_strain_rate.iloc[1:].min() > 100 * 100


def test_fig6_vibration_suppresses_at_45_amplifies_at_50(data):
    d = data(6)
    c45, c50 = d["curves"]
    assert c45["curve"].experiment.pressure == 45 and c50["curve"].experiment.pressure == 50
    # 45 MPa: an unstable fixed point unvibrated (a limit cycle), a stable
    # focus under vibration: amplified at first, then a decaying spiral
    assert not c45["fixed_points"][False].stable
    fp = c45["fixed_points"][True]
    assert fp.stable and fp.spiral
    assert c45["switch_on"]["swing"] > 2 * c45["before"]["swing"]
    assert c45["under"]["swing"] < 0.6 * c45["switch_on"]["swing"]
    t = c45["trajectory"]
    late = t[(t.strain > 7.5) & (t.strain < 8)]
    early = t[(t.strain > 6.0) & (t.strain < 6.5)]
    assert np.ptp(late.shear_stress_MPa) < 0.5 * np.ptp(early.shear_stress_MPa)
    # 50 MPa: a bigger limit cycle with a longer period under vibration
    assert c50["under"]["swing"] > 1.5 * c50["before"]["swing"]
    assert c50["under"]["period"] > 1.5 * c50["before"]["period"]
    assert not c50["fixed_points"][True].stable


def test_fig7_vibration_advances_the_first_slip(data):
    d = data(7)
    un, vib = (c["first_slip"] for c in d["curves"])
    assert d["curves"][1]["curve"].experiment.vibration and not d["curves"][0]["curve"].experiment.vibration
    assert vib["onset_strain"] < 0.9 * un["onset_strain"]
    assert vib["peak_stress_MPa"] < 0.9 * un["peak_stress_MPa"]


def test_every_figure_spec_loads():
    """Each experiments/paper/figN.yaml reads with its module (the figure
    specs are left out of test_spec's experiment check)."""
    specs = sorted(p for p in PAPER.glob("fig*.yaml") if re.fullmatch(r"fig\d+", p.stem))
    assert {p.stem for p in specs} >= {f"fig{n}" for n in range(1, 8)}
    for p in specs:
        n = int(p.stem[3:])
        mod = figures.module(n)
        if mod is not None:
            spec = mod.load_spec(p)
            assert (len(spec.points) == 4800) if n == 8 else (spec.figure == n)


# --- the PNG files ---------------------------------------------------------

@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6, 7])
def test_figure_renders(n, data, tmp_path):
    path = figures.render(n, tmp_path, data=data(n))
    assert path == tmp_path / f"fig{n}.png"
    check_png(path)


def test_the_numbers_need_no_matplotlib():
    code = ("import sys; from triggering import figures; "
            "figures.compute(2, sys.argv[1]); figures.module(3).load_spec(sys.argv[1] + '/fig3.yaml'); "
            "assert 'matplotlib' not in sys.modules, 'matplotlib imported'")
    subprocess.run([sys.executable, "-c", code, str(PAPER)], check=True, cwd=ROOT)


# --- the registry: Fig. 8 plugs in as a module -----------------------------

def _stand_in():
    fake = types.ModuleType("triggering.figures.fig8")
    fake.TITLE = "a stand-in"
    fake.load_spec = lambda path: {"path": path}
    fake.compute = lambda spec: {"x": [0, 1, 2], "y": [0, 1, 4], "spec": spec}

    def draw(data, fig):
        ax = fig.subplots()
        ax.plot(data["x"], data["y"])
        ax.set_xlabel("x")
    fake.draw = draw
    return fake


@pytest.fixture
def fig8_stand_in(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "triggering.figures.fig8", _stand_in())
    (tmp_path / "fig8.yaml").write_text("figure: 8\n")
    return tmp_path


@pytest.fixture
def fig8_absent(monkeypatch):
    monkeypatch.setitem(sys.modules, "triggering.figures.fig8", None)   # import fails: not there


def test_a_figure_module_plugs_in(fig8_stand_in):
    assert 8 in figures.available()
    path = figures.render(8, fig8_stand_in / "out", spec_dir=fig8_stand_in, dpi=100)
    assert path == fig8_stand_in / "out" / "fig8.png" and path.stat().st_size > 1000
    assert figures.compute(8, fig8_stand_in)["spec"] == {"path": fig8_stand_in / "fig8.yaml"}


def test_a_missing_figure_module(fig8_absent, tmp_path):
    assert figures.module(8) is None and 8 in figures.missing() and 8 not in figures.available()
    with pytest.raises(ValueError, match="figure 8 is not available"):
        figures.render(8, tmp_path)
    with pytest.raises(ValueError, match="no figure 9"):
        figures.module(9)


# --- figure-spec errors: file, line, key, what was expected ------------------

def _spec(tmp_path, text, name="fig.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


SERIES = """\
figure: 6
base:
  pressure: 45
  loading:
    - {shear_rate: 240, until_strain: 1}
  vibration:
    - {kind: window, rho: 5.0e-4, start_strain: 0.5, end_strain: 0.8}
curves:
  - {label: "45 MPa", set: {pressure: 45}, color: green}
  - {label: "50 MPa", set: {pressure: 50}, color: red, offset: 10}
"""


def test_series_spec_reads(tmp_path):
    from triggering.figures.fig6 import load_spec
    spec = load_spec(_spec(tmp_path, SERIES))
    assert [c.experiment.pressure for c in spec.curves] == [45, 50]
    assert spec.curves[1].offset == 10 and spec.curves[0].color == "#009E73"
    assert spec.curves[0].experiment.vibration[0].chi_tilde == 0.18


@pytest.mark.parametrize("old, new, where", [
    ("set: {pressure: 50}", "set: {pressure: -50}", "fig.yaml:10: curves[1].set.pressure: expected a number > 0 (MPa), got -50"),
    ("set: {pressure: 50}", "set: {vibration.3.rho: 1}", "fig.yaml:10: curves[1].set.vibration.3.rho: vibration.3: the list has 1 item(s)"),
    ("set: {pressure: 50}", "set: {vibration.0.kind: gausian}", "fig.yaml:10: curves[1].set.vibration.0.kind: expected one of"),
    ("color: red", "color: crimson", "fig.yaml:10: curves[1].color: expected one of blue, red"),
    ("color: green}", "color: green, style: wavy}", "fig.yaml:9: curves[0].style: expected one of solid, dashed"),
    ("color: green}", "colour: green}", "fig.yaml:9: curves[0].colour: unknown key 'colour'; did you mean 'color'?"),
    ("    - {shear_rate: 240, until_strain: 1}", "    - {shear_rate: -240, until_strain: 1}",
     "fig.yaml:5: base.loading[0].shear_rate: expected a number >= 0 (1/s), got -240"),
    ("figure: 6", "figure: six", "fig.yaml:1: figure: expected an integer >= 1, got 'six'"),
    ("figure: 6\n", "figure: 6\nphase_window: [8, 4]\n", "fig.yaml:2: phase_window: expected [lo, hi] with lo < hi"),
])
def test_series_spec_errors(tmp_path, old, new, where):
    from triggering.figures.fig6 import load_spec
    assert old in SERIES
    with pytest.raises(SpecError) as exc:
        load_spec(_spec(tmp_path, SERIES.replace(old, new, 1)))
    assert str(exc.value).startswith(str(tmp_path / where.split(":")[0]))
    assert where.split("/")[-1] in str(exc.value).replace(str(tmp_path) + "/", "")


def test_series_spec_error_in_a_base_file(tmp_path):
    from triggering.figures.fig3 import load_spec
    _spec(tmp_path, "pressure: 40\nloading:\n  - {shear_rate: 100, until_strin: 1}\n", "run.yaml")
    with pytest.raises(SpecError, match=r"run.yaml:3: loading\[0\].until_strin: unknown key"):
        load_spec(_spec(tmp_path, "figure: 3\ncurves:\n  - {base: run.yaml, label: a}\n"))
    with pytest.raises(SpecError, match=r"fig.yaml:3: curves\[0\].base: no such experiment spec: nope.yaml"):
        load_spec(_spec(tmp_path, "figure: 3\ncurves:\n  - {base: nope.yaml, label: a}\n"))
    with pytest.raises(SpecError, match=r"fig.yaml:3: curves\[0\].base: required key is missing"):
        load_spec(_spec(tmp_path, "figure: 3\ncurves:\n  - {label: a}\n"))


def test_steady_spec_errors(tmp_path):
    from triggering.figures.fig1 import load_spec
    good = ("figure: 1\npressure: 10\nshear_rate: {min: 1, max: 100, points: 5}\n"
            "curves:\n  - {label: a, rho: 5.0e-4}\n")
    spec = load_spec(_spec(tmp_path, good))
    assert spec.curves[0].chi_tilde == 0.18 and spec.points == 5
    for old, new, msg in [
        ("pressure: 10\n", "", r"fig.yaml:1: pressure: required key is missing"),
        ("points: 5", "points: 1", r"fig.yaml:3: shear_rate.points: expected an integer >= 2"),
        ("rho: 5.0e-4", "rho: -1", r"fig.yaml:5: curves\[0\].rho: expected a number >= 0"),
        ("rho: 5.0e-4", "friction: maybe", r"fig.yaml:5: curves\[0\].friction: expected true or false"),
    ]:
        with pytest.raises(SpecError, match=msg):
            load_spec(_spec(tmp_path, good.replace(old, new)))


# --- the command line --------------------------------------------------------

def test_cli_figures(tmp_path, capsys):
    assert main(["figures", "-o", str(tmp_path), "--only", "2", "--dpi", "100", "--specs", str(PAPER)]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert out == [f"wrote {tmp_path / 'fig2.png'}: Fig. 2, {figures.module(2).TITLE}"]
    assert main(["figures", "-o", str(tmp_path), "--only", "9"]) == 2


def test_cli_figures_bad_spec(tmp_path, capsys):
    (tmp_path / "fig2.yaml").write_text("figure: 2\nchi: {min: 0.5, max: 0.2}\n")
    assert main(["figures", "-o", str(tmp_path), "--only", "2", "--specs", str(tmp_path)]) == 2
    assert f"{tmp_path / 'fig2.yaml'}:2: chi.max: expected a value > min (0.5), got 0.2" in capsys.readouterr().err


def test_cli_renders_a_plugged_in_module(fig8_stand_in, capsys):
    out = fig8_stand_in / "out"
    assert main(["figures", "-o", str(out), "--only", "8", "--specs", str(fig8_stand_in)]) == 0
    assert capsys.readouterr().out == f"wrote {out / 'fig8.png'}: Fig. 8, a stand-in\n"


def test_cli_skips_a_missing_module(fig8_absent, tmp_path, capsys):
    assert main(["figures", "-o", str(tmp_path), "--only", "8"]) == 2
    assert "fig8: skipped: not available yet (no module triggering.figures.fig8)" in capsys.readouterr().err


# --- Fig. 8: the phase diagram from a sweep --------------------------------

FIG8_SMALL = """\
pressure: 50
loading: [{shear_rate: 100, until_strain: 20}]
vibration: [{kind: window, rho: 0, start_strain: 0, end_strain: 20}]
solver: {rtol: 1.0e-5}
outputs: [regime, summary]
sweep:
  vibration.0.rho: [0, 5.0e-4, 2.0e-3]
  loading.0.shear_rate: [20, 150, 240, 3000]
  pressure: [20, 45, 80]
"""


def test_fig8_from_a_small_sweep(tmp_path):
    """The phase diagram machinery on a 4 x 3 grid: stick-slip only at
    intermediate rates and high enough pressure; at 45 MPa and 240/s
    (Fig. 6) the weaker vibration suppresses it and the stronger keeps it
    (the caption's green band); the sweep is kept and reused."""
    mod = figures.module(8)
    (tmp_path / "fig8.yaml").write_text(FIG8_SMALL)
    spec = mod.load_spec(tmp_path / "fig8.yaml")
    d = mod.compute(spec, workdir=tmp_path)
    cells = d["cells"].set_index(["loading.0.shear_rate", "pressure"])["category"]
    assert cells[(20, 45)] == cells[(3000, 45)] == cells[(150, 20)] == "none"
    assert cells[(240, 45)] == "only 0.002"
    assert cells[(150, 80)] == "amplified"
    again = mod.compute(spec, workdir=tmp_path)        # resumes from tmp_path/fig8-sweep
    # read back, not run again: each point's own wall time too (a timing
    # comparison of the two calls failed on a loaded machine)
    assert again["table"].equals(d["table"]) and "wall_time_s" in d["table"]
    path = figures.render(8, tmp_path / "out", data=d)
    check_png(path)


def test_fig8_needs_its_axes(tmp_path):
    (tmp_path / "fig8.yaml").write_text(FIG8_SMALL.replace("  pressure: [20, 45, 80]\n", ""))
    with pytest.raises(SpecError, match="missing: pressure"):
        figures.module(8).load_spec(tmp_path / "fig8.yaml")
