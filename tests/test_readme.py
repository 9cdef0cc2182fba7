"""Every command the README shows runs, and says what the README says it
does: the tour's commands (in one process, through the CLI's main), its
Python block, the tables' commands and links.  The set-up commands
(install, the suite itself) are checked for what they name, not run."""
from __future__ import annotations

import re
import shlex

import pytest

from conftest import ROOT

README = (ROOT / "README.md").read_text()
BLOCKS = re.findall(r"```(\w*)\n(.*?)```", README, flags=re.S)


def _commands(lang: str) -> list[str]:
    return [ln.strip() for tag, body in BLOCKS if tag == lang for ln in body.splitlines()
            if ln.strip() and not ln.strip().startswith("#")]


@pytest.fixture(scope="module")
def tour(tmp_path_factory):
    """A folder with the repository's experiments and data, where the
    README's commands write (results/, figures/)."""
    d = tmp_path_factory.mktemp("tour")
    for name in ("experiments", "data"):
        (d / name).symlink_to(ROOT / name)
    return d


def test_the_set_up_is_two_commands_naming_what_exists():
    import tomllib
    first, tests = BLOCKS[0][1].strip(), BLOCKS[1][1].strip()
    # one runs the main job on a shipped example (the tour's first run), one the tests, as .ci/run
    assert first == ("python3 -m pip install -e . && triggering run "
                     "experiments/paper/fig3-frictional-60MPa.yaml -o results/fig3-frictional-60MPa")
    assert first.split(" && ")[1] in README.split("**One run**")[1]
    assert tests == 'python3 -m pip install -e ".[test]" && python3 -m pytest'
    assert tests.replace("install -e", "install -q -e") in (ROOT / ".ci" / "run").read_text()
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    assert "test" in extras and "dask" in extras          # `.[dask]` in the prose
    assert (ROOT / ".ci" / "run").is_file()


def test_the_tour_commands_run_and_print_what_the_readme_shows(tour, monkeypatch, capsys):
    from triggering.cli import main
    monkeypatch.chdir(tour)
    commands = [c for c in _commands("bash") if c.startswith("triggering ")]
    assert len(commands) == 5          # run, report, clock advance, sweep, figure
    outputs = []
    for c in commands:
        assert main(shlex.split(c)[1:]) == 0, c
        outputs.append(capsys.readouterr().out)
    block = next(body for tag, body in BLOCKS if tag == "" and body.startswith("fig3-frictional-60MPa:"))
    first, second = block.splitlines()[:2]
    got = outputs[0].splitlines()
    # the numbers as shown; the wall time of the integration is the machine's
    no_time = re.compile(r"\d+\.\d+ ms\)")
    assert no_time.sub("", got[0]) == no_time.sub("", first) and got[1] == second
    assert (tour / "results" / "fig3-frictional-60MPa" / "figures" / "stress_strain.png").is_file()
    assert (tour / "figures" / "static-dynamic.png").is_file()
    assert (tour / "results" / "small-20" / "sweep.parquet").is_file()


def test_the_python_block_runs(tour, monkeypatch, capsys):
    monkeypatch.chdir(tour)
    (code,) = [body for tag, body in BLOCKS if tag == "python"]
    exec(compile(code, "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert "stick-slip" in out and "clock_advance_norm" in out and "stress_drop_MPa" in out


def test_the_tables_name_real_commands_and_links():
    from triggering.cli import _parser
    sub = next(a for a in _parser()._actions if a.dest == "command").choices
    named = set(re.findall(r"\| `triggering (\w+)", README)) | set(re.findall(r", `triggering (\w+)", README))
    assert named == set(sub), named ^ set(sub)        # every command, and only those
    guide = (ROOT / "docs" / "guide.md").read_text()
    slugs = {re.sub(r"[^\w\- ]", "", h.lower()).replace(" ", "-")
             for h in re.findall(r"^## (.+)$", guide, flags=re.M)}
    for target in re.findall(r"\]\(([^)]+)\)", README):
        path, _, anchor = target.partition("#")
        assert (ROOT / path).is_file(), target
        if anchor:
            assert path == "docs/guide.md" and anchor in slugs, target


def test_the_more_commands_run(tour, monkeypatch, capsys):
    """The inline commands of the tour's "More" paragraph (the fit is run
    by tests/test_fitting.py::test_readme_fit_command)."""
    from triggering.cli import main
    monkeypatch.chdir(tour)
    more = README.split("**More**")[1].split("\n\n")[0]
    commands = re.findall(r"`(triggering [^`]+)`", more.replace("\n", " "))
    assert len(commands) == 4, commands
    for c in commands:
        if not c.startswith("triggering fit "):
            assert main(shlex.split(c)[1:] + ["-q"]) == 0, c
