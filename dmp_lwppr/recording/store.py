"""The ``demonstration`` HDF5 layout (schema version 1): one file, several demonstrations.

Layout (also in ``docs/formats.md``): the root dataset ``names`` lists the
demonstrations in order; each is the group ``demonstrations/<name>`` with datasets ``t``
(N,) in seconds, ``positions`` (N, J), ``joint_names`` (J,), ``units`` (J,), optional
``velocities`` (N, J), the attribute ``source`` and a group ``metadata`` whose
attributes are the free-form scalars. Written atomically through
:func:`~._h5.atomic_write`; read through :func:`~._h5.open_for_reading`, so every
problem is a :class:`~._h5fields.FileFormatError` naming the file and the field.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import h5py
import numpy as np

from . import _h5
from ._checks import _MetaValue
from ._h5fields import FileFormatError
from .demonstration import Demonstration

__all__ = [
    "DEMONSTRATION_SCHEMA_VERSION",
    "load_demonstration",
    "load_demonstrations",
    "save_demonstrations",
]

#: Schema version of the ``demonstration`` HDF5 layout written by this module.
DEMONSTRATION_SCHEMA_VERSION = 1


def save_demonstrations(path: str | os.PathLike[str], demos: Sequence[Demonstration]) -> None:
    """Write several demonstrations to one HDF5 file (atomically).

    Parameters
    ----------
    path : str or os.PathLike
        Destination; replaced only if the whole write succeeds.
    demos : sequence of Demonstration
        At least one; their names must be unique. Order is kept.

    Raises
    ------
    ValueError
        If ``demos`` is empty, holds something else or repeats a name.
    FileFormatError
        If the destination folder does not exist or is not writable.
    """
    demos = list(demos)
    if not demos:
        raise ValueError("demos: at least one demonstration is needed")
    for i, d in enumerate(demos):
        if not isinstance(d, Demonstration):
            raise ValueError(f"demos: entry {i} is a {type(d).__name__}, not a Demonstration")
    names = [d.name for d in demos]
    if len(set(names)) != len(names):
        raise ValueError(f"demos: names must be unique, got {names}")
    with _h5.atomic_write(path, "demonstration", DEMONSTRATION_SCHEMA_VERSION) as f:
        _h5.write_strings(f, "names", names)
        root = f.create_group("demonstrations")
        for d in demos:
            g = root.create_group(d.name)
            g.create_dataset("t", data=d.t)
            g.create_dataset("positions", data=d.positions)
            _h5.write_strings(g, "joint_names", d.joint_names)
            _h5.write_strings(g, "units", d.units)
            if d.velocities is not None:
                g.create_dataset("velocities", data=d.velocities)
            g.attrs["source"] = d.source
            meta = g.create_group("metadata")
            for k, v in d.metadata.items():
                meta.attrs[k] = v


def load_demonstrations(path: str | os.PathLike[str]) -> list[Demonstration]:
    """Read every demonstration of a demonstration file, in stored order.

    Parameters
    ----------
    path : str or os.PathLike
        A file written by :func:`save_demonstrations` or :meth:`Demonstration.save`.

    Returns
    -------
    list of Demonstration

    Raises
    ------
    FileFormatError
        If the file is not a valid demonstration file; the message names file and field.
    """
    with _h5.open_for_reading(path, "demonstration", (DEMONSTRATION_SCHEMA_VERSION,)) as f:
        return [_read_one(f, n, path) for n in _read_index(f, path)]


def load_demonstration(path: str | os.PathLike[str], name: str | None = None) -> Demonstration:
    """Read one demonstration from a demonstration file (:meth:`Demonstration.load`).

    Parameters
    ----------
    path : str or os.PathLike
        A file written by :meth:`save` or :func:`save_demonstrations`.
    name : str, optional
        Which demonstration; may be omitted when the file holds exactly one.

    Returns
    -------
    Demonstration

    Raises
    ------
    FileFormatError
        If the file is not a valid demonstration file, if ``name`` is not in it, or if
        ``name`` is omitted and it holds several.
    """
    with _h5.open_for_reading(path, "demonstration", (DEMONSTRATION_SCHEMA_VERSION,)) as f:
        names = _read_index(f, path)
        if name is None:
            if len(names) != 1:
                raise FileFormatError(
                    f"{os.fspath(path)}: holds {len(names)} demonstrations "
                    f"({', '.join(names)}); choose one by name"
                )
            name = names[0]
        elif name not in names:
            raise FileFormatError(
                f"{os.fspath(path)}: no demonstration named {name!r} "
                f"(it holds: {', '.join(names)})"
            )
        return _read_one(f, name, path)


def _read_index(f: h5py.File, path: str | os.PathLike[str]) -> list[str]:
    label = os.fspath(path)
    names = _h5.read_strings(f, "names")
    if not names:
        raise FileFormatError(f"{label}: dataset '/names' is empty")
    if len(set(names)) != len(names):
        raise FileFormatError(f"{label}: dataset '/names' repeats a name: {names}")
    root = _h5.require_group(f, "demonstrations")
    if set(root) != set(names):
        raise FileFormatError(
            f"{label}: dataset '/names' lists {names}, but group '/demonstrations' holds "
            f"{sorted(root)}"
        )
    for n in names:
        if not n or "/" in n or n in (".", ".."):
            raise FileFormatError(f"{label}: dataset '/names' holds an invalid name {n!r}")
        _h5.require_group(root, n)
    return names


def _read_one(f: h5py.File, name: str, path: str | os.PathLike[str]) -> Demonstration:
    label = os.fspath(path)
    g = _h5.require_group(_h5.require_group(f, "demonstrations"), name)
    t = _h5.read_array(g, "t", ndim=1)
    joint_names = _h5.read_strings(g, "joint_names")
    shape = (t.shape[0], len(joint_names))
    positions = _h5.read_array(g, "positions", shape=shape)
    units = _h5.read_strings(g, "units", length=len(joint_names))
    velocities = _h5.read_array(g, "velocities", shape=shape) if "velocities" in g else None
    source = _h5.read_scalar(g, "source", str)
    meta: dict[str, Any] = {}
    if "metadata" in g:
        for k, v in _h5.require_group(g, "metadata").attrs.items():
            meta[k] = _attr_value(v, label, f"{g.name}/metadata@{k}")
    try:
        return Demonstration(
            t,
            positions,
            joint_names,
            units=units,
            source=source,
            metadata=meta,
            velocities=velocities,
            name=name,
        )
    except ValueError as exc:
        raise FileFormatError(f"{label}: demonstration {name!r}: {exc}") from None


def _attr_value(v: Any, label: str, where: str) -> _MetaValue:
    if isinstance(v, bytes):
        try:
            return v.decode("utf-8")
        except UnicodeDecodeError:
            raise FileFormatError(f"{label}: attribute {where!r} is not UTF-8 text") from None
    if isinstance(v, np.ndarray) and v.shape == ():
        v = v[()]
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, bool | int | float | str):
        return v
    raise FileFormatError(f"{label}: attribute {where!r} is {v!r}, expected a scalar or string")
