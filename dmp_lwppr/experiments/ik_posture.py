"""The preferred-posture experiment of the inverse kinematics learner (paper section 3.2).

The kinematic optimisation criterion ``g = 0.5 |theta - theta_p|^2`` biases the learned
local inverse with the null-space motion ``alpha N (theta_p - theta)``, ``N = I - J^+ J``
(:class:`~dmp_lwppr.experiments.ik_learner.LearnedInverseKinematics`).
:func:`posture_experiment` trains a biased and an unbiased learner on the same random arm
movement and compares them, and the same criterion with the true Jacobian, by the mean
distance ``mean_k |theta_k - theta_p|`` (rad) during a figure-8 test, beside the RMS hand
error (m).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from dmp_lwppr._validation import as_float_array
from dmp_lwppr.experiments.ik_arm import ArmKinematics
from dmp_lwppr.experiments.ik_learner import (
    InverseModel,
    JacobianPseudoInverse,
    LearnedInverseKinematics,
)
from dmp_lwppr.experiments.ik_tracking import TrackingRun, track
from dmp_lwppr.experiments.ik_training import random_arm_motion, train_on_motion
from dmp_lwppr.experiments.tasks import Figure8Task

__all__ = ["posture_experiment"]


def _default_posture(kinematics: ArmKinematics, theta0: np.ndarray) -> np.ndarray:
    """``theta0 + N (0.3 d)``: 0.3 rad from ``theta0`` in the true Jacobian's null space.

    ``d``: the unit vector of joints 2, 3 and 5 (-1, 1, 1: rotating the elbow outwards),
    ``N = I - J^+ J`` at ``theta0``, so that the hand stays at the same place.
    """
    J = kinematics.n_joints
    d = np.zeros(J)
    d[[i for i in (1, 2, 4) if i < J]] = [-1.0, 1.0, 1.0][: min(3, J - 1)]
    Jm = kinematics.jacobian(theta0)
    d = d - np.linalg.pinv(Jm) @ (Jm @ d)
    return theta0 + 0.3 * d / np.linalg.norm(d)


def _posture_distance(run: TrackingRun, posture: np.ndarray) -> float:
    """Mean ``|theta - theta_p|`` over a run, rad."""
    return float(np.mean(np.linalg.norm(run.theta - posture, axis=1)))


def posture_experiment(
    kinematics: ArmKinematics,
    path: Figure8Task,
    *,
    theta0: Any,
    posture: Any = None,
    posture_gain: float = 1.0,
    random_minutes: float = 10.0,
    random_half_range: Any = 0.4,
    random_dt: float = 0.02,
    test_cycles: int = 2,
    dt: float = 0.01,
    gain: float = 10.0,
    learner_params: dict[str, Any] | None = None,
    seed: int = 0,
) -> dict[str, Any]:
    """Effect of the preferred-posture criterion: a biased and an unbiased learner.

    Both learn from the same pseudo-random sinusoidal movement (as in case (a) of
    :func:`~dmp_lwppr.experiments.ik_experiments.figure3_experiment`); then each tracks
    the figure-8 from ``theta0`` with learning off.

    Parameters
    ----------
    posture : array_like, shape (J,), optional
        Preferred posture (rad). Default: ``theta0 + N (0.3 d)``, ``d`` the unit vector
        of joints 2, 3 and 5 (rotating the elbow outwards), ``N`` the null-space projector
        of the true Jacobian at ``theta0``: a posture with the hand at the same place.
    posture_gain : float
        ``alpha`` (1/s) of :class:`LearnedInverseKinematics`.
    (others as in :func:`~dmp_lwppr.experiments.ik_experiments.figure3_experiment`)

    Returns
    -------
    dict
        ``rms_m`` (biased learner), ``rms_unbiased_m``, ``posture`` (J,),
        ``posture_distance_biased_rad`` / ``_unbiased_rad`` / ``_reference_rad`` (mean
        ``|theta - posture|`` over the test; the reference is the same criterion with the
        true Jacobian, :class:`JacobianPseudoInverse`), ``runs`` (the three
        :class:`TrackingRun`).
    """
    th0 = as_float_array("theta0", theta0, ndim=1)
    J = kinematics.n_joints
    if posture is None:
        posture = _default_posture(kinematics, th0)
    posture = as_float_array("posture", posture, ndim=1)
    rng = np.random.default_rng(seed)
    motion = random_arm_motion(kinematics, th0, minutes=random_minutes,
                               half_range=random_half_range, dt=random_dt, rng=rng)  # fmt: skip
    test_T = test_cycles * path.period
    models: dict[str, InverseModel] = {}
    for label, p in (("biased", posture), ("unbiased", None)):
        learner = LearnedInverseKinematics(
            J, posture=p, posture_gain=posture_gain, **dict(learner_params or {})
        )
        train_on_motion(kinematics, learner, motion, dt=random_dt)
        models[label] = learner
    models["reference"] = JacobianPseudoInverse(
        kinematics, posture=posture, posture_gain=posture_gain
    )
    out: dict[str, Any] = {"posture": posture, "runs": {}}
    for label, model in models.items():
        run = track(kinematics, model, path, theta0=th0, duration=test_T, dt=dt, gain=gain)
        out["runs"][label] = run
        out[f"posture_distance_{label}_rad"] = _posture_distance(run, posture)
    out["rms_m"] = out["runs"]["biased"].rms()
    out["rms_unbiased_m"] = out["runs"]["unbiased"].rms()
    return out
