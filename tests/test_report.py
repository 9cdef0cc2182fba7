"""`triggering report`: figures of run folders; and the catalog notebook,
executed as a user would, with its committed file free of outputs."""
from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT
from triggering.cli import main

NOTEBOOK = ROOT / "notebooks" / "catalog_statistics.ipynb"

# stick-slip at 50 MPa, 240/s (about 12 events), shaken between strains 1.5 and 2
SHORT_RUN = """\
name: short
pressure: 50
loading:
  - {shear_rate: 240, until_strain: 2.5}
vibration:
  - {kind: window, rho: 5.0e-4, start_strain: 1.5, end_strain: 2.0}
"""


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    base = tmp_path_factory.mktemp("run")
    spec = base / "short.yaml"
    spec.write_text(SHORT_RUN)
    out = base / "out"
    assert main(["run", str(spec), "-o", str(out), "-q"]) == 0
    return out


@pytest.fixture(scope="module")
def clock_dir(tmp_path_factory):
    """The clock-advance example with 3 phases instead of 10."""
    text = (ROOT / "experiments" / "triggering" / "clock-advance-50MPa.yaml").read_text()
    full = "phase: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95]"
    assert full in text
    base = tmp_path_factory.mktemp("clock")
    spec = base / "clock.yaml"
    spec.write_text(text.replace(full, "phase: [0.2, 0.6, 0.9]"))
    out = base / "out"
    assert main(["run", str(spec), "-o", str(out), "-q"]) == 0
    return out


def check_png(path: Path, min_width: int = 900, min_height: int = 500) -> None:
    """A real figure: a PNG of a few hundred kB at 300 dpi, mostly white but
    with drawing on it."""
    import matplotlib.image as mpimg
    from PIL import Image

    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", path
    assert path.stat().st_size > 20_000, (path, path.stat().st_size)
    img = mpimg.imread(path)
    h, w = img.shape[:2]
    assert w >= min_width and h >= min_height, (path, img.shape)
    ink = (img[..., :3].mean(axis=-1) < 0.9).mean()       # share of non-white pixels
    assert 0.01 < ink < 0.6, (path, ink)
    dpi = Image.open(path).info.get("dpi")
    assert dpi is not None and dpi[0] == pytest.approx(300, abs=1), dpi


def test_report_of_a_run(run_dir):
    from triggering.report import report

    written = report(run_dir)
    assert [p.name for p in written] == ["stress_strain.png", "events.png"]
    assert all(p.parent == run_dir / "figures" for p in written)
    for p in written:
        check_png(p)
    # the shaken run has the rho panel: three panels, taller than wide
    import matplotlib.image as mpimg
    h, w = mpimg.imread(written[0]).shape[:2]
    assert h > w


def test_report_of_a_clock_advance_from_the_command_line(clock_dir, capsys):
    assert main(["report", str(clock_dir)]) == 0
    out = capsys.readouterr().out
    figs = clock_dir / "figures"
    assert sorted(p.name for p in figs.iterdir()) == [".triggering-manifest.json", "clock_advance.png",
                                                     "events.png"]
    assert str(figs / "clock_advance.png") in out
    check_png(figs / "clock_advance.png", min_width=1800)      # two panels side by side
    check_png(figs / "events.png")


def test_report_removes_its_stale_figures(run_dir):
    from triggering.report import report

    from triggering.outdir import publish

    with publish(run_dir / "figures", "report") as st:      # an earlier report drew one more
        st.file("clock_advance.png").write_bytes(b"left from another run")
    stale = run_dir / "figures" / "clock_advance.png"
    keep = run_dir / "figures" / "mine.png"
    keep.write_bytes(b"not the report's")
    planted = run_dir / "figures" / "fig3.png"               # not in the manifest: the user's
    planted.write_bytes(b"the user's own figure")
    report(run_dir, dpi=100)
    assert not stale.exists() and keep.exists() and planted.read_bytes() == b"the user's own figure"


def test_nothing_to_plot_exits_2(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["report", str(empty)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {empty}: nothing to plot")
    for name in ("trajectory.parquet", "clock_advance.csv", "events.csv"):
        assert name in err
    assert "the folder is empty" in err
    assert not (empty / "figures").exists()

    missing = tmp_path / "nope"
    assert main(["report", str(missing)]) == 2
    assert f"error: {missing}: no such folder" in capsys.readouterr().err


def test_too_few_events_is_nothing_to_plot(tmp_path, run_dir, capsys):
    import pandas as pd

    one = tmp_path / "one"
    one.mkdir()
    pd.read_csv(run_dir / "events.csv").iloc[:1].to_csv(one / "events.csv", index=False)
    (one / "summary.json").write_text("{}")
    assert main(["report", str(one)]) == 2
    err = capsys.readouterr().err
    assert "events.csv has 1 event " in err and "summary.json" in err


def test_unreadable_file_is_named(tmp_path, capsys):
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "trajectory.parquet").write_text("not parquet")
    assert main(["report", str(bad)]) == 2
    assert f"error: {bad / 'trajectory.parquet'}: cannot read it" in capsys.readouterr().err


def test_report_leaves_global_matplotlib_state_alone(run_dir):
    """rcParams are restored, and neither pyplot nor a backend switch is
    involved (checked in a fresh interpreter)."""
    import matplotlib

    from triggering.report import report

    before = dict(matplotlib.rcParams)
    report(run_dir, dpi=100)
    assert dict(matplotlib.rcParams) == before
    code = ("import sys; from triggering.report import report; report(sys.argv[1], dpi=60); "
            "print(sorted(m for m in ('matplotlib.pyplot', 'numba') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code, str(run_dir)], capture_output=True, text=True,
                         cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]", out.stdout


# --- clock advance of every mechanism, thresholds --------------------------

def _texts(fig):
    """Axis labels and legend entries of a drawn figure."""
    out = []
    for ax in fig.axes:
        out += [ax.get_xlabel(), ax.get_ylabel()]
        leg = ax.get_legend()
        if leg is not None:
            out += [t.get_text() for t in leg.get_texts()]
    return out


def _stress_clock_table():
    """A clock-advance table as paired.py writes it for a shear-stress
    pulse: two amplitudes (MPa) at three phases, rho NaN."""
    import pandas as pd
    rows = []
    for amp in (0.1, 0.3):
        for phi, ca in ((0.2, -1e-5), (0.5, 0.003 * amp / 0.1), (0.8, 0.6 * amp)):
            for j in (1, 2):
                rows.append({"mechanism": "shear stress", "kind": "hann", "phase": phi,
                             "amplitude": amp, "rho": np.nan, "event_after": j,
                             "clock_advance_norm": ca, "triggered": phi == 0.8 and amp == 0.3,
                             "status": "success"})
    return pd.DataFrame(rows)


def test_clock_advance_of_a_stress_pulse_is_labelled_in_MPa():
    from triggering.report import _clock_advance, _figure, style
    import matplotlib

    fig = _figure()
    with matplotlib.rc_context(style(100)):
        _clock_advance(fig, _stress_clock_table(), {"mean_recurrence_s": 309.7})
    texts = _texts(fig)
    assert len(fig.axes) == 2                              # against phase, against amplitude
    assert "Hann, 0.1 MPa" in texts and "Hann, 0.3 MPa" in texts      # the kind and the peak
    assert "Peak shear stress perturbation (MPa)" in texts
    assert not any(r"\rho" in t for t in texts), texts    # no rho anywhere
    assert any("310 s" in t for t in texts)                # the recurrence in its own unit
    amp_ax = fig.axes[1]
    assert amp_ax.get_xscale() == "log"
    # the amplitude panel: one line per phase, through the two amplitudes
    lines = [ln for ln in amp_ax.get_lines() if ln.get_label().startswith("$\\phi")]
    assert len(lines) == 3 and all(list(ln.get_xdata()) == [0.1, 0.3] for ln in lines)


def test_an_old_clock_table_without_mechanism_renders_as_vibration(tmp_path, clock_dir):
    """A clock_advance.csv of before stress pulses (rho, no mechanism,
    amplitude or kind) still draws, as vibration."""
    import pandas as pd

    from triggering.report import _inputs, report

    old = tmp_path / "old"
    old.mkdir()
    t = pd.read_csv(clock_dir / "clock_advance.csv")
    assert (t["mechanism"] == "vibration").all() and np.allclose(t["amplitude"], t["rho"])
    t.drop(columns=["mechanism", "kind", "amplitude"]).to_csv(old / "clock_advance.csv", index=False)
    read = _inputs(old)["clock"]
    assert (read["mechanism"] == "vibration").all()
    assert np.array_equal(read["amplitude"].to_numpy(), t["rho"].to_numpy())
    written = report(old, dpi=100)
    assert [p.name for p in written] == ["clock_advance.png"]


THRESHOLDS = """mechanism,kind,phase,pulse_start_s,threshold,unit,lower,upper,runs,status
shear stress,hann,0.2,690.9,,MPa,0.0,,1,not triggered at max
shear stress,hann,0.5,783.8,0.4297,MPa,0.4219,0.4375,6,success
shear stress,hann,0.8,876.8,0.2148,MPa,0.2109,0.2188,7,success
shear stress,hann,0.97,929.4,0.0,MPa,0.0,0.0,0,slips during the pulse without it
"""


def test_threshold_figure_shows_every_status(tmp_path):
    """threshold.png: the found thresholds with their brackets, an arrow at
    the search's max (read from spec.yaml) where none triggered, a cross at
    0 where the baseline slips during the pulse by itself."""
    import matplotlib
    import pandas as pd

    from triggering.report import _figure, _inputs, _threshold, report, style

    d = tmp_path / "thr"
    d.mkdir()
    (d / "threshold.csv").write_text(THRESHOLDS)
    (d / "spec.yaml").write_text("clock_advance:\n  threshold: {max: 0.5, rtol: 0.05}\n")
    data = _inputs(d)
    assert data["threshold_max"] == 0.5
    fig = _figure()
    with matplotlib.rc_context(style(100)):
        _threshold(fig, data["threshold"], data["threshold_max"])
    ax = fig.axes[0]
    texts = _texts(fig)
    assert "not triggered at max (0.5)" in texts and "slips during the pulse without it" in texts
    assert "shear stress (hann)" in texts and "Triggering threshold, amplitude (MPa)" in texts
    pts = {ln.get_marker(): (list(ln.get_xdata()), list(ln.get_ydata())) for ln in ax.get_lines()
           if ln.get_linestyle() == "None" and len(ln.get_xdata())}
    assert pts["^"] == ([0.2], [0.5]) and pts["x"] == ([0.97], [0.0])
    main = next(ln for ln in ax.get_lines() if ln.get_marker() == "o" and len(ln.get_xdata()) == 2)
    assert list(main.get_xdata()) == [0.5, 0.8] and np.allclose(main.get_ydata(), [0.4297, 0.2148])
    assert ax.get_ylim()[1] == pytest.approx(0.54)
    written = report(d, dpi=100)
    assert [p.name for p in written] == ["threshold.png"]
    pd.read_csv(d / "threshold.csv")          # untouched


# --- the notebook ---------------------------------------------------------

def test_notebook_is_committed_without_outputs():
    import nbformat

    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbformat.validate(nb)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code, "no code cells"
    for c in code:
        assert c.outputs == [] and c.execution_count is None, c.source[:80]
    assert nb.metadata.kernelspec.name == "python3"


def test_notebook_runs(tmp_path):
    """Executed in a copy of the layout it expects (notebooks/ beside data/),
    so that what it writes (results/) lands in tmp_path."""
    import nbformat
    from nbclient import NotebookClient

    (tmp_path / "notebooks").mkdir()
    shutil.copytree(ROOT / "data", tmp_path / "data")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = NotebookClient(nb, kernel_name="python3", timeout=600,
                            resources={"metadata": {"path": str(tmp_path / "notebooks")}})
    client.execute()          # raises CellExecutionError, with the traceback, if a cell fails
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) == 3                # the records, statistics, clock advance
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "60 runs in" in text
    tables = tmp_path / "results" / "catalog_statistics"
    for name in ("catalog", "statistics_per_run", "statistics_by_amplitude"):
        assert (tables / f"{name}.csv").is_file() and (tables / f"{name}.parquet").is_file()
    import pandas as pd
    stats = pd.read_csv(tables / "statistics_by_amplitude.csv")
    assert list(stats.record) == ["baseline", "IU.ULN LH1", "IU.ULN LH1", "IU.ULN LH1",
                                  "K-NET AKT013 EW", "K-NET AKT013 EW", "K-NET AKT013 EW", "<all>"]
    cat = pd.read_csv(tables / "catalog.csv")
    assert np.isfinite(cat.clock_advance_norm).all()
    # the notebook's own claim: late arrivals trigger, early ones delay
    assert (cat[cat.phase >= 0.9].triggered).all() and (cat[cat.phase >= 0.9].clock_advance_s > 0).all()
    assert (cat[cat.phase <= 0.5].clock_advance_s < 0).all()
