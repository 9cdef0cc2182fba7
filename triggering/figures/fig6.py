"""Fig. 6: vibration switched on for a strain window.  (a) shear stress
against strain at two pressures (one offset for clarity), the window
shaded; (b) shear stress against plastic strain rate over a strain window,
dashed under vibration, lighter where transient; the stable fixed point
under vibration as a filled circle."""
from __future__ import annotations

import numpy as np

from .fig3 import series
from .spec import SeriesSpec, load_series

TITLE = "vibration suppresses or amplifies stick-slip"
OPTIONS = {"strain_window": "window", "phase_window": "window", "transient": "number",
           "min_rate": "number"}


def load_spec(path) -> SeriesSpec:
    return load_series(path, options=OPTIONS)


def vibrated_strains(curve) -> tuple[float, float]:
    """The strain window of the curve's first vibration window."""
    for v in curve.experiment.vibration:
        if v.kind == "window":
            return v.start_strain, v.end_strain
    raise ValueError(f"curve {curve.label!r} has no vibration window (start_strain, end_strain)")


def compute(spec: SeriesSpec) -> dict:
    """The runs and, per curve, the fixed points unvibrated and vibrated
    (``fixed_points``: {False: SteadyState, True: SteadyState}), and the
    stress swing (max - min, MPa) and period (strain between successive
    stress maxima) in the last unit of strain before the vibration
    (``before``), in the last one under it (``under``) and in the first
    0.5 after it is switched on (``switch_on``)."""
    from .common import fixed_point
    data = series(spec)
    for d in data["curves"]:
        d["fixed_points"] = {v: fixed_point(d["curve"], vibrated=v) for v in (False, True)}
        on, off = vibrated_strains(d["curve"])
        d["vibrated"] = (on, off)
        t = d["trajectory"]
        d["before"] = oscillation(t, on - 1.0, on)
        d["under"] = oscillation(t, off - 1.0, off)
        d["switch_on"] = oscillation(t, on, on + 0.5)
    data["shear_rate"] = spec.curves[0].experiment.loading[0].rate
    return data


def oscillation(t, lo: float, hi: float) -> dict:
    """Stress swing (MPa) and mean period (in strain, between successive
    local maxima of the stress) of the trajectory ``t`` for lo < strain < hi."""
    m = (t.strain > lo) & (t.strain < hi)
    s, x = t.shear_stress_MPa[m].to_numpy(), t.strain[m].to_numpy()
    peaks = np.flatnonzero((s[1:-1] > s[:-2]) & (s[1:-1] >= s[2:])) + 1
    period = float(np.diff(x[peaks]).mean()) if len(peaks) >= 2 else float("nan")
    return {"swing": float(s.max() - s.min()), "period": period, "peaks": int(len(peaks))}


def last_lap(s, mask):
    """``mask`` cut to its last full lap: between the last two upward
    crossings of the stress ``s`` through its mean where the mask holds
    (crossings of the mean, unlike local maxima, are not fooled by the
    step-to-step wiggle of a gentle cycle)."""
    idx = np.flatnonzero(mask)
    if len(idx) < 3:
        return mask
    v = s[idx] - s[idx].mean()
    up = idx[1:][(v[:-1] < 0) & (v[1:] >= 0)]
    if len(up) < 2:
        return mask
    out = np.zeros_like(mask)
    out[up[-2] - 1:up[-1] + 1] = True
    return out & mask


def draw(data: dict, fig) -> None:
    from matplotlib.lines import Line2D

    from .common import SINGLE_COLUMN, VIBRATION_COLOR, Labels, lighter, panel_label, window_mask
    fig.set_size_inches(SINGLE_COLUMN, 4.6)
    ax_a, ax_b = fig.subplots(2, 1, gridspec_kw={"height_ratios": [1, 1.15]})
    opts = data["options"]
    win = opts.get("strain_window")
    pwin = opts.get("phase_window")
    transient = opts.get("transient", 0.0)
    floor = opts.get("min_rate", 1.0)
    for d in data["curves"]:
        c, t = d["curve"], d["trajectory"]
        x, s = t.strain.to_numpy(), t.shear_stress_MPa.to_numpy()
        m = window_mask(x, win)
        label = c.label + (f" (+{c.offset:g} MPa)" if c.offset else "")
        ax_a.plot(x[m], s[m] + c.offset, color=c.color, lw=0.7, label=label)
        # (b): solid unvibrated, dashed vibrated, lighter within `transient`
        # strain after the vibration is switched on or off
        on, off = d["vibrated"]
        g = t.plastic_strain_rate.to_numpy()
        shaken = (x > on) & (x < off)
        fresh = ((x > on) & (x < on + transient)) | ((x > off) & (x < off + transient))
        base = window_mask(x, pwin) & (g > floor)
        # on a limit cycle every lap is the same: draw the last one only (a
        # dashed line drawn over itself six times is solid); a spiral (stable
        # fixed point) is drawn whole
        for vib, sel in ((False, ~shaken & ~fresh), (True, shaken & ~fresh)):
            fp = d["fixed_points"][vib]
            if fp is not None and not fp.stable:
                base &= ~sel | last_lap(s, base & sel)
        # transients first: where a transient runs along the limit cycle, the cycle stays on top
        for sel, ls, col in ((~shaken & fresh, "-", lighter(c.color)), (shaken & fresh, "--", lighter(c.color)),
                             (~shaken & ~fresh, "-", c.color), (shaken & ~fresh, "--", c.color)):
            k = base & sel
            ax_b.plot(g, np.where(k, s, np.nan), color=col, ls=ls, lw=0.85)
        fp = d["fixed_points"][True]
        if fp is not None and fp.stable:
            ax_b.plot([fp.shear_rate], [fp.shear_stress], ls="none", marker="o", ms=4.5, mfc=c.color,
                      mec="k", mew=0.4, zorder=5)
    on, off = data["curves"][0]["vibrated"]
    ax_a.axvspan(on, off, color=VIBRATION_COLOR, alpha=0.15, lw=0, zorder=0)
    from ..report import _rho_label
    rho = data["curves"][0]["curve"].experiment.vibration[0].rho
    ax_a.text(0.5 * (on + off), 0.03, "vibrated,\n" + _rho_label(rho), ha="center", va="bottom",
              transform=ax_a.get_xaxis_transform(), fontsize=6.5)
    ax_a.set_xlabel(Labels.strain)
    ax_a.set_ylabel(Labels.stress)
    if win:
        ax_a.set_xlim(*win)
    ax_a.legend(loc="upper right", fontsize=6.5)
    ax_b.axvline(data["shear_rate"], color="0.3", lw=0.7, ls=":", zorder=0)
    ax_b.set_xscale("log")
    ax_b.set_xlim(floor, None)
    ax_b.set_xlabel(Labels.plastic_rate)
    ax_b.set_ylabel(Labels.stress)
    key = [Line2D([], [], color="0.2", ls="-", lw=0.8, label="unvibrated"),
           Line2D([], [], color="0.2", ls="--", lw=0.8, label="vibrated"),
           Line2D([], [], color=lighter("#333333"), ls="-", lw=0.8, label="transient")]
    key += [Line2D([], [], color=d["curve"].color, lw=0.8, label=d["curve"].label) for d in data["curves"]]
    ax_b.legend(handles=key, loc="lower left", fontsize=6.5, ncols=1)
    if pwin:
        ax_b.text(0.02, 0.96, rf"${pwin[0]:g} < \gamma < {pwin[1]:g}$", transform=ax_b.transAxes,
                  ha="left", va="top", fontsize=7)
    panel_label(ax_a, "a")
    panel_label(ax_b, "b")
    fig.align_ylabels([ax_a, ax_b])
