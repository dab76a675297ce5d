"""Training data of the inverse kinematics experiment (paper section 3.2, Figure 3a).

- :func:`sinusoidal_joint_motion`: the pseudo-random sinusoidal arm movement,
  ``theta_j(t) = c_j + sum_i a_ji sin(2 pi t / P_ji + phi_ji)``, ``sum_i a_ji = A_j``;
- :func:`random_arm_motion`: that movement around a posture, within the joint ranges;
- :class:`Exploration`: the joint-velocity excitation added to the command while learning
  from scratch, ``thetadot_e(t) = s(t) sum_i a_i cos(2 pi t / P_i + phi_i)``,
  ``s(t) = max(floor, exp(-t / decay))``;
- :func:`velocity_samples`: the samples a learning system measures from a sampled movement,
  by finite differences at the interval midpoints,
  ``thetadot = (theta_{k+1} - theta_k) / dt``, ``xdot = (x_{k+1} - x_k) / dt`` at
  ``(theta_k + theta_{k+1}) / 2`` (``xdot = J(theta_mid) thetadot + O(dt^2)``);
- :func:`train_on_motion`: stream those samples of a joint movement to an inverse model.

Units: rad, rad/s, m, m/s, s.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from dmp_lwppr._validation import as_float_array
from dmp_lwppr.experiments.ik_arm import joint_box

if TYPE_CHECKING:  # pragma: no cover
    from dmp_lwppr.experiments.ik_arm import ArmKinematics
    from dmp_lwppr.experiments.ik_learner import InverseModel

__all__ = [
    "Exploration",
    "random_arm_motion",
    "sinusoidal_joint_motion",
    "train_on_motion",
    "velocity_samples",
]


def _random_sines(
    rng: np.random.Generator,
    total: np.ndarray,
    n_sines: int,
    min_period: float,
    max_period: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Angular frequencies, phases and weights (J, S) of ``S`` random sinusoids per joint.

    Periods log-uniform in ``[min_period, max_period]`` s, phases uniform in
    ``[0, 2 pi)``, weights uniform in ``[0.5, 1)`` scaled so that each row sums to
    ``total`` (J,) (drawn in this order from ``rng``).
    """
    J = total.size
    periods = np.exp(rng.uniform(np.log(min_period), np.log(max_period), (J, n_sines)))
    phases = rng.uniform(0, 2 * np.pi, (J, n_sines))
    weights = rng.uniform(0.5, 1.0, (J, n_sines))
    weights *= (total / weights.sum(axis=1))[:, None]
    return 2 * np.pi / periods, phases, weights


def sinusoidal_joint_motion(
    t: Any,
    *,
    center: Any,
    amplitude: Any,
    rng: np.random.Generator,
    n_sines: int = 3,
    min_period: float = 1.5,
    max_period: float = 6.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Pseudo-random sinusoidal joint movement (the paper's training data for Figure 3a).

    ``theta_j(t) = c_j + sum_i a_ji sin(2 pi t / P_ji + phi_ji)`` with random periods
    ``P_ji`` (log-uniform in ``[min_period, max_period]``), phases ``phi_ji`` and positive
    weights with ``sum_i a_ji = amplitude_j``, so ``|theta_j - c_j| <= amplitude_j``.

    Parameters
    ----------
    t : array_like, shape (M,)
        Time, s.
    center, amplitude : array_like, shape (J,)
        Centre and half range of each joint, rad (``amplitude >= 0``).
    rng : numpy.random.Generator
    n_sines : int, default 3
        Sinusoids per joint.
    min_period, max_period : float
        Period range, s.

    Returns
    -------
    theta, thetad : ndarray, shape (M, J)
        Angles (rad) and their exact derivatives (rad/s).
    """
    tt = as_float_array("t", t, ndim=1)
    c = as_float_array("center", center, ndim=1)
    a = as_float_array("amplitude", amplitude, ndim=1)
    if a.shape != c.shape:
        raise ValueError(f"amplitude: shape {a.shape} does not match center {c.shape}")
    if np.any(a < 0):
        raise ValueError(f"amplitude: must be >= 0, got {a.tolist()}")
    if n_sines < 1:
        raise ValueError(f"n_sines: must be >= 1, got {n_sines}")
    if not 0 < min_period <= max_period:
        raise ValueError(
            f"min_period, max_period: need 0 < min <= max, got {min_period}, {max_period}"
        )
    om, phases, weights = _random_sines(rng, a, n_sines, min_period, max_period)
    arg = tt[:, None, None] * om[None] + phases[None]  # (M, J, S)
    theta = c + np.sum(weights * np.sin(arg), axis=2)
    thetad = np.sum(weights * om * np.cos(arg), axis=2)
    return theta, thetad


def random_arm_motion(
    kinematics: ArmKinematics,
    theta0: np.ndarray,
    *,
    minutes: float,
    half_range: Any,
    dt: float,
    rng: np.random.Generator,
) -> np.ndarray:
    """The training movement of Figure 3a: random sines around ``theta0`` within the ranges.

    :func:`sinusoidal_joint_motion` sampled every ``dt`` s over ``minutes``, with the
    amplitude ``half_range`` (rad) cut to the arm's joint ranges
    (:func:`~dmp_lwppr.experiments.ik_arm.joint_box`).

    Returns
    -------
    ndarray, shape (M, J)
        Joint angles, rad; ``M = round(60 minutes / dt) + 1``.
    """
    t = np.arange(0.0, minutes * 60.0 + dt / 2, dt)
    amp = joint_box(theta0, half_range, kinematics.lower, kinematics.upper)
    return sinusoidal_joint_motion(t, center=theta0, amplitude=amp, rng=rng)[0]


def velocity_samples(
    theta: Any, x: Any, dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Training samples from a sampled movement, as a learning system measures them.

    Over each interval ``[k, k+1]``: joint velocity ``(theta_{k+1} - theta_k) / dt`` and
    hand velocity ``(x_{k+1} - x_k) / dt``, attributed to the midpoint posture
    ``(theta_k + theta_{k+1}) / 2`` (second-order consistent:
    ``xdot = J(theta_mid) thetadot + O(dt^2)``).

    Parameters
    ----------
    theta : array_like, shape (M, J)
        Joint angles, rad.
    x : array_like, shape (M, 3)
        Hand positions, m.
    dt : float
        Sample interval, s.

    Returns
    -------
    theta_mid : ndarray, shape (M-1, J)
    thetad : ndarray, shape (M-1, J)
    xd : ndarray, shape (M-1, 3)
    x_mid : ndarray, shape (M-1, 3)
        Midpoint hand position.
    """
    th = as_float_array("theta", theta, ndim=2, min_rows=2)
    xx = as_float_array("x", x, ndim=2, min_rows=2)
    if xx.shape[0] != th.shape[0]:
        raise ValueError(f"x: {xx.shape[0]} rows, theta has {th.shape[0]}")
    if not dt > 0:
        raise ValueError(f"dt: must be > 0, got {dt!r}")
    return (
        0.5 * (th[1:] + th[:-1]),
        np.diff(th, axis=0) / dt,
        np.diff(xx, axis=0) / dt,
        0.5 * (xx[1:] + xx[:-1]),
    )


@dataclass(frozen=True)
class Exploration:
    """Pseudo-random sinusoidal joint-velocity excitation added to the command.

    ``thetadot_e(t) = s(t) sum_i a_i cos(2 pi t / P_i + phi_i)`` per joint, with
    ``sum_i a_i = speed`` and ``s(t) = max(floor, exp(-t / decay))``: learning from scratch
    needs some movement before there is any model to move with.

    Parameters
    ----------
    speed : float
        Peak excitation per joint, rad/s.
    decay : float
        Time constant of the decay, s (inf: constant).
    floor : float
        Lowest scale (0..1).
    seed : int
    """

    speed: float = 0.3
    decay: float = float("inf")
    floor: float = 0.0
    seed: int = 0

    def signal(self, t: np.ndarray, n_joints: int) -> np.ndarray:
        """Excitation (M, J) rad/s at times ``t`` (M,) s (the same at a time whatever ``t``).

        Three sinusoids per joint, periods log-uniform in [1.5, 6] s, as
        :func:`sinusoidal_joint_motion`; ``|thetadot_e| <= speed``.
        """
        rng = np.random.default_rng(self.seed)
        tt = np.asarray(t, dtype=float)
        total = np.full(n_joints, self.speed, dtype=float)
        om, phases, weights = _random_sines(rng, total, 3, 1.5, 6.0)
        arg = tt[:, None, None] * om[None] + phases[None]
        scale = np.maximum(self.floor, np.exp(-tt / self.decay))
        return np.sum(weights * np.cos(arg), axis=2) * scale[:, None]


def train_on_motion(
    kinematics: ArmKinematics,
    model: InverseModel,
    theta: Any,
    *,
    dt: float,
    batch: int = 1000,
) -> None:
    """Train ``model`` on a sampled joint movement (e.g. :func:`sinusoidal_joint_motion`).

    The hand is measured with the arm's kinematics, velocities by finite differences
    (:func:`velocity_samples`), and samples are streamed to ``model.update`` in chunks of
    ``batch`` in time order (the same as on-line learning, only faster).

    Parameters
    ----------
    kinematics : ArmKinematics
    model : InverseModel
    theta : array_like, shape (M, J)
        Joint angles sampled every ``dt`` s, rad (clipped to the joint ranges).
    dt : float
        s.
    batch : int
        Samples per ``update`` call.
    """
    th = kinematics.clip(as_float_array("theta", theta, ndim=2, min_rows=2))
    x = kinematics.position(th)
    tm, qd, xd, xm = velocity_samples(th, x, dt)
    for i in range(0, tm.shape[0], batch):
        model.update(tm[i : i + batch], qd[i : i + batch], xd[i : i + batch], xm[i : i + batch])
