"""The steady-state solver (:mod:`triggering.analysis.steady`): the fixed
point of eq:sdot and eq:xdot at an imposed rate, against its defining
equations, the frictionless closed form, long integrations, and the
stability the paper's figures imply."""
from __future__ import annotations

import math

import numpy as np
import pytest

from triggering.analysis.steady import steady_state, steady_states
from triggering.model.parameters import PRESETS, pack
from triggering.model.stz import chi_hat, new_workspace, stz_core

SAND, BEADS = PRESETS["angular-quartz-sand"], PRESETS["frictionless-beads"]


@pytest.mark.parametrize("mat, p, gdot, rho", [
    (SAND, 10, 100.0, 0.0), (SAND, 10, 3.0, 5e-4), (BEADS, 40, 100.0, 0.0), (SAND, 45, 240.0, 5e-4),
    (SAND, 50, 240.0, 0.0), (BEADS, 10, 1e4, 5e-4)])
def test_steady_state_solves_its_equations(mat, p, gdot, rho):
    """eq:sdot: gdot_pl = gdot; eq:xdot: d chi/dt = 0 -- at round-off,
    relative to the size of the terms of d chi/dt."""
    s = steady_state(mat, p, gdot, rho, 0.18)
    P = pack(mat, p)
    f, J = np.empty(3), np.empty((3, 3))
    stz_core(np.array([s.mu, s.chi, 0.0]), P, gdot, rho, rho / 0.18, new_workspace(), f, J, False)
    assert f[2] == pytest.approx(gdot, rel=1e-12)                 # gdot_pl
    assert abs(f[0]) < 1e-10 * P[1] * gdot                        # d mu/dt
    scale = s.mu * gdot / mat.eps1                                # the work term of eq:xdot
    assert abs(f[1]) < 1e-9 * scale


def test_frictionless_unvibrated_steady_state_is_chi_hat():
    """Sec. II: without friction and vibration, chi_ss = chi_hat(q), q = tau gdot."""
    for p, gdot in ((10, 1.0), (40, 100.0), (60, 1e4), (10, 4e5)):   # 4e5/s: chi_ss = 16, near q0
        P = pack(BEADS, p)
        ch = chi_hat(P[0] * gdot, BEADS.chi_hat0, BEADS.chi_hat1, BEADS.chi_hatA, BEADS.A, BEADS.q0,
                     math.nan)[0]
        assert steady_state(BEADS, p, gdot).chi == pytest.approx(ch, rel=1e-10)


@pytest.mark.parametrize("mat, p, gdot, rho, strain", [
    (BEADS, 40, 100.0, 0.0, 10.0),       # Fig. 3/4: frictionless, after one slip
    (SAND, 10, 100.0, 0.0, 5.0),         # below the stick-slip pressure
    (SAND, 45, 240.0, 5e-4, 25.0),       # Fig. 6: the spiral under vibration
])
def test_long_integration_converges_to_the_steady_state(mat, p, gdot, rho, strain):
    import triggering
    spec = {"pressure": p, "friction": mat.xi0 > 0, "loading": [{"shear_rate": gdot, "until_strain": strain}],
            "outputs": ["summary"]}
    if rho:
        spec["vibration"] = [{"kind": "window", "rho": rho, "chi_tilde": 0.18, "start_strain": 0,
                              "end_strain": strain}]
    final = triggering.run(spec).summary["final_state"]
    s = steady_state(mat, p, gdot, rho, 0.18)
    assert s.stable
    assert final["mu"] == pytest.approx(s.mu, rel=1e-5)
    assert final["chi"] == pytest.approx(s.chi, rel=1e-5)


def test_steady_state_stability_matches_the_paper():
    """Unstable fixed points where the paper has stick-slip (Figs. 3, 6), a
    stable focus under vibration at 45 MPa, 240/s (the spiral of Fig. 6b)."""
    assert not steady_state(SAND, 60, 100.0).stable
    assert not steady_state(SAND, 40, 100.0).stable
    assert steady_state(BEADS, 60, 100.0).stable
    assert not steady_state(SAND, 45, 240.0).stable
    s45 = steady_state(SAND, 45, 240.0, 5e-4, 0.18)
    assert s45.stable and s45.spiral
    assert not steady_state(SAND, 50, 240.0, 5e-4, 0.18).stable


def test_no_steady_state_where_the_rate_cannot_be_sustained():
    assert steady_states(SAND, 10, 1e9) == []
    with pytest.raises(ValueError):
        steady_state(SAND, 10, 1e9)
    with pytest.raises(ValueError, match="chi_tilde"):
        steady_state(SAND, 10, 1.0, rho=5e-4)


def test_every_model_function_has_the_kernels_error_model():
    """Called from Python before the kernel is compiled, a model function
    must not bring numba's default error model into it (a division by zero
    raising out of a run instead of a rejected step): each declares the
    kernel's "numpy" model itself."""
    from numba.core.registry import CPUDispatcher

    from triggering.model import forcing, stz
    found = [f for m in (stz, forcing) for f in vars(m).values()
             if isinstance(f, CPUDispatcher) and f.__module__ == m.__name__]
    assert len(found) > 10
    assert all(f.targetoptions.get("error_model") == "numpy" for f in found), \
        [f.__name__ for f in found if f.targetoptions.get("error_model") != "numpy"]
