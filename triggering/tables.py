"""A run's tables written from their numpy columns, without pandas.

A ``triggering run`` writes its trajectory (Parquet) and event catalog
(CSV) and needs no DataFrame: importing pandas costs about a third of a
later run's second.  The files are those pandas writes: the CSV byte for
byte as ``DataFrame(columns).to_csv(path, index=False)`` (pandas formats
a float column with numpy's ``astype(str)``, the shortest text that reads
back to the same float, NaN as an empty field); the Parquet file is
pyarrow's (snappy, as ``to_parquet``), without the pandas schema metadata,
and ``pandas.read_parquet`` reads it back to the same frame
(``tests/test_first_run.py`` checks both against pandas).
"""
from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np


def write_parquet(columns: dict, path: str | Path) -> None:
    """``columns`` (name -> 1-d numpy array, of one length) as a Parquet
    file at ``path``."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_arrays([_arrow(pa, a) for a in columns.values()], names=list(columns))
    with open(path, "wb") as f:          # a file object: pyarrow resolves no file system
        pq.write_table(table, f)


def _arrow(pa, a):
    """A numpy column as the Arrow array pandas' ``to_parquet`` makes of it
    (NaN a null), from its buffer: ``pa.array`` asks pandas whether a numpy
    array is categorical, which imports it."""
    a = np.ascontiguousarray(a)
    if a.dtype.kind == "b":
        return pa.Array.from_buffers(pa.bool_(), len(a), [None, pa.py_buffer(np.packbits(a, bitorder="little"))])
    if a.dtype.kind not in "fiu":
        return pa.array(a)                # text: not in a run's tables
    nan = np.isnan(a) if a.dtype.kind == "f" else None
    valid = pa.py_buffer(np.packbits(~nan, bitorder="little")) if nan is not None and nan.any() else None
    return pa.Array.from_buffers(pa.from_numpy_dtype(a.dtype), len(a), [valid, pa.py_buffer(a)])


def csv_fields(a: np.ndarray) -> np.ndarray:
    """The column ``a`` as the text pandas writes for it in a CSV file."""
    a = np.asarray(a)
    if a.dtype.kind == "f":
        text = a.astype(str).astype(object)
        text[np.isnan(a)] = ""
        return text
    if a.dtype.kind in "iub":
        return a.astype(str).astype(object)
    return np.array(["" if v is None else str(v) for v in a.tolist()], dtype=object)


def write_csv(columns: dict, path: str | Path) -> None:
    """``columns`` (name -> 1-d numpy array, of one length) as a CSV file
    at ``path``: a header row, then one row per index, as pandas'
    ``to_csv(index=False)`` writes it (minimal quoting, ``os.linesep``)."""
    fields = [csv_fields(a) for a in columns.values()]
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f, lineterminator=os.linesep, quoting=csv.QUOTE_MINIMAL)
        w.writerow(list(columns))
        w.writerows(zip(*fields))
