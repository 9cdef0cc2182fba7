"""Fig. 5: shear stress (a), plastic strain rate (b) and accumulated
plastic strain (c) against total strain, frictional sand, no vibration."""
from __future__ import annotations

from .fig3 import series
from .spec import SeriesSpec, load_series

TITLE = "stress, plastic strain rate and plastic strain against strain"
OPTIONS = {"strain_window": "window"}


def load_spec(path) -> SeriesSpec:
    return load_series(path, options=OPTIONS)


def compute(spec: SeriesSpec) -> dict:
    data = series(spec)
    data["shear_rate"] = spec.curves[0].experiment.loading[0].rate
    return data


def draw(data: dict, fig) -> None:
    from .common import SINGLE_COLUMN, Labels, panel_label, window_mask
    fig.set_size_inches(SINGLE_COLUMN, 4.2)
    axes = fig.subplots(3, 1, sharex=True)
    win = data["options"].get("strain_window")
    for d in data["curves"]:
        c, t = d["curve"], d["trajectory"]
        m = window_mask(t.strain.to_numpy(), win)
        x = t.strain[m]
        axes[0].plot(x, t.shear_stress_MPa[m], color=c.color, ls=c.style, lw=0.8, label=c.label)
        axes[1].plot(x, t.plastic_strain_rate[m], color=c.color, ls=c.style, lw=0.8)
        axes[2].plot(x, t.plastic_strain[m] - t.plastic_strain[m].iloc[0], color=c.color, ls=c.style, lw=0.8)
    axes[1].axhline(data["shear_rate"], color="0.3", lw=0.7, ls=":", zorder=0)
    axes[1].text(0.01, data["shear_rate"] * 1.4, rf"$\dot{{\gamma}} = {data['shear_rate']:g}$ s$^{{-1}}$",
                 transform=axes[1].get_yaxis_transform(), fontsize=6.5, va="bottom")
    axes[1].set_yscale("log")
    axes[1].set_ylim(1e-1 * data["shear_rate"] / 100, None)
    axes[0].set_ylim(bottom=0.0)
    axes[2].set_ylim(bottom=0.0)
    axes[0].set_ylabel(Labels.stress)
    axes[1].set_ylabel(r"$\dot{\gamma}^{\mathrm{pl}}$ (s$^{-1}$)")
    axes[2].set_ylabel(Labels.plastic_strain)
    axes[2].set_xlabel(Labels.strain)
    if win:
        axes[2].set_xlim(*win)
    axes[0].legend(loc="lower right", fontsize=6.5)
    for ax, letter in zip(axes, "abc"):
        panel_label(ax, letter)
    fig.align_ylabels(axes)
