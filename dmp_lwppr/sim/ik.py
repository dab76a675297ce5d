"""Inverse kinematics: damped least squares for a site position, with a null-space pull.

    dq = J^T (J J^T + lambda^2 I)^-1 e + k_n (I - J^+ J) (q_rest - q),   e = x* - x(q)

with ``J`` the translational site Jacobian over the joints the IK may move.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from dmp_lwppr._validation import as_float_array
from dmp_lwppr.sim.model import _HINGE, _SLIDE, site_id

__all__ = ["solve_ik"]


def solve_ik(
    model: mujoco.MjModel,
    targets: Any,
    *,
    site: str | int,
    q_init: Any,
    dofs: Any,
    q_rest: Any | None = None,
    damping: float = 1e-3,
    nullspace_gain: float = 1.0,
    tol: float = 1e-10,
    max_iter: int = 100,
) -> tuple[np.ndarray, np.ndarray]:
    """Damped least-squares IK for a site position, along a sequence of targets.

    For each target ``x*`` (warm-started from the previous solution, linearly
    extrapolated), iterate on the joints ``dofs`` (all others stay at ``q_init``)

        e = x* - x(q),   J = d x / d q[dofs]   (3 x m, ``mj_jacSite``)
        dq = J^T (J J^T + lambda^2 I)^-1 e + k_n (I - J^+ J) (q_rest - q)

    until ``|e| < tol`` (m) and the step is below ``tol`` (rad), then clip to the joint
    ranges. The null-space term pulls the redundant joints towards ``q_rest``, so the
    solution is (nearly) a function of the target alone and does not wander over a long
    drifting task. With ``k_n = 1`` the iteration is Gauss-Newton on
    ``min |q - q_rest|^2  s.t.  x(q) = x*`` and converges in a few steps.

    Parameters
    ----------
    model : mujoco.MjModel
    targets : array_like, shape (N, 3)
        Site positions (m, world frame).
    site : str or int
    q_init : array_like, shape (nq,)
        Start configuration (also the value of every joint not in ``dofs``).
    dofs : array_like of int, shape (m,)
        Dof indices the IK may move (1-DoF joints only).
    q_rest : array_like, shape (nq,), optional
        Null-space attractor; default ``q_init``.
    damping : float, default 1e-3
        ``lambda`` (m).
    nullspace_gain : float, default 1
        ``k_n`` per iteration.
    tol : float, default 1e-10
    max_iter : int, default 100

    Returns
    -------
    Q : ndarray, shape (N, nq)
        Configurations.
    err : ndarray, shape (N,)
        Final position error ``|e|`` per target (m).
    """
    targets = as_float_array("targets", targets, ndim=2)
    if targets.shape[1] != 3:
        raise ValueError(f"targets: expected shape (N, 3), got {targets.shape}")
    sid = site_id(model, site)
    q = as_float_array("q_init", q_init, ndim=1).copy()
    if q.shape != (model.nq,):
        raise ValueError(f"q_init: expected shape ({model.nq},), got {q.shape}")
    rest = q.copy() if q_rest is None else as_float_array("q_rest", q_rest, ndim=1)
    dofs = np.asarray(dofs, dtype=int)
    dof_jnt = model.dof_jntid[dofs]
    if np.any((model.jnt_type[dof_jnt] != _HINGE) & (model.jnt_type[dof_jnt] != _SLIDE)):
        raise ValueError("dofs: IK supports hinge and slide joints only")
    qadr = model.jnt_qposadr[dof_jnt]
    limited = model.jnt_limited[dof_jnt].astype(bool)
    lo = np.where(limited, model.jnt_range[dof_jnt, 0], -np.inf)
    hi = np.where(limited, model.jnt_range[dof_jnt, 1], np.inf)
    data = mujoco.MjData(model)
    jacp = np.zeros((3, model.nv))
    eye3 = np.eye(3)
    lam2 = damping**2
    Q = np.empty((len(targets), model.nq))
    err = np.empty(len(targets))
    prev = q[qadr].copy()
    for n, x_star in enumerate(targets):
        qa = q[qadr]
        guess = np.clip(2 * qa - prev, lo, hi) if n > 1 else qa
        prev = qa.copy()
        q[qadr] = guess
        for _ in range(max_iter):
            data.qpos[:] = q
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            e = x_star - data.site_xpos[sid]
            mujoco.mj_jacSite(model, data, jacp, None, sid)
            J = jacp[:, dofs]
            JJt = J @ J.T
            dq = J.T @ np.linalg.solve(JJt + lam2 * eye3, e)
            g = rest[qadr] - q[qadr]
            Jpinv_g = J.T @ np.linalg.solve(JJt + 1e-12 * eye3, J @ g)
            dq += nullspace_gain * (g - Jpinv_g)
            q[qadr] = np.clip(q[qadr] + dq, lo, hi)
            if np.linalg.norm(e) < tol and np.linalg.norm(dq) < tol:
                break
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        err[n] = np.linalg.norm(x_star - data.site_xpos[sid])
        Q[n] = q
    return Q, err
