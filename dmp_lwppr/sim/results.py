"""What a simulation of the humanoid measured: :class:`SimResult` and its :class:`Contact`.

The tracking error is ``e = q_des - q`` (rad) per step and joint of the tracked
trajectory, its RMS taken over the trajectory's duration (the ``extra_time`` after it
excluded); the realtime factor is simulated time over wall-clock time.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Contact", "SimResult"]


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
    """What :func:`dmp_lwppr.sim.tracking.run_trajectory` measured.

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
