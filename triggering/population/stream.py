"""A large population's catalog written shard by shard, never whole in
memory: ``events.parquet``.

Above :data:`STREAM_ABOVE` faults a population's folder gets
``events.parquet`` instead of ``events.csv`` (docs/choices.md,
"Populations").  On Dask the shards are already on disk
(:class:`~.shards.ShardStore`); :class:`StreamedPopulation` reads them
twice, one at a time:

1. the onset times (8 B an event), the counts per status and the step
   counters, for ``summary.json``, ``rate.csv``
   (:func:`~.rate.rate_of_onsets`: the onsets are all it reads) and each
   event's rank by onset;
2. each shard's catalog columns, with ``slider`` counted from the
   population's first fault, ``event`` its rank by onset in the whole
   catalog (the in-memory catalog's row: :class:`~.run.PopulationResult`
   sorts by onset, stably, and numbers the rows) and the magnitudes, into
   one Parquet file through :class:`pyarrow.parquet.ParquetWriter`, row
   groups of at least :data:`ROW_GROUP` events (a few shards each).

The rows are in fault order, not by onset: sorting 1e7 rows by onset needs
them all at once.  ``pandas.read_parquet(path).sort_values("event")`` (or
``columns=[...]`` for a part, or a pyarrow dataset filter) gives the
in-memory catalog, to the bit.  The file is written into the run folder's
staging area and committed with the other outputs
(:func:`triggering.outdir.publish`): an interrupted merge leaves the
previous result, and the same command merges again from the shards, which
it does not recompute.
"""
from __future__ import annotations

import math
from collections import Counter

import numpy as np

STREAM_ABOVE = 1_000_000     # faults: above, events.parquet written shard by shard (the default size cap)
ROW_GROUP = 65_536           # events a Parquet row group holds at least (but the last): ~16 MB buffered

# what pass 1 reads of each shard
_COUNTS = ("n_events", "status", "stats", "kernel_wall_time_s", "cpu_time_s")


def streams(size: int, stream_above: int | None = None) -> bool:
    """Whether a population of ``size`` faults writes events.parquet."""
    return size > (STREAM_ABOVE if stream_above is None else stream_above)


class StreamedPopulation:
    """A sharded population's outcome read from its shards: ``summary``,
    ``rate`` and :meth:`write` as :class:`~.run.PopulationResult`'s, with
    events.parquet for events.csv.  Holds the onset times (8 B an event;
    while writing, each event's rank too, and the sort's order), nothing
    else per event or fault."""

    OUTPUT_NAMES = ("events.parquet", "rate.csv", "summary.json", "spec.yaml")

    def __init__(self, exp, schedule, store, bounds):
        from ..solvers.base import SUCCESS
        self.experiment, self.schedule, self.store, self.bounds = exp, schedule, store, bounds
        onsets, failed = [], Counter()
        n_events = with_events = size = 0
        stats = 0
        kernel_wall = cpu = 0.0      # summed in shard order, as merge() sums them
        for lo, hi in bounds:
            p = store.read(lo, hi, ("ev:onset_time_s", *_COUNTS))
            if "ev:onset_time_s" in p:
                onsets.append(p["ev:onset_time_s"])
            n_events += int(p["n_events"].sum())
            with_events += int(np.count_nonzero(p["n_events"]))
            size += len(p["status"])
            bad = p["status"][p["status"] != SUCCESS]
            failed.update(int(s) for s in bad)
            stats = stats + p["stats"]
            kernel_wall += float(p["kernel_wall_time_s"])
            cpu += float(p["cpu_time_s"])
        self.onsets = np.concatenate(onsets) if onsets else np.zeros(0)
        self.size, self.n_events, self.faults_with_events, self.failed = size, n_events, with_events, failed
        self.timing = {"wall_time_s": math.nan, "kernel_wall_time_s": kernel_wall,
                       "tasks_cpu_time_s": cpu, "steps_accepted": int(stats[0]),
                       "steps_rejected": int(stats[1])}

    @property
    def rate(self):
        from .rate import rate_of_onsets
        return rate_of_onsets(self.experiment, self.schedule, self.onsets)

    @property
    def summary(self) -> dict:
        from .run import population_summary
        return population_summary(self.experiment, self.schedule, self.size, self.n_events,
                                  self.faults_with_events, dict(self.failed), self.timing)

    def write_events(self, path) -> int:
        """events.parquet at ``path``, shard by shard; returns the events
        written."""
        from .magnitude import patch_radii

        def parts():
            for lo, hi in self.bounds:
                part = self.store.read(lo, hi, prefix="ev:")
                if part:              # a shard without events has no columns
                    yield lo, {k[3:]: v for k, v in part.items()}
        return write_catalog(path, parts(), onset_ranks(self.onsets), patch_radii(self.experiment.population))

    def write(self, outdir) -> list:
        """events.parquet, rate.csv, summary.json and spec.yaml into
        ``outdir``, staged and committed whole
        (:func:`triggering.outdir.publish`)."""
        import json

        import yaml

        from ..experiment.spec import to_dict
        from ..outdir import publish
        from ..results import RUN_CLEARS, RUN_SLOT
        with publish(outdir, RUN_SLOT, clears=RUN_CLEARS) as st:
            self.write_events(st.file("events.parquet"))
            self.rate.to_csv(st.file("rate.csv"), index=False)
            st.file("summary.json").write_text(json.dumps(self.summary, indent=2) + "\n")
            st.file("spec.yaml").write_text(yaml.safe_dump(to_dict(self.experiment), sort_keys=False))
        return [st.final_path(n) for n in st.names]


def onset_ranks(onsets) -> np.ndarray:
    """Each event's row in the catalog sorted by onset (stably: ties in
    fault order, as the in-memory catalog sorts), the events given in
    fault order."""
    order = np.argsort(onsets, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return rank


def write_catalog(path, parts, rank, radii) -> int:
    """events.parquet at ``path`` from ``parts``: (first fault, catalog
    columns with ``slider`` counted from it) in fault order, one at a
    time; ``event`` becomes the rank by onset (``rank``, fault order) and,
    with patch ``radii`` (one a fault, or None), the magnitudes are added
    as :func:`~.magnitude.with_magnitudes` adds them.  Returns the events
    written."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from .magnitude import moment_magnitude, seismic_moment
    writer, buf, n_buf, start = None, [], 0, 0
    try:
        for lo, cols in parts:
            cols = dict(cols)
            cols["slider"] = cols["slider"] + lo
            m = len(cols["slider"])
            cols["event"] = rank[start:start + m]
            start += m
            if radii is not None:
                r = radii[cols["slider"]]
                m0 = seismic_moment(np.asarray(cols["stress_drop_MPa"], dtype=float) * 1e6, r)
                cols.update(patch_radius_m=r, seismic_moment_N_m=m0, magnitude=moment_magnitude(m0))
            table = pa.table(cols)
            if writer is None:
                writer = pq.ParquetWriter(path, table.schema)
            buf.append(table)
            n_buf += m
            if n_buf >= ROW_GROUP:
                writer.write_table(pa.concat_tables(buf), row_group_size=n_buf)
                buf, n_buf = [], 0
        if writer is None:            # no events at all: a file without columns
            pq.write_table(pa.table({}), path)
        elif buf:
            writer.write_table(pa.concat_tables(buf), row_group_size=n_buf)
    finally:
        if writer is not None:
            writer.close()
    return start
