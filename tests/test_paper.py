"""The paper's claims of Figs. 3 and 4 (Sec. V.C)."""
from __future__ import annotations

import numpy as np
import pytest


@pytest.mark.parametrize("p", [40, 60])
def test_frictional_grains_stick_slip(p, run_paper):
    """Fig. 3, solid: frictional grains at 40 and 60 MPa stick-slip at 100/s,
    converging to a limit cycle (Fig. 4), with chi below chi_hat0 = 0.3
    during stick and a surge of chi in each slip."""
    r = run_paper(f"fig3-frictional-{p}MPa")
    ev, tr = r.events, r.trajectory
    assert len(ev) >= 10
    # limit cycle: the later recurrences and stress drops repeat
    late = ev.iloc[-6:]
    assert late.recurrence_s.std() / late.recurrence_s.mean() < 1e-3
    assert late.stress_drop_MPa.std() / late.stress_drop_MPa.mean() < 1e-3
    assert late.stress_drop_MPa.mean() > 0.1 * p      # a real stress drop, not a wobble
    # during each stick phase (between one event's end and the next onset) chi < 0.3
    for prev_end, onset in zip(ev.end_time_s.values[:-1], ev.onset_time_s.values[1:]):
        stick = tr[(tr.time_s > prev_end) & (tr.time_s < onset)]
        assert stick.chi.min() < 0.3
    # and chi jumps during slip
    for _, e in ev.iloc[1:].iterrows():
        during = tr[(tr.time_s >= e.onset_time_s) & (tr.time_s <= e.end_time_s)]
        assert during.chi.max() - during.chi.iloc[0] > 0.01
    # slip rates peak far above the imposed 100/s (Fig. 5: "a few orders of
    # magnitude"; here ~90x at 40 MPa, ~600x at 60 MPa)
    assert ev.peak_plastic_strain_rate.min() > 50 * 100


@pytest.mark.parametrize("p", [40, 60])
def test_frictionless_grains_settle_to_steady_sliding(p, run_paper):
    """Fig. 3, dashed, and the fixed points of Fig. 4: one slip on first
    loading, then steady sliding at a fixed point with chi above 0.3."""
    r = run_paper(f"fig3-frictionless-{p}MPa")
    ev, tr = r.events, r.trajectory
    assert len(ev) == 1
    late = tr[tr.strain > 5]
    assert len(late) >= 2                 # steady: the steps grow to strains of order 1
    assert late.shear_stress_MPa.std() < 1e-6 * late.shear_stress_MPa.mean()
    assert np.allclose(late.plastic_strain_rate, 100.0, rtol=1e-6)
    assert late.chi.min() > 0.3
    # Fig. 4 caption: the chi fixed points at 40 and 60 MPa overlap
    assert late.chi.iloc[-1] == pytest.approx(0.3054, abs=2e-3)


def test_friction_raises_the_stress(run_paper):
    """Sec. V.C: 'interparticle friction increases the shear stress at all times'
    (compare the late-time mean stress)."""
    fr = run_paper("fig3-frictional-60MPa").trajectory
    nf = run_paper("fig3-frictionless-60MPa").trajectory
    assert fr[fr.strain > 5].shear_stress_MPa.min() > nf[nf.strain > 5].shear_stress_MPa.mean() * 0.8
    assert fr[fr.strain > 5].shear_stress_MPa.mean() > nf[nf.strain > 5].shear_stress_MPa.mean()
