"""Fig. 7: shear stress against strain with (dashed) and without (solid)
vibration from the start: the first slip comes earlier and at a lower
stress under vibration."""
from __future__ import annotations

from .fig3 import series
from .spec import SeriesSpec, load_series

TITLE = "vibration clock-advances the first slip"
OPTIONS = {"strain_window": "window"}


def load_spec(path) -> SeriesSpec:
    return load_series(path, options=OPTIONS)


def compute(spec: SeriesSpec) -> dict:
    """The runs and, per curve, its first slip event (``first_slip``:
    onset strain, onset time, peak stress and stress drop)."""
    data = series(spec)
    for d in data["curves"]:
        ev = d["events"]
        d["first_slip"] = None if not len(ev) else {
            "onset_strain": float(ev.onset_strain.iloc[0]), "onset_time_s": float(ev.onset_time_s.iloc[0]),
            "peak_stress_MPa": float(ev.peak_stress_MPa.iloc[0]),
            "stress_drop_MPa": float(ev.stress_drop_MPa.iloc[0])}
    data["pressure"] = spec.curves[0].experiment.pressure
    data["shear_rate"] = spec.curves[0].experiment.loading[0].rate
    return data


def draw(data: dict, fig) -> None:
    from .common import SINGLE_COLUMN, Labels, window_mask
    fig.set_size_inches(SINGLE_COLUMN, 2.5)
    ax = fig.subplots()
    win = data["options"].get("strain_window")
    for d in data["curves"]:
        c, t = d["curve"], d["trajectory"]
        m = window_mask(t.strain.to_numpy(), win)
        ax.plot(t.strain[m], t.shear_stress_MPa[m], color=c.color, ls=c.style, lw=0.8, label=c.label)
        f = d["first_slip"]
        if f is not None:
            ax.annotate("", xy=(f["onset_strain"], f["peak_stress_MPa"] + 1.5),
                        xytext=(f["onset_strain"], f["peak_stress_MPa"] + 7),
                        arrowprops=dict(arrowstyle="-|>", color=c.color, lw=0.6, shrinkA=0, shrinkB=0,
                                        mutation_scale=6))
    ax.set_xlabel(Labels.strain)
    ax.set_ylabel(Labels.stress)
    peaks = [d["first_slip"]["peak_stress_MPa"] for d in data["curves"] if d["first_slip"]]
    ax.set_ylim(0.0, max(peaks, default=ax.get_ylim()[1]) + 12)
    if win:
        ax.set_xlim(*win)
    ax.legend(loc="upper right", fontsize=6.5,
              title=rf"$p$ = {data['pressure']:g} MPa, $\dot{{\gamma}}$ = {data['shear_rate']:g} s$^{{-1}}$",
              title_fontsize=6.5)
