"""The desired joint trajectory of the inverse dynamics experiments (paper section 3.1).

A Cartesian task (:class:`~dmp_lwppr.experiments.tasks.Figure8Task`) becomes a joint
trajectory by damped least-squares inverse kinematics on a grid ``t_i = i ik_dt``
(:func:`dmp_lwppr.sim.ik.solve_ik`), then a cubic spline ``S`` through the solutions
(not-a-knot ends) evaluated with its derivatives on the control grid ``t_k = k dt``:

    q_des(t_k) = S(t_k),   qd_des(t_k) = S'(t_k),   qdd_des(t_k) = S''(t_k)

The spline's relative error in ``qdd`` is about ``(2 pi f_max ik_dt)^2 / 12`` for
harmonics up to ``f_max``. A joint-space task
(:class:`~dmp_lwppr.experiments.tasks.WholeBodyTask`) gives ``q, qd, qdd`` in closed
form; its hand path ``x`` is the forward kinematics of ``q`` and ``xd, xdd`` are its
second-order finite differences.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from scipy.interpolate import CubicSpline

from dmp_lwppr._validation import as_float_array, positive
from dmp_lwppr.experiments.tasks import Figure8Task, WholeBodyTask
from dmp_lwppr.sim.configuration import Configuration
from dmp_lwppr.sim.ik import solve_ik
from dmp_lwppr.sim.model import ActuatedJoints, actuated_joints, chain_dofs, object_id, site_id

__all__ = ["DesiredTrajectory"]


def _control_dt(model: mujoco.MjModel, duration: float, dt: float | None) -> float:
    """The control grid step (default the model's time step), with ``duration`` checked."""
    positive("duration", duration)
    return positive("dt", model.opt.timestep if dt is None else dt)


def _full_posture(model: mujoco.MjModel, name: str, q: Any | None) -> np.ndarray:
    """A full configuration, shape (nq,): ``q`` checked, or ``model.qpos0``."""
    if q is None:
        return model.qpos0.copy()
    qv = as_float_array(name, q, ndim=1)
    if qv.shape != (model.nq,):
        raise ValueError(f"{name}: expected shape ({model.nq},), got {qv.shape}")
    return qv


def _ik_dofs(
    model: mujoco.MjModel, sid: int, act: ActuatedJoints, ik_joints: list[str] | None
) -> np.ndarray:
    """Dofs the IK moves: the named joints, or the actuated ones between site and world."""
    if ik_joints is None:
        chain = chain_dofs(model, model.site_bodyid[sid])
        dofs = np.array([d for d in chain if d in act.dof_ids])
    else:
        ids = [object_id(model, "joint", name, what="ik_joints") for name in ik_joints]
        dofs = np.array([int(model.jnt_dofadr[j]) for j in ids])
    if len(dofs) == 0:
        raise ValueError("ik_joints: no actuated joint moves the site")
    return dofs


@dataclass
class DesiredTrajectory:
    """Desired joint trajectory of the actuated joints on a uniform time grid.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Time (s), ``t[k] = k * dt``.
    q, qd, qdd : ndarray, shape (N, n)
        Desired positions (rad or m), velocities, accelerations of the actuated joints, in
        :func:`~dmp_lwppr.sim.model.actuated_joints` order.
    x, xd, xdd : ndarray, shape (N, 3)
        The Cartesian figure-8 the IK was solved for (m, m/s, m/s^2).
    q_full0 : ndarray, shape (nq,)
        Full configuration at ``t = 0`` (for the joints not in the IK).
    ik_error : ndarray, shape (N_ik,)
        Residual of the IK on its grid (m).
    site : int
        End-effector site index.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    x: np.ndarray
    xd: np.ndarray
    xdd: np.ndarray
    q_full0: np.ndarray
    ik_error: np.ndarray
    site: int

    @property
    def dt(self) -> float:
        """Grid step (s)."""
        return float(self.t[1] - self.t[0])

    @classmethod
    def from_task(
        cls,
        model: mujoco.MjModel,
        task: Figure8Task,
        *,
        site: str | int,
        duration: float,
        q_home: Any | None = None,
        ik_joints: list[str] | None = None,
        dt: float | None = None,
        ik_dt: float = 0.004,
        ik_damping: float = 1e-3,
    ) -> DesiredTrajectory:
        """Solve the IK of ``task`` over ``[0, duration]`` and differentiate it.

        The IK (:func:`~dmp_lwppr.sim.ik.solve_ik`) is solved to 1e-10 m on a grid of
        step ``ik_dt`` (rounded to a multiple of ``dt``); ``q_des, qd_des, qdd_des`` are
        the cubic spline through those solutions and its first two derivatives on the
        control grid ``t_k = k dt`` (default ``dt`` = the model's time step).

        Parameters
        ----------
        model : mujoco.MjModel
        task : Figure8Task
        site : str or int
            End-effector site.
        duration : float
            Seconds.
        q_home : array_like, shape (nq,), optional
            Start of the IK and null-space attractor; default ``model.qpos0``.
        ik_joints : list of str, optional
            Joints the IK moves; default every actuated 1-DoF joint between the site and
            the world. All other joints are held at ``q_home``.
        dt : float, optional
        ik_dt : float, default 0.004
            Step of the IK grid (s).
        ik_damping : float, default 1e-3
            ``lambda`` of :func:`~dmp_lwppr.sim.ik.solve_ik` (m).
        """
        dt = _control_dt(model, duration, dt)
        sid = site_id(model, site)
        act = actuated_joints(model)
        q_home = _full_posture(model, "q_home", q_home)
        dofs = _ik_dofs(model, sid, act, ik_joints)
        n = int(round(duration / dt)) + 1
        t = np.arange(n) * dt
        stride = max(1, int(round(ik_dt / dt)))
        t_ik = np.arange(0, n + stride, stride) * dt  # the IK grid covers [0, duration]
        Q, err_ik = solve_ik(
            model,
            task.position(t_ik),
            site=sid,
            q_init=q_home,
            dofs=dofs,
            q_rest=q_home,
            damping=ik_damping,
        )
        spline = CubicSpline(t_ik, Q[:, act.qpos_ids], axis=0)
        x, xd, xdd = task.evaluate(t)
        return cls(
            t=t,
            q=spline(t),
            qd=spline(t, 1),
            qdd=spline(t, 2),
            x=x,
            xd=xd,
            xdd=xdd,
            q_full0=Q[0].copy(),
            ik_error=err_ik,
            site=sid,
        )

    @classmethod
    def from_joint_task(
        cls,
        model: mujoco.MjModel,
        task: WholeBodyTask,
        *,
        site: str | int,
        duration: float,
        q_full: Any | None = None,
        dt: float | None = None,
    ) -> DesiredTrajectory:
        """The desired trajectory of a joint-space task (closed form, no IK).

        ``q, qd, qdd`` are :meth:`WholeBodyTask.evaluate` on the grid ``t_k = k dt``;
        ``x`` is the position of ``site`` at ``q`` (forward kinematics,
        :class:`~dmp_lwppr.sim.configuration.Configuration`), ``xd, xdd`` its
        finite-difference derivatives (``numpy.gradient``, second order).

        Parameters
        ----------
        model : mujoco.MjModel
        task : WholeBodyTask
            In the order of :func:`~dmp_lwppr.sim.model.actuated_joints`.
        site : str or int
            The point whose Cartesian error is reported.
        duration : float
            Seconds.
        q_full : array_like, shape (nq,), optional
            Values of the coordinates that are not actuated; default ``model.qpos0``.
        dt : float, optional
            Grid step; default the model's time step.
        """
        dt = _control_dt(model, duration, dt)
        act = actuated_joints(model)
        if len(task.q_home) != act.n:
            raise ValueError(
                f"task: has {len(task.q_home)} joints, the model {act.n} actuated ones"
            )
        sid = site_id(model, site)
        full = _full_posture(model, "q_full", q_full)
        t = np.arange(int(round(duration / dt)) + 1) * dt
        q, qd, qdd = task.evaluate(t)
        x = _site_path(Configuration(model, full), sid, act.qpos_ids, q)
        xd = np.asarray(np.gradient(x, dt, axis=0))
        q0 = full.copy()
        q0[act.qpos_ids] = q[0]
        return cls(
            t=t,
            q=q,
            qd=qd,
            qdd=qdd,
            x=x,
            xd=xd,
            xdd=np.asarray(np.gradient(xd, dt, axis=0)),
            q_full0=q0,
            ik_error=np.zeros(0),
            site=sid,
        )


def _site_path(cfg: Configuration, sid: int, qpos_ids: np.ndarray, q: np.ndarray) -> np.ndarray:
    """World positions (m), shape (N, 3), of site ``sid`` with ``qpos[qpos_ids] = q[k]``."""
    qpos = cfg.q
    x = np.empty((len(q), 3))
    for k in range(len(q)):
        qpos[qpos_ids] = q[k]
        cfg.update(qpos)
        x[k] = cfg.data.site_xpos[sid]
    return x
