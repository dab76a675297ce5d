"""HDF5 plumbing shared by every file format of the project.

Every file written by dmp_lwppr is an HDF5 file whose root group carries three
attributes, so that any tool (``h5dump``, ``h5py``, MATLAB, ...) can tell what it holds:

- ``format``: always ``"dmp_lwppr"``;
- ``kind``: ``"demonstration"``, ``"primitive"``, ``"rollout"`` or ``"lwppr"``;
- ``schema_version``: an integer, bumped whenever the layout of that kind changes.

:func:`atomic_write` builds the whole file in memory (HDF5's ``core`` driver) and writes
the image with :func:`dmp_lwppr.recording._atomic.write_bytes_atomic` (a temporary file
renamed over the destination), so an interrupted write never leaves a half-written file
nor destroys the previous one, and a full disk is an ordinary ``OSError`` naming the
destination, never an error inside the HDF5 library.

Reading goes through :func:`open_checked` (any HDF5 file: a regular file within the
limit, then :func:`~._h5scan.scan`, which refuses links to elsewhere, virtual or external
datasets and declared sizes above the limit) and :func:`open_for_reading` (a dmp_lwppr
file of a given kind and schema), then the typed field readers of :mod:`._h5fields`
(re-exported here). Every problem is a :class:`FileFormatError` naming the file, the
field and the value.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

import h5py
import numpy as np

from . import _files
from ._h5fields import (
    FileFormatError,
    file_label,
    read_array,
    read_scalar,
    read_strings,
    require_group,
    write_strings,
)
from ._h5scan import MAX_ATTRIBUTES, MAX_OBJECTS, scan

__all__ = [
    "FORMAT_NAME",
    "KINDS",
    "MAX_ATTRIBUTES",
    "MAX_OBJECTS",
    "FileFormatError",
    "atomic_write",
    "file_label",
    "open_checked",
    "open_for_reading",
    "peek_kind",
    "read_array",
    "read_scalar",
    "read_strings",
    "require_group",
    "same_file",
    "scan",
    "write_strings",
]

FORMAT_NAME = "dmp_lwppr"
KINDS = ("demonstration", "primitive", "rollout", "lwppr")


def _label(path: str | os.PathLike[str]) -> str:
    return os.fspath(path)


@contextlib.contextmanager
def atomic_write(
    path: str | os.PathLike[str], kind: str, schema_version: int
) -> Iterator[h5py.File]:
    """Open a new HDF5 file for writing that appears at ``path`` only when complete.

    Parameters
    ----------
    path : str or os.PathLike
        Destination. Its folder must exist. An existing file there is replaced only if
        the whole write succeeds.
    kind : str
        One of :data:`KINDS`, stored in the root attribute ``kind``.
    schema_version : int
        Stored in the root attribute ``schema_version``.

    Yields
    ------
    h5py.File
        The open temporary file; write datasets and attributes into it.

    Raises
    ------
    FileFormatError
        If the destination folder does not exist or is not writable.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    dest = Path(path)
    folder = dest.parent if str(dest.parent) else Path(".")
    if not folder.is_dir():
        raise FileFormatError(
            f"{_label(path)}: cannot write, folder {str(folder)!r} does not exist"
        )
    try:
        _files.check_output_path(dest)
    except ValueError as exc:
        raise FileFormatError(str(exc)) from None
    # in memory: the HDF5 library never writes to disk, so a full disk cannot corrupt it
    f = h5py.File(os.fspath(dest), "w", driver="core", backing_store=False)
    try:
        from dmp_lwppr import __version__

        f.attrs["format"] = FORMAT_NAME
        f.attrs["kind"] = kind
        f.attrs["schema_version"] = np.int64(schema_version)
        f.attrs["created_by"] = f"dmp_lwppr {__version__}"
        yield f
        f.flush()
        image = f.id.get_file_image()
    finally:
        with contextlib.suppress(Exception):
            f.close()
    try:
        _files.write_bytes_atomic(dest, image)
    except OSError as exc:
        raise FileFormatError(f"{_label(path)}: cannot write: {exc.strerror}") from None


same_file = _files.same_file


def peek_kind(path: str | os.PathLike[str]) -> tuple[str, int]:
    """Return ``(kind, schema_version)`` of a dmp_lwppr file without loading it.

    Parameters
    ----------
    path : str or os.PathLike
        The file.

    Returns
    -------
    kind : str
    schema_version : int

    Raises
    ------
    FileFormatError
        If the file is missing, not HDF5, or not a dmp_lwppr file.
    """
    with open_for_reading(path) as f:
        return str(f.attrs["kind"]), int(f.attrs["schema_version"])


@contextlib.contextmanager
def open_for_reading(
    path: str | os.PathLike[str],
    kind: str | None = None,
    supported_versions: tuple[int, ...] | None = None,
) -> Iterator[h5py.File]:
    """Open a dmp_lwppr HDF5 file for reading, checking its header.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    kind : str, optional
        Required value of the ``kind`` attribute; any kind if None.
    supported_versions : tuple of int, optional
        Schema versions the caller can read; any if None.

    Yields
    ------
    h5py.File
        The open file (read-only). Low-level read errors raised inside the ``with`` block
        (a truncated file, a missing dataset) are re-raised as :class:`FileFormatError`.

    Raises
    ------
    FileFormatError
        For any problem with the file, naming the file and the field.
    """
    label = _label(path)
    with open_checked(path) as f:
        try:
            fmt = _attr_str(f, "format", label)
            if fmt != FORMAT_NAME:
                raise FileFormatError(
                    f"{label}: attribute 'format' is {fmt!r}, expected {FORMAT_NAME!r}"
                )
            file_kind = _attr_str(f, "kind", label)
            if kind is not None and file_kind != kind:
                raise FileFormatError(f"{label}: holds a {file_kind!r}, expected a {kind!r} file")
            if "schema_version" not in f.attrs:
                raise FileFormatError(f"{label}: attribute 'schema_version' is missing")
            try:
                version = int(f.attrs["schema_version"])
            except (TypeError, ValueError):
                raise FileFormatError(
                    f"{label}: attribute 'schema_version' is {f.attrs['schema_version']!r}, not an integer"
                ) from None
            if supported_versions is not None and version not in supported_versions:
                raise FileFormatError(
                    f"{label}: schema_version {version} of kind {file_kind!r} is not supported "
                    f"(this dmp_lwppr reads {', '.join(map(str, supported_versions))})"
                )
            yield f
        except FileFormatError:
            raise
        except (OSError, KeyError, RuntimeError, TypeError) as exc:
            raise FileFormatError(f"{label}: corrupt or incomplete file: {exc}") from None


@contextlib.contextmanager
def open_checked(path: str | os.PathLike[str]) -> Iterator[h5py.File]:
    """Open any HDF5 file for reading, after the checks a file from a stranger needs.

    The path must be a regular file within :func:`dmp_lwppr.recording._files.max_bytes`; the file
    must open as HDF5; then :func:`scan` refuses links to elsewhere, virtual or external
    datasets and declared sizes above the limit. Nothing is read before these checks.

    Parameters
    ----------
    path : str or os.PathLike
        The file.

    Yields
    ------
    h5py.File
        The open file (read-only); closed when the block ends. ``OSError``, ``KeyError``,
        ``RuntimeError`` and ``TypeError`` raised inside become :class:`FileFormatError`.

    Raises
    ------
    FileFormatError
        Naming the file and the problem.
    """
    label = _label(path)
    try:
        _files.require_regular_file(label)
    except ValueError as exc:
        raise FileFormatError(str(exc)) from None
    try:
        is_h5 = h5py.is_hdf5(label)
    except OSError as exc:
        raise FileFormatError(f"{label}: cannot read: {exc}") from None
    if not is_h5:
        raise FileFormatError(f"{label}: not an HDF5 file")
    try:
        f = h5py.File(label, "r")
    except OSError as exc:
        raise FileFormatError(
            f"{label}: unreadable HDF5 file (truncated or corrupt): {exc}"
        ) from None
    try:
        try:
            scan(f, label)
        except _files.LimitError as exc:
            raise FileFormatError(str(exc)) from None
        yield f
    except FileFormatError:
        raise
    except (OSError, KeyError, RuntimeError, TypeError) as exc:
        raise FileFormatError(f"{label}: corrupt or incomplete file: {exc}") from None
    finally:
        with contextlib.suppress(Exception):
            f.close()


def _attr_str(obj: h5py.File | h5py.Group, name: str, label: str) -> str:
    if name not in obj.attrs:
        raise FileFormatError(f"{label}: attribute {name!r} of {obj.name!r} is missing")
    value = obj.attrs[name]
    if isinstance(value, bytes):
        value = value.decode("utf-8", "replace")
    if not isinstance(value, str):
        raise FileFormatError(
            f"{label}: attribute {name!r} of {obj.name!r} is {value!r}, not a string"
        )
    return value
