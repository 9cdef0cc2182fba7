"""The phase diagram of Fig. 8: where stick-slip occurs, and what vibration
does to it, from a sweep over (shear rate, pressure, rho).

Each (shear rate, pressure) cell is put in one category by comparing the
unvibrated run (rho = 0) with the vibrated ones (the paper's two
intensities, or any others):

* ``none``: no stick-slip at any rho;
* ``suppressed`` (pink in the caption): stick-slip without vibration, at
  no vibrated rho;
* ``only <rho>`` (magenta, green): stick-slip without vibration and at
  just one of two vibrated intensities (with more than two, the cells
  where some but not all keep it are ``partly suppressed``);
* ``amplified`` (yellow): stick-slip at every rho, with a larger cycle
  amplitude (stress drop) under every vibration than without;
* ``unchanged or weakened``: stick-slip at every rho, not amplified by all;
* ``induced``: no stick-slip without vibration, but under some vibration;
* ``failed``: a point of the cell did not finish (its row says why).

Stick-slip is the regime ``stick-slip`` or ``irregular`` (repeated slip
events either way); a decaying oscillation is not.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

UNSTABLE = ("stick-slip", "irregular")
CATEGORIES = ("none", "suppressed", "partly suppressed", "amplified", "unchanged or weakened",
              "induced", "failed")


def phase_cells(table: pd.DataFrame, rate: str = "loading.0.shear_rate", pressure: str = "pressure",
                rho: str = "vibration.0.rho") -> pd.DataFrame:
    """One row per (rate, pressure) cell of a sweep table: per rho whether
    it slips (``stick_slip@<rho>``) and its amplitude
    (``amplitude@<rho>``, MPa), and the cell's ``category``."""
    rhos = sorted(table[rho].unique())
    if not rhos or rhos[0] != 0:
        raise ValueError(f"the sweep has no unvibrated points ({rho} = 0) to compare with")
    t = table.assign(_slips=table["regime"].isin(UNSTABLE), _failed=table["status"] != "success",
                     cycle_amplitude_MPa=table["cycle_amplitude_MPa"].fillna(0.0))
    wide = t.pivot_table(index=[rate, pressure], columns=rho,
                         values=["_slips", "_failed", "cycle_amplitude_MPa"], aggfunc="first")
    out = pd.DataFrame(index=wide.index)
    for r in rhos:
        out[f"stick_slip@{r:g}"] = wide[("_slips", r)].astype(bool)
        out[f"amplitude@{r:g}"] = wide[("cycle_amplitude_MPa", r)].astype(float)
    s0 = out[f"stick_slip@{rhos[0]:g}"].to_numpy()
    vib = np.column_stack([out[f"stick_slip@{r:g}"].to_numpy() for r in rhos[1:]]) \
        if len(rhos) > 1 else np.zeros((len(out), 0), bool)
    a0 = out[f"amplitude@{rhos[0]:g}"].to_numpy()
    amp = np.column_stack([out[f"amplitude@{r:g}"].to_numpy() for r in rhos[1:]]) \
        if len(rhos) > 1 else np.zeros((len(out), 0))
    n_vib = vib.sum(axis=1)
    cat = np.full(len(out), "none", dtype=object)
    cat[~s0 & (n_vib > 0)] = "induced"
    cat[s0 & (n_vib == 0)] = "suppressed"
    partly = s0 & (n_vib > 0) & (n_vib < vib.shape[1])
    if vib.shape[1] == 2:
        for j, r in enumerate(rhos[1:]):
            cat[partly & vib[:, j]] = f"only {r:g}"
    else:
        cat[partly] = "partly suppressed"
    every = s0 & (n_vib == vib.shape[1]) & (vib.shape[1] > 0)
    amplified = every & np.all(amp > a0[:, None], axis=1)
    cat[every & ~amplified] = "unchanged or weakened"
    cat[amplified] = "amplified"
    failed = np.zeros(len(out), bool)
    for r in rhos:
        failed |= wide[("_failed", r)].fillna(True).astype(bool).to_numpy()
    cat[failed] = "failed"
    out["category"] = cat
    return out.reset_index()
