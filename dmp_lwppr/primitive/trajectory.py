"""The trajectory a primitive produces, and its rollout file (HDF5, kind ``rollout``)."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dmp_lwppr.recording import _h5

ROLLOUT_SCHEMA_VERSION = 1

#: Per-joint canonical / transformation states stored with every trajectory, in
#: ``docs/formulation.md``'s names: phase ``s``, goal tracker ``r``, scaling ``v`` and its integral
#: ``x`` (canonical part, driven by the canonical goal ``g_c``), transformation state ``z``
#: and the forcing term ``f(s, v)``.
STATE_NAMES = ("s", "r", "v", "x", "z", "f")


@dataclass
class Trajectory:
    """A sampled multi-joint trajectory with the movement system's internal states.

    Attributes
    ----------
    t : ndarray, shape (M,)
        Time stamps in seconds, increasing.
    y, yd, ydd : ndarray, shape (M, J)
        Joint positions (rad or m), velocities (per s) and accelerations (per s^2).
    joint_names : tuple of str, length J
    states : dict of str to ndarray, shape (M, J) each
        Keys from :data:`STATE_NAMES` (any subset): ``s, r, v, x`` of the canonical system,
        ``z`` and the forcing term ``f``. Dimensionless except ``r, x`` (joint units) and
        ``v, z, f`` (joint units, ``v`` per unit of ``tau``).
    goal, start : ndarray, shape (J,)
        The goal the trajectory was made for (the last one, if it changed) and its start.
    speed : float
        Speed factor (1 = the demonstration's speed).
    tau : float
        Time constant used, in seconds (demonstration duration / speed).
    metadata : dict
        Free-form scalars and strings (stored as HDF5 attributes).
    """

    t: np.ndarray
    y: np.ndarray
    yd: np.ndarray
    ydd: np.ndarray
    joint_names: tuple[str, ...]
    states: dict[str, np.ndarray] = field(default_factory=dict)
    goal: np.ndarray | None = None
    start: np.ndarray | None = None
    speed: float = 1.0
    tau: float = float("nan")
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.t = np.asarray(self.t, dtype=float)
        self.y = np.asarray(self.y, dtype=float)
        self.yd = np.asarray(self.yd, dtype=float)
        self.ydd = np.asarray(self.ydd, dtype=float)
        self.joint_names = tuple(str(n) for n in self.joint_names)
        m, j = self.t.shape[0], len(self.joint_names)
        if self.t.ndim != 1:
            raise ValueError(f"t: expected shape (M,), got {self.t.shape}")
        for name in ("y", "yd", "ydd"):
            arr = getattr(self, name)
            if arr.shape != (m, j):
                raise ValueError(f"{name}: expected shape ({m}, {j}), got {arr.shape}")
        for key, arr in list(self.states.items()):
            if key not in STATE_NAMES:
                raise ValueError(f"states: unknown state {key!r}, expected one of {STATE_NAMES}")
            arr = np.asarray(arr, dtype=float)
            if arr.shape != (m, j):
                raise ValueError(f"states[{key!r}]: expected shape ({m}, {j}), got {arr.shape}")
            self.states[key] = arr
        for name in ("goal", "start"):
            val = getattr(self, name)
            if val is not None:
                val = np.asarray(val, dtype=float)
                if val.shape != (j,):
                    raise ValueError(f"{name}: expected shape ({j},), got {val.shape}")
                setattr(self, name, val)

    @property
    def n_joints(self) -> int:
        """Number of joints J."""
        return len(self.joint_names)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def joint(self, name: str) -> np.ndarray:
        """Positions of one joint, shape (M,).

        Raises
        ------
        ValueError
            If ``name`` is not one of :attr:`joint_names`.
        """
        try:
            return self.y[:, self.joint_names.index(name)]
        except ValueError:
            raise ValueError(
                f"joint {name!r} not in trajectory (joints: {', '.join(self.joint_names)})"
            ) from None

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the trajectory to a rollout file (atomically). Layout in docs/formats.md."""
        with _h5.atomic_write(path, "rollout", ROLLOUT_SCHEMA_VERSION) as f:
            f.create_dataset("t", data=self.t)
            for name in ("y", "yd", "ydd"):
                f.create_dataset(name, data=getattr(self, name))
            _h5.write_strings(f, "joint_names", self.joint_names)
            g = f.create_group("states")
            for key, arr in self.states.items():
                g.create_dataset(key, data=arr)
            if self.goal is not None:
                f.create_dataset("goal", data=self.goal)
            if self.start is not None:
                f.create_dataset("start", data=self.start)
            f.attrs["speed"] = float(self.speed)
            f.attrs["tau"] = float(self.tau)
            meta = f.create_group("metadata")
            for k, v in self.metadata.items():
                meta.attrs[k] = v

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Trajectory:
        """Read a rollout file written by :meth:`save`.

        Raises
        ------
        dmp_lwppr.FileFormatError
            If the file is not a valid rollout file; the message names file and field.
        """
        with _h5.open_for_reading(path, "rollout", (ROLLOUT_SCHEMA_VERSION,)) as f:
            t = _h5.read_array(f, "t", ndim=1)
            names = _h5.read_strings(f, "joint_names")
            shape = (t.shape[0], len(names))
            arrays = {n: _h5.read_array(f, n, shape=shape) for n in ("y", "yd", "ydd")}
            states = {}
            if "states" in f:
                sg = _h5.require_group(f, "states")
                for key in sg:
                    if key not in STATE_NAMES:
                        raise _h5.FileFormatError(f"{path}: unknown state dataset '/states/{key}'")
                    states[key] = _h5.read_array(sg, key, shape=shape)
            goal = _h5.read_array(f, "goal", shape=(len(names),)) if "goal" in f else None
            start = _h5.read_array(f, "start", shape=(len(names),)) if "start" in f else None
            speed = _h5.read_scalar(f, "speed", float)
            tau = float(np.asarray(f.attrs["tau"])) if "tau" in f.attrs else float("nan")
            meta = {}
            if "metadata" in f:
                for k, v in _h5.require_group(f, "metadata").attrs.items():
                    meta[k] = (
                        v.decode()
                        if isinstance(v, bytes)
                        else (v.item() if hasattr(v, "item") else v)
                    )
        if np.any(np.diff(t) <= 0):
            raise _h5.FileFormatError(f"{path}: dataset '/t' is not strictly increasing")
        return cls(
            t=t,
            joint_names=tuple(names),
            states=states,
            goal=goal,
            start=start,
            speed=speed,
            tau=tau,
            metadata=meta,
            **arrays,
        )
