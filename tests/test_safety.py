"""Results are never lost, resources are bounded, errors are one line.

* Hostile input: every case below exits 2 with one line ``error: ...`` on
  stderr, in a few seconds, through the command line's entry point run
  in-process; a few run as subprocesses under a 1 GB data limit to show
  that the caps hold before anything is allocated.
* Interruptions: a KeyboardInterrupt injected at every line that writing a
  result executes (a trace function), and real SIGINTs sent to a
  subprocess, always leave the output folder holding the previous result
  or the new one, whole.
* A folder holding a user's files keeps them; a name with a path is refused.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from triggering.cli import main
from triggering.outdir import COMMIT, MANIFEST, publish, recover

from conftest import ROOT

SPEC = """\
name: {name}
pressure: 60
loading: [{{shear_rate: 100, until_strain: {strain}}}]
outputs: [trajectory, events, summary]
"""
GOOD = SPEC.format(name="t", strain=1)
SWEEP = GOOD.replace("outputs: [trajectory, events, summary]\n", "") + "sweep: {pressure: [50, 60]}\n"
SECONDS = 10.0           # each hostile case, in-process (most take well under one)


def _write(tmp_path: Path, name: str, content) -> Path:
    p = tmp_path / name
    (p.write_bytes if isinstance(content, bytes) else p.write_text)(content)
    return p


def _alias_bomb(levels=9, fan=10) -> str:
    names = [f"a{i}" for i in range(levels + 1)]
    out = [f"{names[0]}: &{names[0]} [{', '.join(['x'] * fan)}]"]
    for prev, cur in zip(names, names[1:]):
        out.append(f"{cur}: &{cur} [{', '.join(['*' + prev] * fan)}]")
    return "\n".join(out) + "\n"


def _zero_record(tmp_path: Path) -> Path:
    import obspy
    tr = obspy.Trace(np.zeros(2000), header=dict(network="XX", station="ZER", channel="HHZ",
                                                 sampling_rate=100.0))
    path = tmp_path / "zero.mseed"
    obspy.Stream([tr]).write(str(path), format="MSEED", encoding="FLOAT64")
    return path


KNET = ROOT / "data" / "BO.AKT013..EW.1996-08-11.knet"


def _with(extra: str, name="t") -> str:
    return SPEC.format(name=name, strain=1) + extra


# (id, files {name: content or callable(tmp_path) -> content}, argv with {tmp} for tmp_path,
#  words expected in the message)
HOSTILE = [
    ("alias-bomb", {"s.yaml": _alias_bomb()}, ["validate", "{tmp}/s.yaml"], "limits.yaml_nodes"),
    ("alias-bomb-run", {"s.yaml": _alias_bomb()}, ["run", "{tmp}/s.yaml"], "aliases expanded"),
    ("recursive-alias", {"s.yaml": "a: &a [*a]\n"}, ["validate", "{tmp}/s.yaml"], "recursive"),
    ("deep-flow-list", {"s.yaml": "pressure: " + "[" * 100_000 + "]" * 100_000 + "\n"},
     ["validate", "{tmp}/s.yaml"], "limits.yaml_depth"),
    ("deep-block-mapping", {"s.yaml": "".join("  " * i + "a:\n" for i in range(300)) + "  " * 300 + "1\n"},
     ["run", "{tmp}/s.yaml"], "levels of nesting"),
    ("binary-spec", {"s.yaml": bytes(range(256)) * 8}, ["run", "{tmp}/s.yaml"], "not a text file"),
    ("nul-byte", {"s.yaml": "pressure: 60\x00\n"}, ["validate", "{tmp}/s.yaml"], "not valid YAML"),
    ("huge-file", {"s.yaml": GOOD + "#" * 5_000_001}, ["validate", "{tmp}/s.yaml"], "limits.spec_bytes"),
    ("dev-zero", {}, ["validate", "/dev/zero"], "too large"),
    ("folder-as-spec", {}, ["run", "{tmp}"], "cannot read"),
    ("missing-spec", {}, ["run", "{tmp}/nope.yaml"], "No such file"),
    ("empty-spec", {"s.yaml": ""}, ["run", "{tmp}/s.yaml"], "expected a mapping"),
    ("list-spec", {"s.yaml": "- 1\n- 2\n"}, ["run", "{tmp}/s.yaml"], "expected a mapping"),
    ("bad-syntax", {"s.yaml": "pressure: [60\n"}, ["run", "{tmp}/s.yaml"], "not valid YAML"),
    ("python-tag", {"s.yaml": "pressure: !!python/object/apply:os.system [ls]\n"},
     ["run", "{tmp}/s.yaml"], "not valid YAML"),
    ("duplicate-top-key", {"s.yaml": GOOD + "pressure: 50\n"}, ["run", "{tmp}/s.yaml"],
     "line 2 and again at line 5"),
    ("duplicate-nested-key", {"s.yaml": GOOD.replace("shear_rate: 100,", "shear_rate: 100, shear_rate: 5,")},
     ["validate", "{tmp}/s.yaml"], "duplicate key 'shear_rate'"),
    ("int-5000-digits", {"s.yaml": GOOD.replace("pressure: 60", "pressure: " + "9" * 5000)},
     ["run", "{tmp}/s.yaml"], "integer"),
    ("max-steps-beyond-int64", {"s.yaml": _with("solver: {max_steps: 100000000000000000000}\n")},
     ["run", "{tmp}/s.yaml"], "solver.max_steps"),
    ("max-steps-float", {"s.yaml": _with("solver: {max_steps: 1.0e+30}\n")}, ["run", "{tmp}/s.yaml"],
     "<= 1e+09"),
    ("regime-cycles-huge", {"s.yaml": _with("regime: {cycles: 1.0e+300}\n")}, ["run", "{tmp}/s.yaml"],
     "regime.cycles"),
    ("pulse-count-1e9", {"s.yaml": _with("vibration: [{kind: hann, rho: 1.0e-3, start_time: 0, "
                                         "duration: 1.0e-6, count: 1000000000, period: 1.0e-5}]\n")},
     ["run", "{tmp}/s.yaml"], "limits.pulses"),
    ("pulses-of-all-trains", {"s.yaml": _with("vibration:\n" + "".join(
        f"  - {{kind: window, rho: 1.0e-4, start_time: {i}.0e-3, duration: 1.0e-7, count: 2000, "
        "period: 1.0e-6}\n" for i in range(3)))}, ["run", "{tmp}/s.yaml"], "all trains"),
    ("overlapping-pulses", {"s.yaml": _with("vibration: [{kind: hann, rho: 1.0e-3, start_time: 0, "
                                            "duration: 1.0e-3, count: 1000, period: 1.0e-6}]\n")},
     ["run", "{tmp}/s.yaml"], "limits.overlapping_pulses"),
    ("regime-chunks", {"s.yaml": SPEC.format(name="t", strain=10).replace(
        "[trajectory, events, summary]", "[regime]") + "regime: {chunk_strain: 1.0e-12}\n"},
     ["run", "{tmp}/s.yaml"], "regime.chunk_strain"),
    ("sweep-axis-1e8", {"s.yaml": SWEEP.replace("[50, 60]", "{lin: [10, 100], n: 100000000}")},
     ["sweep", "{tmp}/s.yaml", "-o", "{tmp}/o"], "limits.sweep_points"),
    ("sweep-product", {"s.yaml": SWEEP.replace("{pressure: [50, 60]}", "{pressure: {lin: [10, 100], n: 1000}, "
                                               "loading.0.shear_rate: {lin: [10, 100], n: 1000}}")},
     ["validate", "{tmp}/s.yaml"], "1,000,000"),
    ("sweep-union", {"s.yaml": SWEEP.replace("{pressure: [50, 60]}", "[" + ", ".join(
        "{pressure: {lin: [10, 100], n: 15000}}" for _ in range(2)) + "]")},
     ["validate", "{tmp}/s.yaml"], "sweep[1]"),
    ("clock-points", {"s.yaml": _with("clock_advance: {pulse: {kind: hann, duration: 1.0e-4}, rho: "
                                      f"{[1e-4 * (i + 1) for i in range(100)]}, phase: "
                                      f"{[i / 100 for i in range(100)]}}}\n")},
     ["run", "{tmp}/s.yaml"], "limits.clock_points"),
    ("name-dotdot", {"s.yaml": GOOD.replace("name: t", "name: ..")}, ["run", "{tmp}/s.yaml"],
     "a path, not a label"),
    ("name-up-path", {"s.yaml": GOOD.replace("name: t", "name: ../../x")}, ["run", "{tmp}/s.yaml"],
     "not a path"),
    ("name-slash", {"s.yaml": GOOD.replace("name: t", "name: a/b")}, ["validate", "{tmp}/s.yaml"], "name"),
    ("name-control", {"s.yaml": GOOD.replace("name: t", 'name: "a\\nb"')}, ["run", "{tmp}/s.yaml"],
     "control characters"),
    ("name-too-long", {"s.yaml": GOOD.replace("name: t", "name: " + "x" * 300)}, ["run", "{tmp}/s.yaml"],
     "200 bytes"),
    ("file-stem-dot", {"..yaml": GOOD.replace("name: t\n", "")}, ["run", "{tmp}/..yaml"], "give the spec a name"),
    ("pint-arithmetic", {"s.yaml": GOOD.replace("pressure: 60", "pressure: 10**10**10 MPa")},
     ["run", "{tmp}/s.yaml"], "not a number followed by a unit"),
    ("quantity-too-long", {"s.yaml": GOOD.replace("pressure: 60", "pressure: 6" + "0" * 100 + " MPa")},
     ["run", "{tmp}/s.yaml"], "pressure"),
    ("record-after-the-run", {"s.yaml": _with(
        f"vibration: [{{kind: waveform, file: {KNET}, units: acceleration, rho_peak: 5.0e-4, "
        "start_time: 100}]\n")}, ["validate", "{tmp}/s.yaml"], "after the loading ends"),
    ("record-without-signal", {"s.yaml": lambda tmp: _with(
        f"vibration: [{{kind: waveform, file: {_zero_record(tmp)}, units: acceleration, rho_peak: 5.0e-4}}]\n")},
     ["validate", "{tmp}/s.yaml"], "no signal"),
    ("stress-unknown-component", {"s.yaml": _with("stress: [{kind: step, component: tensile, amplitude: 1, "
                                                  "start_time: 1.0e-3}]\n")}, ["run", "{tmp}/s.yaml"],
     "stress[0].component: expected one of shear, normal"),
    ("stress-step-with-duration", {"s.yaml": _with("stress: [{kind: step, component: shear, amplitude: 1, "
                                                   "start_time: 1.0e-3, duration: 1.0e-3}]\n")},
     ["run", "{tmp}/s.yaml"], "stress[0].duration"),
    ("stress-normal-step-to-zero", {"s.yaml": _with("stress: [{kind: step, component: normal, amplitude: -60, "
                                                    "start_time: 1.0e-3}]\n")}, ["run", "{tmp}/s.yaml"],
     "stress[0].amplitude: the normal stress could fall to 0 MPa"),
    ("stress-normal-pulse-below-zero", {"s.yaml": _with("stress: [{kind: hann, component: normal, amplitude: "
                                                        "-61 MPa, start_time: 1.0e-3, duration: 1 ms}]\n")},
     ["validate", "{tmp}/s.yaml"], "stress[0].amplitude"),
    ("stress-plane-wave-without-speed", {"s.yaml": _with(
        f"stress: [{{kind: waveform, component: shear, file: {ROOT / 'data' / 'IU.ULN.00.LH1.2015-07-18.mseed'}, "
        f"response: {ROOT / 'data' / 'IU.ULN.00.LH1.xml'}, mapping: plane-wave, shear_modulus: 30 GPa}}]\n")},
     ["run", "{tmp}/s.yaml"], "stress[0].shear_wave_speed: required key is missing"),
    ("report-dpi-0", {}, ["report", "{tmp}", "--dpi", "0"], "--dpi"),
    ("report-dpi-huge", {}, ["report", "{tmp}", "--dpi", "100000"], "from 1 to 2400"),
    ("report-not-a-folder", {"f": "x"}, ["report", "{tmp}/f"], "no such folder"),
    ("figures-dpi-negative", {}, ["figures", "-o", "{tmp}/f", "--dpi", "-1"], "--dpi"),
    ("figures-only-9", {}, ["figures", "-o", "{tmp}/f", "--only", "9"], "no figure 9"),
    ("figures-into-a-file", {"f": "x"}, ["figures", "-o", "{tmp}/f", "--only", "1"], "not a folder"),
    ("sweep-workers-negative", {"s.yaml": SWEEP}, ["sweep", "{tmp}/s.yaml", "-j", "-3"], "-j/--workers"),
    ("sweep-workers-huge", {"s.yaml": SWEEP}, ["sweep", "{tmp}/s.yaml", "-j", "100000"], "from 1 to 256"),
    ("sweep-batch-0", {"s.yaml": SWEEP}, ["sweep", "{tmp}/s.yaml", "--batch", "0"], "--batch"),
    ("sweep-dask-local-0", {"s.yaml": SWEEP}, ["sweep", "{tmp}/s.yaml", "--dask-local", "0"], "--dask-local"),
    ("sweep-unreachable-scheduler", {"s.yaml": SWEEP},
     ["sweep", "{tmp}/s.yaml", "-o", "{tmp}/o", "--scheduler", "tcp://127.0.0.1:9"], "cannot reach"),
    ("sweep-into-a-file", {"s.yaml": SWEEP, "f": "x"}, ["sweep", "{tmp}/s.yaml", "-o", "{tmp}/f"],
     "not a folder"),
    ("stats-n-boot-0", {}, ["stats", "{tmp}", "--n-boot", "0"], "--n-boot"),
    ("stats-no-events", {}, ["stats", "{tmp}"], "no events.csv"),
    ("stats-binary-events", {"events.csv": bytes(range(256)) * 4}, ["stats", "{tmp}", "-o", "{tmp}/c"],
     "events.csv"),
    ("stats-output-unwritable", {"events.csv": "event,stress_drop_MPa,recurrence_s\n1,2,\n"},
     ["stats", "{tmp}", "-o", "/proc/c"], "cannot write"),
    ("run-into-dev-null", {"s.yaml": GOOD}, ["run", "{tmp}/s.yaml", "-o", "/dev/null"], "not a folder"),
    ("run-into-a-file", {"s.yaml": GOOD, "f": "x"}, ["run", "{tmp}/s.yaml", "-o", "{tmp}/f"], "not a folder"),
    ("run-under-a-file", {"s.yaml": GOOD, "f": "x"}, ["run", "{tmp}/s.yaml", "-o", "{tmp}/f/sub"],
     "is not a folder"),
    ("run-into-proc", {"s.yaml": GOOD}, ["run", "{tmp}/s.yaml", "-o", "/proc/triggering-test"],
     "cannot write"),
    ("run-over-a-users-file", {"s.yaml": GOOD, "o/events.csv": "mine\n"},
     ["run", "{tmp}/s.yaml", "-o", "{tmp}/o"], "not written by triggering"),
    ("limit-unknown", {"s.yaml": GOOD}, ["run", "{tmp}/s.yaml", "--limit", "bogus=3"], "--limit"),
    ("limit-negative", {"s.yaml": GOOD}, ["validate", "{tmp}/s.yaml", "--limit", "pulses=-1"], "whole number"),
    ("unknown-command", {}, ["frobnicate"], "invalid choice"),
]


@pytest.mark.parametrize("case", HOSTILE, ids=[c[0] for c in HOSTILE])
def test_hostile_input_is_one_line_and_exit_2(case, tmp_path, capsys, monkeypatch):
    _, files, argv, words = case
    monkeypatch.chdir(tmp_path)                # nothing escapes into the checkout
    for name, content in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        _write(tmp_path, name, content(tmp_path) if callable(content) else content)
    before = _snapshot(tmp_path)
    t0 = time.perf_counter()
    try:
        code = main([a.replace("{tmp}", str(tmp_path)) for a in argv])
    except SystemExit as exc:                  # argparse
        code = exc.code
    elapsed = time.perf_counter() - t0
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert words in lines[0]
    assert "Traceback" not in err
    assert elapsed < SECONDS
    assert _snapshot(tmp_path) == before       # bad input writes nothing


def test_the_hostile_suite_is_large():
    assert len(HOSTILE) >= 40


def _snapshot(folder: Path) -> dict:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


# --- bounded memory: subprocesses under a data limit ----------------------

MEMORY_CASES = ["alias-bomb", "deep-flow-list", "pulse-count-1e9", "regime-chunks", "sweep-axis-1e8",
                "overlapping-pulses", "pint-arithmetic"]
GIB = 1 << 30


@pytest.mark.parametrize("name", MEMORY_CASES)
def test_hostile_input_stays_under_1_gb(name, tmp_path):
    _, files, argv, words = next(c for c in HOSTILE if c[0] == name)
    for fname, content in files.items():
        _write(tmp_path, fname, content)
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]

    def limit():
        import resource
        resource.setrlimit(resource.RLIMIT_DATA, (GIB, GIB))

    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "triggering.cli", *argv], cwd=tmp_path, capture_output=True,
                       text=True, timeout=60, preexec_fn=limit,
                       env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert p.returncode == 2, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and words in p.stderr
    assert time.perf_counter() - t0 < 30


# --- results survive interruptions ---------------------------------------

@pytest.fixture(scope="module")
def two_results():
    """Two results of different runs: the previous one in a folder, the new one."""
    import triggering
    from triggering.experiment.load import parse
    a = triggering.run(parse(SPEC.format(name="previous", strain=1)))
    b = triggering.run(parse(SPEC.format(name="new", strain=2)))
    return a, b


def _result_files(folder: Path) -> dict:
    """The visible files of a run folder, hashed, and its manifest's run slot."""
    files = {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
             for p in folder.iterdir() if p.is_file() and not p.name.startswith(".")}
    return files


class _InterruptAt:
    """A trace function raising KeyboardInterrupt at the n-th line executed
    in the modules that write results."""

    FILES = ("outdir.py", "results.py")

    def __init__(self, n: int):
        self.n, self.count, self.fired = n, 0, False

    def __call__(self, frame, event, arg):
        if Path(frame.f_code.co_filename).name not in self.FILES or "triggering" not in frame.f_code.co_filename:
            return None
        return self._line

    def _line(self, frame, event, arg):
        if event == "line" and not self.fired:
            self.count += 1
            if self.count == self.n:
                self.fired = True
                raise KeyboardInterrupt
        return self._line


def _interrupt_everywhere(write, check, step: int = 1):
    """Run ``write`` once per line it executes (every ``step``-th),
    interrupted at that line; ``check(interrupted)`` after each.  Returns
    the number of moments."""
    n = 1
    while True:
        trace = _InterruptAt(n)
        sys.settrace(trace)
        try:
            write()
        except KeyboardInterrupt:
            pass
        finally:
            sys.settrace(None)
        check(trace.fired)
        if not trace.fired:
            return n - 1
        n += step


def _state(folder, a_files, b_files, user=None):
    """'previous', 'new' or 'absent': what the folder holds; fails if it is
    anything else (a mix, a part, a user's file lost)."""
    if not folder.exists():
        return "absent"
    if (folder / COMMIT).exists():
        # cut short after its commit point (only by a raise inside the commit,
        # never by a signal: those are held back): the next command finishes it
        recover(folder)
        assert not (folder / COMMIT).exists()
    got = _result_files(folder)
    for name, digest in (user or {}).items():
        assert got.pop(name) == digest, f"the user's {name} changed"
    if got == a_files:
        return "previous"
    assert got == b_files, f"neither result whole: {sorted(got)}"
    return "new"


def _fresh(tmp_path, a, user=()):
    import shutil
    folder = tmp_path / "out"
    ref = tmp_path / "previous-ref"
    if not ref.exists():
        a.write(ref)
    shutil.copytree(ref, folder)
    for name in user:
        (folder / name).write_text(f"the user's {name}\n")
    return folder


def test_an_interruption_at_any_line_of_a_write_leaves_one_whole_result(two_results, tmp_path):
    a, b = two_results
    ref = tmp_path / "ref"
    a.write(ref / "a")
    b.write(ref / "b")
    a_files, b_files = _result_files(ref / "a"), _result_files(ref / "b")
    seen, left = [], []
    folder = _fresh(tmp_path, a)

    def check(interrupted):
        nonlocal folder
        seen.append(_state(folder, a_files, b_files))
        # a staging folder is left only if the interrupt hit its own removal
        # (a signal there is held back; the next command removes it)
        left.append(bool([p for p in folder.iterdir() if p.name.startswith(".triggering-tmp")]))
        import shutil
        shutil.rmtree(folder)
        folder = _fresh(tmp_path, a)

    moments = _interrupt_everywhere(lambda: b.write(folder), check)
    print(f"{moments} moments: {seen.count('previous')} left the previous result, "
          f"{seen.count('new')} the new one; {sum(left)} left a staging folder")
    assert moments > 50
    assert seen.count("previous") > 10 and seen[-1] == "new"
    assert set(seen) <= {"previous", "new"}
    assert sum(left) <= 3


def test_an_interruption_while_creating_a_folder_leaves_none_or_the_whole_result(two_results, tmp_path):
    _, b = two_results
    b.write(tmp_path / "ref")
    b_files = _result_files(tmp_path / "ref")
    folder = tmp_path / "parent" / "out"
    seen, left = [], []

    def check(interrupted):
        import shutil
        seen.append(_state(folder, {}, b_files))
        for p in folder.parent.glob("*"):      # a staging folder whose removal was interrupted
            if p.name != "out":
                left.append(p.name)
                shutil.rmtree(p)
        if folder.exists():
            shutil.rmtree(folder)

    _interrupt_everywhere(lambda: b.write(folder), check)
    assert set(seen) == {"absent", "new"}
    assert len(left) <= 3


def test_an_interrupted_write_keeps_the_users_files(two_results, tmp_path):
    a, b = two_results
    ref = tmp_path / "ref"
    a.write(ref / "a")
    b.write(ref / "b")
    a_files, b_files = _result_files(ref / "a"), _result_files(ref / "b")
    user = ("notes.txt", "plot.png")
    folder = _fresh(tmp_path, a, user)
    digests = {n: hashlib.sha256(f"the user's {n}\n".encode()).hexdigest() for n in user}

    def check(interrupted):
        nonlocal folder
        assert _state(folder, a_files, b_files, digests) in ("previous", "new")
        import shutil
        shutil.rmtree(folder)
        folder = _fresh(tmp_path, a, user)

    assert _interrupt_everywhere(lambda: b.write(folder), check, step=4) > 50


def test_a_commit_cut_short_by_a_kill_is_finished_by_the_next_command(two_results, tmp_path, monkeypatch):
    a, b = two_results
    folder = _fresh(tmp_path, a)
    real = os.replace
    calls = []

    def dies_on_second(src, dst):
        calls.append(dst)
        if len(calls) >= 2:
            raise SystemExit("killed")        # and the retry too: as after a kill -9
        real(src, dst)

    monkeypatch.setattr(os, "replace", dies_on_second)
    with pytest.raises(SystemExit):
        b.write(folder)
    monkeypatch.setattr(os, "replace", real)
    assert (folder / COMMIT).is_dir()
    assert main(["report", str(folder), "--dpi", "20", "-q"]) == 0      # a reader finishes it first
    assert not (folder / COMMIT).exists()
    assert json.loads((folder / "summary.json").read_text())["name"] == "new"
    assert json.loads((folder / MANIFEST).read_text())["outputs"]["run"] == sorted(
        ["events.csv", "spec.yaml", "summary.json", "trajectory.parquet"])


def test_a_run_keeps_the_users_files_and_other_writers_figures(two_results, tmp_path, monkeypatch, capsys):
    """`triggering figures -o figures/` and then `triggering run -o .` from the same folder."""
    a, _ = two_results
    monkeypatch.chdir(tmp_path)
    with publish(tmp_path / "figures", "figures") as st:      # what `triggering figures` writes
        st.file("fig3.png").write_bytes(b"paper figure")
    (tmp_path / "notes.txt").write_text("mine")
    (tmp_path / "figures" / "sketch.png").write_bytes(b"mine too")
    spec = _write(tmp_path, "s.yaml", SPEC.format(name="t", strain=1))
    assert main(["run", str(spec), "-o", ".", "-q"]) == 0
    assert main(["report", ".", "--dpi", "20", "-q"]) == 0
    assert main(["run", str(spec), "-o", ".", "-q"]) == 0     # the report's figures go, no other
    assert (tmp_path / "figures" / "fig3.png").read_bytes() == b"paper figure"
    assert (tmp_path / "figures" / "sketch.png").read_bytes() == b"mine too"
    assert (tmp_path / "notes.txt").read_text() == "mine"
    assert not (tmp_path / "figures" / "stress_strain.png").exists()
    assert (tmp_path / "events.csv").exists() and (tmp_path / "spec.yaml").exists()


def test_a_name_with_a_path_writes_nothing_outside(tmp_path, monkeypatch, capsys):
    work = tmp_path / "work"
    work.mkdir()
    (tmp_path / "figures").mkdir()
    (tmp_path / "events.csv").write_text("precious\n")
    monkeypatch.chdir(work)
    for name in ("..", "../..", "../x", "/tmp/x"):
        spec = _write(work, "s.yaml", GOOD.replace("name: t", f"name: '{name}'"))
        assert main(["run", str(spec)]) == 2
    assert (tmp_path / "events.csv").read_text() == "precious\n" and (tmp_path / "figures").is_dir()
    assert sorted(p.name for p in work.iterdir()) == ["s.yaml"]


def test_the_output_folder_is_checked_before_integrating(tmp_path, monkeypatch, capsys):
    import triggering.runner
    monkeypatch.setattr(triggering.runner, "run", lambda exp, **kw: pytest.fail("integrated first"))
    spec = _write(tmp_path, "s.yaml", GOOD)
    assert main(["run", str(spec), "-o", "/dev/null"]) == 2


def test_a_stats_table_replaces_only_its_own_files(two_results, tmp_path, capsys):
    a, _ = two_results
    a.write(tmp_path / "r")
    (tmp_path / "catalog.csv").write_text("mine\n")
    assert main(["stats", str(tmp_path / "r"), "-o", str(tmp_path / "catalog"), "--n-boot", "10"]) == 2
    assert (tmp_path / "catalog.csv").read_text() == "mine\n"
    assert main(["stats", str(tmp_path / "r"), "-o", str(tmp_path / "cat"), "--n-boot", "10"]) == 0
    assert main(["stats", str(tmp_path / "r"), "-o", str(tmp_path / "cat"), "--n-boot", "10"]) == 0
    assert (tmp_path / "cat.parquet").exists() and (tmp_path / "cat.csv").exists()


# --- Ctrl-C ---------------------------------------------------------------

def _entry(argv, monkeypatch, capsys) -> tuple[int, str]:
    from triggering.cli import _entry as entry
    monkeypatch.setattr(sys, "argv", ["triggering", *argv])
    with pytest.raises(SystemExit) as exc:
        entry()
    return exc.value.code, capsys.readouterr().err


@pytest.mark.parametrize("raised", ["keyboard", "dispatcher"])
def test_ctrl_c_is_one_line_and_exit_130(raised, tmp_path, monkeypatch, capsys):
    import triggering.runner

    def interrupted(exp, **kw):
        if raised == "keyboard":
            raise KeyboardInterrupt
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt:     # numba's dispatcher: a SystemError with the interrupt as context
            raise SystemError("CPUDispatcher(...) returned a result with an exception set")

    monkeypatch.setattr(triggering.runner, "run", interrupted)
    spec = _write(tmp_path, "s.yaml", GOOD)
    code, err = _entry(["run", str(spec), "-o", str(tmp_path / "o")], monkeypatch, capsys)
    assert code == 130 and err == "error: interrupted\n"
    assert not (tmp_path / "o").exists()


def test_a_system_error_of_another_kind_is_not_hidden(tmp_path, monkeypatch, capsys):
    import triggering.runner
    monkeypatch.setattr(triggering.runner, "run", lambda exp, **kw: (_ for _ in ()).throw(SystemError("bug")))
    spec = _write(tmp_path, "s.yaml", GOOD)
    with pytest.raises(SystemError):
        _entry(["run", str(spec), "-o", str(tmp_path / "o")], monkeypatch, capsys)


# the console script's way in (``python -m triggering.cli`` sometimes ends
# by the signal itself after the message, CPython's -m handling)
ENTRY = "import sys; from triggering.cli import _entry; sys.argv[0] = 'triggering'; _entry()"


def _sigint_after(delay: float, argv, cwd) -> subprocess.CompletedProcess:
    p = subprocess.Popen([sys.executable, "-c", ENTRY, *argv], cwd=cwd, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, start_new_session=True,
                         env={**os.environ, "PYTHONPATH": str(ROOT)},
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(delay)
    t0 = time.perf_counter()
    os.killpg(p.pid, signal.SIGINT)         # as Ctrl-C does: the whole process group
    out, err = p.communicate(timeout=60)
    return subprocess.CompletedProcess(p.args, p.returncode, out, err), time.perf_counter() - t0


def test_real_sigint_during_a_run_leaves_one_whole_result(two_results, tmp_path):
    a, _ = two_results
    folder = _fresh(tmp_path, a)
    a_files = _result_files(folder)
    # long enough that most signals land mid-run with today's kernels (strain 400 took ~0.4 s:
    # every signal came after the run or at its start)
    spec = _write(tmp_path, "s.yaml", SPEC.format(name="new", strain=4000))
    outcomes = []
    for delay in (0.3, 1.5, 2.5, 3.5, 5.0):
        p, _ = _sigint_after(delay, ["run", str(spec), "-o", str(folder), "-q"], tmp_path)
        got = _result_files(folder)
        if p.returncode == 130:
            assert p.stderr == "error: interrupted\n"
        elif p.returncode == -signal.SIGINT:   # the signal came during the interpreter's exit
            assert p.stderr == ""
        else:
            assert p.returncode == 0, p.stderr
        if got != a_files:                   # the new result, whole
            assert json.loads((folder / "summary.json").read_text())["name"] == "new"
            assert set(got) == {"trajectory.parquet", "events.csv", "summary.json", "spec.yaml"}
        outcomes.append((p.returncode, got == a_files))
        assert not (folder / COMMIT).exists()
    assert (130, True) in outcomes


def test_real_sigint_during_a_sweep_ends_it_at_once_and_it_resumes(tmp_path):
    # long enough that the signal lands mid-sweep with today's kernels (24 points of strain 300
    # took ~5 s: the signal then came as the interpreter exited, status -2 and nothing said)
    spec = _write(tmp_path, "s.yaml", SWEEP.replace("until_strain: 1", "until_strain: 1000").replace(
        "{pressure: [50, 60]}", "{pressure: {lin: [20, 100], n: 24}}") + "outputs: [summary]\n")
    p, took = _sigint_after(5.0, ["sweep", str(spec), "-o", str(tmp_path / "o"), "-j", "2", "-q"], tmp_path)
    if p.returncode == 0 or (p.returncode == -signal.SIGINT and p.stderr == ""):
        pytest.skip("the sweep finished before the signal (a fast machine)")
    assert p.returncode == 130
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: interrupted"), p.stderr
    assert took < 3.0
    assert main(["sweep", str(spec), "-o", str(tmp_path / "o"), "-j", "2", "-q"]) == 0


def test_a_worker_started_as_its_pool_shuts_down_ends_without_a_traceback(capsys):
    """The race behind a traceback after Ctrl-C in a sweep: the fork server
    forks a worker as the pool shuts down, and the worker finds the pool's
    semaphore unlinked when it unpickles it.  Here the same failure for
    real (a lock's state, naming a semaphore that no longer exists,
    rebuilt): the workers' excepthook says nothing of it, and reports any
    other error as usual."""
    import multiprocessing as mp
    import multiprocessing.synchronize as synchronize
    from multiprocessing import context

    from triggering.sweeps.workers import quiet_if_pool_gone

    if "forkserver" not in mp.get_all_start_methods():
        pytest.skip("no fork server on this platform")
    lock = mp.get_context("forkserver").Lock()
    context.set_spawning_popen(object())        # as while a worker's task is pickled
    try:
        state = lock.__getstate__()
    finally:
        context.set_spawning_popen(None)
    gone_state = (*state[:3], f"/mp-triggering-gone-{os.getpid()}")    # the pool's, unlinked
    try:
        synchronize.Lock.__new__(synchronize.Lock).__setstate__(gone_state)
    except FileNotFoundError as exc:
        gone = exc
    quiet_if_pool_gone(type(gone), gone, gone.__traceback__)
    assert capsys.readouterr().err == ""
    try:
        open("/nonexistent/triggering-test")
    except FileNotFoundError as exc:
        other = exc
    quiet_if_pool_gone(type(other), other, other.__traceback__)
    assert "FileNotFoundError" in capsys.readouterr().err
