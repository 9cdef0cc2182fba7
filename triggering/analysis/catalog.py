"""Statistics of earthquake catalogs: any table with an ``onset_time_s``
column (a run's events, a population's, one read by :func:`read_catalog`
from CSV or QuakeML).

* :func:`rate_change`: the rate before and after a time, its significance
  by the beta statistic (Matthews & Reasenberg, PAGEOPH 126, 357, 1988)
  and by the exact conditional Poisson test (given the total count, the
  count after is binomial under an unchanged rate: Przyborowski &
  Wilenski, Biometrika 31, 313, 1940).
* :func:`omori_fit`: the Omori-Utsu rate k / (t + c)^p by maximum
  likelihood (Ogata, J. Phys. Earth 31, 115, 1983), standard errors from
  the inverse of the expected Fisher information (Ogata's eq. for J).
* :func:`b_value`: Aki (1965)'s maximum-likelihood b with Utsu's (1966)
  correction for binned magnitudes and Shi & Bolt (1982)'s standard error.
* :func:`rate_table`: counts and rates in time bins (linear or
  logarithmic) with exact Poisson (Garwood 1936) intervals.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

__all__ = ["CatalogError", "read_catalog", "rate_change", "RateChange", "omori_fit", "OmoriFit",
           "b_value", "BValue", "rate_table", "garwood_interval"]


class CatalogError(ValueError):
    """A catalog that cannot be read or used: which file or argument, and why."""


# --- reading --------------------------------------------------------------

def read_catalog(path: str | Path, *, origin: str | None = None):
    """A catalog as a DataFrame with ``onset_time_s`` (seconds after
    ``origin``, an ISO time; default: the first event), ``magnitude`` where
    known and, for absolute times, ``time`` (UTC).

    CSV: a column ``onset_time_s`` (taken as is; ``origin`` must then be
    left out) or ``time`` (ISO times), and optionally ``magnitude`` (or
    ``mag``).  QuakeML (``.xml``, ``.quakeml``): through ObsPy, each
    event's preferred origin and magnitude."""
    import pandas as pd

    path = Path(path)
    if not path.is_file():
        raise CatalogError(f"{path}: no such file (expected a catalog: CSV or QuakeML)")
    if path.suffix.lower() in (".xml", ".quakeml", ".qml"):
        df = _read_quakeml(path)
    else:
        try:
            df = pd.read_csv(path)
        except Exception as exc:      # pandas' parser errors have no common base
            raise CatalogError(f"{path}: cannot read it as CSV: {' '.join(str(exc).split())}") from None
        if "mag" in df.columns and "magnitude" not in df.columns:
            df = df.rename(columns={"mag": "magnitude"})
    if "onset_time_s" in df.columns:
        if origin is not None:
            raise CatalogError(f"{path}: its onset_time_s are relative already; an origin applies to "
                               "absolute times (a 'time' column)")
        df = df.sort_values("onset_time_s", kind="stable").reset_index(drop=True)
        return df
    if "time" not in df.columns:
        raise CatalogError(f"{path}: expected a column onset_time_s (s) or time (ISO times), got "
                           f"{', '.join(map(str, df.columns)) or 'none'}")
    try:
        time = pd.to_datetime(df["time"], utc=True, format="ISO8601")
        t0 = pd.Timestamp(origin, tz="UTC") if origin is not None else time.min()
    except (ValueError, TypeError) as exc:       # pandas' message runs over lines: its first
        raise CatalogError(f"{path}: times not ISO 8601: {str(exc).splitlines()[0]}") from None
    df = df.assign(time=time, onset_time_s=(time - t0).dt.total_seconds())
    return df.sort_values("onset_time_s", kind="stable").reset_index(drop=True)


def _read_quakeml(path: Path):
    import pandas as pd
    from obspy import read_events

    try:
        cat = read_events(str(path))
    except Exception as exc:           # ObsPy raises many types on foreign files
        raise CatalogError(f"{path}: ObsPy cannot read it as QuakeML: {' '.join(str(exc).split())}") from None
    rows = []
    for ev in cat:
        o = ev.preferred_origin() or (ev.origins[0] if ev.origins else None)
        if o is None:
            continue
        m = ev.preferred_magnitude() or (ev.magnitudes[0] if ev.magnitudes else None)
        rows.append({"time": o.time.isoformat() + "Z", "magnitude": m.mag if m is not None else np.nan,
                     "latitude": o.latitude, "longitude": o.longitude,
                     "depth_km": o.depth / 1e3 if o.depth is not None else np.nan})
    if not rows:
        raise CatalogError(f"{path}: no event with an origin")
    return pd.DataFrame(rows)


def _times(onset_times_s) -> np.ndarray:
    t = np.asarray(getattr(onset_times_s, "onset_time_s", onset_times_s), dtype=float)
    if t.ndim != 1 or not np.all(np.isfinite(t)):
        raise CatalogError("expected a 1-d array of finite onset times (s)")
    return np.sort(t)


# --- rate change ------------------------------------------------------------

@dataclass(frozen=True)
class RateChange:
    n_before: int
    n_after: int
    duration_before_s: float
    duration_after_s: float
    rate_before_per_s: float
    rate_after_per_s: float
    rate_ratio: float
    beta: float                  # Matthews & Reasenberg (1988)
    p_value: float               # two-sided, exact conditional Poisson test
    p_increase: float            # one-sided: the rate after is higher

    def as_dict(self) -> dict:
        return asdict(self)


def rate_change(onset_times_s, t_split: float, t_start: float | None = None,
                t_end: float | None = None) -> RateChange:
    """The rate in [t_start, t_split) against [t_split, t_end) (default:
    the first and last onsets).

    beta = (n_a - n T_a/T) / sqrt(n (T_a/T)(1 - T_a/T)), n = n_b + n_a
    events in T = T_b + T_a (Matthews & Reasenberg 1988): the standardised
    excess of the count after; |beta| > 2 is the usual threshold.  The
    exact test: under an unchanged rate, n_a given n is binomial (n, T_a/T)."""
    from scipy.stats import binomtest
    t = _times(onset_times_s)
    t_start = float(t[0]) if t_start is None else float(t_start)
    t_end = float(np.nextafter(t[-1], np.inf)) if t_end is None else float(t_end)
    if not t_start < t_split < t_end:
        raise CatalogError(f"expected the split time inside the catalog's span ({t_start:.6g} s to "
                           f"{t_end:.6g} s), got {t_split:.6g} s")
    n_b = int(np.count_nonzero((t >= t_start) & (t < t_split)))
    n_a = int(np.count_nonzero((t >= t_split) & (t < t_end)))
    T_b, T_a = t_split - t_start, t_end - t_split
    n, q = n_b + n_a, T_a / (T_b + T_a)
    beta = (n_a - n * q) / math.sqrt(n * q * (1 - q)) if n else math.nan
    p2 = binomtest(n_a, n, q).pvalue if n else 1.0
    p_up = binomtest(n_a, n, q, alternative="greater").pvalue if n else 1.0
    rb, ra = n_b / T_b, n_a / T_a
    return RateChange(n_b, n_a, T_b, T_a, rb, ra, ra / rb if rb > 0 else math.inf, beta, p2, p_up)


# --- Omori-Utsu ---------------------------------------------------------------

@dataclass(frozen=True)
class OmoriFit:
    """k / (t + c)^p (events per s; t and c in s) fitted to ``n`` events in
    [t_start, t_end], with standard errors."""
    p: float
    c: float
    k: float
    p_se: float
    c_se: float
    k_se: float
    n: int
    t_start: float
    t_end: float
    log_likelihood: float

    def rate(self, t):
        return self.k / (np.asarray(t, dtype=float) + self.c) ** self.p

    def as_dict(self) -> dict:
        return asdict(self)


def _omori_integral(c: float, p: float, S: float, T: float) -> float:
    """int_S^T (t + c)^-p dt = e^{qa} expm1(q (b - a)) / q, q = 1 - p, a, b =
    ln(S + c), ln(T + c): without cancellation near p = 1 (b - a at p = 1)."""
    a, b = math.log(S + c), math.log(T + c)
    q = 1.0 - p
    if q == 0.0:
        return b - a
    return math.exp(q * a) * math.expm1(q * (b - a)) / q


def _profile_nll(p: float, c: float, t: np.ndarray, S: float, T: float) -> float:
    """-ln L with k at its maximum for (p, c): k = n / int (t + c)^-p."""
    n = len(t)
    A = _omori_integral(c, p, S, T)
    return -(n * math.log(n / A) - n - p * float(np.sum(np.log(t + c))))


def omori_fit(onset_times_s, t_start: float, t_end: float) -> OmoriFit:
    """Maximum-likelihood Omori-Utsu parameters (Ogata 1983) of the onsets
    in [t_start, t_end] (times after the main shock or step, s).

    ln L = n ln k - p sum ln(t_i + c) - k int_S^T (t + c)^-p dt; k is
    profiled out (k = n / int), (p, ln c) maximised by Nelder-Mead from a
    grid of starts.  Standard errors: the square roots of the diagonal of
    J^-1, J_ij = int_S^T (d lambda/d theta_i)(d lambda/d theta_j)/lambda dt
    (Ogata 1983), integrated in ln(t + c)."""
    from scipy.optimize import minimize
    t = _times(onset_times_s)
    S, T = float(t_start), float(t_end)
    if not 0 <= S < T:
        raise CatalogError(f"expected 0 <= t_start < t_end, got {S:g}, {T:g}")
    t = t[(t >= S) & (t <= T)]
    if len(t) < 10:
        raise CatalogError(f"expected at least 10 onsets in [{S:g}, {T:g}] s to fit Omori's law, "
                           f"got {len(t)}")
    span = T - S

    def f(x):
        p, lc = x
        if not (0.05 < p < 5.0 and -40 < lc < math.log(10 * T + 1)):
            return math.inf
        return _profile_nll(p, math.exp(lc), t, S, T)

    # a coarse grid first (the likelihood can have a second, shallow maximum at large c)
    grid = [(p0, math.log(c0)) for p0 in np.linspace(0.3, 2.5, 12)
            for c0 in span * np.geomspace(1e-7, 1.0, 15)]
    start = min(grid, key=f)
    best = minimize(f, list(start), method="Nelder-Mead",
                    options={"xatol": 1e-8, "fatol": 1e-10, "maxiter": 20000})
    if not best.success:
        raise CatalogError(f"the Omori-Utsu fit did not converge: {best.message}")
    p, c = float(best.x[0]), float(math.exp(best.x[1]))
    k = len(t) / _omori_integral(c, p, S, T)
    cov = np.linalg.inv(_omori_fisher(p, c, k, S, T))
    p_se, c_se, k_se = np.sqrt(np.diag(cov))
    return OmoriFit(p, c, k, float(p_se), float(c_se), float(k_se), len(t), S, T, -float(best.fun))


def _omori_fisher(p: float, c: float, k: float, S: float, T: float) -> np.ndarray:
    """Ogata's J for theta = (p, c, k) of lambda = k (t + c)^-p: with
    w = ln(t + c), d lambda / lambda = (-w, -p e^-w, 1/k) d theta and
    dt = e^w dw."""
    from scipy.integrate import quad

    def integral(g):
        return quad(lambda w: k * math.exp((1 - p) * w) * g(w), math.log(S + c), math.log(T + c),
                    epsabs=0, epsrel=1e-11, limit=200)[0]

    d = (lambda w: -w, lambda w: -p * math.exp(-w), lambda w: 1.0 / k)
    J = np.empty((3, 3))
    for i in range(3):
        for j in range(i, 3):
            J[i, j] = J[j, i] = integral(lambda w, i=i, j=j: d[i](w) * d[j](w))
    return J


# --- b-value -----------------------------------------------------------------

@dataclass(frozen=True)
class BValue:
    b: float
    b_se: float
    n: int
    completeness: float
    bin_width: float

    def as_dict(self) -> dict:
        return asdict(self)


def b_value(magnitudes, completeness: float, bin_width: float = 0.0) -> BValue:
    """Gutenberg-Richter b of the magnitudes >= ``completeness``:
    b = log10(e) / (mean(M) - (M_c - dM/2)) (Aki 1965; the dM/2 for
    magnitudes binned to ``bin_width`` dM: Utsu 1966), and its standard
    error 2.30 b^2 sqrt(sum (M_i - mean)^2 / (n (n - 1))) (Shi & Bolt 1982)."""
    m = np.asarray(magnitudes, dtype=float)
    m = m[np.isfinite(m) & (m >= completeness - 1e-9 * max(1.0, abs(completeness)))]
    n = len(m)
    if n < 2:
        raise CatalogError(f"expected at least 2 magnitudes >= {completeness:g}, got {n}")
    mean = float(m.mean())
    b = math.log10(math.e) / (mean - (completeness - 0.5 * bin_width))
    se = math.log(10) * b * b * math.sqrt(float(np.sum((m - mean) ** 2)) / (n * (n - 1)))
    return BValue(b, se, n, completeness, bin_width)


# --- rate table --------------------------------------------------------------

def garwood_interval(count, confidence: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
    """The exact (central) Poisson interval of a count n (Garwood 1936):
    chi2(alpha/2; 2n)/2 to chi2(1 - alpha/2; 2n + 2)/2, 0 below for n = 0."""
    from scipy.stats import chi2
    n = np.asarray(count, dtype=float)
    alpha = 1.0 - confidence
    lo = np.where(n > 0, 0.5 * chi2.ppf(alpha / 2, 2 * np.maximum(n, 1)), 0.0)
    hi = 0.5 * chi2.ppf(1 - alpha / 2, 2 * n + 2)
    return lo, hi


def rate_table(catalog, *, bins=50, t_start: float | None = None, t_end: float | None = None,
               log: bool = False, confidence: float = 0.95):
    """Counts and rates in time bins: ``bin_start_s, bin_end_s, count,
    rate_per_s, rate_ci_low, rate_ci_high`` (Garwood intervals of the
    count over the bin width).  ``catalog``: a DataFrame with
    ``onset_time_s`` or the onset times; ``bins``: a number of bins over
    [t_start, t_end] (default: the first and last onsets; ``log``:
    geometric, which needs t_start > 0) or the bin edges themselves."""
    import pandas as pd
    t = _times(catalog)
    if np.ndim(bins) == 0:
        nb = int(bins)
        if nb < 1:
            raise CatalogError(f"expected at least one bin, got {bins!r}")
        if not len(t) and (t_start is None or t_end is None):
            raise CatalogError("an empty catalog needs t_start and t_end for its bins")
        lo = float(t[0]) if t_start is None else float(t_start)
        hi = float(np.nextafter(t[-1], np.inf)) if t_end is None else float(t_end)
        if log and not lo > 0:
            raise CatalogError(f"logarithmic bins need t_start > 0, got {lo:g}")
        if not hi > lo:
            raise CatalogError(f"expected t_end > t_start, got {lo:g}, {hi:g}")
        edges = np.geomspace(lo, hi, nb + 1) if log else np.linspace(lo, hi, nb + 1)
    else:
        edges = np.asarray(bins, dtype=float)
        if edges.ndim != 1 or len(edges) < 2 or not np.all(np.diff(edges) > 0):
            raise CatalogError("expected bin edges increasing, at least two")
    count = np.histogram(t, edges)[0]
    width = np.diff(edges)
    lo_n, hi_n = garwood_interval(count, confidence)
    return pd.DataFrame({"bin_start_s": edges[:-1], "bin_end_s": edges[1:], "count": count,
                         "rate_per_s": count / width, "rate_ci_low": lo_n / width,
                         "rate_ci_high": hi_n / width})
