"""On-line inverse dynamics learning on the humanoid (paper section 3.1, Figure 2).

A robot's hand tracks a figure-8 in front of the body (or the whole body squats and
twists) under a computed-torque controller with low PD gains,

    tau = tau_ff(q_des, qd_des, qdd_des) + K_p (q_des - q) + K_d (qd_des - qd),

so that the tracking quality is decided by the feedforward model ``tau_ff``: nothing
(``pd_only``, the paper's ``x_nouff``), ``mj_inverse`` of the simulated model
(``exact_model``, ``x_sim``), of a model with 20 % too large masses and inertias
(``rigid_body_wrong``), the rigid-body model identified by least squares from the
measured training data (``identified_rigid_body``, ``x_param``) or an LWPPR model
``tau = f(q, qd, qdd)`` learned on line at every control step (``lwppr``, ``x_lwpr``).

This module gathers the experiment's public names; they are defined in

- :mod:`~dmp_lwppr.experiments.tasks`: :class:`Figure8Task`, :class:`WholeBodyTask`;
- :mod:`~dmp_lwppr.experiments.id_trajectory`: :class:`DesiredTrajectory` (IK and
  spline, or a closed-form joint task);
- :mod:`~dmp_lwppr.experiments.id_learner`: :class:`OnlineInverseDynamics`,
  :class:`LearnedFeedforward`;
- :mod:`~dmp_lwppr.experiments.id_loop`: :func:`run_tracking`, :class:`TrackingResult`;
- :mod:`~dmp_lwppr.experiments.id_curve`: :func:`learning_curve` (Figure 2b);
- :mod:`~dmp_lwppr.experiments.id_experiment`: :class:`Experiment`,
  :func:`make_experiment`, :func:`expected_input_scale`;
- :mod:`~dmp_lwppr.experiments.id_presets`: :func:`humanoid_experiment`,
  :func:`whole_body_experiment` and the learner settings;
- :mod:`dmp_lwppr.sim.control`, :mod:`dmp_lwppr.sim.ik`, :mod:`dmp_lwppr.sim.model`:
  :func:`pd_gains`, the feedforward models, :func:`solve_ik`, :func:`actuated_joints`.

The measurements and decisions are in ``docs/decisions.md`` ("3.1 Inverse dynamics").
"""

from __future__ import annotations

from dmp_lwppr.experiments.id_curve import LearningCurve, learning_curve
from dmp_lwppr.experiments.id_experiment import (
    Experiment,
    IdentifiedModel,
    expected_input_scale,
    experiment_from_trajectories,
    make_experiment,
)
from dmp_lwppr.experiments.id_learner import (
    InverseDynamicsModel,
    LearnedFeedforward,
    OnlineInverseDynamics,
)
from dmp_lwppr.experiments.id_loop import TrackingResult, initial_state, run_tracking
from dmp_lwppr.experiments.id_presets import (
    CHAIN_LEARNER,
    HUMANOID_HOME_DEG,
    HUMANOID_LEARNER,
    WHOLE_BODY_LEARNER,
    WHOLE_BODY_MOTION_DEG,
    humanoid_experiment,
    humanoid_home,
    whole_body_experiment,
    whole_body_task,
)
from dmp_lwppr.experiments.id_trajectory import DesiredTrajectory
from dmp_lwppr.experiments.tasks import Figure8Task, WholeBodyTask
from dmp_lwppr.sim.control import (
    Feedforward,
    MjInverseFeedforward,
    NoFeedforward,
    PDGains,
    pd_gains,
    scaled_inertia_model,
)
from dmp_lwppr.sim.ik import solve_ik
from dmp_lwppr.sim.model import ActuatedJoints, actuated_joints, chain_dofs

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
    "InverseDynamicsModel",
    "LearnedFeedforward",
    "OnlineInverseDynamics",
    "TrackingResult",
    "initial_state",
    "run_tracking",
    "LearningCurve",
    "learning_curve",
    "Experiment",
    "IdentifiedModel",
    "expected_input_scale",
    "make_experiment",
    "experiment_from_trajectories",
    "HUMANOID_HOME_DEG",
    "humanoid_home",
    "HUMANOID_LEARNER",
    "WHOLE_BODY_LEARNER",
    "CHAIN_LEARNER",
    "humanoid_experiment",
    "WHOLE_BODY_MOTION_DEG",
    "whole_body_experiment",
    "whole_body_task",
]
