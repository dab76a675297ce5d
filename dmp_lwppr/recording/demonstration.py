"""Demonstrations: recorded joint trajectories to learn primitives from.

A :class:`Demonstration` is one recorded movement: time stamps ``t`` (N,) in seconds,
strictly increasing, and joint positions ``positions`` (N, J) in each joint's unit
(``"rad"`` for a hinge, ``"m"`` for a slide), with optional measured velocities (N, J)
in units per second. It is validated when constructed (:mod:`._checks`), so every object
in memory is a usable demonstration; every error names the field and the value.
:meth:`Demonstration.resample` interpolates each joint with a not-a-knot cubic spline
onto ``t_k = t_0 + k / rate`` (or given stamps); nothing is extrapolated.

Files (HDF5, kind ``"demonstration"``, schema version 1; layout in ``docs/formats.md``
and :mod:`.store`) hold one or several demonstrations, written atomically:
:meth:`Demonstration.save` / :meth:`Demonstration.load` for one,
:func:`~.store.save_demonstrations` / :func:`~.store.load_demonstrations` for several.
Importers turn other recordings into demonstrations: :func:`~.csv_import.from_csv`,
:func:`~.npz_import.from_npz` and :func:`~.h5_import.from_h5`. Those names are also
importable from this module, their 0.1 home.
"""

from __future__ import annotations

import importlib
import math
import os
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from dmp_lwppr._validation import as_float_array

from ._checks import (
    UNITS,
    _check_metadata,
    _check_name,
    _check_names,
    _check_time,
    _check_units,
    _check_velocities,
    _resample_grid,
)
from ._h5fields import FileFormatError

if TYPE_CHECKING:  # pragma: no cover
    from .csv_import import CSV_FRACTION, TIME_COLUMNS, from_csv
    from .h5_import import from_h5
    from .npz_import import NPZ_ARRAYS, from_npz
    from .store import DEMONSTRATION_SCHEMA_VERSION, load_demonstrations, save_demonstrations

__all__ = [
    "CSV_FRACTION",
    "DEMONSTRATION_SCHEMA_VERSION",
    "NPZ_ARRAYS",
    "TIME_COLUMNS",
    "UNITS",
    "Demonstration",
    "FileFormatError",
    "from_csv",
    "from_h5",
    "from_npz",
    "load_demonstrations",
    "save_demonstrations",
]

#: Names defined by the modules that read and write files (they import this one), found
#: here on first use: ``from dmp_lwppr.recording.demonstration import from_csv`` works.
_ELSEWHERE = {
    "CSV_FRACTION": ".csv_import",
    "TIME_COLUMNS": ".csv_import",
    "from_csv": ".csv_import",
    "from_h5": ".h5_import",
    "NPZ_ARRAYS": ".npz_import",
    "from_npz": ".npz_import",
    "DEMONSTRATION_SCHEMA_VERSION": ".store",
    "load_demonstrations": ".store",
    "save_demonstrations": ".store",
}


def __getattr__(name: str) -> Any:
    source = _ELSEWHERE.get(name)
    if source is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(source, __package__), name)
    globals()[name] = value
    return value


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

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(0.0, 0.5, 0.01)
    >>> demo = Demonstration(t, np.column_stack([t, t**2]), ["hip", "knee"])
    >>> demo.save("walk.h5")  # HDF5, schema-versioned, written atomically
    >>> back = Demonstration.load("walk.h5")
    >>> back.joint_names, bool(np.array_equal(back.positions, demo.positions))
    (('hip', 'knee'), True)
    >>> Demonstration([0.0, 1.0, 1.0], np.zeros((3, 1)), ["a"])
    Traceback (most recent call last):
    ...
    ValueError: t: not strictly increasing at index 2 (1 -> 1)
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
        vel = None if velocities is None else _check_velocities(velocities, pos.shape)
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
        fields: dict[str, Any] = {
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
        grid = _resample_grid(self.t, self.n_joints, self.velocities is not None, rate_hz, t_new)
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
        from .store import save_demonstrations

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
        from .store import load_demonstration

        return load_demonstration(path, name)
