"""Writing results so that nothing is lost: every command that writes into a
folder (``run``, clock-advance runs, ``report``, ``figures``, ``stats``)
goes through :func:`publish`.

What it guarantees:

* **Only our files are replaced or removed.**  Each folder written to
  holds a manifest, ``.triggering-manifest.json``, naming the files each
  writer (a *slot*: ``run``, ``report``, ``figures``, ``stats:NAME``) put
  there.  A new result replaces the files of its slot and removes those of
  the slot's earlier result that it does not write again; a file that no
  slot lists is the user's and is never touched -- a result that would
  overwrite one is refused before anything is written.
* **An interruption leaves the previous result or the new one, whole.**
  The new files are written into a staging folder (beside a folder that
  does not exist yet, inside one that does: the same file system either
  way) and the manifest is written there last.  A folder that does not
  exist yet is created by renaming the staging folder, one atomic step.
  Into an existing folder (which may hold the user's files, or be the
  shell's current folder: it is never replaced as a whole) the commit
  point is the rename of the staging folder to ``.triggering-commit``;
  after it the files are moved in one by one (``os.replace``), the stale
  ones removed and the manifest replaced, with Ctrl-C held back for
  those few milliseconds.  A commit cut short by anything harder (kill
  -9, power loss) is finished by the next command that opens the folder
  (:func:`recover`): every step of it can be repeated.
* **Unwritable destinations are found first.**  :func:`check_writable`
  says whether a folder can be created or written, before the integration
  that would fill it.
"""
from __future__ import annotations

import contextlib
import errno
import json
import os
import secrets
import shutil
import signal
import threading
from pathlib import Path

__all__ = ["MANIFEST", "OutputError", "check_writable", "publish", "recover", "owned"]

MANIFEST = ".triggering-manifest.json"
COMMIT = ".triggering-commit"            # the staging folder, once committed
_CONTROL = ".triggering-commit.json"     # inside it: what else the commit does
_STAGE = ".triggering-tmp-"              # staging folders inside an existing folder
FORMAT = 1


class OutputError(ValueError):
    """A destination that cannot take a result (not a folder, not writable,
    holding a file of the user's under an output's name)."""


# --- the manifest -------------------------------------------------------

def _read_manifest(folder: Path) -> dict:
    try:
        m = json.loads((folder / MANIFEST).read_text())
    except FileNotFoundError:
        return {"format": FORMAT, "outputs": {}}
    except (OSError, ValueError) as exc:
        raise OutputError(f"{folder / MANIFEST}: cannot read the manifest of what triggering wrote "
                          f"there ({exc}); remove it if the folder holds no results of triggering") from None
    if not isinstance(m, dict) or not isinstance(m.get("outputs"), dict):
        raise OutputError(f"{folder / MANIFEST}: not a manifest written by triggering")
    return m


def owned(folder: str | Path) -> dict[str, list[str]]:
    """The files each slot wrote into ``folder`` (slot -> names)."""
    return {k: list(v) for k, v in _read_manifest(Path(folder))["outputs"].items()}


def _write_json(path: Path, data: dict) -> None:
    path.write_text(json.dumps(data, indent=1) + "\n")


# --- checks -------------------------------------------------------------

def check_writable(folder: str | Path, names=()) -> None:
    """Raise :class:`OutputError` unless ``folder`` is, or can be created
    as, a folder we can write in, where none of ``names`` is a file of the
    user's, and refuse a folder inside the installed package (an output
    there would be mixed with the source, and lost on reinstall)."""
    folder = Path(folder)
    _outside_package(folder)
    if folder.exists() or folder.is_symlink():
        if not folder.is_dir():
            raise OutputError(f"{folder}: exists and is not a folder (expected an output folder)")
        _probe(folder)
        mine = {n for files in owned(folder).values() for n in files}
        for n in names:
            _check_replaceable(folder, n, mine)
        return
    anc = folder.parent
    while not (anc.exists() or anc.is_symlink()) and anc != anc.parent:
        anc = anc.parent
    if not anc.is_dir():
        raise OutputError(f"{folder}: cannot create it: {anc} is not a folder")
    _probe(anc, f"{folder}: cannot create it: ")


def _outside_package(folder: Path) -> None:
    package = Path(__file__).resolve().parent
    where = folder.resolve()
    if where == package or package in where.parents:
        raise OutputError(f"{folder}: is inside the installed triggering package ({package}); "
                          "choose an output folder outside it (default: results/<name>)")


def _probe(folder: Path, prefix: str = "") -> None:
    """Write access by trying (os.access is wrong on read-only mounts
    seen through some file systems, and for root)."""
    try:
        os.rmdir(_mkdtemp(folder, ".triggering-probe-"))
    except OSError as exc:
        raise OutputError(f"{prefix or str(folder) + ': '}cannot write in {folder}: "
                          f"{exc.strerror}") from None


def _check_replaceable(folder: Path, name: str, mine: set) -> None:
    p = folder / name
    if p.is_symlink() or p.exists():
        if name not in mine:
            raise OutputError(f"{p}: exists and was not written by triggering (it is not in "
                              f"{MANIFEST}); move it away or choose another output folder")
        if p.is_dir() and not p.is_symlink():
            raise OutputError(f"{p}: is a folder where triggering writes a file")


def _mkdtemp(parent: Path, prefix: str) -> Path:
    p = parent / f"{prefix}{os.getpid()}-{secrets.token_hex(4)}"
    p.mkdir()
    return p


# --- writing ------------------------------------------------------------

class Stage:
    """Where the files of a result are written before the commit."""

    def __init__(self, path: Path, final: Path):
        self.dir, self.final = path, final
        self.names: list[str] = []

    def file(self, name: str) -> Path:
        """The path to write output ``name`` to (a plain file name)."""
        if not name or name != Path(name).name or name in (".", "..") or name.startswith(".triggering"):
            raise ValueError(f"an output is a plain file name, got {name!r}")
        if name not in self.names:
            self.names.append(name)
        return self.dir / name

    def final_path(self, name: str) -> Path:
        """Where ``name`` will be once committed (for messages)."""
        return self.final / name


@contextlib.contextmanager
def publish(folder: str | Path, slot: str, *, merge: bool = False, clears=()):
    """Stage a result and commit it into ``folder`` as the files of ``slot``.

    Yields a :class:`Stage`; write each output to ``stage.file(name)``.  On
    a normal exit the staged files become the slot's result (``merge``:
    added to its earlier files instead of replacing them), and
    ``clears`` (pairs of subfolder name and slot) removes results that the
    new one makes stale (a run clears its folder's ``figures`` of
    ``report``).  On an exception nothing in ``folder`` changes."""
    folder = Path(folder)
    check_writable(folder)
    exists = folder.is_dir()
    if exists:
        recover(folder)
        _remove_leftovers(folder, _STAGE)
        parent, prefix = folder, _STAGE
    else:
        folder.parent.mkdir(parents=True, exist_ok=True)
        parent, prefix = folder.parent, f".{folder.name}.tmp-"
        _remove_leftovers(parent, prefix)
    stage = Stage(parent / f"{prefix}{os.getpid()}-{secrets.token_hex(4)}", folder)
    committed = False
    try:
        stage.dir.mkdir()
        yield stage
        if exists or not _create(folder, stage, slot, clears):
            _commit(folder, stage, slot, merge, clears)
        committed = True
    finally:
        if not committed:
            with _interrupts_held():
                shutil.rmtree(stage.dir, ignore_errors=True)


def _create(folder: Path, stage: Stage, slot: str, clears) -> bool:
    """A new folder: the staging folder, manifest included, renamed into
    place.  False if the folder appeared meanwhile (then commit into it)."""
    _write_json(stage.dir / MANIFEST, {"format": FORMAT, "outputs": {slot: sorted(stage.names)}})
    try:
        os.rename(stage.dir, folder)       # replaces at most an empty folder
    except OSError as exc:
        if exc.errno in (errno.EEXIST, errno.ENOTEMPTY):
            (stage.dir / MANIFEST).unlink()
            return False
        raise
    return True


def _commit(folder: Path, stage: Stage, slot: str, merge: bool, clears) -> None:
    with _locked(folder):
        recover(folder)
        old = _read_manifest(folder)
        outputs = {k: list(v) for k, v in old["outputs"].items()}
        mine = {n for files in outputs.values() for n in files}
        for n in stage.names:              # checked again: the folder may have changed meanwhile
            _check_replaceable(folder, n, mine)
        new = set(stage.names)
        before = set(outputs.get(slot, ()))
        for k in outputs:                  # a file written now belongs to this slot only
            outputs[k] = [n for n in outputs[k] if n not in new]
        outputs[slot] = sorted(new | before if merge else new)
        outputs = {k: v for k, v in outputs.items() if v}
        _write_json(stage.dir / _CONTROL, {"remove": [] if merge else sorted(before - new),
                                           "clear": [list(c) for c in clears]})
        _write_json(stage.dir / MANIFEST, {"format": FORMAT, "outputs": outputs})
        with _interrupts_held():
            os.rename(stage.dir, folder / COMMIT)          # the commit point
            try:
                _roll_forward(folder)
            except BaseException:
                _roll_forward(folder)      # once committed, finish it (every step repeats safely)
                raise


def recover(folder: str | Path) -> None:
    """Finish a commit into ``folder`` that was cut short (a no-op if there
    is none, or if the folder cannot be written)."""
    folder = Path(folder)
    if (folder / COMMIT).is_dir() and os.access(folder, os.W_OK):
        _roll_forward(folder)


def _roll_forward(folder: Path) -> None:
    c = folder / COMMIT
    if not c.is_dir():
        return
    try:
        ctl = json.loads((c / _CONTROL).read_text())
    except FileNotFoundError:
        ctl = {"remove": [], "clear": []}
    for entry in os.scandir(c):
        if entry.name not in (MANIFEST, _CONTROL):
            os.replace(entry.path, folder / entry.name)
    for n in ctl["remove"]:
        p = folder / n
        if p.is_symlink() or p.is_file():
            p.unlink(missing_ok=True)
    for sub, slot in ctl["clear"]:
        _clear_slot(folder / sub, slot)
    if (c / MANIFEST).exists():
        os.replace(c / MANIFEST, folder / MANIFEST)
    (c / _CONTROL).unlink(missing_ok=True)
    c.rmdir()


def _clear_slot(folder: Path, slot: str) -> None:
    """Remove the files of ``slot`` from ``folder`` (and the folder, if
    nothing is left in it)."""
    if not folder.is_dir() or folder.is_symlink():
        return
    m = _read_manifest(folder)
    files = m["outputs"].pop(slot, None)
    if files is None:
        return
    for n in files:
        p = folder / n
        if p.is_symlink() or p.is_file():
            p.unlink(missing_ok=True)
    if m["outputs"]:
        tmp = folder / (MANIFEST + ".tmp")
        _write_json(tmp, m)
        os.replace(tmp, folder / MANIFEST)
    else:
        (folder / MANIFEST).unlink(missing_ok=True)
        with contextlib.suppress(OSError):
            folder.rmdir()                 # only if the user left nothing in it


def _remove_leftovers(parent: Path, prefix: str) -> None:
    """Staging folders of processes that died before their commit."""
    try:
        entries = [e for e in os.scandir(parent) if e.name.startswith(prefix) and e.is_dir()]
    except OSError:
        return
    for e in entries:
        pid = e.name[len(prefix):].split("-")[0]
        if pid.isdigit() and not _alive(int(pid)):
            shutil.rmtree(e.path, ignore_errors=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@contextlib.contextmanager
def _locked(folder: Path):
    """Two commits into one folder, one after the other (flock on the
    folder itself: no lock file to leave behind)."""
    import fcntl
    fd = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


@contextlib.contextmanager
def _interrupts_held():
    """Ctrl-C waits until the block is done, then raises KeyboardInterrupt."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []
    previous = signal.signal(signal.SIGINT, lambda *a: caught.append(a))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if caught:                             # deliver it as the previous handler would have
        if callable(previous):
            previous(*caught[0])
        elif previous == signal.SIG_DFL:
            os.kill(os.getpid(), signal.SIGINT)
