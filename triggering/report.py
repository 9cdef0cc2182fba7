"""Figures of a run folder: ``triggering report OUTDIR``.

Reads whatever a run left in OUTDIR and writes PNG figures into
``OUTDIR/figures/``:

* ``stress_strain.png`` (from ``trajectory.parquet``, onsets from
  ``events.csv``): shear stress against strain with the slip onsets
  marked, the vibration intensity rho (a panel of its own, and a shaded
  band over the others, if the run was shaken) and the compactivity chi
  against strain -- the layout of the paper's Fig. 3(a, b); for rate and
  state ``stress_displacement.png``: stress and the state theta against
  the load-point displacement.  The stress axis starts at 0 only when the
  stress does (from below half its peak);
* ``clock_advance.png`` (from ``clock_advance.parquet`` or ``.csv``): the
  clock advance of the first event after the pulse, in mean recurrences,
  against the pulse phase, one line per mechanism and amplitude (rho, or
  MPa for a stress pulse), triggered points (the event starts while the
  pulse lasts) filled; and against the amplitude at a few phases.  A table
  of before issue 12 (no ``mechanism`` column) is read as vibration;
* ``threshold.png`` (from ``threshold.parquet`` or ``.csv``): the
  triggering threshold against phase, per mechanism, with its bisection
  bracket; phases not triggered at the search's largest amplitude are
  drawn as arrows at it, phases where the baseline slips during the pulse
  on its own as crosses at 0;
* ``events.png`` (from ``events.csv`` with at least 3 events): stress drop
  and recurrence against event number;
* ``seismicity_rate.png`` (a ``model: seismicity-rate`` folder's
  ``trajectory.parquet``): the rate over the background R/r (log scale),
  the expected count against the background's r t, and the Coulomb stress
  change, against time;
* ``population.png`` (a population's folder: ``rate.csv``, ``events.csv``,
  ``summary.json``): (a) the rate against time in the run's bins with its
  Garwood interval and the theory beside it (``rate_theory_per_s``, where
  the run wrote it), the stress perturbations marked, static (steps) solid
  and dynamic (pulses, records, vibration) dashed; (b) the cumulative count
  and the theory's; (c) the rate change at each perturbation, per
  mechanism: Matthews & Reasenberg's beta of the rate after its start
  against the rate before, in equal windows bounded by the neighbouring
  perturbations (or the run's start and end) and, for a transient, by its
  own duration; |beta| = 2 marked, the rate ratio written;
  ``frequency_magnitude.png`` with magnitudes (``patch_radius``): the
  number of events of magnitude >= M, and the b-value (Aki 1965);
* ``ensemble.png`` (from the ``sweep.parquet`` of an ensemble of records,
  :mod:`triggering.sweeps.ensemble`): the triggering probability (binned,
  with the counts) and the clock advance against each peak measure of the
  records (PGV, peak dynamic stress, peak rho), per mechanism.

The figures share one style (column widths of Phys. Rev., serif text,
ticks inside, 300 dpi), set in a local ``matplotlib.rc_context``: the
caller's rcParams are untouched afterwards.  matplotlib is imported inside
the functions only, with the Agg canvas named explicitly (no pyplot, no
backend switch), so ``import triggering`` stays light.
"""
from __future__ import annotations

import sys

import json
import math
from pathlib import Path

FIGURE_DIR = "figures"
FIGURES = ("stress_strain.png", "stress_displacement.png", "clock_advance.png", "threshold.png", "events.png",
           "ensemble.png", "seismicity_rate.png", "population.png", "frequency_magnitude.png")
DPI = 300
MIN_EVENTS = 3
SINGLE_COLUMN, DOUBLE_COLUMN = 3.4, 7.0      # in (Phys. Rev.)

# Okabe & Ito's colour-blind-safe palette
COLORS = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#F0E442", "#000000")
VIBRATION_COLOR = "#E69F00"

TRAJECTORY_COLUMNS = ("shear_stress_MPa",)
EVENT_COLUMNS = ("event", "stress_drop_MPa", "recurrence_s")


def _model_of(outdir: Path) -> str:
    """The model a run folder was written by (its spec.yaml's; the default
    law's otherwise), without reading the spec (which may name files that
    are gone)."""
    from .laws import DEFAULT
    spec = outdir / "spec.yaml"
    model = DEFAULT
    if spec.is_file():
        import yaml
        try:
            model = (yaml.safe_load(spec.read_text()) or {}).get("model", DEFAULT)
        except (OSError, yaml.YAMLError, AttributeError):
            pass
    return model


def _law_of(outdir: Path):
    """The names of the law a run folder was written by, without loading
    the compiled model."""
    from .laws import DEFAULT, MODELS, names
    model = _model_of(outdir)
    return names(model if isinstance(model, str) and model in MODELS else DEFAULT)


CLOCK_COLUMNS = ("phase", "event_after", "clock_advance_norm", "triggered")
THRESHOLD_COLUMNS = ("mechanism", "phase", "threshold", "lower", "upper", "status")
ENSEMBLE_COLUMNS = ("mechanism", "triggered", "clock_advance_norm", "baseline_in_window", "status")
# the peak measures of an ensemble's records: column, axis label, log axis
PEAK_MEASURES = (("pgv_m_s", "Peak ground velocity PGV (m/s)"),
                 ("peak_stress_MPa", "Peak dynamic stress (MPa)"),
                 ("peak_rho", r"Peak vibration intensity $\rho$"))


class ReportError(ValueError):
    """Nothing to plot in a folder, or a file there that cannot be read."""


def style(dpi: int = DPI) -> dict:
    """The rcParams of every figure of a report."""
    from cycler import cycler
    return {
        "font.family": "serif", "font.serif": ["STIXGeneral", "DejaVu Serif"],
        "mathtext.fontset": "stix",
        "font.size": 8, "axes.labelsize": 8, "axes.titlesize": 8, "legend.fontsize": 7,
        "xtick.labelsize": 7, "ytick.labelsize": 7,
        "axes.linewidth": 0.6, "axes.prop_cycle": cycler(color=COLORS),
        "axes.formatter.use_mathtext": True, "axes.formatter.limits": (-3, 4),
        "lines.linewidth": 0.9, "lines.markersize": 3.5, "patch.linewidth": 0.6,
        "xtick.direction": "in", "ytick.direction": "in", "xtick.top": True, "ytick.right": True,
        "xtick.major.width": 0.6, "ytick.major.width": 0.6, "xtick.minor.width": 0.4,
        "ytick.minor.width": 0.4, "xtick.major.size": 3.0, "ytick.major.size": 3.0,
        "xtick.minor.size": 1.6, "ytick.minor.size": 1.6,
        "xtick.minor.visible": True, "ytick.minor.visible": True,
        "legend.frameon": False, "legend.handlelength": 1.6, "legend.borderaxespad": 0.3,
        "figure.dpi": 100, "savefig.dpi": dpi, "savefig.bbox": "tight", "savefig.pad_inches": 0.03,
    }


def report(outdir, *, dpi: int = DPI) -> list[Path]:
    """Write the figures that the files in ``outdir`` allow (see the module
    doc) into ``outdir/figures/``; returns their paths.  Figures of an
    earlier report that this one does not write are removed, other files
    there are left alone (:func:`triggering.outdir.publish`).  Raises
    :class:`ReportError` if there is nothing to plot, and
    :class:`~triggering.outdir.OutputError` if figures/ cannot be written."""
    outdir = Path(outdir)
    if not outdir.is_dir():
        raise ReportError(f"{outdir}: no such folder (expected the output folder of `triggering run`)")
    from .outdir import recover
    recover(outdir)                   # a run's commit cut short by a kill: finish it first
    if _model_of(outdir) == "seismicity-rate":
        data = _seismicity_inputs(outdir)
        plots = [("seismicity_rate.png", _seismicity_rate, (data["trajectory"], data["summary"]))]
    elif _is_population(outdir):
        data = _population_inputs(outdir)
        plots = [("population.png", _population, (data["rate"], data["events"], data["summary"]))]
        if "magnitude" in data["events"] and data["events"]["magnitude"].notna().sum() >= MIN_EVENTS:
            plots.append(("frequency_magnitude.png", _frequency_magnitude, (data["events"],)))
    else:
        data, plots = _inputs(outdir), None
    plots = _law_plots(data) if plots is None else plots
    if not plots:
        raise ReportError(f"{outdir}: nothing to plot: {_missing(outdir, data)}")
    return _draw(outdir, data, plots, dpi)


def _law_plots(data) -> list:
    """The figures of a run of a law (or a clock advance, an ensemble)."""
    plots = []
    if data["trajectory"] is not None:
        # named for what it shows: stress against the drive (strain; load-point displacement)
        plots.append(("stress_strain.png" if data["law"].drive == "strain" else "stress_displacement.png",
                      _stress_strain,
                      (data["trajectory"], data["events"], data["law"])))
    if data["clock"] is not None and (data["clock"]["event_after"] == 1).any():
        plots.append(("clock_advance.png", _clock_advance, (data["clock"], data["summary"])))
    if data["threshold"] is not None and len(data["threshold"]):
        plots.append(("threshold.png", _threshold, (data["threshold"], data["threshold_max"])))
    if data["events"] is not None and len(data["events"]) >= MIN_EVENTS:
        plots.append(("events.png", _events, (data["events"], data["trajectory"])))
    if data["ensemble"] is not None and _ensemble_measures(data["ensemble"]):
        plots.append(("ensemble.png", _ensemble, (data["ensemble"],)))
    return plots


def _draw(outdir: Path, data, plots, dpi: int) -> list[Path]:
    import matplotlib

    from .outdir import publish
    title = (data["summary"] or {}).get("name") or outdir.name
    # the report's figures are the "report" slot of figures/: its earlier
    # figures that this one does not draw go, anything else there stays
    with publish(outdir / FIGURE_DIR, "report") as st, matplotlib.rc_context(style(dpi)):
        for name, draw, args in plots:
            fig = _figure()
            draw(fig, *args)
            fig.savefig(st.file(name), metadata={"Title": f"{title}: {name[:-4].replace('_', ' ')}",
                                                 "Software": f"triggering {_version()} (matplotlib "
                                                             f"{matplotlib.__version__})"})
    return [st.final_path(n) for n in st.names]


# --- inputs -------------------------------------------------------------

def _read(path: Path, columns, reader):
    try:
        df = reader(path)
    except Exception as exc:          # pyarrow, pandas, OS errors alike
        raise ReportError(f"{path}: cannot read it: {exc}") from None
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise ReportError(f"{path}: missing column(s) {', '.join(missing)}")
    return df


def _inputs(outdir: Path) -> dict:
    import pandas as pd

    def opt(name, columns, reader):
        p = outdir / name
        return _read(p, columns, reader) if p.is_file() else None

    clock = opt("clock_advance.parquet", CLOCK_COLUMNS, pd.read_parquet)
    if clock is None:
        clock = opt("clock_advance.csv", CLOCK_COLUMNS, pd.read_csv)
    if clock is not None:
        clock = _clock_table(clock, outdir)
    threshold = opt("threshold.parquet", THRESHOLD_COLUMNS, pd.read_parquet)
    if threshold is None:
        threshold = opt("threshold.csv", THRESHOLD_COLUMNS, pd.read_csv)
    ensemble = None
    sweep = outdir / "sweep.parquet"
    if sweep.is_file():
        table = _read(sweep, (), pd.read_parquet)
        if "triggered" in table.columns:        # an ensemble of records; a plain sweep has no figure
            missing = [c for c in ENSEMBLE_COLUMNS if c not in table.columns]
            if missing:
                raise ReportError(f"{sweep}: missing column(s) {', '.join(missing)}")
            ensemble = table
    summary = _summary(outdir)
    law = _law_of(outdir)
    traj_columns = (law.drive, *TRAJECTORY_COLUMNS, law.report_lower[0])
    return {"trajectory": opt("trajectory.parquet", traj_columns, pd.read_parquet),
            "events": opt("events.csv", (*EVENT_COLUMNS, f"onset_{law.drive}"), pd.read_csv),
            "clock": clock, "summary": summary, "law": law, "threshold": threshold,
            "threshold_max": _threshold_max(outdir), "ensemble": ensemble}


def _summary(outdir: Path) -> dict | None:
    """The run folder's summary.json (None if it has none)."""
    p = outdir / "summary.json"
    if not p.is_file():
        return None
    try:
        return json.loads(p.read_text())
    except (OSError, ValueError) as exc:
        raise ReportError(f"{p}: cannot read it: {exc}") from None


def _seismicity_inputs(outdir: Path) -> dict:
    import pandas as pd

    from .seismicity.spec import TRAJECTORY_COLUMNS
    p = outdir / "trajectory.parquet"
    if not p.is_file():
        raise ReportError(f"{outdir}: nothing to plot: a seismicity-rate folder without "
                          "trajectory.parquet (outputs: [trajectory])")
    summary = _summary(outdir)
    return {"trajectory": _read(p, TRAJECTORY_COLUMNS, pd.read_parquet), "summary": summary}


def _is_population(outdir: Path) -> bool:
    """A population's folder: its spec.yaml has a population: block."""
    spec = outdir / "spec.yaml"
    if not (spec.is_file() and (outdir / "rate.csv").is_file()):
        return False
    import yaml
    try:
        return "population" in (yaml.safe_load(spec.read_text()) or {})
    except (OSError, yaml.YAMLError, TypeError):
        return False


RATE_COLUMNS = ("bin_start_s", "bin_end_s", "count", "rate_per_s", "rate_ci_low", "rate_ci_high")


def _population_parquet(path: Path):
    """The columns the population's figures draw, of its events.parquet
    (a catalog without events has none)."""
    import pandas as pd
    import pyarrow.parquet as pp
    names = pp.read_schema(path).names
    if not names:
        return pd.DataFrame({"onset_time_s": [], "slider": []})
    return pd.read_parquet(path, columns=[c for c in ("onset_time_s", "slider", "magnitude") if c in names])


def _population_inputs(outdir: Path) -> dict:
    import pandas as pd
    ev = outdir / "events.csv"
    pq = outdir / "events.parquet"     # a large population's (population/stream.py)
    if pq.is_file():
        events = _read(pq, ("onset_time_s", "slider"), _population_parquet)
    elif ev.is_file() and ev.stat().st_size > 1:
        events = _read(ev, ("onset_time_s", "slider"), pd.read_csv)
    else:
        events = pd.DataFrame({"onset_time_s": [], "slider": []})
    return {"rate": _read(outdir / "rate.csv", RATE_COLUMNS, pd.read_csv), "events": events,
            "summary": _summary(outdir) or {}}


def rate_changes(onsets, perturbations, t_start: float, t_end: float) -> list[dict]:
    """Matthews & Reasenberg's rate change at each perturbation
    (:func:`triggering.analysis.catalog.rate_change`) in two windows of
    equal length w before and after its start: a static step's as long
    as the neighbouring perturbations (or ``t_start``, ``t_end``) allow, a
    transient's (with an end) no longer than the transient itself, so
    that the slow decay of an earlier step's aftershocks does not read as
    the transient's effect.  Equal windows keep a steady trend from
    weighing on one side more.  Each perturbation's dict with ``split_s``,
    ``window_s``, ``beta``, ``rate_ratio`` and ``p_value`` (NaN where a
    window has no length)."""
    import numpy as np

    from .analysis.catalog import CatalogError, rate_change
    out = []
    for i, p in enumerate(perturbations):
        t = p["start_time_s"] if p.get("end_time_s") is not None else p["time_s"]
        lo = perturbations[i - 1]["time_s"] if i > 0 else t_start
        hi = perturbations[i + 1]["start_time_s"] if i + 1 < len(perturbations) else t_end
        w = min(t - lo, hi - t)
        if p.get("end_time_s") is not None:
            w = min(w, p["end_time_s"] - t)
        try:
            rc = rate_change(np.asarray(onsets, dtype=float), t, t - w, t + w)
            out.append({**p, "split_s": t, "window_s": w, "beta": rc.beta, "rate_ratio": rc.rate_ratio,
                        "p_value": rc.p_value})
        except CatalogError:
            out.append({**p, "split_s": t, "window_s": w, "beta": math.nan, "rate_ratio": math.nan,
                        "p_value": math.nan})
    return out


def _clock_table(clock, outdir: Path):
    """A clock-advance table with its mechanism and amplitude: one written
    before stress pulses (rho only, no mechanism) is vibration."""
    if "amplitude" not in clock.columns:
        if "rho" not in clock.columns:
            raise ReportError(f"{outdir / 'clock_advance.csv'}: missing column(s) amplitude (or rho)")
        clock = clock.assign(amplitude=clock["rho"])
    if "mechanism" not in clock.columns:
        clock = clock.assign(mechanism="vibration")
    if "kind" not in clock.columns:
        clock = clock.assign(kind="")
    return clock


def _threshold_max(outdir: Path):
    """The largest amplitude the threshold search tried (spec.yaml's
    clock_advance.threshold.max), None if unknown."""
    spec = outdir / "spec.yaml"
    if not spec.is_file():
        return None
    import yaml
    try:
        ca = (yaml.safe_load(spec.read_text()) or {}).get("clock_advance") or {}
        v = (ca.get("threshold") or {}).get("max")
    except (OSError, yaml.YAMLError, AttributeError):
        return None
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def _missing(outdir: Path, data: dict) -> str:
    ev = data["events"]
    why = ("no trajectory.parquet (written by `triggering run` when outputs include trajectory), "
           "no clock_advance.csv (a spec with clock_advance:), no sweep.parquet of an ensemble of "
           "records (a sweep with ensemble:), and ")
    if ev is None:
        why += f"no events.csv (>= {MIN_EVENTS} events give the event figure)"
    else:
        why += f"events.csv has {len(ev)} event{'s' * (len(ev) != 1)} (the event figure needs >= {MIN_EVENTS})"
    present = sorted(p.name for p in outdir.iterdir())
    return why + (f"; the folder holds {', '.join(present)}" if present else "; the folder is empty")


def _version() -> str:
    from . import __version__
    return __version__


# --- drawing ------------------------------------------------------------

def _figure():
    """A Figure on an explicit Agg canvas (no pyplot: no global figure
    manager, no backend selection)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _panel_label(ax, letter: str) -> None:
    """(a), (b), ... above the panel's top left corner, clear of the data."""
    ax.set_title(f"({letter})", loc="left", fontsize=8, fontweight="bold", pad=2.5)


def _time_unit(values) -> tuple[float, str]:
    """A factor and unit that put typical ``values`` (s) between 0.1 and 1000."""
    import numpy as np
    v = np.asarray(values, dtype=float)
    v = np.abs(v[np.isfinite(v) & (v != 0)])
    m = float(np.median(v)) if len(v) else 1.0
    for factor, unit in ((1.0, "s"), (1e3, "ms"), (1e6, r"$\mu$s")):
        if m * factor >= 0.1:
            return factor, unit
    return 1e9, "ns"


def _vibrated_spans(x, rho, merge: float = 5e-3) -> list[tuple[float, float]]:
    """Intervals of x where rho > 0; gaps shorter than ``merge`` of the x
    range (a record's quiet moments) are bridged."""
    import numpy as np
    on = np.asarray(rho) > 0
    if not on.any():
        return []
    edges = np.flatnonzero(np.diff(on.astype(np.int8)))
    starts = [0] if on[0] else []
    ends = []
    for e in edges:
        (ends if on[e] else starts).append(e if on[e] else e + 1)
    if on[-1]:
        ends.append(len(on) - 1)
    spans = []
    gap = merge * float(x[-1] - x[0])
    for a, b in zip(starts, ends):
        if spans and x[a] - spans[-1][1] <= gap:
            spans[-1] = (spans[-1][0], float(x[b]))
        else:
            spans.append((float(x[a]), float(x[b])))
    return spans


def _decade(v: float) -> int:
    return int(math.floor(math.log10(v))) if v > 0 else 0


def _stress_strain(fig, traj, events, law) -> None:
    """Paper Fig. 3(a, b): stress and the law's state (chi; theta) against
    the drive (strain; load-point displacement); rho between them."""
    import numpy as np
    from matplotlib.ticker import MaxNLocator

    drive_label, scale = law.report_drive
    x = scale * traj[law.drive].to_numpy()
    s = traj["shear_stress_MPa"].to_numpy()
    rho = traj["rho"].to_numpy() if "rho" in traj else np.zeros_like(x)
    shaken = bool(np.nanmax(rho, initial=0.0) > 0)
    ratios = [3, 1.2, 2] if shaken else [3, 2]
    fig.set_size_inches(SINGLE_COLUMN, 3.9 if shaken else 3.2)
    axes = fig.subplots(len(ratios), 1, sharex=True, gridspec_kw={"height_ratios": ratios})
    ax_s, ax_c = axes[0], axes[-1]

    ax_s.plot(x, s, color=COLORS[0], lw=0.7, label="shear stress")
    if events is not None and len(events):
        xo = scale * events[f"onset_{law.drive}"].to_numpy(dtype=float)
        ax_s.plot(xo, np.interp(xo, x, s), ls="none", marker="v", ms=2.4, mfc=COLORS[1],
                  mec="none", label=f"slip onset ({len(events)})")
    ax_s.set_ylabel("Shear stress $s$ (MPa)")
    # from 0 when the stress comes from near 0 (the first loading, Fig. 3); else the
    # axis fits the data (a 0.1 MPa velocity-step excursion at 3.3 MPa stays visible)
    if np.nanmin(s, initial=np.inf) < 0.5 * np.nanmax(s, initial=0.0):
        ax_s.set_ylim(bottom=0.0)
    ax_s.legend(loc="best", ncols=1)

    if shaken:
        ax_r = axes[1]
        e = _decade(rho.max())
        ax_r.fill_between(x, 0.0, rho / 10.0 ** e, color=VIBRATION_COLOR, alpha=0.45, lw=0)
        ax_r.plot(x, rho / 10.0 ** e, color=VIBRATION_COLOR, lw=0.4)
        ax_r.set_ylabel(r"$\rho$" + (rf" ($10^{{{e}}}$)" if e else ""))
        ax_r.set_ylim(0.0, 1.15 * rho.max() / 10.0 ** e)
        ax_r.yaxis.set_major_locator(MaxNLocator(3))
        for a, b in _vibrated_spans(x, rho):
            for ax in (ax_s, ax_c):
                ax.axvspan(a, b, color=VIBRATION_COLOR, alpha=0.12, lw=0, zorder=0)

    column, label, log = law.report_lower
    ax_c.plot(x, traj[column].to_numpy(), color=COLORS[2], lw=0.7)
    ax_c.set_ylabel(label)
    if log:
        ax_c.set_yscale("log")
    ax_c.set_xlabel(drive_label)
    ax_c.set_xlim(x[0], x[-1])
    for ax, letter in zip(axes, "abc"):
        _panel_label(ax, letter)
    fig.align_ylabels(axes)


def _seismicity_rate(fig, traj, summary) -> None:
    """(a) R/r against time (log scale; 1 is the background), (b) the
    expected count with the background's r t beside it, (c) the Coulomb
    stress change."""
    import numpy as np

    t = traj["time_s"].to_numpy(dtype=float)
    span = float(t[-1] - t[0]) if len(t) > 1 else 1.0
    factor, unit = next(((1 / s, u) for s, u in ((365.25 * 86400, "yr"), (86400, "d"), (3600, "h"),
                                                 (60, "min")) if span >= 3 * s), (1.0, "s"))
    x = t * factor
    fig.set_size_inches(SINGLE_COLUMN, 4.2)
    ax_r, ax_n, ax_s = fig.subplots(3, 1, sharex=True)
    ratio = traj["seismicity_rate_ratio"].to_numpy(dtype=float)
    ax_r.plot(x, ratio, color=COLORS[0])
    ax_r.axhline(1.0, color="0.6", lw=0.5, ls="--")
    if np.all(ratio > 0):
        ax_r.set_yscale("log")
    ax_r.set_ylabel("Rate over background $R/r$")
    ax_n.plot(x, traj["expected_count"], color=COLORS[0], label="expected count")
    if summary and summary.get("background_count") is not None and summary.get("final_time_s"):
        r = summary["background_count"] / summary["final_time_s"]
        ax_n.plot(x, r * (t - t[0]), color="0.5", ls="--", label="background $r t$")
        ax_n.legend(loc="upper left")
    ax_n.set_ylabel("Expected count $N$")
    ax_s.plot(x, traj["stress_change_MPa"], color=COLORS[1])
    ax_s.set_ylabel(r"Coulomb $\Delta S$ (MPa)")
    ax_s.set_xlabel(f"Time ({unit})")
    for ax, letter in zip((ax_r, ax_n, ax_s), "abc"):
        _panel_label(ax, letter)
    if summary and summary.get("aftershock_duration_s"):
        ta = summary["aftershock_duration_s"]
        fig.suptitle(f"$t_a$ = {ta / (365.25 * 86400):.4g} yr" if ta > 365.25 * 86400 else
                     f"$t_a$ = {ta / 3600:.4g} h", fontsize=7)


def _time_axis(span: float) -> tuple[float, str]:
    """A factor and unit for a time axis spanning ``span`` seconds."""
    return next(((1 / s, u) for s, u in ((365.25 * 86400, "yr"), (86400, "d"), (3600, "h"), (60, "min"))
                 if span >= 3 * s), (1.0, "s"))


MECHANISM_STYLE = {"static": dict(color=COLORS[0], ls="-"), "dynamic": dict(color=COLORS[1], ls="--")}


def _population(fig, rate, events, summary) -> None:
    """A population's (a) rate with the theory, (b) cumulative count, (c)
    rate change per perturbation and mechanism (see the module doc)."""
    import numpy as np

    a, b = rate["bin_start_s"].to_numpy(dtype=float), rate["bin_end_s"].to_numpy(dtype=float)
    t0 = float(summary.get("start_time_s", a[0]))
    t1 = float(summary.get("end_time_s", b[-1]))
    factor, unit = _time_axis(t1 - t0)
    pert = summary.get("perturbations") or []
    changes = rate_changes(events["onset_time_s"], pert, t0, t1) if pert else []
    fig.set_size_inches(SINGLE_COLUMN, 5.2 if changes else 3.6)
    axes = fig.subplots(3 if changes else 2, 1, gridspec_kw={"height_ratios": [3, 2, 2][:3 if changes else 2]})
    ax_r, ax_n = axes[0], axes[1]
    edges = np.r_[a, b[-1]] * factor
    widths = b - a
    geometric = len(widths) > 2 and widths[-1] > 1.5 * widths[0]
    r = rate["rate_per_s"].to_numpy(dtype=float)
    ax_r.stairs(r, edges, color=COLORS[0], lw=0.8, label=f"catalog ({int(rate['count'].sum())} events)")
    ax_r.stairs(rate["rate_ci_high"].to_numpy(dtype=float), edges, baseline=rate["rate_ci_low"].to_numpy(
        dtype=float), fill=True, color=COLORS[0], alpha=0.2, lw=0, label="95 % interval")
    theory = "rate_theory_per_s" in rate and rate["rate_theory_per_s"].notna().any()
    if theory:
        ax_r.stairs(rate["rate_theory_per_s"].to_numpy(dtype=float), edges, color="k", lw=0.7, ls=":",
                    label="theory")
    if (r > 0).sum() >= 2 and r[r > 0].max() > 30 * r[r > 0].min():
        ax_r.set_yscale("log")
    ax_r.set_ylabel("Rate (events/s)")
    ax_r.legend(loc="best")
    t = np.sort(events["onset_time_s"].to_numpy(dtype=float))
    ax_n.step(np.r_[t0, t, t1] * factor, np.r_[0, np.arange(1, len(t) + 1), len(t)], where="post",
              color=COLORS[0], label="catalog")
    if theory:
        n_th = np.r_[0.0, np.cumsum(rate["rate_theory_per_s"].to_numpy(dtype=float) * widths)]
        ax_n.plot(edges, n_th + np.count_nonzero(t < a[0]), color="k", lw=0.7, ls=":", label="theory")
        ax_n.legend(loc="upper left")
    ax_n.set_ylabel("Cumulative count")
    for ax in (ax_r, ax_n):
        for p in pert:
            ax.axvline(p["time_s"] * factor, lw=0.5, alpha=0.7, **MECHANISM_STYLE[p["mechanism"]])
        ax.set_xlim(edges[0] if geometric else t0 * factor, t1 * factor)
        if geometric and edges[0] > 0:
            ax.set_xscale("log")
        ax.set_xlabel(f"Time ({unit})")
    if changes:
        ax_c = axes[2]
        x = np.arange(len(changes))
        beta = np.array([c["beta"] for c in changes], dtype=float)
        for m, st in MECHANISM_STYLE.items():
            sel = [i for i, c in enumerate(changes) if c["mechanism"] == m]
            if sel:
                ax_c.bar(x[sel], np.nan_to_num(beta[sel]), color=st["color"], width=0.6, label=m)
        for i, c in enumerate(changes):
            if math.isfinite(c["rate_ratio"]):
                ax_c.annotate(f"x{c['rate_ratio']:.3g}", (i, np.nan_to_num(beta[i])), ha="center",
                              va="bottom" if beta[i] >= 0 else "top", fontsize=6)
        ax_c.set_xlim(-1.0, len(changes))
        ax_c.margins(y=0.25)
        for y in (-2, 2):
            ax_c.axhline(y, color="0.5", lw=0.5, ls="--")
        ax_c.axhline(0, color="k", lw=0.5)
        ax_c.set_xticks(x, [f"{c['component']} {c['kind']}\n{c['time_s'] * factor:.3g} {unit}"
                            for c in changes], fontsize=6)
        ax_c.minorticks_off()
        ax_c.set_ylabel(r"Rate change $\beta$")
        ax_c.legend(loc="best")
    for ax, letter in zip(axes, "abc"):
        _panel_label(ax, letter)
    fig.align_ylabels(axes)


def _frequency_magnitude(fig, events) -> None:
    """N(>= M) against M (log scale) and the b-value of the magnitudes
    above the smallest (Aki 1965, :func:`triggering.analysis.catalog.b_value`)."""
    import numpy as np

    from .analysis.catalog import b_value
    m = np.sort(events["magnitude"].to_numpy(dtype=float))
    m = m[np.isfinite(m)]
    fig.set_size_inches(SINGLE_COLUMN, 2.6)
    ax = fig.subplots()
    n = len(m) - np.arange(len(m))
    ax.plot(m, n, ls="none", marker="o", ms=2.0, mfc=COLORS[0], mec="none", label=f"{len(m)} events")
    bv = b_value(m, float(m[0]))
    mm = np.linspace(m[0], m[-1], 50)
    ax.plot(mm, len(m) * 10 ** (-bv.b * (mm - m[0])), color="k", lw=0.7, ls=":",
            label=rf"b = {bv.b:.3g} $\pm$ {bv.b_se:.2g}")
    ax.set_yscale("log")
    ax.set_xlabel("Magnitude $M_w$")
    ax.set_ylabel(r"Events with $M \geq M_w$")
    ax.legend(loc="best")


def _events(fig, events, traj) -> None:
    """Stress drop and recurrence against event number; the first event
    (first loading), events still open at the end, and events whose onset
    falls where rho exceeds 1 % of its peak are marked."""
    import numpy as np
    from matplotlib.ticker import MaxNLocator

    n = events["event"].to_numpy()
    drop = events["stress_drop_MPa"].to_numpy(dtype=float)
    rec = events["recurrence_s"].to_numpy(dtype=float)
    open_end = (~np.isfinite(events["end_time_s"].to_numpy(dtype=float))
                if "end_time_s" in events else np.zeros(len(n), bool))
    shaken = np.zeros(len(n), bool)
    if traj is not None and "rho" in traj and traj["rho"].max() > 0 and "onset_time_s" in events:
        r = np.interp(events["onset_time_s"].to_numpy(dtype=float), traj["time_s"], traj["rho"])
        shaken = r > 0.01 * traj["rho"].max()
    factor, unit = _time_unit(rec)

    fig.set_size_inches(SINGLE_COLUMN, 3.2)
    ax_d, ax_r = fig.subplots(2, 1, sharex=True)
    first = n == n.min()
    plain = ~first & ~open_end & ~shaken
    groups = [(plain, dict(marker="o", mfc=COLORS[0], mec=COLORS[0]), "slip event"),
              (shaken & ~first & ~open_end, dict(marker="o", mfc=VIBRATION_COLOR, mec=VIBRATION_COLOR),
               "onset under vibration"),
              (first, dict(marker="s", mfc="none", mec="k"), "first loading"),
              (open_end & ~first, dict(marker="o", mfc="none", mec=COLORS[0]), "open at the end of the run")]
    for ax, y, u in ((ax_d, drop, "MPa"), (ax_r, rec * factor, unit)):
        top = _off_scale(y, first)
        ax.plot(n, y if top is None else np.where(first, top, y), color="0.6", lw=0.5, zorder=1,
                clip_on=False)
        for mask, kw, label in groups:
            if mask is first and top is not None:
                # drawn on the top edge; its value goes into the legend
                label += f" ({y[first][0]:.3g} {u}, off scale)"
                ax.plot(n[first], [top], ls="none", ms=3.0, mew=0.6, zorder=3, clip_on=False,
                        label=label, **kw)
            elif mask.any():
                ax.plot(n[mask], y[mask], ls="none", ms=3.0, mew=0.6, zorder=2, label=label, **kw)
        if top is None:                  # from 0, with headroom above the largest value
            finite = y[np.isfinite(y)]
            top = 1.08 * float(finite.max()) if len(finite) and finite.max() > 0 else 1.0
        ax.set_ylim(0.0, top)
    ax_d.set_ylabel(r"Stress drop $\Delta s$ (MPa)")
    ax_r.set_ylabel(f"Recurrence $T$ ({unit})")
    ax_r.set_xlabel("Event number")
    ax_d.set_xlim(0.3, n.max() + 0.7)
    ax_r.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax_d.legend(loc="best")
    for ax, letter in ((ax_d, "a"), (ax_r, "b")):
        _panel_label(ax, letter)
    fig.align_ylabels([ax_d, ax_r])


def _off_scale(y, first):
    """The axis top if the first-loading event dwarfs the others (more than
    3 times the largest other: the yield of the virgin gouge is often 5-10
    times a cycle's stress drop), else None."""
    import numpy as np
    rest = y[~first & np.isfinite(y)]
    if not len(rest) or not (first & np.isfinite(y) & (y > 3.0 * rest.max())).any():
        return None
    return 1.3 * float(rest.max())


def _rho_label(rho: float, prefix: str = r"\rho = ") -> str:
    r"""5e-4 as $\rho = 5 \times 10^{-4}$."""
    e = _decade(rho)
    mant = f"{rho / 10 ** e:.2g}"
    return rf"${prefix}{mant} \times 10^{{{e}}}$" if mant != "1" else rf"${prefix}10^{{{e}}}$"


def _unit_of(mechanism: str) -> str:
    """The unit of a mechanism's amplitude: rho (dimensionless) or MPa."""
    return "rho" if mechanism == "vibration" else "MPa"


PULSE_KINDS = {"step": "step", "gaussian": "Gaussian", "hann": "Hann", "window": "window",
               "tukey": "Tukey"}


def _amplitude_label(mechanism: str, amplitude: float, several: bool, kind: str | None = None) -> str:
    """A line's label: the pulse kind and its peak, "Hann, rho = 5e-4",
    "step, 0.05 MPa" (prefixed by the mechanism when the figure holds
    several)."""
    head = (f"{mechanism}, " if several else "") + (f"{PULSE_KINDS.get(kind, kind)}, " if kind else "")
    if mechanism == "vibration":
        return head + _rho_label(amplitude)
    return head + f"{amplitude:.3g} MPa"


def _pick_phases(phases, k: int = 4) -> list[float]:
    """Up to ``k`` phases spread over the sorted ``phases``."""
    import numpy as np
    phases = sorted(phases)
    if len(phases) <= k:
        return phases
    idx = np.unique(np.round(np.linspace(0, len(phases) - 1, k)).astype(int))
    return [phases[i] for i in idx]


def _clock_advance(fig, table, summary) -> None:
    """Clock advance of the first event after the pulse against phase (one
    line per mechanism and amplitude) and against the amplitude (one line
    per mechanism and phase; a panel per unit, rho or MPa)."""
    import numpy as np
    from matplotlib.lines import Line2D
    from matplotlib.ticker import NullLocator

    first = table[table["event_after"] == 1].sort_values(["mechanism", "amplitude", "phase"])
    kinds = first["kind"] if "kind" in first else [None] * len(first)
    lines = list(dict.fromkeys(zip(first["mechanism"], first["amplitude"], kinds)))
    mechanisms = list(dict.fromkeys(first["mechanism"]))
    units = list(dict.fromkeys(_unit_of(m) for m in mechanisms))
    phases = sorted(first["phase"].unique())
    swept = [u for u in units
             if first[first["mechanism"].map(_unit_of) == u]["amplitude"].nunique() > 1]
    by_phase = len(phases) > 1 or not swept
    n = int(by_phase) + len(swept)
    fig.set_size_inches(DOUBLE_COLUMN if n > 1 else SINGLE_COLUMN, 2.6)
    axes = list(np.atleast_1d(fig.subplots(1, n, sharey=True)))
    ylabel = r"Clock advance $\Delta t_1 / \bar{T}$"
    if summary and summary.get("mean_recurrence_s"):
        f, u = _time_unit([summary["mean_recurrence_s"]])
        ylabel += rf"  ($\bar{{T}}$ = {summary['mean_recurrence_s'] * f:.3g} {u})"

    def draw(ax, x, y, trig, color, marker, label):
        ok = np.isfinite(y)
        ax.plot(x[ok], y[ok], color=color, lw=0.9, marker=marker, ms=3.6, mfc="white", mec=color,
                mew=0.8, label=label)
        ax.plot(x[ok & trig], y[ok & trig], ls="none", marker=marker, ms=3.6, mfc=color, mec=color,
                mew=0.8)

    markers = "osD^v<>p"
    several = len(mechanisms) > 1
    k = 0
    if by_phase:
        ax = axes[k]
        k += 1
        for i, (mech, amp, kind) in enumerate(lines):
            g = first[(first["mechanism"] == mech) & (first["amplitude"] == amp)]
            if kind is not None:
                g = g[g["kind"] == kind]
            draw(ax, g["phase"].to_numpy(float), g["clock_advance_norm"].to_numpy(float),
                 g["triggered"].to_numpy(bool), COLORS[i % len(COLORS)],
                 markers[mechanisms.index(mech) % len(markers)], _amplitude_label(mech, amp, several, kind))
        ax.set_xlabel(r"Pulse phase $\phi$ in the cycle")
        ax.set_xlim(0.0, 1.0)
    for unit in swept:
        ax = axes[k]
        k += 1
        sub = first[first["mechanism"].map(_unit_of) == unit]
        amps = np.array(sorted(sub["amplitude"].unique()), dtype=float)
        # rho spans decades (log axis, ticks at the values); stresses may be signed (linear)
        log = bool((amps > 0).all())
        sel = _pick_phases(phases)
        i = 0
        for mech in dict.fromkeys(sub["mechanism"]):
            for phi in sel:
                g = sub[(sub["mechanism"] == mech) & (sub["phase"] == phi)].sort_values("amplitude")
                label = (f"{mech}, " if several else "") + rf"$\phi = {phi:g}$"
                draw(ax, g["amplitude"].to_numpy(float), g["clock_advance_norm"].to_numpy(float),
                     g["triggered"].to_numpy(bool), COLORS[(i + 2) % len(COLORS)],
                     markers[mechanisms.index(mech) % len(markers)], label)
                i += 1
        if log:
            ax.set_xscale("log")
            ax.set_xlim(amps.min() / 1.5, amps.max() * 1.5)
            if unit == "rho":
                ax.xaxis.set_minor_locator(NullLocator())
                ax.set_xticks(amps, [_rho_label(r, "") for r in amps])
        if unit == "rho":
            ax.set_xlabel(r"Peak vibration intensity $\rho$")
        else:
            comps = sorted({m.split()[0] for m in sub["mechanism"]})
            ax.set_xlabel(f"Peak {' / '.join(comps)} stress perturbation (MPa)")
    for ax in axes:
        ax.axhline(0.0, color="0.5", lw=0.5, ls="--", zorder=0)
    axes[0].set_ylabel(ylabel)
    # marker fill is the triggered flag: a key of its own
    key = [Line2D([], [], ls="none", marker="o", mfc="0.3", mec="0.3", ms=3.6, label="triggered (during the pulse)"),
           Line2D([], [], ls="none", marker="o", mfc="white", mec="0.3", ms=3.6, label="not triggered")]
    for i, ax in enumerate(axes):
        h, l = ax.get_legend_handles_labels()
        extra = key if i == 0 else []
        ax.legend(h + extra, l + [e.get_label() for e in extra], loc="best", fontsize=6.5)
    if n > 1:
        for ax, letter in zip(axes, "abcd"):
            _panel_label(ax, letter)


def _threshold(fig, table, t_max) -> None:
    """The triggering threshold against phase, one line per mechanism (and
    pulse kind), the bisection bracket as an error bar.  A phase not
    triggered at the largest amplitude tried is an arrow at it (at the
    axis top if that is unknown); one where the baseline slips during the
    pulse without it is a cross at 0.  A panel per unit (rho, MPa)."""
    import numpy as np
    from matplotlib.lines import Line2D

    table = table.copy()
    if "kind" not in table.columns:
        table["kind"] = ""
    groups = list(dict.fromkeys(zip(table["mechanism"], table["kind"])))
    units = list(dict.fromkeys(_unit_of(m) for m, _ in groups))
    fig.set_size_inches(SINGLE_COLUMN * (1 if len(units) == 1 else 2), 2.6)
    axes = list(np.atleast_1d(fig.subplots(1, len(units))))
    markers = "osD^v<>p"
    notes = set()
    for j, unit in enumerate(units):
        ax = axes[j]
        mine = [g for g in groups if _unit_of(g[0]) == unit]
        found = table[(table["status"] == "success") & table["mechanism"].map(lambda m: _unit_of(m) == unit)]
        sign = -1.0 if len(found) and (found["threshold"] < 0).all() else 1.0
        top = t_max if t_max is not None else (
            1.3 * float(np.nanmax(np.abs(found["threshold"]))) if len(found) else 1.0)
        for i, (mech, kind) in enumerate(mine):
            c, m = COLORS[(i + groups.index((mech, kind))) % len(COLORS)], markers[i % len(markers)]
            g = table[(table["mechanism"] == mech) & (table["kind"] == kind)].sort_values("phase")
            ok = g[g["status"] == "success"]
            y = sign * ok["threshold"].to_numpy(float)
            lo, hi = sign * ok["lower"].to_numpy(float), sign * ok["upper"].to_numpy(float)
            yerr = np.vstack([np.abs(y - lo), np.abs(hi - y)])
            label = mech + (f" ({kind})" if kind else "")
            ax.errorbar(ok["phase"], y, yerr=yerr, color=c, marker=m, ms=3.6, mfc=c, mec=c, lw=0.9,
                        elinewidth=0.6, capsize=1.5, label=label)
            never = g[g["status"] == "not triggered at max"]
            if len(never):
                ax.plot(never["phase"], np.full(len(never), top), ls="none", marker="^", ms=4.5,
                        mfc="white", mec=c, mew=0.8, clip_on=False, zorder=3)
                notes.add("never")
            alone = g[g["status"] == "slips during the pulse without it"]
            if len(alone):
                ax.plot(alone["phase"], np.zeros(len(alone)), ls="none", marker="x", ms=4.0, color=c,
                        mew=0.9, clip_on=False, zorder=3)
                notes.add("alone")
        ax.set_xlim(0.0, 1.0)
        ax.set_ylim(0.0, top * 1.08)
        ax.set_xlabel(r"Pulse phase $\phi$ in the cycle")
        what = r"peak $\rho$" if unit == "rho" else ("|amplitude| (MPa)" if sign < 0 else "amplitude (MPa)")
        ax.set_ylabel(f"Triggering threshold, {what}")
        h, l = ax.get_legend_handles_labels()
        if j == 0:
            extra = []
            if "never" in notes:
                label = "not triggered at max" + (f" ({t_max:.3g})" if t_max is not None else "")
                extra.append(Line2D([], [], ls="none", marker="^", mfc="white", mec="0.3", ms=4.5,
                                    label=label))
            if "alone" in notes:
                extra.append(Line2D([], [], ls="none", marker="x", color="0.3", ms=4.0,
                                    label="slips during the pulse without it"))
            h, l = h + extra, l + [e.get_label() for e in extra]
        ax.legend(h, l, loc="best", fontsize=6.5)
    if len(axes) > 1:
        for ax, letter in zip(axes, "ab"):
            _panel_label(ax, letter)


def _ensemble_measures(table) -> list[tuple[str, str]]:
    """The peak measures an ensemble's table has a positive value of."""
    import numpy as np
    ok = table[table["status"] == "success"]
    out = []
    for col, label in PEAK_MEASURES:
        if col in ok.columns:
            v = ok[col].to_numpy(dtype=float)
            if (np.isfinite(v) & (v > 0)).any():
                out.append((col, label))
    return out


def _bins(x, n_max: int = 6):
    """Edges of the bins of the positive ``x``: one per distinct value when
    there are at most ``n_max`` (a sweep's amplitudes, a few records),
    else ``n_max`` bins, geometric when x spans more than a factor 3 (of
    about 3 points or more each).  Returns (edges, log axis)."""
    import numpy as np
    x = x[np.isfinite(x) & (x > 0)]
    u = np.unique(x)
    log = bool(u[-1] > 3.0 * u[0])
    if len(u) <= n_max:
        mids = np.sqrt(u[:-1] * u[1:]) if log else 0.5 * (u[:-1] + u[1:])
        return np.concatenate([[u[0] * (1 - 1e-9)], mids, [u[-1] * (1 + 1e-9)]]), log
    n = int(max(1, min(n_max, len(x) // 3)))
    edges = np.geomspace(u[0], u[-1], n + 1) if log else np.linspace(u[0], u[-1], n + 1)
    edges[0], edges[-1] = edges[0] * (1 - 1e-9), edges[-1] * (1 + 1e-9)
    return edges, log


def triggering_probability(table, measure: str):
    """The triggering probability of an ensemble's points (rows of its
    sweep.parquet with status success) in bins of the peak ``measure``
    (:func:`_bins`), per mechanism: one row per (mechanism, bin) with the
    (geometric) mean of the bin's measure ``x``, ``n`` points,
    ``triggered`` of them, ``probability`` = triggered / n and
    ``baseline_probability``, the share whose baseline slips in the window
    on its own.  The numbers ``ensemble.png`` draws."""
    import numpy as np
    import pandas as pd

    ok = table[table["status"] == "success"]
    x_all = ok[measure].to_numpy(dtype=float)
    if not (np.isfinite(x_all) & (x_all > 0)).any():
        return pd.DataFrame(columns=["mechanism", "x", "n", "triggered", "probability",
                                     "baseline_probability"])
    edges, log = _bins(x_all)
    rows = []
    for mech in sorted(ok["mechanism"].unique()):
        g = ok[ok["mechanism"] == mech]
        x = g[measure].to_numpy(dtype=float)
        keep = np.isfinite(x) & (x > 0)
        x, trig = x[keep], g["triggered"].to_numpy(bool)[keep]
        alone = g["baseline_in_window"].to_numpy(bool)[keep]
        k = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, len(edges) - 2)
        for b in range(len(edges) - 1):
            sel = k == b
            if sel.any():
                rows.append({"mechanism": mech,
                             "x": float(np.exp(np.log(x[sel]).mean()) if log else x[sel].mean()),
                             "n": int(sel.sum()), "triggered": int(trig[sel].sum()),
                             "probability": float(trig[sel].mean()),
                             "baseline_probability": float(alone[sel].mean())})
    out = pd.DataFrame(rows)
    out.attrs["log"] = log
    return out


def _ensemble(fig, table) -> None:
    """An ensemble of records: per peak measure (a column each), the
    triggering probability in bins of the measure with the counts
    (triggered / points) written at each, and the same for the baseline's
    own slips in the window (the chance of one without any shaking); below,
    the clock advance of the first slip after the record begins, each
    point, triggered ones filled.  One colour per mechanism."""
    import numpy as np
    from matplotlib.lines import Line2D

    ok = table[table["status"] == "success"]
    measures = _ensemble_measures(table)
    mechanisms = sorted(ok["mechanism"].unique())
    fig.set_size_inches(min(DOUBLE_COLUMN, 2.5 * len(measures) + 0.6), 4.2)
    axes = np.asarray(fig.subplots(2, len(measures), sharex="col", squeeze=False))
    markers = "osD^v<>p"
    for j, (col, label) in enumerate(measures):
        ax_p, ax_c = axes[0, j], axes[1, j]
        prob = triggering_probability(table, col)
        log = bool(prob.attrs.get("log", False))
        for i, mech in enumerate(mechanisms):
            c, m = COLORS[i % len(COLORS)], markers[i % len(markers)]
            pr = prob[prob["mechanism"] == mech]
            if len(pr):
                ax_p.plot(pr["x"], pr["probability"], color=c, marker=m, ms=3.6, lw=0.9, label=mech)
                ax_p.plot(pr["x"], pr["baseline_probability"], color=c, ls=":", lw=0.8, marker=m,
                          ms=2.8, mfc="white")
                for xi, pi, kt, kn in zip(pr["x"], pr["probability"], pr["triggered"], pr["n"]):
                    ax_p.annotate(f"{kt}/{kn}", (xi, pi), textcoords="offset points", xytext=(0, 4),
                                  ha="center", fontsize=5.5, color=c)
            g = ok[ok["mechanism"] == mech]
            x = g[col].to_numpy(dtype=float)
            y = g["clock_advance_norm"].to_numpy(dtype=float)
            trig = g["triggered"].to_numpy(bool)
            ax_c.plot(x[~trig], y[~trig], ls="none", marker=m, ms=3.2, mfc="white", mec=c, mew=0.7)
            ax_c.plot(x[trig], y[trig], ls="none", marker=m, ms=3.2, mfc=c, mec=c, mew=0.7)
        ax_p.set_ylim(-0.04, 1.12)
        ax_c.axhline(0.0, color="0.5", lw=0.5, ls="--", zorder=0)
        if log:
            from matplotlib.ticker import NullFormatter
            ax_c.set_xscale("log")
            ax_c.xaxis.set_minor_formatter(NullFormatter())   # a decade or less: no crowded labels
        ax_c.set_xlabel(label)
        _panel_label(ax_p, "abcdef"[j])
        _panel_label(ax_c, "abcdef"[j + len(measures)])
    axes[0, 0].set_ylabel("Triggering probability")
    axes[1, 0].set_ylabel(r"Clock advance $\Delta t_1 / \bar{T}$")
    h, l = axes[0, 0].get_legend_handles_labels()
    key = [Line2D([], [], color="0.3", ls=":", marker="o", ms=2.8, mfc="white", lw=0.8,
                  label="baseline slips in the window"),
           Line2D([], [], ls="none", marker="o", mfc="0.3", mec="0.3", ms=3.2,
                  label="triggered (during the strong motion)"),
           Line2D([], [], ls="none", marker="o", mfc="white", mec="0.3", ms=3.2, label="not triggered")]
    axes[0, 0].legend(h + key[:1], l + [key[0].get_label()], loc="upper left", fontsize=6)
    axes[1, 0].legend(key[1:], [e.get_label() for e in key[1:]], loc="best", fontsize=6)


class _CallableModule(type(sys.modules[__name__])):
    """``triggering.report(outdir)``: the package exports the function under
    this module's name, and importing the module rebinds that name to it;
    the module, called, is the function."""

    def __call__(self, outdir, **options):
        return report(outdir, **options)


sys.modules[__name__].__class__ = _CallableModule
