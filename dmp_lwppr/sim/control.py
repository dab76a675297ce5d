"""Joint-space control: low PD gains from the inertia and feedforward torque models.

    tau = tau_ff(q_des, qd_des, qdd_des) + kp (q_des - q) + kd (qd_des - qd)

``kp_j = M_jj (2 pi f)^2`` and ``kd_j = 2 zeta M_jj (2 pi f)``; the rigid-body
feedforward is ``tau = M(q) qdd + c(q, qd) + g(q) - qfrc_passive`` evaluated by
``mujoco.mj_inverse`` (:func:`inverse_dynamics`, the one wrapper of it; on
:func:`unconstrained` copies of a model, contacts and joint limits are left out).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any, Protocol

import mujoco
import numpy as np

from dmp_lwppr._validation import as_float_array
from dmp_lwppr.sim.model import actuated_joints

__all__ = [
    "PDGains",
    "pd_gains",
    "inverse_dynamics",
    "unconstrained",
    "Feedforward",
    "NoFeedforward",
    "MjInverseFeedforward",
    "scaled_inertia_model",
]


@dataclass(frozen=True)
class PDGains:
    """Joint-space PD gains, ``tau_fb = kp (q_des - q) + kd (qd_des - qd)``.

    Attributes
    ----------
    kp : ndarray, shape (n,)
        Nm/rad (N/m for slide joints).
    kd : ndarray, shape (n,)
        Nm s/rad.
    """

    kp: np.ndarray
    kd: np.ndarray


def pd_gains(
    model: mujoco.MjModel,
    q: Any | None = None,
    *,
    frequency_hz: float = 2.0,
    damping_ratio: float = 1.0,
) -> PDGains:
    """Low PD gains from the diagonal of the joint-space inertia matrix.

    ``kp_j = M_jj (2 pi f)^2``, ``kd_j = 2 zeta M_jj (2 pi f)``: each joint, seen alone
    with the rest of the body rigid, is a second-order system of natural frequency ``f``
    and damping ratio ``zeta``. ``f`` at or below the task's frequency makes tracking
    depend on the feedforward, as in the paper ("low gain PD").

    Parameters
    ----------
    model : mujoco.MjModel
    q : array_like, shape (nq,), optional
        Configuration at which ``M`` is evaluated; default ``model.qpos0``.
    frequency_hz : float, default 2
    damping_ratio : float, default 1

    Returns
    -------
    PDGains
    """
    if not (frequency_hz > 0 and damping_ratio >= 0):
        raise ValueError(
            f"frequency_hz, damping_ratio: need > 0 and >= 0, got {frequency_hz!r}, "
            f"{damping_ratio!r}"
        )
    act = actuated_joints(model)
    data = mujoco.MjData(model)
    data.qpos[:] = model.qpos0 if q is None else as_float_array("q", q, ndim=1)
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    mjj = np.diag(M)[act.dof_ids]
    w = 2 * np.pi * frequency_hz
    return PDGains(kp=mjj * w**2, kd=2 * damping_ratio * mjj * w)


def inverse_dynamics(
    model: mujoco.MjModel,
    q: Any,
    qd: Any,
    qdd: Any,
    *,
    data: mujoco.MjData | None = None,
) -> np.ndarray:
    """Generalised forces that produce given accelerations, with ``mujoco.mj_inverse``.

    ``tau = M(q) qdd + qfrc_bias(q, qd) - qfrc_passive(q, qd) - qfrc_constraint``: the
    rigid-body dynamics with armature, gravity, Coriolis and joint damping, and the
    constraint forces of the model (none on an :func:`unconstrained` copy).

    Parameters
    ----------
    model : mujoco.MjModel
    q, qd, qdd : array_like, shape (T, nq) / (T, nv) / (T, nv), or one state (nq,) / (nv,)
        Positions (rad; a free joint's position and quaternion), velocities (rad/s),
        accelerations (rad/s^2).
    data : mujoco.MjData, optional
        Scratch data to reuse (its state is overwritten).

    Returns
    -------
    ndarray, shape (T, nv), or (nv,) for one state
        N m for hinges, N for slides.
    """
    one = np.ndim(q) == 1
    q, qd, qdd = np.atleast_2d(q), np.atleast_2d(qd), np.atleast_2d(qdd)
    d = mujoco.MjData(model) if data is None else data
    out = np.empty((q.shape[0], model.nv))
    for i in range(q.shape[0]):
        d.qpos[:] = q[i]
        d.qvel[:] = qd[i]
        d.qacc[:] = qdd[i]
        mujoco.mj_inverse(model, d)
        out[i] = d.qfrc_inverse
    return out[0] if one else out


def unconstrained(model: mujoco.MjModel) -> mujoco.MjModel:
    """A copy of ``model`` with its constraints (contacts, joint limits) disabled."""
    m = copy.deepcopy(model)
    m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    return m


class Feedforward(Protocol):
    """A feedforward torque model ``tau_ff(q, qd, qdd)`` over the actuated joints."""

    name: str

    def __call__(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Torques, shape (n,), for positions / velocities / accelerations, shape (n,)."""
        ...


class NoFeedforward:
    """``tau_ff = 0``: the PD controller alone (the paper's ``x_nouff``)."""

    name = "pd_only"

    def __init__(self, n: int) -> None:
        self._zero = np.zeros(int(n))

    def __call__(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        return self._zero


class MjInverseFeedforward:
    """Rigid-body inverse dynamics of a MuJoCo model, ``tau = M(q) qdd + c(q, qd) + g(q)``.

    Evaluated by ``mujoco.mj_inverse`` (which also accounts for the model's passive
    forces: ``qfrc_inverse = M qdd + qfrc_bias - qfrc_passive - qfrc_constraint``) at the
    desired state, with every joint that is not actuated held at the model's ``qpos0`` /
    at rest. The model may be the simulated one (exact) or a perturbed copy
    (:func:`scaled_inertia_model`).

    Parameters
    ----------
    model : mujoco.MjModel
        Model used for the inverse dynamics.
    q_full : array_like, shape (nq,), optional
        Values of the non-actuated coordinates; default ``model.qpos0``.
    name : str, default "exact_model"
    """

    def __init__(
        self, model: mujoco.MjModel, q_full: Any | None = None, *, name: str = "exact_model"
    ) -> None:
        self.model = model
        self.name = name
        self._data = mujoco.MjData(model)
        self._act = actuated_joints(model)
        self._q = (model.qpos0 if q_full is None else np.asarray(q_full, float)).copy()
        self._qd = np.zeros(model.nv)
        self._qdd = np.zeros(model.nv)

    def __call__(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        a = self._act
        self._q[a.qpos_ids] = q
        self._qd[a.dof_ids] = qd
        self._qdd[a.dof_ids] = qdd
        tau = inverse_dynamics(self.model, self._q, self._qd, self._qdd, data=self._data)
        return tau[a.dof_ids]


def scaled_inertia_model(model: mujoco.MjModel, factor: float = 1.2) -> mujoco.MjModel:
    """A copy of ``model`` with every body's mass and rotational inertia times ``factor``.

    Deterministic: the "estimated rigid-body model" of the paper's Figure 2a is here
    a uniform 20 % (``factor = 1.2``) error in all inertial parameters. Joint armature,
    damping and the kinematics are unchanged, so gravity torques scale by exactly
    ``factor`` (they are linear in the masses) while the inertia matrix scales by
    ``factor`` only in its rigid-body part.
    """
    if not (np.isfinite(factor) and factor > 0):
        raise ValueError(f"factor: must be positive, got {factor!r}")
    m = copy.deepcopy(model)
    m.body_mass[:] *= factor
    m.body_inertia[:] *= factor
    return m
