"""Fig. 2: the yield-stress parameter mu_0(chi) = mu_1 + mu_2 e^{1/chi}
(eq:mu_0), with chi_hat_0 marked."""
from __future__ import annotations

import numpy as np

from .spec import SteadySpec, load_steady

TITLE = "yield-stress parameter mu_0 against compactivity"


def load_spec(path) -> SteadySpec:
    return load_steady(path, sweep="chi")


def compute(spec: SteadySpec) -> dict:
    """A table ``chi, mu0`` (eq:mu_0, evaluated by the model's own
    :func:`triggering.model.stz.mu_0`)."""
    import pandas as pd

    from ..model.stz import mu_0
    m = spec.material
    chi = np.linspace(spec.lo, spec.hi, spec.points)
    table = pd.DataFrame({"chi": chi, "mu0": [mu_0(float(x), m.mu1, m.mu2) for x in chi]})
    return {"table": table, "curve": spec.curves[0], "chi_hat0": m.chi_hat0, "mu1": m.mu1, "mu2": m.mu2}


def draw(data: dict, fig) -> None:
    from .common import SINGLE_COLUMN, Labels
    fig.set_size_inches(SINGLE_COLUMN, 2.5)
    ax = fig.subplots()
    t, c = data["table"], data["curve"]
    ax.plot(t.chi, t.mu0, color=c.color, ls=c.style,
            label=rf"$\mu_0 = \mu_1 + \mu_2\, e^{{1/\chi}}$")
    ax.axvline(data["chi_hat0"], color="0.3", lw=0.7, ls="--", zorder=0)
    ax.text(data["chi_hat0"] + 0.004, 0.97, rf"$\hat{{\chi}}_0 = {data['chi_hat0']:g}$",
            transform=ax.get_xaxis_transform(), va="top", ha="left", fontsize=7)
    ax.axhline(data["mu1"], color="0.6", lw=0.5, ls=":", zorder=0)
    ax.text(0.99, data["mu1"], r"$\mu_1$", transform=ax.get_yaxis_transform(), ha="right", va="top",
            fontsize=7, color="0.4")
    ax.set_xlim(t.chi.iloc[0], t.chi.iloc[-1])
    ax.set_ylim(0.0, None)
    ax.set_xlabel(Labels.chi)
    ax.set_ylabel(r"Yield-stress parameter $\mu_0$")
    from ..report import _rho_label
    ax.legend(loc="upper right", title=rf"$\mu_1 = {data['mu1']:g}$, " + _rho_label(data["mu2"], r"\mu_2 = "),
              title_fontsize=7)
