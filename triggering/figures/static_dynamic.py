"""Static against dynamic triggering on one stick-slip cycle (Gomberg,
Beeler, Blanpied & Bodin, J. Geophys. Res. 103, 24411, 1998): the clock
advance of the next slip and the triggering threshold against the phase
of the cycle, for a permanent stress step and for a transient of the same
peak, from two clock-advance specs named by a figure spec
(``experiments/triggering/static-dynamic.yaml``)::

    figure: static-dynamic
    static: rsf-static-step.yaml        # clock_advance with a stress step
    dynamic: rsf-dynamic-gaussian.yaml  # the same, with a transient

``triggering figure experiments/triggering/static-dynamic.yaml -o DIR``
writes ``DIR/static-dynamic.png``.  A transient is placed at the phase of
its peak (a Gaussian's is 8 sigma after its start), a step at its start:
the moment each acts.  matplotlib is imported in :func:`draw` only.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

NAME = "static-dynamic"
TITLE = "static against dynamic triggering: clock advance and threshold against phase"
MECHANISMS = ("static", "dynamic")


@dataclass(frozen=True)
class StaticDynamicSpec:
    static: object             # the two Experiments, each with a stress clock_advance
    dynamic: object
    title: str
    source: str


def load_spec(path) -> StaticDynamicSpec:
    """The figure spec and its two clock-advance specs (paths relative to
    it), checked: a step for ``static``, a transient of the same component
    and peak for ``dynamic``.  Errors are SpecErrors naming the key."""
    from ..experiment.load import _check_keys, load
    from ..experiment.spec import StressPulse
    from .spec import _read, _title
    d, ctx, path = _read(path)
    _check_keys(ctx, d, ("figure", "title", *MECHANISMS), "", required=("figure", *MECHANISMS))
    if d["figure"] != NAME:
        raise ctx.error("figure", f"expected {NAME!r} (this module's figure), got {d['figure']!r}")
    exps = {}
    for k in MECHANISMS:
        if not isinstance(d[k], str):
            raise ctx.error(k, f"expected the path of a clock-advance spec, got {d[k]!r}")
        exp = load(path.resolve().parent / d[k])
        ca = exp.clock_advance
        if ca is None or not isinstance(ca.pulse, StressPulse):
            raise ctx.error(k, f"{d[k]}: expected a spec with clock_advance: {{stress: ...}}")
        if len(ca.amplitudes or (ca.pulse.amplitude,)) != 1:
            raise ctx.error(k, f"{d[k]}: expected one amplitude (the figure compares one peak), got "
                            f"{len(ca.amplitudes)}")
        if (ca.pulse.kind == "step") != (k == "static"):
            raise ctx.error(k, f"{d[k]}: expected a {'step' if k == 'static' else 'transient (not a step)'}, "
                            f"got kind {ca.pulse.kind!r}")
        exps[k] = exp
    a, b = (exps[k].clock_advance for k in MECHANISMS)
    if a.pulse.component != b.pulse.component or (a.amplitudes or ()) != (b.amplitudes or ()):
        raise ctx.error("dynamic", "expected the same component and amplitudes as the static spec "
                        f"(the contrast is at the same peak), got {b.pulse.component} {b.amplitudes} "
                        f"against {a.pulse.component} {a.amplitudes}")
    return StaticDynamicSpec(exps["static"], exps["dynamic"], _title(ctx, d), str(path))


def compute(spec: StaticDynamicSpec) -> dict:
    """Both clock-advance experiments (and their threshold searches), with
    the phase at which each pulse acts (``acting_phase``: a step's start, a
    transient's peak) and the cycle's mean stressing rate (stress drop /
    recurrence, MPa/s)."""
    from ..paired import clock_advance
    out = {"title": spec.title}
    for k in MECHANISMS:
        res = clock_advance(getattr(spec, k))
        if not res.ok:
            bad = res.table[res.table.status != "success"].iloc[0]
            raise RuntimeError(f"{spec.source}: {k}: phase {bad.phase}: {bad.status}")
        length = res.summary["cycle_length_s"]
        shift = (0.5 * (res.table.pulse_end_s - res.table.pulse_start_s)) / length
        table = res.table.assign(acting_phase=res.table.phase + (0.0 if k == "static" else shift))
        th = res.threshold
        if th is not None:
            th = th.assign(acting_phase=th.phase.map(dict(zip(table.phase, table.acting_phase))))
        out[k] = {"table": table, "threshold": th, "summary": res.summary,
                  "baseline": res.baseline_events, "experiment": getattr(spec, k)}
    # the cycle the pulses fall in: its closing event's stress drop and recurrence
    cycle = out["static"]["baseline"].iloc[spec.static.clock_advance.cycle]
    out["stressing_rate"] = float(cycle.stress_drop_MPa / cycle.recurrence_s)
    out["amplitude"] = float(out["static"]["table"].amplitude.iloc[0])
    return out


def draw(data: dict, fig) -> None:
    import numpy as np
    from matplotlib.lines import Line2D

    from .common import COLORS, DOUBLE_COLUMN, panel_label

    # the threshold panel only if a spec searched for thresholds (no empty panel)
    searched = [k for k in MECHANISMS if data[k]["threshold"] is not None
                and (data[k]["threshold"].status == "success").any()]
    if searched:
        fig.set_size_inches(DOUBLE_COLUMN, 2.9)
        ax_ca, ax_th = fig.subplots(1, 2)
    else:
        fig.set_size_inches(DOUBLE_COLUMN / 2 + 0.4, 2.9)
        ax_ca, ax_th = fig.subplots(1, 1), None
    amp = data["amplitude"]
    expected = amp / data["stressing_rate"]
    looks = {"static": (COLORS[0], "s", "step"), "dynamic": (COLORS[1], "o", _transient_label(data["dynamic"]))}
    # below rtol x the slip's time, a clock advance is the solver's noise on two onsets
    floor = max(data[k]["experiment"].solver.rtol * data[k]["table"].baseline_onset_s.max()
                for k in MECHANISMS)
    for k in MECHANISMS:
        t = data[k]["table"]
        t = t[t.event_after == 1].sort_values("acting_phase")
        x, y = t.acting_phase.to_numpy(float), t.clock_advance_s.to_numpy(float)
        color, marker, label = looks[k]
        ax_ca.plot(np.where(y > floor, x, np.nan), y, color=color, marker=marker, ms=3.4, mfc="white",
                   mec=color, mew=0.8, label=label)
        trig = (y > floor) & t.triggered.to_numpy(bool)
        ax_ca.plot(x[trig], y[trig], ls="none", marker=marker, ms=3.4, color=color)
        low = ~(y > floor)
        ax_ca.plot(x[low], np.full(low.sum(), floor), ls="none", marker="v", ms=3.4, mfc="white",
                   mec=color, mew=0.8)
        looks[k] = (color, marker, label)
    ax_ca.axhline(expected, color="0.4", lw=0.6, ls="--", zorder=0)
    ax_ca.annotate(rf"$\Delta\tau / \dot{{\tau}}$ = {expected:.3g} s (mean stressing rate)", (0.02, expected),
                   xycoords=("axes fraction", "data"), xytext=(0, -8), textcoords="offset points",
                   fontsize=6.5, color="0.3")
    ax_ca.set_yscale("log")
    ax_ca.set_ylim(bottom=floor / 2)
    ax_ca.set_ylabel(r"Clock advance of the next slip $\Delta t_1$ (s)")
    handles, labels = ax_ca.get_legend_handles_labels()
    handles += [Line2D([], [], ls="none", marker="o", color="0.3", ms=3.4),
                Line2D([], [], ls="none", marker="v", mfc="white", mec="0.3", ms=3.4)]
    labels += ["slip during the pulse", f"below {floor:.1g} s (the solver's resolution)"]
    ax_ca.legend(handles, labels, loc="best", fontsize=6.5)

    for k in searched:
        th = data[k]["threshold"]
        th = th[th.status == "success"].sort_values("acting_phase")
        color, marker, label = looks[k]
        when = "slip at the step" if k == "static" else "slip while it lasts"
        ax_th.plot(th.acting_phase, th.threshold, color=color, marker=marker, ms=3.4, mfc="white", mec=color,
                   mew=0.8, label=f"{label}: {when}")
    if ax_th is not None:
        ax_th.set_ylabel(r"Triggering threshold (MPa)")
        ax_th.set_ylim(bottom=0.0)
        ax_th.legend(loc="best", fontsize=6.5)
    for ax, letter in ((ax_ca, "a"), (ax_th, "b"))[:2 if ax_th is not None else 1]:
        ax.axvline(1.0, color="0.6", lw=0.5, ls=":", zorder=0)
        ax.set_xlabel(r"Phase $\phi$ in the cycle (step: start; transient: peak)")
        ax.set_xlim(0.0, max(1.05, ax.get_xlim()[1]))
        panel_label(ax, letter)


def _transient_label(d: dict) -> str:
    p = d["experiment"].clock_advance.pulse
    if p.kind == "gaussian":
        return rf"Gaussian, $\sigma$ = {p.sigma:g} s"
    return f"{p.kind}, {p.duration:g} s"


def render(path, outdir, *, dpi: int = 300, data=None) -> Path:
    """Write ``static-dynamic.png`` into ``outdir`` (the folder's "figures"
    slot, as :func:`triggering.figures.render` writes the paper's)."""
    from ..outdir import check_writable, publish
    from .common import save
    outdir = Path(outdir)
    name = f"{NAME}.png"
    spec = load_spec(path) if data is None else None      # a bad spec before anything else
    check_writable(outdir, [name])
    if data is None:
        data = compute(spec)
    with publish(outdir, "figures", merge=True) as st:
        save(draw, data, st.file(name), dpi=dpi, title=data.get("title") or TITLE,
             heading=data.get("title") or "")
    return st.final_path(name)
