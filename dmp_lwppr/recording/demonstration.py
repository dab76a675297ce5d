"""Demonstrations: recorded joint trajectories to learn primitives from.

A :class:`Demonstration` is one recorded movement: time stamps ``t`` (N,) in seconds,
strictly increasing, and joint positions ``positions`` (N, J) in each joint's unit
(``"rad"`` for a hinge, ``"m"`` for a slide), with optional measured velocities (N, J)
in units per second. It is validated when constructed, so every object in memory is a
usable demonstration; every error names the field and the value.

Files (HDF5, kind ``"demonstration"``, schema version 1; layout in ``docs/formats.md``)
hold one or several demonstrations, written atomically through :mod:`dmp_lwppr.recording._h5`:

- :meth:`Demonstration.save` / :meth:`Demonstration.load` for one;
- :func:`save_demonstrations` / :func:`load_demonstrations` for several.

Importers turn other recordings into demonstrations: :func:`from_csv` (a header row of
joint names and a time column), :func:`from_npz` (arrays ``t`` and ``positions``) and
:func:`from_h5` (a demonstration file, a rollout file, or any HDF5 file with datasets
``t`` and ``positions``). Every problem with an input file is a
:class:`~dmp_lwppr.FileFormatError` (a ``ValueError``) naming the file.
"""

from __future__ import annotations

import csv
import io
import math
import os
import zipfile
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import h5py
import numpy as np

from dmp_lwppr._validation import as_float_array, check_times, joint_name_problem
from dmp_lwppr.recording import _files, _h5
from dmp_lwppr.recording._h5 import FileFormatError

__all__ = [
    "DEMONSTRATION_SCHEMA_VERSION",
    "Demonstration",
    "from_csv",
    "from_h5",
    "from_npz",
    "load_demonstrations",
    "save_demonstrations",
]

#: Schema version of the ``demonstration`` HDF5 layout written by this module.
DEMONSTRATION_SCHEMA_VERSION = 1

#: Units a joint coordinate may have.
UNITS = ("rad", "m")

#: Header names recognised as the time column of a CSV file (case-insensitive).
TIME_COLUMNS = ("t", "time", "time_s")

#: A CSV file may be at most this fraction of :func:`dmp_lwppr.recording._files.max_bytes`: parsing
#: holds every cell as a Python string (11 times the file, measured on a 47 MB CSV).
CSV_FRACTION = 16

#: Arrays :func:`from_npz` reads; other members of the archive are never decompressed.
NPZ_ARRAYS = ("t", "positions", "joint_names", "units", "velocities")

_MetaValue = str | int | float | bool


# ----------------------------------------------------------------------------------------
# validation helpers (pure functions)
# ----------------------------------------------------------------------------------------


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
    if len(metadata) > _h5.MAX_ATTRIBUTES:
        raise ValueError(
            f"metadata: {len(metadata)} entries, more than the {_h5.MAX_ATTRIBUTES} allowed"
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


# ----------------------------------------------------------------------------------------
# the demonstration
# ----------------------------------------------------------------------------------------


class Demonstration:
    """One recorded multi-joint movement.

    Parameters
    ----------
    t : array_like, shape (N,)
        Time stamps in seconds, strictly increasing, N >= 2. They need not start at 0 nor
        be evenly spaced.
    positions : array_like, shape (N, J)
        Joint positions, column j in ``units[j]`` (a 1-D array is one joint).
    joint_names : sequence of str, length J
        Unique, non-empty joint names (no ``,``, ``=`` or ``/``: the command line uses them
        as separators).
    units : str or sequence of str, default "rad", keyword-only (as every parameter after it)
        ``"rad"`` or ``"m"`` per joint; a single string applies to every joint.
    source : str, default ""
        Where the recording came from (a file name, ``"teacher:forehand"``...).
    metadata : dict of str to (str, int, float, bool), optional
        Free-form scalars (stored as HDF5 attributes).
    velocities : array_like, shape (N, J), optional
        Measured joint velocities in units per second.
    name : str, default "demo"
        The demonstration's name inside a file holding several (no ``/``).

    Raises
    ------
    ValueError
        Naming the field and the offending value, e.g.
        ``"t: not strictly increasing at index 17 (0.068 -> 0.068)"``.
    """

    __slots__ = ("t", "positions", "joint_names", "units", "source", "metadata",
                 "velocities", "name")  # fmt: skip

    def __init__(
        self,
        t: Any,
        positions: Any,
        joint_names: Sequence[str],
        *,
        units: str | Sequence[str] = "rad",
        source: str = "",
        metadata: Mapping[str, Any] | None = None,
        velocities: Any = None,
        name: str = "demo",
    ) -> None:
        t_arr = _check_time(t)
        pos = as_float_array("positions", positions, ndim=(1, 2))
        if pos.ndim == 1:
            pos = pos[:, None]
        if pos.shape[0] != t_arr.shape[0]:
            raise ValueError(
                f"positions: {pos.shape[0]} rows for {t_arr.shape[0]} time stamps "
                f"(shape {pos.shape})"
            )
        names = _check_names(joint_names, pos.shape[1])
        vel = None
        if velocities is not None:
            vel = as_float_array("velocities", velocities, ndim=(1, 2))
            if vel.ndim == 1:
                vel = vel[:, None]
            if vel.shape != pos.shape:
                raise ValueError(f"velocities: shape {vel.shape}, expected {pos.shape}")
            vel = np.array(vel, dtype=float)
        if not isinstance(source, str):
            raise ValueError(f"source: expected a string, got {source!r}")
        self.t = np.array(t_arr, dtype=float)
        self.positions = np.array(pos, dtype=float)
        self.joint_names = names
        self.units = _check_units(units, len(names))
        self.source = source
        self.metadata = _check_metadata(metadata)
        self.velocities = vel
        self.name = _check_name(name)

    # -- basic properties ----------------------------------------------------------------

    @property
    def n_joints(self) -> int:
        """Number of joints J."""
        return len(self.joint_names)

    @property
    def n_samples(self) -> int:
        """Number of samples N."""
        return int(self.t.shape[0])

    def __len__(self) -> int:
        return self.n_samples

    @property
    def duration(self) -> float:
        """``t[-1] - t[0]`` in seconds."""
        return float(self.t[-1] - self.t[0])

    @property
    def rate_hz(self) -> float:
        """Median sampling rate in Hz (``1 / median(diff(t))``)."""
        return float(1.0 / np.median(np.diff(self.t)))

    def __repr__(self) -> str:
        return (
            f"Demonstration(name={self.name!r}, joints={list(self.joint_names)}, "
            f"samples={self.n_samples}, duration={self.duration:.4g} s)"
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Demonstration):
            return NotImplemented
        same_vel = (self.velocities is None and other.velocities is None) or (
            self.velocities is not None
            and other.velocities is not None
            and np.array_equal(self.velocities, other.velocities)
        )
        return (
            self.name == other.name
            and self.joint_names == other.joint_names
            and self.units == other.units
            and self.source == other.source
            and self.metadata == other.metadata
            and np.array_equal(self.t, other.t)
            and np.array_equal(self.positions, other.positions)
            and same_vel
        )

    __hash__ = None  # type: ignore[assignment]  # mutable arrays: not hashable

    def _index(self, joint: str) -> int:
        try:
            return self.joint_names.index(joint)
        except ValueError:
            raise ValueError(
                f"joint {joint!r} not in demonstration {self.name!r} "
                f"(joints: {', '.join(self.joint_names)})"
            ) from None

    def joint(self, name: str) -> np.ndarray:
        """Positions of one joint.

        Parameters
        ----------
        name : str
            A joint name.

        Returns
        -------
        ndarray, shape (N,)
            A copy of that column of :attr:`positions`.

        Raises
        ------
        ValueError
            If ``name`` is not one of :attr:`joint_names`.
        """
        return self.positions[:, self._index(name)].copy()

    def _replace(self, **changes: Any) -> Demonstration:
        fields = {
            "t": self.t,
            "positions": self.positions,
            "joint_names": self.joint_names,
            "units": self.units,
            "source": self.source,
            "metadata": self.metadata,
            "velocities": self.velocities,
            "name": self.name,
        }
        fields.update(changes)
        return Demonstration(**fields)

    # -- transformations (each returns a new demonstration) ------------------------------

    def select(
        self, joints: Sequence[str] | str, rename: Mapping[str, str] | None = None
    ) -> Demonstration:
        """Keep some joints (in the given order), optionally renaming them.

        Parameters
        ----------
        joints : sequence of str or str
            Joint names to keep; a single string may list them separated by commas.
        rename : dict of str to str, optional
            ``{old_name: new_name}`` applied after the selection; every key must be a kept
            joint.

        Returns
        -------
        Demonstration

        Raises
        ------
        ValueError
            For an unknown joint, an empty selection, a repeated joint or a rename that
            would produce duplicate names.
        """
        if isinstance(joints, str):
            joints = [j.strip() for j in joints.split(",") if j.strip()]
        joints = list(joints)
        if not joints:
            raise ValueError("joints: the selection is empty")
        if len(set(joints)) != len(joints):
            raise ValueError(f"joints: a joint is listed twice in {joints}")
        idx = [self._index(j) for j in joints]
        names = [self.joint_names[i] for i in idx]
        if rename:
            for old in rename:
                if old not in names:
                    raise ValueError(
                        f"rename: joint {old!r} is not among the selected joints "
                        f"({', '.join(names)})"
                    )
            names = [rename.get(n, n) for n in names]
        return self._replace(
            positions=self.positions[:, idx],
            joint_names=tuple(names),
            units=tuple(self.units[i] for i in idx),
            velocities=None if self.velocities is None else self.velocities[:, idx],
        )

    def rename(self, mapping: Mapping[str, str]) -> Demonstration:
        """All joints, some renamed: ``select(joint_names, rename=mapping)``.

        Parameters
        ----------
        mapping : dict of str to str
            ``{old_name: new_name}``; every key must be a joint.

        Returns
        -------
        Demonstration
        """
        return self.select(self.joint_names, rename=mapping)

    def resample(self, rate_hz: float | None = None, *, t_new: Any = None) -> Demonstration:
        """Interpolate onto an evenly spaced grid or onto given time stamps.

        Positions (and velocities, if present) are interpolated per joint with a cubic
        spline (``scipy.interpolate.CubicSpline``, not-a-knot ends), which reproduces a
        cubic polynomial exactly. Nothing is extrapolated.

        Parameters
        ----------
        rate_hz : float, optional
            New sampling rate in Hz; the grid is ``t[0] + k / rate_hz`` for every k with
            that time not after ``t[-1]`` (within 1e-9 s).
        t_new : array_like, shape (M,), optional, keyword-only
            New time stamps in seconds, strictly increasing, inside ``[t[0], t[-1]]``.
            Exactly one of ``rate_hz`` and ``t_new`` is given.

        Returns
        -------
        Demonstration
            With ``metadata["resampled_from_hz"]`` set to the original median rate.

        Raises
        ------
        ValueError
            For a non-positive rate, a grid of fewer than 2 samples or stamps outside the
            recording.
        """
        if (rate_hz is None) == (t_new is None):
            raise ValueError("resample: give exactly one of rate_hz and t_new")
        if rate_hz is not None:
            rate = float(rate_hz)
            if not math.isfinite(rate) or rate <= 0:
                raise ValueError(f"rate_hz: {rate_hz!r} must be a positive number")
            n_f = math.floor(self.duration * rate + 1e-9 * rate) + 1.0
            n_arrays = 2 if self.velocities is None else 3  # the positions' spline, copy
            _files.check_bytes(
                "resample",
                f"rate_hz {rate:g} Hz ({n_f:.4g} samples x {self.n_joints} joint(s))",
                8.0 * n_f * (1 + n_arrays * self.n_joints),
            )
            n = int(n_f)
            grid = self.t[0] + np.arange(n) / rate
            if n < 2:
                raise ValueError(
                    f"rate_hz: {rate:g} Hz gives {n} sample(s) over {self.duration:.6g} s"
                )
        else:
            grid = as_float_array("t_new", t_new, ndim=1, min_rows=2)
            try:
                _check_time(grid)
            except ValueError as exc:
                raise ValueError(f"t_new{str(exc)[1:]}") from None
            tol = 1e-9 * max(1.0, abs(self.t[0]), abs(self.t[-1]))
            if grid[0] < self.t[0] - tol or grid[-1] > self.t[-1] + tol:
                raise ValueError(
                    f"t_new: [{grid[0]:.6g}, {grid[-1]:.6g}] s is outside the recording "
                    f"[{self.t[0]:.6g}, {self.t[-1]:.6g}] s"
                )
            grid = np.clip(grid, self.t[0], self.t[-1])
        from scipy.interpolate import CubicSpline  # imported here: it takes ~0.5 s

        pos = CubicSpline(self.t, self.positions, axis=0)(grid)
        vel = None
        if self.velocities is not None:
            vel = CubicSpline(self.t, self.velocities, axis=0)(grid)
        meta = dict(self.metadata)
        meta.setdefault("resampled_from_hz", self.rate_hz)
        return self._replace(t=grid, positions=pos, velocities=vel, metadata=meta)

    def trim(self, t_start: float | None = None, t_end: float | None = None) -> Demonstration:
        """Keep the samples with ``t_start <= t <= t_end`` (time stamps unchanged).

        Parameters
        ----------
        t_start, t_end : float, optional
            Bounds in seconds, on the recording's own clock; None leaves that end open.

        Returns
        -------
        Demonstration

        Raises
        ------
        ValueError
            If the bounds are reversed or keep fewer than 2 samples.
        """
        lo = -np.inf if t_start is None else float(t_start)
        hi = np.inf if t_end is None else float(t_end)
        if math.isnan(lo) or math.isnan(hi) or lo >= hi:
            raise ValueError(f"trim: t_start {t_start!r} must be before t_end {t_end!r}")
        keep = (self.t >= lo) & (self.t <= hi)
        if np.count_nonzero(keep) < 2:
            raise ValueError(
                f"trim: [{t_start}, {t_end}] s keeps {np.count_nonzero(keep)} sample(s) of "
                f"the recording [{self.t[0]:.6g}, {self.t[-1]:.6g}] s; at least 2 are needed"
            )
        return self._replace(
            t=self.t[keep],
            positions=self.positions[keep],
            velocities=None if self.velocities is None else self.velocities[keep],
        )

    def with_units(self, units: str | Sequence[str]) -> Demonstration:
        """The same data labelled with other units (no conversion is done).

        Parameters
        ----------
        units : str or sequence of str
            ``"rad"`` or ``"m"`` per joint, or one for all.

        Returns
        -------
        Demonstration
        """
        return self._replace(units=units)

    def with_name(self, name: str) -> Demonstration:
        """The same demonstration under another name.

        Parameters
        ----------
        name : str
            Non-empty, without ``/``.

        Returns
        -------
        Demonstration
        """
        return self._replace(name=name)

    # -- files -----------------------------------------------------------------------------

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write this demonstration alone to an HDF5 file (atomically).

        Parameters
        ----------
        path : str or os.PathLike
            Destination; replaced only if the write succeeds. Layout in docs/formats.md.
        """
        save_demonstrations(path, [self])

    @classmethod
    def load(cls, path: str | os.PathLike[str], name: str | None = None) -> Demonstration:
        """Read one demonstration from a demonstration file.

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


# ----------------------------------------------------------------------------------------
# the HDF5 layout
# ----------------------------------------------------------------------------------------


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


# ----------------------------------------------------------------------------------------
# importers
# ----------------------------------------------------------------------------------------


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
    try:
        with open(label, encoding="utf-8-sig", newline="") as fh:
            text = fh.read()
    except (OSError, UnicodeDecodeError) as exc:
        raise FileFormatError(f"{label}: cannot read as UTF-8 text: {exc}") from None
    lines = [
        (i + 1, line)
        for i, line in enumerate(text.splitlines())
        if line.strip() and not line.lstrip().startswith("#")
    ]
    if not lines:
        raise FileFormatError(f"{label}: no header row (the file is empty)")
    header_no, header_line = lines[0]
    if "\x00" in text:
        raise FileFormatError(f"{label}: holds a NUL byte; not a text CSV file")
    if delimiter is None:
        delimiter = next((d for d in (",", ";", "\t") if d in header_line), ",")
    try:
        rows = list(csv.reader(io.StringIO("\n".join(line for _, line in lines)),
                               delimiter=delimiter))  # fmt: skip
    except csv.Error as exc:
        raise FileFormatError(f"{label}: not a valid CSV file: {exc}") from None
    header = [h.strip() for h in rows[0]]
    if time_column is None:
        lower = [h.lower() for h in header]
        col = next((lower.index(c) for c in TIME_COLUMNS if c in lower), None)
        if col is None:
            raise FileFormatError(
                f"{label}: no time column in the header {header} "
                f"(expected one of {', '.join(TIME_COLUMNS)}, or name it)"
            )
    else:
        if time_column not in header:
            raise FileFormatError(
                f"{label}: time column {time_column!r} not in the header {header}"
            )
        col = header.index(time_column)
    joint_cols = [i for i in range(len(header)) if i != col]
    if not joint_cols:
        raise FileFormatError(f"{label}: the header {header} has no joint column")
    for r, row in enumerate(rows[1:]):
        if len(row) != len(header):
            raise FileFormatError(
                f"{label}: line {lines[r + 1][0]} has {len(row)} fields, the header has "
                f"{len(header)}"
            )
    try:  # fast path: numpy parses every cell at once
        data = np.array(rows[1:], dtype=float).reshape(len(rows) - 1, len(header))
    except ValueError:  # find the first cell that is not a number, to name it
        data = np.empty((len(rows) - 1, len(header)))
        for r, row in enumerate(rows[1:]):
            for c, cell in enumerate(row):
                try:
                    data[r, c] = float(cell)
                except ValueError:
                    raise FileFormatError(
                        f"{label}: line {lines[r + 1][0]}, column {header[c]!r}: {cell!r} is "
                        "not a number"
                    ) from None
    if data.shape[0] < 2:
        raise FileFormatError(f"{label}: {data.shape[0]} data row(s); at least 2 are needed")
    bad = np.argwhere(~np.isfinite(data))
    if bad.size:
        r, c = bad[0]
        raise FileFormatError(
            f"{label}: line {lines[r + 1][0]}, column {header[c]!r}: non-finite value "
            f"{float(data[r, c])!r}"
        )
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


def from_npz(
    path: str | os.PathLike[str], *, units: str | Sequence[str] = "rad", name: str = "demo"
) -> Demonstration:
    """Import a demonstration from a NumPy ``.npz`` archive.

    Parameters
    ----------
    path : str or os.PathLike
        Archive with arrays ``t`` (N,) in seconds and ``positions`` (N, J); optional
        ``joint_names`` (J,) of strings (default ``q0, q1, ...``), ``velocities`` (N, J)
        and ``units`` (J,) of strings (overrides ``units``). Object arrays are refused
        (nothing is unpickled).
    units : str or sequence of str, default "rad", keyword-only
        Unit of the joints when the archive has no ``units`` array.
    name : str, default "demo", keyword-only
        Name of the demonstration.

    Returns
    -------
    Demonstration

    Raises
    ------
    FileFormatError
        If the archive is unreadable, lacks an array, or holds invalid values.
    """
    label = _require_file(path)
    _check_npz_headers(label)
    try:
        with np.load(label, allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in NPZ_ARRAYS if k in npz.files}
            members = list(npz.files)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError, RuntimeError) as exc:
        raise FileFormatError(f"{label}: not a readable .npz archive: {exc}") from None
    except Exception as exc:  # zlib.error and other decompression failures
        if type(exc).__module__ in ("zlib", "zipfile"):
            raise FileFormatError(f"{label}: not a readable .npz archive: {exc}") from None
        raise
    for key in ("t", "positions"):
        if key not in arrays:
            raise FileFormatError(
                f"{label}: array {key!r} is missing (it holds: {', '.join(sorted(members))})"
            )
        _check_float_array(label, key, arrays[key])
    pos = arrays["positions"]
    n_joints = 1 if pos.ndim == 1 else (pos.shape[1] if pos.ndim == 2 else -1)
    if "joint_names" in arrays:
        jn = arrays["joint_names"]
        if jn.dtype.kind not in "US" or jn.ndim != 1:
            raise FileFormatError(
                f"{label}: array 'joint_names' must be 1-D strings, got {jn.dtype} {jn.shape}"
            )
        joint_names = [v.decode() if isinstance(v, bytes) else str(v) for v in jn.tolist()]
    else:
        joint_names = [f"q{i}" for i in range(max(n_joints, 0))]
    if "units" in arrays:
        un = arrays["units"]
        if un.dtype.kind not in "US" or un.ndim > 1:
            raise FileFormatError(f"{label}: array 'units' must be strings, got {un.dtype}")
        units = str(un) if un.ndim == 0 else [str(u) for u in un.tolist()]
    vel = arrays.get("velocities")
    if vel is not None:
        _check_float_array(label, "velocities", vel)
    return _as_demo(
        label,
        t=arrays["t"],
        positions=pos,
        joint_names=joint_names,
        units=units,
        velocities=vel,
        source=os.path.basename(label),
        metadata={"imported_from": "npz"},
        name=name,
    )


def _check_npz_headers(label: str) -> None:
    """Refuse an archive whose arrays declare more than the limit, before decompressing.

    Reads only the zip directory and each ``.npy`` header (shape and type): the array
    (shape times item size) must fit the limit and the member's declared size.
    """
    try:
        with zipfile.ZipFile(label) as zf:
            infos = {i.filename: i for i in zf.infolist()}
            total = 0.0
            for key in NPZ_ARRAYS:
                info = infos.get(key + ".npy")
                if info is None:
                    continue
                _files.check_bytes(label, f"array {key!r}", float(info.file_size),
                                   what="declares (uncompressed)")  # fmt: skip
                with zf.open(info) as fp:
                    version = np.lib.format.read_magic(fp)
                    read_header = (
                        np.lib.format.read_array_header_1_0
                        if version == (1, 0)
                        else np.lib.format.read_array_header_2_0
                    )
                    shape, _, dtype = read_header(fp)
                nbytes = float(np.prod([float(d) for d in shape])) * dtype.itemsize
                _files.check_bytes(label, f"array {key!r} of shape {shape}", nbytes,
                                   what="declares")  # fmt: skip
                if nbytes > info.file_size:
                    raise FileFormatError(
                        f"{label}: array {key!r} declares shape {shape} of {dtype} "
                        f"({nbytes:.4g} bytes) but the archive holds {info.file_size} bytes"
                    )
                total += nbytes
            _files.check_bytes(label, "its arrays", total, what="declare")
    except FileFormatError:
        raise
    except ValueError as exc:  # LimitError, a bad header
        msg = str(exc)
        raise FileFormatError(msg if msg.startswith(label) else f"{label}: {msg}") from None
    except (OSError, EOFError, zipfile.BadZipFile, KeyError, RuntimeError) as exc:
        raise FileFormatError(f"{label}: not a readable .npz archive: {exc}") from None
    except Exception as exc:  # zlib.error and other decompression failures
        if type(exc).__module__ in ("zlib", "zipfile"):
            raise FileFormatError(f"{label}: not a readable .npz archive: {exc}") from None
        raise


def from_h5(path: str | os.PathLike[str], name: str | None = None) -> Demonstration:
    """Import a demonstration from an HDF5 file.

    Three kinds of file are accepted:

    - a dmp_lwppr demonstration file (``name`` selects one of several);
    - a dmp_lwppr rollout file (a primitive's output): its ``t`` and ``y`` become the
      demonstration, its velocities ``yd`` are kept;
    - any other HDF5 file with datasets ``t`` (N,) and ``positions`` (N, J) at the root,
      or inside group ``name``, and optionally ``joint_names`` (J,) strings and
      ``velocities`` (N, J).

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    name : str, optional
        Demonstration name (demonstration file) or group (plain HDF5 file).

    Returns
    -------
    Demonstration

    Raises
    ------
    FileFormatError
        Naming the file and what is wrong with it.
    """
    label = _require_file(path)
    with _h5.open_checked(label) as f:
        fmt = f.attrs.get("format")
    if isinstance(fmt, bytes):
        fmt = fmt.decode("utf-8", "replace")
    if fmt == _h5.FORMAT_NAME:
        kind, _ = _h5.peek_kind(label)
        if kind == "demonstration":
            return Demonstration.load(label, name=name)
        if kind == "rollout":
            from dmp_lwppr.primitive.trajectory import Trajectory

            traj = Trajectory.load(label)
            return _as_demo(
                label,
                t=traj.t,
                positions=traj.y,
                joint_names=traj.joint_names,
                velocities=traj.yd,
                source=os.path.basename(label),
                metadata={"imported_from": "rollout", "speed": float(traj.speed)},
                name=name or "demo",
            )
        raise FileFormatError(
            f"{label}: holds a {kind!r}; a demonstration or rollout file is needed"
        )
    return _from_plain_h5(label, name)


def _from_plain_h5(label: str, group: str | None) -> Demonstration:
    try:
        with _h5.open_checked(label) as f:
            g = f if group is None else _h5.require_group(f, group)
            t = _h5.read_array(g, "t", ndim=1)
            pos = _h5.read_array(g, "positions", ndim=None)
            if pos.ndim not in (1, 2):
                raise FileFormatError(
                    f"{label}: dataset 'positions' has shape {pos.shape}, expected (N, J)"
                )
            n_joints = 1 if pos.ndim == 1 else pos.shape[1]
            if "joint_names" in g:
                names = _h5.read_strings(g, "joint_names", length=n_joints)
            else:
                names = [f"q{i}" for i in range(n_joints)]
            vel = _h5.read_array(g, "velocities") if "velocities" in g else None
    except FileFormatError:
        raise
    except (OSError, KeyError, RuntimeError, TypeError) as exc:
        raise FileFormatError(f"{label}: corrupt or incomplete HDF5 file: {exc}") from None
    return _as_demo(
        label,
        t=t,
        positions=pos,
        joint_names=names,
        velocities=vel,
        source=os.path.basename(label),
        metadata={"imported_from": "hdf5"},
        name=group.strip("/").split("/")[-1] if group and group.strip("/") else "demo",
    )
