"""A ball in the humanoid scene: ballistic (drag-free) flights and launches.

A ball that passes ``target`` at ``arrival_time`` after leaving ``origin`` at ``t_l``:

    v0   = (target - origin) / T - g T / 2,            T = arrival_time - t_l
    p(t) = origin + v0 (t - t_l) + g (t - t_l)^2 / 2

Given to MuJoCo's semi-implicit Euler integrator (``v += h g; p += h v``) with the initial
velocity ``v0 - g h / 2``, the simulated samples lie exactly on that parabola. Balls that
fly with air drag are :class:`dmp_lwppr.tennis.ball.IncomingBall`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dmp_lwppr._validation import as_float_array
from dmp_lwppr.sim.humanoid import BALL_RADIUS, GRAVITY

__all__ = ["BallLaunch", "ballistic_state", "launch_ball"]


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
