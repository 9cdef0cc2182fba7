"""Fig. 8: the phase diagram -- where stick-slip occurs in (shear rate,
pressure) without vibration and at rho = 5e-4 and 2e-3, and what vibration
does to it, from the sweep ``experiments/paper/fig8.yaml``.

The cells are the categories of :func:`triggering.analysis.phase.phase_cells`
(the caption's shading: pink where vibration suppresses stick-slip, yellow
where it amplifies it, magenta and green where only one intensity keeps
it); the lines are the stick-slip boundary at each rho; the markers are the
scenes of Figs. 3 (blue circles) and 6 (red squares).
"""
from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

TITLE = "stick-slip phase diagram without and with vibration"

RATE, PRESSURE, RHO = "loading.0.shear_rate", "pressure", "vibration.0.rho"
# the caption's shading; the rest light neutrals
SHADES = {"suppressed": "#F4A3B4", "amplified": "#F6E27F", "only 0.0005": "#C85BBE",
          "only 0.002": "#5BBF6A", "partly suppressed": "#C9A0DC", "unchanged or weakened": "#C9D7E8",
          "induced": "#9ED9E8", "failed": "#555555"}
LABELS = {"suppressed": "vibration suppresses", "amplified": "vibration amplifies",
          "only 0.0005": r"only $\rho = 5\times10^{-4}$ keeps it",
          "only 0.002": r"only $\rho = 2\times10^{-3}$ keeps it",
          "partly suppressed": "some intensities suppress",
          "unchanged or weakened": "vibration does not amplify",
          "induced": "only under vibration", "failed": "a point failed"}
BOUNDARY_STYLES = ("-", "--", ":")
SCENES = {"Fig. 3": ((100.0, 40.0), (100.0, 60.0)), "Fig. 6": ((240.0, 45.0), (240.0, 50.0))}


def load_spec(path):
    """The sweep spec; it must sweep the shear rate, pressure and rho of
    the diagram's axes and cells."""
    from ..experiment.load import SpecError
    from ..sweeps import load_sweep
    sweep = load_sweep(path)
    missing = [k for k in (RATE, PRESSURE, RHO) if k not in sweep.keys]
    if missing:
        raise SpecError(str(path), "sweep", f"the phase diagram needs the keys {RATE}, {PRESSURE} and "
                        f"{RHO} swept; missing: {', '.join(missing)}")
    return sweep


def compute(spec, workdir=None, progress: bool = False, **options) -> dict:
    """Run the sweep (resuming from ``workdir/fig8-sweep`` if given, else in
    a temporary folder) and tabulate its cells."""
    from ..analysis.phase import phase_cells
    from ..sweeps import run_sweep

    if workdir is None:
        with tempfile.TemporaryDirectory(prefix="fig8-") as tmp:
            res = run_sweep(spec, tmp, progress=progress, **options)
    else:
        res = run_sweep(spec, Path(workdir) / "fig8-sweep", progress=progress, **options)
    if len(res.failed):
        first = res.failed.iloc[0]
        raise RuntimeError(f"{spec.source}: {len(res.failed)} sweep point(s) failed, e.g. point "
                           f"{first['point']}: {first['message']}")
    table = res.table
    return {"cells": phase_cells(table, RATE, PRESSURE, RHO), "rhos": sorted(table[RHO].unique()),
            "table": table, "wall_time_s": res.wall_time_s}


def _edges(centers: np.ndarray) -> np.ndarray:
    """Cell edges of a log-spaced axis: geometric midpoints."""
    c = np.log(centers)
    mid = 0.5 * (c[1:] + c[:-1])
    return np.exp(np.r_[2 * c[0] - mid[0], mid, 2 * c[-1] - mid[-1]])


def draw(data: dict, fig) -> None:
    from matplotlib.colors import ListedColormap
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from ..report import _rho_label
    from .common import SINGLE_COLUMN, Labels

    cells, rhos = data["cells"], data["rhos"]
    rates, ps = np.sort(cells[RATE].unique()), np.sort(cells[PRESSURE].unique())
    grid = cells.set_index([PRESSURE, RATE]).sort_index()
    shape = (len(ps), len(rates))
    cats = grid["category"].to_numpy().reshape(shape)
    present = [k for k in SHADES if (cats == k).any()]
    code = np.full(shape, np.nan)
    for i, k in enumerate(present):
        code[cats == k] = i

    fig.set_size_inches(SINGLE_COLUMN, 3.0)
    ax = fig.subplots()
    X, Y = _edges(rates), _edges(ps)
    if present:
        ax.pcolormesh(X, Y, np.ma.masked_invalid(code), cmap=ListedColormap([SHADES[k] for k in present]),
                      vmin=-0.5, vmax=len(present) - 0.5, shading="flat", rasterized=True)
    handles = [Patch(facecolor=SHADES[k], edgecolor="none", label=LABELS[k]) for k in present]
    for r, ls in zip(rhos, BOUNDARY_STYLES):
        slips = grid[f"stick_slip@{r:g}"].to_numpy().reshape(shape).astype(float)
        if 0 < slips.sum() < slips.size:
            ax.contour(rates, ps, slips, levels=[0.5], colors="k", linestyles=ls, linewidths=0.8)
        label = "stick-slip, " + (r"no vibration" if r == 0 else _rho_label(r))
        handles.append(Line2D([], [], color="k", ls=ls, lw=0.8, label=label))
    for (name, pts), marker, color in zip(SCENES.items(), ("o", "s"), ("#0072B2", "#D55E00")):
        x, y = zip(*pts)
        ax.plot(x, y, ls="none", marker=marker, mfc=color, mec="k", mew=0.4, ms=4)
        handles.append(Line2D([], [], ls="none", marker=marker, mfc=color, mec="k", mew=0.4, ms=4,
                              label=f"scenes of {name}"))
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(X[0], X[-1])
    ax.set_ylim(Y[0], Y[-1])
    ax.set_yticks([10, 20, 30, 50, 100])
    ax.set_yticklabels(["10", "20", "30", "50", "100"])
    ax.set_xlabel(Labels.rate)
    ax.set_ylabel(r"Pressure $p$ (MPa)")
    ax.legend(handles=handles, loc="lower right", fontsize=5.5, handlelength=1.8, labelspacing=0.3,
              frameon=True, framealpha=0.9, edgecolor="none")
