"""The law contract (:mod:`triggering.model.base`) checked over every
registered law (:data:`triggering.laws.LAWS`): a new law gets these checks
by its registry line.  The compiled functions are called one by one (no
kernel is compiled here); the Jacobian is compared with central finite
differences of the law's own right-hand side."""
from __future__ import annotations

import math

import numpy as np
import pytest

from triggering.experiment.load import _section_keys, from_dict
from triggering.experiment.schedule import build_schedule
from triggering.experiment.spec import to_dict
from triggering.laws import LAWS, MODELS, names, spec
from triggering.model.base import Law, SpecSchema
from triggering.model.forcing import FT_GDOT

# the top-level keys every law's spec takes (the sections experiment/load.py reads for all)
SHARED = ("name", "description", "model", "material", "pressure", "initial", "loading", "stress",
          "solver", "events", "regime", "clock_advance", "trajectory", "outputs")
NAMES = list(MODELS)


def _rates(law, t, y, P, F, want_jac=True):
    n = law.n
    f, J = np.full(n, np.nan), np.full((n, n), np.nan)
    ok = law.rates(t, y, P, F, law.new_workspace(), f, J, want_jac)
    return ok, f, J


def _experiment(law):
    return from_dict(law.spec.example(), f"{law.name}-example")


@pytest.mark.parametrize("name", NAMES)
def test_record_is_complete_and_named(name):
    law = LAWS[name]
    assert isinstance(law, Law) and isinstance(law.spec, SpecSchema) and law.name == name
    # the numba-free names and schema (the report's) are the bound law's
    assert names(name) is law.names and spec(name) is law.spec
    assert law.n == len(law.state_names) == len(set(law.state_names)) >= 1
    assert law.state_names[0] == "mu"
    cols = law.trajectory_columns
    assert cols[0] == "time_s" and {"mu", "shear_stress_MPa", law.drive} <= set(cols)
    assert len(set(cols)) == len(cols)
    assert law.names.peak_rate_column and law.names.drive_rate
    assert law.names.report_lower[0] in cols
    y, P, F = law.example()
    assert y.shape == (law.n,) and P.ndim == 1 and F.ndim == 1
    assert 0 <= law.elastic_index < len(P) and all(0 <= i < len(P) for i in law.stress_slots)
    assert len(law.stress_slots) == 4 and len(set((law.elastic_index, *law.stress_slots))) == 5
    ws = law.new_workspace()
    assert ws.ndim == 1 and len(ws) >= 2          # slot WS_BRANCH = 1 is the integrator's


@pytest.mark.parametrize("name", NAMES)
def test_example_is_valid_and_the_rates_finite(name):
    law = LAWS[name]
    y, P, F = law.example()
    ok, f, _ = _rates(law, 0.0, y, P, F)
    assert ok and np.isfinite(f).all()
    obs = law.obs(0.0, y, P, F)
    assert math.isfinite(obs)
    o2, sw2 = law.obsw(0.0, y, P, F)
    sw = law.switch(0.0, y, P, F)
    assert o2 == obs and (sw2 == sw or (math.isnan(sw2) and math.isnan(sw)))
    # the stress ratio follows the drive: d mu/dt = P[elastic_index] (drive rate - obs)
    assert f[0] == pytest.approx(P[law.elastic_index] * (F[FT_GDOT] - obs), rel=1e-12, abs=1e-300)
    # the unknown whose rate is the observable (what an explicit method reads at its stages)
    k = law.obs_rate_index
    assert k == -1 or (0 <= k < law.n and f[k] == pytest.approx(obs, rel=1e-12)), (k, f, obs)
    # outside the domain: False and NaN, not an exception
    bad = y.copy()
    bad[0] = np.nan
    ok, f, _ = _rates(law, 0.0, bad, P, F)
    assert not ok and np.isnan(f).all() and math.isnan(law.obs(0.0, bad, P, F))


@pytest.mark.parametrize("name", NAMES)
def test_jacobian_against_finite_differences(name):
    """Central differences with a step of 1e-6 of each unknown's scale;
    agreement to 1e-5 of the column's largest entry (the truncation error
    is ~h^2 f''', the round-off ~eps f/h)."""
    law = LAWS[name]
    y, P, F = law.example()
    exp = _experiment(law)
    for y0, P0, F0 in ((y, P, F), (law.initial_state(exp), law.pack(exp, exp.pressure),
                                   build_schedule(exp).table.F[0])):
        ok, f, J = _rates(law, 0.0, y0, P0, F0)
        assert ok
        for j in range(law.n):
            h = 1e-6 * max(abs(y0[j]), 1e-3 if j == 0 else 1e-2)
            yp, ym = y0.copy(), y0.copy()
            yp[j] += h
            ym[j] -= h
            fd = (_rates(law, 0.0, yp, P0, F0, False)[1] - _rates(law, 0.0, ym, P0, F0, False)[1]) / (2 * h)
            scale = max(np.max(np.abs(fd)), np.max(np.abs(J[:, j])), 1e-300)
            assert np.allclose(J[:, j], fd, rtol=0, atol=1e-5 * scale), (name, j, J[:, j], fd)


@pytest.mark.parametrize("name", NAMES)
def test_pack_initial_state_and_jump_are_consistent(name):
    law = LAWS[name]
    exp = _experiment(law)
    y0, P, F = law.initial_state(exp), law.pack(exp, exp.pressure), law.example()[1]
    assert y0.shape == (law.n,) and np.isfinite(y0).all()
    assert P.shape == F.shape                       # the example row is this law's packing
    assert all(P[i] == 0.0 for i in law.stress_slots)
    table = build_schedule(exp).table
    ok, f, _ = _rates(law, 0.0, y0, table.P[0], table.F[0])
    assert ok and np.isfinite(f).all() and np.allclose(table.P[0], P)
    # no change, no jump; a shear stress step of 0.1 MPa raises mu p by it
    y = y0.copy()
    assert not law.jump(y, P, P.copy()) and (y == y0).all()
    stepped = P.copy()
    stepped[law.stress_slots[0]] += 0.1
    assert law.jump(y, P, stepped)
    assert y[0] * exp.pressure == pytest.approx(y0[0] * exp.pressure + 0.1, rel=1e-12)
    assert (y[1:] == y0[1:]).all()
    # a step of the normal stress keeps the shear stress
    y = y0.copy()
    assert law.jump(y, P, law.pack(exp, 2 * exp.pressure))
    assert y[0] * 2 * exp.pressure == pytest.approx(y0[0] * exp.pressure, rel=1e-12)


@pytest.mark.parametrize("name", NAMES)
def test_columns_of_trajectory_events_and_summary(name):
    law = LAWS[name]
    exp = _experiment(law)
    sched = build_schedule(exp)
    y0 = law.initial_state(exp)
    t = np.array([0.0, 0.5 * sched.table.t_edges[-1]])
    Y = np.vstack([y0, y0])
    obs = np.array([law.obs(0.0, y0, sched.table.P[0], sched.table.F[0])] * 2)
    tr = law.trajectory(t, Y, obs, sched, exp)
    assert tuple(tr) == law.trajectory_columns
    assert all(len(np.atleast_1d(v)) == 2 for v in tr.values())
    assert np.allclose(tr["shear_stress_MPa"], Y[:, 0] * exp.pressure)
    assert tuple(law.event_state(y0, y0)) == law.event_state_columns
    final = law.final_state(y0, exp)
    assert final["mu"] == y0[0] and all(isinstance(v, float) for v in final.values())
    assert law.describe_state(y0, exp)


@pytest.mark.parametrize("name", NAMES)
def test_spec_schema_round_trips_and_names_its_keys(name):
    law = LAWS[name]
    s = law.spec
    assert set(SHARED) <= set(s.top_keys) and set(s.required) <= set(s.top_keys)
    assert s.chunk_key and len(s.loading_keys) == 3 and len(s.drive_units) == 2
    exp = _experiment(law)
    assert exp.model == name and exp.law is law
    d = to_dict(exp)
    assert d["model"] == name and from_dict(d, "again") == exp
    assert from_dict(to_dict(from_dict(d)), "thrice") == exp
    # every section key of this law is its own, not taken for another law's
    for section, keys in s.sections.items():
        assert set(keys) == set(_section_keys(name, section))


def test_an_edit_of_one_law_recompiles_only_its_callbacks():
    """The files each cache entry is keyed on (issue 17): a kernel's are the
    integrator's, never a law's; a law's callbacks' are its own and the
    shared forcing, never another law's equations."""
    from triggering.solvers.calls import compiled_sources
    from triggering.solvers.methods import METHODS
    model = {"stz": "stz.py", "rate-and-state": "rate_state.py", "cns": "cns.py"}
    for m in {m.integrator: m for m in METHODS.values() if m.compiled}.values():
        names = {f.name for f in compiled_sources(m.table_integrator)}
        assert names >= {"step.py", "calls.py", f"{m.integrator}.py"}, names
        assert not names & set(model.values()) - {"calls.py"}, names
    for name in LAWS:
        files = {f.name: f for f in LAWS[name].callbacks.sources()}
        assert model[name] in files and "forcing.py" in files
        own = files[model[name]].parent.name == "model"
        others = {v for k, v in model.items() if k != name} - {"rate_state.py"}   # CNS reuses its balance
        assert own and not others & set(files), (name, sorted(files))
