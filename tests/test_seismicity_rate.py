"""model: seismicity-rate against closed forms (Dieterich 1994 for a step,
a logarithmic history derived below) and against an independent scipy
quadrature of Heimisson & Segall's integral for transients."""
from __future__ import annotations

import math

import numpy as np
import pytest

import triggering
from triggering.experiment.load import SpecError, from_dict
from triggering.model.seismicity_rate import (dieterich_step_count, dieterich_step_rate_ratio,
                                              expected_count, rate_ratio)
from triggering.seismicity.integral import log_exprel, log_piece_integrals

HOUR, DAY, YEAR = 3600.0, 86400.0, 365.25 * 86400.0
R = 1.0 / DAY              # background rate


def spec(stress, a_sigma=1.0, rate="3.171e-5 Pa/s", until="100 h", every="1 h", **seis):
    return {"model": "seismicity-rate", "name": "t",
            "seismicity": {"a_sigma": a_sigma, "stressing_rate": rate, "background_rate": "1 /day",
                           **seis},
            "stress": stress, "until_time": until, "trajectory": {"every": every}}


def _step_reference(t, t0, x, t_a):
    """Dieterich (1994): steady before the step at t0 (R = r, N = r t); after
    it R/r = 1/(1 + (e^-x - 1) e^-(t-t0)/t_a), N = r t0 + r t_a ln(1 + e^x
    (e^(t-t0)/t_a - 1)).  At t0 itself: before the step (the schedule's rule)."""
    after = t > t0
    ratio = np.where(after, dieterich_step_rate_ratio(t - t0, x, t_a), 1.0)
    count = np.where(after, R * t0 + dieterich_step_count(t - t0, x, t_a, R), R * t)
    return ratio, count


@pytest.mark.parametrize("x, rate", [(2.0, "3.171e-5 Pa/s"),      # t_a = 1000 yr against 100 h
                                     (-3.0, "3.171e-5 Pa/s"),     # a stress shadow
                                     (2.0, "0.1 MPa/h"),          # t_a = 10 h: the decay within the run
                                     (40.0, "3.171e-5 Pa/s")])    # e^40: no overflow, no cancellation
def test_step_equals_dieterich_to_1e8(x, rate):
    res = triggering.run(spec([{"kind": "step", "component": "shear", "amplitude": x, "start_time": "10 h"}],
                              rate=rate))
    tr = res.trajectory
    t = tr.time_s.to_numpy()
    ratio, count = _step_reference(t, 10 * HOUR, x, res.summary["aftershock_duration_s"])
    np.testing.assert_allclose(tr.seismicity_rate_ratio, ratio, rtol=1e-8, atol=0)
    np.testing.assert_allclose(tr.expected_count, count, rtol=1e-8, atol=0)
    np.testing.assert_array_equal(tr.stress_change_MPa, np.where(t > 10 * HOUR, x, 0.0))


def test_summary_at_until_time():
    """The summary's count and final rate are at until_time, a sample or not."""
    res = triggering.run(spec([{"kind": "step", "component": "shear", "amplitude": 1.5, "start_time": "10 h"}],
                              rate="0.1 MPa/h", until="95.5 h", every="7 h"))
    t_a = res.summary["aftershock_duration_s"]
    ratio, count = _step_reference(np.array([95.5 * HOUR]), 10 * HOUR, 1.5, t_a)
    assert res.summary["expected_count"] == pytest.approx(count[0], rel=1e-12)
    assert res.summary["final_rate_ratio"] == pytest.approx(ratio[0], rel=1e-12)
    assert res.trajectory.time_s.iloc[-1] == 91 * HOUR


def test_normal_step_is_a_coulomb_step():
    """+ normal clamps: an unclamping step of -0.5 MPa at f = 0.4 is a
    Coulomb step of +0.2 MPa; both components together add."""
    res = triggering.run(spec([{"kind": "step", "component": "normal", "amplitude": -0.5, "start_time": "10 h"},
                               {"kind": "step", "component": "shear", "amplitude": 0.3, "start_time": "10 h"}],
                              a_sigma=0.1, friction=0.4))
    t = res.trajectory.time_s.to_numpy()
    ratio, count = _step_reference(t, 10 * HOUR, 5.0, res.summary["aftershock_duration_s"])
    np.testing.assert_allclose(res.trajectory.seismicity_rate_ratio, ratio, rtol=1e-8)
    np.testing.assert_allclose(res.trajectory.expected_count, count, rtol=1e-8)


def test_logarithmic_history_to_1e4():
    """A logarithmic Coulomb history dS(t) = A sigma ln(1 + t/c) (the stress
    of log-time afterslip), given as a table linear between samples.

    Closed form: K = e^(t/t_a) (1 + t/c), so with z = t/t_a
      (1/t_a) int_0^t K = expm1(z) + (t_a/c) (1 - e^z + z e^z)
    (integrate s e^(s/t_a) by parts), the last bracket taken as its series
    z^2/2 + z^3/3 + z^4/8 + ... = sum_k (k-1) z^k / k! where z is small
    (it cancels otherwise).  R/r = K / (1 + I), N = r t_a ln(1 + I).

    The table has 4000 samples, geometric in t + c/100: its linear
    interpolation of the logarithm is what limits the agreement (1e-4)."""
    a_sigma, c = 0.5, 2 * HOUR
    for t_a in (1000 * YEAR, 30 * HOUR):
        ts = np.concatenate([[0.0], np.geomspace(c / 100, 100 * HOUR + c / 100, 4000) - c / 100])
        ts[-1] = 100 * HOUR
        u = ts / t_a + np.log1p(ts / c)            # ln K at the samples, dS / (A sigma) = ln(1 + t/c)
        log_J, _ = log_piece_integrals(ts[:-1], ts[1:], u[:-1], u[1:], np.ones(len(ts) - 1, bool))
        log_I = np.concatenate([[-np.inf], np.logaddexp.accumulate(log_J) - math.log(t_a)])
        z = ts / t_a
        k = np.arange(2, 30)
        series = np.array([np.sum((k - 1) * zz ** k / np.cumprod(np.arange(1, 30))[k - 1]) for zz in z])
        bracket = np.where(z < 0.5, series, 1 - np.exp(z) + z * np.exp(z))
        I_ref = np.expm1(z) + t_a / c * bracket
        sl = slice(1, None)
        np.testing.assert_allclose(rate_ratio(u, log_I)[sl], np.exp(u)[sl] / (1 + I_ref[sl]), rtol=1e-4)
        np.testing.assert_allclose(expected_count(R, t_a, log_I)[sl], R * t_a * np.log1p(I_ref[sl]),
                                   rtol=1e-4)
        assert a_sigma > 0      # the history is in units of A sigma: any A sigma gives these numbers


def _quad_reference(t, dS, a_sigma, t_a, breaks):
    """R/r and N at times t by scipy's quad of K = exp(s/t_a + dS(s)/(A
    sigma)) from 0, piece by piece between ``breaks`` (independent of the
    package's schedule: dS is the test's own function)."""
    from scipy.integrate import quad
    grid = np.unique(np.concatenate([[0.0], breaks, t]))
    acc = np.concatenate([[0.0], np.cumsum([quad(lambda s: math.exp(s / t_a + dS(s) / a_sigma), p, q,
                                                 epsabs=0, epsrel=1e-13, limit=200)[0]
                                            for p, q in zip(grid[:-1], grid[1:])])])
    I = acc[np.searchsorted(grid, t)] / t_a
    K = np.exp(t / t_a + np.array([dS(s) for s in t]) / a_sigma)
    return K / (1 + I), R * t_a * np.log1p(I)


@pytest.mark.parametrize("rate", ["3.171e-5 Pa/s", "0.05 MPa/h"])
def test_gaussian_transient_against_scipy_quad(rate):
    """Heimisson & Segall (2018)'s transient: a Gaussian Coulomb pulse
    (shear 0.3 MPa, sigma 2 h, at 24 h) and an unclamping normal Gaussian;
    the package's piecewise quadrature against scipy's to 1e-9."""
    a_sigma, f = 0.1, 0.6
    res = triggering.run(spec([{"kind": "gaussian", "component": "shear", "amplitude": 0.3, "sigma": "2 h",
                                "center_time": "24 h"},
                               {"kind": "gaussian", "component": "normal", "amplitude": -0.2, "sigma": "5 h",
                                "center_time": "30 h"}],
                              a_sigma=a_sigma, rate=rate, friction=f, every="20 min"))
    tr = res.trajectory
    t = tr.time_s.to_numpy()
    t_a = res.summary["aftershock_duration_s"]

    def dS(s):
        g1 = 0.3 * math.exp(-0.5 * ((s - 24 * HOUR) / (2 * HOUR)) ** 2) if abs(s - 24 * HOUR) <= 16 * HOUR else 0
        g2 = -0.2 * math.exp(-0.5 * ((s - 30 * HOUR) / (5 * HOUR)) ** 2) if abs(s - 30 * HOUR) <= 40 * HOUR else 0
        return g1 - f * g2

    ratio, count = _quad_reference(t, dS, a_sigma, t_a, [24 * HOUR, 30 * HOUR])
    np.testing.assert_allclose(tr.seismicity_rate_ratio, ratio, rtol=1e-9)
    np.testing.assert_allclose(tr.expected_count[1:], count[1:], rtol=1e-9)
    assert res.summary["integration"]["quadrature_pieces"] > 0


def test_gaussian_transient_against_dieterichs_state_ode():
    """The integral form is the solution of Dieterich (1994)'s state
    equation, d gamma/dt = (1 - gamma dS_tot/dt) / (A sigma), R = r / (tau_dot
    gamma), written for y = tau_dot gamma: dy/dt = ((1 - y)/t_a - y dS'/(A
    sigma)), y(0) = 1, R/r = 1/y, dN/dt = r/y.  scipy's Radau at rtol 1e-12
    on the test's own Gaussian, against the run to 1e-8."""
    from scipy.integrate import solve_ivp
    a_sigma, amp, sig, tc = 0.1, 0.3, 2 * HOUR, 24 * HOUR
    res = triggering.run(spec([{"kind": "gaussian", "component": "shear", "amplitude": amp, "sigma": "2 h",
                                "center_time": "24 h"}], a_sigma=a_sigma, rate="0.005 MPa/h", every="30 min"))
    t_a = res.summary["aftershock_duration_s"]
    assert t_a == pytest.approx(20 * HOUR)           # the depletion shows within the run

    def rhs(t, y):
        z = (t - tc) / sig
        dS_rate = -amp * z / sig * math.exp(-0.5 * z * z) if abs(z) <= 8 else 0.0
        return [(1 - y[0]) / t_a - y[0] * dS_rate / a_sigma, R / y[0]]

    tr = res.trajectory
    t = tr.time_s.to_numpy()
    sol = solve_ivp(rhs, (0, t[-1]), [1.0, 0.0], method="Radau", t_eval=t, rtol=1e-12, atol=[1e-14, 1e-14],
                    max_step=sig / 20)
    np.testing.assert_allclose(tr.seismicity_rate_ratio, 1 / sol.y[0], rtol=1e-8)
    np.testing.assert_allclose(tr.expected_count[1:], sol.y[1][1:], rtol=1e-8)
    assert tr.seismicity_rate_ratio.iloc[-1] < 0.95    # the faults it advanced: a deficit after it


def test_hann_pulse_and_window_against_scipy_quad():
    """The other kinds: a Hann pulse (quadrature) and a window (two steps)."""
    res = triggering.run(spec([{"kind": "hann", "component": "shear", "amplitude": 1.5, "start_time": "5 h",
                                "duration": "10 h"},
                               {"kind": "window", "component": "shear", "amplitude": -1.0,
                                "start_time": "40 h", "end_time": "50 h"}], rate="0.02 MPa/h"))
    tr = res.trajectory
    t = tr.time_s.to_numpy()

    def dS(s):
        hann = 1.5 * math.sin(math.pi * (s - 5 * HOUR) / (10 * HOUR)) ** 2 if 5 * HOUR <= s <= 15 * HOUR else 0
        return hann - (1.0 if 40 * HOUR < s <= 50 * HOUR else 0.0)   # at an edge: before it

    ratio, count = _quad_reference(t, dS, 1.0, res.summary["aftershock_duration_s"],
                                   [5 * HOUR, 10 * HOUR, 15 * HOUR, 40 * HOUR, 50 * HOUR])
    np.testing.assert_allclose(tr.seismicity_rate_ratio, ratio, rtol=1e-9)
    np.testing.assert_allclose(tr.expected_count[1:], count[1:], rtol=1e-9)


def test_record_against_scipy_quad_of_its_samples():
    """A record (the shipped IU.ULN teleseism) through ``kind: waveform``:
    against scipy's quad of K on the test's own linear interpolation of the
    record's stress samples, piece by piece between them."""
    from scipy.integrate import quad

    from triggering.experiment.load import load
    from triggering.experiment.stress import record_stress
    exp = load("experiments/seismicity/seismicity-uln.yaml")
    res = triggering.run(exp)
    tr = res.trajectory
    t = tr.time_s.to_numpy()
    ts, ss = record_stress(exp.stress[0], exp.stress[0].start_time)
    a_sigma, t_a = exp.seismicity.a_sigma, res.summary["aftershock_duration_s"]

    def dS(s):
        return float(np.interp(s, ts, ss)) if ts[0] < s < ts[-1] else 0.0

    grid = np.unique(np.concatenate([[0.0], ts[(ts > 0) & (ts < t[-1])], t]))
    pieces = [quad(lambda s: math.exp(s / t_a + dS(s) / a_sigma), p, q, epsabs=0, epsrel=1e-12)[0]
              for p, q in zip(grid[:-1], grid[1:])]
    I = np.concatenate([[0.0], np.cumsum(pieces)])[np.searchsorted(grid, t)] / t_a
    K = np.exp(t / t_a + np.array([dS(s) for s in t]) / a_sigma)
    np.testing.assert_allclose(tr.seismicity_rate_ratio, K / (1 + I), rtol=1e-9)
    np.testing.assert_allclose(tr.expected_count[1:], (R * t_a * np.log1p(I))[1:], rtol=1e-9)
    assert tr.seismicity_rate_ratio.max() > 10      # the waves do raise the rate


def test_log_exprel_without_cancellation_or_overflow():
    """ln((e^z - 1)/z) to 1e-14 relative, from z = -800 to 800 (the
    reference: mpmath at 40 digits)."""
    z = np.array([-800.0, -30.0, -1e-09, 0.0, 1e-12, 1e-05, -0.0005, 0.0009, 0.7, 3.0, 800.0])
    expect = [-6.684611727667927, -3.401197381662249, -4.999999999583334e-10, 0.0,
              5.000000000000417e-13, 5.000004166666667e-06, -0.00024998958333335503, 0.00045003374999977216,
              0.37033394113034723, 1.8503185303891887, 793.315388272332]
    np.testing.assert_allclose(log_exprel(z), expect, rtol=1e-14, atol=0)


@pytest.mark.parametrize("change, key, expect", [
    ({"outputs": ["trajectory", "events"]}, "outputs[1]", "a rate, not a catalog"),
    ({"trajectory": None}, "trajectory", "give them as trajectory: {every: dt}"),
    ({"stress": [{"kind": "step", "component": "normal", "amplitude": -0.1, "start_time": 1}]},
     "seismicity.friction", "Coulomb stress"),
    ({"stress": [{"kind": "step", "component": "shear", "amplitude": 0.1, "start_strain": 1}]},
     "stress[0].start_strain", "place it by time"),
    ({"stress": [{"kind": "step", "component": "shear", "amplitude": 0.1, "start_time": "200 h"}]},
     "stress[0].start_time", "after until_time"),
    ({"seismicity": {"a_sigma": 1, "stressing_rate": "3 Pa", "background_rate": 1}},
     "seismicity.stressing_rate", "MPa/s"),
    ({"seismicity": {"a_sigma": 0, "stressing_rate": 1, "background_rate": 1}}, "seismicity.a_sigma", "> 0"),
    ({"until_time": None}, "until_time", "required"),
])
def test_bad_input_names_the_key(change, key, expect):
    d = {**spec([]), **change}
    d = {k: v for k, v in d.items() if v is not None}
    with pytest.raises(SpecError) as e:
        from_dict(d)
    assert e.value.key == key and expect in str(e.value), str(e.value)


def test_a_sweep_is_refused_by_key():
    from triggering.sweeps.spec import sweep_from_dict
    with pytest.raises(SpecError, match="not supported yet") as e:
        sweep_from_dict({**spec([]), "sweep": {"seismicity.a_sigma": [0.5, 1.0]}})
    assert e.value.key == "model"


def test_cli_run_and_validate(tmp_path, capsys):
    """The README's commands: `triggering run` writes the trajectory, the
    summary and the spec as run, which reads back to the same experiment."""
    from triggering.cli import main
    from triggering.experiment.load import load
    import pandas as pd
    assert main(["run", "experiments/seismicity/seismicity-gaussian.yaml", "-o", str(tmp_path / "g")]) == 0
    out = capsys.readouterr().out
    assert "seismicity-gaussian: success, expected count" in out
    tr = pd.read_parquet(tmp_path / "g" / "trajectory.parquet")
    assert list(tr.columns) == ["time_s", "seismicity_rate_ratio", "expected_count", "stress_change_MPa"]
    assert load(tmp_path / "g" / "spec.yaml") == load("experiments/seismicity/seismicity-gaussian.yaml")
    assert main(["report", str(tmp_path / "g"), "--dpi", "50"]) == 0
    assert (tmp_path / "g" / "figures" / "seismicity_rate.png").stat().st_size > 1000
    assert main(["run", "experiments/seismicity/seismicity-step.yaml", "-o", str(tmp_path / "s"), "-q"]) == 0
    assert main(["validate", "experiments/seismicity/seismicity-step.yaml"]) == 0
    assert "model: seismicity-rate" in capsys.readouterr().out
