"""Inverse kinematics: weighted damped least squares for a site position (and one axis).

With ``J`` the site Jacobian over the joints the IK may move (translational, stacked
with ``w_n`` times the rotational one when an axis direction is asked for), ``W`` the
diagonal joint weights (a heavier joint moves less) and ``e`` the task error,

    J^+_mu = W^-1 J^T (J W^-1 J^T + mu^2 I)^-1
    dq     = J^+_lambda e + k_n (g - J^+_mu J g),      g = q_rest - q
    e      = [x* - x(q);  w_n (a(q) x a*)]

``lambda`` damps the task step; the null-space pull towards ``q_rest`` is projected with
``mu`` (default ``1e-6``: the exact projector). ``q`` is clipped to the joint ranges after
every step.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from dmp_lwppr._validation import as_float_array
from dmp_lwppr.sim.configuration import Configuration
from dmp_lwppr.sim.model import _HINGE, _SLIDE, site_id

__all__ = ["solve_ik"]


@dataclass(frozen=True)
class _Task:
    """What one IK solve drives: a site, its dofs and their bounds, an optional axis."""

    site: int
    dofs: np.ndarray
    qadr: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    w_inv: np.ndarray
    axis: np.ndarray | None
    normal_axis: int
    normal_weight: float


def _make_task(
    model: mujoco.MjModel,
    *,
    site: str | int,
    dofs: Any,
    normal: Any | None,
    normal_axis: int,
    normal_weight: float,
    joint_weights: Any | None,
    range_margin: float,
) -> _Task:
    """Validate the dofs and build the bounds (joint ranges less ``range_margin``)."""
    dofs = np.asarray(dofs, dtype=int)
    dof_jnt = model.dof_jntid[dofs]
    if np.any((model.jnt_type[dof_jnt] != _HINGE) & (model.jnt_type[dof_jnt] != _SLIDE)):
        raise ValueError("dofs: IK supports hinge and slide joints only")
    limited = model.jnt_limited[dof_jnt].astype(bool)
    lo = np.where(limited, model.jnt_range[dof_jnt, 0] + range_margin, -np.inf)
    hi = np.where(limited, model.jnt_range[dof_jnt, 1] - range_margin, np.inf)
    weights = np.ones(len(dofs)) if joint_weights is None else joint_weights
    w = as_float_array("joint_weights", weights, ndim=1)
    if w.shape != dofs.shape or np.any(w <= 0):
        raise ValueError(f"joint_weights: expected {len(dofs)} positive values, got {w}")
    axis = None
    if normal is not None:
        axis = as_float_array("normal", normal, ndim=1)
        if axis.shape != (3,) or not np.linalg.norm(axis) > 0:
            raise ValueError(f"normal: expected a non-zero vector of shape (3,), got {axis}")
        axis = axis / np.linalg.norm(axis)
    return _Task(
        site=site_id(model, site), dofs=dofs, qadr=model.jnt_qposadr[dof_jnt], lo=lo, hi=hi,
        w_inv=1.0 / w, axis=axis, normal_axis=int(normal_axis),
        normal_weight=float(normal_weight),
    )  # fmt: skip


def _error_and_jacobian(
    cfg: Configuration, task: _Task, x_star: np.ndarray
) -> tuple[np.ndarray, np.ndarray, float]:
    """Task error ``e``, Jacobian ``J`` (rows of ``e``, len(dofs)) and the scalar error
    ``|e_p| + w_n |e_r|`` at the configuration's current state."""
    e_p = x_star - cfg.data.site_xpos[task.site]
    jac = cfg.site_jacobian(task.site, task.dofs)
    if task.axis is None:
        return e_p, jac, float(np.linalg.norm(e_p))
    a = cfg.data.site_xmat[task.site].reshape(3, 3)[:, task.normal_axis]
    e_r = np.cross(a, task.axis)
    wn = task.normal_weight
    e = np.concatenate([e_p, wn * e_r])
    jac = np.vstack([jac, wn * cfg.site_rotation_jacobian(task.site, task.dofs)])
    return e, jac, float(np.linalg.norm(e_p) + wn * np.linalg.norm(e_r))


@dataclass(frozen=True)
class _Iteration:
    """Settings of the iteration: ``lambda^2``, ``mu^2``, ``k_n`` and the stopping rule."""

    lam2: float
    mu2: float
    k_n: float
    tol: float
    max_iter: int
    converge_on_step: bool


def _dls_step(
    jac: np.ndarray, e: np.ndarray, g: np.ndarray, task: _Task, it: _Iteration
) -> np.ndarray:
    """``dq = J^+_lambda e + k_n (g - J^+_mu J g)`` (module docstring)."""
    jw = jac * task.w_inv
    jwjt = jac @ jw.T
    eye = np.eye(len(e))
    dq = jw.T @ np.linalg.solve(jwjt + it.lam2 * eye, e)
    return dq + it.k_n * (g - jw.T @ np.linalg.solve(jwjt + it.mu2 * eye, jac @ g))


def _solve_one(
    cfg: Configuration, task: _Task, x_star: np.ndarray, rest: np.ndarray, it: _Iteration
) -> float:
    """Iterate on ``cfg`` (its joints ``task.qadr``) towards ``x_star``; the final error."""
    q = cfg.data.qpos.copy()
    for _ in range(it.max_iter):
        cfg.update(q)
        e, jac, err = _error_and_jacobian(cfg, task, x_star)
        if not it.converge_on_step and err < it.tol:
            break
        dq = _dls_step(jac, e, rest - q[task.qadr], task, it)
        q[task.qadr] = np.clip(q[task.qadr] + dq, task.lo, task.hi)
        if it.converge_on_step and err < it.tol and np.linalg.norm(dq) < it.tol:
            break
    cfg.update(q)
    return _error_and_jacobian(cfg, task, x_star)[2]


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
    nullspace_damping: float = 1e-6,
    tol: float = 1e-10,
    max_iter: int = 100,
    converge_on_step: bool = True,
    normal: Any | None = None,
    normal_axis: int = 1,
    normal_weight: float = 0.3,
    joint_weights: Any | None = None,
    range_margin: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Damped least-squares IK for a site position (and axis), along a sequence of targets.

    For each target ``x*`` (warm-started from the previous solution, linearly
    extrapolated), iterate the step of the module docstring on the joints ``dofs`` (all
    others stay at ``q_init``) until the error and the step are below ``tol``, or
    ``max_iter`` steps. The null-space pull keeps the solution (nearly) a function of the
    target alone (Gauss-Newton on ``min |q - q_rest|^2 s.t. x(q) = x*`` for ``k_n = 1``).

    Parameters
    ----------
    model : mujoco.MjModel
    targets : array_like, shape (N, 3)
        Site positions (m, world frame).
    site : str or int
    q_init, q_rest : array_like, shape (nq,)
        Start configuration (also the value of every joint not in ``dofs``) and the
        null-space attractor (default ``q_init``), both clipped to the bounds.
    dofs : array_like of int, shape (m,)
        Dof indices the IK may move (1-DoF joints only).
    damping, nullspace_damping : float, default 1e-3, 1e-6
        ``lambda`` of the step and ``mu`` of the null-space projector (m).
    nullspace_gain : float, default 1
        ``k_n`` per iteration.
    tol, max_iter : float, int, default 1e-10, 100
        Threshold of the error (m) and the step (rad); iterations per target at most.
    converge_on_step : bool, default True
        If false, stop as soon as the error is below ``tol`` (before taking the step).
    normal, normal_axis, normal_weight : array_like (3,), int, float; None, 1, 0.3
        Desired world direction of the site's ``normal_axis`` rotation column (none:
        position only), and ``w_n`` (m per rad of misalignment in the stacked error).
    joint_weights : array_like, shape (m,), optional
        ``W``: cost of moving each dof (default 1 each).
    range_margin : float, default 0
        The solution stays this far (rad) inside the joint ranges.

    Returns
    -------
    Q : ndarray, shape (N, nq)
        Configurations.
    err : ndarray, shape (N,)
        Final error per target ``|e_p| + w_n |e_r|`` (m).
    """
    task = _make_task(
        model, site=site, dofs=dofs, normal=normal, normal_axis=normal_axis,
        normal_weight=normal_weight, joint_weights=joint_weights, range_margin=range_margin,
    )  # fmt: skip
    targets, q, rest = _inputs(model, task, targets, q_init, q_rest)
    cfg = Configuration(model, q)
    it = _Iteration(damping**2, nullspace_damping**2, float(nullspace_gain), float(tol),
                    int(max_iter), bool(converge_on_step))  # fmt: skip
    Q = np.empty((len(targets), model.nq))
    err = np.empty(len(targets))
    prev = q[task.qadr].copy()
    for n, x_star in enumerate(targets):
        qa = cfg.data.qpos[task.qadr].copy()
        cfg.data.qpos[task.qadr] = np.clip(2 * qa - prev, task.lo, task.hi) if n > 1 else qa
        prev = qa
        err[n] = _solve_one(cfg, task, x_star, rest, it)
        Q[n] = cfg.data.qpos
    return Q, err


def _inputs(
    model: mujoco.MjModel, task: _Task, targets: Any, q_init: Any, q_rest: Any | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Checked targets (N, 3), start (nq,) and attractor (m,), clipped to the bounds."""
    targets = as_float_array("targets", targets, ndim=2)
    if targets.shape[1] != 3:
        raise ValueError(f"targets: expected shape (N, 3), got {targets.shape}")
    q = as_float_array("q_init", q_init, ndim=1).copy()
    if q.shape != (model.nq,):
        raise ValueError(f"q_init: expected shape ({model.nq},), got {q.shape}")
    rest = q.copy() if q_rest is None else as_float_array("q_rest", q_rest, ndim=1)
    rest = np.clip(rest[task.qadr], task.lo, task.hi)
    q[task.qadr] = np.clip(q[task.qadr], task.lo, task.hi)
    return targets, q, rest
