"""The checks a file from a stranger passes before anything in it is read.

:func:`scan` walks every link of an open HDF5 file (``H5Lvisit``, which never follows a
soft or external link) and reads object headers only. It refuses, with a
:class:`~._h5fields.FileFormatError` naming the file, the HDF5 path and the value:

- any link that is not a hard link (soft links, external links to other files, user
  links): nothing outside the file is ever opened;
- virtual datasets and datasets with external raw storage;
- declared sizes above :func:`dmp_lwppr.recording._limits.max_bytes`: each dataset and
  attribute (shape times item size, whatever its compression: a gzip bomb or a sparse
  file is refused by what it declares), their total, and the allocation that the LWPPR
  dimension attributes ``n_features_in`` (:math:`d_x`), ``n_regression_inputs``
  (:math:`d_u`) and ``n_outputs`` imply,
  :math:`8\\,(n_\text{out} R\\,(2d_x + 4d_x^2 + 10d_u + 12 + d_u^2) + d_x^2 + 2d_x + d_u + n_\text{out})`
  bytes with :math:`R` = :data:`_LWPPR_RESERVE` receptive fields reserved per output;
- more than :data:`MAX_OBJECTS` links or :data:`MAX_ATTRIBUTES` attributes on one object.
"""

from __future__ import annotations

from typing import Any

import h5py
import numpy as np
from h5py import h5a, h5d, h5l, h5o

from ._h5fields import FileFormatError, _declared_bytes, file_label
from ._limits import check_bytes

#: Most links (groups and datasets) a file may hold.
MAX_OBJECTS = 100_000


#: Most attributes one group or dataset may carry (writers refuse more metadata too).
MAX_ATTRIBUTES = 1000


#: Receptive fields an LWPPR output set reserves when it is built (``dmp_lwppr.lwppr._model.RFSet`` capacity).
_LWPPR_RESERVE = 8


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
        check_bytes(label, f"attribute {where}@{aid.name.decode('utf-8', 'replace')}",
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


def _check_dataset(oid: Any, where: str, label: str) -> float:
    """Refuse a virtual or external dataset, or one declaring too much; its bytes."""
    dcpl = oid.get_create_plist()
    if dcpl.get_layout() == h5d.VIRTUAL:
        raise FileFormatError(
            f"{label}: dataset {where!r} is a virtual dataset (data from other files); refused"
        )
    if dcpl.get_external_count() > 0:
        other = dcpl.get_external(0)[0].decode("utf-8", "replace")
        raise FileFormatError(
            f"{label}: dataset {where!r} keeps its data in external file {other!r}; refused"
        )
    size = _declared_bytes(oid)
    check_bytes(label, f"dataset {where!r} of shape {oid.shape}", size, what="declares")
    return size


def _check_link(f: h5py.File, name: bytes, info: Any, label: str) -> tuple[float, bool]:
    """Check one link and the object it names: ``(declared bytes, is a group)``."""
    where = "/" + name.decode("utf-8", "replace")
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
    size = _check_attributes(oid, where, label)
    otype = h5o.get_info(oid).type
    if otype == h5o.TYPE_DATASET:
        size += _check_dataset(oid, where, label)
    return size, otype == h5o.TYPE_GROUP


def _check_lwppr_groups(f: h5py.File, groups: list[bytes], label: str) -> None:
    """Refuse LWPPR dimension attributes (on the root or a group) implying too much."""
    for name in [b".", *groups]:
        need = _lwppr_bytes(h5o.open(f.id, name))
        if need is not None:
            where = "/" if name == b"." else "/" + name.decode("utf-8", "replace")
            field = (
                f"the LWPPR dimensions of {where!r} "
                "(attributes n_features_in, n_regression_inputs, n_outputs)"
            )
            try:
                check_bytes(label, field, need)
            except ValueError as exc:
                raise FileFormatError(str(exc)) from None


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
    groups: list[bytes] = []
    count = 0

    def visit(name: bytes, info: Any) -> int | None:
        nonlocal total, count
        count += 1
        try:
            if count > MAX_OBJECTS:
                raise FileFormatError(f"{label}: holds more than {MAX_OBJECTS} links")
            size, is_group = _check_link(f, name, info, label)
            if is_group:
                groups.append(name)
            total += size
            check_bytes(label, "the file's datasets and attributes", total, what="declare")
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
    _check_lwppr_groups(f, groups, label)
