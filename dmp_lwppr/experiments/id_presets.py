"""The humanoid presets of section 3.1: its ready posture, the two tasks, the learners.

- :func:`humanoid_experiment`: the paper's task, the right hand (site ``r_grip``) drawing
  an upright figure-8 (:class:`~dmp_lwppr.experiments.tasks.Figure8Task`) in front of the
  chest, scored by the hand's Cartesian RMS;
- :func:`whole_body_experiment`: a squat of the hanging legs with a torso twist
  (:class:`~dmp_lwppr.experiments.tasks.WholeBodyTask`, :data:`WHOLE_BODY_MOTION_DEG`),
  scored by the joint-space RMS over all joints;
- :data:`HUMANOID_LEARNER`, :data:`WHOLE_BODY_LEARNER`, :data:`CHAIN_LEARNER`: keywords
  of :meth:`~dmp_lwppr.experiments.id_experiment.Experiment.make_learner`. The shipped
  ones learn all 32 torques from the 96 inputs ``(q, qd, qdd)`` in one set of RFs
  shared by the outputs (``shared_rfs``) whose metrics are learned (``update_D``: one
  step of eq. D6 per RF and sample on the mean of the 32 outputs' costs, meta-learned
  rates starting at ``init_alpha = meta_rate = 25``), starting from the task-derived
  metric ``init_D = 4 r_i`` (``r_i``:
  :meth:`~dmp_lwppr.experiments.id_experiment.Experiment.task_excitation`, no input
  named by hand), with relevance determination, the forgetting factor starting at
  ``lambda_0 = 0.99995`` (a memory of ``1 / (1 - lambda_0) = 20000`` updates, 40 s at
  500 Hz) and each RF's PLS slopes recomputed from its exact moments at every 16th
  update (``slope_interval``).

Their measurements and the reasons for these settings are in ``docs/decisions.md``
("3.1 Inverse dynamics").
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import mujoco
import numpy as np

from dmp_lwppr.experiments.id_experiment import (
    Experiment,
    experiment_from_trajectories,
    make_experiment,
)
from dmp_lwppr.experiments.id_trajectory import DesiredTrajectory
from dmp_lwppr.experiments.tasks import Figure8Task, WholeBodyTask
from dmp_lwppr.sim.model import actuated_joints, object_id

__all__ = [
    "HUMANOID_HOME_DEG",
    "humanoid_home",
    "HUMANOID_LEARNER",
    "WHOLE_BODY_LEARNER",
    "CHAIN_LEARNER",
    "humanoid_experiment",
    "WHOLE_BODY_MOTION_DEG",
    "whole_body_task",
    "whole_body_experiment",
]

#: Ready posture (degrees) of the humanoid; every other joint at 0.
HUMANOID_HOME_DEG = {
    "r_shoulder_flex": 50.0,
    "r_shoulder_abd": 10.0,
    "r_elbow": 70.0,
    "l_shoulder_flex": 20.0,
    "l_elbow": 60.0,
}

#: Learner of the figure-8 experiment: all inputs and outputs, the metric learned from
#: ``init_D = 4 r_i`` (the task) in RFs shared by the outputs, its rates starting at 25
#: (docs/decisions.md 17a), relevance determination (``ard``), ``init_lambda =
#: 0.99995``, each RF's PLS slopes recomputed from its moments at every 16th update
#: (``slope_interval``, 16c).
HUMANOID_LEARNER: dict[str, Any] = {
    "inputs": "all",
    "outputs": "all",
    "init_D": {"task": 4.0},
    "update_D": True,
    "shared_rfs": True,
    "init_alpha": 25.0,
    "meta_rate": 25.0,
    "ard": True,
    "init_lambda": 0.99995,
    "slope_interval": 16,
}

#: Learner of the whole-body experiment: the same rule as :data:`HUMANOID_LEARNER`.
WHOLE_BODY_LEARNER: dict[str, Any] = {
    "inputs": "all",
    "outputs": "all",
    "init_D": {"task": 4.0},
    "update_D": True,
    "shared_rfs": True,
    "init_alpha": 25.0,
    "meta_rate": 25.0,
    "ard": True,
    "init_lambda": 0.99995,
    "slope_interval": 16,
}

#: The reduced alternative: inputs and outputs the 10 hand-chain joints (30 inputs).
CHAIN_LEARNER: dict[str, Any] = {"inputs": "chain", "outputs": "chain"}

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


def humanoid_home(model: mujoco.MjModel) -> np.ndarray:
    """The humanoid's ready posture :data:`HUMANOID_HOME_DEG` as a full ``qpos`` (nq,).

    Raises
    ------
    UnknownNameError
        If a joint of :data:`HUMANOID_HOME_DEG` is not in ``model`` (not the humanoid).
    """
    q = model.qpos0.copy()
    for name, deg in HUMANOID_HOME_DEG.items():
        j = object_id(model, "joint", name, what="HUMANOID_HOME_DEG")
        q[model.jnt_qposadr[j]] = np.deg2rad(deg)
    return q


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
    """The paper's experiment on the humanoid (:func:`dmp_lwppr.sim.humanoid.load_humanoid`).

    The right hand (site ``r_grip``, the palm, where the racket is held) draws an upright
    figure-8 ``width`` x ``height`` metres (default 0.1 x 0.2) in the frontal plane
    ``x = 0.45 m``, centred 0.25 m right of the midline at 1.25 m height (in front of
    the chest), at ``frequency`` traversals per second (default 2 Hz, the paper's test
    pattern). The IK moves the 7 joints of the right arm
    (:data:`dmp_lwppr.sim.humanoid.ARM_JOINTS`); all 32 joints are controlled, learned
    and hold :data:`HUMANOID_HOME_DEG` otherwise. Further keyword arguments go to
    :func:`~dmp_lwppr.experiments.id_experiment.make_experiment`.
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
    train, test = (
        DesiredTrajectory.from_joint_task(
            model, task, site="r_grip", duration=sec, q_full=q_home, dt=control_dt
        )
        for task, sec in ((train_task, train_seconds), (test_task, test_seconds))
    )
    lo, hi = model.jnt_range[actuated_joints(model).joint_ids].T
    if np.any(train.q < lo) or np.any(train.q > hi):
        raise ValueError("whole-body training pattern leaves the joint ranges (drift too large)")
    return experiment_from_trajectories(
        model,
        (train_task, test_task),
        (train, test),
        q_home=q_home,
        gain_hz=gain_hz,
        scale_probe_seconds=scale_probe_seconds,
        metric="joint",
    )
