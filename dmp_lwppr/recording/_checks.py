"""Checks of a demonstration's fields; each error names the field and the value.

Pure functions used by :class:`~.demonstration.Demonstration` when it is constructed:
time stamps (finite, strictly increasing, at least 2), joint names (unique, non-empty,
no ``,`` ``=`` ``/``), units (``"rad"`` or ``"m"`` per joint), metadata (a dict of
scalars and strings that fits the HDF5 attribute limit), the demonstration's name and
its velocities; and the time grid of :meth:`~.demonstration.Demonstration.resample`,
``t_k = t_0 + k / rate`` for ``k = 0 .. floor((t_{N-1} - t_0) rate + 1e-9 rate)``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from dmp_lwppr._validation import as_float_array, check_times, joint_name_problem

from . import _limits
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


def _check_velocities(velocities: Any, shape: tuple[int, ...]) -> np.ndarray:
    """Velocities as a float (N, J) array of the positions' ``shape`` (1-D is one joint)."""
    vel = as_float_array("velocities", velocities, ndim=(1, 2))
    if vel.ndim == 1:
        vel = vel[:, None]
    if vel.shape != shape:
        raise ValueError(f"velocities: shape {vel.shape}, expected {shape}")
    return np.array(vel, dtype=float)


def _resample_grid(
    t: np.ndarray, n_joints: int, with_velocities: bool, rate_hz: float | None, t_new: Any
) -> np.ndarray:
    """The time grid of :meth:`Demonstration.resample`: ``t[0] + k / rate_hz`` up to
    ``t[-1]`` (within 1e-9 s), or ``t_new`` checked to lie inside ``[t[0], t[-1]]``."""
    if (rate_hz is None) == (t_new is None):
        raise ValueError("resample: give exactly one of rate_hz and t_new")
    duration = float(t[-1] - t[0])
    if rate_hz is not None:
        rate = float(rate_hz)
        if not math.isfinite(rate) or rate <= 0:
            raise ValueError(f"rate_hz: {rate_hz!r} must be a positive number")
        n_f = math.floor(duration * rate + 1e-9 * rate) + 1.0
        n_arrays = 3 if with_velocities else 2  # the positions' spline, copy
        _limits.check_bytes(
            "resample",
            f"rate_hz {rate:g} Hz ({n_f:.4g} samples x {n_joints} joint(s))",
            8.0 * n_f * (1 + n_arrays * n_joints),
        )
        n = int(n_f)
        grid = t[0] + np.arange(n) / rate
        if n < 2:
            raise ValueError(f"rate_hz: {rate:g} Hz gives {n} sample(s) over {duration:.6g} s")
    else:
        grid = as_float_array("t_new", t_new, ndim=1, min_rows=2)
        try:
            _check_time(grid)
        except ValueError as exc:
            raise ValueError(f"t_new{str(exc)[1:]}") from None
        tol = 1e-9 * max(1.0, abs(t[0]), abs(t[-1]))
        if grid[0] < t[0] - tol or grid[-1] > t[-1] + tol:
            raise ValueError(
                f"t_new: [{grid[0]:.6g}, {grid[-1]:.6g}] s is outside the recording "
                f"[{t[0]:.6g}, {t[-1]:.6g}] s"
            )
        grid = np.clip(grid, t[0], t[-1])
    return grid
