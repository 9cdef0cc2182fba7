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


def test_a_cold_kernel_is_announced_before_compiling_unless_quiet(capsys, monkeypatch, tmp_path):
    import triggering.jitcache
    from triggering.cli import main
    monkeypatch.setattr(triggering.jitcache, "is_cached", lambda dispatcher: False)
    spec = str(ROOT / "experiments" / "paper" / "fig3-frictionless-60MPa.yaml")
    assert main(["run", spec, "-o", str(tmp_path / "a")]) == 0
    assert "compiling the rodas integrator" in capsys.readouterr().err
    assert main(["run", spec, "-o", str(tmp_path / "b"), "-q"]) == 0
    assert capsys.readouterr() == ("", "")


def test_is_cached_reads_numba_s_cache_index(tmp_path, monkeypatch):
    import importlib
    from triggering.jitcache import is_cached
    (tmp_path / "jitprobe.py").write_text(
        "from numba import njit\n\n@njit(cache=True)\ndef f(x):\n    return x + 1.0\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    mod = importlib.import_module("jitprobe")
    assert is_cached(mod.f) is False
    mod.f(1.0)
    assert is_cached(mod.f) is True
    assert is_cached(len) is None            # not a numba function: can't tell
