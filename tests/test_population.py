"""Populations of rate-and-state faults (``population:``): one fault's first
onset after a stress step against an independent scipy Radau solution; the
cumulative count of a population after a step of x = dtau/(a sigma) = 2
against Dieterich (1994), after a Gaussian transient against Heimisson &
Segall (2018); faults at phases of the limit cycle (``kind: cycle-phase``)
against a Radau solution of the cycle; bad blocks refused at load with
their key.

One process, one compiled population kernel (Rodas, the default); the
populations are small (a few hundred faults, under a second warm)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.special import lambertw

import triggering

ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]
from triggering.experiment.limits import Limits
from triggering.experiment.load import SpecError, from_dict
from triggering.population.rate import population_theory, theory_count
from triggering.population.run import build_schedule_for, dieterich_count, dieterich_velocity, inputs

A, B, DC, V0, MU0 = 0.005, 0.01, 1e-5, 1e-6, 0.6
SIGMA, K, ETA, VLP = 10.0, 1e3, 5.0, 1e-6          # MPa, MPa/m, MPa s/m, m/s
TAU_DOT = K * VLP                                    # 1e-3 MPa/s
T_A = A * SIGMA / TAU_DOT                            # 50 s
H = B / DC - K / SIGMA                               # 900 /m
STEP_T, X = 1.0, 2.0                                 # the step at 1 s, dtau = 2 a sigma
ON = 100.0


def _spec(size, ttf, until, rtol=1e-6, **pop):
    return dict(
        name="pop", model="rate-and-state",
        material=dict(a=A, b=B, dc=DC, v0=V0, mu0=MU0), pressure=SIGMA,
        spring=dict(stiffness=K, radiation_damping=ETA),
        loading=[dict(velocity=VLP, until_time=until)],
        stress=[dict(kind="step", component="shear", amplitude=X * A * SIGMA, start_time=STEP_T)],
        events=dict(on=ON, off=2), solver=dict(method="rodas", rtol=rtol),
        population=dict(size=size, seed=3, events_per_slider=1,
                        initial=dict(kind="dieterich", time_to_failure={"uniform": list(ttf)}), **pop))


def _velocity(mu, theta):
    """V from the balance mu = f(V, theta) + (eta/sigma) V through Lambert's W:
    a x + e V0 e^x = a s  <=>  V = (a/e) W((e V0/a) e^s)."""
    e = ETA / SIGMA
    s = (mu - MU0 - B * math.log(V0 * theta / DC)) / A
    return A / e * float(lambertw(e * V0 / A * math.exp(s)).real)


def _rhs(k):
    """The spring-slider of stiffness k with theta (not its log) as the state."""
    def rhs(t, y):
        v = _velocity(y[0], y[1])
        return [k / SIGMA * (VLP - v), 1.0 - v * y[1] / DC]
    return rhs


def _reference_onset(mu0, theta0):
    """The first time V reaches ON V_lp: the spring-slider written here with
    theta (not its log) as the state, V from the balance through Lambert's W
    (:func:`_velocity`), scipy Radau at rtol 1e-12, the step applied to
    mu = tau/sigma between two solves."""
    velocity, rhs = _velocity, _rhs(K)

    def onset(t, y):
        return velocity(y[0], y[1]) - ON * VLP
    onset.terminal, onset.direction = True, 1
    kw = dict(method="Radau", rtol=1e-12, atol=[1e-14, 1e-12 * theta0], events=onset)
    a = solve_ivp(rhs, (0.0, STEP_T), [mu0, theta0], **kw)
    assert a.status == 0
    y = a.y[:, -1] + [X * A, 0.0]                  # mu jumps by dtau/sigma
    b = solve_ivp(rhs, (STEP_T, 1e4), y, **kw)
    assert b.status == 1
    return float(b.t_events[0][0])


@pytest.fixture(scope="module")
def step_population():
    """600 faults, times to instability regular on [0, 6 t_a] (r t_a = 100),
    through 3 t_a after the step."""
    return triggering.run(_spec(600, (0.0, 6 * T_A), STEP_T + 3 * T_A))


def test_first_onset_matches_radau():
    exp = from_dict(_spec(4, (30.0, 200.0), 400.0, rtol=1e-10))
    res = triggering.run(exp)
    ev = res.events
    assert len(ev) == 4 and (ev["onset_time_s"] > STEP_T).all()
    Y0 = inputs(exp, res.schedule).Y0
    for k, t_on in zip(ev["slider"], ev["onset_time_s"]):
        theta0 = DC / V0 * math.exp(Y0[k, 1])
        ref = _reference_onset(Y0[k, 0], theta0)
        # relative to the time after the step (the stricter measure)
        assert abs(t_on - ref) <= 1e-5 * (ref - STEP_T), (k, t_on, ref)


def test_dieterich_velocity_is_the_time_to_instability():
    """The generator inverts t_f = t_a ln(1 + tau_dot/(H sigma V))."""
    t_f = np.array([1.0, 50.0, 300.0])
    v = dieterich_velocity(t_f, A, H, SIGMA, TAU_DOT)
    np.testing.assert_allclose(T_A * np.log1p(TAU_DOT / (H * SIGMA * v)), t_f, rtol=1e-13)


def test_count_after_step_follows_dieterich(step_population):
    res = step_population
    ev = res.events
    assert res.summary["failed_faults"] == {}
    assert (np.diff(ev["onset_time_s"]) >= 0).all() and set(ev.columns) >= {"slider", "onset_time_s"}
    assert ev["slider"].is_unique                          # events_per_slider: 1
    t = ev["onset_time_s"].to_numpy() - STEP_T
    r = 600 / (6 * T_A)
    before = np.count_nonzero(t <= 0)
    assert abs(before - r * STEP_T) <= 1                    # the background rate before the step
    for tt in (0.3 * T_A, T_A, 2 * T_A, 3 * T_A - 1):
        n = np.count_nonzero((t > 0) & (t <= tt))
        expect = float(dieterich_count(tt, r, T_A, X))
        # measured: n - N within -0.71 .. -0.49 events (0.9 % at 0.1 t_a, 0.1 % at
        # 3 t_a): the regular spacing's rounding (up to half a fault), and each
        # onset (V = 100 V_lp) 0.034-0.055 s before Dieterich's instability
        # (V -> inf; t_a tau_dot/(H sigma V_on) = 0.056 s), a lead of ~0.1 fault
        assert abs(n - expect) <= 0.01 * expect, (tt, n, expect)


def test_rate_table_has_theory_and_intervals(step_population):
    rt = step_population.rate
    assert list(rt.columns[:6]) == ["bin_start_s", "bin_end_s", "count", "rate_per_s", "rate_ci_low",
                                    "rate_ci_high"]
    assert rt["count"].sum() == len(step_population.events)
    assert ((rt["rate_ci_low"] <= rt["rate_per_s"]) & (rt["rate_per_s"] <= rt["rate_ci_high"])).all()
    # the theory's count over the bins is Dieterich's integral, and within the intervals mostly
    inside = (rt["rate_ci_low"] <= rt["rate_theory_per_s"]) & (rt["rate_theory_per_s"] <= rt["rate_ci_high"])
    assert inside.mean() >= 0.8


@pytest.mark.parametrize("change, key, words", [
    (lambda p: p.pop("events_per_slider"), "population.events_per_slider", "stop rule"),
    (lambda p: p.update(size=2_000_000), "population.size", "--limit population=N"),
    (lambda p: p.update(vary={"material.chi0": {"normal": [1, 0.1]}}), "population.vary.material.chi0",
     "no parameter"),
    (lambda p: p.update(vary={"material.a": {"gamma": [1, 2]}}), "population.vary.material.a", "normal"),
    (lambda p: p["initial"].update(spacing="even"), "population.initial.spacing", "regular or random"),
])
def test_bad_blocks_refused_with_key(change, key, words):
    d = _spec(10, (0, 100), 100)
    change(d["population"])
    with pytest.raises(SpecError) as e:
        from_dict(d)
    assert e.value.key == key and words in str(e.value) and "\n" not in str(e.value)


def test_h_nonpositive_refused_with_why():
    d = _spec(10, (0, 100), 100)
    d["spring"]["stiffness"] = 2 * B * SIGMA / DC
    with pytest.raises(SpecError, match="never nucleates") as e:
        from_dict(d)
    assert e.value.key == "population.initial.kind"


def test_dieterich_needs_a_rate_state_law():
    d = dict(name="p", pressure=50, loading=[dict(shear_rate=1e-4, until_strain=1)],
             population=dict(size=3, events_per_slider=1,
                             initial=dict(kind="dieterich", time_to_failure={"uniform": [0, 1]})))
    with pytest.raises(SpecError, match="no such parameters") as e:
        from_dict(d)
    assert e.value.key == "population.initial.kind"


def test_size_cap_raised_by_limits():
    d = _spec(2_000_000, (0, 100), 100)
    assert from_dict(d, limits=Limits(population=2_000_000)).population.size == 2_000_000


def test_table_initial(tmp_path):
    (tmp_path / "s.csv").write_text("velocity_m_s\n1e-9\n")
    d = _spec(1, (0, 1), 100)
    d["population"]["initial"] = {"table": "s.csv"}
    with pytest.raises(SpecError, match="lacks the column") as e:
        from_dict(d, base=tmp_path)
    assert e.value.key == "population.initial.table"
    # a table of the generator's own states gives the generator's run
    exp = from_dict(_spec(3, (20.0, 60.0), 100.0))
    Y0 = inputs(exp, build_schedule_for(exp)).Y0
    v = dieterich_velocity(20.0 + (np.arange(3) + 0.5) * 40.0 / 3, A, H, SIGMA, TAU_DOT)
    np.savetxt(tmp_path / "t.csv", np.c_[v, DC / V0 * np.exp(Y0[:, 1])], delimiter=",",
               header="velocity_m_s,theta_s", comments="", fmt="%.17g")
    d = _spec(3, (0, 1), 100.0)
    d["population"]["initial"] = {"table": "t.csv"}
    a = triggering.run(exp).events
    b = triggering.run(from_dict(d, base=tmp_path)).events
    np.testing.assert_allclose(b["onset_time_s"], a["onset_time_s"], rtol=1e-12)


def test_cli_run_writes_catalog_and_rate(tmp_path, capsys):
    import json

    import pandas as pd
    import yaml

    from triggering.cli import main
    (tmp_path / "p.yaml").write_text(yaml.safe_dump(_spec(20, (0.0, 100.0), 60.0)))
    assert main(["run", str(tmp_path / "p.yaml"), "-o", str(tmp_path / "out")]) == 0
    ev = pd.read_csv(tmp_path / "out" / "events.csv")
    rate = pd.read_csv(tmp_path / "out" / "rate.csv")
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert len(ev) == s["n_events"] == rate["count"].sum() > 0 and "slider" in ev
    d = _spec(20, (0.0, 100.0), 60.0)
    d["population"]["size"] = 2_000_000
    (tmp_path / "big.yaml").write_text(yaml.safe_dump(d))
    assert main(["run", str(tmp_path / "big.yaml"), "-o", str(tmp_path / "o2")]) == 2
    err = capsys.readouterr().err.strip()
    assert "population.size" in err and "--limit population=N" in err and "\n" not in err
    del d["population"]          # a single fault: no shards to run on Dask
    (tmp_path / "one.yaml").write_text(yaml.safe_dump(d))
    assert main(["run", str(tmp_path / "one.yaml"), "-o", str(tmp_path / "o3"), "--dask-local", "2"]) == 2
    err = capsys.readouterr().err.strip()
    assert "population:" in err and "\n" not in err and not (tmp_path / "o3").exists()


def test_stz_population_from_a_table_equals_single_runs(tmp_path):
    """STZ faults from a table of (mu, chi): each fault's catalog is the
    single run's from the same initial state, to the bit (the same steps:
    the population's kernel drives the same interval integrator, with the
    stop rule tested at each step, and its compiled catalog pass is the
    single run's): every column of the first event, which ended before the
    stop; of the second, cut at its onset, those of the onset."""
    from triggering.experiment.load import load
    src = load(ROOT / "experiments" / "paper" / "fig3-frictional-60MPa.yaml")
    base = dict(name="stz-pop", material="angular-quartz-sand", friction=True, pressure=60,
                loading=[dict(shear_rate=100, until_strain=2)], solver=dict(method="rodas", rtol=1e-8),
                outputs=["events", "summary"])
    states = [(1e-4, 0.18), (0.05, 0.2), (0.2, 0.19)]
    (tmp_path / "s.csv").write_text("mu,chi\n" + "".join(f"{m},{c}\n" for m, c in states))
    pop = triggering.run(from_dict({**base, "population": dict(size=3, events_per_slider=2,
                                                              initial={"table": "s.csv"})},
                                   base=tmp_path))
    assert src.material.xi0 > 0 and pop.summary["failed_faults"] == {}
    for k, (m, c) in enumerate(states):
        one = triggering.run({**base, "initial": {"mu": m, "chi": c}}).events
        got = pop.events[pop.events["slider"] == k]
        assert len(got) == 2 and len(one) >= 2
        # cycle_phase is over each catalog's own recurrences; event is renumbered
        cols = [c for c in one.columns if c not in ("event", "cycle_phase")]
        assert set(got.columns) == set(one.columns) | {"slider"}
        first, second = got.iloc[0], got.iloc[1]
        for c in cols:
            np.testing.assert_array_equal(first[c], one[c].iloc[0], err_msg=c)
        for c in ("onset_time_s", "onset_strain", "peak_stress_MPa", "recurrence_s"):
            np.testing.assert_array_equal(second[c], one[c].iloc[1], err_msg=c)
        assert np.isnan(second[["end_time_s", "stress_drop_MPa", "min_stress_MPa"]].to_numpy(float)).all()


def test_varied_faults_equal_single_runs_with_their_parameters():
    """vary: each fault runs with its own drawn a and Dc: its onset is the
    single run's with those parameters and its initial state."""
    d = _spec(3, (20.0, 80.0), 150.0, rtol=1e-8,
              vary={"material.a": {"normal": [A, 2e-4]}, "material.dc": {"lognormal": ["10 um", 0.1]}})
    exp = from_dict(d)
    pop = triggering.run(exp)
    inp = inputs(exp, build_schedule_for(exp))
    a, dc = inp.values[:, 0], inp.values[:, 1]
    assert len(set(a)) == 3 and len(set(dc)) == 3
    for k in range(3):
        one = _spec(1, (0, 1), 150.0, rtol=1e-8)
        del one["population"]
        one["material"].update(a=float(a[k]), dc=float(dc[k]))
        theta = dc[k] / V0 * math.exp(inp.Y0[k, 1])
        e = ETA / SIGMA     # V from mu: the balance, as the reference of the first test
        s = (inp.Y0[k, 0] - MU0 - B * inp.Y0[k, 1]) / a[k]
        v = a[k] / e * float(lambertw(e * V0 / a[k] * math.exp(s)).real)
        one["initial"] = {"velocity": v, "theta": theta}
        ref = triggering.run(one).events["onset_time_s"].iloc[0]
        got = pop.events.loc[pop.events["slider"] == k, "onset_time_s"].iloc[0]
        assert abs(got - ref) <= 1e-6 * (ref - STEP_T), (k, got, ref)


def test_faults_end_at_the_step_of_their_onset(step_population):
    """events_per_slider: 1 ends each fault with the step that crosses
    V = ON V_lp: the state reached is just past the onset, not steps later
    (V grows as 1/(t_inst - t) there: each step more raises it by ~15 %)."""
    res = step_population
    ev = res.events
    k = ev["slider"].to_numpy()
    e = ETA / SIGMA
    s = (res.y_reached[k, 0] - MU0 - B * res.y_reached[k, 1]) / A
    v_end = A / e * lambertw(e * V0 / A * np.exp(s)).real
    assert (res.t_reached[k] >= ev["onset_time_s"]).all() and (v_end >= ON * VLP).all()
    # measured: at most 1.13 ON V_lp (4 steps on, as the stop rule was before: ~1.7);
    # a fault whose onset is the stress step's jump ends there, at the V the jump gave
    on = ev["onset_time_s"].to_numpy()
    at_jump = on == STEP_T
    assert at_jump.sum() == 1 and (res.t_reached[k][at_jump] == STEP_T).all()
    assert (v_end[~at_jump] <= 1.3 * ON * VLP).all()


def test_compiled_median_equals_numpy_to_the_bit():
    from triggering.analysis.scan import _median
    rng = np.random.default_rng(0)
    for n in range(1, 10):
        for x in (rng.normal(size=n), np.round(rng.normal(size=n), 1), rng.lognormal(size=n) * 1e3):
            assert _median(x) == np.median(x)
    assert np.isnan(_median(np.array([1.0, np.nan, 2.0])))


# --- the seismicity-rate theory beside a population ------------------------

def test_rate_theory_of_a_step_is_dieterichs(step_population):
    """The theory column (the seismicity-rate model on the population's
    stress schedule) equals Dieterich's closed form of a step bin by bin."""
    rt = step_population.rate
    r = 600 / (6 * T_A)

    def n_of(t):
        t = np.asarray(t)
        return np.where(t <= STEP_T, r * t, r * STEP_T + dieterich_count(np.maximum(t - STEP_T, 0), r, T_A, X))
    w = rt["bin_end_s"] - rt["bin_start_s"]
    expect = (n_of(rt["bin_end_s"]) - n_of(rt["bin_start_s"])) / w
    np.testing.assert_allclose(rt["rate_theory_per_s"], expect, rtol=1e-9)


def test_count_after_gaussian_follows_heimisson_segall():
    """600 faults of times to failure regular on [0, 6 t_a] under a Gaussian
    shear pulse of 3 a sigma (sigma 5 s = 0.1 t_a, centred at 40 s): the
    cumulative count follows Heimisson & Segall (2018) within 1 % at every
    time checked, before, during and after the pulse.  Measured: n - N
    within -0.10 .. +1.24 events (at most 0.74 %, at the pulse's centre):
    the regular spacing's rounding (up to half a fault) and each onset's
    lead at V = 100 V_lp before the instability, which counts most where
    the rate peaks (~40 faults/s)."""
    d = _spec(600, (0.0, 6 * T_A), 4 * T_A)
    d["stress"] = [dict(kind="gaussian", component="shear", amplitude=3 * A * SIGMA, sigma=5.0,
                        center_time=40.0)]
    exp = from_dict(d)
    res = triggering.run(exp)
    assert res.summary["failed_faults"] == {}
    th = population_theory(exp)
    assert (th.a_sigma, th.stressing_rate, th.background_rate) == (A * SIGMA, TAU_DOT, 600 / (6 * T_A))
    t = res.events["onset_time_s"].to_numpy()
    times = np.array([10.0, 25, 30, 35, 40, 45, 50, 60, 80, 100, 150, 199])
    expect = theory_count(exp, th, np.r_[0.0, times])[1:]
    assert expect[4] - expect[0] > 100                 # the pulse triggers a hundred faults
    for tt, n_th in zip(times, expect):
        n = np.count_nonzero(t <= tt)
        assert abs(n - n_th) <= 0.01 * n_th, (tt, n, n_th)


# --- kind: cycle-phase -----------------------------------------------------

K_CYCLE = 2.5e3          # K_c / 2: the stick-slip of experiments/rate-and-state/rsf-stick-slip.yaml


def _cycle_spec(size, until, stiffness=K_CYCLE, **initial):
    d = _spec(size, (0, 1), until, rtol=1e-8)
    d["spring"]["stiffness"] = stiffness
    d["initial"] = dict(velocity=VLP, theta=20.0)       # a healed start: grows into the cycle
    d["stress"] = []
    d["population"]["initial"] = dict(kind="cycle-phase", phase={"uniform": [0, 1]}, **initial)
    return d


def test_cycle_phase_states_are_the_limit_cycles():
    """The cycle found at load (the spec's rtol 1e-8) against scipy Radau
    (rtol 1e-10) from its onset state: the period, the states at the
    faults' phases (mu, ln theta) and each unperturbed fault's next onset at
    (1 - p) T, all to 1e-8.  Measured: period 5.1e-10, mu 1.2e-10, ln theta
    6.3e-10, onsets 7.3e-11 of T."""
    exp = from_dict(_cycle_spec(5, 400.0))
    cyc = exp.population.initial.cycle
    assert cyc.period_spread <= 1e-4 and cyc.onsets >= 4
    mu0, psi0 = cyc.y_onset[:2]
    theta0 = DC / V0 * math.exp(psi0)

    def onset(t, y):
        return _velocity(y[0], y[1]) - ON * VLP
    onset.direction = 1
    ref = solve_ivp(_rhs(K_CYCLE), (0.0, 1.5 * cyc.period_s), [mu0, theta0], method="Radau", rtol=1e-10,
                    atol=[1e-12, 1e-10 * theta0], events=onset, dense_output=True)
    period = ref.t_events[0][ref.t_events[0] > 1.0][0]
    assert abs(cyc.period_s - period) <= 1e-8 * period, (cyc.period_s, period)
    p = (np.arange(5) + 0.5) / 5                          # regular phases
    Y0 = inputs(exp, build_schedule_for(exp)).Y0
    mu_ref, theta_ref = ref.sol(p * cyc.period_s)
    np.testing.assert_allclose(Y0[:, 0], mu_ref, rtol=1e-8)
    np.testing.assert_allclose(Y0[:, 1], np.log(V0 * theta_ref / DC), rtol=0, atol=1e-8)
    ev = triggering.run(exp).events.sort_values("slider")
    np.testing.assert_allclose(ev["onset_time_s"], (1 - p) * cyc.period_s, rtol=0, atol=1e-8 * period)


def test_cycle_phase_of_stz_faults():
    """Any law: STZ gouge (the frictional sand at 60 MPa, 100/s) from rest;
    the first event (the yield) is a transient the cycle skips.  Each
    fault, unperturbed, slips next after the rest of its cycle, (1 - p) T,
    to 1e-6 of T (measured 3.8e-9)."""
    d = dict(name="stz-cycle", material="angular-quartz-sand", friction=True, pressure=60,
             initial={"mu": 1e-4, "chi": 0.18}, loading=[dict(shear_rate=100, until_strain=2)],
             solver=dict(method="rodas", rtol=1e-8), outputs=["events", "summary"],
             population=dict(size=8, seed=1, events_per_slider=1,
                             initial=dict(kind="cycle-phase", phase={"uniform": [0, 1]})))
    exp = from_dict(d)
    cyc = exp.population.initial.cycle
    assert cyc.onsets >= 4 and cyc.period_spread <= 1e-4
    ev = triggering.run(exp).events.sort_values("slider")
    p = (np.arange(8) + 0.5) / 8
    np.testing.assert_allclose(ev["onset_time_s"], (1 - p) * cyc.period_s, rtol=0, atol=1e-6 * cyc.period_s)


def test_cycle_phase_refused_without_a_cycle():
    """K = 2 K_c: the fault spirals onto steady sliding; refused at load
    with the key and why, in one line."""
    with pytest.raises(SpecError, match="slides steadily under this loading: no cycle") as e:
        from_dict(_cycle_spec(5, 100.0, stiffness=4 * K_CYCLE))
    assert e.value.key == "population.initial.kind" and "\n" not in str(e.value)


@pytest.mark.parametrize("change, key, words", [
    (lambda p: p["initial"].update(phase={"uniform": [0.5, 1.5]}), "population.initial.phase", "<= 1"),
    (lambda p: p.update(vary={"material.a": {"normal": [A, 1e-4]}}), "population.vary", "cycle of its own"),
])
def test_bad_cycle_phase_blocks_refused_with_key(change, key, words):
    d = _cycle_spec(5, 100.0)
    change(d["population"])
    with pytest.raises(SpecError) as e:
        from_dict(d)
    assert e.value.key == key and words in str(e.value) and "\n" not in str(e.value)


# --- the notebook ----------------------------------------------------------

NOTEBOOK = ROOT / "notebooks" / "populations.ipynb"


def test_populations_notebook_is_committed_without_outputs():
    from conftest import assert_committed_without_outputs
    assert_committed_without_outputs(NOTEBOOK)


def test_populations_notebook_runs(tmp_path):
    """Executed as a user would, in a copy of the layout it expects
    (notebooks/ beside data/); its claims checked on its printed output."""
    import re
    import shutil

    import nbformat
    from nbclient import NotebookClient

    (tmp_path / "notebooks").mkdir()
    shutil.copytree(ROOT / "data", tmp_path / "data")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    NotebookClient(nb, kernel_name="python3", timeout=600,
                   resources={"metadata": {"path": str(tmp_path / "notebooks")}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    assert len([o for o in outputs if "image/png" in o.get("data", {})]) == 2
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    spans = {m[0]: (float(m[1]), float(m[2])) for m in
             re.findall(r"^(.+?): \d+ events; count - theory from ([-+.\d]+) to ([-+.\d]+)", text, re.M)}
    # nucleating faults: within an event of the theory after a step and a Gaussian; the record's
    # largest departure is the onsets' lead where the rate peaks (checked to be ~0.05 s of it)
    for k in ("static step", "Gaussian transient"):
        assert max(map(abs, spans[k])) <= 1.0, (k, spans[k])
    lead = float(re.search(r"events of it are ([.\d]+) s", text)[1])
    assert 0.02 <= lead <= 0.07
    # faults on their limit cycle: more events than the theory after the step (the notebook says 16 %)
    # and after the Gaussian
    assert 0.10 <= float(re.search(r"departure: ([-+.\d]+)", text)[1]) <= 0.25
    gauss = re.search(r"Gaussian added by t = 100 s: population ([.\d]+), theory ([.\d]+)", text)
    assert 1.05 <= float(gauss[1]) / float(gauss[2]) <= 1.25          # the notebook says 14 %


def test_dop853_rejects_a_step_whose_stages_overflow():
    """DOP853 on a nucleating fault at rtol 1e-4 (a fault of the benchmark's
    population, t_f = 39.345 s): a step from 2.3 s overshot to psi = -4570,
    where f overflows; its error estimate came out NaN, read as 0, and the
    step was accepted (an onset at 2.296 s, the true one at 8.199 s: 18 % of
    the benchmark's 10,000 faults were off so).  Against the Radau reference."""
    t_f = 39.345
    v = float(dieterich_velocity(t_f, A, H, SIGMA, TAU_DOT))
    one = _spec(1, (0, 1), 7 * T_A, rtol=1e-4)
    del one["population"]
    one["solver"]["method"] = "dop853"
    one["initial"] = {"velocity": v, "theta": 1000 * DC / v}
    res = triggering.run(one)
    got = res.events["onset_time_s"].iloc[0]
    # the reference from the state the run started from
    y0 = res.trajectory.iloc[0]
    ref = _reference_onset(float(y0["mu"]), float(y0["theta_s"]))
    assert abs(got - ref) <= 1e-3 * (ref - STEP_T), (got, ref)

def test_written_spec_yaml_runs_the_same_population(tmp_path):
    """The run folder's spec.yaml holds the population block: loaded back
    from another folder it is the same experiment (table, vary, patch
    radius, rate bins) and runs to the same catalog, to the bit."""
    import yaml

    from triggering.cli import main
    from triggering.experiment.load import load
    exp = from_dict(_spec(3, (20.0, 60.0), 100.0))
    Y0 = inputs(exp, build_schedule_for(exp)).Y0
    v = dieterich_velocity(20.0 + (np.arange(3) + 0.5) * 40.0 / 3, A, H, SIGMA, TAU_DOT)
    (tmp_path / "in").mkdir()
    np.savetxt(tmp_path / "in" / "t.csv", np.c_[v, DC / V0 * np.exp(Y0[:, 1])], delimiter=",",
               header="velocity_m_s,theta_s", comments="", fmt="%.17g")
    d = _spec(3, (0, 1), 100.0, vary={"material.a": {"normal": [A, 1e-4]}},
              patch_radius={"lognormal": ["50 m", 0.3]}, rate={"bins": 7, "log": True})
    d["population"]["initial"] = {"table": "t.csv"}
    (tmp_path / "in" / "p.yaml").write_text(yaml.safe_dump(d))
    assert main(["run", str(tmp_path / "in" / "p.yaml"), "-o", str(tmp_path / "out"), "-q"]) == 0
    first = load(tmp_path / "in" / "p.yaml")
    written = yaml.safe_load((tmp_path / "out" / "spec.yaml").read_text())
    assert written["population"]["initial"] == {"table": str((tmp_path / "in" / "t.csv").resolve())}
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "elsewhere" / "spec.yaml").write_text((tmp_path / "out" / "spec.yaml").read_text())
    again = load(tmp_path / "elsewhere" / "spec.yaml")
    assert again == first and again.population.patch_radius == first.population.patch_radius
    a, b = triggering.run(first), triggering.run(again)
    import pandas as pd
    pd.testing.assert_frame_equal(a.events, b.events, check_exact=True)
    pd.testing.assert_frame_equal(a.rate, b.rate, check_exact=True)
    assert "magnitude" in a.events and len(a.rate) == 7
    # triggering report draws the population's rate and, with magnitudes, their distribution
    assert main(["report", str(tmp_path / "out"), "--dpi", "50", "-q"]) == 0
    assert {p.name for p in (tmp_path / "out" / "figures").glob("*.png")} == {"population.png",
                                                                        "frequency_magnitude.png"}


def test_rate_change_per_perturbation_in_equal_windows():
    """The report's rate change at each perturbation: beta of Matthews &
    Reasenberg (1988) in equal windows, bounded by the neighbours and a
    transient's duration; for equal windows beta = (n_a - n/2) / sqrt(n/4)."""
    from triggering.report import rate_changes
    rng = np.random.default_rng(0)
    t = np.sort(np.r_[rng.uniform(0, 100, 200), rng.uniform(40, 50, 60), rng.uniform(70, 75, 30)])
    pert = [{"time_s": 40.0, "start_time_s": 40.0, "end_time_s": None, "mechanism": "static"},
            {"time_s": 72.0, "start_time_s": 70.0, "end_time_s": 74.0, "mechanism": "dynamic"}]
    got = rate_changes(t, pert, 0.0, 100.0)
    for p, (lo, split, hi) in zip(got, [(10.0, 40.0, 70.0), (66.0, 70.0, 74.0)]):
        n_b = np.count_nonzero((t >= lo) & (t < split))
        n_a = np.count_nonzero((t >= split) & (t < hi))
        n = n_b + n_a
        assert p["split_s"] == split and p["window_s"] == pytest.approx(hi - split, rel=1e-12)
        assert p["beta"] == pytest.approx((n_a - n / 2) / math.sqrt(n / 4), rel=1e-12)
        assert p["rate_ratio"] == pytest.approx(n_a / n_b, rel=1e-12) and p["beta"] > 2


def test_magnitudes_follow_the_crack_and_gutenberg_richter(step_population):
    """patch_radius {pareto: [r_min, alpha]}: each event's M0 = (16/7)
    dtau r^3 and Mw = (2/3)(log10 M0 - 9.1); the faults run as without
    radii (the onsets to the bit); a fault ends at the stress minimum after
    its event, and each event's columns are, to the bit, those of the same
    faults run on to their next onset (the lowest stress before it: the
    catalog without radii and two events a fault, its first events), in
    fewer steps; a stress drop is the single run's; and with nearly equal
    stress drops Mw = 2 log10 r + const, so P(M > m) ~ 10^(-alpha m / 2):
    b = alpha/2 = 1."""
    import pandas as pd

    from triggering.analysis.catalog import b_value
    d = _spec(600, (0.0, 6 * T_A), STEP_T + 3 * T_A, patch_radius={"pareto": ["100 m", 2.0]})
    res = triggering.run(d)
    ev, ref = res.events, step_population.events
    np.testing.assert_array_equal(ev["onset_time_s"], ref["onset_time_s"])
    np.testing.assert_array_equal(ev["slider"], ref["slider"])
    assert res.summary["n_events"] == len(ev) == len(ref)
    done = np.isfinite(ev["end_time_s"]).to_numpy()
    assert done.mean() > 0.95 and (ev["patch_radius_m"] >= 100.0).all()
    m0 = 16 / 7 * ev["stress_drop_MPa"] * 1e6 * ev["patch_radius_m"] ** 3
    np.testing.assert_allclose(ev["seismic_moment_N_m"][done], m0[done], rtol=1e-15)
    np.testing.assert_allclose(10 ** (1.5 * ev["magnitude"][done] + 9.1), m0[done], rtol=1e-12)
    assert ev["magnitude"][~done].isna().all()
    on = _spec(600, (0.0, 6 * T_A), STEP_T + 3 * T_A)
    on["population"]["events_per_slider"] = 2
    run_on = triggering.run(on)
    first = run_on.events.groupby("slider", sort=False).head(1).reset_index(drop=True)
    first["event"] = np.arange(len(first))
    pd.testing.assert_frame_equal(ev.drop(columns=["patch_radius_m", "seismic_moment_N_m", "magnitude"]),
                                  first, check_exact=True)
    assert res.summary["steps_accepted"] < 0.85 * run_on.summary["steps_accepted"]
    # a fault's stress drop is its single run's (same initial state, to the end of the loading)
    exp = from_dict(d)
    Y0 = inputs(exp, build_schedule_for(exp)).Y0
    k = int(ev["slider"][done].iloc[len(ev) // 2])
    one = _spec(1, (0, 1), STEP_T + 3 * T_A)
    del one["population"]
    s = (Y0[k, 0] - MU0 - B * Y0[k, 1]) / A
    one["initial"] = {"velocity": A / (ETA / SIGMA) * float(lambertw(ETA / SIGMA * V0 / A * math.exp(s)).real),
                      "theta": DC / V0 * math.exp(Y0[k, 1])}
    single = triggering.run(one).events.iloc[0]
    got = ev[ev["slider"] == k].iloc[0]
    assert abs(got["stress_drop_MPa"] - single["stress_drop_MPa"]) <= 1e-6 * single["stress_drop_MPa"]
    spread = ev["stress_drop_MPa"][done].std() / ev["stress_drop_MPa"][done].mean()
    b = b_value(ev["magnitude"][done], completeness=float(ev["magnitude"][done].quantile(0.05)))
    assert abs(b.b - 1.0) <= 3 * b.b_se, (b, spread)


def test_varied_stz_faults_equal_single_runs(tmp_path):
    """vary on STZ: each fault's material is packed by the law (G/p, and
    eps0/epsZ, a slot derived from the varied epsZ); its events are the
    single run's with that material and its initial state."""
    base = dict(name="stz-vary", material="angular-quartz-sand", friction=True, pressure=60,
                loading=[dict(shear_rate=100, until_strain=2)], solver=dict(method="rodas", rtol=1e-8),
                outputs=["events", "summary"])
    states = [(1e-4, 0.18), (0.05, 0.2)]
    (tmp_path / "s.csv").write_text("mu,chi\n" + "".join(f"{m},{c}\n" for m, c in states))
    d = {**base, "population": dict(size=2, seed=5, events_per_slider=2, initial={"table": "s.csv"},
                                    vary={"material.shear_modulus": {"normal": ["109 MPa", 10]},
                                          "material.epsZ": {"uniform": [0.4, 0.6]}})}
    exp = from_dict(d, base=tmp_path)
    pop = triggering.run(exp)
    rng = np.random.default_rng(5)
    g, ez = rng.normal(109, 10, 2), rng.uniform(0.4, 0.6, 2)
    inp = inputs(exp, build_schedule_for(exp))
    from triggering.model.parameters import I_G_OVER_P, I_K_T
    assert list(inp.slots) == [I_G_OVER_P, I_K_T]     # G/p and eps0/epsZ: epsZ has no slot of its own
    for k, (m, c) in enumerate(states):
        one = triggering.run({**base, "material": {"preset": "angular-quartz-sand", "shear_modulus": g[k],
                                                   "epsZ": ez[k]}, "initial": {"mu": m, "chi": c}}).events
        got = pop.events[pop.events["slider"] == k]
        assert len(got) == 2
        np.testing.assert_allclose(got["onset_time_s"], one["onset_time_s"][:2], rtol=1e-6)
        np.testing.assert_allclose(got["stress_drop_MPa"].iloc[0], one["stress_drop_MPa"].iloc[0], rtol=1e-6)


@pytest.mark.parametrize("model", ["stz", "cns"])
def test_vary_packed_at_once_equals_fault_by_fault(model):
    """pack_rows (numpy over all faults) gives each fault the row the law's
    pack gives it alone, to the bit, derived and pressure-scaled slots
    included (STZ: a sqrt(rho/p), G/p, eps0/epsZ; CNS: K/sigma); a draw
    that breaks a law's check is refused with the first such fault and the
    law's own reason."""
    from triggering.population.run import _pack_one, packed_slots
    rng = np.random.default_rng(11)
    n = 500
    if model == "stz":
        exp = from_dict(dict(name="s", material="angular-quartz-sand", friction=True, pressure=60,
                             loading=[dict(shear_rate=100, until_strain=1)]))
        vals = {"material.grain_size": 350e-6 * np.exp(rng.normal(0, 0.1, n)),
                "material.grain_density": rng.uniform(1500, 1700, n), "material.shear_modulus": rng.normal(109, 10, n),
                "material.epsZ": rng.uniform(0.4, 0.6, n), "material.tau_f": rng.uniform(0.01, 0.02, n)}
        bad = {"material.chi_hatA": rng.uniform(0.25, 0.4, n)}
        first, why = int(np.flatnonzero(bad["material.chi_hatA"] <= 0.3)[0]), "must exceed chi_hat0"
    else:
        exp = from_dict(dict(name="c", model="cns", pressure=5,
                             material=dict(a_tilde=0.02, mu_star=0.4, thickness="0.1 mm", creep=[{"A": "1e-10 /Pa/s"}]),
                             spring=dict(stiffness="2e9 Pa/m", radiation_damping="3 MPa*s/m"),
                             loading=[dict(velocity="1 um/s", until_time=10)]))
        vals = {"material.a_tilde": rng.uniform(0.018, 0.022, n), "material.phi_c": rng.uniform(0.3, 0.34, n),
                "spring.stiffness": 2e3 * np.exp(rng.normal(0, 0.1, n)), "spring.radiation_damping": rng.uniform(1, 5, n)}
        bad = {"material.phi_0": rng.uniform(0.0, 0.4, n)}
        first, why = int(np.flatnonzero(bad["material.phi_0"] >= 0.32)[0]), "porosities must be"
    assert exp.law.pack_rows is not None
    slots, got = packed_slots(exp, vals, n)
    rows = np.array([_pack_one(exp, vals, i) for i in range(n)])
    want = np.flatnonzero((rows != exp.law.pack(exp, exp.pressure)).any(axis=0))
    assert len(want) == 4      # STZ: grain size and density both in a sqrt(rho/p)
    np.testing.assert_array_equal(slots, want)
    np.testing.assert_array_equal(got, rows[:, want])
    with pytest.raises(ValueError, match=f"^population.vary: fault {first} drew .*{why}.*narrow"):
        packed_slots(exp, bad, n)


@pytest.mark.parametrize("vary, loading, key, words", [
    ({"material.a": {"normal": [1, 0.1]}}, None, "population.vary.material.a", "material.grain_size"),
    ({"material.preset": {"normal": [1, 0.1]}}, None, "population.vary.material.preset", "no parameter"),
    ({"material.grain_size": {"lognormal": ["350 um", 0.1]}},
     [dict(shear_rate=100, until_strain=1), dict(shear_rate=100, until_strain=2, pressure=40)],
     "population.vary.material.grain_size", "one normal stress"),
])
def test_stz_vary_keys_checked_at_load(tmp_path, vary, loading, key, words):
    (tmp_path / "s.csv").write_text("mu,chi\n1e-4,0.18\n")
    d = dict(name="p", pressure=60, loading=loading or [dict(shear_rate=100, until_strain=1)],
             population=dict(size=1, events_per_slider=1, initial={"table": "s.csv"}, vary=vary))
    with pytest.raises(SpecError) as e:
        from_dict(d, base=tmp_path)
    assert e.value.key == key and words in str(e.value) and "\n" not in str(e.value)


def test_varied_cns_faults_equal_single_runs(tmp_path):
    """vary on CNS (the same path as STZ's): a_tilde and the spring's
    stiffness per fault, from a table of (mu, phi); each fault's first
    onset is the single run's with its parameters and initial state."""
    base = dict(name="cns-vary", model="cns", pressure=5,
                material=dict(a_tilde=0.02, mu_star=0.4, thickness="0.1 mm", creep=[{"A": "1e-10 /Pa/s"}]),
                spring=dict(stiffness="2e9 Pa/m", radiation_damping="3 MPa*s/m"),
                loading=[dict(velocity="1 um/s", until_time=3000)], events=dict(on=100, off=2),
                solver=dict(method="rodas", rtol=1e-8), outputs=["events", "summary"])
    states = [(0.6, 0.25), (0.62, 0.24)]
    (tmp_path / "s.csv").write_text("mu,phi\n" + "".join(f"{m},{p}\n" for m, p in states))
    d = {**base, "population": dict(size=2, seed=2, events_per_slider=1, initial={"table": "s.csv"},
                                    vary={"material.a_tilde": {"uniform": [0.018, 0.022]},
                                          "spring.stiffness": {"lognormal": ["2e9 Pa/m", 0.1]}})}
    pop = triggering.run(from_dict(d, base=tmp_path))
    rng = np.random.default_rng(2)
    a, k = rng.uniform(0.018, 0.022, 2), 2e3 * np.exp(rng.normal(0.0, 0.1, 2))     # MPa/m
    assert pop.summary["failed_faults"] == {} and len(pop.events) == 2
    for j, (m, p) in enumerate(states):
        one = triggering.run({**base, "material": {**base["material"], "a_tilde": a[j]},
                              "spring": {**base["spring"], "stiffness": k[j]},
                              "initial": {"shear_stress": m * 5, "porosity": p}}).events
        got = pop.events.loc[pop.events["slider"] == j, "onset_time_s"].iloc[0]
        assert abs(got - one["onset_time_s"].iloc[0]) <= 1e-6 * one["onset_time_s"].iloc[0], (j, got, one)


def test_shards_on_a_dask_cluster_equal_one_process_and_resume(tmp_path, monkeypatch):
    """A population on Dask (two worker processes, one killed, SIGKILL,
    while it holds a shard): the merged catalog is the one-process run's to
    the bit; the shards are in the run folder; a rerun through the command
    line with two shards gone runs only those two.  Merged as a large
    population is (events.parquet streamed from the shards, row groups of
    a few shards), the catalog read back and sorted by ``event`` is the
    in-memory one to the bit, and so are rate.csv and the summary's counts;
    one process above the size writes the same Parquet catalog."""
    import json
    import os
    import signal
    import threading
    import time

    import pandas as pd
    import yaml

    from triggering.cli import main
    from triggering.population.shards import SHARD_DIR, run_sharded
    distributed = pytest.importorskip("distributed")
    d = _spec(40, (0.0, 4 * T_A), STEP_T + 2 * T_A, patch_radius={"lognormal": ["50 m", 0.3]})
    one = triggering.run(from_dict(d))
    killed = []
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        pids = client.run(os.getpid)

        def kill_a_busy_worker():
            deadline = time.time() + 120
            while time.time() < deadline and not killed:
                busy = [w for w, tasks in client.processing().items() if tasks and w in pids]
                if busy:
                    os.kill(pids[busy[0]], signal.SIGKILL)
                    killed.append(busy[0])
                time.sleep(0.02)
        killer = threading.Thread(target=kill_a_busy_worker, daemon=True)
        killer.start()
        res = run_sharded(from_dict(d), tmp_path / "out", client, shard_size=5)
        killer.join()
        assert killed and res.timing["shards"] == {"size": 5, "count": 8, "run_now": 8, "finished_before": 0,
                                                    "workers": res.timing["shards"]["workers"]}
        pd.testing.assert_frame_equal(res.events, one.events, check_exact=True)
        pd.testing.assert_frame_equal(res.rate, one.rate, check_exact=True)
        np.testing.assert_array_equal(res.y_reached, one.y_reached)
        shards = sorted((tmp_path / "out" / SHARD_DIR).glob("*.npz"))
        assert len(shards) == 8
        for f in shards[2:4]:
            f.unlink()
        (tmp_path / "p.yaml").write_text(yaml.safe_dump(d))
        assert main(["run", str(tmp_path / "p.yaml"), "-o", str(tmp_path / "out"), "-q",
                     "--scheduler", cluster.scheduler_address]) == 0
        from triggering.population import stream
        monkeypatch.setattr(stream, "ROW_GROUP", 7)
        big = run_sharded(from_dict(d), tmp_path / "out", client, stream_above=0)
        assert isinstance(big, stream.StreamedPopulation) and big.timing["shards"]["run_now"] == 0
        big.write(tmp_path / "big")
    import pyarrow.parquet as pq
    f = pq.ParquetFile(tmp_path / "big" / "events.parquet")
    assert f.metadata.num_row_groups > 1
    got = pd.read_parquet(tmp_path / "big" / "events.parquet")
    assert got["slider"].is_monotonic_increasing
    pd.testing.assert_frame_equal(got.sort_values("event").reset_index(drop=True), one.events, check_exact=True)
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "big" / "rate.csv"), pd.read_csv(tmp_path / "out" / "rate.csv"),
                                  check_exact=True)
    s_big = json.loads((tmp_path / "big" / "summary.json").read_text())
    for k in ("size", "n_events", "faults_with_events", "failed_faults", "steps_accepted", "perturbations"):
        assert s_big[k] == one.summary[k], k
    assert not (tmp_path / "big" / "events.csv").exists()
    from triggering.report import _population_inputs      # what triggering report draws from it
    drawn = _population_inputs(tmp_path / "big")["events"]
    assert list(drawn.columns) == ["onset_time_s", "slider", "magnitude"]
    np.testing.assert_array_equal(np.sort(drawn["onset_time_s"]), one.events["onset_time_s"])
    monkeypatch.setattr(stream, "STREAM_ABOVE", 39)       # one process above the size: the same file
    one.write(tmp_path / "one-big")
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "one-big" / "events.parquet"), got, check_exact=True)
    monkeypatch.undo()
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["shards"]["run_now"] == 2 and s["shards"]["finished_before"] == 6
    one.write(tmp_path / "one")
    for name in ("events.csv", "rate.csv"):
        pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "out" / name), pd.read_csv(tmp_path / "one" / name),
                                      check_exact=True)


def test_a_cycle_phase_population_is_written_back_equal():
    """spec.yaml of a cycle-phase population reads back to the same block
    (its phases, spacing and tolerance), so a rerun takes the same faults."""
    from triggering.experiment.spec import to_dict
    exp = from_dict(_cycle_spec(5, 400.0, spacing="random", tolerance=1e-5))
    again = from_dict(to_dict(exp))
    assert again.population == exp.population
    assert again.population.initial.spacing == "random" and again.population.initial.tolerance == 1e-5
