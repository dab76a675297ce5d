"""Import a demonstration from a CSV file (a header row of names, one row per sample).

Blank lines and lines starting with ``#`` are skipped; the first remaining line is the
header. One column is the time (the first of :data:`TIME_COLUMNS`, case-insensitive,
unless named), every other column a joint. Cells are parsed all at once by numpy; only
when that fails is the first cell that is not a number looked for, to name its line and
column. The time in seconds is ``time_scale`` times the time column.
"""

from __future__ import annotations

import csv
import io
import os
import re
from collections.abc import Sequence

import numpy as np

from ._h5fields import FileFormatError
from ._import import _as_demo, _require_file
from .demonstration import Demonstration

__all__ = ["CSV_FRACTION", "TIME_COLUMNS", "from_csv"]

#: Header names recognised as the time column of a CSV file (case-insensitive).
TIME_COLUMNS = ("t", "time", "time_s")

#: A CSV file may be at most this fraction of :func:`dmp_lwppr.recording._files.max_bytes`:
#: parsing holds every cell as a Python string (11 times the file, measured on a 47 MB CSV).
CSV_FRACTION = 16

#: Line breaks of a CSV file: ``\n``, ``\r\n``, ``\r``. Not ``str.splitlines``, which also
#: breaks at ``\f``, ``\x1c``-``\x1e``, ``\x85``, ``\u2028``: a cell ``"0\x1e"`` would be read as 0.
_LINE_BREAK = re.compile(r"\r\n|\r|\n")


def from_csv(
    path: str | os.PathLike[str],
    time_column: str | None = None,
    *,
    delimiter: str | None = None,
    units: str | Sequence[str] = "rad",
    name: str = "demo",
    time_scale: float = 1.0,
) -> Demonstration:
    """Import a demonstration from a CSV file.

    The file has one header row naming the columns, then one row per sample. Lines that
    start with ``#`` and blank lines are skipped. One column is the time in seconds; every
    other column is a joint, named by its header.

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file (UTF-8).
    time_column : str, optional
        Header of the time column. If omitted, the first of ``t``, ``time``, ``time_s``
        (case-insensitive) present is used.
    delimiter : str, optional, keyword-only
        Field separator; by default the first of ``,``, ``;``, tab found in the header.
    units : str or sequence of str, default "rad", keyword-only
        Unit of the joint columns.
    name : str, default "demo", keyword-only
        Name of the demonstration.
    time_scale : float, default 1.0, keyword-only
        Factor turning the time column into seconds (0.001 for milliseconds).

    Returns
    -------
    Demonstration
        With ``source`` set to the file name.

    Raises
    ------
    FileFormatError
        If the file is missing or unreadable, has no time column, a row of the wrong
        length, a cell that is not a number (row and column named), NaN, or time stamps
        that do not increase.
    """
    label = _require_file(path, size_fraction=CSV_FRACTION)
    lines, rows = _read_rows(label, delimiter)
    header = [h.strip() for h in rows[0]]
    col = _time_column(label, header, time_column)
    joint_cols = [i for i in range(len(header)) if i != col]
    if not joint_cols:
        raise FileFormatError(f"{label}: the header {header} has no joint column")
    data = _parse_cells(label, header, rows[1:], [n for n, _ in lines[1:]])
    return _as_demo(
        label,
        t=data[:, col] * float(time_scale),
        positions=data[:, joint_cols],
        joint_names=[header[i] for i in joint_cols],
        units=units,
        source=os.path.basename(label),
        metadata={"imported_from": "csv"},
        name=name,
    )


def _read_rows(label: str, delimiter: str | None) -> tuple[list[tuple[int, str]], list[list[str]]]:
    """The data lines ``(line number, text)`` of the file, header first, and their fields."""
    try:
        with open(label, encoding="utf-8-sig", newline="") as fh:
            text = fh.read()
    except (OSError, UnicodeDecodeError) as exc:
        raise FileFormatError(f"{label}: cannot read as UTF-8 text: {exc}") from None
    lines = [
        (i + 1, line)
        for i, line in enumerate(_LINE_BREAK.split(text))
        if line.strip() and not line.lstrip().startswith("#")
    ]
    if not lines:
        raise FileFormatError(f"{label}: no header row (the file is empty)")
    if "\x00" in text:
        raise FileFormatError(f"{label}: holds a NUL byte; not a text CSV file")
    if delimiter is None:
        delimiter = next((d for d in (",", ";", "\t") if d in lines[0][1]), ",")
    try:
        rows = list(csv.reader(io.StringIO("\n".join(line for _, line in lines)),
                               delimiter=delimiter))  # fmt: skip
    except csv.Error as exc:
        raise FileFormatError(f"{label}: not a valid CSV file: {exc}") from None
    # the lines were joined with "\n": a record holds one only where a quote left open
    # swallowed the line break, and then records and lines no longer pair up
    for (line_no, _), row in zip(lines, rows, strict=False):  # rows may be fewer
        if any("\n" in field for field in row):
            raise FileFormatError(
                f"{label}: line {line_no}: a quoted field runs over the line break "
                "(an unbalanced '\"')"
            )
    return lines, rows


def _time_column(label: str, header: list[str], time_column: str | None) -> int:
    """Index of the time column: ``time_column``, else the first of :data:`TIME_COLUMNS`."""
    if time_column is not None:
        if time_column not in header:
            raise FileFormatError(
                f"{label}: time column {time_column!r} not in the header {header}"
            )
        return header.index(time_column)
    lower = [h.lower() for h in header]
    col = next((lower.index(c) for c in TIME_COLUMNS if c in lower), None)
    if col is None:
        raise FileFormatError(
            f"{label}: no time column in the header {header} "
            f"(expected one of {', '.join(TIME_COLUMNS)}, or name it)"
        )
    return col


def _parse_cells(
    label: str, header: list[str], rows: list[list[str]], line_numbers: list[int]
) -> np.ndarray:
    """The data rows as an (N, columns) float array: N >= 2, every cell a finite number."""
    for row, line_no in zip(rows, line_numbers, strict=True):
        if len(row) != len(header):
            raise FileFormatError(
                f"{label}: line {line_no} has {len(row)} fields, the header has {len(header)}"
            )
    try:  # fast path: numpy parses every cell at once
        data = np.array(rows, dtype=float).reshape(len(rows), len(header))
    except ValueError:  # find the first cell that is not a number, to name it
        data = np.empty((len(rows), len(header)))
        for r, row in enumerate(rows):
            for c, cell in enumerate(row):
                try:
                    data[r, c] = float(cell)
                except ValueError:
                    raise FileFormatError(
                        f"{label}: line {line_numbers[r]}, column {header[c]!r}: {cell!r} is "
                        "not a number"
                    ) from None
    if data.shape[0] < 2:
        raise FileFormatError(f"{label}: {data.shape[0]} data row(s); at least 2 are needed")
    bad = np.argwhere(~np.isfinite(data))
    if bad.size:
        r, c = bad[0]
        raise FileFormatError(
            f"{label}: line {line_numbers[r]}, column {header[c]!r}: non-finite value "
            f"{float(data[r, c])!r}"
        )
    return data
