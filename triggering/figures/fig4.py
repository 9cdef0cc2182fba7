"""Fig. 4: phase plots of shear stress (a) and compactivity (b) against the
plastic strain rate, for the runs of Fig. 3; the imposed rate dotted, the
fixed points of the frictionless runs as filled circles (solved directly,
:mod:`triggering.analysis.steady`)."""
from __future__ import annotations

import numpy as np

from .fig3 import series
from .spec import SeriesSpec, load_series

TITLE = "stress and compactivity against plastic strain rate (phase plots)"
OPTIONS = {"strain_window": "window", "min_rate": "number"}


def load_spec(path) -> SeriesSpec:
    return load_series(path, options=OPTIONS)


def compute(spec: SeriesSpec) -> dict:
    """The runs (as in Fig. 3) and, per curve, its fixed point at the
    imposed rate (``fixed_point``, a SteadyState) if it is stable (the
    run converges to it), else None."""
    from .common import fixed_point
    data = series(spec)
    for d in data["curves"]:
        fp = fixed_point(d["curve"], vibrated=False)
        d["fixed_point"] = fp if fp is not None and fp.stable else None
    data["shear_rate"] = spec.curves[0].experiment.loading[0].rate
    return data


def draw(data: dict, fig) -> None:
    from .common import SINGLE_COLUMN, Labels, panel_label, window_mask
    fig.set_size_inches(SINGLE_COLUMN, 3.8)
    ax_s, ax_c = fig.subplots(2, 1, sharex=True)
    win = data["options"].get("strain_window")
    floor = data["options"].get("min_rate", 1e-2)
    for d in data["curves"]:
        c, t = d["curve"], d["trajectory"]
        g = t.plastic_strain_rate.to_numpy()
        m = window_mask(t.strain.to_numpy(), win)
        y_s = np.where(m & (g > floor), t.shear_stress_MPa, np.nan)
        y_c = np.where(m & (g > floor), t.chi, np.nan)
        ax_s.plot(g, y_s, color=c.color, ls=c.style, lw=0.7, label=c.label)
        ax_c.plot(g, y_c, color=c.color, ls=c.style, lw=0.7)
        fp = d.get("fixed_point")
        if fp is not None:
            for ax, y in ((ax_s, fp.shear_stress), (ax_c, fp.chi)):
                ax.plot([fp.shear_rate], [y], ls="none", marker="o", ms=4.0, mfc=c.color, mec="k",
                        mew=0.4, zorder=5)
    for ax in (ax_s, ax_c):
        ax.axvline(data["shear_rate"], color="0.3", lw=0.7, ls=":", zorder=0)
        ax.set_xscale("log")
    ax_s.text(data["shear_rate"] * 1.25, 0.02, rf"$\dot{{\gamma}} = {data['shear_rate']:g}$ s$^{{-1}}$",
              transform=ax_s.get_xaxis_transform(), fontsize=6.5, va="bottom")
    ax_s.set_xlim(floor, None)
    ax_s.set_ylim(bottom=0.0)
    ax_s.set_ylabel(Labels.stress)
    ax_c.set_ylabel(Labels.chi)
    ax_c.set_xlabel(Labels.plastic_rate)
    ax_c.legend(*ax_s.get_legend_handles_labels(), loc="upper left", fontsize=6.5)
    panel_label(ax_s, "a")
    panel_label(ax_c, "b")
    fig.align_ylabels([ax_s, ax_c])
