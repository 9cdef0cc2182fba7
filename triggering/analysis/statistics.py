"""Stick-slip statistics of a run, and of a catalog of runs.

Per run: the number of events and, of stress drop and recurrence, the
mean, standard deviation and coefficient of variation, each with a
percentile-bootstrap confidence interval (Efron & Tibshirani, *An
Introduction to the Bootstrap*, 1993, ch. 13): the events are resampled
with replacement ``n_boot`` times.  The first event, the yield on first
loading, is left out by default: it belongs to no cycle; so is the
recurrence of the second, which runs from that yield (at 50 MPa, 240/s it
is 1.16 ms against a 0.50 ms cycle).

A catalog is a mapping of run name to its events table (or a
:class:`~triggering.results.RunResult`); its table has one row per run
and a last row, ``<all>``, pooling the events of every run.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

QUANTITIES = {"stress_drop": "stress_drop_MPa", "recurrence": "recurrence_s"}
MEASURES = ("mean", "std", "cv")


def _measures(x: np.ndarray) -> np.ndarray:
    """mean, sample std, coefficient of variation along the last axis."""
    m = x.mean(axis=-1)
    s = x.std(axis=-1, ddof=1) if x.shape[-1] > 1 else np.full(m.shape, np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.stack([m, s, s / np.abs(m)])


def run_statistics(events: pd.DataFrame, *, n_boot: int = 2000, confidence: float = 0.95,
                   skip_first: bool = True, seed: int = 0) -> dict:
    """Statistics of one events table as a flat dict (see module doc)."""
    ev = events.iloc[1:] if skip_first else events
    out = {"n_events": int(len(events)), "n_used": int(len(ev))}
    rng = np.random.default_rng(seed)
    lo_q, hi_q = 50 * (1 - confidence), 50 * (1 + confidence)
    for name, col in QUANTITIES.items():
        x = ev[col].to_numpy(dtype=float)
        if skip_first and name == "recurrence":
            x = x[1:]           # the second event's recurrence is measured from the first
        x = x[np.isfinite(x)]
        if len(x) == 0:
            for m in MEASURES:
                out[f"{name}_{m}"] = out[f"{name}_{m}_lo"] = out[f"{name}_{m}_hi"] = np.nan
            continue
        point = _measures(x)
        boot = _measures(x[rng.integers(0, len(x), size=(n_boot, len(x)))])
        for i, m in enumerate(MEASURES):
            out[f"{name}_{m}"] = float(point[i])
            b = boot[i][np.isfinite(boot[i])]
            lo, hi = (np.percentile(b, [lo_q, hi_q]) if len(b) else (np.nan, np.nan))
            out[f"{name}_{m}_lo"], out[f"{name}_{m}_hi"] = float(lo), float(hi)
    return out


def catalog_statistics(catalog: dict, **kw) -> pd.DataFrame:
    """One row per run, and a pooled row ``<all>``."""
    tables = {name: getattr(v, "events", v) for name, v in catalog.items()}
    rows = [{"run": name, **run_statistics(ev, **kw)} for name, ev in tables.items()]
    skip = kw.get("skip_first", True)
    pooled = pd.concat([ev.iloc[1:] if skip else ev for ev in tables.values()], ignore_index=True)
    rows.append({"run": "<all>", **run_statistics(pooled, **{**kw, "skip_first": False})})
    rows[-1]["n_events"] = int(sum(len(ev) for ev in tables.values()))
    return pd.DataFrame(rows)


def write_table(df: pd.DataFrame, path: str | Path) -> list[Path]:
    """``df`` as ``path``.parquet and ``path``.csv."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    pq, csv = path.with_suffix(".parquet"), path.with_suffix(".csv")
    df.to_parquet(pq, index=False)
    df.to_csv(csv, index=False)
    return [pq, csv]
