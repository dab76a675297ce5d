"""The closed loop of section 3.1: computed-torque tracking, optionally learning on line.

Every control step k of period ``dt`` (a multiple of the model's time step ``h``) applies

    tau_k = tau_ff(q_des_k, qd_des_k, qdd_des_k) + K_p (q_des_k - q_k) + K_d (qd_des_k - qd_k)
    ctrl  = tau_k / gear

held for ``dt / h`` simulation steps. A learner is trained on the measured sample

    (q_k, qd_k, qdd_k) -> tau_applied_k,     qdd_k = (qd(t_k + h) - qd_k) / h

with ``tau_applied`` the actuators' ``qfrc_actuator`` (after ``ctrlrange``), i.e. the
acceleration the integrator applied over the first simulation step; it equals
``mj_inverse`` of the true model up to the integrator's implicit-damping term ``h D qdd``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import mujoco
import numpy as np

from dmp_lwppr.experiments.id_learner import InverseDynamicsModel
from dmp_lwppr.experiments.id_trajectory import DesiredTrajectory
from dmp_lwppr.experiments.tracking import CartesianTracking
from dmp_lwppr.sim.control import Feedforward, PDGains
from dmp_lwppr.sim.model import ActuatedJoints, actuated_joints

__all__ = ["TrackingResult", "run_tracking", "initial_state"]

_SIGNALS = ("x", "q", "qd", "qdd", "tau", "ff")


@dataclass
class TrackingResult(CartesianTracking):
    """One closed-loop run.

    Attributes
    ----------
    controller : str
    t : ndarray, shape (N,)
        Time (s) of every control step.
    x_des, x : ndarray, shape (N, 3)
        Desired and actual end-effector positions (m).
    q_des, q, qd : ndarray, shape (N, n)
        Desired and actual joint positions (rad), actual velocities (rad/s).
    qdd : ndarray, shape (N, n)
        Measured accelerations (rad/s^2), see :func:`run_tracking`.
    tau, tau_ff : ndarray, shape (N, n)
        Applied joint torques (``qfrc_actuator``, after actuator limits) and the
        feedforward part of the command (Nm).
    wall_time : float
        Seconds of computer time for the run.
    """

    controller: str
    t: np.ndarray
    x_des: np.ndarray
    x: np.ndarray
    q_des: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    tau_ff: np.ndarray
    wall_time: float = 0.0

    def joint_rms(self, t_from: float | None = None) -> float:
        """Joint-space RMS ``sqrt(mean_k |q_k - q_des_k|^2)`` (rad, norm over all joints)."""
        sel = self._window(t_from, None)
        err = self.q[sel] - self.q_des[sel]
        return float(np.sqrt(np.mean(np.sum(err**2, axis=1))))

    def score(self, metric: str = "cartesian", t_from: float | None = None) -> float:
        """:meth:`rms` (``metric="cartesian"``, m) or :meth:`joint_rms` (``"joint"``, rad)."""
        if metric == "cartesian":
            return self.rms(t_from)
        if metric == "joint":
            return self.joint_rms(t_from)
        raise ValueError(f"metric: expected 'cartesian' or 'joint', got {metric!r}")


def initial_state(
    model: mujoco.MjModel, traj: DesiredTrajectory, act: ActuatedJoints, k: int
) -> mujoco.MjData:
    """A simulation state on ``traj`` at grid step ``k`` (zero tracking error)."""
    data = mujoco.MjData(model)
    data.qpos[:] = traj.q_full0
    data.qpos[act.qpos_ids] = traj.q[k]
    data.qvel[act.dof_ids] = traj.qd[k]
    data.time = traj.t[k]
    mujoco.mj_forward(model, data)
    return data


def _substeps(model: mujoco.MjModel, trajectory: DesiredTrajectory) -> int:
    """Simulation steps per control step, ``dt / h`` (checked to be an integer)."""
    h = float(model.opt.timestep)
    dt = trajectory.dt
    substeps = int(round(dt / h))
    if substeps < 1 or abs(substeps * h - dt) > 1e-9:
        raise ValueError(
            f"trajectory: grid step {dt} s is not a multiple of the model's timestep {h} s"
        )
    return substeps


def _step_range(
    trajectory: DesiredTrajectory, start: float, seconds: float | None
) -> tuple[int, int]:
    """First and one-past-last grid steps ``k0, k1`` of a run."""
    dt = trajectory.dt
    k0 = int(round(start / dt))
    n_grid = len(trajectory.t)
    k1 = n_grid - 1 if seconds is None else k0 + int(round(seconds / dt))
    if not (0 <= k0 < k1 <= n_grid - 1):
        raise ValueError(
            f"start, seconds: steps {k0}..{k1} outside the trajectory's 0..{n_grid - 1}"
        )
    return k0, k1


class _ComputedTorque:
    """One run's loop state: :meth:`step` is one control step, recorded in :attr:`rec`."""

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        trajectory: DesiredTrajectory,
        controller: Feedforward,
        gains: PDGains,
        learner: InverseDynamicsModel | None,
        n_steps: int,
    ) -> None:
        act = actuated_joints(model)
        self.model, self.data, self.traj = model, data, trajectory
        self.controller, self.learner = controller, learner
        self.kp, self.kd = gains.kp, gains.kd
        self.qpos_ids, self.dof_ids, self.act_ids = act.qpos_ids, act.dof_ids, act.actuator_ids
        self.inv_gear = 1.0 / act.gear
        self.h = float(model.opt.timestep)
        self.substeps = _substeps(model, trajectory)
        widths = (3, act.n, act.n, act.n, act.n, act.n)
        self.rec = {key: np.empty((n_steps, w)) for key, w in zip(_SIGNALS, widths, strict=True)}

    def step(self, i: int, k: int) -> None:
        """Control step ``k`` of the trajectory, the ``i``-th of the run."""
        model, data, rec = self.model, self.data, self.rec
        traj = self.traj
        mujoco.mj_step1(model, data)
        q = data.qpos[self.qpos_ids]
        qd = data.qvel[self.dof_ids]
        ff = self.controller(traj.q[k], traj.qd[k], traj.qdd[k])
        tau = ff + self.kp * (traj.q[k] - q) + self.kd * (traj.qd[k] - qd)
        data.ctrl[self.act_ids] = tau * self.inv_gear
        rec["x"][i] = data.site_xpos[traj.site]
        mujoco.mj_step2(model, data)
        qdd = (data.qvel[self.dof_ids] - qd) * (1.0 / self.h)
        applied = data.qfrc_actuator[self.dof_ids]
        for _ in range(self.substeps - 1):
            mujoco.mj_step(model, data)
        if self.learner is not None:
            self.learner.update(q, qd, qdd, applied)
        for key, value in zip(_SIGNALS[1:], (q, qd, qdd, applied, ff), strict=True):
            rec[key][i] = value


def run_tracking(
    model: mujoco.MjModel,
    trajectory: DesiredTrajectory,
    *,
    controller: Feedforward,
    gains: PDGains,
    seconds: float | None = None,
    start: float = 0.0,
    learner: InverseDynamicsModel | None = None,
    data: mujoco.MjData | None = None,
) -> TrackingResult:
    """Track ``trajectory`` with a computed-torque controller; optionally learn on line.

    Each control step computes ``tau_k`` (module docstring), sets ``ctrl = tau_k / gear``
    and holds it for ``dt / h`` simulation steps (``mj_step1`` / ``mj_step2``, then
    ``mj_step``). If ``learner`` is given it is trained at every control step,
    ``learner.update(q_k, qd_k, qdd_k, tau_applied_k)``, on the acceleration measured
    over the first simulation step and the torque the actuators applied.

    Parameters
    ----------
    model : mujoco.MjModel
        The simulated robot.
    trajectory : DesiredTrajectory
    controller : Feedforward
    gains : PDGains
    seconds : float, optional
        Duration; default to the end of the trajectory.
    start : float, default 0
        Start time on the trajectory (s).
    learner : OnlineInverseDynamics, optional
        Trained at every step when given.
    data : mujoco.MjData, optional
        State to continue from (e.g. the previous segment of a training run); default a
        new state on the trajectory at ``start`` (zero tracking error).

    Returns
    -------
    TrackingResult
    """
    _substeps(model, trajectory)
    k0, k1 = _step_range(trajectory, start, seconds)
    if data is None:
        data = initial_state(model, trajectory, actuated_joints(model), k0)
    loop = _ComputedTorque(model, data, trajectory, controller, gains, learner, k1 - k0)
    wall = time.perf_counter()
    for i in range(k1 - k0):
        loop.step(i, k0 + i)
    wall = time.perf_counter() - wall
    rec = loop.rec
    return TrackingResult(
        controller=getattr(controller, "name", type(controller).__name__),
        t=trajectory.t[k0:k1].copy(),
        x_des=trajectory.x[k0:k1].copy(),
        x=rec["x"],
        q_des=trajectory.q[k0:k1].copy(),
        q=rec["q"],
        qd=rec["qd"],
        qdd=rec["qdd"],
        tau=rec["tau"],
        tau_ff=rec["ff"],
        wall_time=wall,
    )
