"""Loading histories and vibration pulses: each against its analytic
history, placement by strain and by time, the overlap rule, sampled
records, and agreement with scipy Radau."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import triggering
from triggering.experiment.load import from_dict, load
from triggering.experiment.schedule import build_schedule
from triggering.model.forcing import GAUSS_CUT

from conftest import ROOT

G = 109.0          # MPa, shear modulus of the presets
MU0 = 1e-4


def _exp(loading, vibration=(), p=60, **extra):
    d = dict(name="f", pressure=p, loading=list(loading), vibration=list(vibration))
    d.update(extra)
    return from_dict(d)


def _elastic_mu(strain, p=60):
    """Below yield at rho = 0 there is no plastic flow (eq:m_eq), so eq:sdot
    integrates exactly: mu = mu(0) + (G/p) strain."""
    return MU0 + G / p * strain


# --- loading ------------------------------------------------------------

def test_rate_steps_and_hold_timeline():
    exp = _exp([{"shear_rate": 100, "until_strain": 0.2}, {"shear_rate": 10, "duration": 0.01},
                {"shear_rate": 0, "duration": 0.005}, {"shear_rate": 50, "until_time": 0.03}])
    tl = build_schedule(exp).timeline
    assert np.allclose(tl.t, [0, 0.002, 0.012, 0.017, 0.03], rtol=0, atol=1e-15)
    assert np.allclose(tl.strain, [0, 0.2, 0.3, 0.3, 0.3 + 50 * 0.013], rtol=1e-15)
    t = np.linspace(0, 0.03, 301)
    expected = np.piecewise(t, [t <= 0.002, (t > 0.002) & (t <= 0.012), (t > 0.012) & (t <= 0.017), t > 0.017],
                            [lambda x: 100 * x, lambda x: 0.2 + 10 * (x - 0.002), 0.3,
                             lambda x: 0.3 + 50 * (x - 0.017)])
    assert np.allclose(tl.strain_at(t), expected, rtol=1e-13, atol=1e-15)
    # a strain reached during a hold maps to the hold's start
    assert tl.time_at(0.3) == pytest.approx(0.012, abs=1e-15)


def test_ramp_is_linear_in_time_and_integrated_exactly():
    """A ramp 20 -> 200 /s to strain 0.3: duration 2*0.3/220 s; in the
    elastic phase mu follows the quadratic strain history to the tolerance
    (this exercises df/dt in the Rosenbrock stages)."""
    exp = _exp([{"shear_rate": 20, "shear_rate_end": 200, "until_strain": 0.3}],
               solver={"rtol": 1e-9}, outputs=["trajectory", "events", "summary"])
    sch = build_schedule(exp)
    T = 2 * 0.3 / 220
    assert sch.timeline.t_end == pytest.approx(T, rel=1e-14)
    t = np.linspace(0, T, 50)
    assert np.allclose(sch.timeline.rate_at(t), 20 + 180 * t / T, rtol=1e-13)
    r = triggering.run(exp)
    tr = r.trajectory
    strain = 20 * tr.time_s + 0.5 * (180 / T) * tr.time_s ** 2
    assert np.allclose(tr.strain, strain, rtol=1e-12, atol=1e-15)
    assert np.max(np.abs(tr.mu - _elastic_mu(strain))) < 1e-8
    assert np.all(tr.plastic_strain == 0)


def test_hold_keeps_a_jammed_layer_still():
    exp = _exp([{"shear_rate": 100, "until_strain": 0.2}, {"shear_rate": 0, "duration": 0.01},
                {"shear_rate": 100, "until_strain": 0.3}], outputs=["trajectory", "events", "summary"])
    tr = triggering.run(exp).trajectory
    hold = tr[(tr.time_s >= 0.002) & (tr.time_s <= 0.012)]
    assert len(hold) >= 2 and np.ptp(hold.mu) == 0.0
    assert np.allclose(tr.mu, _elastic_mu(tr.strain), rtol=0, atol=1e-9)


def test_pressure_step_keeps_the_shear_stress():
    """Our reading: the elastic shear stress s = mu p is continuous across a
    pressure step, so mu jumps by p_old / p_new."""
    exp = _exp([{"shear_rate": 100, "until_strain": 0.2},
                {"shear_rate": 100, "until_strain": 0.3, "pressure": 40}],
               outputs=["trajectory", "events", "summary"])
    r = triggering.run(exp)
    tr = r.trajectory
    before = tr[tr.time_s <= 0.002].iloc[-1]
    after = tr[tr.time_s > 0.002].iloc[0]
    assert before.time_s == 0.002
    s_at_step = before.shear_stress_MPa
    assert s_at_step == pytest.approx(60 * _elastic_mu(0.2), rel=1e-9)
    # after the step: s = 40 mu with mu = mu_step * 60/40 + (G/40) * (strain - 0.2)
    mu_expected = _elastic_mu(0.2) * 60 / 40 + G / 40 * (after.strain - 0.2)
    assert after.mu == pytest.approx(mu_expected, rel=1e-8)
    assert 40 * mu_expected == pytest.approx(after.shear_stress_MPa, rel=1e-12)


# --- pulses -------------------------------------------------------------

T0, DUR = 0.01, 0.002


@pytest.mark.parametrize("pulse,envelope", [
    ({"kind": "window"}, lambda x: np.ones_like(x)),
    ({"kind": "hann"}, lambda x: np.sin(np.pi * x) ** 2),
    ({"kind": "tukey", "taper": 0.4},
     lambda x: np.where(x < 0.2, 0.5 * (1 - np.cos(np.pi * x / 0.2)),
                        np.where(x > 0.8, 0.5 * (1 - np.cos(np.pi * (1 - x) / 0.2)), 1.0))),
])
def test_tapered_pulses_follow_their_envelope(pulse, envelope):
    exp = _exp([{"shear_rate": 100, "until_strain": 3}],
               [{**pulse, "rho": 1e-3, "start_time": T0, "duration": DUR, "count": 3, "period": 0.005}])
    sch = build_schedule(exp)
    t = np.linspace(0, 0.03, 30001)
    expected = np.zeros_like(t)
    for k in range(3):
        a = T0 + 0.005 * k
        inside = (t > a) & (t < a + DUR)
        expected[inside] = 1e-3 * envelope((t[inside] - a) / DUR)
    near_edge = np.zeros_like(t, dtype=bool)
    for k in range(3):
        for b in (T0 + 0.005 * k, T0 + 0.005 * k + DUR):
            near_edge |= np.abs(t - b) < 1e-12      # a jump sits there; either side is right
    assert np.allclose(sch.rho_at(t)[~near_edge], expected[~near_edge], rtol=0, atol=1e-15)
    # every start, end (and taper joint) is a breakpoint
    for k in range(3):
        for b in (T0 + 0.005 * k, T0 + 0.005 * k + DUR):
            assert np.any(np.isclose(sch.table.t_edges, b, rtol=0, atol=1e-16)), b


def test_gaussian_pulse_follows_its_envelope():
    exp = _exp([{"shear_rate": 100, "until_strain": 2}],
               [{"kind": "gaussian", "rho": 2e-3, "center_strain": 1.0, "sigma": 1e-4}])
    sch = build_schedule(exp)
    t = np.linspace(0.009, 0.011, 4001)
    expected = 2e-3 * np.exp(-0.5 * ((t - 0.01) / 1e-4) ** 2)
    expected[np.abs(t - 0.01) > GAUSS_CUT * 1e-4] = 0.0
    assert np.allclose(sch.rho_at(t), expected, rtol=1e-13, atol=1e-18)
    assert np.any(sch.table.t_edges == 0.01)          # the centre is a breakpoint


def test_overlapping_pulses_add_their_terms():
    """Overlap rule (docs/choices.md): rho adds, and so do the vibrational
    terms of eq:xdot, i.e. w = sum rho_i/chi_tilde_i.  Two identical halves
    are therefore the same run as the whole pulse."""
    whole = _exp([{"shear_rate": 240, "until_strain": 3}],
                 [{"kind": "hann", "rho": 1e-3, "chi_tilde": 0.17, "start_strain": 1, "duration": 0.002}],
                 p=50, outputs=["events", "summary"])
    halves = dataclasses.replace(whole, vibration=(whole.vibration[0].__class__(
        **{**dataclasses.asdict(whole.vibration[0]), "rho": 5e-4}),) * 2)
    a, b = triggering.run(whole), triggering.run(halves)
    assert len(a.events) == len(b.events) >= 2
    assert np.allclose(a.events.onset_time_s, b.events.onset_time_s, rtol=1e-9)
    # different chi_tilde: the effective one is the rho-weighted harmonic mean
    mixed = _exp([{"shear_rate": 100, "until_strain": 1}],
                 [{"kind": "window", "rho": 3e-4, "chi_tilde": 0.18, "start_strain": 0.2, "end_strain": 0.6},
                  {"kind": "window", "rho": 1e-4, "chi_tilde": 0.15, "start_strain": 0.4, "end_strain": 0.8}])
    from triggering.model.forcing import forcing_at
    tb = build_schedule(mixed).table
    k = tb.interval_of(0.005)
    gdot, rho, w = forcing_at(0.005, tb.F[k])
    assert rho == pytest.approx(4e-4) and rho / w == pytest.approx(4e-4 / (3e-4 / 0.18 + 1e-4 / 0.15))


@pytest.mark.parametrize("kind", ["window", "hann"])
def test_pulse_placed_by_strain_or_time_gives_the_same_run(kind):
    base = dict(name="s", pressure=50, loading=[{"shear_rate": 240, "until_strain": 4}],
                outputs=["events", "summary"])
    by_strain = from_dict({**base, "vibration": [{"kind": kind, "rho": 5e-4, "start_strain": 2.0,
                                                  "end_strain": 2.5}]})
    by_time = from_dict({**base, "vibration": [{"kind": kind, "rho": 5e-4, "start_time": 2.0 / 240,
                                                "end_time": 2.5 / 240}]})
    a, b = triggering.run(by_strain), triggering.run(by_time)
    assert a.summary["solver"]["steps_accepted"] == b.summary["solver"]["steps_accepted"]
    assert a.events.equals(b.events)


# --- records ------------------------------------------------------------

def _seismic(until, start=None):
    """The shipped K-NET scene to strain ``until``, the record arriving at
    strain ``start`` (the spec's 6 if None)."""
    exp = load(ROOT / "experiments" / "seismic" / "knet-akt013-50MPa.yaml")
    vib = exp.vibration if start is None else (dataclasses.replace(exp.vibration[0], start_strain=start),)
    return dataclasses.replace(exp, loading=(dataclasses.replace(exp.loading[0], until_drive=until),),
                               vibration=vib)


def test_sampled_record_is_resolved_sample_by_sample():
    exp = dataclasses.replace(_seismic(8.0), outputs=("trajectory", "events", "summary"))
    sch = build_schedule(exp)
    from triggering.experiment.schedule import record_rho
    t_rec, rho_rec = record_rho(exp.vibration[0], sch.timeline, "vibration[0]")
    inside = (t_rec > 0) & (t_rec < sch.timeline.t_end)
    # every sample is a breakpoint, so no step passes over one
    assert np.all(np.isin(t_rec[inside], sch.table.t_edges))
    # linear between samples (the first sample is where rho jumps on from 0)
    t_in, rho_in = t_rec[inside][1:], rho_rec[inside][1:]
    assert np.allclose(sch.rho_at(t_in), rho_in, rtol=1e-10, atol=1e-18)
    mid = 0.5 * (t_in[1:] + t_in[:-1])
    assert np.allclose(sch.rho_at(mid), 0.5 * (rho_in[1:] + rho_in[:-1]), rtol=1e-10, atol=1e-18)
    r = triggering.run(exp)
    # the peak of the record is reached exactly in the trajectory: not smeared
    assert r.trajectory.rho.max() == pytest.approx(5e-4, rel=1e-12)
    # and rho is zero outside the record
    before = r.trajectory[r.trajectory.time_s < t_rec[0]]
    assert before.rho.max() == 0.0


@pytest.mark.parametrize("scene", ["window-1ms", "knet-record"])
def test_agrees_with_scipy_radau(scene):
    """A 1 ms window pulse, and a real record, both at rtol 1e-9 against
    Radau at 1e-11: slip onsets within 1e-6 relative.  Both arrive at
    strain 1.5, a few cycles into the stick-slip, and the run ends at 3
    (the window: 18 slips, the record: 11).  (At strain 6, the shipped
    spec's arrival, scipy spent ~13 s of CPU on the cycles before it.)"""
    start = 1.5
    if scene == "window-1ms":
        exp = _exp([{"shear_rate": 240, "until_strain": 3.0}],
                   [{"kind": "window", "rho": 5e-4, "chi_tilde": 0.18, "start_strain": start,
                     "duration": "1 ms"}],
                   p=50, outputs=["events", "summary"])
    else:       # the record lasts 5.9 ms, 1.42 strain
        exp = dataclasses.replace(_seismic(3.0, start), outputs=("events", "summary"))
    runs = {m: triggering.run(exp.with_solver(method=m, rtol=rt))
            for m, rt in (("scipy-radau", 1e-11), ("rodas", 1e-9))}
    a, b = runs["rodas"].events, runs["scipy-radau"].events
    assert len(a) == len(b) >= 5
    assert np.max(np.abs(a.onset_time_s.values / b.onset_time_s.values - 1)) < 1e-6
    # the pulse changed the run: some event lies inside or after it
    assert a.onset_time_s.max() > start / 240


def test_compiled_record_pieces_and_breakpoints_equal_numpy_to_the_bit():
    """The schedule's loops (written so that a first run compiles no numpy
    sort, interp or boolean indexing) give numpy's results exactly."""
    from triggering.analysis.scan import bisect_left, bisect_right
    from triggering.experiment.schedule import _record_pieces
    rng = np.random.default_rng(1)
    for _ in range(100):
        tr = np.unique(rng.uniform(0, 10, rng.integers(2, 50)))
        if len(tr) < 2:
            continue
        vr = rng.normal(size=len(tr)) * 10.0 ** rng.integers(-8, 3)
        bp = np.unique(np.concatenate([tr, rng.uniform(-1, 11, rng.integers(1, 40))]))
        a, b = bp[:-1], bp[1:]
        mid = 0.5 * (a + b)
        rows, va, sl = _record_pieces(tr, vr, a, b, mid)
        on = (mid > tr[0]) & (mid < tr[-1])
        va0 = np.interp(a[on], tr, vr)
        assert np.array_equal(rows, np.flatnonzero(on)) and np.array_equal(va, va0)
        assert np.array_equal(sl, (np.interp(b[on], tr, vr) - va0) / (b[on] - a[on]))
        for x in (*rng.uniform(-1, 11, 5), tr[0], tr[-1], tr[len(tr) // 2]):
            assert bisect_left(tr, x) == np.searchsorted(tr, x)
            assert bisect_right(tr, x) == np.searchsorted(tr, x, side="right")
