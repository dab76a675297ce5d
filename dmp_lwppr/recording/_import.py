"""What every importer shares: the input file check and the conversion of errors.

An input must be a regular file within :func:`dmp_lwppr.recording._limits.max_bytes`
(divided by a parsing factor for text formats); a demonstration built from a file's
content that fails validation becomes a :class:`~._h5fields.FileFormatError` naming the
file.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from . import _files
from ._h5fields import FileFormatError
from .demonstration import Demonstration


def _require_file(path: str | os.PathLike[str], *, size_fraction: int = 1) -> str:
    """A regular file within ``max_bytes / size_fraction`` (a FIFO or device is refused)."""
    label = os.fspath(path)
    try:
        _files.require_regular_file(label, limit=False)
        size = os.stat(label).st_size
        what = "is" if size_fraction == 1 else f"is (x {size_fraction} to parse)"
        _files.check_bytes(label, "the file", float(size) * size_fraction, what=what)
    except ValueError as exc:
        raise FileFormatError(str(exc)) from None
    return label


def _check_float_array(label: str, key: str, arr: np.ndarray) -> None:
    if arr.dtype.kind != "f" or arr.dtype.itemsize < 4:
        raise FileFormatError(
            f"{label}: array {key!r} has type {arr.dtype}, expected float32 or float64"
        )


def _as_demo(label: str, **fields: Any) -> Demonstration:
    try:
        return Demonstration(**fields)
    except ValueError as exc:
        raise FileFormatError(f"{label}: {exc}") from None
