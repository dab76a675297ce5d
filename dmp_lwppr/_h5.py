"""HDF5 plumbing shared by every file format of the project.

Every file written by dmp_lwppr is an HDF5 file whose root group carries three
attributes, so that any tool (``h5dump``, ``h5py``, MATLAB, ...) can tell what it holds:

- ``format``: always ``"dmp_lwppr"``;
- ``kind``: ``"demonstration"``, ``"primitive"``, ``"rollout"`` or ``"lwppr"``;
- ``schema_version``: an integer, bumped whenever the layout of that kind changes.

Files are written atomically: to a temporary file in the destination folder, renamed over
the destination only once everything has been written and closed, so an interrupted write
never leaves a half-written file and never destroys the previous one.

Reading goes through :func:`open_for_reading` and the ``read_*`` helpers, which turn every
problem (missing file, not HDF5, truncated, wrong kind or schema, missing or mistyped
dataset, NaN) into a :class:`FileFormatError` naming the file, the field and the value.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from ._files import default_file_mode

FORMAT_NAME = "dmp_lwppr"
KINDS = ("demonstration", "primitive", "rollout", "lwppr")


class FileFormatError(ValueError):
    """A file is missing, unreadable, or does not hold what its kind requires.

    The message always names the file and, where there is one, the field and its value.
    It is a ``ValueError`` so that callers validating any input can catch one type.
    """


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
        fd, tmp_name = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".tmp", dir=folder)
    except OSError as exc:
        raise FileFormatError(f"{_label(path)}: cannot write: {exc.strerror}") from None
    os.close(fd)
    try:
        with h5py.File(tmp_name, "w") as f:
            from . import __version__

            f.attrs["format"] = FORMAT_NAME
            f.attrs["kind"] = kind
            f.attrs["schema_version"] = np.int64(schema_version)
            f.attrs["created_by"] = f"dmp_lwppr {__version__}"
            yield f
        os.chmod(tmp_name, default_file_mode())  # mkstemp creates it private (0600)
        os.replace(tmp_name, dest)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp_name)
        raise


def same_file(a: str | os.PathLike[str], b: str | os.PathLike[str]) -> bool:
    """Whether two paths name the same file (existing or not).

    Parameters
    ----------
    a, b : str or os.PathLike
        Paths to compare.

    Returns
    -------
    bool
        True when both resolve to the same location.
    """
    pa, pb = Path(a), Path(b)
    if pa.exists() and pb.exists():
        return os.path.samefile(pa, pb)
    return pa.resolve() == pb.resolve()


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
    p = Path(path)
    if not p.exists():
        raise FileFormatError(f"{label}: no such file")
    if p.is_dir():
        raise FileFormatError(f"{label}: is a folder, not a file")
    try:
        is_h5 = h5py.is_hdf5(p)
    except OSError as exc:
        raise FileFormatError(f"{label}: cannot read: {exc}") from None
    if not is_h5:
        raise FileFormatError(f"{label}: not an HDF5 file")
    try:
        f = h5py.File(p, "r")
    except OSError as exc:
        raise FileFormatError(
            f"{label}: unreadable HDF5 file (truncated or corrupt): {exc}"
        ) from None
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


def file_label(obj: h5py.File | h5py.Group | h5py.Dataset) -> str:
    """The file name an open HDF5 object belongs to, for error messages."""
    try:
        return str(obj.file.filename)
    except Exception:  # noqa: BLE001 - a closed or odd object still gets a message
        return "<hdf5>"


def read_array(
    group: h5py.Group,
    name: str,
    *,
    ndim: int | None = None,
    shape: tuple[int | None, ...] | None = None,
    dtype: type | np.dtype = np.float64,
    finite: bool = True,
) -> np.ndarray:
    """Read a numeric dataset, checking its presence, type, shape and values.

    Parameters
    ----------
    group : h5py.Group
        Group that holds the dataset.
    name : str
        Dataset name inside ``group``.
    ndim : int, optional
        Required number of dimensions.
    shape : tuple of (int or None), optional
        Required shape; ``None`` entries match any length.
    dtype : numpy dtype, default float64
        Type the values are converted to. Conversion must be lossless in kind (a string
        dataset is rejected for a numeric dtype).
    finite : bool, default True
        Reject NaN and infinite values (float dtypes only).

    Returns
    -------
    numpy.ndarray
        The values, as a new in-memory array.

    Raises
    ------
    FileFormatError
        Naming the file, the dataset path and the problem.
    """
    label = file_label(group)
    where = f"{group.name.rstrip('/')}/{name}"
    if name not in group:
        raise FileFormatError(f"{label}: dataset {where!r} is missing")
    ds = group[name]
    if not isinstance(ds, h5py.Dataset):
        raise FileFormatError(f"{label}: {where!r} is a group, expected a dataset")
    target = np.dtype(dtype)
    if ds.dtype.kind not in "biuf" or (target.kind in "iu" and ds.dtype.kind == "f"):
        raise FileFormatError(f"{label}: dataset {where!r} has type {ds.dtype}, expected {target}")
    try:
        arr = np.array(ds[()], dtype=target)
    except (OSError, ValueError, TypeError) as exc:
        raise FileFormatError(f"{label}: dataset {where!r} cannot be read: {exc}") from None
    if ndim is not None and arr.ndim != ndim:
        raise FileFormatError(
            f"{label}: dataset {where!r} has shape {arr.shape}, expected {ndim} dimension(s)"
        )
    if shape is not None:
        if arr.ndim != len(shape) or any(
            s is not None and s != a for s, a in zip(shape, arr.shape, strict=True)
        ):
            want = "(" + ", ".join("*" if s is None else str(s) for s in shape) + ")"
            raise FileFormatError(
                f"{label}: dataset {where!r} has shape {arr.shape}, expected {want}"
            )
    if finite and target.kind == "f" and not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise FileFormatError(
            f"{label}: dataset {where!r} has a non-finite value {float(arr[tuple(bad)])!r} at index {tuple(bad.tolist())}"
        )
    return arr


def read_scalar(group: h5py.Group, name: str, kind: type = float) -> Any:
    """Read a scalar attribute of ``group`` as ``float``, ``int``, ``bool`` or ``str``.

    Parameters
    ----------
    group : h5py.Group
        Group whose attribute is read.
    name : str
        Attribute name.
    kind : type
        ``float``, ``int``, ``bool`` or ``str``.

    Returns
    -------
    float, int, bool or str

    Raises
    ------
    FileFormatError
        If the attribute is missing or of the wrong type, naming file and attribute.
    """
    label = file_label(group)
    where = f"{group.name.rstrip('/')}@{name}"
    if name not in group.attrs:
        raise FileFormatError(f"{label}: attribute {where!r} is missing")
    value = group.attrs[name]
    if kind is str:
        if isinstance(value, bytes):
            value = value.decode("utf-8", "replace")
        if not isinstance(value, str):
            raise FileFormatError(f"{label}: attribute {where!r} is {value!r}, expected a string")
        return value
    arr = np.asarray(value)
    if arr.shape != () or arr.dtype.kind not in "biuf":
        raise FileFormatError(
            f"{label}: attribute {where!r} is {value!r}, expected a {kind.__name__}"
        )
    if kind is bool:
        return bool(arr)
    if kind is int:
        if arr.dtype.kind == "f" and float(arr) != int(arr):
            raise FileFormatError(
                f"{label}: attribute {where!r} is {value!r}, expected an integer"
            )
        return int(arr)
    out = float(arr)
    if not np.isfinite(out):
        raise FileFormatError(f"{label}: attribute {where!r} is {out!r}, expected a finite number")
    return out


def read_strings(group: h5py.Group, name: str, length: int | None = None) -> list[str]:
    """Read a 1-D dataset of UTF-8 strings.

    Parameters
    ----------
    group : h5py.Group
        Group that holds the dataset.
    name : str
        Dataset name.
    length : int, optional
        Required number of strings.

    Returns
    -------
    list of str

    Raises
    ------
    FileFormatError
        If missing, not strings, or of the wrong length.
    """
    label = file_label(group)
    where = f"{group.name.rstrip('/')}/{name}"
    if name not in group or not isinstance(group[name], h5py.Dataset):
        raise FileFormatError(f"{label}: dataset {where!r} is missing")
    ds = group[name]
    if ds.dtype.kind not in "OSU" or ds.ndim != 1:
        raise FileFormatError(
            f"{label}: dataset {where!r} must be a 1-D array of strings, got {ds.dtype} {ds.shape}"
        )
    try:
        values = [v.decode("utf-8") if isinstance(v, bytes) else str(v) for v in ds[()]]
    except (OSError, UnicodeDecodeError) as exc:
        raise FileFormatError(f"{label}: dataset {where!r} cannot be read: {exc}") from None
    if length is not None and len(values) != length:
        raise FileFormatError(
            f"{label}: dataset {where!r} has {len(values)} names, expected {length}"
        )
    return values


def write_strings(group: h5py.Group, name: str, values: list[str] | tuple[str, ...]) -> None:
    """Write a 1-D dataset of UTF-8 strings (variable length)."""
    group.create_dataset(
        name, data=np.array(list(values), dtype=object), dtype=h5py.string_dtype("utf-8")
    )


def require_group(group: h5py.Group, name: str) -> h5py.Group:
    """Return sub-group ``name`` or raise a :class:`FileFormatError` naming it."""
    label = file_label(group)
    where = f"{group.name.rstrip('/')}/{name}"
    if name not in group or not isinstance(group[name], h5py.Group):
        raise FileFormatError(f"{label}: group {where!r} is missing")
    return group[name]
