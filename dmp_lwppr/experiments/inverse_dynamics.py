"""On-line inverse dynamics learning on the humanoid (paper section 3.1, Figure 2).

The paper's experiment, in MuJoCo: a robot's hand tracks a figure-8 drawn in a plane in
front of the body, under a computed-torque controller

    tau = tau_ff(q_des, qd_des, qdd_des) + K_p (q_des - q) + K_d (qd_des - qd)

with low PD gains, so that tracking quality is decided by the feedforward model
``tau_ff``. The feedforward is one of

- nothing (``pd_only``, the paper's ``x_nouff``);
- the true rigid-body model, ``mujoco.mj_inverse`` on the simulated model itself
  (``exact_model``, the paper's ``x_sim``);
- ``mj_inverse`` on a copy of the model whose masses and inertias are all 20 % too large
  (``rigid_body_wrong``: a rigid-body model with wrong parameters);
- the rigid-body model whose parameters were identified by least squares from the
  measured training data (``identified_rigid_body``, the paper's ``x_param``, the
  estimated rigid-body model [25]; :mod:`dmp_lwppr.sim.identification`);
- an LWPPR model learned on line (``lwppr``, the paper's ``x_lwpr``), with inputs
  ``(q, qd, qdd)`` of every actuated joint and outputs their torques, trained at every
  control step while the robot performs a pseudo-randomly drifting version of the task.

Two tasks: the paper's figure-8 of the right hand (:func:`humanoid_experiment`, scored by
the hand's Cartesian RMS) and a whole-body squat with a torso twist
(:func:`whole_body_experiment`, :class:`WholeBodyTask`, scored by the joint-space RMS)
in which the leg and trunk torques matter.

The module is generic over an ``mujoco.MjModel`` whose actuators are joint ``motor``
actuators on hinge or slide joints; the end effector is a site.

Decisions (the humanoid experiment, :func:`humanoid_experiment`):

- Control at 500 Hz: each command is held for two 1 ms simulation steps (the paper's
  robot looked its model up at 480 Hz). The learner is updated at every control step.
- Learning target: the torque the actuators applied (``qfrc_actuator``) for the measured
  ``(q, qd, qdd)``, with ``qdd`` the velocity change over the first simulation step of
  the hold. That is what a robot knows; ``mj_inverse`` of the true model would leak the
  answer into the learner. (Both agree to the integrator's implicit damping term.)
- Test pattern: the training figure-8 without drift, at 2 Hz, 2.5 s, RMS over
  ``t >= 0.5 s`` (the first half second holds the start-up transient of the PD-only and
  wrong-model runs). All runs start on the desired trajectory.
- Low gains: ``kp = M_jj (2 pi 4 Hz)^2``, critically damped (:func:`pd_gains`); the PD
  controller alone then misses the 0.1 m x 0.2 m figure by 5 cm RMS.
- Learner (:data:`HUMANOID_LEARNER`, :data:`WHOLE_BODY_LEARNER`): inputs ``q, qd, qdd``
  of all 32 joints (96), outputs the torques of all 32 joints; the initial metric is
  derived from the task, ``init_D = a r_i`` with ``r_i``
  (:meth:`Experiment.task_excitation`) the share of input i's expected range that the
  desired training trajectory moves, so no input is named by hand.
  :data:`CHAIN_LEARNER` is the reduced alternative (the 10 joints between the hand and
  the welded pelvis in and out). The regressor's settings for these high-dimensional
  inputs and the reasons are in :attr:`OnlineInverseDynamics.DEFAULT_REGRESSOR_PARAMS`,
  :data:`HUMANOID_LEARNER`, :data:`WHOLE_BODY_LEARNER` and ``docs/decisions.md``.
- Identified baseline (:meth:`Experiment.identified_model`): the rigid-body parameters
  fitted by least squares to every 5th sample of the training run the learner saw.
- Whole-body task (:func:`whole_body_experiment`): one squat with a +-30 deg torso twist
  per second (:data:`WHOLE_BODY_MOTION_DEG`), test 3.5 s, joint-space RMS over
  ``t >= 0.5 s``; training drift of the moving joints' offsets (0.1 rad), amplitude
  (20 %) and speed (25 %).

Layout (pure functions apart from stateful classes):

- :class:`Figure8Task`: the Cartesian figure-8, closed form position / velocity /
  acceleration, with optional pseudo-random drift of its centre and speed;
  :class:`WholeBodyTask`: the joint-space squat with twist, closed form, with drift;
- :func:`solve_ik`, :class:`DesiredTrajectory`: damped least-squares inverse kinematics
  over a time grid, then ``q_des, qd_des, qdd_des`` from a cubic spline through the IK
  solutions (:meth:`DesiredTrajectory.from_joint_task`: directly from a joint task);
- :class:`PDGains`, :func:`pd_gains`; feedforward models :class:`NoFeedforward`,
  :class:`MjInverseFeedforward` (with :func:`scaled_inertia_model` for the wrong one) and
  :class:`LearnedFeedforward`;
- :class:`OnlineInverseDynamics`: the learner (an :class:`~dmp_lwppr.lwppr.regressor.LWPPR`);
- :func:`run_tracking`: the closed loop, optionally training the learner at every step;
- :func:`learning_curve`: the Figure 2b protocol (train, freeze, test, repeat);
- :class:`Experiment`, :func:`humanoid_experiment`, :func:`whole_body_experiment`: the two
  set-ups, with the baselines (:meth:`Experiment.baselines`, including the identified
  rigid-body model :meth:`Experiment.identified_model`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Any

import mujoco
import numpy as np
from scipy.interpolate import CubicSpline

from dmp_lwppr._validation import as_float_array
from dmp_lwppr.experiments.tasks import Figure8Task, WholeBodyTask
from dmp_lwppr.experiments.tracking import CartesianTracking
from dmp_lwppr.sim.control import (
    Feedforward,
    MjInverseFeedforward,
    NoFeedforward,
    PDGains,
    pd_gains,
    scaled_inertia_model,
)
from dmp_lwppr.sim.ik import solve_ik
from dmp_lwppr.sim.model import ActuatedJoints, actuated_joints, chain_dofs, site_id

_HINGE = int(mujoco.mjtJoint.mjJNT_HINGE)
_SLIDE = int(mujoco.mjtJoint.mjJNT_SLIDE)
_TRN_JOINT = int(mujoco.mjtTrn.mjTRN_JOINT)

__all__ = [
    "Figure8Task",
    "WholeBodyTask",
    "ActuatedJoints",
    "actuated_joints",
    "chain_dofs",
    "solve_ik",
    "DesiredTrajectory",
    "PDGains",
    "pd_gains",
    "Feedforward",
    "NoFeedforward",
    "MjInverseFeedforward",
    "scaled_inertia_model",
    "LearnedFeedforward",
    "OnlineInverseDynamics",
    "TrackingResult",
    "run_tracking",
    "LearningCurve",
    "learning_curve",
    "Experiment",
    "humanoid_experiment",
    "whole_body_experiment",
    "whole_body_task",
]


# --------------------------------------------------------------------------------------
# Model bookkeeping
# --------------------------------------------------------------------------------------


# --------------------------------------------------------------------------------------
# Inverse kinematics and the desired joint trajectory
# --------------------------------------------------------------------------------------


@dataclass
class DesiredTrajectory:
    """Desired joint trajectory of the actuated joints on a uniform time grid.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Time (s), ``t[k] = k * dt``.
    q, qd, qdd : ndarray, shape (N, n)
        Desired positions (rad or m), velocities, accelerations of the actuated joints, in
        :func:`actuated_joints` order.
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

        The IK (:func:`solve_ik`) is solved to 1e-10 m on a grid of step ``ik_dt``
        (rounded to a multiple of ``dt``); ``q_des, qd_des, qdd_des`` are the cubic spline
        through those solutions (scipy ``CubicSpline``, not-a-knot ends) and its first
        two derivatives, evaluated on the control grid ``t_k = k dt`` (default ``dt`` =
        the model's time step: one control step is one simulation step). The three are
        consistent by construction; at 4 ms and a 2 Hz figure-8 (harmonics up to 4 Hz)
        the spline's relative error is about ``(2 pi 4 Hz ik_dt)^2 / 12 < 0.1 %`` in
        ``qdd`` and far less in ``q``.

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
            ``lambda`` of :func:`solve_ik` (m).
        """
        if not (np.isfinite(duration) and duration > 0):
            raise ValueError(f"duration: must be positive, got {duration!r}")
        dt = float(model.opt.timestep if dt is None else dt)
        if not dt > 0:
            raise ValueError(f"dt: must be positive, got {dt!r}")
        sid = site_id(model, site)
        act = actuated_joints(model)
        q_home = model.qpos0.copy() if q_home is None else as_float_array("q_home", q_home, ndim=1)
        if q_home.shape != (model.nq,):
            raise ValueError(f"q_home: expected shape ({model.nq},), got {q_home.shape}")
        if ik_joints is None:
            dofs = np.array(
                [d for d in chain_dofs(model, model.site_bodyid[sid]) if d in act.dof_ids]
            )
        else:
            dofs_l = []
            for name in ik_joints:
                j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
                if j < 0:
                    raise ValueError(f"ik_joints: no joint named {name!r}")
                dofs_l.append(int(model.jnt_dofadr[j]))
            dofs = np.array(dofs_l)
        if len(dofs) == 0:
            raise ValueError("ik_joints: no actuated joint moves the site")
        n = int(round(duration / dt)) + 1
        t = np.arange(n) * dt
        stride = max(1, int(round(ik_dt / dt)))
        k_ik = np.arange(0, n + stride, stride)  # the IK grid covers [0, duration]
        t_ik = k_ik * dt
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
        ``x`` is the position of ``site`` at ``q`` (forward kinematics), ``xd, xdd`` its
        finite-difference derivatives (``numpy.gradient``, second order).

        Parameters
        ----------
        model : mujoco.MjModel
        task : WholeBodyTask
            In the order of :func:`actuated_joints`.
        site : str or int
            The point whose Cartesian error is reported.
        duration : float
            Seconds.
        q_full : array_like, shape (nq,), optional
            Values of the coordinates that are not actuated; default ``model.qpos0``.
        dt : float, optional
            Grid step; default the model's time step.
        """
        if not (np.isfinite(duration) and duration > 0):
            raise ValueError(f"duration: must be positive, got {duration!r}")
        dt = float(model.opt.timestep if dt is None else dt)
        if not dt > 0:
            raise ValueError(f"dt: must be positive, got {dt!r}")
        act = actuated_joints(model)
        if len(task.q_home) != act.n:
            raise ValueError(
                f"task: has {len(task.q_home)} joints, the model {act.n} actuated ones"
            )
        sid = site_id(model, site)
        full = model.qpos0.copy() if q_full is None else as_float_array("q_full", q_full, ndim=1)
        t = np.arange(int(round(duration / dt)) + 1) * dt
        q, qd, qdd = task.evaluate(t)
        data = mujoco.MjData(model)
        data.qpos[:] = full
        x = np.empty((len(t), 3))
        for k in range(len(t)):
            data.qpos[act.qpos_ids] = q[k]
            mujoco.mj_kinematics(model, data)
            x[k] = data.site_xpos[sid]
        xd = np.gradient(x, dt, axis=0)
        q0 = full.copy()
        q0[act.qpos_ids] = q[0]
        return cls(
            t=t,
            q=q,
            qd=qd,
            qdd=qdd,
            x=x,
            xd=xd,
            xdd=np.gradient(xd, dt, axis=0),
            q_full0=q0,
            ik_error=np.zeros(0),
            site=sid,
        )


# --------------------------------------------------------------------------------------
# Controllers
# --------------------------------------------------------------------------------------


class LearnedFeedforward:
    """Feedforward from an :class:`OnlineInverseDynamics` learner (the paper's ``x_lwpr``)."""

    name = "lwppr"

    def __init__(self, learner: OnlineInverseDynamics) -> None:
        self.learner = learner

    def __call__(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        return self.learner.predict(q, qd, qdd)


# --------------------------------------------------------------------------------------
# The learner
# --------------------------------------------------------------------------------------


class OnlineInverseDynamics:
    """On-line inverse dynamics model ``tau = f(q, qd, qdd)`` learned with LWPPR.

    Input ``x = [q, qd, qdd] / input_scale`` (3n dimensions, each divided by its expected
    range so that all inputs are of order 1 and one isotropic ``init_D`` fits them all;
    or the subset of joints ``inputs``), output the n joint torques (Nm), or the subset
    ``outputs`` of them (the others are predicted as 0).

    Parameters
    ----------
    n_joints : int
        n, the number of actuated joints.
    input_scale : array_like, shape (3 n,)
        Expected range (e.g. a few standard deviations) of every input, in its units
        (rad, rad/s, rad/s^2); floored by the caller for joints that hardly move.
    outputs : array_like of int, optional
        Indices of the joints whose torque is learned; default all.
    inputs : array_like of int, optional
        Indices of the joints whose ``q, qd, qdd`` are inputs; default all.
    output_scale : array_like, shape (n,), optional
        Expected range of every torque (Nm): the regressor's ``norm_out`` (unless
        ``regressor_params`` sets it).
    regressor_params : dict, optional
        Keyword arguments of :class:`~dmp_lwppr.lwppr.regressor.LWPPR`; default
        :attr:`DEFAULT_REGRESSOR_PARAMS`.

    Attributes
    ----------
    regressor : LWPPR
    n_updates : int
    """

    #: LWPPR settings for high-dimensional inputs normalised by their expected ranges
    #: (inputs of std about 0.5, see :func:`expected_input_scale`). Measured on the
    #: humanoid (30 inputs, 10 outputs, RMS on the test figure-8 after 60 s of learning;
    #: exact model 0.55 mm, wrong rigid-body model 10.4 mm):
    #:
    #: - ``diag_only`` (LWPPR's default): a diagonal metric, O(d) per RF and update;
    #: - ``init_D = 4``: an RF's half-width ``1 / sqrt(4) = 0.5`` normalised units is about
    #:   one input standard deviation in every direction. Wider RFs learn faster but level
    #:   off higher, narrower ones need more RFs and data (w_gen 0.1: init_D 1: 2.8 mm,
    #:   2: 1.9 mm, 3: 0.88 mm, 4: 0.70 mm, 8: 1.2 mm);
    #: - ``w_gen = 0.01``: a new RF only where no RF is activated above 0.01, i.e. RFs
    #:   about 1.5 normalised units (3 standard deviations) apart, heavily overlapping. In
    #:   30-D the activations fall fast, and LWPR's usual 0.1 - 0.2 tile the data far more
    #:   densely than accuracy needs (init_D 4, w_gen 0.2 / 0.1 / 0.05 / 0.02 / 0.01 /
    #:   0.005: 0.60 / 0.70 / 0.57 / 0.57 / 0.58 / 0.63 mm with 2540 / 1350 / 860 / 620 /
    #:   500 / 460 RFs), while lookup and update cost grow with the RFs: w_gen 0.01
    #:   looks up at ~15 kHz and updates at ~8 kHz where 0.1 managed ~3.4 kHz and ~2.3 kHz;
    #: - ``update_D = False``: the metric stays at ``init_D``: learning it (init_alpha 1)
    #:   gave the same 0.70 mm after 60 s (w_gen 0.1) at 2.7 times the update cost.
    DEFAULT_REGRESSOR_PARAMS: dict[str, Any] = {
        "init_D": 4.0,
        "w_gen": 0.01,
        "update_D": False,
    }

    def __init__(
        self,
        n_joints: int,
        *,
        input_scale: Any,
        outputs: Any | None = None,
        inputs: Any | None = None,
        output_scale: Any | None = None,
        regressor_params: dict[str, Any] | None = None,
    ) -> None:
        from dmp_lwppr.lwppr.regressor import LWPPR

        self.n_joints = int(n_joints)
        scale = as_float_array("input_scale", input_scale, ndim=1)
        if scale.shape != (3 * self.n_joints,) or np.any(scale <= 0):
            raise ValueError(
                f"input_scale: expected {3 * self.n_joints} positive values, got shape "
                f"{scale.shape}, min {scale.min() if scale.size else None!r}"
            )
        self.input_scale = scale
        n = self.n_joints
        self.outputs = self._indices("outputs", outputs)
        self.inputs = self._indices("inputs", inputs)
        self._cols = np.concatenate([self.inputs, self.inputs + n, self.inputs + 2 * n])
        self._inv_scale = 1.0 / scale[self._cols]
        params = dict(self.DEFAULT_REGRESSOR_PARAMS)
        params.update(regressor_params or {})
        # the inputs are already divided by their expected ranges: no data-derived scale
        # (LWPPR would take the magnitude of the first row, 0 or 1e-17 for a held joint)
        params.setdefault("norm_in", np.ones(self._cols.size))
        if output_scale is not None and "norm_out" not in params:
            out_scale = as_float_array("output_scale", output_scale, ndim=1)
            if out_scale.shape != (n,) or np.any(out_scale <= 0):
                raise ValueError(
                    f"output_scale: expected {n} positive values, got shape {out_scale.shape}"
                )
            params["norm_out"] = out_scale[self.outputs]
        self.regressor_params = params
        self.regressor = LWPPR(**params)
        self.n_updates = 0
        self._full = np.empty(3 * n)
        self._x = np.empty((1, self._cols.size))
        self._y = np.empty((1, self.outputs.size))
        self._tau = np.zeros(n)

    def _indices(self, name: str, value: Any) -> np.ndarray:
        if value is None:
            return np.arange(self.n_joints)
        idx = np.unique(np.asarray(value, dtype=int))
        if idx.size == 0 or np.any((idx < 0) | (idx >= self.n_joints)):
            raise ValueError(f"{name}: indices must be in 0..{self.n_joints - 1}, got {value!r}")
        return idx

    @property
    def n_inputs(self) -> int:
        """Dimension of the regressor's input, ``3 len(inputs)``."""
        return int(self._cols.size)

    def _input(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        n = self.n_joints
        full = self._full
        full[:n] = q
        full[n : 2 * n] = qd
        full[2 * n :] = qdd
        np.multiply(full[self._cols], self._inv_scale, out=self._x[0])
        return self._x

    def update(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, tau: np.ndarray) -> None:
        """Train on one sample ``(q, qd, qdd) -> tau``, each shape (n,)."""
        self._y[0] = np.asarray(tau)[self.outputs]
        self.regressor.partial_fit(self._input(q, qd, qdd), self._y)
        self.n_updates += 1

    def predict(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Predicted torques, shape (n,); 0 before the first update."""
        if self.n_updates == 0:
            return np.zeros(self.n_joints)
        tau = self._tau.copy()
        tau[self.outputs] = np.asarray(self.regressor.predict(self._input(q, qd, qdd)))[0]
        return tau

    def predict_batch(self, q: Any, qd: Any, qdd: Any) -> np.ndarray:
        """Vectorised :meth:`predict`: inputs and result shape (N, n)."""
        X = np.hstack([np.atleast_2d(q), np.atleast_2d(qd), np.atleast_2d(qdd)])
        out = np.zeros((X.shape[0], self.n_joints))
        if self.n_updates:
            pred = np.asarray(self.regressor.predict(X[:, self._cols] * self._inv_scale))
            out[:, self.outputs] = pred.reshape(X.shape[0], -1)
        return out

    @property
    def n_receptive_fields(self) -> int:
        """Total number of receptive fields over all outputs."""
        n = getattr(self.regressor, "n_receptive_fields_", 0)
        return int(np.sum(n))


# --------------------------------------------------------------------------------------
# The closed loop
# --------------------------------------------------------------------------------------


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


def _initial_data(
    model: mujoco.MjModel, traj: DesiredTrajectory, act: ActuatedJoints, k: int
) -> mujoco.MjData:
    data = mujoco.MjData(model)
    data.qpos[:] = traj.q_full0
    data.qpos[act.qpos_ids] = traj.q[k]
    data.qvel[act.dof_ids] = traj.qd[k]
    data.time = traj.t[k]
    mujoco.mj_forward(model, data)
    return data


def run_tracking(
    model: mujoco.MjModel,
    trajectory: DesiredTrajectory,
    *,
    controller: Feedforward,
    gains: PDGains,
    seconds: float | None = None,
    start: float = 0.0,
    learner: OnlineInverseDynamics | None = None,
    data: mujoco.MjData | None = None,
) -> TrackingResult:
    """Track ``trajectory`` with a computed-torque controller; optionally learn on line.

    The control period is the trajectory's grid step ``dt``, a multiple of the model's
    time step ``h``: every control step k computes

        tau_k = controller(q_des_k, qd_des_k, qdd_des_k) + kp (q_des_k - q_k)
                + kd (qd_des_k - qd_k),        ctrl = tau_k / gear

    and holds it for ``dt / h`` simulation steps (``mj_step1`` / ``mj_step2``, then
    ``mj_step``). If ``learner`` is given it is trained at every control step,
    ``learner.update(q_k, qd_k, qdd_k, tau_applied_k)``, with the acceleration measured
    over the first simulation step, ``qdd_k = (qd(t_k + h) - qd_k) / h`` (the
    acceleration the integrator really applied at ``(q_k, qd_k)``), and the torque the
    actuators really applied (``qfrc_actuator``, after ``ctrlrange``). The target is the
    applied torque, not
    ``mj_inverse`` of the true model: that is all a real robot knows, and it makes the
    learned model's accuracy independent of any access to the simulator's internals.
    (The two agree up to the integrator's implicit-damping term ``h D qdd``.)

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
    h = float(model.opt.timestep)
    dt = trajectory.dt
    substeps = int(round(dt / h))
    if substeps < 1 or abs(substeps * h - dt) > 1e-9:
        raise ValueError(
            f"trajectory: grid step {dt} s is not a multiple of the model's timestep {h} s"
        )
    act = actuated_joints(model)
    k0 = int(round(start / dt))
    n_grid = len(trajectory.t)
    k1 = n_grid - 1 if seconds is None else k0 + int(round(seconds / dt))
    if not (0 <= k0 < k1 <= n_grid - 1):
        raise ValueError(
            f"start, seconds: steps {k0}..{k1} outside the trajectory's 0..{n_grid - 1}"
        )
    if data is None:
        data = _initial_data(model, trajectory, act, k0)
    n_steps = k1 - k0
    n = act.n
    rec = {
        key: np.empty((n_steps, w))
        for key, w in (("x", 3), ("q", n), ("qd", n), ("qdd", n), ("tau", n), ("ff", n))
    }
    qpos_ids, dof_ids, act_ids = act.qpos_ids, act.dof_ids, act.actuator_ids
    inv_gear = 1.0 / act.gear
    kp, kd = gains.kp, gains.kd
    site = trajectory.site
    Qd, QDd, QDDd = trajectory.q, trajectory.qd, trajectory.qdd
    wall = time.perf_counter()
    for i in range(n_steps):
        k = k0 + i
        mujoco.mj_step1(model, data)
        q = data.qpos[qpos_ids]
        qd = data.qvel[dof_ids]
        ff = controller(Qd[k], QDd[k], QDDd[k])
        tau = ff + kp * (Qd[k] - q) + kd * (QDd[k] - qd)
        data.ctrl[act_ids] = tau * inv_gear
        rec["x"][i] = data.site_xpos[site]
        mujoco.mj_step2(model, data)
        qdd = (data.qvel[dof_ids] - qd) * (1.0 / h)
        applied = data.qfrc_actuator[dof_ids]
        for _ in range(substeps - 1):
            mujoco.mj_step(model, data)
        if learner is not None:
            learner.update(q, qd, qdd, applied)
        rec["q"][i] = q
        rec["qd"][i] = qd
        rec["qdd"][i] = qdd
        rec["tau"][i] = applied
        rec["ff"][i] = ff
    wall = time.perf_counter() - wall
    return TrackingResult(
        controller=getattr(controller, "name", type(controller).__name__),
        t=trajectory.t[k0:k1].copy(),
        x_des=trajectory.x[k0:k1].copy(),
        x=rec["x"],
        q_des=Qd[k0:k1].copy(),
        q=rec["q"],
        qd=rec["qd"],
        qdd=rec["qdd"],
        tau=rec["tau"],
        tau_ff=rec["ff"],
        wall_time=wall,
    )


# --------------------------------------------------------------------------------------
# The Figure 2b protocol
# --------------------------------------------------------------------------------------


@dataclass
class LearningCurve:
    """Tracking quality of the learned controller after increasing training times.

    Attributes
    ----------
    checkpoints : tuple of float
        Seconds of on-line training after which learning was frozen and tested.
    rms : dict of float to float
        Test score at every checkpoint: Cartesian RMS (m) or joint RMS (rad), see
        :func:`learning_curve`.
    tests : dict of float to TrackingResult
        The test runs.
    training : list of TrackingResult
        The training segments, in order (their concatenation is the training run).
    update_seconds, lookup_seconds : float
        Wall time spent in ``learner.update`` and ``learner.predict`` during training.
    n_updates : int
    """

    checkpoints: tuple[float, ...]
    rms: dict[float, float]
    tests: dict[float, TrackingResult]
    training: list[TrackingResult]
    update_seconds: float
    lookup_seconds: float
    n_updates: int


class _Timed:
    """Wrap a learner to time its calls (used by :func:`learning_curve`)."""

    def __init__(self, learner: OnlineInverseDynamics) -> None:
        self.learner = learner
        self.update_seconds = 0.0
        self.lookup_seconds = 0.0

    def update(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, tau: np.ndarray) -> None:
        t0 = time.perf_counter()
        self.learner.update(q, qd, qdd, tau)
        self.update_seconds += time.perf_counter() - t0

    def predict(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        t0 = time.perf_counter()
        out = self.learner.predict(q, qd, qdd)
        self.lookup_seconds += time.perf_counter() - t0
        return out


def learning_curve(
    model: mujoco.MjModel,
    *,
    train: DesiredTrajectory,
    test: DesiredTrajectory,
    gains: PDGains,
    learner: OnlineInverseDynamics,
    checkpoints: tuple[float, ...] = (10.0, 20.0, 30.0, 60.0),
    rms_from: float = 0.5,
    progress: Any | None = None,
    metric: str = "cartesian",
) -> LearningCurve:
    """Train on line on ``train``, freezing at each checkpoint to track ``test``.

    The training run is one continuous closed-loop run of the learned controller (its
    feedforward improves as it learns, as on the robot), split at the checkpoints; at
    each, a fresh run on ``test`` starts on the test trajectory with learning frozen,
    and its Cartesian RMS over ``t >= rms_from`` seconds is recorded.

    Parameters
    ----------
    model : mujoco.MjModel
    train, test : DesiredTrajectory
        ``train`` must last at least ``max(checkpoints)`` seconds.
    gains : PDGains
    learner : OnlineInverseDynamics
        Trained in place.
    checkpoints : tuple of float, default (10, 20, 30, 60)
    rms_from : float, default 0.5
        Start of the RMS window of each test run (s), skipping the first transient.
    progress : callable, optional
        Called as ``progress(seconds, rms)`` after each test.
    metric : {"cartesian", "joint"}, default "cartesian"
        What ``rms`` holds: the end effector's Cartesian RMS (m) or the joint-space RMS
        (rad) of each test (:meth:`TrackingResult.score`).

    Returns
    -------
    LearningCurve
    """
    if metric not in ("cartesian", "joint"):
        raise ValueError(f"metric: expected 'cartesian' or 'joint', got {metric!r}")
    checkpoints = tuple(float(c) for c in checkpoints)
    if not checkpoints or np.any(np.diff((0.0, *checkpoints)) <= 0):
        raise ValueError(f"checkpoints: must be positive and increasing, got {checkpoints!r}")
    if checkpoints[-1] > train.t[-1] + 1e-9:
        raise ValueError(
            f"checkpoints: last one {checkpoints[-1]} s exceeds the training trajectory "
            f"({train.t[-1]:.3f} s)"
        )
    timed = _Timed(learner)
    controller = LearnedFeedforward(timed)  # type: ignore[arg-type]
    frozen = LearnedFeedforward(learner)
    data = None
    done = 0.0
    training: list[TrackingResult] = []
    tests: dict[float, TrackingResult] = {}
    rms: dict[float, float] = {}
    act = actuated_joints(model)
    for c in checkpoints:
        if data is None:
            data = _initial_data(model, train, act, 0)
        seg = run_tracking(
            model,
            train,
            controller=controller,
            gains=gains,
            seconds=c - done,
            start=done,
            learner=timed,  # type: ignore[arg-type]
            data=data,
        )
        training.append(seg)
        done = c
        res = run_tracking(model, test, controller=frozen, gains=gains)
        tests[c] = res
        rms[c] = res.score(metric, rms_from)
        if progress is not None:
            progress(c, rms[c])
    return LearningCurve(
        checkpoints=checkpoints,
        rms=rms,
        tests=tests,
        training=training,
        update_seconds=timed.update_seconds,
        lookup_seconds=timed.lookup_seconds,
        n_updates=learner.n_updates,
    )


# --------------------------------------------------------------------------------------
# The experiment, set up once for the benchmark, the demo and the tests
# --------------------------------------------------------------------------------------

#: Ready posture (degrees) of the humanoid; every other joint at 0.
HUMANOID_HOME_DEG = {
    "r_shoulder_flex": 50.0,
    "r_shoulder_abd": 10.0,
    "r_elbow": 70.0,
    "l_shoulder_flex": 20.0,
    "l_elbow": 60.0,
}


@dataclass
class Experiment:
    """Everything one run of the paper's Figure 2 protocol needs.

    Attributes
    ----------
    model : mujoco.MjModel
    train_task, test_task : Figure8Task or WholeBodyTask
        The drifting training pattern and the fixed test pattern (same movement, no drift).
    train, test : DesiredTrajectory
    gains : PDGains
    input_scale : ndarray, shape (3 n,)
        Expected range of every learner input (:func:`expected_input_scale`).
    output_scale : ndarray, shape (n,)
        Expected range of every torque (Nm): twice the standard deviation of the torques
        applied during the PD-only probe run, at least 1 Nm.
    q_home : ndarray, shape (nq,)
    metric : {"cartesian", "joint"}
        The test score (:meth:`TrackingResult.score`): the hand's Cartesian RMS (m) for
        the figure-8, the joint-space RMS over all joints (rad) for the whole-body task.
    rms_from : float
        Start of the RMS window of every test (s).
    """

    model: mujoco.MjModel
    train_task: Figure8Task | WholeBodyTask
    test_task: Figure8Task | WholeBodyTask
    train: DesiredTrajectory
    test: DesiredTrajectory
    gains: PDGains
    input_scale: np.ndarray
    output_scale: np.ndarray
    q_home: np.ndarray
    metric: str = "cartesian"
    rms_from: float = 0.5

    def task_excitation(self, n_std: float = 2.0, floor: float = 1e-4) -> np.ndarray:
        """How much the task itself moves each input, relative to its scale, shape (3 n,).

        ``r_i = min(1, (n_std std_i(desired training trajectory) / input_scale_i)^2)``,
        at least ``floor``: 1 for an input the task moves over its whole expected range,
        near 0 for one that only varies by tracking errors and reactions (its scale is
        set by the PD probe run or the floor of :func:`expected_input_scale`). Used as a
        data-derived diagonal of the initial metric (``init_D={"task": a}``).
        """
        X = np.hstack([self.train.q, self.train.qd, self.train.qdd])
        r = (n_std * X.std(axis=0) / self.input_scale) ** 2
        return np.clip(r, floor, 1.0)

    def score(self, result: TrackingResult) -> float:
        """The experiment's test score of ``result`` (:attr:`metric` over ``t >= rms_from``)."""
        return result.score(self.metric, self.rms_from)

    @property
    def joints(self) -> ActuatedJoints:
        """The actuated joints (learner inputs and outputs, in this order)."""
        return actuated_joints(self.model)

    def hand_chain(self) -> np.ndarray:
        """Indices (into :attr:`joints`) of the joints between the hand site and the world.

        These are the joints whose torques decide where the hand goes (for the humanoid:
        the 3 torso and 7 right-arm joints).
        """
        chain = set(chain_dofs(self.model, self.model.site_bodyid[self.train.site]).tolist())
        return np.array([i for i, d in enumerate(self.joints.dof_ids) if d in chain])

    def baselines(
        self, wrong_factor: float = 1.2, training: list[TrackingResult] | None = None
    ) -> dict[str, Feedforward]:
        """``pd_only``, ``exact_model`` and ``rigid_body_wrong`` feedforward models.

        With ``training`` (measured runs, e.g. :attr:`LearningCurve.training`), also
        ``identified_rigid_body`` (:meth:`identified_model`).
        """
        out: dict[str, Feedforward] = {
            "pd_only": NoFeedforward(self.joints.n),
            "exact_model": MjInverseFeedforward(self.model, self.q_home),
            "rigid_body_wrong": MjInverseFeedforward(
                scaled_inertia_model(self.model, wrong_factor),
                self.q_home,
                name="rigid_body_wrong",
            ),
        }
        if training is not None:
            out["identified_rigid_body"] = self.identified_model(training)
        return out

    def identified_model(
        self, training: list[TrackingResult], *, stride: int = 5, **identify_kw: Any
    ) -> Any:
        """The rigid-body model identified by least squares from measured runs.

        :func:`dmp_lwppr.sim.identification.identify` on every ``stride``-th sample (default 5:
        100 Hz at 500 Hz control; the torques of a 2 Hz figure-8 have no content near 50
        Hz) of the concatenated ``training`` runs: measured ``q, qd, qdd`` and applied
        torque, the same data the learner is trained on. Returns an
        :class:`~dmp_lwppr.sim.identification.IdentifiedFeedforward` with the
        :class:`~dmp_lwppr.sim.identification.Identification` as attribute ``identification``.
        """
        from dmp_lwppr.sim.identification import (
            IdentifiedFeedforward,
            RigidBodyRegressor,
            identify,
        )

        if not training or int(stride) < 1:
            raise ValueError(f"training, stride: need runs and stride >= 1, got {stride!r}")
        reg = RigidBodyRegressor(self.model, self.q_home)
        cat = {k: np.concatenate([getattr(r, k)[:: int(stride)] for r in training])
               for k in ("q", "qd", "qdd", "tau")}  # fmt: skip
        ident = identify(reg, cat["q"], cat["qd"], cat["qdd"], cat["tau"], **identify_kw)
        ff = IdentifiedFeedforward(reg, ident.phi)
        ff.identification = ident  # type: ignore[attr-defined]
        return ff

    def learning_curve(
        self,
        learner: OnlineInverseDynamics,
        checkpoints: tuple[float, ...] = (10.0, 20.0, 30.0, 60.0),
        progress: Any | None = None,
    ) -> LearningCurve:
        """:func:`learning_curve` on this experiment's model, trajectories and gains."""
        return learning_curve(
            self.model,
            train=self.train,
            test=self.test,
            gains=self.gains,
            learner=learner,
            checkpoints=checkpoints,
            progress=progress,
            metric=self.metric,
            rms_from=self.rms_from,
        )

    def make_learner(
        self, *, outputs: Any | None = None, inputs: Any | None = None, **regressor_params: Any
    ) -> OnlineInverseDynamics:
        """A fresh :class:`OnlineInverseDynamics` (default: all joints in and out).

        ``outputs`` / ``inputs``: joint indices, ``"all"`` (or None) or ``"chain"``
        (:meth:`hand_chain`); further keywords are LWPPR parameters, on top of
        :attr:`OnlineInverseDynamics.DEFAULT_REGRESSOR_PARAMS`. ``init_D`` may also be a
        dict ``{"chain": a, "other": b}``: a diagonal initial metric with ``a`` on the
        inputs (q, qd, qdd) of the hand-chain joints and ``b`` on all others; or
        ``{"task": a}``: ``a`` times :meth:`task_excitation` per input (no input named).
        """

        def pick(name: str, v: Any) -> Any:
            if v is None or (isinstance(v, str) and v == "all"):
                return None
            if isinstance(v, str):
                if v != "chain":
                    raise ValueError(f"{name}: expected 'all', 'chain' or indices, got {v!r}")
                return self.hand_chain()
            return v

        ins = pick("inputs", inputs)
        init_D = regressor_params.get("init_D")
        if isinstance(init_D, dict) and set(init_D) == {"task"}:
            cols = np.arange(3 * self.joints.n)
            if ins is not None:
                j = np.unique(np.asarray(ins, dtype=int))
                cols = np.concatenate([j, j + self.joints.n, j + 2 * self.joints.n])
            per_input = float(init_D["task"]) * self.task_excitation()[cols]
            regressor_params = dict(regressor_params, init_D=per_input)
        elif isinstance(init_D, dict):
            if set(init_D) != {"chain", "other"}:
                raise ValueError(
                    f"init_D: a dict needs keys 'chain' and 'other' (or only 'task'), got {init_D!r}"
                )
            on_chain = np.zeros(self.joints.n, dtype=bool)
            on_chain[self.hand_chain()] = True
            sel = on_chain if ins is None else on_chain[np.unique(np.asarray(ins, dtype=int))]
            per_input = np.where(sel, float(init_D["chain"]), float(init_D["other"]))
            regressor_params = dict(regressor_params, init_D=np.tile(per_input, 3))
        return OnlineInverseDynamics(
            self.joints.n,
            input_scale=self.input_scale,
            output_scale=self.output_scale,
            outputs=pick("outputs", outputs),
            inputs=ins,
            regressor_params=regressor_params or None,
        )


def expected_input_scale(
    trajectory: DesiredTrajectory,
    measured: TrackingResult | None = None,
    *,
    n_std: float = 2.0,
    floor: tuple[float, float, float] = (0.05, 0.5, 5.0),
) -> np.ndarray:
    """Expected range of each learner input ``[q, qd, qdd]``, shape (3 n,).

    ``scale_i = max(n_std * std_i(desired), n_std * std_i(measured), floor)``: the
    spread of the desired training trajectory and, if given, of a run of the robot
    on it (e.g. the first seconds under the PD controller alone, before any learning:
    joints the task does not move still move by their tracking errors and by the
    reactions of the moving arm, most of all light, low-gain joints such as the
    forearm rotation). The floors (rad, rad/s, rad/s^2) keep joints that do not move at
    all from being blown up.
    """
    X = np.hstack([trajectory.q, trajectory.qd, trajectory.qdd])
    n = trajectory.q.shape[1]
    scale = np.maximum(n_std * X.std(axis=0), np.repeat(np.asarray(floor, dtype=float), n))
    if measured is not None:
        Xm = np.hstack([measured.q, measured.qd, measured.qdd])
        scale = np.maximum(scale, n_std * Xm.std(axis=0))
    return scale


def make_experiment(
    model: mujoco.MjModel,
    test_task: Figure8Task,
    *,
    site: str | int,
    q_home: Any,
    ik_joints: list[str] | tuple[str, ...] | None = None,
    drift: float = 0.08,
    speed_drift: float = 0.25,
    seed: int = 0,
    train_seconds: float = 60.0,
    test_seconds: float = 2.5,
    control_dt: float = 0.002,
    gain_hz: float = 4.0,
    scale_probe_seconds: float = 5.0,
) -> Experiment:
    """Build the training and test trajectories, the gains and the input scales.

    The training pattern is ``test_task`` with centre drift ``drift`` (m) and speed
    drift ``speed_drift`` (seeded by ``seed``); the test pattern is ``test_task``
    itself. The PD gains (:func:`pd_gains`, ``gain_hz``) are evaluated at the start of
    the test trajectory. The learner's input scales (:func:`expected_input_scale`) come
    from the training trajectory and the first ``scale_probe_seconds`` of it tracked by
    the PD controller alone (what the robot sees before it has learned anything).
    """
    train_task = replace(test_task, drift=drift, speed_drift=speed_drift, seed=seed)
    q_home = as_float_array("q_home", q_home, ndim=1)
    kw = dict(site=site, q_home=q_home, ik_joints=list(ik_joints) if ik_joints else None)
    train = DesiredTrajectory.from_task(
        model, train_task, duration=train_seconds, dt=control_dt, **kw
    )
    test = DesiredTrajectory.from_task(
        model, test_task, duration=test_seconds, dt=control_dt, **kw
    )
    return _assemble(
        model, train_task, test_task, train, test, q_home, gain_hz, scale_probe_seconds
    )


def _assemble(
    model: mujoco.MjModel,
    train_task: Any,
    test_task: Any,
    train: DesiredTrajectory,
    test: DesiredTrajectory,
    q_home: np.ndarray,
    gain_hz: float,
    scale_probe_seconds: float,
    metric: str = "cartesian",
) -> Experiment:
    """Gains at the test's start, input / output scales from a PD-only probe run."""
    gains = pd_gains(model, test.q_full0, frequency_hz=gain_hz)
    probe = run_tracking(
        model,
        train,
        controller=NoFeedforward(actuated_joints(model).n),
        gains=gains,
        seconds=min(scale_probe_seconds, train.t[-1]),
    )
    return Experiment(
        model=model,
        train_task=train_task,
        test_task=test_task,
        train=train,
        test=test,
        gains=gains,
        input_scale=expected_input_scale(train, probe),
        output_scale=np.maximum(2.0 * probe.tau.std(axis=0), 1.0),
        q_home=q_home,
        metric=metric,
    )


def humanoid_home(model: mujoco.MjModel) -> np.ndarray:
    """The humanoid's ready posture :data:`HUMANOID_HOME_DEG` as a full ``qpos`` (nq,)."""
    q = model.qpos0.copy()
    for name, deg in HUMANOID_HOME_DEG.items():
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if j < 0:
            raise ValueError(f"model: no joint named {name!r} (not the dmp_lwppr humanoid?)")
        q[model.jnt_qposadr[j]] = np.deg2rad(deg)
    return q


#: Learner settings of the figure-8 experiment (keywords of :meth:`Experiment.make_learner`):
#:
#: - inputs: ``q, qd, qdd`` of all 32 joints (96 inputs, as in the paper);
#: - outputs: the torques of all 32 joints (as in the paper); the PD controller is only
#:   the feedback part everywhere;
#: - kernel: ``init_D = 4 r_i`` with ``r_i`` :meth:`Experiment.task_excitation`, the
#:   share of input i's expected range that the task itself moves (1 for the arm joints
#:   the IK moves, about 1e-4 for the 26 joints that only vary by tracking errors and the
#:   arm's reactions: localising on those splits the data into ever more RFs). No input is
#:   named by hand; ``init_D`` 4 is about one standard deviation of a moving input (see
#:   :attr:`OnlineInverseDynamics.DEFAULT_REGRESSOR_PARAMS`). The former hand-set kernel
#:   (4 on the 30 inputs of the hand's chain, 1e-4 elsewhere) and an isotropic ``init_D``
#:   are measured in docs/decisions.md ("Inverse dynamics and inverse kinematics");
#: - ``ard``: the local slopes of inputs that do not explain the torque are shrunk to 0
#:   (the regressor's relevance determination), the role LWPR's few PLS projections play;
#: - ``init_lambda = 0.99995``: the forgetting starts with a memory of 40 s instead of 2 s,
#:   as for :data:`WHOLE_BODY_LEARNER` (with 0.999 the test error rose and fell with the
#:   training drift: seed 0 after 10 - 60 s 7.8 / 2.0 / 3.1 / 0.9 / 0.9 / 0.6 mm).
#:
#: Measured with 10 outputs (the hand chain; 60 s of learning, test RMS; exact model
#: 0.55 mm, wrong model 10.4 mm): 0.66 / 1.03 / 3.23 mm for training-drift seeds 0 / 1 / 2.
#: Without ARD 32 mm; isotropic init_D 0.3 on all 96 inputs 27.6 mm, 4 (any w_gen)
#: predicts nothing (no RF reaches ``min_data``). The 30-input :data:`CHAIN_LEARNER`
#: (the chain joints only, init_D 4, no ARD) is more robust, 0.58 / 0.68 / 0.66 mm, with
#: 3 - 4 times faster lookups and updates. The 32-output figures are in
#: ``docs/decisions.md``.
HUMANOID_LEARNER: dict[str, Any] = {
    "inputs": "all",
    "outputs": "all",
    "init_D": {"task": 4.0},
    "ard": True,
    "init_lambda": 0.99995,
}

#: Learner settings of the whole-body experiment: the same rule as the figure-8's
#: (:data:`HUMANOID_LEARNER`): all 96 inputs, all 32 outputs, ``init_D = 4 r_i`` from the
#: task (twelve joints move here), relevance determination, forgetting from
#: ``init_lambda = 0.99995`` (a memory of 40 s instead of LWPPR's 2 s: the dynamics do
#: not change, and with the short early memory the fields forgot the test region while
#: the training drifted away; seed 0 with ``{"task": 1.5}``, joint RMS after 10 / 20 /
#: 30 s: 6.4 / 9.1 / 10.1 mrad with 0.999, 7.0 / 7.2 / 8.0 mrad with 0.99995). Seed 1
#: after 10 / 20 / 30 s: ``{"task": 4}`` 36.6 / 4.2 / 3.5 mrad (3520 RFs), ``{"task":
#: 1.5}`` 24.3 / 12.5 / 13.0 mrad (352 RFs, too wide to resolve the squat).
WHOLE_BODY_LEARNER: dict[str, Any] = {
    "inputs": "all",
    "outputs": "all",
    "init_D": {"task": 4.0},
    "ard": True,
    "init_lambda": 0.99995,
}

#: The reduced alternative: inputs and outputs the 10 hand-chain joints (30 inputs).
CHAIN_LEARNER: dict[str, Any] = {"inputs": "chain", "outputs": "chain"}


def humanoid_experiment(
    *,
    frequency: float = 2.0,
    width: float = 0.1,
    height: float = 0.2,
    train_seconds: float = 60.0,
    test_seconds: float = 2.5,
    seed: int = 0,
    **kw: Any,
) -> Experiment:
    """The paper's experiment on the project's humanoid (:func:`dmp_lwppr.sim.humanoid.load_humanoid`).

    The right hand (site ``r_grip``, the palm, where the racket is held) draws an upright
    figure-8 ``width`` x ``height`` metres (default 0.1 x 0.2) in the frontal plane
    ``x = 0.45 m``, centred 0.25 m right of the midline at 1.25 m height (in front of
    the chest), at ``frequency`` traversals per second (default 2 Hz, the paper's test
    pattern). The IK moves the 7 joints of the right arm (:data:`dmp_lwppr.sim.humanoid.ARM_JOINTS`); all 32
    joints are controlled, learned and hold :data:`HUMANOID_HOME_DEG` otherwise.
    Further keyword arguments go to :func:`make_experiment`.
    """
    from dmp_lwppr.sim.humanoid import ARM_JOINTS, load_humanoid

    model = load_humanoid()
    task = Figure8Task(
        center=(0.45, -0.25, 1.25),
        horizontal=(0.0, 1.0, 0.0),
        vertical=(0.0, 0.0, 1.0),
        width=width,
        height=height,
        frequency=frequency,
    )
    return make_experiment(
        model,
        task,
        site="r_grip",
        q_home=humanoid_home(model),
        ik_joints=ARM_JOINTS,
        seed=seed,
        train_seconds=train_seconds,
        test_seconds=test_seconds,
        **kw,
    )


#: The whole-body movement (deg, per joint: offset from :data:`HUMANOID_HOME_DEG`, squat
#: amplitude ``A``, twist amplitude ``B`` of :class:`WholeBodyTask`): a squat of the
#: hanging legs (the pelvis is welded: hips 5 -> 60 deg, knees 8 -> 93 deg, ankles), the
#: trunk bending forward into it and twisting +-30 deg, the head turning against the
#: twist, both arms swinging forward.
WHOLE_BODY_MOTION_DEG: dict[str, tuple[float, float, float]] = {
    "torso_flex": (5.0, 20.0, 0.0),
    "torso_rot": (0.0, 0.0, 30.0),
    "neck_flex": (0.0, -15.0, 0.0),
    "neck_rot": (0.0, 0.0, -20.0),
    "r_shoulder_flex": (-20.0, 40.0, 0.0),
    "l_shoulder_flex": (10.0, 40.0, 0.0),
    "r_hip_flex": (5.0, 55.0, 0.0),
    "l_hip_flex": (5.0, 55.0, 0.0),
    "r_knee": (8.0, 85.0, 0.0),
    "l_knee": (8.0, 85.0, 0.0),
    "r_ankle_flex": (0.0, 10.0, 0.0),
    "l_ankle_flex": (0.0, 10.0, 0.0),
}


def whole_body_task(model: mujoco.MjModel, frequency: float = 1.0) -> WholeBodyTask:
    """The test pattern of the whole-body experiment (:data:`WHOLE_BODY_MOTION_DEG`)."""
    act = actuated_joints(model)
    home = humanoid_home(model)[act.qpos_ids]
    off, A, B = (np.zeros(act.n) for _ in range(3))
    for name, (o, a, b) in WHOLE_BODY_MOTION_DEG.items():
        if name not in act.names:
            raise ValueError(f"model: no actuated joint named {name!r} (not the humanoid?)")
        i = act.names.index(name)
        off[i], A[i], B[i] = np.deg2rad([o, a, b])
    return WholeBodyTask(
        q_home=tuple(home + off), squat=tuple(A), twist=tuple(B), frequency=frequency
    )


def whole_body_experiment(
    *,
    frequency: float = 1.0,
    train_seconds: float = 60.0,
    test_seconds: float = 3.5,
    seed: int = 0,
    drift: float = 0.1,
    amp_drift: float = 0.2,
    speed_drift: float = 0.25,
    control_dt: float = 0.002,
    gain_hz: float = 4.0,
    scale_probe_seconds: float = 5.0,
) -> Experiment:
    """The second task of 3.1: a whole-body squat with a torso twist on the humanoid.

    The test pattern is :func:`whole_body_task` at ``frequency`` (default one squat per
    second), ``test_seconds`` long (score: joint-space RMS over all 32 joints, rad, over
    ``t >= 0.5 s``); the training pattern drifts (offsets up to ``drift`` rad per joint,
    amplitude +-``amp_drift``, speed +-``speed_drift``, seeded by ``seed``). The
    Cartesian RMS of the right hand (site ``r_grip``) is recorded as well. Gains, scales
    and control rate as in :func:`humanoid_experiment`.
    """
    from dmp_lwppr.sim.humanoid import load_humanoid

    model = load_humanoid()
    q_home = humanoid_home(model)
    test_task = whole_body_task(model, frequency)
    train_task = replace(
        test_task, drift=drift, amp_drift=amp_drift, speed_drift=speed_drift, seed=seed
    )
    kw = dict(site="r_grip", q_full=q_home, dt=control_dt)
    train = DesiredTrajectory.from_joint_task(model, train_task, duration=train_seconds, **kw)
    test = DesiredTrajectory.from_joint_task(model, test_task, duration=test_seconds, **kw)
    lo, hi = model.jnt_range[actuated_joints(model).joint_ids].T
    if np.any(train.q < lo) or np.any(train.q > hi):
        raise ValueError("whole-body training pattern leaves the joint ranges (drift too large)")
    return _assemble(
        model, train_task, test_task, train, test, q_home, gain_hz, scale_probe_seconds, "joint"
    )
