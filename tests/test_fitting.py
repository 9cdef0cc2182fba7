"""Fitting a law to a record (triggering.fitting): synthetic recovery for
both state laws and STZ, coverage of the standard errors over noise
realisations, the forward model against an independent scipy Radau
solution, the command line and its outputs, and bad input refused with
its key.  (The independent least-squares fit of the shipped sepiolite step
and the speed are in benchmarks/bench_fitting.py.)"""
from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pandas as pd
import pytest
import yaml
from scipy.integrate import solve_ivp

from conftest import ROOT
from triggering.cli import main
from triggering.experiment.load import SpecError

SIGMA = 2e-4            # the synthetic records' noise, in mu

# A short velocity step (1 -> 10 um/s), stiff enough for a clear transient
STEP = {
    "name": "synthetic-step", "model": "rate-and-state",
    "material": {"a": 0.01, "b": 0.015, "dc": "20 um", "v0": "1 um/s", "mu0": 0.6, "state_law": "aging"},
    "pressure": 10, "spring": {"stiffness": "0.05 MPa/um"},
    "loading": [{"velocity": "1 um/s", "until_time": 20}, {"velocity": "10 um/s", "until_time": 40}],
}
TRUE = {"material.a": 0.01, "material.b": 0.015, "material.dc": 20e-6}
BOUNDS = {"material.a": [1e-3, 0.05], "material.b": [1e-3, 0.05], "material.dc": ["1 um", "200 um"]}
START = {"a": 0.007, "b": 0.02, "dc": "40 um"}


def synthetic(spec: dict, dt: float, sigma: float, seed: int) -> pd.DataFrame:
    """The project's own run of ``spec``, sampled every dt (on the steps'
    dense output under the default ``auto``: within the tolerance, far below
    sigma), with Gaussian noise of standard deviation sigma."""
    import triggering
    r = triggering.run({**spec, "trajectory": {"every": dt}, "outputs": ["trajectory"]})
    tr = r.trajectory.iloc[1:]          # from the first sample after t = 0
    rng = np.random.default_rng(seed)
    return pd.DataFrame({"time_s": tr.time_s.to_numpy(),
                         "mu": tr.mu.to_numpy() + sigma * rng.standard_normal(len(tr))})


def fit_spec(tmp_path, data: pd.DataFrame, law: str = "aging", **fit) -> dict:
    csv = tmp_path / f"data-{law}.csv"
    data.to_csv(csv, index=False)
    spec = json.loads(json.dumps(STEP))
    spec["material"].update(START, state_law=law)
    spec["fit"] = {"data": {"file": str(csv), "time_offset": 0}, "parameters": dict(BOUNDS), "detrend": "none",
                   **fit}
    return spec


@pytest.mark.parametrize("law", ["aging", "slip"])
def test_synthetic_recovery_within_two_standard_errors(tmp_path, law):
    import triggering
    truth = json.loads(json.dumps(STEP))
    truth["material"]["state_law"] = law
    data = synthetic(truth, 0.1, SIGMA, seed=3)
    res = triggering.fit(fit_spec(tmp_path, data, law))
    p = res.parameters
    for key, value in TRUE.items():
        z = (p.loc[key, "value"] - value) / p.loc[key, "std_error"]
        assert abs(z) < 2.0, (law, key, p.loc[key].to_dict())
        assert p.loc[key, "std_error"] < 0.05 * value          # a real constraint, not a wide one
    assert res.n == len(data) == 400
    assert abs(res.rms / SIGMA - 1) < 0.1                      # the residuals are the noise
    assert p.loc["material.dc", "unit"] == "m" and p.loc["material.a", "unit"] == ""
    assert set(res.best.columns) >= {"time_s", "mu", "mu_model", "residual"}
    assert res.correlation.shape == (3, 3) and np.allclose(np.diag(res.correlation), 1.0)


def test_standard_errors_cover_the_scatter_over_noise_realisations(tmp_path):
    """50 noise realisations of one short record: the fits' scatter about the
    truth is what their standard errors say (z = error / SE has unit
    standard deviation, to 30 %: 3 standard errors of a standard deviation
    estimated from 50 samples), and about 68 % lie within one SE."""
    from triggering.fitting.objective import Objective
    from triggering.fitting.solve import least_squares_fit
    from triggering.fitting.spec import fit_from_dict

    short = json.loads(json.dumps(STEP))
    short["loading"] = [{"velocity": "1 um/s", "until_time": 5}, {"velocity": "10 um/s", "until_time": 15}]
    clean = synthetic(short, 0.1, 0.0, seed=0)
    sigma = 1e-3
    spec = fit_spec(tmp_path, clean)
    spec["loading"] = short["loading"]
    fs0 = fit_from_dict(spec, "<coverage>", base=tmp_path)
    fwd = Objective(fs0).forward
    rng = np.random.default_rng(11)
    z = []
    for _ in range(50):
        rec = dataclasses.replace(fs0.record, mu=clean.mu.to_numpy() + sigma * rng.standard_normal(len(clean)))
        obj = Objective(dataclasses.replace(fs0, record=rec), fwd)
        lsq = least_squares_fit(obj)
        truth = np.array([TRUE[k] for k in fs0.keys])
        z.append((lsq.x - truth) / lsq.std_error)
    z = np.array(z)
    assert np.all(np.abs(z.std(axis=0, ddof=1) - 1) < 0.3), z.std(axis=0, ddof=1)
    assert np.all(np.abs(z.mean(axis=0)) < 3 / math.sqrt(50) + 0.15), z.mean(axis=0)
    inside = np.mean(np.abs(z) < 1, axis=0)
    assert np.all((inside > 0.5) & (inside < 0.85)), inside


def test_stz_recovery(tmp_path):
    """The fit is law-agnostic: STZ's steady sliding after its first slip
    (frictionless beads at 60 MPa, 100/s; the record starts at strain 1.2),
    its yield parameter mu_1 and dilatancy eps_1 fitted back from its own run."""
    import triggering
    stz = {"name": "stz-sliding", "pressure": 60, "material": "frictionless-beads",
           "loading": [{"shear_rate": 100, "until_strain": 3.0}]}
    data = synthetic(stz, 1e-4, 2e-3, seed=5)
    data = data[data.time_s > 0.012]
    data.to_csv(tmp_path / "stz.csv", index=False)
    spec = {**stz, "material": {"preset": "frictionless-beads", "mu1": 0.32, "eps1": 0.35},
            "fit": {"data": {"file": str(tmp_path / "stz.csv"), "time_offset": 0}, "detrend": "none",
                    "parameters": {"material.mu1": [0.2, 0.4], "material.eps1": [0.1, 0.6]}}}
    _assert_recovered(triggering.fit(spec), {"material.mu1": 0.3, "material.eps1": 0.3}, 0.02, 2e-3)


def _assert_recovered(res, truth, se_fraction, noise):
    """Each true value within two standard errors, each error under
    ``se_fraction`` of its value, and the residuals the noise (15 %)."""
    p = res.parameters
    for key, value in truth.items():
        assert abs(p.loc[key, "value"] - value) < 2 * p.loc[key, "std_error"], p
        assert p.loc[key, "std_error"] < se_fraction * value
    assert abs(res.rms / noise - 1) < 0.15


def test_cns_recovery(tmp_path):
    """The third law too: QDYN's CNS velocity step (from its steady state at
    10 um/s, then 15 um/s), its granular-flow parameters a_tilde and mu_star
    fitted back from its own run with noise."""
    import triggering
    cns = yaml.safe_load((ROOT / "experiments" / "cns" / "cns-velocity-step.yaml").read_text())
    cns = {**cns, "name": "cns-step", "initial": None,
           "loading": cns["loading"][:2], "outputs": ["trajectory"]}
    cns.pop("initial")
    data = synthetic(cns, 0.5, 2e-4, seed=7)
    data.to_csv(tmp_path / "cns.csv", index=False)
    spec = {**cns, "material": {**cns["material"], "a_tilde": 0.017, "mu_star": 0.42},
            "fit": {"data": {"file": str(tmp_path / "cns.csv"), "time_offset": 0}, "detrend": "none",
                    "parameters": {"material.a_tilde": [0.005, 0.05], "material.mu_star": [0.3, 0.5]}}}
    _assert_recovered(triggering.fit(spec), {"material.a_tilde": 0.02, "material.mu_star": 0.4}, 0.05, 2e-4)


def _radau_mu(spec: dict, tq: np.ndarray) -> np.ndarray:
    """mu(t) of a rate-and-state spec without radiation damping, own
    formulation: state (mu, ln theta), V from the friction law, scipy Radau
    at rtol 1e-12 segment by segment."""
    m = spec["material"]
    a, b, dc, v0, mu0 = m["a"], m["b"], m["dc"], m["v0"], m["mu0"]
    k = spec["spring"]["stiffness"] / spec["pressure"]
    slip_law = m["state_law"] == "slip"

    def rhs(t, y, vlp):
        mu, lth = y
        v = v0 * math.exp((mu - mu0 - b * (math.log(v0 / dc) + lth)) / a)
        om = v * math.exp(lth) / dc
        return [k * (vlp - v), (-om * math.log(om) if slip_law else 1.0 - om) / math.exp(lth)]

    y = [mu0 + a * math.log(spec["v1"] / v0) + b * math.log(v0 / spec["v1"]), math.log(dc / spec["v1"])]
    out, t0 = np.empty_like(tq), 0.0
    for vlp, t1 in spec["segments"]:
        sol = solve_ivp(rhs, (t0, t1), y, method="Radau", rtol=1e-12, atol=1e-14, args=(vlp,),
                        dense_output=True)
        q = (tq >= t0) & (tq <= t1)
        out[q] = sol.sol(tq[q])[0]
        y, t0 = sol.y[:, -1], t1
    return out


@pytest.mark.parametrize("law", ["aging", "slip"])
def test_forward_model_matches_an_independent_radau_solution(tmp_path, law):
    """mu at the data times (step points + Hermite interpolation) against an
    independent formulation under scipy Radau at rtol 1e-12: within 1e-7 at
    the fit's default rtol (1e-8), far below any record's noise."""
    from triggering.fitting.forward import Forward
    from triggering.fitting.spec import fit_from_dict

    tq = np.arange(0.05, 40.0, 0.05)
    data = pd.DataFrame({"time_s": tq, "mu": np.zeros_like(tq)})
    fs = fit_from_dict(fit_spec(tmp_path, data, law), "<forward>", base=tmp_path)
    values = [0.012, 0.016, 15e-6]
    mu = Forward(fs)(values).mu
    ref = _radau_mu({"material": {"a": 0.012, "b": 0.016, "dc": 15e-6, "v0": 1e-6, "mu0": 0.6,
                                  "state_law": law},
                     "spring": {"stiffness": 5e4}, "pressure": 10.0, "v1": 1e-6,
                     "segments": [(1e-6, 20.0), (10e-6, 40.0)]}, tq)
    assert np.max(np.abs(mu - ref)) < 1e-7, np.max(np.abs(mu - ref))


def test_fit_command_writes_its_outputs(tmp_path, capsys):
    """`triggering fit` with MCMC: the parameter table, fit.json, the model
    beside the data, the samples and both figures, in one committed folder."""
    truth = json.loads(json.dumps(STEP))
    data = synthetic(truth, 0.2, SIGMA, seed=4)
    spec = fit_spec(tmp_path, data, method="mcmc",
                    mcmc={"walkers": 10, "steps": 60, "burn": 20, "seed": 2})
    path = tmp_path / "step.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    out = tmp_path / "out"
    assert main(["fit", str(path), "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "mcmc fit of the rate-and-state model" in text and "acceptance" in text
    table = pd.read_csv(out / "fit.csv", index_col="key")
    assert list(table.index) == ["material.a", "material.b", "material.dc", "noise.sigma"]
    assert {"median", "std", "ci_low", "ci_high"} <= set(table.columns)
    assert (table.ci_low < table["median"]).all() and (table["median"] < table.ci_high).all()
    summary = json.loads((out / "fit.json").read_text())
    assert summary["n"] == len(data) and summary["mcmc"]["forward_runs"] == 10 * 61
    assert 0 < summary["mcmc"]["acceptance_fraction"] < 1
    assert any("chain is short" in w for w in summary["warnings"])
    samples = pd.read_parquet(out / "samples.parquet")
    assert len(samples) == 10 * 40 and {"walker", "step", "log_prob", "material.dc"} <= set(samples.columns)
    best = pd.read_parquet(out / "best_fit.parquet")
    assert np.allclose(best.mu - best.mu_model, best.residual)
    for png in ("fit.png", "corner.png"):
        assert (out / png).stat().st_size > 20_000
    # least squares into the same folder: the MCMC's files go, nothing else
    (out / "mine.txt").write_text("kept")
    assert main(["fit", str(path), "-o", str(out), "--method", "least-squares", "-q"]) == 0
    assert not (out / "samples.parquet").exists() and (out / "mine.txt").read_text() == "kept"
    assert {"value", "std_error"} <= set(pd.read_csv(out / "fit.csv").columns)


def test_record_drives_the_model(tmp_path):
    """A slide-hold-slide record with its own load-point displacement:
    the loading is built from it (constant-rate segments, the hold a hold)
    and the fit recovers the parameters the record was made with."""
    import triggering
    shs = {"name": "shs", "model": "rate-and-state",
           "material": {"a": 0.01, "b": 0.012, "dc": "10 um", "v0": "1 um/s", "mu0": 0.6},
           "pressure": 10, "spring": {"stiffness": "0.1 MPa/um"},
           "loading": [{"velocity": "1 um/s", "until_time": 20}, {"velocity": 0, "duration": 30},
                       {"velocity": "1 um/s", "duration": 40}]}
    r = triggering.run({**shs, "trajectory": {"every": 0.1}, "outputs": ["trajectory"]})
    tr = r.trajectory.iloc[1:]
    rng = np.random.default_rng(8)
    data = pd.DataFrame({"t": tr.time_s + 100.0, "f": tr.mu + SIGMA * rng.standard_normal(len(tr)),
                         "lp": tr.load_point_displacement_m * 1e6 + 0.01 * rng.standard_normal(len(tr))})
    data.to_csv(tmp_path / "shs.csv", index=False)
    spec = {k: v for k, v in shs.items() if k != "loading"}
    spec["material"] = {**shs["material"], "b": 0.008, "dc": "20 um"}
    spec["fit"] = {"data": {"file": str(tmp_path / "shs.csv"), "time": "t", "mu": "f",
                            "load_point_displacement": "lp", "units": {"load_point_displacement": "um"},
                            "time_offset": "100 s"},
                   "parameters": {"material.b": [1e-3, 0.05], "material.dc": ["1 um", "100 um"]},
                   "detrend": "none"}
    res = triggering.fit(spec)
    d = res.summary["drive"]
    assert d["segments"] == 3 and d["max_deviation"] < 0.2e-6
    for key, value in {"material.b": 0.012, "material.dc": 10e-6}.items():
        assert abs(res.parameters.loc[key, "value"] - value) < 2 * res.parameters.loc[key, "std_error"]


BAD = [
    (lambda s: s["fit"]["parameters"].update({"material.xi0": [0, 1]}), "fit.parameters.material.xi0",
     "stz model"),
    (lambda s: s["fit"]["parameters"].update({"material.friction": [0, 1]}),
     "fit.parameters.material.friction", "unknown key"),
    (lambda s: s["fit"]["parameters"].update({"material.a": [0.05, 1e-3]}), "fit.parameters.material.a",
     "low < high"),
    (lambda s: s["fit"]["parameters"].update({"material.dc": ["1 MPa", "100 um"]}),
     "fit.parameters.material.dc", "in m"),
    (lambda s: s["fit"]["parameters"].update({"material.a": [1e-3, 0.005]}), "fit.parameters.material.a",
     "outside the bounds"),
    (lambda s: s["fit"].update(method="bayes"), "fit.method", "least-squares, mcmc"),
    (lambda s: s["fit"].update(mcmc={"steps": 10, "burn": 10}), "fit.mcmc.burn", "fewer"),
    (lambda s: s.update(sweep={"pressure": [1, 2]}), "fit", "population"),
    (lambda s: s["fit"]["data"].update(mu="friction"), "fit.data.mu", "no column 'friction'"),
]


@pytest.mark.parametrize("change,key,words", BAD)
def test_bad_fit_specs_name_the_key(tmp_path, change, key, words):
    from triggering.fitting.spec import fit_from_dict
    data = pd.DataFrame({"time_s": np.arange(1, 40.0), "mu": 0.6})
    spec = fit_spec(tmp_path, data)
    change(spec)
    with pytest.raises(SpecError) as e:
        fit_from_dict(spec, "x.yaml", base=tmp_path)
    assert e.value.key == key and words in str(e.value), str(e.value)


def test_bad_records_are_refused_at_validation(tmp_path, capsys):
    """Too few rows and time that does not increase: exit 2, one line
    naming the file, the key and what was expected."""
    spec = fit_spec(tmp_path, pd.DataFrame({"time_s": np.arange(1.0, 8.0), "mu": 0.6}))
    path = tmp_path / "few.yaml"
    path.write_text(yaml.safe_dump(spec))
    assert main(["fit", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "fit.data.file: expected at least 10 rows" in err
    spec = fit_spec(tmp_path, pd.DataFrame({"time_s": [1.0, 2.0, 3.0, 2.5] + list(range(4, 30)), "mu": 0.6}))
    path.write_text(yaml.safe_dump(spec))
    assert main(["fit", str(path)]) == 2
    err = capsys.readouterr().err
    assert "fit.data.time: " in err and "row 4 (2.5 s) is not after row 3 (3 s)" in err


def test_no_convergence_is_a_clear_failure(tmp_path, capsys):
    """An evaluation budget too small to converge: exit 1 and what was reached."""
    data = synthetic(json.loads(json.dumps(STEP)), 0.2, SIGMA, seed=1)
    spec = fit_spec(tmp_path, data, max_evaluations=2)
    path = tmp_path / "tight.yaml"
    path.write_text(yaml.safe_dump(spec))
    assert main(["fit", str(path), "-o", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert "least squares did not converge from any of 1 start(s)" in err and "fit.max_evaluations" in err
    assert not (tmp_path / "o").exists()


NOTEBOOK = ROOT / "notebooks" / "fitting.ipynb"


def test_fitting_notebook_is_committed_without_outputs():
    from conftest import assert_committed_without_outputs
    assert_committed_without_outputs(NOTEBOOK)


def test_fitting_notebook_runs(tmp_path):
    """Executed as a user would, in a copy of the layout it expects
    (notebooks/ beside data/ and experiments/fitting/)."""
    import shutil

    import nbformat
    from nbclient import NotebookClient

    (tmp_path / "notebooks").mkdir()
    (tmp_path / "data").mkdir()
    for name in ("velstep3_TR2_exp013_sepiolite.txt", "LICENSE-steadystate"):
        shutil.copy(ROOT / "data" / name, tmp_path / "data" / name)
    shutil.copytree(ROOT / "experiments" / "fitting", tmp_path / "experiments" / "fitting")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = NotebookClient(nb, kernel_name="python3", timeout=600,
                            resources={"metadata": {"path": str(tmp_path / "notebooks")}})
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    assert len([o for o in outputs if "image/png" in o.get("data", {})]) == 2
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "rms: aging" in text and "forward runs in" in text


def test_readme_fit_command(tmp_path, capsys, monkeypatch):
    """README: `triggering fit experiments/fitting/sepiolite-velocity-step.yaml
    -o results/sepiolite-fit` (here into tmp_path): the shipped step fits,
    with the negative b the record needs."""
    monkeypatch.chdir(ROOT)
    readme = (ROOT / "README.md").read_text()
    assert "triggering fit experiments/fitting/sepiolite-velocity-step.yaml -o results/sepiolite-fit" in readme
    out = tmp_path / "sepiolite-fit"
    assert main(["fit", "experiments/fitting/sepiolite-velocity-step.yaml", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "least-squares fit of the rate-and-state model (aging law, 16466 rows)" in text
    p = pd.read_csv(out / "fit.csv", index_col="key")
    assert p.loc["material.b", "value"] < -3 * p.loc["material.b", "std_error"]
    assert 1e-3 < json.loads((out / "fit.json").read_text())["rms"] < 1.2e-3


def test_starts_fast_and_slow_paths_and_the_run_command(tmp_path, capsys):
    """Several starts (the spec's values, then Latin-hypercube draws) reach
    one optimum; the forward model through the loader (the slow, always
    right way) equals the typed fast one; `triggering run` on a fit spec
    and `triggering validate` on it say what it is."""
    import triggering
    from triggering.fitting.forward import Forward
    from triggering.fitting.spec import fit_from_dict

    data = synthetic(json.loads(json.dumps(STEP)), 0.2, SIGMA, seed=6)
    spec = fit_spec(tmp_path, data, starts=3, seed=4)
    res = triggering.fit(spec)
    starts = res.summary["least_squares"]["starts"]
    assert len(starts) == 3 and len({json.dumps(s["x"]) for s in starts}) == 3
    costs = [s["cost"] for s in starts if s["status"] > 0]
    assert res.summary["least_squares"]["cost"] == pytest.approx(min(costs), rel=1e-9)
    fs = fit_from_dict(spec, "<paths>", base=tmp_path)
    fast = Forward(fs)
    slow = Forward(fs, fast=False)
    assert fast.fast and not slow.fast and fast._table is not None
    values = [0.013, 0.011, 30e-6]
    assert np.max(np.abs(fast(values).mu - slow(values).mu)) < 1e-12
    path = tmp_path / "fit.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    assert main(["run", str(path)]) == 2
    assert "run it with `triggering fit" in capsys.readouterr().err
    assert main(["validate", str(path)]) == 0
    assert "valid fit of material.a, material.b, material.dc to 200 rows" in capsys.readouterr().out


def test_weights_fixed_noise_and_a_loaded_experiment(tmp_path):
    """Weight windows reach the residuals, MCMC with a fixed noise samples
    the law's parameters only, and an Experiment takes its fit block beside it."""
    import triggering
    from triggering.experiment.load import from_dict

    data = synthetic(json.loads(json.dumps(STEP)), 0.2, SIGMA, seed=9)
    spec = fit_spec(tmp_path, data, method="mcmc", mcmc={"walkers": 8, "steps": 30, "burn": 10, "noise": SIGMA},
                    weights=[{"start_time": 20, "end_time": "25 s", "weight": 4}])
    res = triggering.fit(spec)
    assert res.best.weight.value_counts().to_dict() == {1.0: 174, 4.0: 26}
    assert list(res.parameters.index) == ["material.a", "material.b", "material.dc"]
    assert res.summary["mcmc"]["noise"] == SIGMA
    block = spec.pop("fit")
    lsq = triggering.fit(from_dict(spec), block={**block, "method": "least-squares"})
    for key in TRUE:
        assert abs(res.parameters.loc[key, "median"] - lsq.parameters.loc[key, "value"]) \
            < 2 * lsq.parameters.loc[key, "std_error"]
