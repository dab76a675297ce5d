"""Checks of a demonstration's fields; each error names the field and the value.

Pure functions used by :class:`~.demonstration.Demonstration` when it is constructed:
time stamps (finite, strictly increasing, at least 2), joint names (unique, non-empty,
no ``,`` ``=`` ``/``), units (``"rad"`` or ``"m"`` per joint), metadata (a dict of
scalars and strings that fits the HDF5 attribute limit) and the demonstration's name.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from dmp_lwppr._validation import as_float_array, check_times, joint_name_problem

from ._h5scan import MAX_ATTRIBUTES

#: Units a joint coordinate may have.
UNITS = ("rad", "m")

_MetaValue = str | int | float | bool


def _check_time(t: Any) -> np.ndarray:
    arr = as_float_array("t", t, ndim=1, min_rows=2)
    check_times("t", arr)
    steps = np.diff(arr)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise ValueError(
            f"t: not strictly increasing at index {i} ({arr[i - 1]:.6g} -> {arr[i]:.6g})"
        )
    return arr


def _check_names(joint_names: Any, n_joints: int | None = None) -> tuple[str, ...]:
    if isinstance(joint_names, str) or not isinstance(joint_names, Iterable):
        raise ValueError(f"joint_names: expected a sequence of strings, got {joint_names!r}")
    names = tuple(joint_names)
    for i, n in enumerate(names):
        problem = joint_name_problem(n)
        if problem:
            raise ValueError(f"joint_names: entry {i} is {n!r}; {problem}")
    if not names:
        raise ValueError("joint_names: must name at least one joint, got an empty sequence")
    seen: set[str] = set()
    for n in names:
        if n in seen:
            raise ValueError(f"joint_names: {n!r} appears more than once")
        seen.add(n)
    if n_joints is not None and len(names) != n_joints:
        raise ValueError(
            f"joint_names: {len(names)} names for {n_joints} position column(s): {list(names)}"
        )
    return names


def _check_units(units: Any, n_joints: int) -> tuple[str, ...]:
    if isinstance(units, str):
        units = (units,) * n_joints
    if not isinstance(units, Iterable):
        raise ValueError(f"units: expected 'rad', 'm' or a sequence of them, got {units!r}")
    out = tuple(units)
    if len(out) != n_joints:
        raise ValueError(f"units: {len(out)} entries for {n_joints} joint(s): {list(out)}")
    for i, u in enumerate(out):
        if u not in UNITS:
            raise ValueError(f"units: entry {i} is {u!r}, expected one of {UNITS}")
    return out


def _check_metadata(metadata: Mapping[str, Any] | None) -> dict[str, _MetaValue]:
    if metadata is None:
        return {}
    if not isinstance(metadata, Mapping):
        raise ValueError(f"metadata: expected a dict of scalars and strings, got {metadata!r}")
    if len(metadata) > MAX_ATTRIBUTES:
        raise ValueError(
            f"metadata: {len(metadata)} entries, more than the {MAX_ATTRIBUTES} allowed"
        )
    out: dict[str, _MetaValue] = {}
    for k, v in metadata.items():
        if not isinstance(k, str) or not k or "/" in k:
            raise ValueError(f"metadata: key {k!r} must be a non-empty string without '/'")
        if isinstance(v, np.generic):
            v = v.item()
        if isinstance(v, bool | int | str):
            out[k] = v
        elif isinstance(v, float):
            if not math.isfinite(v):
                raise ValueError(f"metadata[{k!r}]: {v!r} is not finite")
            out[k] = v
        else:
            raise ValueError(f"metadata[{k!r}]: {v!r} is not a scalar or a string")
    return out


def _check_name(name: Any) -> str:
    if not isinstance(name, str) or not name or "/" in name or name in (".", ".."):
        raise ValueError(f"name: {name!r} must be a non-empty string without '/'")
    return name
