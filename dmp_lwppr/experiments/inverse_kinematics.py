"""On-line learning of inverse kinematics with LWPPR (paper section 3.2, Figure 3).

Resolved motion rate control (RMRC) of an arm whose kinematics is *learned*, after
D'Souza, Vijayakumar & Schaal (2001), "Learning inverse kinematics" (the paper's [26]).
LWPPR learns the direct kinematics ``x = f(theta)`` and, within each receptive field, the
inverse mapping from Cartesian to joint velocities, a local inverse Jacobian

    G_k = Sigma J_k^T (J_k Sigma J_k^T)^-1        (J_k G_k = I)

estimated by regressing the measured ``thetadot`` on ``xdot`` (``Sigma`` the local
covariance of the joint velocities; the Moore-Penrose inverse for isotropic data). The
arm tracks a path with

    thetadot = G(theta) (xdot_des + K (x_des - x)) [+ alpha N(theta) (theta_p - theta)],
    G(theta) u = sum_k w_k G_k u / sum_k w_k                               (paper eq. 8)

with the optional null-space motion towards a preferred posture ``theta_p``,
``N = I - J^+ J`` from the learned Jacobian. Figure 3's benchmark makes each local inverse
affine in the posture, ``G_k(theta) = A_k + sum_j (theta_j - theta_ref,j) B_kj``
(``local_inverse="affine"``, regression input ``[xdot, (theta - theta_ref) (x) xdot]``). The learner only sees measured ``theta`` and
``x`` (velocities by finite differences), never the model's Jacobian.

The experiment lives in six modules, re-exported here:

- :mod:`.ik_arm`: the simulated arm (:class:`ArmKinematics`, :func:`humanoid_right_arm`,
  :func:`joint_box`);
- :mod:`.ik_learner`: the inverse models (:class:`LearnedInverseKinematics`, the
  reference :class:`JacobianPseudoInverse`, the :class:`InverseModel` protocol);
- :mod:`.ik_training`: training data and exploration (:func:`sinusoidal_joint_motion`,
  ``random_arm_motion``, :class:`Exploration`, :func:`velocity_samples`,
  :func:`train_on_motion`);
- :mod:`.ik_tracking`: the closed loop (:func:`rmrc_command`, :func:`track`,
  :class:`TrackingRun`);
- :mod:`.ik_experiments`: the protocol of Figure 3 (:func:`figure3_experiment`,
  :func:`learn_from_scratch`, :class:`Figure3Result`);
- :mod:`.ik_posture`: the preferred-posture experiment (:func:`posture_experiment`).

Units: joint angles in rad, joint velocities in rad/s, positions in m, velocities in m/s,
time in s, gains in 1/s. Settings and measurements: ``docs/decisions.md``, "3.2 Inverse
kinematics".
"""

from __future__ import annotations

from dmp_lwppr.experiments.ik_arm import HAND_SITE as HAND_SITE
from dmp_lwppr.experiments.ik_arm import START_POSTURE_DEG as START_POSTURE_DEG
from dmp_lwppr.experiments.ik_arm import (
    ArmKinematics,
    humanoid_right_arm,
    joint_box,
)
from dmp_lwppr.experiments.ik_experiments import (
    Figure3Result,
    figure3_experiment,
    learn_from_scratch,
)
from dmp_lwppr.experiments.ik_learner import _METRIC_RULE as _METRIC_RULE
from dmp_lwppr.experiments.ik_learner import DEFAULT_FORWARD_PARAMS as DEFAULT_FORWARD_PARAMS
from dmp_lwppr.experiments.ik_learner import DEFAULT_INVERSE_PARAMS as DEFAULT_INVERSE_PARAMS
from dmp_lwppr.experiments.ik_learner import (
    InverseModel,
    JacobianPseudoInverse,
    LearnedInverseKinematics,
)
from dmp_lwppr.experiments.ik_learner import affine_inverse_params as affine_inverse_params
from dmp_lwppr.experiments.ik_posture import posture_experiment
from dmp_lwppr.experiments.ik_tracking import TrackingRun, rmrc_command, track
from dmp_lwppr.experiments.ik_training import (
    Exploration,
    sinusoidal_joint_motion,
    train_on_motion,
    velocity_samples,
)

__all__ = [
    "ArmKinematics",
    "Exploration",
    "Figure3Result",
    "InverseModel",
    "JacobianPseudoInverse",
    "LearnedInverseKinematics",
    "TrackingRun",
    "figure3_experiment",
    "posture_experiment",
    "humanoid_right_arm",
    "joint_box",
    "learn_from_scratch",
    "rmrc_command",
    "sinusoidal_joint_motion",
    "train_on_motion",
    "track",
    "velocity_samples",
]
