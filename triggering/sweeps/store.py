"""Where a sweep's results live: one Parquet part per finished batch.

``OUTDIR/points/part-*.parquet`` is the journal: every batch of finished
points is written there the moment it comes back, atomically (a temporary
file renamed into place), so a sweep killed at any instant leaves only
whole parts.  A rerun reads the journal and runs only the points whose
content key (a hash of the point's full spec) has no row yet; rows whose
key belongs to no point of the current sweep are ignored.
``OUTDIR/sweep.parquet`` is the table of the current sweep, one row per
point in sweep order, rewritten at the end of every run.
"""
from __future__ import annotations

import os
import time
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq


class Store:
    def __init__(self, outdir: str | Path):
        self.outdir = Path(outdir)
        self.parts = self.outdir / "points"
        self.parts.mkdir(parents=True, exist_ok=True)
        self._n = 0

    def finished(self) -> pd.DataFrame:
        """Every row in the journal, the newest row of each point key."""
        files = sorted(self.parts.glob("part-*.parquet"))
        if not files:
            return pd.DataFrame()
        rows = pd.concat([pq.read_table(f).to_pandas() for f in files], ignore_index=True)
        return rows.drop_duplicates("key", keep="last")

    def write(self, rows: list[dict]) -> Path:
        """Journal the rows of one batch; returns the part written."""
        self._n += 1
        name = f"part-{time.time_ns():020d}-{os.getpid()}-{self._n:06d}.parquet"
        tmp = self.parts / (name + ".tmp")
        # every column of any row: from_pylist takes the columns of the first row only, and
        # a failed point's row (status, message) first would drop the others' results
        columns = list(dict.fromkeys(k for r in rows for k in r))
        pq.write_table(pa.Table.from_pylist([{k: r.get(k) for k in columns} for r in rows]), tmp)
        os.replace(tmp, self.parts / name)
        return self.parts / name

    def table(self, keys: list[str]) -> pd.DataFrame:
        """The rows of these point keys, in their order (missing ones left out)."""
        done = self.finished()
        if done.empty:
            return done
        order = {k: i for i, k in enumerate(keys)}
        done = done[done["key"].isin(order)].copy()
        done["point"] = done["key"].map(order)
        return done.sort_values("point").reset_index(drop=True)

    def write_table(self, table: pd.DataFrame) -> Path:
        path = self.outdir / "sweep.parquet"
        tmp = path.with_suffix(".parquet.tmp")
        table.to_parquet(tmp, index=False)
        os.replace(tmp, path)
        return path
