"""The CNS law (model: cns) against an independent formulation and against
QDYN's published CNS examples.

The reference is QDYN's own formulation ([VdE] sec. 3.2), not ours: the
state is the gouge's frictional stress tau (not the applied stress over
sigma), the porosity and the slip, with radiation damping folded into the
stress rate, d tau/dt = [K (V_lp - V) - eta V_phi phi'] / (1 + eta V_tau),
V explicit in (tau, phi); written here in plain Python floats from the
equations of docs/cns.md and integrated by scipy's Radau at rtol 1e-11 (1e-10 for the stick-slip
cycles: their onsets move by 1e-11 of their time between the two).
QDYN's outputs (data/qdyn/, GPL-3.0 data, see data/README.md) are compared
by their features: steady states, peaks, troughs and recurrence.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import triggering
from triggering.experiment.load import SpecError, from_dict, read_yaml

ROOT = Path(__file__).resolve().parents[1]
SPECS = ROOT / "experiments" / "cns"
QDYN = ROOT / "data" / "qdyn"


def _spec(name: str, **changes) -> dict:
    d = read_yaml((SPECS / f"{name}.yaml").read_text())[0]
    d.update(changes)
    return d


class Reference:
    """The CNS spring-slider in QDYN's variables (tau, phi, slip), MPa."""

    def __init__(self, exp):
        m = exp.material
        self.m, self.sigma = m, exp.pressure
        self.K, self.eta = exp.spring.stiffness, exp.spring.radiation_damping

    def rates(self, tau, phi):
        """(V, V_tau, V_phi, d phi/dt) from the equations, term by term."""
        m, s = self.m, self.sigma
        tp = 2 * m.dilatancy_factor * (m.phi_c - phi)
        x = (tau * (1 - m.mu_star * tp) - s * (m.mu_star + tp)) / (m.a_tilde * (s + tau * tp))
        gr = m.gamma_dot_star * math.exp(x)
        d2 = m.a_tilde * (s + tau * tp) ** 2
        gr_tau, gr_phi = gr * s * (1 + tp ** 2) / d2, gr * 2 * m.dilatancy_factor * (s ** 2 + tau ** 2) / d2
        cr = cr_tau = cr_phi = comp = 0.0
        for c in m.creep:
            g = c.A * (tau * (m.phi_c / (m.phi_c - phi)) ** c.m) ** c.n
            cr, cr_tau, cr_phi = cr + g, cr_tau + c.n * g / tau, cr_phi + c.m * c.n * g / (m.phi_c - phi)
            comp += c.A * (s * ((phi - m.phi_0) / (m.phi_c - phi)) ** c.m) ** c.n
        h = m.thickness
        return h * (gr + cr), h * (gr_tau + cr_tau), h * (gr_phi + cr_phi), (1 - phi) * (tp * gr - comp)

    def rhs(self, vlp):
        def f(t, y):
            v, v_tau, v_phi, dphi = self.rates(y[0], y[1])
            return [(self.K * (vlp - v) - self.eta * v_phi * dphi) / (1 + self.eta * v_tau), dphi, v]
        return f

    def applied(self, tau, phi):
        """The stress the spring applies: tau + eta V."""
        return tau + self.eta * self.rates(tau, phi)[0]

    def solve(self, y0, t_edges, vlps, events=(), rtol=1e-11):
        out, y = [], np.array(y0, float)
        for (t0, t1), vlp in zip(zip(t_edges[:-1], t_edges[1:]), vlps):
            sol = solve_ivp(self.rhs(vlp), (t0, t1), y, method="Radau", rtol=rtol, atol=1e-2 * rtol,
                            dense_output=True, events=[e(self, vlp) for e in events])
            assert sol.success
            out.append(sol)
            y = sol.y[:, -1]
        return out


def _onset(ref, vlp):
    def ev(t, y):
        return ref.rates(y[0], y[1])[0] - 100 * vlp
    ev.direction = 1.0
    return ev


def _extremum(ref, vlp):
    def ev(t, y):
        return ref.rates(y[0], y[1])[0] - vlp
    return ev


@pytest.fixture(scope="module")
def velocity_step():
    """Ours and the reference on cns-velocity-step.yaml (the reference on
    the run's own segment ends: 500 um of load-point travel each)."""
    r = triggering.run(_spec("cns-velocity-step"))
    ref = Reference(r.experiment)
    edges = [0.0, 50.0, 50.0 + 500 / 15, 50.0 + 500 / 15 + 50.0]
    sols = ref.solve([3.0, 0.25, 0.0], edges, [1e-5, 1.5e-5, 1e-5])
    return r, ref, sols, edges


def _reference_at(ref, sols, edges, t):
    """The reference's applied stress and porosity at times t (eta = 0:
    the gouge's stress)."""
    assert ref.eta == 0
    k = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, len(sols) - 1)
    tau, phi = np.empty(len(t)), np.empty(len(t))
    for j, sol in enumerate(sols):
        if (k == j).any():
            y = sol.sol(t[k == j])
            tau[k == j], phi[k == j] = y[0], y[1]
    return tau, phi


def test_velocity_step_matches_radau(velocity_step):
    """QDYN's velocity step (eta = 0) as shipped (rtol 1e-6) against Radau
    at 1e-11: the stress and the porosity at every stored point within 2e-6
    (relative) and 2e-6 (measured 5.7e-7 and 4e-8), the peak after the step
    up and the trough after the step down within 5e-7 (relative; measured
    1.8e-7 and 2.1e-7: the crossing V = V_lp located on Rodas4's dense
    output)."""
    r, ref, sols, edges = velocity_step
    tr = r.trajectory
    tau, phi = _reference_at(ref, sols, edges, tr.time_s.to_numpy())
    err_tau = np.abs(tr.shear_stress_MPa.to_numpy() / tau - 1).max()
    err_phi = np.abs(tr.porosity.to_numpy() - phi).max()
    print(f"velocity step: stress within {err_tau:.3g} (relative), porosity within {err_phi:.3g}")
    assert err_tau < 2e-6 and err_phi < 2e-6
    for (t0, t1), pick in (((edges[1], edges[2]), np.argmax), ((edges[2], edges[3]), np.argmin)):
        seg = tr[(tr.time_s > t0) & (tr.time_s < t1)]
        ours = pick(seg.shear_stress_MPa.to_numpy())
        tt = np.linspace(t0, t0 + 5.0, 5001)
        theirs, _ = _reference_at(ref, sols, edges, tt)
        j = pick(theirs)
        print(f"extremum {seg.shear_stress_MPa.iloc[ours]:.9g} MPa at {seg.time_s.iloc[ours]:.6g} s; "
              f"reference {theirs[j]:.9g} at {tt[j]:.6g} s")
        assert seg.shear_stress_MPa.iloc[ours] == pytest.approx(theirs[j], rel=5e-7)


# --- stick-slip with radiation damping, against the reference ---------------

T_STICK = 2100.0          # two slips: the first at 1077 s, the second at 1997 s


@pytest.fixture(scope="module")
def stick_slip_reference():
    """The reference over the first two cycles of cns-stick-slip.yaml, with
    its slip onsets (V up through 100 V_lp) and stress extrema (V = V_lp)."""
    exp = from_dict(_spec("cns-stick-slip"))
    ref = Reference(exp)
    # our initial shear_stress is the applied stress: the gouge's tau is eta V below it
    y0 = [brentq(lambda tau: ref.applied(tau, 0.25) - 3.0, 2.9, 3.0, xtol=1e-15), 0.25, 0.0]
    (sol,) = ref.solve(y0, [0.0, T_STICK], [1e-6], events=(_onset, _extremum), rtol=1e-10)
    return ref, sol


def _stick_slip(until: float, **changes) -> dict:
    d = _spec("cns-stick-slip", **changes)
    d["loading"] = [{"velocity": "1 um/s", "until_time": until}]
    return d


def test_stick_slip_with_radiation_damping_matches_radau(stick_slip_reference):
    """QDYN's stick-slip (eta = 3.33 MPa s/m), rtol 1e-8 against Radau at
    1e-10 over two cycles: slip onsets within 1e-7 of their time, the
    stress at each extremum (the peaks before the slips, the troughs
    after) within 1e-7 (relative)."""
    ref, sol = stick_slip_reference
    d = _stick_slip(T_STICK)
    d["solver"] = {"method": "rodas", "rtol": 1e-8}
    r = triggering.run(d)
    ev = r.events
    onsets = sol.t_events[0]
    assert len(onsets) == len(ev) == 2
    err = np.abs(ev.onset_time_s.to_numpy() / onsets - 1).max()
    # extrema: ours are the rows where V crosses V_lp (the catalog's peak
    # and trough come from the crossing log); the reference's at its events
    ext_ref = np.array([ref.applied(y[0], y[1]) for y in sol.y_events[1]])
    tr = r.trajectory
    ours = []
    for t in sol.t_events[1]:
        near = tr[(tr.time_s > t - 30) & (tr.time_s < t + 30)]
        ours.append(near.shear_stress_MPa.max() if len(ours) % 2 == 0 else near.shear_stress_MPa.min())
    err_ext = np.abs(np.array(ours) / ext_ref - 1).max()
    print(f"stick-slip: onsets {onsets} s within {err:.3g}; extrema {ext_ref} MPa within {err_ext:.3g}")
    assert err < 1e-7 and err_ext < 1e-7


# --- QDYN's outputs -----------------------------------------------------------

def _qdyn(name: str) -> pd.DataFrame:
    d = pd.read_csv(QDYN / f"cns_{name}.csv")
    return d.assign(tau=d.shear_stress_Pa / 1e6)


def test_velocity_step_against_qdyn(velocity_step):
    """The state at the end of each segment (QDYN's rows 157, 265 and the
    last), the peak after the step up and the trough after the step down:
    stress within 5e-6 (relative), porosity within 2e-6.  Measured: 3.6e-6
    at the end of the first segment (the approach to steady sliding is
    slow, and QDYN's segment ended 0.9 s later than ours: 3.42779 against
    our 3.427802 MPa, the fixed point 3.427750), 1.3e-6 and 1.0e-6 at the
    others, 1.6e-6 at the peak (3.4644055 against QDYN's 3.46440), 1.7e-6 at
    the trough; QDYN prints 6-7 digits.  The fixed point solved directly
    (cns.steady_state) within 1.2e-5 of QDYN's (not fully settled) value
    at 10 um/s, 3e-6 at 15 um/s."""
    from triggering.model.cns import steady_state
    r = velocity_step[0]
    q = _qdyn("velocity_step")
    tr = r.trajectory
    exp = r.experiment
    for row, t_end, v in ((157, 50.0, 1e-5), (265, 50 + 500 / 15, 1.5e-5), (376, 50 + 500 / 15 + 50, 1e-5)):
        ours = tr[tr.time_s <= t_end + 1e-9].iloc[-1]
        tau_ss, phi_ss = steady_state(exp.material, exp.pressure, v)
        print(f"steady at {v * 1e6:g} um/s: ours {ours.shear_stress_MPa:.7g} MPa, {ours.porosity:.6g}; "
              f"solved {tau_ss:.7g}, {phi_ss:.6g}; QDYN {q.tau[row]:.7g}, {q.porosity[row]:.6g}")
        assert ours.shear_stress_MPa == pytest.approx(q.tau[row], rel=5e-6)
        assert tau_ss == pytest.approx(q.tau[row], rel=1.5e-5)
        assert abs(ours.porosity - q.porosity[row]) < 2e-6 and abs(phi_ss - q.porosity[row]) < 1e-5
    up = tr[(tr.time_s > 50) & (tr.time_s < 50 + 500 / 15)].shear_stress_MPa.max()
    down = tr[tr.time_s > 50 + 500 / 15].shear_stress_MPa.min()
    q_up, q_down = q.tau[158:266].max(), q.tau[266:].min()
    print(f"peak after the step up: ours {up:.7g}, QDYN {q_up:.7g}; trough after the step down: "
          f"ours {down:.7g}, QDYN {q_down:.7g} MPa")
    assert up == pytest.approx(q_up, rel=5e-6) and down == pytest.approx(q_down, rel=5e-6)


@pytest.fixture(scope="module")
def stick_slip():
    return triggering.run(_spec("cns-stick-slip"))


def _down_crossings(t, tau, level=4.1):
    i = np.where((tau[:-1] > level) & (tau[1:] <= level))[0]
    return t[i] + (level - tau[i]) * (t[i + 1] - t[i]) / (tau[i + 1] - tau[i])


def test_stick_slip_against_qdyn(stick_slip):
    """Ten cycles over 1e4 s: the times the stress falls through 4.1 MPa
    mid-slip (QDYN samples every 2.5e-4 s there) within 3e-6 of QDYN's, the
    recurrence (920.212 s) within 2e-6, peaks and troughs (QDYN's tau is
    the gouge's stress, eta V below the applied one: 3e-6 MPa at V_lp)
    within 1e-5 (their sampling: 1.9 s apart at the peaks), the porosity's
    least value per cycle within 1e-5.  Measured: the slips come 2.6 ms
    later than QDYN's at the first and 1.2 ms more each cycle (2.4e-6 of
    the time, 1.2e-6 of the recurrence); ours agree with the Radau
    reference to 4e-10 (test above), so that is QDYN's own error."""
    from scipy.signal import find_peaks
    r = stick_slip
    q = _qdyn("stick_slip")
    tr = r.trajectory
    t, tau = tr.time_s.to_numpy(), tr.shear_stress_MPa.to_numpy()
    ours, theirs = _down_crossings(t, tau), _down_crossings(q.time_s.to_numpy(), q.tau.to_numpy())
    assert len(ours) == len(theirs) == 10 == len(r.events)
    print("slips (s): ours", ours, "QDYN", theirs)
    print("relative differences:", ours / theirs - 1, np.diff(ours) / np.diff(theirs) - 1)
    assert np.abs(ours / theirs - 1).max() < 3e-6
    assert np.abs(np.diff(ours) / np.diff(theirs) - 1).max() < 2e-6
    qp, _ = find_peaks(q.tau.to_numpy())
    qt, _ = find_peaks(-q.tau.to_numpy())
    edges = np.concatenate([[0.0], ours, [t[-1]]])
    for k in range(10):
        cycle = tr[(tr.time_s > edges[k]) & (tr.time_s < edges[k + 1])]
        assert cycle.shear_stress_MPa.max() == pytest.approx(q.tau[qp[k]], rel=1e-5)
        after = tr[(tr.time_s > edges[k + 1]) & (tr.time_s < edges[k + 1] + 100)]
        assert after.shear_stress_MPa.min() == pytest.approx(q.tau[qt[k]], rel=1e-5)
        assert abs(cycle.porosity.min() - q.porosity[qp[k] - 50:qp[k] + 50].min()) < 1e-5


# --- the package's machinery on the CNS law ----------------------------------

def test_default_initial_state_is_steady_sliding():
    """No ``initial``: steady sliding at the first load-point velocity
    (cns.steady_state, with eta V added to the applied stress): the run
    stays there, V = V_lp and the porosity still, to 1e-9."""
    d = _spec("cns-stick-slip")
    del d["initial"]
    d["loading"] = [{"velocity": "1 um/s", "until_time": 50}]
    r = triggering.run(d)
    tr = r.trajectory
    assert np.abs(tr.slip_velocity_m_s / 1e-6 - 1).max() < 1e-9
    assert np.abs(tr.porosity - tr.porosity.iloc[0]).max() < 1e-9
    assert np.abs(tr.mu - tr.mu.iloc[0]).max() < 1e-9


def test_regimes_through_a_stiffness_sweep(tmp_path):
    """A sweep of spring.stiffness (regime output, stopping once certain):
    stick-slip on QDYN's soft spring, steady sliding (or a decaying
    oscillation) on the velocity step's stiff one."""
    d = _stick_slip(2e4)
    d["outputs"] = ["regime", "summary"]
    d["sweep"] = {"spring.stiffness": [2e3, 2e5]}          # MPa/m
    res = triggering.sweep(d, tmp_path / "k", workers=1, progress=False)
    t = res.table.sort_values("spring.stiffness")
    assert (t.status == "success").all() and t.regime_certain.all()
    assert t.regime.iloc[0] == "stick-slip"
    assert t.regime.iloc[1] in ("steady sliding", "decaying oscillation")
    assert "final_porosity" in t


T_STEP = 1500.0       # mid-cycle 1 (slips at 1077 and 1997 s)


def _onset_after(ref, y0, t0, t1):
    """The reference's first slip onset after t0 (Radau, rtol 1e-10)."""
    onset = _onset(ref, 1e-6)
    onset.terminal = True
    sol = solve_ivp(ref.rhs(1e-6), (t0, t1), y0, method="Radau", rtol=1e-10, atol=1e-12, events=[onset])
    assert sol.success
    return sol.t_events[0]


@pytest.mark.parametrize("component, amplitude", [("shear", 0.05), ("normal", -0.2)])
def test_stress_step_matches_radau(component, amplitude, stick_slip_reference):
    """A step of the shear or normal stress mid-cycle: the applied stress
    (plus the shear step) and the porosity carry over, the gouge's tau
    jumps to the balance at the new stresses; the next slip within 1e-7
    of the reference (Radau, rtol 1e-10) restarted by hand at the step.
    Measured: 1957.59496 s after the shear step, 1836.57625 s after the
    normal one (the baseline's: 1996.81141 s), equal to all 9 digits."""
    import dataclasses
    ref, sol = stick_slip_reference
    d = _stick_slip(T_STICK)
    d["solver"] = {"method": "rodas", "rtol": 1e-8}
    d["stress"] = [{"kind": "step", "component": component, "amplitude": amplitude, "start_time": T_STEP}]
    r = triggering.run(d)
    y = sol.sol(T_STEP)
    tau_s = ref.applied(y[0], y[1]) + (amplitude if component == "shear" else 0.0)
    after = ref
    if component == "normal":
        exp = from_dict(_stick_slip(T_STICK))
        after = Reference(dataclasses.replace(exp, pressure=exp.pressure + amplitude))
    tau = brentq(lambda x: after.applied(x, y[1]) - tau_s, tau_s - 1.0, tau_s, xtol=1e-15)
    onsets = _onset_after(after, [tau, y[1], y[2]], T_STEP, T_STICK)
    ours = r.events.onset_time_s.to_numpy()
    print(f"{component} step {amplitude} MPa at {T_STEP} s: next slip {ours[1]:.9g} s, "
          f"reference {onsets[0]:.9g} s (baseline {sol.t_events[0][1]:.9g} s)")
    assert ours[0] == pytest.approx(sol.t_events[0][0], rel=1e-7)
    assert ours[1] == pytest.approx(onsets[0], rel=1e-7)
    assert (ours[1] < sol.t_events[0][1]) == (component == "shear" or amplitude < 0)


def test_clock_advance_of_a_shear_pulse_equals_separate_runs():
    """clock_advance (branched runs from the baseline) on CNS: a Gaussian
    shear pulse at two phases of cycle 2 advances the next slip by what an
    independent run with the pulse in its stress list gives, to 1e-6 s."""
    d = _stick_slip(4000)
    d["solver"] = {"method": "rodas", "rtol": 1e-8}
    d["outputs"] = ["events", "summary"]
    d["clock_advance"] = {"stress": {"kind": "gaussian", "component": "shear", "amplitude": 0.1,
                                     "sigma": 5}, "cycle": 2, "phase": [0.5, 0.9], "events_after": 1}
    res = triggering.clock_advance(from_dict(d))
    t = res.table
    assert (t.status == "success").all() and (t.clock_advance_s > 0).all()
    base = res.baseline_events.onset_time_s.to_numpy()
    for _, row in t.iterrows():
        alone = dict(d)
        del alone["clock_advance"]
        centre = row.pulse_start_s + 8 * 5        # a Gaussian starts 8 sigma before its peak
        alone["stress"] = [{"kind": "gaussian", "component": "shear", "amplitude": 0.1, "sigma": 5,
                            "center_time": centre}]
        ev = triggering.run(alone).events.onset_time_s.to_numpy()
        k = np.searchsorted(base, row.pulse_start_s)
        assert row.clock_advance_s == pytest.approx(base[k] - ev[k], abs=1e-6)
    assert t.clock_advance_s.iloc[1] > t.clock_advance_s.iloc[0]


@pytest.mark.parametrize("change, key, words", [
    ({"material": {"a_tilde": 0.02, "mu_star": 0.4, "thickness": "0.1 mm"}}, "material.creep",
     "required key is missing"),
    ({"material": {"a": 0.005, "a_tilde": 0.02, "mu_star": 0.4, "thickness": "0.1 mm", "creep": []}},
     "material.a", "a key of the rate-and-state model, not of cns"),
    ({"material": {"a_tilde": 0.02, "mu_star": 0.4, "thickness": "0.1 mm", "phi_0": 0.4, "creep": []}},
     "material.phi_0", "phi_0 < phi_c"),
    ({"material": {"a_tilde": 0.02, "mu_star": 0.4, "thickness": "0.1 mm", "creep": [{"A": "1 m/s"}]}},
     "material.creep[0].A", "MPa^-n s^-1"),
    ({"material": {"a_tilde": 0.02, "mu_star": 0.4, "thickness": "1 s", "creep": []}},
     "material.thickness", "a number in m"),
    ({"initial": {"shear_stress": 3, "porosity": 0.33}}, "initial.porosity", "below phi_c (0.32)"),
    ({"initial": {"velocity": "1 um/s"}}, "initial.velocity", "a key of the rate-and-state model"),
    ({"initial": {"porosity": 0.25}}, "initial.shear_stress", "required key is missing"),
    ({"vibration": []}, "vibration", "a key of the stz model, not of cns"),
    ({"loading": [{"shear_rate": 1, "until_strain": 1}]}, "loading[0].shear_rate", "stz model"),
    ({"model": "cnn"}, "model", "did you mean 'cns'"),
    ({"stress": [{"kind": "step", "component": "shear", "amplitude": 0.1, "start_strain": 1}]},
     "stress[0].start_strain", "not for cns"),
])
def test_bad_cns_specs_name_the_key_and_the_law(change, key, words):
    d = {**_spec("cns-stick-slip"), **change}
    with pytest.raises(SpecError) as err:
        from_dict(d, "cns.yaml")
    assert err.value.key == key and words in str(err.value), str(err.value)


def test_columns_summary_and_round_trip(stick_slip, tmp_path):
    r = stick_slip
    assert list(r.trajectory.columns) == ["time_s", "mu", "shear_stress_MPa", "slip_velocity_m_s",
                                          "slip_m", "porosity", "load_point_displacement_m"]
    ev = r.events
    assert {"slip_m", "porosity_onset", "porosity_change", "peak_slip_velocity_m_s",
            "onset_load_point_displacement_m"} <= set(ev.columns)
    assert (ev.porosity_change > 0).all()            # the gouge dilates as it slips
    assert r.summary["model"] == "cns" and r.summary["regime"] == "stick-slip"
    assert set(r.summary["final_state"]) == {"mu", "porosity", "slip_m", "load_point_displacement_m"}
    r.write(tmp_path)
    from triggering.experiment.load import load
    assert load(tmp_path / "spec.yaml") == r.experiment
