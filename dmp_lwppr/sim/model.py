"""Names and indices of a MuJoCo model: joints, sites, actuated joints, kinematic chains.

Every lookup by name goes through :func:`object_id`, whose :class:`UnknownNameError`
lists the valid names.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

_HINGE = int(mujoco.mjtJoint.mjJNT_HINGE)
_SLIDE = int(mujoco.mjtJoint.mjJNT_SLIDE)
_HINGE_SLIDE = (_HINGE, _SLIDE)
_TRN_JOINT = int(mujoco.mjtTrn.mjTRN_JOINT)

_KINDS = {
    "joint": mujoco.mjtObj.mjOBJ_JOINT,
    "site": mujoco.mjtObj.mjOBJ_SITE,
    "body": mujoco.mjtObj.mjOBJ_BODY,
    "camera": mujoco.mjtObj.mjOBJ_CAMERA,
    "actuator": mujoco.mjtObj.mjOBJ_ACTUATOR,
    "geom": mujoco.mjtObj.mjOBJ_GEOM,
}


class UnknownNameError(ValueError):
    """A name that is not a ``kind`` of the model; the message lists the valid names."""

    def __init__(self, kind: str, name: str, valid: Sequence[str], what: str | None = None):
        self.kind, self.name, self.valid = kind, name, tuple(valid)
        label = what or kind
        super().__init__(
            f"{label}: {name!r} is not a {kind} of the model (valid: {', '.join(valid)})"
        )


def _count(model: mujoco.MjModel, kind: str) -> int:
    """Number of objects of ``kind`` in the model (named or not)."""
    return int({"joint": model.njnt, "site": model.nsite, "body": model.nbody,
                "camera": model.ncam, "actuator": model.nu, "geom": model.ngeom}[kind])  # fmt: skip


def names(model: mujoco.MjModel, kind: str) -> tuple[str, ...]:
    """All names of objects of ``kind`` (``"joint"``, ``"site"``, ``"body"``, ...)."""
    obj = _KINDS[kind]
    return tuple(n for i in range(_count(model, kind)) if (n := mujoco.mj_id2name(model, obj, i)))


def object_id(model: mujoco.MjModel, kind: str, name: str | int, what: str | None = None) -> int:
    """Index of a named object (or a checked index).

    Parameters
    ----------
    model : mujoco.MjModel
    kind : {"joint", "site", "body", "camera", "actuator", "geom"}
    name : str or int
        A name, or an index that is checked against the number of objects.
    what : str, optional
        Argument name for the error message (default ``kind``).

    Raises
    ------
    UnknownNameError
        For an unknown name, listing the valid ones; ``ValueError`` for an index out
        of range.
    """
    if kind not in _KINDS:
        raise ValueError(f"kind: {kind!r} is not one of {', '.join(_KINDS)}")
    if not isinstance(name, str):
        n = _count(model, kind)
        if not 0 <= int(name) < n:
            raise ValueError(f"{what or kind}: index {name!r} out of range 0..{n - 1}")
        return int(name)
    i = mujoco.mj_name2id(model, _KINDS[kind], name)
    if i < 0:
        raise UnknownNameError(kind, name, names(model, kind), what)
    return int(i)


def site_id(model: mujoco.MjModel, site: str | int) -> int:
    """Index of a site given by name or index (:func:`object_id`)."""
    return object_id(model, "site", site)


def joint_addresses(model: mujoco.MjModel, joint: str | int) -> tuple[int, int]:
    """qpos and qvel (dof) addresses of the first coordinate of any joint (a free one too).

    Raises
    ------
    UnknownNameError
        For a name that is not a joint of the model, listing the valid ones.
    """
    j = object_id(model, "joint", joint)
    return int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j])


def joint_names(model: mujoco.MjModel) -> tuple[str, ...]:
    """Names of the model's hinge and slide joints (the humanoid), in model order."""
    kinds = _HINGE_SLIDE
    return tuple(
        mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
        for j in range(model.njnt)
        if model.jnt_type[j] in kinds
    )


def _joint_ids(
    model: mujoco.MjModel, names: Sequence[str], what: str = "joint_names"
) -> np.ndarray:
    ids = []
    missing = []
    for n in names:
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, str(n))
        if j < 0 or int(model.jnt_type[j]) not in _HINGE_SLIDE:
            missing.append(str(n))
        ids.append(j)
    if missing:
        raise ValueError(
            f"{what}: not hinge/slide joints of the model: {', '.join(missing)} "
            f"(model joints: {', '.join(joint_names(model))})"
        )
    return np.array(ids, dtype=int)


def joint_qpos_indices(model: mujoco.MjModel, names: Sequence[str]) -> np.ndarray:
    """qpos addresses of named joints, shape (J,).

    Raises
    ------
    ValueError
        Naming every name that is not a hinge/slide joint of the model.
    """
    return model.jnt_qposadr[_joint_ids(model, names)].copy()


def joint_dof_indices(model: mujoco.MjModel, names: Sequence[str]) -> np.ndarray:
    """qvel (dof) addresses of named joints, shape (J,)."""
    return model.jnt_dofadr[_joint_ids(model, names)].copy()


def joint_ranges(model: mujoco.MjModel, names: Sequence[str] | None = None) -> np.ndarray:
    """Joint ranges in rad, shape (J, 2) (``[-inf, inf]`` for unlimited joints)."""
    names = joint_names(model) if names is None else names
    ids = _joint_ids(model, names)
    out = model.jnt_range[ids].copy()
    out[~model.jnt_limited[ids].astype(bool)] = (-np.inf, np.inf)
    return out


def named_to_qpos(
    model: mujoco.MjModel,
    values: Mapping[str, float] | Sequence[float] | np.ndarray,
    names: Sequence[str] | None = None,
    *,
    qpos: np.ndarray | None = None,
) -> np.ndarray:
    """Write named joint values into a qpos vector.

    Parameters
    ----------
    values : dict name -> value, or array_like shape (J,) or (M, J)
        Joint angles in rad; with an array, ``names`` gives the columns.
    names : sequence of str, optional
        Joint names of the columns of ``values`` (default: :func:`joint_names`).
    qpos : ndarray, shape (nq,) or (M, nq), optional
        Base vector for the joints not given (default ``model.qpos0``).

    Returns
    -------
    ndarray, shape (nq,) or (M, nq)
    """
    if isinstance(values, Mapping):
        names = list(values)
        values = np.array([values[n] for n in names], dtype=float)
    names = joint_names(model) if names is None else tuple(names)
    vals = np.asarray(values, dtype=float)
    if vals.shape[-1:] != (len(names),):
        raise ValueError(
            f"values: expected last dimension {len(names)} (one per joint name), "
            f"got shape {vals.shape}"
        )
    idx = joint_qpos_indices(model, names)
    if qpos is None:
        base = np.broadcast_to(model.qpos0, vals.shape[:-1] + (model.nq,)).copy()
    else:
        base = np.array(qpos, dtype=float, copy=True)
    base[..., idx] = vals
    return base


def qpos_to_named(
    model: mujoco.MjModel, qpos: np.ndarray, names: Sequence[str] | None = None
) -> np.ndarray:
    """Joint angles of named joints from qpos, shape (..., J)."""
    names = joint_names(model) if names is None else names
    return np.asarray(qpos, dtype=float)[..., joint_qpos_indices(model, names)]


@dataclass(frozen=True)
class ActuatedJoints:
    """The joints driven by ``motor`` actuators, in actuator order.

    Attributes
    ----------
    names : tuple of str, length n
    actuator_ids, joint_ids, dof_ids, qpos_ids : ndarray of int, shape (n,)
    gear : ndarray, shape (n,)
        ``actuator_gear[:, 0]``: joint torque = gear * ctrl (Nm or N per unit of ctrl).
    """

    names: tuple[str, ...]
    actuator_ids: np.ndarray
    joint_ids: np.ndarray
    dof_ids: np.ndarray
    qpos_ids: np.ndarray
    gear: np.ndarray

    @property
    def n(self) -> int:
        """Number of actuated joints."""
        return len(self.names)


def actuated_joints(model: mujoco.MjModel) -> ActuatedJoints:
    """List the hinge / slide joints that have a joint-transmission actuator.

    Parameters
    ----------
    model : mujoco.MjModel

    Returns
    -------
    ActuatedJoints

    Raises
    ------
    ValueError
        If an actuator drives anything but a single hinge or slide joint, if two actuators
        drive the same joint, or if the model has no actuator.
    """
    if model.nu == 0:
        raise ValueError("model: has no actuators")
    names, act, jnt, dof, qpos, gear = [], [], [], [], [], []
    for a in range(model.nu):
        aname = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or f"actuator{a}"
        if model.actuator_trntype[a] != _TRN_JOINT:
            raise ValueError(f"model: actuator {aname!r} does not drive a joint")
        j = int(model.actuator_trnid[a, 0])
        if model.jnt_type[j] not in (_HINGE, _SLIDE):
            raise ValueError(f"model: actuator {aname!r} drives a joint that is not 1-DoF")
        if j in jnt:
            raise ValueError(f"model: joint {j} is driven by two actuators")
        names.append(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{j}")
        act.append(a)
        jnt.append(j)
        dof.append(int(model.jnt_dofadr[j]))
        qpos.append(int(model.jnt_qposadr[j]))
        gear.append(float(model.actuator_gear[a, 0]))
    return ActuatedJoints(
        names=tuple(names),
        actuator_ids=np.array(act),
        joint_ids=np.array(jnt),
        dof_ids=np.array(dof),
        qpos_ids=np.array(qpos),
        gear=np.array(gear),
    )


def chain_dofs(model: mujoco.MjModel, body: int) -> np.ndarray:
    """Dof indices of the 1-DoF joints between ``body`` and the world, root first."""
    dofs: list[int] = []
    b = int(body)
    while b > 0:
        for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b]):
            if model.jnt_type[j] in (_HINGE, _SLIDE):
                dofs.append(int(model.jnt_dofadr[j]))
        b = int(model.body_parentid[b])
    return np.array(sorted(dofs), dtype=int)
