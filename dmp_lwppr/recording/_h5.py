"""HDF5 plumbing shared by every file format of the project.

Every file written by dmp_lwppr is an HDF5 file whose root group carries three
attributes, so that any tool (``h5dump``, ``h5py``, MATLAB, ...) can tell what it holds:

- ``format``: always ``"dmp_lwppr"``;
- ``kind``: ``"demonstration"``, ``"primitive"``, ``"rollout"`` or ``"lwppr"``;
- ``schema_version``: an integer, bumped whenever the layout of that kind changes.

Files are written atomically: to a temporary file in the destination folder, renamed over
the destination only once everything has been written and closed, so an interrupted write
never leaves a half-written file and never destroys the previous one.

The whole file is built in memory (HDF5's ``core`` driver) and written out with plain
``os.write`` calls, so a full disk is an ordinary ``OSError`` (the temporary file is
removed and the message names the destination), never an error inside the HDF5 library.

Reading goes through :func:`open_checked` / :func:`open_for_reading` and the ``read_*``
helpers, which turn every problem (missing file, not HDF5, truncated, wrong kind or
schema, missing or mistyped dataset, NaN) into a :class:`FileFormatError` naming the file,
the field and the value. Files come from strangers, so before anything is read
:func:`scan` walks the file's links and refuses (a :class:`FileFormatError`):

- any link that is not a hard link (soft links, external links to other files, user
  links): nothing outside the file is ever opened;
- virtual datasets and datasets with external raw storage;
- declared sizes above :func:`dmp_lwppr.recording._files.max_bytes`: each dataset and attribute
  (shape times item size, whatever its compression: a gzip bomb or a sparse file is
  refused by what it declares), their total, and the allocation that the LWPPR
  dimension attributes ``n_features_in``, ``n_regression_inputs``, ``n_outputs`` imply;
- more than :data:`MAX_OBJECTS` links or :data:`MAX_ATTRIBUTES` attributes on one object.

The input itself must be a regular file no larger than the limit (a FIFO would hang).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import h5py
import numpy as np
from h5py import h5a, h5d, h5l, h5o

from dmp_lwppr._validation import joint_name_problem
from dmp_lwppr.recording import _files

FORMAT_NAME = "dmp_lwppr"
KINDS = ("demonstration", "primitive", "rollout", "lwppr")

#: Most links (groups and datasets) a file may hold.
MAX_OBJECTS = 100_000

#: Most attributes one group or dataset may carry (writers refuse more metadata too).
MAX_ATTRIBUTES = 1000

#: Receptive fields an LWPPR output set reserves when it is built (``_RFSet`` capacity).
_LWPPR_RESERVE = 8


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


def _declared_bytes(obj: Any) -> float:
    """Shape times item size of a low-level dataset or attribute id (a float: no overflow)."""
    n = 1.0
    for d in obj.shape or ():
        n *= float(d)
    return n * float(obj.dtype.itemsize)


def _check_attributes(oid: Any, where: str, label: str) -> float:
    n = h5o.get_info(oid).num_attrs
    if n > MAX_ATTRIBUTES:
        raise FileFormatError(
            f"{label}: {where!r} has {n} attributes, more than the {MAX_ATTRIBUTES} allowed"
        )
    total = 0.0
    for i in range(n):
        aid = h5a.open(oid, index=i)
        size = _declared_bytes(aid)
        _files.check_bytes(label, f"attribute {where}@{aid.name.decode('utf-8', 'replace')}",
                           size, what="declares")  # fmt: skip
        total += size
    return total


def _lwppr_bytes(oid: Any) -> float | None:
    """Bytes an LWPPR group's dimension attributes make :meth:`LWPPR.read_group` allocate."""
    dims = []
    for name in (b"n_features_in", b"n_regression_inputs", b"n_outputs"):
        if not h5a.exists(oid, name):
            return None
        aid = h5a.open(oid, name)
        if aid.shape not in ((), None) or aid.dtype.kind not in "iuf":
            return None
        buf = np.zeros((), dtype=aid.dtype)
        aid.read(buf)
        dims.append(abs(float(buf)))
    dx, du, n_out = dims
    per_rf = 2 * dx + 4 * dx * dx + 10 * du + 12 + du * du  # C, MM, V, S, CC (regressor.py)
    return 8.0 * (n_out * _LWPPR_RESERVE * per_rf + dx * dx + 2 * dx + du + n_out)


def scan(f: h5py.File, label: str | None = None) -> None:
    """Refuse a file that links elsewhere or declares more than the limit, before reading.

    Walks every link of ``f`` (``H5Lvisit``, which never follows a soft or external
    link) and checks each object's header only; see the module notes for the rules.

    Parameters
    ----------
    f : h5py.File
        An open file.
    label : str, optional
        The file name for messages (default ``f.filename``).

    Raises
    ------
    FileFormatError
        Naming the file, the HDF5 path and the offending link, layout or size.
    """
    label = label or file_label(f)
    total = _check_attributes(f.id, "/", label)
    problems: list[Exception] = []
    count = [0]
    groups: list[bytes] = []

    def visit(name: bytes, info: Any) -> int | None:
        where = "/" + name.decode("utf-8", "replace")
        count[0] += 1
        try:
            if count[0] > MAX_OBJECTS:
                raise FileFormatError(f"{label}: holds more than {MAX_OBJECTS} links")
            if info.type == h5l.TYPE_SOFT:
                target = f.id.links.get_val(name).decode("utf-8", "replace")
                raise FileFormatError(
                    f"{label}: {where!r} is a soft link (to {target!r}); only plain "
                    "datasets and groups are read"
                )
            if info.type == h5l.TYPE_EXTERNAL:
                other, obj = (v.decode("utf-8", "replace") for v in f.id.links.get_val(name))
                raise FileFormatError(
                    f"{label}: {where!r} is an external link to {obj!r} in file {other!r}; "
                    "links to other files are refused"
                )
            if info.type != h5l.TYPE_HARD:
                raise FileFormatError(f"{label}: {where!r} is a user-defined link; refused")
            oid = h5o.open(f.id, name)
            nonlocal total
            total += _check_attributes(oid, where, label)
            otype = h5o.get_info(oid).type
            if otype == h5o.TYPE_GROUP:
                groups.append(name)
            elif otype == h5o.TYPE_DATASET:
                dcpl = oid.get_create_plist()
                if dcpl.get_layout() == h5d.VIRTUAL:
                    raise FileFormatError(
                        f"{label}: dataset {where!r} is a virtual dataset (data from other "
                        "files); refused"
                    )
                if dcpl.get_external_count() > 0:
                    other = dcpl.get_external(0)[0].decode("utf-8", "replace")
                    raise FileFormatError(
                        f"{label}: dataset {where!r} keeps its data in external file "
                        f"{other!r}; refused"
                    )
                size = _declared_bytes(oid)
                _files.check_bytes(label, f"dataset {where!r} of shape {oid.shape}", size,
                                   what="declares")  # fmt: skip
                total += size
            _files.check_bytes(label, "the file's datasets and attributes", total,
                               what="declare")  # fmt: skip
        except Exception as exc:  # noqa: BLE001 - re-raised after the walk stops
            problems.append(exc)
            return 1
        return None

    f.id.links.visit(visit, info=True)
    if problems:
        exc = problems[0]
        if isinstance(exc, ValueError) and not isinstance(exc, FileFormatError):
            raise FileFormatError(str(exc)) from None
        raise exc
    for name in [b"."] + groups:
        oid = h5o.open(f.id, name)
        need = _lwppr_bytes(oid)
        if need is not None:
            where = "/" if name == b"." else "/" + name.decode("utf-8", "replace")
            try:
                _files.check_bytes(label, f"the LWPPR dimensions of {where!r} (attributes "
                                   "n_features_in, n_regression_inputs, n_outputs)", need)  # fmt: skip
            except ValueError as exc:
                raise FileFormatError(str(exc)) from None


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
    # floats are stored as float32/float64: an integer, boolean or float16 dataset is
    # most likely something else (ticks, flags, a lossy export) and is refused
    if (
        ds.dtype.kind not in "biuf"
        or (target.kind in "iu" and ds.dtype.kind not in "iu")
        or (target.kind == "f" and (ds.dtype.kind != "f" or ds.dtype.itemsize < 4))
    ):
        raise FileFormatError(
            f"{label}: dataset {where!r} has type {ds.dtype}, expected {target}"
            + (" (float32 or float64)" if target.kind == "f" else "")
        )
    _files.check_bytes(label, f"dataset {where!r}", _declared_bytes(ds.id), what="declares")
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
    """Write a 1-D dataset of UTF-8 strings (variable length).

    A ``joint_names`` dataset must hold names the readers accept (non-empty, without
    ``,`` ``=`` ``/`` or white space at either end): a file is never written that its own
    reader would refuse.

    Raises
    ------
    ValueError
        For an invalid joint name, naming it.
    """
    if name == "joint_names":
        for i, n in enumerate(values):
            problem = joint_name_problem(n)
            if problem:
                raise ValueError(f"joint_names: entry {i} is {n!r}; {problem}")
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
