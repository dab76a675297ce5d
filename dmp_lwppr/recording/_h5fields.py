"""Typed reads of HDF5 fields, each problem a :class:`FileFormatError` naming the field.

:func:`read_array` (numeric dataset: presence, type, shape, finite values),
:func:`read_scalar` (a scalar or string attribute), :func:`read_strings` /
:func:`write_strings` (1-D UTF-8 string datasets; ``joint_names`` must hold names the
readers accept) and :func:`require_group`. Before a dataset is read its declared size
(shape times item size) must be within :func:`dmp_lwppr.recording._limits.max_bytes`.
"""

from __future__ import annotations

from typing import Any

import h5py
import numpy as np

from dmp_lwppr._validation import joint_name_problem

from ._limits import check_bytes


class FileFormatError(ValueError):
    """A file is missing, unreadable, or does not hold what its kind requires.

    The message always names the file and, where there is one, the field and its value.
    It is a ``ValueError`` so that callers validating any input can catch one type.
    """


def file_label(obj: h5py.File | h5py.Group | h5py.Dataset) -> str:
    """The file name an open HDF5 object belongs to, for error messages."""
    try:
        return str(obj.file.filename)
    except Exception:  # noqa: BLE001 - a closed or odd object still gets a message
        return "<hdf5>"


def _declared_bytes(obj: Any) -> float:
    """Shape times item size of a low-level dataset or attribute id (a float: no overflow)."""
    n = 1.0
    for d in obj.shape or ():
        n *= float(d)
    return n * float(obj.dtype.itemsize)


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
    check_bytes(label, f"dataset {where!r}", _declared_bytes(ds.id), what="declares")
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
