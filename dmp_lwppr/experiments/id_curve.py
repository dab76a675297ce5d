"""The learning curve of section 3.1 (the paper's Figure 2b): train, freeze, test, repeat.

One continuous closed-loop training run of the learned controller on the drifting
training pattern is split at checkpoints ``c_1 < c_2 < ...`` (s). At each, learning is
frozen and a fresh run on the test pattern, started on it, is scored:

    rms(c_j) = score(test run with the learner trained for c_j s, t >= rms_from)

with the hand's Cartesian RMS (m) or the joint-space RMS (rad) as score
(:meth:`~dmp_lwppr.experiments.id_loop.TrackingResult.score`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from dmp_lwppr.experiments.id_learner import (
    InverseDynamicsModel,
    LearnedFeedforward,
    OnlineInverseDynamics,
)
from dmp_lwppr.experiments.id_loop import TrackingResult, initial_state, run_tracking
from dmp_lwppr.experiments.id_trajectory import DesiredTrajectory
from dmp_lwppr.sim.control import PDGains
from dmp_lwppr.sim.model import actuated_joints

__all__ = ["LearningCurve", "learning_curve"]


@dataclass
class LearningCurve:
    """Tracking quality of the learned controller after increasing training times.

    Attributes
    ----------
    checkpoints : tuple of float
        Seconds of on-line training after which learning was frozen and tested.
    rms : dict of float to float
        Test score at every checkpoint: Cartesian RMS (m) or joint RMS (rad), see
        :func:`learning_curve`.
    tests : dict of float to TrackingResult
        The test runs.
    training : list of TrackingResult
        The training segments, in order (their concatenation is the training run).
    update_seconds, lookup_seconds : float
        Wall time spent in ``learner.update`` and ``learner.predict`` during training.
    n_updates : int
    update_cpu_seconds, lookup_cpu_seconds : float
        CPU time of the calling thread in them (on a loaded machine the wall time also
        holds the time the thread waited for a core).
    """

    checkpoints: tuple[float, ...]
    rms: dict[float, float]
    tests: dict[float, TrackingResult]
    training: list[TrackingResult]
    update_seconds: float
    lookup_seconds: float
    n_updates: int
    update_cpu_seconds: float = float("nan")
    lookup_cpu_seconds: float = float("nan")


class _Timed:
    """Wrap a learner to time its calls (used by :func:`learning_curve`)."""

    def __init__(self, learner: InverseDynamicsModel) -> None:
        self.learner = learner
        self.update_seconds = 0.0
        self.lookup_seconds = 0.0
        self.update_cpu_seconds = 0.0
        self.lookup_cpu_seconds = 0.0

    def update(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, tau: np.ndarray) -> None:
        t0, c0 = time.perf_counter(), time.thread_time()
        self.learner.update(q, qd, qdd, tau)
        self.update_seconds += time.perf_counter() - t0
        self.update_cpu_seconds += time.thread_time() - c0

    def predict(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        t0, c0 = time.perf_counter(), time.thread_time()
        out = self.learner.predict(q, qd, qdd)
        self.lookup_seconds += time.perf_counter() - t0
        self.lookup_cpu_seconds += time.thread_time() - c0
        return out


def _checked_checkpoints(
    checkpoints: tuple[float, ...], train: DesiredTrajectory, metric: str
) -> tuple[float, ...]:
    if metric not in ("cartesian", "joint"):
        raise ValueError(f"metric: expected 'cartesian' or 'joint', got {metric!r}")
    checkpoints = tuple(float(c) for c in checkpoints)
    if not checkpoints or np.any(np.diff((0.0, *checkpoints)) <= 0):
        raise ValueError(f"checkpoints: must be positive and increasing, got {checkpoints!r}")
    if checkpoints[-1] > train.t[-1] + 1e-9:
        raise ValueError(
            f"checkpoints: last one {checkpoints[-1]} s exceeds the training trajectory "
            f"({train.t[-1]:.3f} s)"
        )
    return checkpoints


def learning_curve(
    model: mujoco.MjModel,
    *,
    train: DesiredTrajectory,
    test: DesiredTrajectory,
    gains: PDGains,
    learner: OnlineInverseDynamics,
    checkpoints: tuple[float, ...] = (10.0, 20.0, 30.0, 60.0),
    rms_from: float = 0.5,
    progress: Callable[[float, float], object] | None = None,
    metric: str = "cartesian",
) -> LearningCurve:
    """Train on line on ``train``, freezing at each checkpoint to track ``test``.

    Parameters
    ----------
    model : mujoco.MjModel
    train, test : DesiredTrajectory
        ``train`` must last at least ``max(checkpoints)`` seconds.
    gains : PDGains
    learner : OnlineInverseDynamics
        Trained in place.
    checkpoints : tuple of float, default (10, 20, 30, 60)
    rms_from : float, default 0.5
        Start of the RMS window of each test run (s), skipping the first transient.
    progress : callable, optional
        Called as ``progress(seconds, rms)`` after each test.
    metric : {"cartesian", "joint"}, default "cartesian"
        What ``rms`` holds: the end effector's Cartesian RMS (m) or the joint-space RMS
        (rad) of each test (:meth:`TrackingResult.score`).

    Returns
    -------
    LearningCurve
    """
    checkpoints = _checked_checkpoints(checkpoints, train, metric)
    timed = _Timed(learner)
    controller, frozen = LearnedFeedforward(timed), LearnedFeedforward(learner)
    data = initial_state(model, train, actuated_joints(model), 0)
    done = 0.0
    training: list[TrackingResult] = []
    tests: dict[float, TrackingResult] = {}
    rms: dict[float, float] = {}
    for c in checkpoints:
        seg = run_tracking(
            model,
            train,
            controller=controller,
            gains=gains,
            seconds=c - done,
            start=done,
            learner=timed,
            data=data,
        )
        training.append(seg)
        done = c
        tests[c] = run_tracking(model, test, controller=frozen, gains=gains)
        rms[c] = tests[c].score(metric, rms_from)
        if progress is not None:
            progress(c, rms[c])
    return LearningCurve(
        checkpoints=checkpoints,
        rms=rms,
        tests=tests,
        training=training,
        update_seconds=timed.update_seconds,
        lookup_seconds=timed.lookup_seconds,
        n_updates=learner.n_updates,
        update_cpu_seconds=timed.update_cpu_seconds,
        lookup_cpu_seconds=timed.lookup_cpu_seconds,
    )
