"""Fig. 1: the steady-state compactivity chi_ss against the imposed shear
rate, for frictional and frictionless, vibrated and unvibrated grains,
solved as a fixed point (:mod:`triggering.analysis.steady`), no integration."""
from __future__ import annotations

import numpy as np

from .spec import SteadySpec, load_steady

TITLE = "steady-state compactivity against shear rate"


def load_spec(path) -> SteadySpec:
    return load_steady(path, sweep="shear_rate")


def compute(spec: SteadySpec) -> dict:
    """Per curve a table ``shear_rate, chi, mu, shear_stress_MPa, stable,
    n_roots`` over the logarithmic rate sweep."""
    import pandas as pd

    from ..analysis.steady import steady_curve
    rates = np.logspace(np.log10(spec.lo), np.log10(spec.hi), spec.points)
    curves = []
    for c in spec.curves:
        mat = spec.material if c.friction else spec.material.replace(xi0=0.0)
        curves.append((c, pd.DataFrame(steady_curve(mat, spec.pressure, rates, c.rho, c.chi_tilde))))
    return {"curves": curves, "pressure": spec.pressure, "chi_hat0": spec.material.chi_hat0}


def draw(data: dict, fig) -> None:
    from .common import SINGLE_COLUMN, Labels
    fig.set_size_inches(SINGLE_COLUMN, 2.6)
    ax = fig.subplots()
    for c, t in data["curves"]:
        ax.plot(t.shear_rate, t.chi, color=c.color, ls=c.style, label=c.label)
    ax.axhline(data["chi_hat0"], color="0.45", lw=0.6, ls=":", zorder=0)
    lo, hi = data["curves"][0][1].shear_rate.iloc[[0, -1]]
    ax.text(lo * 30, data["chi_hat0"] - 0.004, rf"$\hat{{\chi}}_0 = {data['chi_hat0']:g}$", va="top",
            ha="left", fontsize=7, color="0.3")
    ax.set_xscale("log")
    ax.set_xlim(lo, hi)
    ax.set_xlabel(Labels.rate)
    ax.set_ylabel(r"Steady-state compactivity $\chi^{\mathrm{ss}}$")
    ax.legend(loc="upper left", title=f"$p$ = {data['pressure']:g} MPa", title_fontsize=7)
