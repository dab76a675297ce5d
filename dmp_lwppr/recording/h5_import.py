"""Import a demonstration from an HDF5 file: a demonstration, a rollout, or plain arrays.

A dmp_lwppr demonstration file is read by :meth:`Demonstration.load`; a rollout file
(a primitive's output) gives its ``t``, ``y`` and velocities ``yd``; any other HDF5 file
needs datasets ``t`` (N,) and ``positions`` (N, J) at the root or inside a group. Every
file passes :func:`~._h5.open_checked` (no links to elsewhere, bounded sizes) first.
"""

from __future__ import annotations

import os

from . import _h5
from ._h5fields import FileFormatError
from ._import import _as_demo, _require_file
from .demonstration import Demonstration

__all__ = ["from_h5"]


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
