"""Catalog statistics (triggering.analysis.catalog) on synthetic catalogs
drawn from the laws they estimate, and against hand-computed values."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from triggering.analysis import b_value, omori_fit, rate_change, rate_table, read_catalog
from triggering.analysis.catalog import CatalogError, garwood_interval

DAY = 86400.0


def omori_sequence(rng, p, c, k, S, T):
    """Onsets of a Poisson process of rate k / (t + c)^p on [S, T] by
    inverting its cumulative count: (t + c)^(1-p) is uniform between its
    values at S and T (p != 1)."""
    q = 1 - p
    n = rng.poisson(k * ((T + c) ** q - (S + c) ** q) / q)
    u = rng.random(n)
    return np.sort(((S + c) ** q + u * ((T + c) ** q - (S + c) ** q)) ** (1 / q) - c)


TRUE = dict(p=1.15, c=300.0, k=1000.0)


def test_omori_recovers_a_large_sequence_within_two_se():
    rng = np.random.default_rng(7)
    t = omori_sequence(rng, **TRUE, S=0.0, T=60 * DAY)
    f = omori_fit(t, 0.0, 60 * DAY)
    assert f.n == len(t) > 1000
    for name in ("p", "c", "k"):
        assert abs(getattr(f, name) - TRUE[name]) < 2 * getattr(f, f"{name}_se"), (name, f)
    assert f.p_se < 0.02          # a real constraint, not a wide interval


def test_omori_at_p_1():
    """p = 1 exactly (the integral's log form; drawn as (t + c) = (S + c)
    ((T + c)/(S + c))^u) and the fit's p near 1 (its series branch)."""
    rng = np.random.default_rng(2)
    S, T, c, k = 10.0, 20 * DAY, 120.0, 150.0
    n = rng.poisson(k * math.log((T + c) / (S + c)))
    t = np.sort((S + c) * ((T + c) / (S + c)) ** rng.random(n) - c)
    f = omori_fit(t, S, T)
    for name, v in (("p", 1.0), ("c", c), ("k", k)):
        assert abs(getattr(f, name) - v) < 2 * getattr(f, f"{name}_se"), (name, f)
    from triggering.analysis.catalog import _omori_integral
    a, b = math.log(S + c), math.log(T + c)
    for p in (1.0, 1 + 1e-12, 1 - 1e-9, 1 + 1e-4, 0.7):
        q = 1 - p        # near 1: its series (b - a)(1 + q (a + b)/2 + q^2 (a^2 + ab + b^2)/6 + ...)
        exact = ((b - a) * (1 + q * (a + b) / 2 + q * q * (a * a + a * b + b * b) / 6) if abs(q) < 1e-6
                 else (math.exp(q * b) - math.exp(q * a)) / q)
        assert _omori_integral(c, p, S, T) == pytest.approx(exact, rel=1e-12), p


def test_omori_standard_errors_cover():
    """Over 150 sequences (~600 events each, fit from t = 60 s), the true
    value lies within 1.96 standard errors in 88-99 % of them (95 % if the
    errors are right: 1.96 too small or too large errors by 30 % fall out)."""
    rng = np.random.default_rng(11)
    hits = np.zeros(3)
    n = 150
    for _ in range(n):
        t = omori_sequence(rng, p=1.15, c=300.0, k=150.0, S=60.0, T=30 * DAY)
        f = omori_fit(t, 60.0, 30 * DAY)
        hits += [abs(f.p - 1.15) < 1.96 * f.p_se, abs(f.c - 300) < 1.96 * f.c_se,
                 abs(f.k - 150) < 1.96 * f.k_se]
    cover = hits / n
    assert np.all((cover > 0.88) & (cover < 0.99)), cover


def test_b_value_recovery_and_coverage():
    """Gutenberg-Richter magnitudes (b = 1) binned to 0.1 above M_c = 2:
    Aki-Utsu b within its Shi-Bolt error as often as it should be."""
    rng = np.random.default_rng(5)
    hits, n = 0, 200
    for _ in range(n):
        m = np.round(1.95 + rng.exponential(math.log10(math.e), 400), 1)
        b = b_value(m, 2.0, 0.1)
        hits += abs(b.b - 1.0) < 1.96 * b.b_se
    assert 0.9 < hits / n < 0.99, hits / n
    assert b.n == 400 and 0.03 < b.b_se < 0.07


def test_rate_change_beta_and_exact_test_by_hand():
    """10 events in 10 days, then 30 in 10 days: n = 40, T_a/T = 1/2, beta =
    (30 - 20) / sqrt(40 / 4) = sqrt(10); the exact test's two-sided p is
    twice the binomial(40, 1/2) tail from 30."""
    t = np.r_[np.linspace(0.5, 9.5, 10), np.linspace(10.2, 19.8, 30)] * DAY
    rc = rate_change(t, 10 * DAY, 0.0, 20 * DAY)
    assert (rc.n_before, rc.n_after) == (10, 30)
    assert rc.beta == pytest.approx(math.sqrt(10), rel=1e-12)
    tail = sum(math.comb(40, j) for j in range(30, 41)) / 2 ** 40
    assert rc.p_increase == pytest.approx(tail, rel=1e-9)
    assert rc.p_value == pytest.approx(2 * tail, rel=1e-9)
    assert rc.rate_ratio == pytest.approx(3.0)
    same = rate_change(np.linspace(0, 20, 41) * DAY, 10 * DAY, 0.0, 20.0001 * DAY)
    assert abs(same.beta) < 0.2 and same.p_value > 0.8


def test_rate_table_garwood():
    """Garwood's 95 % intervals: n = 0 -> [0, 3.6889], n = 10 -> [4.7954,
    18.3904] (the tabulated exact values)."""
    lo, hi = garwood_interval([0, 10])
    np.testing.assert_allclose(lo, [0.0, 4.795389], rtol=1e-6)
    np.testing.assert_allclose(hi, [3.688879, 18.390356], rtol=1e-6)
    t = np.r_[np.full(10, 1.5), np.full(0, 0), [7.0]]
    tab = rate_table(pd.DataFrame({"onset_time_s": t}), bins=[1.0, 2.0, 4.0, 8.0])
    assert tab["count"].tolist() == [10, 0, 1]
    np.testing.assert_allclose(tab.rate_per_s, [10.0, 0.0, 0.25])
    np.testing.assert_allclose(tab.rate_ci_high[1], 3.688879 / 2, rtol=1e-6)
    logt = rate_table(np.geomspace(1, 1000, 100), bins=3, log=True, t_start=1.0, t_end=1000.0)
    np.testing.assert_allclose(logt.bin_end_s, [10.0, 100.0, 1000.0])
    with pytest.raises(CatalogError, match="t_start > 0"):
        rate_table(t, bins=3, log=True, t_start=0.0)


def test_read_catalog_csv_and_quakeml(tmp_path):
    from obspy import UTCDateTime
    from obspy.core.event import Catalog, Event, Magnitude, Origin
    times = ["2020-01-01T00:00:10Z", "2020-01-01T01:00:00Z", "2020-01-02T00:00:00Z"]
    pd.DataFrame({"time": times, "mag": [2.1, 3.4, 2.8]}).to_csv(tmp_path / "c.csv", index=False)
    c = read_catalog(tmp_path / "c.csv", origin="2020-01-01T00:00:00Z")
    assert c.onset_time_s.tolist() == [10.0, 3600.0, 86400.0] and c.magnitude.tolist() == [2.1, 3.4, 2.8]
    cat = Catalog([Event(origins=[Origin(time=UTCDateTime(s), latitude=35.0, longitude=139.0, depth=1e4)],
                         magnitudes=[Magnitude(mag=m)]) for s, m in zip(times[::-1], [2.8, 3.4, 2.1])])
    cat.write(str(tmp_path / "c.xml"), format="QUAKEML")
    q = read_catalog(tmp_path / "c.xml")
    assert q.onset_time_s.tolist() == [0.0, 3590.0, 86390.0] and q.magnitude.tolist() == [2.1, 3.4, 2.8]
    assert q.depth_km.tolist() == [10.0] * 3
    with pytest.raises(CatalogError, match="onset_time_s"):
        pd.DataFrame({"when": [1]}).to_csv(tmp_path / "bad.csv", index=False)
        read_catalog(tmp_path / "bad.csv")


def test_cli_stats_catalog(tmp_path, capsys):
    """`triggering stats --catalog` on a background of 2 a day with an Omori
    sequence from day 30 (the README's command)."""
    from triggering.cli import main
    rng = np.random.default_rng(3)
    t = np.sort(np.r_[rng.uniform(0, 60 * DAY, 120), 30 * DAY + omori_sequence(rng, 1.1, 600.0, 60.0, 0, 30 * DAY)])
    m = np.round(1.95 + rng.exponential(math.log10(math.e), len(t)), 1)
    pd.DataFrame({"onset_time_s": t, "magnitude": m}).to_csv(tmp_path / "cat.csv", index=False)
    assert main(["stats", "--catalog", str(tmp_path / "cat.csv"), "--split", "30 d", "--omori",
                 "--completeness", "2", "--bin-width", "0.1"]) == 0
    out = capsys.readouterr().out
    assert "rate change at t = 2.592e+06 s" in out and "beta = " in out
    assert "Omori-Utsu over" in out and "b-value of the" in out
    assert main(["stats", "--catalog", str(tmp_path / "cat.csv"), "--split", "30 d", "--bins", "5",
                 "--log-bins"]) == 0
    out = capsys.readouterr().out
    assert "rate in 5 geometric bins" in out and "rate_ci_high" in out and len(out.splitlines()) == 9   # + rate change, header, 5 bins
    assert main(["stats", "--catalog", str(tmp_path / "nope.csv")]) == 2
    assert "no such file" in capsys.readouterr().err
    pd.DataFrame({"time": ["yesterday"]}).to_csv(tmp_path / "bad.csv", index=False)
    for argv, why in ((["--catalog", str(tmp_path / "cat.csv"), "--split", "soon"], "--split: expected a time"),
                      (["--catalog", str(tmp_path / "cat.csv"), "--split", "90 d"], "inside the catalog's span"),
                      (["--catalog", str(tmp_path / "bad.csv")], "not ISO 8601")):
        assert main(["stats", *argv]) == 2
        err = capsys.readouterr().err
        assert why in err and err.count("\n") == 1, err
