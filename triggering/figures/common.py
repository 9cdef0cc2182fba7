"""What the figure modules share: running a time-series spec, fixed points
of its curves, and the journal look (that of :mod:`triggering.report`:
Phys. Rev. column widths, serif text, ticks inside, panel letters).

matplotlib is imported inside the drawing helpers only, with the Agg
canvas named explicitly (no pyplot), as in :mod:`triggering.report`.
"""
from __future__ import annotations

from ..report import COLORS, DOUBLE_COLUMN, SINGLE_COLUMN, VIBRATION_COLOR, _figure, _panel_label, style
from .spec import Curve, SeriesSpec

__all__ = ["SINGLE_COLUMN", "DOUBLE_COLUMN", "COLORS", "VIBRATION_COLOR", "new_figure", "panel_label",
           "save", "run_curves", "fixed_point", "vibration_of", "lighter", "window_mask", "Labels"]

new_figure = _figure
panel_label = _panel_label


class Labels:
    """Axis labels with units, one wording for every figure."""
    strain = r"Shear strain $\gamma$"
    stress = r"Shear stress $s$ (MPa)"
    chi = r"Compactivity $\chi$"
    rate = r"Shear rate $\dot{\gamma}$ (s$^{-1}$)"
    plastic_rate = r"Plastic strain rate $\dot{\gamma}^{\mathrm{pl}}$ (s$^{-1}$)"
    plastic_strain = r"Plastic strain $\gamma^{\mathrm{pl}}$"


def save(draw, data, path, *, dpi: int, title: str, heading: str = "") -> None:
    """Draw ``data`` with ``draw(data, fig)`` on a new figure in the journal
    style and write it as a PNG to ``path``; ``heading`` (the figure spec's
    ``title``), if any, is drawn above the panels."""
    import matplotlib

    from .. import __version__
    with matplotlib.rc_context(style(dpi)):
        fig = new_figure()
        draw(data, fig)
        if heading:
            fig.suptitle(heading, fontsize=8)
        fig.savefig(path, metadata={"Title": title, "Software": f"triggering {__version__} "
                                                                f"(matplotlib {matplotlib.__version__})"})


def run_curves(spec: SeriesSpec) -> list:
    """Each curve's :class:`~triggering.results.RunResult`, in order."""
    from ..runner import run
    results = []
    for c in spec.curves:
        r = run(c.experiment)
        if not r.ok:
            raise RuntimeError(f"{spec.source}: curve {c.label!r}: {r.summary['message']}")
        results.append(r)
    return results


def vibration_of(curve: Curve) -> tuple[float, float | None]:
    """(rho, chi_tilde) of the curve's first vibration window, (0, None) if
    it is not vibrated."""
    for v in curve.experiment.vibration:
        if v.kind == "window":
            return v.rho, v.chi_tilde
    return 0.0, None


def fixed_point(curve: Curve, vibrated: bool):
    """The steady state of the curve's experiment at its first loading
    rate, vibrated (with its first window's rho) or not; None if there is
    no steady state."""
    from ..analysis.steady import steady_state
    exp = curve.experiment
    rho, ct = vibration_of(curve) if vibrated else (0.0, None)
    try:
        return steady_state(exp.material, exp.pressure, exp.loading[0].rate, rho, ct)
    except ValueError:
        return None


def lighter(color: str, amount: float = 0.55) -> str:
    """``color`` mixed with white (the paper's 'lighter shades')."""
    from matplotlib.colors import to_hex, to_rgb
    r, g, b = to_rgb(color)
    return to_hex((r + (1 - r) * amount, g + (1 - g) * amount, b + (1 - b) * amount))


def window_mask(x, window):
    import numpy as np
    if window is None:
        return np.ones(len(x), bool)
    return (x >= window[0]) & (x <= window[1])
