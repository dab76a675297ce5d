"""The resource limit, and the checks every input file passes before it is read.

:func:`max_bytes` is the largest amount of data a reader may allocate for one input, or a
command for one result (``DMP_LWPPR_MAX_BYTES``, default :data:`DEFAULT_MAX_BYTES`; the
command line's ``--max-bytes`` sets it). :func:`check_bytes` refuses a declared size above
it *before* anything is read or allocated, with one line naming the file, the field and
the value. Inputs must be regular files (:func:`require_regular_file`): a FIFO, a device
or ``/dev/zero`` would hang or never end.
"""

from __future__ import annotations

import math
import os
import stat

#: Default of :func:`max_bytes`: 1 GiB.
DEFAULT_MAX_BYTES = 1 << 30

#: Environment variable that sets :func:`max_bytes` (bytes; suffixes K, M, G, T accepted).
MAX_BYTES_ENV = "DMP_LWPPR_MAX_BYTES"

_SUFFIXES = {"": 1, "K": 1 << 10, "M": 1 << 20, "G": 1 << 30, "T": 1 << 40}


class LimitError(ValueError):
    """A declared size is above :func:`max_bytes`; the message names file, field, value."""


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
