"""Stress perturbations (issue 12): what the issue says they must show.

* Static against dynamic triggering on the rate-and-state stick-slip
  cycle (Gomberg, Beeler, Blanpied & Bodin 1998), from the specs of the
  figure (experiments/triggering/rsf-static-step.yaml, rsf-dynamic-gaussian.yaml).
* A stress step solved exactly: the clock advance against scipy's Radau
  on the equations written independently (theta as the state, V by brentq:
  tests/test_rate_state.py's Reference), the jump applied by hand.
* The plane-wave mapping against ObsPy's own processing of the record.
* Bad input refused at validation, the key named, before anything runs.
* STZ with a shear and a normal stress step.
* Branched clock-advance runs against independent ones: the same advances,
  fewer steps.
* The figure of it all (triggering.figures.static_dynamic): thresholds
  against phase, the PNG, a bad figure spec.
"""
from __future__ import annotations

import copy
import dataclasses
import functools

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import triggering
from triggering.experiment.load import SpecError, from_dict, load, read_yaml

from conftest import PAPER, ROOT
from test_rate_state import Reference, _onset_events
from test_wave_stress import C_S, G, ULN, ULN_XML, _obspy_uln

TRIGGERING = ROOT / "experiments" / "triggering"
STICK_SLIP = ROOT / "experiments" / "rate-and-state" / "rsf-stick-slip.yaml"


def _stick_slip(until: float, **changes) -> dict:
    d = read_yaml(STICK_SLIP.read_text())[0]
    d["loading"] = [{"velocity": "1 um/s", "until_time": until}]
    d["outputs"] = ["events", "summary"]
    d.update(changes)
    return d


# --- a. static against dynamic triggering (Gomberg et al. 1998) ------------

@pytest.fixture(scope="module")
def gomberg():
    """The clock advances of the figure's specs, without their threshold
    searches (each takes about a second)."""
    out = {}
    for name in ("rsf-static-step", "rsf-dynamic-gaussian"):
        exp = load(TRIGGERING / f"{name}.yaml")
        ca = dataclasses.replace(exp.clock_advance, threshold=None)
        out[name] = triggering.clock_advance(exp, ca)
    return out


def test_a_static_step_advances_the_slip_by_amplitude_over_stressing_rate(gomberg):
    """A 0.05 MPa shear step advances the next slip by about amplitude /
    stressing rate at any phase but the last few percent of the cycle.

    The stressing rate is the cycle's mean, stress drop / recurrence
    (0.732 MPa / 309.7 s = 2.36e-3 MPa/s: amplitude / rate = 21.1 s); the
    locked fault's K V_lp = 2.5e-3 MPa/s gives 20 s.  Measured: 23.2 s at
    phases 0.05-0.5, 9.8 % above the first, 16 % above the second, and
    linear in the amplitude (462 s/MPa at 0.005 MPa, 468 at 0.1 MPa): the
    fault is not a clock that counts stress alone.  A step leaves theta
    where it was and raises V by exp(amplitude / (a sigma)), so the
    perturbed fault is also further along in state (less healed, creeping
    faster) than the baseline when that reaches the same stress.  Hence the
    band: at least the mean-rate value less 5 %, at most 12 % above it."""
    r = gomberg["rsf-static-step"]
    t = r.table.set_index("phase")
    assert (t.status == "success").all() and not t.triggered.any()
    ev = r.baseline_events
    k = r.summary["cycle"]
    rate = ev.stress_drop_MPa.iloc[k] / ev.recurrence_s.iloc[k]
    expected = 0.05 / rate
    early = t.loc[[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8], "clock_advance_s"]
    print(f"mean stressing rate {rate:.6g} MPa/s, amplitude/rate {expected:.4g} s; advances "
          + ", ".join(f"{p}: {a:.4g} s" for p, a in early.items()))
    assert (early > 0.95 * expected).all() and (early < 1.12 * expected).all(), early
    # at any phase: the same advance, to 0.5 % over the first half of the cycle
    half = t.loc[[0.05, 0.1, 0.2, 0.3, 0.4, 0.5], "clock_advance_s"]
    assert half.max() - half.min() < 5e-3 * half.mean()
    # the very end: the slip cannot come before the step; it comes between
    # the step and the baseline's slip, much less than amplitude/rate early
    for phi in (0.97, 0.99):
        row = t.loc[phi]
        assert 0 < row.clock_advance_s < row.baseline_onset_s - row.pulse_start_s
        assert row.clock_advance_s < 0.5 * expected


def test_a_transient_of_the_same_peak_advances_the_slip_only_late(gomberg):
    """A Gaussian shear pulse (sigma 2 s) of the same 0.05 MPa peak: tiny
    early in the cycle (below 1e-3 of the static advance; measured -1.1e-4 s
    at phase 0.05 and -3.9e-5 s at 0.1, small delays that rtol 1e-9 keeps
    (-1.4e-4, -8.6e-5 s: rtol 1e-6 moves them by 5e-5 s), 4.7e-4 s at 0.3,
    0.011 s at 0.5), growing with phase to a fifth of the static advance at
    0.9 (4.5 s), and never more than the step's.  The pulse starts at the
    phase and peaks 8 sigma = 16 s later."""
    stat = gomberg["rsf-static-step"].table.set_index("phase").clock_advance_s
    dyn = gomberg["rsf-dynamic-gaussian"].table.set_index("phase").clock_advance_s
    print("Gaussian advances: " + ", ".join(f"{p}: {a:.3g} s" for p, a in dyn.items()))
    assert (gomberg["rsf-dynamic-gaussian"].table.status == "success").all()
    static = stat.loc[0.1]
    assert (dyn.loc[[0.05, 0.1, 0.2, 0.3, 0.4, 0.5]].abs() < 1e-3 * static).all()
    growing = dyn.loc[[0.4, 0.5, 0.6, 0.7, 0.8, 0.9]].to_numpy()
    assert (np.diff(growing) > 0).all(), growing
    assert dyn.loc[0.9] > 0.1 * static
    assert (dyn < stat + 1e-3).all()


# --- b. a stress step solved exactly --------------------------------------

# The step in cycle 1 (from the first slip, 9.6 s, to the second, 319.3 s:
# phase 0.45); the reference integrates the branches to the next onset only
T_STEP, T_END = 150.0, 340.0
SHEAR_STEP, NORMAL_STEP, ALPHA = 0.05, -0.1, 0.2   # MPa, MPa (unclamping), Linker-Dieterich


def _radau(ref: Reference, y0, t0: float, t1: float, to_onset: bool):
    """scipy's Radau at rtol 1e-12 from t0 to t1, or to the first onset
    (V up through 100 V_lp, the events' threshold) if ``to_onset``."""
    onset = _onset_events(ref, 1e-6)
    onset.terminal = to_onset
    sol = solve_ivp(ref.rhs(1e-6), (t0, t1), y0, method="Radau", rtol=1e-12, atol=1e-14,
                    events=[onset])
    assert sol.success
    return sol


@pytest.fixture(scope="module")
def radau_steps() -> dict:
    """The first onset after the step: the baseline, a shear step, a normal
    step (tau continuous, theta_new = theta (sigma_old/sigma_new)^(alpha/b)),
    applied by hand on the reference's state (mu = tau/sigma, theta, slip)."""
    exp = from_dict(_stick_slip(T_END, material=dict(_stick_slip(1)["material"], alpha=ALPHA)))
    ref = Reference(exp)
    y = _radau(ref, [exp.law.initial_state(exp)[0], 20.0, 0.0], 0.0, T_STEP, False).y[:, -1]
    shear, normal = y.copy(), y.copy()
    shear[0] += SHEAR_STEP / ref.sigma
    s_old, s_new = ref.sigma, ref.sigma + NORMAL_STEP
    after = copy.copy(ref)
    after.sigma, after.k, after.e = s_new, ref.k * s_old / s_new, ref.e * s_old / s_new
    normal[0] *= s_old / s_new
    normal[1] *= (s_old / s_new) ** (ALPHA / exp.material.b)
    return {name: _radau(r, y0, T_STEP, T_END, True).t_events[0][0]
            for name, r, y0 in (("baseline", ref, y), ("shear", ref, shear), ("normal", after, normal))}


@functools.lru_cache(maxsize=None)
def _our_onset(component: str | None, amplitude: float) -> float:
    """Our first onset after the step (rodas5p, rtol 1e-10)."""
    d = _stick_slip(T_END, solver={"method": "rodas5p", "rtol": 1e-10})
    d["material"] = dict(d["material"], alpha=ALPHA)
    if component:
        d["stress"] = [{"kind": "step", "component": component, "amplitude": amplitude,
                        "start_time": T_STEP}]
    r = triggering.run(d)
    assert r.ok
    on = r.events.onset_time_s.to_numpy()
    return float(on[on > T_STEP][0])


@pytest.mark.parametrize("component, amplitude", [("shear", SHEAR_STEP), ("normal", NORMAL_STEP)])
def test_b_a_stress_step_is_solved_exactly(component, amplitude, radau_steps):
    """The clock advance of the next slip against Radau at rtol 1e-12, the
    jump applied by hand: to 1e-4 relative (measured: printed)."""
    ours = _our_onset(None, 0.0) - _our_onset(component, amplitude)
    theirs = radau_steps["baseline"] - radau_steps[component]
    err = abs(ours / theirs - 1)
    print(f"{component} step {amplitude} MPa: clock advance {ours:.10g} s (Radau {theirs:.10g} s), "
          f"relative error {err:.2g}")
    assert theirs > 1.0                       # a real advance, not noise
    assert err < 1e-4


# --- c. the plane-wave mapping --------------------------------------------

def test_c_plane_wave_stress_peaks_at_g_pgv_over_cs():
    """A waveform shear stress (IU.ULN LH1, response removed, 0.01-0.1 Hz,
    G = 30 GPa, c_s = 3.5 km/s) on a stable slider, the record sped up 100
    times (its peak, 1970 s into it, at 19.7 s): the trajectory's peak
    |shear_stress_perturbation_MPa| is G PGV / c_s with ObsPy's PGV.  Every
    sample is a breakpoint and the stress is linear between them, so the
    peak is a row of the trajectory; read_velocity's PGV is ObsPy's to
    1e-6 (test_wave_stress), so 1e-3 is a bound with room, tighter than
    the issue's few percent."""
    d = read_yaml((ROOT / "experiments" / "rate-and-state" / "rsf-velocity-step.yaml").read_text())[0]
    d["loading"] = [{"velocity": "1 um/s", "until_time": 30}]
    d.pop("trajectory", None)
    d["stress"] = [{"kind": "waveform", "component": "shear", "file": str(ULN), "response": str(ULN_XML),
                    "bandpass": [0.01, 0.1], "mapping": "plane-wave", "shear_modulus": "30 GPa",
                    "shear_wave_speed": "3.5 km/s", "time_scale": 0.01, "start_time": 0}]
    r = triggering.run(d)
    assert r.ok
    tau = r.trajectory.shear_stress_perturbation_MPa.to_numpy()
    pgv = float(np.max(np.abs(_obspy_uln((0.01, 0.1)).data)))
    expected = G * pgv / C_S
    peak = float(np.max(np.abs(tau)))
    print(f"peak dynamic stress {peak:.6g} MPa, G PGV/c_s {expected:.6g} MPa (PGV {pgv:.6g} m/s), "
          f"relative difference {peak / expected - 1:.2g}")
    assert abs(peak / expected - 1) < 1e-3
    t_peak = r.trajectory.time_s.to_numpy()[np.argmax(np.abs(tau))]
    assert abs(t_peak - 19.70) < 0.01 + 1e-9


# --- d. bad input ---------------------------------------------------------

BAD = [
    ("unknown component", {"kind": "step", "component": "tensile", "amplitude": 0.05, "start_time": 100},
     "stress[0].component"),
    ("step with a duration", {"kind": "step", "component": "shear", "amplitude": 0.05, "start_time": 100,
                              "duration": 10}, "stress[0].duration"),
    ("normal step of -sigma", {"kind": "step", "component": "normal", "amplitude": -10, "start_time": 100},
     "stress[0].amplitude"),
    ("normal pulse below -sigma", {"kind": "gaussian", "component": "normal", "amplitude": "-12 MPa",
                                   "sigma": 2, "center_time": 100}, "stress[0].amplitude"),
    ("plane wave without c_s", {"kind": "waveform", "component": "shear", "file": str(ULN),
                                "response": str(ULN_XML), "mapping": "plane-wave",
                                "shear_modulus": "30 GPa"}, "stress[0].shear_wave_speed"),
    ("plane wave without c_p", {"kind": "waveform", "component": "normal", "file": str(ULN),
                                "response": str(ULN_XML), "mapping": "plane-wave",
                                "shear_modulus": "30 GPa"}, "stress[0].p_wave_speed"),
]


@pytest.mark.parametrize("case, entry, key", BAD, ids=[b[0] for b in BAD])
def test_d_bad_stress_is_refused_at_validation_before_anything_runs(case, entry, key, tmp_path,
                                                                    monkeypatch, capsys):
    import yaml

    import triggering.runner
    from triggering.cli import main

    def must_not_run(*a, **kw):
        raise AssertionError("integrated a spec that validation should have refused")
    monkeypatch.setattr(triggering.runner, "run", must_not_run)
    monkeypatch.setattr(triggering.runner, "start", must_not_run)
    d = _stick_slip(1000, stress=[entry])
    with pytest.raises(SpecError) as exc:
        from_dict(d)
    assert exc.value.key == key, exc.value
    spec = tmp_path / "bad.yaml"
    spec.write_text(yaml.safe_dump(d, sort_keys=False))
    for argv in (["validate", str(spec)], ["run", str(spec), "-o", str(tmp_path / "out")]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("error: ") and f": {key}: " in err[0], err
    assert not (tmp_path / "out").exists()


# --- e. STZ ----------------------------------------------------------------

def _stz(stress=()):
    d = read_yaml((PAPER / "fig3-frictional-60MPa.yaml").read_text())[0]
    d["loading"] = [{"shear_rate": 100, "until_strain": 2.0}]
    d["stress"] = list(stress)
    r = triggering.run(d)
    assert r.ok
    return r


@pytest.fixture(scope="module")
def stz_baseline():
    return _stz()


def _at_jump(tr, t0):
    """The two trajectory rows at a state jump's time: before and after."""
    rows = tr[tr.time_s == t0]
    assert len(rows) == 2
    return rows.iloc[0], rows.iloc[1]


def test_e_stz_shear_step_jumps_the_stress_and_advances_the_slip(stz_baseline):
    """Frictional sand at 60 MPa, 100/s (Fig. 3), a shear step at mid-cycle.
    0.2 MPa: the trajectory's shear stress jumps by 0.2 MPa, chi and the
    plastic strain do not, and the next slip comes earlier, by less than
    amplitude / mean stressing rate (measured 7.1e-6 s against 3.8e-5 s; 0.05
    MPa: 6.6e-6 against 9.5e-6): in mid-cycle the layer creeps (gdot_pl
    about 44/s of the imposed 100/s) and the flow the step adds relaxes part
    of it.  1 MPa: the layer is pushed past yield and slips at the step
    itself, a partial slip (measured stress drop 11 MPa against 26)."""
    ev0 = stz_baseline.events
    on = ev0.onset_time_s.to_numpy()
    t0 = 0.5 * (on[1] + on[2])
    rate = ev0.stress_drop_MPa.iloc[2] / ev0.recurrence_s.iloc[2]
    r = _stz([{"kind": "step", "component": "shear", "amplitude": 0.2, "start_time": t0}])
    before, after = _at_jump(r.trajectory, t0)
    assert after.shear_stress_MPa - before.shear_stress_MPa == pytest.approx(0.2, rel=1e-9)
    assert after.shear_stress_perturbation_MPa - before.shear_stress_perturbation_MPa == 0.2
    assert after.chi == before.chi and after.plastic_strain == before.plastic_strain
    nxt = r.events.onset_time_s.to_numpy()
    advance = on[2] - nxt[nxt >= t0][0]
    print(f"STZ shear step 0.2 MPa at {t0:.6g} s: clock advance {advance:.3g} s, amplitude / mean "
          f"stressing rate {0.2 / rate:.3g} s (recurrence {ev0.recurrence_s.iloc[2]:.4g} s)")
    assert 10 * r.experiment.solver.rtol * on[2] < advance < 0.2 / rate     # above the noise of onsets
    big = _stz([{"kind": "step", "component": "shear", "amplitude": 1.0, "start_time": t0}]).events
    first = big[big.onset_time_s >= t0].iloc[0]
    assert first.onset_time_s == t0
    assert first.stress_drop_MPa < 0.6 * ev0.stress_drop_MPa.iloc[2]


def test_e_stz_normal_step_changes_the_pressure_of_the_shear_stress(stz_baseline):
    """A normal step of +6 MPa: the shear stress s = mu p is continuous and
    mu jumps by p_old/p_new, so the pressure after the step is the one that
    turns mu into stress; the slip comes later (a clamped fault)."""
    on = stz_baseline.events.onset_time_s.to_numpy()
    t0 = 0.5 * (on[1] + on[2])
    r = _stz([{"kind": "step", "component": "normal", "amplitude": 6.0, "start_time": t0}])
    tr = r.trajectory
    before, after = _at_jump(tr, t0)
    assert after.shear_stress_MPa == pytest.approx(before.shear_stress_MPa, rel=1e-12)
    assert after.mu / before.mu == pytest.approx(60.0 / 66.0, rel=1e-12)
    assert after.normal_stress_perturbation_MPa == 6.0 and before.normal_stress_perturbation_MPa == 0.0
    late = tr[tr.time_s > t0]
    assert np.allclose(late.shear_stress_MPa, late.mu * 66.0, rtol=1e-12)
    nxt = r.events.onset_time_s.to_numpy()
    assert nxt[nxt > t0][0] > on[2]


# --- f. branched against independent clock-advance runs --------------------

@pytest.mark.parametrize("name", ["rsf-static-step", "rsf-dynamic-gaussian"])
def test_f_branched_clock_advance_equals_independent_runs_in_fewer_steps(name, gomberg):
    """Branched (from the baseline's state at the pulse start) against
    every perturbed run from t = 0: the same clock advances to 1e-5 of a
    recurrence (the extra breakpoints, at every pulse start and the stop,
    change the steps taken, at rtol 1e-6), in fewer steps."""
    exp = load(TRIGGERING / f"{name}.yaml")
    ca = dataclasses.replace(exp.clock_advance, threshold=None)
    branched = gomberg[name]
    alone = triggering.clock_advance(exp, ca, branch=False)
    a, b = branched.table, alone.table
    assert list(a.phase) == list(b.phase) and (b.status == "success").all()
    diff = np.abs(a.clock_advance_norm.to_numpy() - b.clock_advance_norm.to_numpy())
    sb, si = branched.summary["steps_accepted"], alone.summary["steps_accepted"]
    print(f"{name}: {len(a)} pulses, {sb} steps branched, {si} independent; largest difference "
          f"{diff.max():.2g} recurrences")
    assert diff.max() < 1e-5
    assert (a.triggered.to_numpy() == b.triggered.to_numpy()).all()
    assert sb < si


# --- the figure (experiments/triggering/static-dynamic.yaml) ----------------

@pytest.fixture(scope="module")
def figure_data():
    from triggering.figures import static_dynamic
    return static_dynamic.compute(static_dynamic.load_spec(TRIGGERING / "static-dynamic.yaml"))


def test_thresholds_fall_with_phase_and_the_figure_draws_them(figure_data, tmp_path):
    """The threshold searches of the figure: the smallest shear step that
    starts the slip at the step, and the smallest Gaussian peak that starts
    it while the pulse lasts, both falling through the cycle (from phase
    0.2: just after a slip the fault is still decelerating); where the
    baseline itself slips during the Gaussian, there is none."""
    from test_report import check_png
    from triggering.figures import static_dynamic
    for k in ("static", "dynamic"):
        th = figure_data[k]["threshold"].set_index("phase")
        ok = th[th.status == "success"]
        print(f"{k} thresholds (MPa): " + ", ".join(f"{p}: {v:.3g}" for p, v in ok.threshold.items()))
        assert len(ok) >= 9 and ((ok.upper - ok.lower) <= 0.011 * ok.upper).all()
        assert (np.diff(ok.threshold[ok.index >= 0.2].to_numpy()) < 0).all()
        assert (ok.threshold > 0.05).all()          # the clock-advance amplitude triggers nowhere
        skipped = th[th.status != "success"]
        assert (skipped.status == "slips during the pulse without it").all()
        table = figure_data[k]["table"].set_index("phase").loc[skipped.index]
        assert (table.pulse_end_s >= table.baseline_onset_s).all()
    acting = figure_data["dynamic"]["table"].set_index("phase").acting_phase
    assert acting.loc[0.5] == pytest.approx(0.5 + 16.0 / figure_data["static"]["summary"]["cycle_length_s"])
    path = static_dynamic.render(None, tmp_path, data=figure_data)
    assert path.name == "static-dynamic.png"
    check_png(path)


def test_a_bad_figure_spec_is_one_line_and_exit_2(tmp_path, capsys):
    from triggering.cli import main
    spec = tmp_path / "f.yaml"
    spec.write_text(f"figure: static-dynamic\nstatic: {TRIGGERING / 'rsf-dynamic-gaussian.yaml'}\n"
                    f"dynamic: {TRIGGERING / 'rsf-static-step.yaml'}\n")
    assert main(["figure", str(spec), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and ": static: " in err[0], err
    assert not (tmp_path / "out").exists()
