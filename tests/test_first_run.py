"""A first run's impression: what a run imports, the compile notice, the
progress hook.  (How long things take is measured by
benchmarks/first_run.py, not here.)"""
from __future__ import annotations

import subprocess
import sys

from conftest import ROOT

HEAVY = ("pandas", "pyarrow", "obspy", "matplotlib", "pint", "tqdm")


def test_a_run_that_writes_nothing_imports_no_heavy_package():
    code = ("import sys, triggering\n"
            "r = triggering.run({'pressure': 50, 'loading': [{'shear_rate': 30, 'until_strain': 3}],"
            " 'outputs': ['regime', 'summary']})\n"
            "assert r.summary['status'] == 'success'\n"
            f"print(sorted(set({HEAVY!r}) & set(sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr
