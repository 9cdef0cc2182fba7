"""The outcome of one run, and writing it to disk."""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from .experiment.spec import Experiment, to_dict

OUTPUT_FILES = ("trajectory.parquet", "events.csv", "summary.json", "spec.yaml",
                "statistics.parquet", "statistics.csv")


def _clear_figures(outdir: Path) -> None:
    """Figures of `triggering report` describe the previous run: remove them."""
    import shutil
    shutil.rmtree(outdir / "figures", ignore_errors=True)


@dataclass
class RunResult:
    experiment: Experiment
    event_columns: dict                  # the catalog as numpy columns; .events is its DataFrame
    summary: dict
    trajectory: pd.DataFrame | None = None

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

    def write(self, outdir: str | Path) -> list[Path]:
        """Write the outputs the spec asks for, and the spec as run."""
        import yaml

        outdir = Path(outdir)
        outdir.mkdir(parents=True, exist_ok=True)
        # a folder holds one run: outputs of an earlier run that this one
        # does not write would sit beside a spec.yaml they don't belong to
        for stale in OUTPUT_FILES:
            (outdir / stale).unlink(missing_ok=True)
        _clear_figures(outdir)
        written = []
        if self.trajectory is not None:
            p = outdir / "trajectory.parquet"
            self.trajectory.to_parquet(p, index=False)
            written.append(p)
        if self.experiment.wants("events"):
            p = outdir / "events.csv"
            self.events.to_csv(p, index=False)      # shortest repr that round-trips
            written.append(p)
        if self.experiment.wants("summary") or self.experiment.wants("regime"):
            p = outdir / "summary.json"
            p.write_text(json.dumps(self.summary, indent=2) + "\n")
            written.append(p)
        if self.experiment.wants("statistics"):
            from .analysis.statistics import write_table
            written += write_table(self.statistics, outdir / "statistics")
        p = outdir / "spec.yaml"
        p.write_text(yaml.safe_dump(to_dict(self.experiment), sort_keys=False))
        written.append(p)
        return written

    def __repr__(self) -> str:
        s = self.summary
        return (f"<RunResult {s['name']!r}: {s['status']}, {s['n_events']} events, "
                f"{s['solver']['steps_accepted']} steps in {s['solver']['wall_time_s'] * 1e3:.1f} ms>")
