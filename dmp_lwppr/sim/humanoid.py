"""The MuJoCo humanoid tennis scene: model, joint vectors, tracking, ball, contact, frames.

The model is ``data/humanoid.xml`` (shipped as ``dmp_lwppr.data``): a 70 kg, 1.75 m
humanoid with a welded pelvis and 32 hinge joints (ctrl = joint torque in N m), a racket
in the right hand (site ``racket_center`` at the string-bed centre, geom
``racket_strings`` colliding with the ball), a free tennis ball ``ball`` (57 g, r = 33 mm)
and an ITF court with a net (:mod:`dmp_lwppr.tennis.court`). World frame: z up, the player faces
+x, its right is -y. Incoming balls (:class:`dmp_lwppr.tennis.ball.IncomingBall`) fly with the
air drag of :mod:`dmp_lwppr.tennis.ball`, applied every step as ``xfrc_applied``; a hit ball can
be followed to its landing on the ball-only model (``follow_ball``).

Layout of this module:

- pure functions on a model: :func:`joint_names`, :func:`joint_qpos_indices`,
  :func:`joint_ranges`, :func:`named_to_qpos`, :func:`qpos_to_named`,
  :func:`site_position`, :func:`inverse_dynamics`, :func:`pd_gains`,
  :func:`ballistic_state`, :func:`launch_ball` (a drag-free ballistic ball, for tests
  and the position-only planner), :func:`write_png` (Pillow);
- :func:`run_trajectory`: the only stateful simulation loop (computed-torque tracking of a
  :class:`~dmp_lwppr.primitive.trajectory.Trajectory`, optional ball, contact detection), returning
  a :class:`SimResult`;
- :func:`render_frames`: PNG frames and a filmstrip with ``MUJOCO_GL=egl``.
"""

from __future__ import annotations

import copy
import importlib.resources
import os
import tempfile
import time
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from scipy.interpolate import CubicHermiteSpline

from dmp_lwppr._validation import as_float_array
from dmp_lwppr.primitive.trajectory import Trajectory
from dmp_lwppr.sim.model import (
    joint_dof_indices,
    joint_names,
    joint_qpos_indices,
    named_to_qpos,
)
from dmp_lwppr.tennis import ball as ball_flight

MODEL_FILE = "humanoid.xml"

#: The right arm, proximal to distal (3 shoulder, elbow, forearm rotation, 2 wrist).
ARM_JOINTS: tuple[str, ...] = (
    "r_shoulder_flex",
    "r_shoulder_abd",
    "r_shoulder_rot",
    "r_elbow",
    "r_forearm_rot",
    "r_wrist_flex",
    "r_wrist_dev",
)
#: The trunk joints (lumbar flexion, lateral bend, axial rotation).
TORSO_JOINTS: tuple[str, ...] = ("torso_flex", "torso_bend", "torso_rot")

RACKET_SITE = "racket_center"
STRINGS_GEOM = "racket_strings"
BALL_BODY = "ball"
BALL_RADIUS = 0.033
GRAVITY = np.array([0.0, 0.0, -9.81])


def model_path() -> str:
    """Absolute path of the shipped MJCF file ``humanoid.xml``."""
    return str(importlib.resources.files("dmp_lwppr.data").joinpath(MODEL_FILE))


def load_humanoid() -> mujoco.MjModel:
    """Load the humanoid tennis scene from the shipped ``data/humanoid.xml``.

    Returns
    -------
    mujoco.MjModel
        Timestep 1 ms; 32 actuated hinge joints (qpos 0..31, one motor each, ctrl = torque
        in N m, in the order of :func:`joint_names`) followed by the ball's free joint
        (qpos 32..38, qvel 32..37).
    """
    return mujoco.MjModel.from_xml_path(model_path())


# ----------------------------------------------------------------------------------------
# joint vectors
# ----------------------------------------------------------------------------------------


def arm_joint_names() -> tuple[str, ...]:
    """The seven right-arm joints, shoulder to wrist (see :data:`ARM_JOINTS`)."""
    return ARM_JOINTS


def site_position(
    model: mujoco.MjModel,
    qpos: np.ndarray,
    site: str = RACKET_SITE,
    *,
    data: mujoco.MjData | None = None,
) -> np.ndarray:
    """World position of a site (forward kinematics), in m.

    Parameters
    ----------
    qpos : ndarray, shape (nq,) or (M, nq)
    site : str
        Site name (default the racket's string-bed centre).
    data : mujoco.MjData, optional
        Scratch data to reuse (its qpos is overwritten).

    Returns
    -------
    ndarray, shape (3,) or (M, 3)
    """
    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
    if sid < 0:
        raise ValueError(f"site: {site!r} is not a site of the model")
    d = mujoco.MjData(model) if data is None else data
    q = np.atleast_2d(np.asarray(qpos, dtype=float))
    out = np.empty((q.shape[0], 3))
    for i, row in enumerate(q):
        d.qpos[:] = row
        mujoco.mj_kinematics(model, d)
        out[i] = d.site_xpos[sid]
    return out[0] if np.ndim(qpos) == 1 else out


# ----------------------------------------------------------------------------------------
# dynamics and tracking
# ----------------------------------------------------------------------------------------


def inverse_dynamics(
    model: mujoco.MjModel, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> np.ndarray:
    """Joint torques that produce given accelerations, with ``mujoco.mj_inverse``.

    ``tau = M(q) qdd + c(q, qd) - qfrc_passive(q, qd)`` (rigid-body dynamics incl.
    armature, gravity, Coriolis, joint damping), contacts and joint limits excluded.

    Parameters
    ----------
    q, qd, qdd : ndarray, shape (T, nq) / (T, nv) / (T, nv)
        Positions (rad, and the ball's free joint), velocities, accelerations.

    Returns
    -------
    ndarray, shape (T, nv)
        Generalised forces (N m for hinges).
    """
    m = _no_constraint_copy(model)
    d = mujoco.MjData(m)
    q, qd, qdd = np.atleast_2d(q), np.atleast_2d(qd), np.atleast_2d(qdd)
    out = np.empty((q.shape[0], model.nv))
    for i in range(q.shape[0]):
        d.qpos[:] = q[i]
        d.qvel[:] = qd[i]
        d.qacc[:] = qdd[i]
        mujoco.mj_inverse(m, d)
        out[i] = d.qfrc_inverse
    return out


def _no_constraint_copy(model: mujoco.MjModel) -> mujoco.MjModel:
    m = copy.deepcopy(model)
    m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    return m


def pd_gains(
    model: mujoco.MjModel, qpos: np.ndarray, *, omega: float = 60.0, zeta: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """Per-dof PD gains scaled by the joint-space inertia: ``Kp = M_ii w^2, Kd = 2 z M_ii w``.

    Parameters
    ----------
    qpos : ndarray, shape (nq,)
        Configuration at which the diagonal of the mass matrix ``M_ii`` (kg m^2, with
        armature) is taken.
    omega : float
        Closed-loop natural frequency of the error dynamics, rad/s.
    zeta : float
        Damping ratio.

    Returns
    -------
    kp, kd : ndarray, shape (nv,)
        N m / rad and N m s / rad.
    """
    d = mujoco.MjData(model)
    d.qpos[:] = qpos
    mujoco.mj_forward(model, d)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, d, full)
    diag = np.diag(full).copy()
    return diag * omega**2, 2.0 * zeta * diag * omega


@dataclass
class BallLaunch:
    """A ballistic ball state: position and velocity at time ``t0`` (s), in m and m/s.

    ``position(t)`` / ``velocity(t)`` give the closed-form flight (gravity only, no drag):
    ``p(t) = p0 + v0 (t - t0) + g (t - t0)^2 / 2``. When ``timestep`` is set, the
    initial velocity handed to the simulator is shifted by ``-g h / 2`` so that MuJoCo's
    semi-implicit Euler samples (``v += h g; p += h v``) lie exactly on that parabola.
    """

    t0: float
    pos: np.ndarray
    vel: np.ndarray
    target: np.ndarray
    arrival_time: float
    timestep: float | None = None
    gravity: np.ndarray = field(default_factory=lambda: GRAVITY.copy())
    #: A ballistic launch flies without air drag in :func:`run_trajectory`.
    drag: bool = False

    def initial_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, simulator velocity and angular velocity (0) at simulation time 0."""
        return self.position(0.0), self.sim_velocity(0.0), np.zeros(3)

    def position(self, t: float | np.ndarray) -> np.ndarray:
        """Ballistic position at time(s) ``t``, shape (3,) or (M, 3)."""
        dt = np.asarray(t, dtype=float)[..., None] - self.t0
        return self.pos + self.vel * dt + 0.5 * self.gravity * dt**2

    def velocity(self, t: float | np.ndarray) -> np.ndarray:
        """Ballistic velocity at time(s) ``t``, shape (3,) or (M, 3)."""
        dt = np.asarray(t, dtype=float)[..., None] - self.t0
        return self.vel + self.gravity * dt

    def sim_velocity(self, t: float | None = None) -> np.ndarray:
        """Velocity to give the simulator at time ``t`` (default ``t0``), shape (3,).

        The ballistic velocity, shifted by ``-g h / 2`` when ``timestep`` is set (see the
        class docstring).
        """
        v = self.vel.copy() if t is None else self.velocity(t)
        if self.timestep is None:
            return v
        return v - 0.5 * self.gravity * self.timestep


def ballistic_state(
    target: np.ndarray,
    arrival_time: float,
    origin: np.ndarray,
    launch_time: float,
    gravity: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Initial velocity of a ballistic flight from ``origin`` to ``target``.

    ``v0 = (target - origin) / T - g T / 2`` with ``T = arrival_time - launch_time``.

    Returns
    -------
    origin, v0 : ndarray, shape (3,) each (m, m/s)
    """
    flight = arrival_time - launch_time
    v0 = (target - origin) / flight - 0.5 * gravity * flight
    return origin, v0


def launch_ball(
    target: Any,
    arrival_time: float,
    *,
    origin: Any = None,
    flight_time: float | None = None,
    start_time: float = 0.0,
    timestep: float | None = None,
    gravity: Any = None,
) -> BallLaunch:
    """The ball state at ``start_time`` so that it passes ``target`` at ``arrival_time``.

    Ballistic flight (gravity, no drag; the scene has no air): the ball leaves ``origin``
    at ``arrival_time - flight_time`` and follows
    ``p(t) = origin + v0 (t - t_launch) + g (t - t_launch)^2 / 2``.

    Parameters
    ----------
    target : array_like, shape (3,)
        Where the ball centre must be (m, world frame).
    arrival_time : float
        When (s, simulation clock).
    origin : array_like, shape (3,), optional
        Launch point; default ``target + (7, 0, 0.2)`` m (a feed from the net side).
    flight_time : float, optional
        Flight duration from ``origin`` (s); default ``arrival_time - start_time``.
    start_time : float
        Simulation time at which the returned state is given (s), ``<= arrival_time``.
    timestep : float, optional
        Simulator timestep: corrects the initial velocity for the semi-implicit Euler
        integrator (see :class:`BallLaunch`).
    gravity : array_like, shape (3,), optional
        Default (0, 0, -9.81) m/s^2.

    Returns
    -------
    BallLaunch

    Raises
    ------
    ValueError
        For a non-positive flight time, a start after the arrival, or a ball that would
        be below the court (z < radius) at the start.
    """
    target = as_float_array("target", target, ndim=1)
    if target.shape != (3,):
        raise ValueError(f"target: expected shape (3,), got {target.shape}")
    g = GRAVITY.copy() if gravity is None else as_float_array("gravity", gravity, ndim=1)
    if not np.isfinite(arrival_time) or arrival_time < start_time:
        raise ValueError(
            f"arrival_time: {arrival_time!r} must be finite and >= start_time {start_time!r}"
        )
    origin = (
        target + np.array([7.0, 0.0, 0.2])
        if origin is None
        else as_float_array("origin", origin, ndim=1)
    )
    if origin.shape != (3,):
        raise ValueError(f"origin: expected shape (3,), got {origin.shape}")
    flight = arrival_time - start_time if flight_time is None else float(flight_time)
    if not flight > 0:
        raise ValueError(f"flight_time: {flight!r} must be > 0")
    t_launch = arrival_time - flight
    p0, v0 = ballistic_state(target, arrival_time, origin, t_launch, g)
    dt = start_time - t_launch
    pos = p0 + v0 * dt + 0.5 * g * dt**2
    vel = v0 + g * dt
    if pos[2] < BALL_RADIUS:
        raise ValueError(
            f"origin/flight_time: the ball would be below the court at start_time "
            f"(z = {pos[2]:.3f} m)"
        )
    return BallLaunch(
        t0=float(start_time), pos=pos, vel=vel, target=target, arrival_time=float(arrival_time),
        timestep=timestep, gravity=g,
    )  # fmt: skip


@dataclass
class Contact:
    """The first racket-ball contact of a simulation.

    Attributes
    ----------
    time : float
        Simulation time of the first contact (s).
    point : ndarray, shape (3,)
        Contact point (m, world frame).
    ball_velocity_after : ndarray, shape (3,)
        Ball velocity (m/s) when the contact ends.
    racket_velocity : ndarray, shape (3,)
        Velocity of the racket centre at the first contact (m/s).
    geom : str
        The racket geom touched.
    ball_velocity_before : ndarray, shape (3,)
        Ball velocity (m/s) at the first contact, before any contact force.
    racket_normal : ndarray, shape (3,)
        String-bed normal (the site's y axis) at the first contact.
    """

    time: float
    point: np.ndarray
    ball_velocity_after: np.ndarray
    racket_velocity: np.ndarray
    geom: str
    ball_velocity_before: np.ndarray | None = None
    racket_normal: np.ndarray | None = None


@dataclass
class SimResult:
    """What :func:`run_trajectory` measured.

    Attributes
    ----------
    t : ndarray, shape (T,)
        Simulation time stamps (s), one per step, from 0.
    qpos : ndarray, shape (T, nq)
        Simulated configuration (humanoid joints, then the ball's free joint).
    joint_names : tuple of str, length J
        Joints of the tracked trajectory.
    q_des, q : ndarray, shape (T, J)
        Desired and simulated angles of those joints (rad).
    tracking_error : ndarray, shape (T, J)
        ``q_des - q`` (rad).
    tracking_rms : float
        RMS of ``tracking_error`` over the trajectory's duration and joints (rad).
    racket_pos, ball_pos, ball_vel : ndarray, shape (T, 3)
        Racket-centre path, ball path (m) and ball velocity (m/s).
    contact : Contact or None
        The first racket-ball contact.
    ctrl : ndarray, shape (T, nu)
        Applied joint torques (N m).
    saturated : float
        Fraction of (step, actuator) pairs at a torque limit.
    wall_time : float
        Wall-clock time of the simulation loop (s); ``realtime_factor`` = sim / wall.
    ball : BallLaunch or IncomingBall or None
    flight : dmp_lwppr.tennis.ball.BallFlight or None
        The ball's flight after the humanoid's end (``follow_ball``), ball-only model.
    outcome : dmp_lwppr.tennis.ball.FlightOutcome or None
        Net clearance and landing of the ball after the first racket contact (from the
        simulated path, ``flight`` included), if there was a contact.
    """

    t: np.ndarray
    qpos: np.ndarray
    joint_names: tuple[str, ...]
    q_des: np.ndarray
    q: np.ndarray
    tracking_error: np.ndarray
    tracking_rms: float
    racket_pos: np.ndarray
    ball_pos: np.ndarray
    ball_vel: np.ndarray
    contact: Contact | None
    ctrl: np.ndarray
    saturated: float
    wall_time: float
    ball: Any = None
    flight: Any = None
    outcome: Any = None

    @property
    def realtime_factor(self) -> float:
        """Simulated time divided by wall-clock time."""
        return float(self.t[-1] - self.t[0] + (self.t[1] - self.t[0])) / max(self.wall_time, 1e-12)

    def ball_distance_at(self, t: float) -> float:
        """Distance (m) between the racket centre and the ball's planned ballistic position
        at time ``t`` (needs ``ball``); the racket position is interpolated."""
        if self.ball is None:
            raise ValueError("ball: this simulation had no ball")
        r = np.array([np.interp(t, self.t, self.racket_pos[:, i]) for i in range(3)])
        return float(np.linalg.norm(r - self.ball.position(t)))


def _site_velocity(model: mujoco.MjModel, d: mujoco.MjData, site: int) -> np.ndarray:
    # linear velocity of a site from its Jacobian (valid after mj_step1: kinematics and
    # com positions of the current state)
    jacp = np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, d, jacp, None, site)
    return jacp @ d.qvel


def desired_on_grid(
    traj: Trajectory, t_grid: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Resample a trajectory's (y, yd, ydd) on a time grid (piecewise cubic Hermite).

    Positions are interpolated with their velocities and velocities with their
    accelerations, so the three stay consistent; beyond the last sample the final
    position is held with zero velocity and acceleration.

    Returns
    -------
    q, qd, qdd : ndarray, shape (len(t_grid), J)
    """
    t = traj.t - traj.t[0]
    inside = t_grid <= t[-1]
    pos = CubicHermiteSpline(t, traj.y, traj.yd, axis=0)
    vel = CubicHermiteSpline(t, traj.yd, traj.ydd, axis=0)
    q = np.repeat(traj.y[-1:], len(t_grid), axis=0)
    qd = np.zeros_like(q)
    qdd = np.zeros_like(q)
    q[inside] = pos(t_grid[inside])
    qd[inside] = vel(t_grid[inside])
    qdd[inside] = vel(t_grid[inside], 1)
    return q, qd, qdd


def run_trajectory(
    traj: Trajectory,
    *,
    ball: Any = None,
    model: mujoco.MjModel | None = None,
    hold: Mapping[str, float] | None = None,
    extra_time: float = 0.2,
    omega: float = 60.0,
    zeta: float = 1.0,
    feedforward: bool = True,
    follow_ball: float = 0.0,
) -> SimResult:
    """Simulate the humanoid tracking a joint trajectory, optionally with a ball.

    Control (computed torque with a precomputed feedforward), per step k of h = 1 ms:
    ``tau_k = ID(q_des, qd_des, qdd_des)_k + Kp (q_des_k - q_k) + Kd (qd_des_k - qd_k)``,
    clipped to the actuators' ctrlrange, with ``ID`` from :func:`inverse_dynamics` and
    the gains of :func:`pd_gains` (inertia-scaled, natural frequency ``omega``). Joints
    not in ``traj`` are held at ``hold`` (default 0, the model's reference posture).

    Parameters
    ----------
    traj : Trajectory
        Desired joint trajectory; its joints must be joints of the model; time from
        ``traj.t[0]`` maps to simulation time 0.
    ball : BallLaunch or dmp_lwppr.tennis.ball.IncomingBall, optional
        The ball: the simulation starts it in its state at time 0 (``initial_state()``)
        and, when ``ball.drag`` is true (an incoming ball of the scene), applies the air
        drag of :mod:`dmp_lwppr.tennis.ball` to it every step (``xfrc_applied``). Without it the
        ball is parked far away.
    model : mujoco.MjModel, optional
        Default :func:`load_humanoid`.
    hold : dict name -> rad, optional
        Posture of the joints not in the trajectory.
    extra_time : float
        Seconds simulated after the trajectory's end (holding its final posture).
    omega, zeta : float
        PD design (rad/s, damping ratio). 60 rad/s: on a planned forehand the tracking
        RMS over the swing (ball impact included) is 0.0117 / 0.0079 / 0.0044 / 0.0031 rad
        for 30 / 40 / 60 / 80 rad/s, with torque saturation rising beyond 60 (measured).
    feedforward : bool
        Use the inverse-dynamics feedforward (off: PD only, for comparison).
    follow_ball : float
        Seconds of ball flight simulated after the humanoid's end on the ball-only model
        (:func:`dmp_lwppr.tennis.ball.simulate_flight`: court, net, drag), to see where a hit
        ball lands; the result's ``flight`` and ``outcome``. 0: none.

    Returns
    -------
    SimResult
    """
    model = load_humanoid() if model is None else model
    names = tuple(traj.joint_names)
    qidx = joint_qpos_indices(model, names)
    didx = joint_dof_indices(model, names)
    h = float(model.opt.timestep)
    duration = float(traj.t[-1] - traj.t[0])
    n = int(round((duration + extra_time) / h)) + 1
    t_grid = np.arange(n) * h
    q_des_j, qd_des_j, qdd_des_j = desired_on_grid(traj, t_grid)

    # full desired state of the humanoid (ball dofs: free fall, does not couple)
    hum = joint_names(model)
    hum_q = joint_qpos_indices(model, hum)
    hum_d = joint_dof_indices(model, hum)
    base = model.qpos0.copy()
    if hold:
        base = named_to_qpos(model, hold, qpos=base)
    q_des = np.repeat(base[None], n, axis=0)
    qd_des = np.zeros((n, model.nv))
    qdd_des = np.zeros((n, model.nv))
    q_des[:, qidx] = q_des_j
    qd_des[:, didx] = qd_des_j
    qdd_des[:, didx] = qdd_des_j
    ball_j = model.joint(BALL_BODY)
    bq, bd = int(ball_j.qposadr[0]), int(ball_j.dofadr[0])
    q_des[:, bq : bq + 3] = (0.0, 50.0, 1.0)
    qdd_des[:, bd + 2] = GRAVITY[2]

    tau_ff = (
        inverse_dynamics(model, q_des, qd_des, qdd_des)[:, hum_d]
        if feedforward
        else np.zeros((n, len(hum)))
    )
    kp, kd = pd_gains(model, q_des[0], omega=omega, zeta=zeta)
    kp, kd = kp[hum_d], kd[hum_d]
    # actuator i drives dof act_dof[i]
    act_dof = model.jnt_dofadr[model.actuator_trnid[:, 0]]
    pos_in_hum = {int(dof): k for k, dof in enumerate(hum_d)}
    act_order = np.array([pos_in_hum[int(dof)] for dof in act_dof])
    gear = model.actuator_gear[:, 0]
    lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]

    d = mujoco.MjData(model)
    d.qpos[:] = q_des[0]
    d.qvel[:] = qd_des[0]
    drag = ball_flight.DRAG_K if ball is not None and getattr(ball, "drag", False) else 0.0
    ball_body = model.body(BALL_BODY).id
    if ball is not None:
        if ball.timestep is not None and not np.isclose(ball.timestep, h, rtol=1e-9, atol=0):
            raise ValueError(
                f"ball: launched for timestep {ball.timestep!r} s, the model steps {h!r} s"
            )
        p0, v0, w0 = ball.initial_state()
        d.qpos[bq : bq + 3] = p0
        d.qpos[bq + 3 : bq + 7] = (1.0, 0.0, 0.0, 0.0)
        d.qvel[bd : bd + 3] = v0
        d.qvel[bd + 3 : bd + 6] = w0
    else:
        d.qpos[bq : bq + 3] = (0.0, 50.0, 1.0)
        d.qvel[bd : bd + 6] = 0.0
        # park it: no gravity effect on the others; freeze by zero velocity each step
    mujoco.mj_forward(model, d)

    site = model.site(RACKET_SITE).id
    strings = model.geom(STRINGS_GEOM).id
    ball_geom = model.geom(BALL_BODY).id
    qpos_log = np.empty((n, model.nq))
    ball_vel = np.empty((n, 3))
    ctrl_log = np.empty((n, model.nu))
    racket = np.empty((n, 3))
    contact: Contact | None = None
    in_contact = False
    pending: dict[str, Any] | None = None
    q_hum_des = q_des[:, hum_q]
    qd_hum_des = qd_des[:, hum_d]

    wall0 = time.perf_counter()
    for k in range(n):
        # step1: kinematics and contacts of the current state (mj_step's own would be
        # those of the previous one); then the control; step2 integrates
        mujoco.mj_step1(model, d)
        qpos_log[k] = d.qpos
        racket[k] = d.site_xpos[site]
        qh = d.qpos[hum_q]
        vh = d.qvel[hum_d]
        ball_vel[k] = d.qvel[bd : bd + 3]
        if drag:
            d.xfrc_applied[ball_body, :3] = ball_flight.drag_force(ball_vel[k], k=drag)
        tau = tau_ff[k] + kp * (q_hum_des[k] - qh) + kd * (qd_hum_des[k] - vh)
        u = np.clip(tau[act_order] / gear, lo, hi)
        d.ctrl[:] = u
        ctrl_log[k] = u * gear
        touching = False
        for c in range(d.ncon):
            con = d.contact[c]
            g1, g2 = con.geom1, con.geom2
            if ball_geom in (g1, g2):
                other = g2 if g1 == ball_geom else g1
                if other == strings:
                    touching = True
                    if contact is None and pending is None:
                        pending = {
                            "time": float(t_grid[k]),
                            "point": con.pos.copy(),
                            "racket_velocity": _site_velocity(model, d, site),
                            "geom": mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, other),
                            "ball_velocity_before": d.qvel[bd : bd + 3].copy(),
                            "racket_normal": d.site_xmat[site].reshape(3, 3)[:, 1].copy(),
                        }
        if in_contact and not touching and pending is not None and contact is None:
            contact = Contact(ball_velocity_after=d.qvel[bd : bd + 3].copy(), **pending)
        in_contact = touching
        if ball is None:
            d.qvel[bd : bd + 6] = 0.0
            d.qpos[bq : bq + 3] = (0.0, 50.0, 1.0)
        mujoco.mj_step2(model, d)
    wall = time.perf_counter() - wall0
    if contact is None and pending is not None:
        contact = Contact(ball_velocity_after=d.qvel[bd : bd + 3].copy(), **pending)
    flight = outcome = None
    if ball is not None and follow_ball > 0:
        flight = ball_flight.simulate_flight(
            d.qpos[bq : bq + 3].copy(), d.qvel[bd : bd + 3].copy(), follow_ball,
            angvel=d.qvel[bd + 3 : bd + 6].copy(), t0=float(t_grid[-1] + h), drag=bool(drag),
        )  # fmt: skip
    if ball is not None and contact is not None:
        after = t_grid >= contact.time
        t_after, p_after = t_grid[after], qpos_log[after, bq : bq + 3]
        if flight is not None:
            t_after = np.concatenate([t_after, flight.t])
            p_after = np.concatenate([p_after, flight.pos])
        outcome = ball_flight.flight_outcome(t_after, p_after)

    q = qpos_log[:, qidx]
    err = q_des_j - q
    within = t_grid <= duration + 1e-12
    rms = float(np.sqrt(np.mean(err[within] ** 2)))
    sat = float(np.mean((ctrl_log <= lo * gear + 1e-9) | (ctrl_log >= hi * gear - 1e-9)))
    return SimResult(
        t=t_grid, qpos=qpos_log, joint_names=names, q_des=q_des_j, q=q, tracking_error=err,
        tracking_rms=rms, racket_pos=racket, ball_pos=qpos_log[:, bq : bq + 3].copy(),
        ball_vel=ball_vel, contact=contact, ctrl=ctrl_log,
        saturated=sat, wall_time=wall, ball=ball, flight=flight, outcome=outcome,
    )  # fmt: skip


# ----------------------------------------------------------------------------------------
# rendering
# ----------------------------------------------------------------------------------------


def write_png(path: str | os.PathLike[str], image: np.ndarray) -> Path:
    """Write an RGB image as an 8-bit PNG with Pillow (temporary file, then rename).

    Parameters
    ----------
    image : ndarray, shape (H, W, 3), dtype uint8
    """
    from PIL import Image

    from dmp_lwppr.recording._files import default_file_mode

    img = np.ascontiguousarray(image, dtype=np.uint8)
    if img.ndim != 3 or img.shape[2] != 3:
        raise ValueError(f"image: expected shape (H, W, 3), got {img.shape}")
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            Image.fromarray(img, mode="RGB").save(fh, format="PNG")
        os.chmod(tmp, default_file_mode())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _qpos_series(
    traj_or_result: Trajectory | SimResult, model: mujoco.MjModel
) -> tuple[np.ndarray, np.ndarray]:
    """``(t (T,), qpos (T, nq))`` of a simulation, or of a kinematic replay of a trajectory
    (the ball parked far away)."""
    if isinstance(traj_or_result, SimResult):
        return traj_or_result.t, traj_or_result.qpos
    if isinstance(traj_or_result, Trajectory):
        t = traj_or_result.t - traj_or_result.t[0]
        qpos = named_to_qpos(model, traj_or_result.y, traj_or_result.joint_names)
        bq = int(model.joint(BALL_BODY).qposadr[0])
        qpos[:, bq : bq + 3] = (0.0, 50.0, 1.0)
        return t, qpos
    raise ValueError(
        f"traj_or_result: expected a Trajectory or SimResult, got {type(traj_or_result).__name__}"
    )


def _check_view(model: mujoco.MjModel, width: int, height: int, camera: str) -> None:
    if (
        width < 16
        or height < 16
        or width > model.vis.global_.offwidth
        or height > model.vis.global_.offheight
    ):
        raise ValueError(
            f"width/height: {width}x{height} must be >= 16 and <= "
            f"{model.vis.global_.offwidth}x{model.vis.global_.offheight}"
        )
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
        raise ValueError(f"camera: {camera!r} is not a camera of the model")


def _shots(
    model: mujoco.MjModel,
    qpos: np.ndarray,
    indices: np.ndarray,
    *,
    width: int,
    height: int,
    camera: str,
) -> Iterator[np.ndarray]:
    """Rendered RGB images (height, width, 3) uint8 of ``qpos[i]`` for each i of ``indices``."""
    d = mujoco.MjData(model)
    with mujoco.Renderer(model, height=height, width=width) as renderer:
        for i in indices:
            d.qpos[:] = qpos[int(i)]
            mujoco.mj_forward(model, d)
            renderer.update_scene(d, camera=camera)
            yield renderer.render()


def pose_strip(
    traj_or_result: Trajectory | SimResult,
    *,
    n_poses: int = 6,
    width: int = 320,
    height: int = 240,
    camera: str = "front_right",
    model: mujoco.MjModel | None = None,
) -> np.ndarray:
    """``n_poses`` poses evenly spread over a movement, rendered side by side.

    Parameters
    ----------
    traj_or_result : Trajectory or SimResult
        A joint trajectory (kinematic replay) or a simulation (ball included).
    n_poses : int
        Number of poses.
    width, height : int
        Size of one pose in pixels.
    camera : str
        A camera of the model.
    model : mujoco.MjModel, optional
        Default :func:`load_humanoid`.

    Returns
    -------
    ndarray, shape (height, n_poses * width, 3), uint8
        The strip; stack several with ``numpy.concatenate(axis=0)`` and save with
        :func:`write_png`.
    """
    model = load_humanoid() if model is None else model
    _check_view(model, width, height, camera)
    t, qpos = _qpos_series(traj_or_result, model)
    poses = np.linspace(0, len(t) - 1, max(int(n_poses), 1)).round().astype(int)
    return np.concatenate(
        list(_shots(model, qpos, poses, width=width, height=height, camera=camera)), axis=1
    )


def render_frames(
    traj_or_result: Trajectory | SimResult,
    out_dir: str | os.PathLike[str],
    *,
    fps: float = 30.0,
    width: int = 480,
    height: int = 360,
    camera: str = "front_right",
    n_poses: int = 6,
    model: mujoco.MjModel | None = None,
) -> list[Path]:
    """Render a movement to PNG frames and a filmstrip (``MUJOCO_GL=egl`` headless).

    Parameters
    ----------
    traj_or_result : Trajectory or SimResult
        A joint trajectory (kinematic replay; the ball is hidden far away) or a
        simulation (its qpos, ball included).
    out_dir : path
        Folder (created if needed): ``frame_00000.png`` ... and ``filmstrip.png``, the
        ``n_poses`` poses evenly spread over the movement, side by side.
    fps : float
        Frames per second of the movement's time.
    width, height : int
        Frame size in pixels.
    camera : str
        A camera of the model (``front_right``, ``side``, ``behind``).

    Returns
    -------
    list of Path
        The frames, then the filmstrip.
    """
    model = load_humanoid() if model is None else model
    t, qpos = _qpos_series(traj_or_result, model)
    if not fps > 0:
        raise ValueError(f"fps: {fps!r} must be > 0")
    _check_view(model, width, height, camera)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    times = np.arange(0.0, t[-1] + 1e-9, 1.0 / fps)
    idx = np.clip(np.searchsorted(t, times), 0, len(t) - 1)
    view = {"width": width, "height": height, "camera": camera}
    paths = [
        write_png(out / f"frame_{k:05d}.png", image)
        for k, image in enumerate(_shots(model, qpos, idx, **view))
    ]
    poses = np.linspace(0, len(t) - 1, max(int(n_poses), 1)).round().astype(int)
    strip = np.concatenate(list(_shots(model, qpos, poses, **view)), axis=1)
    paths.append(write_png(out / "filmstrip.png", strip))
    return paths
