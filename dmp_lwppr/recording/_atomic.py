"""Output paths, file modes, and the one atomic single-file write.

- **Outputs** are absent or regular files (:func:`check_output_path`); an existing file
  keeps its permission bits (:func:`output_mode`), a new one gets the mode ``open()``
  would give it (:func:`default_file_mode`).
- **Atomic writes.** :func:`atomic_path` yields a temporary path beside the destination
  and renames it over the destination only when the ``with`` block ends without an
  error; on any failure (a full disk included) the temporary file is removed, the
  destination is untouched, and the ``OSError`` names the destination.
  :func:`write_bytes_atomic` writes bytes through it. Every single-file output of the
  project (HDF5 files, ``.rrd`` recordings, screenshots, PNG frames) goes through one of
  the two; sets of outputs committed together use :class:`~._files.OutputSet`.
- **Read-modify-write** of one file (``record --append``) holds :func:`folder_lock`.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import stat
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

from ._limits import _file_type

#: Seconds :func:`folder_lock` waits for another writer (``DMP_LWPPR_LOCK_TIMEOUT``).
DEFAULT_LOCK_TIMEOUT = 60.0


class OutputError(ValueError):
    """An output path cannot be written (a device, a folder, an input, ...)."""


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


@contextlib.contextmanager
def atomic_path(dest: str | os.PathLike[str]) -> Iterator[Path]:
    """A temporary path that replaces ``dest`` when the ``with`` block ends cleanly.

    The temporary file is created empty (mode ``0600``) in the destination's folder, so
    the final move is a rename on one file system; its name keeps the destination's
    suffix (``.{stem}.XXXXXXXX.tmp{suffix}``), so writers that choose the format from
    the extension (Pillow) still do. When the block ends without an error the file is
    flushed to disk, given :func:`output_mode` of ``dest`` and renamed over ``dest``. On
    any error the temporary file is removed and ``dest`` is left as it was.

    Parameters
    ----------
    dest : str or os.PathLike
        The final path; its folder must exist. An existing regular file there is
        replaced; a device, FIFO or folder is refused.

    Yields
    ------
    pathlib.Path
        Where to write the output (an existing, empty file: open it for writing).

    Raises
    ------
    OutputError
        If ``dest`` exists and is not a regular file.
    OSError
        Any ``OSError`` of the writer or of the rename, re-raised with ``filename`` set
        to ``dest`` (never the temporary name).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> dest = pathlib.Path(tempfile.mkdtemp()) / "out.txt"
    >>> with atomic_path(dest) as tmp:
    ...     _ = tmp.write_text("all or nothing")
    >>> dest.read_text()
    'all or nothing'
    """
    dest = Path(dest)
    check_output_path(dest)
    mode = output_mode(dest)
    folder = dest.parent if str(dest.parent) else Path(".")
    try:
        fd, name = tempfile.mkstemp(
            prefix=f".{dest.stem}.", suffix=f".tmp{dest.suffix}", dir=folder
        )
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror, os.fspath(dest)) from None
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        fd = os.open(tmp, os.O_RDONLY)  # a failed flush (a full disk) is an error here
        try:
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


def write_bytes_atomic(dest: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``dest`` through a temporary file and a rename (:func:`atomic_path`).

    The temporary file is removed on any failure (a full disk included), and the
    destination keeps its permission bits if it exists.

    Parameters
    ----------
    dest : str or os.PathLike
        The final path; its folder must exist.
    data : bytes
        The whole content.

    Raises
    ------
    OSError
        With ``filename`` set to ``dest`` (never the temporary name).
    """
    with atomic_path(dest) as tmp:
        fd = os.open(tmp, os.O_WRONLY | os.O_TRUNC)
        try:
            view = memoryview(data)
            while view:
                n = os.write(fd, view)
                view = view[n:]
        finally:
            os.close(fd)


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
