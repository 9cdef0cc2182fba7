"""Rate-and-state friction (model: rate-and-state) against rsfmodel's
published test and an independent reference: the same equations written
here in plain numpy, with theta itself (not its logarithm) as the state
and V from the force balance by root-finding, integrated by scipy's Radau
at rtol 1e-12."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import triggering
from triggering.experiment.load import SpecError, from_dict, load, read_yaml
from triggering.model.rate_state import critical_stiffness

ROOT = Path(__file__).resolve().parents[1]
SPECS = ROOT / "experiments" / "rate-and-state"

# rsfmodel, tests/rsf_tests.py (TestDeiterichOneStateVar2.test_friction): mu at t = 0, 1, ..., 40 s
RSFMODEL_MU = np.array([
    0.6, 0.6, 0.6, 0.6, 0.6, 0.6, 0.6, 0.6, 0.6, 0.6, 0.6, 0.60720485, 0.60186637, 0.5840091,
    0.58563096, 0.58899543, 0.58998186, 0.58879751, 0.58803412, 0.58825653, 0.58858313, 0.58860319,
    0.58848625, 0.58844431, 0.58847472, 0.58849913, 0.58849522, 0.58848506, 0.58848348, 0.58848674,
    0.5884883, 0.58848756, 0.58848677, 0.5884868, 0.58848711, 0.58848718, 0.5884871, 0.58848704,
    0.58848706, 0.58848708, 0.58848708])


def _spec(name: str) -> dict:
    return read_yaml((SPECS / f"{name}.yaml").read_text())[0]


class Reference:
    """The spring-slider of :mod:`triggering.model.rate_state`, written
    independently: state (tau/sigma, theta, slip), V solved from
    mu = f(V, theta) + (eta/sigma) V with brentq."""

    def __init__(self, exp):
        m, s = exp.material, exp.spring
        self.m, self.sigma = m, exp.pressure
        self.k, self.e = s.stiffness / exp.pressure, s.radiation_damping / exp.pressure
        self.segments = exp.loading

    def velocity(self, mu, theta):
        m = self.m
        c = mu - m.mu0 - m.b * math.log(m.v0 * theta / m.dc)
        if self.e == 0:
            return m.v0 * math.exp(c / m.a)
        g = lambda x: m.a * x + self.e * m.v0 * math.exp(x) - c
        hi = c / m.a + 1.0
        lo = min(c / m.a, math.log(max(c, 1e-300) / (self.e * m.v0))) - 50.0
        return m.v0 * math.exp(brentq(g, lo, hi, xtol=1e-15, rtol=1e-15))

    def rhs(self, vlp):
        m = self.m

        def f(t, y):
            v = self.velocity(y[0], y[1])
            x = v * y[1] / m.dc
            dth = 1.0 - x if m.state_law == "aging" else -x * math.log(x)
            return [self.k * (vlp - v), dth, v]
        return f

    def solve(self, y0, t_segments, vlps, dense=False, events=()):
        out, y = [], np.array(y0, float)
        t0 = 0.0
        for t1, vlp in zip(t_segments, vlps):
            sol = solve_ivp(self.rhs(vlp), (t0, t1), y, method="Radau", rtol=1e-12, atol=1e-14,
                            dense_output=dense, events=[e(self, vlp) for e in events])
            out.append(sol)
            y, t0 = sol.y[:, -1], t1
        return out


def test_velocity_step_matches_rsfmodel_and_radau():
    """rsfmodel's velocity step (aging law, 1 -> 10 um/s at 10 s): mu at
    t = 0..40 s within 1e-8 of its truth table and 1e-9 of Radau."""
    r = triggering.run(load(SPECS / "rsf-velocity-step.yaml"))
    mu = r.trajectory.mu.to_numpy()
    assert np.array_equal(r.trajectory.time_s.to_numpy(), np.arange(41.0))
    assert np.abs(mu - RSFMODEL_MU).max() < 1e-8
    exp = r.experiment
    ref = Reference(exp)
    sols = ref.solve([0.6, 10.0, 0.0], [10.0, 40.0], [1e-6, 1e-5], dense=True)
    t = np.arange(41.0)
    mu_ref = np.where(t <= 10, sols[0].sol(np.minimum(t, 10))[0], sols[1].sol(np.maximum(t, 10))[0])
    assert np.abs(mu - mu_ref).max() < 1e-9
    # slip and load-point displacement are integrated, not summed afterwards
    assert r.trajectory.load_point_displacement_m.iloc[-1] == pytest.approx(10e-6 + 30 * 1e-5, rel=1e-9)
    assert r.trajectory.slip_m.iloc[-1] == pytest.approx(sols[1].y[2, -1], rel=1e-9)


# two tableaus on one compiled kernel (each kernel costs about a minute to
# compile on a clean clone: the suite compiles the Rodas and Radau5 kernels of
# STZ and the Rodas kernel of rate and state)
@pytest.mark.parametrize("method", ["rodas", "rodas5p"])
def test_slip_law_velocity_step_matches_radau(method):
    d = _spec("rsf-velocity-step")
    d["material"] = dict(d["material"], state_law="slip")
    d["solver"] = {"method": method, "rtol": 1e-9}
    r = triggering.run(d)
    ref = Reference(r.experiment)
    sols = ref.solve([0.6, 10.0, 0.0], [10.0, 40.0], [1e-6, 1e-5], dense=True)
    tr = r.trajectory
    late = tr[tr.time_s >= 10]
    assert np.abs(late.mu.to_numpy() - sols[1].sol(late.time_s.to_numpy())[0]).max() < 1e-9
    theta = sols[1].sol(late.time_s.to_numpy())[1]
    assert np.allclose(late.theta_s.to_numpy(), theta, rtol=1e-8)


def test_slide_hold_slide_heals_like_radau():
    """The friction peak on reloading after a hold, against hold time:
    equal to Radau's to 1e-7, growing like b ln(t_hold) for long holds
    (the aging law's healing, Beeler et al. 1994)."""
    peaks = {}
    for hold in (10.0, 100.0, 1000.0):
        d = _spec("rsf-slide-hold-slide")
        d["loading"][1]["duration"] = hold
        r = triggering.run(d)
        tr = r.trajectory
        after = tr[tr.time_s > 20 + hold]
        peak = after.mu.max()
        ref = Reference(r.experiment)
        y0 = [r.experiment.material.mu0, 1.0, 0.0]
        ts = [20.0, 20.0 + hold, 50.0 + hold]
        sols = ref.solve(y0, ts, [1e-5, 0.0, 1e-5], dense=True)
        tt = np.linspace(ts[1], ts[2], 200001)
        assert peak == pytest.approx(sols[2].sol(tt)[0].max(), abs=1e-7)
        peaks[hold] = peak - r.experiment.material.mu0
    b = 0.01
    rate = (peaks[1000.0] - peaks[100.0]) / math.log(10.0)
    assert 0.5 * b < rate < 1.2 * b, peaks


def _extremum_events(ref, vlp):
    def ev(t, y):
        return ref.velocity(y[0], y[1]) - vlp
    return ev


def _onset_events(ref, vlp):
    def ev(t, y):
        return ref.velocity(y[0], y[1]) - 100 * vlp
    ev.direction = 1.0
    return ev


def _stick_slip(method: str) -> dict:
    d = _spec("rsf-stick-slip")
    d["loading"] = [{"velocity": "1 um/s", "until_time": 1000}]
    d["solver"] = {"method": method, "rtol": 1e-8}
    d["outputs"] = ["events", "summary"]
    return d


@pytest.fixture(scope="module")
def stick_slip_reference():
    """The reference solution of the stick-slip scene (10 s: computed once)."""
    exp = from_dict(_stick_slip("rodas"))
    (sol,) = Reference(exp).solve([exp.law.initial_state(exp)[0], 20.0, 0.0], [1000.0], [1e-6],
                                  events=(_onset_events, _extremum_events))
    return sol


@pytest.mark.parametrize("method", ["rodas", "rodas5p", "auto"])
def test_stick_slip_with_radiation_damping_matches_radau(method, stick_slip_reference):
    """Below K_c, with radiation damping: recurrence and stress drop to 1e-4
    (``auto`` runs it explicit: the cycle is not stiff enough for Hairer's
    test)."""
    r = triggering.run(_stick_slip(method))
    exp = r.experiment
    assert exp.spring.stiffness < critical_stiffness(exp.material, exp.pressure)
    ev = r.events
    assert len(ev) >= 3
    sol = stick_slip_reference
    onsets = sol.t_events[0]
    ext_mu = sol.y_events[1][:, 0] * exp.pressure
    assert len(onsets) == len(ev)
    assert np.allclose(ev.onset_time_s, onsets, rtol=1e-4)
    rec = np.diff(onsets)
    assert np.allclose(ev.recurrence_s.iloc[1:], rec, rtol=1e-4)
    # stress drop: the extremum before an onset minus the one after it
    # (the first event's peak is the start, where V = V_lp already)
    t_ext = sol.t_events[1]
    for j, t_on in list(enumerate(onsets[:-1]))[1:]:
        peak = ext_mu[t_ext < t_on][-1]
        low = ext_mu[t_ext > t_on][0]
        assert ev.stress_drop_MPa.iloc[j] == pytest.approx(peak - low, rel=1e-4)


def test_stiffness_sweep_finds_the_critical_stiffness(tmp_path):
    """A sweep of spring.stiffness: stick-slip below K_c, steady sliding
    (a decaying oscillation) above, within 2 % of K_c = sigma (b - a)/Dc."""
    d = _spec("rsf-stick-slip")
    kc = critical_stiffness(from_dict(d).material, 10.0)
    d["loading"] = [{"velocity": "1 um/s", "until_time": 20000}]
    d["outputs"] = ["regime", "summary"]
    d["sweep"] = {"spring.stiffness": [f * kc for f in (0.5, 0.9, 0.98, 1.02, 1.1, 2.0)]}
    res = triggering.sweep(d, tmp_path / "kc", workers=1, progress=False)
    t = res.table.sort_values("spring.stiffness")
    assert (t.status == "success").all()
    assert list(t.regime) == ["stick-slip"] * 3 + ["decaying oscillation"] * 2 + ["steady sliding"] \
        or list(t.regime[:3]) == ["stick-slip"] * 3 and all(
            x in ("decaying oscillation", "steady sliding") for x in t.regime[3:])
    assert t.regime_certain.all()
    assert "final_load_point_displacement_m" in t and "final_theta_s" in t


def test_summary_and_columns_name_the_law():
    r = triggering.run(SPECS / "rsf-stick-slip.yaml")
    assert list(r.trajectory.columns) == ["time_s", "mu", "shear_stress_MPa", "slip_velocity_m_s",
                                          "slip_m", "theta_s", "load_point_displacement_m"]
    assert "onset_load_point_displacement_m" in r.events and "peak_slip_velocity_m_s" in r.events
    s = r.summary
    assert s["model"] == "rate-and-state" and s["regime"] == "stick-slip"
    assert set(s["final_state"]) == {"mu", "theta_s", "slip_m", "load_point_displacement_m"}
    assert "chi" not in s["message"]
    # the shear stress is sigma mu, the slip velocity positive
    tr = r.trajectory
    assert np.allclose(tr.shear_stress_MPa, 10 * tr.mu)
    assert (tr.slip_velocity_m_s > 0).all()


def test_spec_round_trips(tmp_path):
    r = triggering.run(SPECS / "rsf-velocity-step.yaml")
    r.write(tmp_path)
    again = load(tmp_path / "spec.yaml")
    assert again == r.experiment


@pytest.mark.parametrize("change, key, words", [
    ({"vibration": [{"kind": "window", "rho": 1e-3, "start_time": 1, "end_time": 2}]},
     "vibration", "a key of the stz model, not of rate-and-state"),
    ({"friction": True}, "friction", "a key of the stz model"),
    ({"material": {"a": 0.005, "b": 0.01, "dc": "10 um", "xi0": 0.0}}, "material.xi0", "stz model"),
    ({"initial": {"chi": 0.18}}, "initial.chi", "stz model"),
    ({"loading": [{"shear_rate": 100, "until_strain": 1}]}, "loading[0].shear_rate", "stz model"),
    ({"material": {"a": 0.005, "b": 0.01, "dc": "10 um", "state_law": "slowness"}},
     "material.state_law", "aging, slip"),
    ({"spring": {"stiffness": "1 MPa"}}, "spring.stiffness", "MPa/m"),
    ({"spring": {"stiffness": -1}}, "spring.stiffness", "> 0"),
    ({"model": "rate-state"}, "model", "did you mean 'rate-and-state'"),
])
def test_bad_rate_state_specs_name_the_key_and_the_law(change, key, words):
    d = {**_spec("rsf-velocity-step"), **change}
    with pytest.raises(SpecError) as err:
        from_dict(d, "rsf.yaml")
    assert err.value.key == key and words in str(err.value), str(err.value)


def test_stz_spec_with_a_spring_is_refused():
    d = read_yaml((ROOT / "experiments" / "paper" / "fig3-frictional-60MPa.yaml").read_text())[0]
    d["spring"] = {"stiffness": 1.0}
    with pytest.raises(SpecError, match="spring: a key of the rate-and-state model, not of stz"):
        from_dict(d, "fig3.yaml")
