"""The closed loop of the inverse kinematics experiment (paper section 3.2, Figure 3).

Resolved motion rate control with feedback, every control step ``dt``:

    u_k = xdot_des(t_k) + K sat(x_des(t_k) - x_k),   sat(e) = e min(1, e_max / |e|)
    thetadot_k = clip(G(theta_k) u_k + thetadot_e(t_k), -v_max, v_max)
    theta_{k+1} = clip(theta_k + dt thetadot_k, theta_min, theta_max),   x_{k+1} = f(theta_{k+1})

``G`` is an :class:`~dmp_lwppr.experiments.ik_learner.InverseModel` (learned, or the true
Jacobian's pseudo-inverse), ``thetadot_e`` an optional
:class:`~dmp_lwppr.experiments.ik_training.Exploration`, ``f`` the arm's direct kinematics
(explicit Euler: everything is kinematic). While learning, the realised movement is
passed to the model as :func:`~dmp_lwppr.experiments.ik_training.velocity_samples`.
:class:`TrackingRun` records the run; its error is that of
:class:`~dmp_lwppr.experiments.tracking.CartesianTracking`.

Units: rad, rad/s, m, m/s, s, gains in 1/s.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from dmp_lwppr._validation import as_float_array
from dmp_lwppr.experiments.ik_training import Exploration, velocity_samples
from dmp_lwppr.experiments.tracking import CartesianTracking

if TYPE_CHECKING:  # pragma: no cover
    from dmp_lwppr.experiments.ik_arm import ArmKinematics
    from dmp_lwppr.experiments.ik_learner import InverseModel
    from dmp_lwppr.experiments.tasks import Figure8Task

__all__ = ["TrackingRun", "concatenate_runs", "rmrc_command", "track"]


def rmrc_command(
    x_des: Any, xd_des: Any, x: Any, *, gain: float, max_error: float = np.inf
) -> np.ndarray:
    """Cartesian velocity command of resolved motion rate control with feedback.

    ``u = xdot_des + K sat(x_des - x)``, ``sat(e) = e min(1, e_max / |e|)``; the joint
    velocity is then ``G(theta) u``. The saturation bounds the feedback velocity to
    ``K e_max`` while the arm is far from the path (an untrained model).

    Parameters
    ----------
    x_des, xd_des, x : array_like, shape (..., 3)
        Desired position (m), desired velocity (m/s), measured position (m).
    gain : float
        Position feedback gain ``K``, 1/s (>= 0).
    max_error : float, default inf
        ``e_max``, m.

    Returns
    -------
    ndarray, shape (..., 3)
        Commanded Cartesian velocity, m/s.
    """
    e = np.asarray(x_des, float) - np.asarray(x, float)
    if np.isfinite(max_error):
        n = np.linalg.norm(e, axis=-1, keepdims=True)
        e = e * np.minimum(1.0, max_error / np.maximum(n, 1e-300))
    return np.asarray(xd_des, float) + gain * e


@dataclass
class TrackingRun(CartesianTracking):
    """A closed-loop run: what the arm did.

    Attributes
    ----------
    t : ndarray, shape (M,)
        s.
    x, x_des : ndarray, shape (M, 3)
        Measured and desired hand positions, m.
    theta : ndarray, shape (M, J)
        rad.
    thetad : ndarray, shape (M, J)
        Commanded (applied) joint velocities, rad/s.
    seconds : float
        Wall-clock time of the run.
    """

    t: np.ndarray
    x: np.ndarray
    x_des: np.ndarray
    theta: np.ndarray
    thetad: np.ndarray
    seconds: float = 0.0


def concatenate_runs(runs: Sequence[TrackingRun]) -> TrackingRun:
    """Join consecutive runs, each starting where the previous ended.

    Parameters
    ----------
    runs : sequence of TrackingRun
        Non-empty; the last sample of each but the last is dropped (it is the first of
        the next).

    Returns
    -------
    TrackingRun
        Wall-clock ``seconds`` summed.
    """
    parts = {
        n: [getattr(r, n)[:-1] for r in runs[:-1]] + [getattr(runs[-1], n)]
        for n in ("t", "x", "x_des", "theta", "thetad")
    }
    return TrackingRun(
        **{n: np.concatenate(v) for n, v in parts.items()},
        seconds=float(sum(r.seconds for r in runs)),
    )


def track(
    kinematics: ArmKinematics,
    model: InverseModel,
    path: Figure8Task,
    *,
    theta0: Any,
    duration: float,
    dt: float = 0.01,
    gain: float = 10.0,
    learn: bool = False,
    update_every: int = 1,
    exploration: Exploration | None = None,
    max_speed: float = 2.0,
    max_error: float = 0.05,
    t0: float = 0.0,
) -> TrackingRun:
    """Track ``path`` with RMRC, optionally learning on line from the realised movement.

    The control step is the module docstring's. When learning, the samples of
    :func:`~dmp_lwppr.experiments.ik_training.velocity_samples` are passed to
    ``model.update`` every ``update_every`` steps (the paper: lookup at 480 Hz, learning at
    about 70 Hz).

    Parameters
    ----------
    kinematics : ArmKinematics
    model : InverseModel
    path : Figure8Task
        Or any object whose ``evaluate(t)`` gives the desired positions (M, 3) m and
        velocities (M, 3) m/s (and more, ignored) at times ``t`` (M,).
    theta0 : array_like, shape (J,)
        Initial posture, rad.
    duration : float
        s.
    dt : float, default 0.01
        Control (and sampling) interval, s.
    gain : float, default 10
        Feedback gain ``K``, 1/s.
    learn : bool, default False
    update_every : int, default 1
    exploration : Exploration, optional
    max_speed : float, default 2
        Joint speed limit, rad/s.
    max_error : float, default 0.05
        Saturation of the position error in the feedback (:func:`rmrc_command`), m.
    t0 : float, default 0
        Time of the first step on the path (and on the exploration signal), s.

    Returns
    -------
    TrackingRun
    """
    th = _check_track_args(kinematics, theta0, duration, dt, update_every)
    J = kinematics.n_joints
    n = int(round(duration / dt))
    t = t0 + dt * np.arange(n + 1)
    x_des, xd_des = path.evaluate(t)[:2]
    expl = exploration.signal(t, J) if exploration is not None else None
    theta, x, qd_log = np.empty((n + 1, J)), np.empty((n + 1, 3)), np.zeros((n + 1, J))
    theta[0] = kinematics.clip(th)
    x[0] = kinematics.position(theta[0])
    last = 0
    start = time.perf_counter()
    for k in range(n):
        u = rmrc_command(x_des[k], xd_des[k], x[k], gain=gain, max_error=max_error)
        qd = model.joint_velocity(theta[k], u)
        if expl is not None:
            qd = qd + expl[k]
        qd = np.clip(qd, -max_speed, max_speed)
        theta[k + 1] = kinematics.clip(theta[k] + dt * qd)
        x[k + 1] = kinematics.position(theta[k + 1])
        qd_log[k] = qd
        if learn and (k + 1 - last >= update_every or k == n - 1):
            model.update(*velocity_samples(theta[last : k + 2], x[last : k + 2], dt))
            last = k + 1
    qd_log[n] = qd_log[n - 1] if n > 0 else 0.0
    return TrackingRun(
        t=t, x=x, x_des=x_des, theta=theta, thetad=qd_log, seconds=time.perf_counter() - start
    )


def _check_track_args(
    kinematics: ArmKinematics, theta0: Any, duration: float, dt: float, update_every: int
) -> np.ndarray:
    """``theta0`` as a (J,) array, after checking the arguments of :func:`track`."""
    th = as_float_array("theta0", theta0, ndim=1)
    J = kinematics.n_joints
    if th.shape != (J,):
        raise ValueError(f"theta0: expected shape ({J},), got {th.shape}")
    if not (duration > 0 and dt > 0):
        raise ValueError(f"duration, dt: must be > 0, got {duration!r}, {dt!r}")
    if update_every < 1:
        raise ValueError(f"update_every: must be >= 1, got {update_every!r}")
    return th
