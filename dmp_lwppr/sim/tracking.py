"""Tracking a joint trajectory with the humanoid in MuJoCo, with a ball and its contact.

Control (computed torque with a precomputed feedforward), per step ``k`` of ``h`` = 1 ms:

    tau_k = ID(q_des, qd_des, qdd_des)_k + Kp (q_des_k - q_k) + Kd (qd_des_k - qd_k),
    u_k   = clip(tau_k / gear, ctrlrange)

with ``ID`` the unconstrained ``mj_inverse`` of the desired trajectory
(:func:`dmp_lwppr.sim.control.inverse_dynamics`) and inertia-scaled PD gains
``Kp = M_jj w^2``, ``Kd = 2 zeta M_jj w`` (:func:`dmp_lwppr.sim.control.pd_gains`). Each
step is ``mj_step1`` (kinematics and contacts of the current state), the control, the
contact detection, then ``mj_step2``. The stages: :func:`_desired` (the desired state on
the time grid), :class:`_Controller` (gains, feedforward, one control step),
:func:`_start_data` (the initial state, ball included), :class:`_ContactWatch` (the first
racket-ball contact), :func:`_ball_after` (the flight after the hit) and :func:`_result`.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from scipy.interpolate import CubicHermiteSpline

from dmp_lwppr.primitive.trajectory import Trajectory
from dmp_lwppr.sim import control
from dmp_lwppr.sim.configuration import Configuration
from dmp_lwppr.sim.humanoid import (
    BALL_BODY,
    GRAVITY,
    PARKED_BALL,
    RACKET_SITE,
    STRINGS_GEOM,
    load_humanoid,
)
from dmp_lwppr.sim.model import (
    ActuatedJoints,
    actuated_joints,
    joint_addresses,
    joint_dof_indices,
    joint_qpos_indices,
    named_to_qpos,
    object_id,
)
from dmp_lwppr.sim.results import Contact, SimResult
from dmp_lwppr.tennis import ball as ball_flight

__all__ = ["Contact", "SimResult", "desired_on_grid", "run_trajectory"]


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


@dataclass(frozen=True)
class _Desired:
    """The desired state on the simulation's time grid (stage 1)."""

    t: np.ndarray  # (n,) s
    duration: float  # s, of the trajectory
    q: np.ndarray  # (n, nq)
    qd: np.ndarray  # (n, nv)
    qdd: np.ndarray  # (n, nv)
    q_traj: np.ndarray  # (n, J), the trajectory's joints


def _desired(
    model: mujoco.MjModel, traj: Trajectory, hold: Mapping[str, float] | None, extra_time: float
) -> _Desired:
    """Full desired state: the trajectory's joints, the others at ``hold``, the ball parked
    in free fall (it does not couple)."""
    names = tuple(traj.joint_names)
    qidx = joint_qpos_indices(model, names)
    didx = joint_dof_indices(model, names)
    h = float(model.opt.timestep)
    duration = float(traj.t[-1] - traj.t[0])
    n = int(round((duration + extra_time) / h)) + 1
    t_grid = np.arange(n) * h
    q_j, qd_j, qdd_j = desired_on_grid(traj, t_grid)
    base = model.qpos0.copy()
    if hold:
        base = named_to_qpos(model, hold, qpos=base)
    q_des = np.repeat(base[None], n, axis=0)
    qd_des = np.zeros((n, model.nv))
    qdd_des = np.zeros((n, model.nv))
    q_des[:, qidx] = q_j
    qd_des[:, didx] = qd_j
    qdd_des[:, didx] = qdd_j
    bq, bd = joint_addresses(model, BALL_BODY)
    q_des[:, bq : bq + 3] = PARKED_BALL
    qdd_des[:, bd + 2] = GRAVITY[2]
    return _Desired(t_grid, duration, q_des, qd_des, qdd_des, q_j)


class _Controller:
    """Feedforward and PD gains over the actuated joints, in actuator order (stage 2)."""

    def __init__(
        self, model: mujoco.MjModel, desired: _Desired, *, omega: float, zeta: float,
        feedforward: bool,
    ) -> None:  # fmt: skip
        act: ActuatedJoints = actuated_joints(model)
        self.act = act
        if feedforward:
            tau = control.inverse_dynamics(
                control.unconstrained(model), desired.q, desired.qd, desired.qdd
            )
            self.tau_ff = tau[:, act.dof_ids]
        else:
            self.tau_ff = np.zeros((len(desired.t), act.n))
        gains = control.pd_gains(
            model, desired.q[0], frequency_hz=omega / (2 * np.pi), damping_ratio=zeta
        )
        self.kp, self.kd = gains.kp, gains.kd
        self.q_des = desired.q[:, act.qpos_ids]
        self.qd_des = desired.qd[:, act.dof_ids]
        self.lo = model.actuator_ctrlrange[act.actuator_ids, 0]
        self.hi = model.actuator_ctrlrange[act.actuator_ids, 1]

    def step(self, k: int, d: mujoco.MjData) -> np.ndarray:
        """Set ``d.ctrl`` for step ``k``; returns the applied joint torques (N m), (nu,)."""
        a = self.act
        q, qd = d.qpos[a.qpos_ids], d.qvel[a.dof_ids]
        tau = self.tau_ff[k] + self.kp * (self.q_des[k] - q) + self.kd * (self.qd_des[k] - qd)
        u = np.clip(tau / a.gear, self.lo, self.hi)
        d.ctrl[a.actuator_ids] = u
        return u * a.gear

    def saturation(self, torques: np.ndarray) -> float:
        """Fraction of (step, actuator) pairs of ``torques`` (T, nu) at a limit."""
        g = self.act.gear
        lo, hi = self.lo * g + 1e-9, self.hi * g - 1e-9
        return float(np.mean((torques <= lo) | (torques >= hi)))


def _start_data(model: mujoco.MjModel, desired: _Desired, ball: Any) -> mujoco.MjData:
    """The initial state (stage 3): the desired posture, the ball in its state at time 0
    (or parked far away)."""
    h = float(model.opt.timestep)
    d = mujoco.MjData(model)
    d.qpos[:] = desired.q[0]
    d.qvel[:] = desired.qd[0]
    bq, bd = joint_addresses(model, BALL_BODY)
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
        d.qpos[bq : bq + 3] = PARKED_BALL
        d.qvel[bd : bd + 6] = 0.0
    mujoco.mj_forward(model, d)
    return d


class _ContactWatch:
    """Detects the first racket-ball contact from MuJoCo's contact list (stage 4)."""

    def __init__(self, model: mujoco.MjModel, d: mujoco.MjData) -> None:
        self.model, self.data = model, d
        self.cfg = Configuration.of_data(model, d)
        self.site = object_id(model, "site", RACKET_SITE)
        self.strings = object_id(model, "geom", STRINGS_GEOM)
        self.ball_geom = object_id(model, "geom", BALL_BODY)
        self.bd = joint_addresses(model, BALL_BODY)[1]
        self.contact: Contact | None = None
        self.pending: dict[str, Any] | None = None
        self.in_contact = False

    def _first_touch(self, t: float, point: np.ndarray) -> dict[str, Any]:
        d, bd = self.data, self.bd
        return {
            "time": t, "point": point.copy(),
            "racket_velocity": self.cfg.site_velocity(self.site),
            "geom": STRINGS_GEOM,
            "ball_velocity_before": d.qvel[bd : bd + 3].copy(),
            "racket_normal": self.cfg.site_rotation(self.site)[:, 1].copy(),
        }  # fmt: skip

    def observe(self, t: float) -> None:
        """Look at the contacts of the current state (after ``mj_step1``), at time ``t``."""
        d = self.data
        touching = False
        for c in range(d.ncon):
            con = d.contact[c]
            if {int(con.geom1), int(con.geom2)} == {self.ball_geom, self.strings}:
                touching = True
                if self.contact is None and self.pending is None:
                    self.pending = self._first_touch(t, con.pos)
        if self.in_contact and not touching:
            self._close()
        self.in_contact = touching

    def _close(self) -> None:
        if self.pending is not None and self.contact is None:
            vel = self.data.qvel[self.bd : self.bd + 3].copy()
            self.contact = Contact(ball_velocity_after=vel, **self.pending)

    def finish(self) -> Contact | None:
        """The first contact (closed at the end of the run if it lasted until then)."""
        self._close()
        return self.contact


def _ball_after(
    model: mujoco.MjModel, d: mujoco.MjData, t_grid: np.ndarray, ball_pos: np.ndarray,
    contact: Contact | None, *, follow_ball: float, drag: bool,
) -> tuple[Any, Any]:  # fmt: skip
    """Stage 5: the ball's flight after the run (``follow_ball`` s, ball-only model) and
    the outcome (net, landing) of the path after the first contact."""
    bq, bd = joint_addresses(model, BALL_BODY)
    h = float(model.opt.timestep)
    flight = outcome = None
    if follow_ball > 0:
        flight = ball_flight.simulate_flight(
            d.qpos[bq : bq + 3].copy(), d.qvel[bd : bd + 3].copy(), follow_ball,
            angvel=d.qvel[bd + 3 : bd + 6].copy(), t0=float(t_grid[-1] + h), drag=drag,
        )  # fmt: skip
    if contact is not None:
        after = t_grid >= contact.time
        t_after, p_after = t_grid[after], ball_pos[after]
        if flight is not None:
            t_after = np.concatenate([t_after, flight.t])
            p_after = np.concatenate([p_after, flight.pos])
        outcome = ball_flight.flight_outcome(t_after, p_after)
    return flight, outcome


@dataclass
class _Log:
    """What the loop records, one row per step."""

    qpos: np.ndarray
    ball_vel: np.ndarray
    ctrl: np.ndarray
    racket: np.ndarray

    @classmethod
    def empty(cls, model: mujoco.MjModel, n: int) -> _Log:
        return cls(np.empty((n, model.nq)), np.empty((n, 3)), np.empty((n, model.nu)),
                   np.empty((n, 3)))  # fmt: skip


def _simulate(
    model: mujoco.MjModel, d: mujoco.MjData, desired: _Desired, ctl: _Controller, ball: Any
) -> tuple[_Log, _ContactWatch, float]:
    """The loop: per step ``mj_step1``, log, drag, control, contacts, ``mj_step2``."""
    n = len(desired.t)
    log = _Log.empty(model, n)
    watch = _ContactWatch(model, d)
    drag = ball_flight.DRAG_K if ball is not None and getattr(ball, "drag", False) else 0.0
    ball_body = object_id(model, "body", BALL_BODY)
    bq, bd = joint_addresses(model, BALL_BODY)
    wall0 = time.perf_counter()
    for k in range(n):
        mujoco.mj_step1(model, d)
        log.qpos[k] = d.qpos
        log.racket[k] = d.site_xpos[watch.site]
        log.ball_vel[k] = d.qvel[bd : bd + 3]
        if drag:
            d.xfrc_applied[ball_body, :3] = ball_flight.drag_force(log.ball_vel[k], k=drag)
        log.ctrl[k] = ctl.step(k, d)
        watch.observe(float(desired.t[k]))
        if ball is None:  # parked: frozen
            d.qvel[bd : bd + 6] = 0.0
            d.qpos[bq : bq + 3] = PARKED_BALL
        mujoco.mj_step2(model, d)
    return log, watch, time.perf_counter() - wall0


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

    The controller of the module docstring; joints not in ``traj`` are held at ``hold``
    (default 0, the model's reference posture).

    Parameters
    ----------
    traj : Trajectory
        Desired joint trajectory; its joints must be joints of the model; time from
        ``traj.t[0]`` maps to simulation time 0.
    ball : BallLaunch or dmp_lwppr.tennis.ball.IncomingBall, optional
        The ball: the simulation starts it in its state at time 0 (``initial_state()``)
        and, when ``ball.drag`` is true (an incoming ball of the scene), applies the air
        drag of :mod:`dmp_lwppr.tennis.ball` to it every step (``xfrc_applied``). Without
        it the ball is parked far away.
    model : mujoco.MjModel, optional
        Default :func:`dmp_lwppr.sim.humanoid.load_humanoid`.
    hold : dict name -> rad, optional
        Posture of the joints not in the trajectory.
    extra_time : float
        Seconds simulated after the trajectory's end (holding its final posture).
    omega, zeta : float
        PD design: natural frequency ``w`` (rad/s) and damping ratio (docs/decisions.md,
        "Simulation", for the choice of 60 rad/s).
    feedforward : bool
        Use the inverse-dynamics feedforward (off: PD only, for comparison).
    follow_ball : float
        Seconds of ball flight simulated after the humanoid's end on the ball-only model
        (:func:`dmp_lwppr.tennis.ball.simulate_flight`: court, net, drag), to see where a
        hit ball lands; the result's ``flight`` and ``outcome``. 0: none.

    Returns
    -------
    SimResult
    """
    model = load_humanoid() if model is None else model
    desired = _desired(model, traj, hold, extra_time)
    ctl = _Controller(model, desired, omega=omega, zeta=zeta, feedforward=feedforward)
    d = _start_data(model, desired, ball)
    log, watch, wall = _simulate(model, d, desired, ctl, ball)
    contact = watch.finish()
    return _result(model, d, traj, desired, ctl, log, contact, ball=ball, wall=wall,
                   follow_ball=follow_ball)  # fmt: skip


def _result(
    model: mujoco.MjModel, d: mujoco.MjData, traj: Trajectory, desired: _Desired,
    ctl: _Controller, log: _Log, contact: Contact | None, *, ball: Any, wall: float,
    follow_ball: float,
) -> SimResult:  # fmt: skip
    """Stage 6: tracking error and RMS over the trajectory's duration, the ball's fate."""
    bq = joint_addresses(model, BALL_BODY)[0]
    ball_pos = log.qpos[:, bq : bq + 3].copy()
    flight = outcome = None
    if ball is not None:
        drag = bool(getattr(ball, "drag", False))
        flight, outcome = _ball_after(model, d, desired.t, ball_pos, contact,
                                      follow_ball=follow_ball, drag=drag)  # fmt: skip
    names = tuple(traj.joint_names)
    q = log.qpos[:, joint_qpos_indices(model, names)]
    err = desired.q_traj - q
    within = desired.t <= desired.duration + 1e-12
    return SimResult(
        t=desired.t, qpos=log.qpos, joint_names=names, q_des=desired.q_traj, q=q,
        tracking_error=err, tracking_rms=float(np.sqrt(np.mean(err[within] ** 2))),
        racket_pos=log.racket, ball_pos=ball_pos, ball_vel=log.ball_vel, contact=contact,
        ctrl=log.ctrl, saturated=ctl.saturation(log.ctrl), wall_time=wall, ball=ball,
        flight=flight, outcome=outcome,
    )  # fmt: skip
