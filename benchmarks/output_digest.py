"""A digest of the outputs of shipped experiments: run before and after a
change that must not change results, and compare (bit for bit).

Hashes, per experiment, the bytes (dtype, shape, values) of every column of
the event catalog and of the trajectory, and the summary as JSON without its
wall times.  The spec given as a path and, for the velocity step with
``solver.method: dop853`` (the fixed-cost benchmark's spec), as a dict.

    python benchmarks/output_digest.py > before.txt
    ... change ...
    python benchmarks/output_digest.py > after.txt && diff before.txt after.txt
"""
from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import triggering  # noqa: E402
from triggering.experiment.load import read_yaml  # noqa: E402

SPECS = sorted((ROOT / "experiments" / "rate-and-state").glob("*.yaml")) + [
    ROOT / "experiments" / "paper" / "fig3-frictional-60MPa.yaml"]


def _columns(h, cols: dict | None) -> None:
    if cols is None:
        h.update(b"none")
        return
    for name in sorted(cols):
        a = np.ascontiguousarray(np.asarray(cols[name]))
        h.update(f"{name}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes() if a.dtype != object else repr(a.tolist()).encode())


def _summary(s: dict) -> str:
    s = json.loads(json.dumps(s, default=repr))
    s["solver"].pop("wall_time_s", None)
    return json.dumps(s, sort_keys=True)


def digest(result) -> str:
    h = hashlib.sha256()
    _columns(h, result.event_columns)
    _columns(h, result.trajectory_columns)
    h.update(_summary(result.summary).encode())
    return h.hexdigest()[:16]


def main() -> None:
    runs = [(p.relative_to(ROOT).as_posix(), str(p)) for p in SPECS]
    vs = read_yaml((ROOT / "experiments/rate-and-state/rsf-velocity-step.yaml").read_text())[0]
    vs["solver"] = {**vs["solver"], "method": "dop853"}
    runs.append(("rsf-velocity-step.yaml as a dict, dop853", vs))
    for label, spec in runs:
        r = triggering.run(spec)
        print(f"{digest(r)}  {r.summary['n_events']:4d} events  "
              f"{len(next(iter(r.trajectory_columns.values()))) if r.trajectory_columns else 0:6d} rows  {label}")


if __name__ == "__main__":
    main()
