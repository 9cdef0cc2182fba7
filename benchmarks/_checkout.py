"""Import ``triggering`` from this checkout, not from wherever it is installed.

A script's own folder comes first on ``sys.path``, so without this a
benchmark run from a second worktree would time the installed (editable)
copy of the package while reporting this checkout's commit.
"""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path[:2]:
    sys.path.insert(1, str(ROOT))
