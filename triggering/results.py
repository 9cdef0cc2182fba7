"""The outcome of one run, and writing it to disk."""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from .experiment.spec import Experiment, to_dict

# a folder holds one run: a new one replaces the files of the "run" slot of
# the folder's manifest, and the figures `triggering report` drew of the old one
RUN_SLOT = "run"
RUN_CLEARS = (("figures", "report"),)


def output_names(trajectory: bool, events: bool, summary: bool, statistics: bool) -> list[str]:
    names = ["trajectory.parquet"] * trajectory + ["events.csv"] * events + ["summary.json"] * summary
    return names + ["statistics.parquet", "statistics.csv"] * statistics + ["spec.yaml"]


@dataclass
class RunResult:
    experiment: Experiment
    event_columns: dict                  # the catalog as numpy columns; .events is its DataFrame
    summary: dict
    trajectory_columns: dict | None = None   # numpy columns; .trajectory is their DataFrame

    @property
    def trajectory(self) -> pd.DataFrame | None:
        """The trajectory (columns of the law), or None if the spec's outputs
        leave it out; built on first use, like :attr:`events`."""
        if self.trajectory_columns is None:
            return None
        if "_trajectory" not in self.__dict__:
            import pandas as pd     # here: a run that only needs the summary never loads pandas
            self.__dict__["_trajectory"] = pd.DataFrame(self.trajectory_columns)
        return self.__dict__["_trajectory"]

    @property
    def events(self) -> pd.DataFrame:
        """One row per slip event (built on first use: sweeps that only need
        the summary never pay for the DataFrame)."""
        if "_events" not in self.__dict__:
            from .analysis.events import as_frame
            self.__dict__["_events"] = as_frame(self.event_columns)
        return self.__dict__["_events"]

    @property
    def ok(self) -> bool:
        return self.summary["status"] == "success"

    @property
    def statistics(self) -> pd.DataFrame:
        """Stick-slip statistics of this run, one row (see
        :mod:`triggering.analysis.statistics`)."""
        import pandas as pd
        from .analysis.statistics import run_statistics
        return pd.DataFrame([{"run": self.experiment.name, **run_statistics(self.events)}])

    def output_names(self) -> list[str]:
        """The files :meth:`write` writes (for checking the folder first)."""
        exp = self.experiment
        return output_names(exp.wants("trajectory"), exp.wants("events"),
                            exp.wants("summary") or exp.wants("regime"), exp.wants("statistics"))

    def write(self, outdir: str | Path) -> list[Path]:
        """Write the outputs the spec asks for, and the spec as run, into
        ``outdir`` (see :func:`triggering.outdir.publish`: staged, then
        committed whole; files the folder held that an earlier run did not
        write are left alone)."""
        import yaml

        from .outdir import publish
        from .tables import write_csv, write_parquet
        with publish(outdir, RUN_SLOT, clears=RUN_CLEARS) as st:
            # from the columns, as pandas would write their DataFrames (pandas is not loaded)
            if self.trajectory_columns is not None:
                write_parquet(self.trajectory_columns, st.file("trajectory.parquet"))
            if self.experiment.wants("events"):
                write_csv(self.event_columns, st.file("events.csv"))   # shortest repr that round-trips
            if self.experiment.wants("summary") or self.experiment.wants("regime"):
                st.file("summary.json").write_text(json.dumps(self.summary, indent=2) + "\n")
            if self.experiment.wants("statistics"):
                from .analysis.statistics import write_table
                write_table(self.statistics, st.file("statistics.parquet").with_suffix(""))
                st.file("statistics.csv")
            st.file("spec.yaml").write_text(yaml.safe_dump(to_dict(self.experiment), sort_keys=False))
        return [st.final_path(n) for n in st.names]

    def __repr__(self) -> str:
        s = self.summary
        return (f"<RunResult {s['name']!r}: {s['status']}, {s['n_events']} events, "
                f"{s['solver']['steps_accepted']} steps in {s['solver']['wall_time_s'] * 1e3:.1f} ms>")
