"""File-system helpers with no heavy imports (the command line uses them at start-up).

This module is the one place callers import them from; it defines the sets of outputs
and re-exports the rest:

- the resource limit and the input checks (:mod:`._limits`): :func:`max_bytes`,
  :func:`check_bytes`, :func:`require_regular_file`, :class:`LimitError`;
- output paths, modes and the one atomic single-file write (:mod:`._atomic`):
  :func:`check_output_path`, :func:`output_mode`, :func:`atomic_path`,
  :func:`write_bytes_atomic`, :func:`folder_lock`;
- :func:`signal_handlers` and :class:`Terminated` (:mod:`._signals`);
- **sets of outputs** (:class:`OutputSet`), staged beside their destinations and
  committed together through a journal: a commit interrupted by a kill is rolled forward
  by the next :class:`OutputSet` that claims an output in that folder (or by
  :func:`recover`); a folder output replaces the whole folder (no stale file survives)
  if that folder is empty or an earlier output (:data:`FOLDER_MARKER`); staged files are
  removed on error, on SIGTERM/SIGHUP (the command line turns them into
  :class:`Terminated`, :func:`signal_handlers`) and at interpreter exit.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import shutil
import tempfile
import weakref
from collections.abc import Sequence
from pathlib import Path

from ._atomic import (
    DEFAULT_LOCK_TIMEOUT,
    OutputError,
    atomic_path,
    check_output_path,
    default_file_mode,
    folder_lock,
    fsync_folder,
    fsync_path,
    output_mode,
    same_file,
    write_bytes_atomic,
)
from ._limits import (
    DEFAULT_MAX_BYTES,
    MAX_BYTES_ENV,
    LimitError,
    check_bytes,
    max_bytes,
    parse_bytes,
    require_regular_file,
)
from ._signals import Terminated, _signals_blocked, signal_handlers

__all__ = [
    "DEFAULT_LOCK_TIMEOUT",
    "DEFAULT_MAX_BYTES",
    "FOLDER_MARKER",
    "MAX_BYTES_ENV",
    "LimitError",
    "OutputError",
    "OutputSet",
    "Terminated",
    "atomic_path",
    "check_bytes",
    "check_output_path",
    "default_file_mode",
    "folder_lock",
    "fsync_folder",
    "fsync_path",
    "max_bytes",
    "output_mode",
    "parse_bytes",
    "recover",
    "require_regular_file",
    "same_file",
    "signal_handlers",
    "write_bytes_atomic",
]

#: Marker file inside a folder output (``--frames``): only a folder holding it (or an
#: empty one) is replaced by a new output, so a user's own folder is never deleted.
FOLDER_MARKER = ".dmp_lwppr-output"

_JOURNAL_PREFIX = ".dmp_lwppr-commit-"
_JOURNAL_SUFFIX = ".journal"


# ----------------------------------------------------------------------------------------
# a set of outputs, committed together
# ----------------------------------------------------------------------------------------


def _remove(path: Path) -> None:
    with contextlib.suppress(OSError):
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        else:
            path.unlink()


def _discard_all(staged: list[tuple[Path, Path, bool]], made: list[Path]) -> None:
    for stage, _, _ in staged:
        _remove(stage)
    staged.clear()
    for folder in made:  # deepest first; only the ones still empty
        with contextlib.suppress(OSError):
            folder.rmdir()
    made.clear()


def _apply(stage: Path, dest: Path, folder: bool) -> None:
    """One step of a commit; does nothing if already done (``stage`` gone)."""
    if not os.path.lexists(stage):
        return
    if folder and dest.is_dir():
        old = Path(tempfile.mkdtemp(prefix=f".{dest.name}.", suffix=".old", dir=dest.parent))
        os.rename(dest, old / dest.name)
        os.rename(stage, dest)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(stage, dest)


def _seal(stage: Path, dest: Path, folder: bool) -> None:
    """Give a staged output its final modes (and a folder its marker), flushed to disk."""
    if folder:
        (stage / FOLDER_MARKER).write_text(
            "written by dmp_lwppr; the next output to this folder replaces it\n"
        )
        mode = default_file_mode()
        for item in stage.rglob("*"):
            if item.is_file():
                os.chmod(item, mode)
        os.chmod(stage, 0o777 & ~_umask())  # mkdtemp makes it 0700
    else:
        os.chmod(stage, output_mode(dest))
        fsync_path(stage)


def _is_stage_for(stage: Path, dest: Path, folder: bool) -> bool:
    """Whether ``stage`` is a staging name :meth:`OutputSet.claim` gives ``dest``, in the
    same folder and owned by this user (a journal planted by someone else cannot move
    other files)."""
    if stage.parent != dest.parent:
        return False
    if folder:
        ok = stage.name.startswith(f".{dest.name}.") and stage.name.endswith(".partial")
    else:
        ok = stage.name.startswith(f".{dest.stem}.") and stage.name.endswith(
            f".partial{dest.suffix}"
        )
    try:
        return ok and os.lstat(stage).st_uid == os.getuid()
    except OSError:
        return ok  # already moved: nothing to do for this step


def _roll_forward(journal: Path) -> bool:
    """Complete the commit described by ``journal`` unless its writer is still at it."""
    try:
        fd = os.open(journal, os.O_RDWR | os.O_NOFOLLOW)
    except OSError:
        return False
    try:
        if os.fstat(fd).st_uid != os.getuid():
            return False  # not ours: leave it alone
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            return False  # another process is committing right now
        if not os.path.exists(journal):  # completed and removed while we waited
            return False
        try:
            with open(fd, closefd=False) as fh:
                steps = json.load(fh)["steps"]
            steps = [(Path(st["stage"]), Path(st["dest"]), bool(st["folder"])) for st in steps]
        except (OSError, ValueError, KeyError, TypeError):
            return False
        if not all(_is_stage_for(*step) for step in steps):
            return False
        for step in steps:
            _apply(*step)
        for folder in {str(dest.parent) for _, dest, _ in steps}:
            fsync_folder(folder)
        os.unlink(journal)
        return True
    finally:
        os.close(fd)


def recover(folder: str | os.PathLike[str]) -> list[str]:
    """Roll forward every commit of an :class:`OutputSet` interrupted in ``folder``.

    Parameters
    ----------
    folder : str or os.PathLike

    Returns
    -------
    list of str
        The journals completed.
    """
    done = []
    with contextlib.suppress(OSError):
        for entry in os.scandir(folder):
            if entry.name.startswith(_JOURNAL_PREFIX) and entry.name.endswith(_JOURNAL_SUFFIX):
                if _roll_forward(Path(entry.path)):
                    done.append(entry.path)
    return done


class OutputSet:
    """Stage a set of outputs so that they appear all together, or not at all.

    Each output is written to a hidden staging path in its destination folder (same file
    system, so the final move is a rename). :meth:`commit` writes a journal listing the
    moves (atomically, fsynced), makes them (a folder output replaces the whole folder, so
    no stale file survives), then deletes the journal: a kill in between leaves the
    journal, and the next :class:`OutputSet` claiming an output in that folder (or
    :func:`recover`) completes the moves. Leaving the ``with`` block without committing,
    an exception, :class:`Terminated` or the end of the interpreter remove every staged
    file.

    Parameters
    ----------
    inputs : sequence of path
        Files the command reads; an output naming one of them is refused.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with OutputSet() as out:
    ...     a, b = out.claim(d / "a.txt"), out.claim(d / "b.txt")
    ...     _ = a.write_text("1"), b.write_text("2")
    ...     out.commit()
    >>> sorted(p.name for p in d.iterdir())
    ['a.txt', 'b.txt']
    """

    def __init__(self, inputs: Sequence[str | os.PathLike[str]] = ()) -> None:
        self._inputs = [os.fspath(p) for p in inputs]
        self._staged: list[tuple[Path, Path, bool]] = []
        self._made: list[Path] = []
        self._finalizer = weakref.finalize(self, _discard_all, self._staged, self._made)

    def make_folder(self, folder: str | os.PathLike[str]) -> Path:
        """Create ``folder`` (and its parents) if needed; removed again, if still empty,
        when the set is discarded.

        Raises
        ------
        OutputError
            If it exists and is not a folder, or cannot be created.
        """
        p = Path(folder)
        if p.is_dir():
            return p
        if os.path.lexists(p):
            raise OutputError(f"{os.fspath(p)}: is a file; expected a folder")
        missing = [q for q in [p, *p.parents] if not q.exists()]
        try:
            p.mkdir(parents=True)
        except OSError as exc:
            raise OutputError(
                f"{os.fspath(p)}: cannot create the folder: {exc.strerror}"
            ) from None
        self._made.extend(missing)  # deepest first
        return p

    @property
    def destinations(self) -> list[Path]:
        """The claimed destinations, in order."""
        return [dest for _, dest, _ in self._staged]

    def claim(self, dest: str | os.PathLike[str], *, folder: bool = False) -> Path:
        """Check ``dest`` and return the staging path to write it to.

        Parameters
        ----------
        dest : str or os.PathLike
            The final path.
        folder : bool, default False
            The output is a folder (the staging path is an empty folder).

        Returns
        -------
        pathlib.Path
            Where to write; for a file it does not exist yet.

        Raises
        ------
        OutputError
            If ``dest`` is an input, claimed twice, in a missing or read-only folder, or
            an existing device, FIFO, or folder/file of the wrong sort.
        """
        label = os.fspath(dest)
        for src in self._inputs:
            if same_file(src, label):
                raise OutputError(f"{label}: output would overwrite the input {src}")
        for other in self.destinations:
            if same_file(other, label):
                raise OutputError(f"{label}: the same path is given for two outputs")
        p = Path(label)
        parent = p.parent if str(p.parent) else Path(".")
        if not parent.is_dir():
            raise OutputError(f"{label}: cannot write, folder {str(parent)!r} does not exist")
        check_output_path(p, folder=folder)
        if folder and p.is_dir() and any(p.iterdir()) and not (p / FOLDER_MARKER).exists():
            raise OutputError(
                f"{label}: the folder exists and is not empty, and is not an earlier output "
                f"(no {FOLDER_MARKER} file): choose a new or empty folder"
            )
        if not os.access(parent, os.W_OK):
            raise OutputError(f"{label}: cannot write, folder {str(parent)!r} is not writable")
        recover(parent)
        if folder:
            stage = Path(tempfile.mkdtemp(prefix=f".{p.name}.", suffix=".partial", dir=parent))
        else:
            fd, name = tempfile.mkstemp(
                prefix=f".{p.stem}.", suffix=f".partial{p.suffix}", dir=parent
            )
            os.close(fd)
            os.unlink(name)  # writers create it themselves; the name is reserved for us
            stage = Path(name)
        self._staged.append((stage, p.absolute(), folder))
        return stage

    def relabel(self, text: str) -> str:
        """``text`` with every staging path replaced by its destination (for messages)."""
        for stage, dest, _ in self._staged:
            for form in (str(stage), stage.name):
                text = text.replace(form, str(dest) if form == str(stage) else dest.name)
        return text

    def commit(self) -> None:
        """Move every staged output into place, all together (see the class notes).

        Raises
        ------
        RuntimeError
            If a writer did not produce its staging file (nothing is moved then).
        """
        for stage, dest, _ in self._staged:
            if not os.path.lexists(stage):
                raise RuntimeError(f"{dest}: the writer did not produce {stage}")
        if not self._staged:
            self._made.clear()
            return
        for stage, dest, folder in self._staged:
            _seal(stage, dest, folder)
        steps = [{"stage": str(s.absolute()), "dest": str(d), "folder": f}
                 for s, d, f in self._staged]  # fmt: skip
        folder0 = self._staged[0][1].parent
        with _signals_blocked():
            fd, tmp = tempfile.mkstemp(prefix=".dmp_lwppr-journal.", suffix=".tmp", dir=folder0)
            journal = None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX)
                os.write(fd, json.dumps({"steps": steps}).encode())
                os.fsync(fd)
                journal = Path(tmp).with_name(
                    _JOURNAL_PREFIX + Path(tmp).name.split(".")[-2] + _JOURNAL_SUFFIX
                )
                os.rename(tmp, journal)
                fsync_folder(folder0)
                for stage, dest, folder in self._staged:
                    _apply(stage, dest, folder)
                for parent in {str(d.parent) for _, d, _ in self._staged}:
                    fsync_folder(parent)
                os.unlink(journal)
            except BaseException:
                with contextlib.suppress(OSError):
                    os.unlink(tmp)
                raise
            finally:
                os.close(fd)
        self._staged.clear()
        self._made.clear()

    def discard(self) -> None:
        """Remove every staged output (nothing is committed), and the folders
        :meth:`make_folder` created if they are empty."""
        _discard_all(self._staged, self._made)

    def __enter__(self) -> OutputSet:
        return self

    def __exit__(self, *exc: object) -> None:
        self.discard()


def _umask() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return umask
