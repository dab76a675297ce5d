"""File-system helpers with no heavy imports (the command line uses them at start-up).

- **Resource limit.** :func:`max_bytes` is the largest amount of data a reader may
  allocate for one input, or a command for one result (``DMP_LWPPR_MAX_BYTES``, default
  :data:`DEFAULT_MAX_BYTES`; the command line's ``--max-bytes`` sets it).
  :func:`check_bytes` refuses a declared size above it *before* anything is read or
  allocated, with one line naming the file, the field and the value.
- **Inputs** must be regular files (:func:`require_regular_file`): a FIFO, a device or
  ``/dev/zero`` would hang or never end.
- **Outputs** are absent or regular files (:func:`check_output_path`); an existing file
  keeps its permission bits (:func:`output_mode`).
- **Sets of outputs** (:class:`OutputSet`) are staged beside their destinations and
  committed together through a journal: a commit interrupted by a kill is rolled forward
  by the next :class:`OutputSet` that claims an output in that folder (or by
  :func:`recover`); a folder output replaces the whole folder (no stale file survives)
  if that folder is empty or an earlier output (:data:`FOLDER_MARKER`); staged files are removed on error, on SIGTERM/SIGHUP (the command
  line turns them into :class:`Terminated`, :func:`signal_handlers`) and at interpreter exit.
- **Read-modify-write** of one file (``record --append``) holds :func:`folder_lock`.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import math
import os
import shutil
import signal
import stat
import tempfile
import time
import weakref
from collections.abc import Iterator, Sequence
from pathlib import Path

#: Default of :func:`max_bytes`: 1 GiB.
DEFAULT_MAX_BYTES = 1 << 30

#: Environment variable that sets :func:`max_bytes` (bytes; suffixes K, M, G, T accepted).
MAX_BYTES_ENV = "DMP_LWPPR_MAX_BYTES"

#: Seconds :func:`folder_lock` waits for another writer (``DMP_LWPPR_LOCK_TIMEOUT``).
DEFAULT_LOCK_TIMEOUT = 60.0

#: Marker file inside a folder output (``--frames``): only a folder holding it (or an
#: empty one) is replaced by a new output, so a user's own folder is never deleted.
FOLDER_MARKER = ".dmp_lwppr-output"

_JOURNAL_PREFIX = ".dmp_lwppr-commit-"
_JOURNAL_SUFFIX = ".journal"
_SUFFIXES = {"": 1, "K": 1 << 10, "M": 1 << 20, "G": 1 << 30, "T": 1 << 40}


class LimitError(ValueError):
    """A declared size is above :func:`max_bytes`; the message names file, field, value."""


class OutputError(ValueError):
    """An output path cannot be written (a device, a folder, an input, ...)."""


class Terminated(Exception):
    """SIGTERM or SIGHUP arrived (see :func:`signal_handlers`)."""


def default_file_mode() -> int:
    """``0o666`` less the process umask: the mode ``open()`` would give a new file.

    Files staged with :func:`tempfile.mkstemp` are created ``0600``; outputs are given
    this mode before they are renamed into place.

    Returns
    -------
    int
        Permission bits.
    """
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def output_mode(dest: str | os.PathLike[str]) -> int:
    """The permission bits an output replacing ``dest`` gets: the existing file's, if any.

    Parameters
    ----------
    dest : str or os.PathLike
        Destination path.

    Returns
    -------
    int
        ``stat.S_IMODE`` of an existing regular file at ``dest``, else
        :func:`default_file_mode`.
    """
    try:
        st = os.stat(dest)
    except OSError:
        return default_file_mode()
    return stat.S_IMODE(st.st_mode) if stat.S_ISREG(st.st_mode) else default_file_mode()


def parse_bytes(text: str) -> int:
    """``"1e9"``, ``"512M"``, ``"4G"`` -> bytes (K/M/G/T are powers of 1024).

    Raises
    ------
    ValueError
        If ``text`` is not a positive size.
    """
    s = str(text).strip().upper().removesuffix("B").removesuffix("I")
    unit = s[-1:] if s[-1:] in _SUFFIXES and s[-1:] else ""
    try:
        value = float(s[: len(s) - len(unit)]) * _SUFFIXES[unit]
    except ValueError:
        raise ValueError(f"{text!r} is not a size in bytes (e.g. 4e9 or 4G)") from None
    if not math.isfinite(value) or value < 1:
        raise ValueError(f"{text!r} is not a positive size in bytes")
    return int(value)


def max_bytes() -> int:
    """The resource limit in bytes: ``DMP_LWPPR_MAX_BYTES`` or :data:`DEFAULT_MAX_BYTES`.

    Raises
    ------
    ValueError
        If the environment variable is set to something that is not a size.
    """
    raw = os.environ.get(MAX_BYTES_ENV)
    if not raw:
        return DEFAULT_MAX_BYTES
    try:
        return parse_bytes(raw)
    except ValueError as exc:
        raise ValueError(f"{MAX_BYTES_ENV}: {exc}") from None


def check_bytes(label: str, field: str, nbytes: float, *, what: str = "needs") -> None:
    """Refuse ``nbytes`` above :func:`max_bytes`, naming file, field and value.

    Parameters
    ----------
    label : str
        The file (or argument) concerned.
    field : str
        The field: a dataset path, an option, ...
    nbytes : float
        The declared or computed size in bytes (may be huge or infinite).
    what : str
        Verb of the message (``"declares"``, ``"needs"``).

    Raises
    ------
    LimitError
    """
    limit = max_bytes()
    if not nbytes <= limit:  # also catches NaN
        raise LimitError(
            f"{label}: {field} {what} {_human(nbytes)}, above the limit of {_human(limit)} "
            f"(raise it with --max-bytes or {MAX_BYTES_ENV})"
        )


def _human(n: float) -> str:
    if not math.isfinite(n):
        return f"{n} bytes"
    for unit, size in (("TiB", 1 << 40), ("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if n >= size:
            return f"{n / size:.4g} {unit} ({n:.4g} bytes)"
    return f"{int(n)} bytes"


def require_regular_file(path: str | os.PathLike[str], *, limit: bool = True) -> str:
    """Check that ``path`` is an existing regular file (no FIFO, device or folder).

    Parameters
    ----------
    path : str or os.PathLike
        The input.
    limit : bool, default True
        Also refuse a file larger than :func:`max_bytes` (its apparent size: a sparse
        file counts its holes).

    Returns
    -------
    str
        ``os.fspath(path)``, the label for messages.

    Raises
    ------
    ValueError
        ``LimitError`` for a file too large, else a ``ValueError`` naming the file.
    """
    label = os.fspath(path)
    try:
        st = os.stat(label)
    except FileNotFoundError:
        raise ValueError(f"{label}: no such file") from None
    except OSError as exc:
        raise ValueError(f"{label}: cannot read: {exc.strerror}") from None
    if stat.S_ISDIR(st.st_mode):
        raise ValueError(f"{label}: is a folder, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(f"{label}: is {_file_type(st.st_mode)}, not a regular file")
    if limit:
        check_bytes(label, "the file", st.st_size, what="is")
    return label


def _file_type(mode: int) -> str:
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "a special file"


def check_output_path(path: str | os.PathLike[str], *, folder: bool = False) -> None:
    """Refuse an output destination that exists and is not a regular file (or a folder).

    Raises
    ------
    OutputError
        For a device node, a FIFO, a socket, or a file where a folder is wanted (and the
        reverse); the message names the path.
    """
    label = os.fspath(path)
    try:
        st = os.stat(label)
    except FileNotFoundError:
        return
    except OSError as exc:
        raise OutputError(f"{label}: cannot write: {exc.strerror}") from None
    if stat.S_ISDIR(st.st_mode):
        if not folder:
            raise OutputError(f"{label}: is a folder; expected a file")
        return
    if not stat.S_ISREG(st.st_mode):
        raise OutputError(f"{label}: is {_file_type(st.st_mode)}; refusing to replace it")
    if folder:
        raise OutputError(f"{label}: is a file; expected a folder")


def same_file(a: str | os.PathLike[str], b: str | os.PathLike[str]) -> bool:
    """Whether two paths name the same file (existing or not)."""
    pa, pb = Path(a), Path(b)
    with contextlib.suppress(OSError):
        if pa.exists() and pb.exists():
            return os.path.samefile(pa, pb)
    return pa.resolve() == pb.resolve()


def fsync_path(path: str | os.PathLike[str]) -> None:
    """Flush a file's data, or a folder's entries (renames), to disk; ignored where unsupported."""
    with contextlib.suppress(OSError):
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def fsync_folder(folder: str | os.PathLike[str]) -> None:
    """Flush a folder's entries (renames) to disk; ignored where unsupported."""
    fsync_path(folder)


def write_bytes_atomic(dest: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``dest`` through a temporary file and a rename.

    The temporary file is removed on any failure (a full disk included), and the
    destination keeps its permission bits if it exists.

    Raises
    ------
    OSError
        With ``filename`` set to ``dest`` (never the temporary name).
    """
    dest = Path(dest)
    folder = dest.parent if str(dest.parent) else Path(".")
    check_output_path(dest)
    mode = output_mode(dest)
    fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".tmp", dir=folder)
    try:
        try:
            view = memoryview(data)
            while view:
                n = os.write(fd, view)
                view = view[n:]
            os.fsync(fd)
        finally:
            os.close(fd)
        os.chmod(tmp, mode)
        os.replace(tmp, dest)
    except OSError as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise OSError(exc.errno, exc.strerror, os.fspath(dest)) from None
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


# ----------------------------------------------------------------------------------------
# signals
# ----------------------------------------------------------------------------------------


def _raise_terminated(signum: int, _frame: object) -> None:
    raise Terminated(f"terminated by {signal.Signals(signum).name}")


@contextlib.contextmanager
def signal_handlers() -> Iterator[None]:
    """Inside the block, SIGTERM and SIGHUP raise :class:`Terminated`, so ``with`` blocks
    clean up their staged files; the previous handlers are restored after it.

    Only in the main thread (elsewhere it changes nothing).
    """
    old = {}
    with contextlib.suppress(ValueError):  # not the main thread
        for sig in (signal.SIGTERM, signal.SIGHUP):
            old[sig] = signal.signal(sig, _raise_terminated)
    try:
        yield
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)


@contextlib.contextmanager
def _signals_blocked() -> Iterator[None]:
    sigs = {signal.SIGTERM, signal.SIGHUP, signal.SIGINT}
    try:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    except (AttributeError, OSError, ValueError):
        yield
        return
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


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
                for folder in {str(d.parent) for _, d, _ in self._staged}:
                    fsync_folder(folder)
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


# ----------------------------------------------------------------------------------------
# read-modify-write
# ----------------------------------------------------------------------------------------


@contextlib.contextmanager
def folder_lock(path: str | os.PathLike[str], timeout: float | None = None) -> Iterator[None]:
    """Hold an exclusive lock (``flock``) on the folder of ``path``.

    Two ``record --append`` to one file each read the file, add a demonstration and
    write it back; holding this lock from the read to the commit serialises them, so
    neither loses the other's demonstration.

    Parameters
    ----------
    path : str or os.PathLike
        The file to be read and rewritten.
    timeout : float, optional
        Seconds to wait for another writer; default ``DMP_LWPPR_LOCK_TIMEOUT`` or
        :data:`DEFAULT_LOCK_TIMEOUT`.

    Raises
    ------
    OutputError
        If the lock is not obtained in time.
    """
    label = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(label))
    if timeout is None:
        try:
            timeout = float(os.environ.get("DMP_LWPPR_LOCK_TIMEOUT", DEFAULT_LOCK_TIMEOUT))
        except ValueError:
            timeout = DEFAULT_LOCK_TIMEOUT
    fd = os.open(folder, os.O_RDONLY)
    try:
        deadline = time.monotonic() + timeout
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except OSError as exc:
                if exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                    raise
                if time.monotonic() >= deadline:
                    raise OutputError(
                        f"{label}: another process is writing it (folder {folder!r} locked "
                        f"for {timeout:g} s); try again"
                    ) from None
                time.sleep(0.05)
        yield
    finally:
        os.close(fd)  # releases the lock
