"""Fig. 3: shear stress (a) and compactivity (b) against strain, frictional
(solid) and frictionless (dashed) grains at 40 and 60 MPa, 100/s, no
vibration; chi_hat0 dotted in (b)."""
from __future__ import annotations

from .spec import SeriesSpec, load_series

TITLE = "stress and compactivity against strain, with and without friction"
OPTIONS = {"strain_window": "window"}


def load_spec(path) -> SeriesSpec:
    return load_series(path, options=OPTIONS)


def compute(spec: SeriesSpec) -> dict:
    """Per curve its trajectory, events and summary (:func:`series`)."""
    return series(spec)


def series(spec: SeriesSpec) -> dict:
    """The runs of a time-series spec: ``curves`` is a list of dicts with
    ``curve``, ``trajectory``, ``events``, ``summary``."""
    from .common import run_curves
    runs = run_curves(spec)
    return {"curves": [{"curve": c, "trajectory": r.trajectory, "events": r.events, "summary": r.summary}
                       for c, r in zip(spec.curves, runs)],
            "options": spec.options,
            "chi_hat0": spec.curves[0].experiment.material.chi_hat0}


def draw(data: dict, fig) -> None:
    from .common import SINGLE_COLUMN, Labels, panel_label, window_mask
    fig.set_size_inches(SINGLE_COLUMN, 3.6)
    ax_s, ax_c = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [1.25, 1]})
    win = data["options"].get("strain_window")
    for d in data["curves"]:
        c, t = d["curve"], d["trajectory"]
        m = window_mask(t.strain.to_numpy(), win)
        ax_s.plot(t.strain[m], t.shear_stress_MPa[m] + c.offset, color=c.color, ls=c.style, lw=0.8,
                  label=c.label)
        ax_c.plot(t.strain[m], t.chi[m], color=c.color, ls=c.style, lw=0.8)
    ax_c.axhline(data["chi_hat0"], color="0.3", lw=0.7, ls=":", zorder=0)
    ax_c.text(0.015, data["chi_hat0"] + 0.01, rf"$\hat{{\chi}}_0 = {data['chi_hat0']:g}$",
              transform=ax_c.get_yaxis_transform(), ha="left", va="bottom", fontsize=7)
    ax_s.set_ylabel(Labels.stress)
    ax_s.set_ylim(bottom=0.0)
    ax_c.set_ylabel(Labels.chi)
    ax_c.set_xlabel(Labels.strain)
    if win:
        ax_c.set_xlim(*win)
    ax_s.legend(loc="upper right", ncols=2, fontsize=6.5, columnspacing=1.0)
    panel_label(ax_s, "a")
    panel_label(ax_c, "b")
    fig.align_ylabels([ax_s, ax_c])
