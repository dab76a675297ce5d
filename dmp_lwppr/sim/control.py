"""Joint-space control: low PD gains from the inertia and feedforward torque models.

    tau = tau_ff(q_des, qd_des, qdd_des) + kp (q_des - q) + kd (qd_des - qd)

``kp_j = M_jj (2 pi f)^2`` and ``kd_j = 2 zeta M_jj (2 pi f)``; the rigid-body
feedforward is ``tau = M(q) qdd + c(q, qd) + g(q)`` evaluated by ``mujoco.mj_inverse``.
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
        self._data.qpos[:] = model.qpos0 if q_full is None else np.asarray(q_full, float)

    def __call__(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        d, a = self._data, self._act
        d.qpos[a.qpos_ids] = q
        d.qvel[a.dof_ids] = qd
        d.qacc[a.dof_ids] = qdd
        mujoco.mj_inverse(self.model, d)
        return d.qfrc_inverse[a.dof_ids].copy()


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
