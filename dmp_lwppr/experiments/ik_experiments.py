"""The protocol of Figure 3 (paper section 3.2).

:func:`figure3_experiment` runs the paper's three cases on an arm tracking a figure-8 with
resolved motion rate control (:func:`~dmp_lwppr.experiments.ik_tracking.track`):

(a) train a :class:`~dmp_lwppr.experiments.ik_learner.LearnedInverseKinematics` on
    pseudo-random sinusoidal arm movement
    (:func:`~dmp_lwppr.experiments.ik_training.sinusoidal_joint_motion`), then test;
(b) learn on line while tracking the figure-8 for a while longer, then test again;
(c) learn from scratch while tracking the figure-8 (with joint exploration), a test after
    every ``test_every`` s (:func:`learn_from_scratch`).

Each test tracks the figure-8 with learning off; the score is the RMS hand error
``sqrt(mean |x - x_des|^2)`` (m), also split into the figure's plane and its normal.
The settings and their measurements: ``docs/decisions.md``, "3.2 Inverse kinematics"
(``python benchmarks/inverse_kinematics.py``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from dmp_lwppr._validation import as_float_array
from dmp_lwppr.experiments.ik_arm import ArmKinematics
from dmp_lwppr.experiments.ik_learner import InverseModel, LearnedInverseKinematics
from dmp_lwppr.experiments.ik_tracking import TrackingRun, concatenate_runs, track
from dmp_lwppr.experiments.ik_training import Exploration, random_arm_motion, train_on_motion
from dmp_lwppr.experiments.tasks import Figure8Task

__all__ = ["Figure3Result", "figure3_experiment", "learn_from_scratch"]


@dataclass
class Figure3Result:
    """The three cases of Figure 3.

    Attributes
    ----------
    after_random, after_figure8 : TrackingRun
        Test runs (learning off) after the random training (a, from ``theta0``) and after
        one more period of on-line learning on the figure-8 (b, continuing from where the
        learning run ended).
    figure8_learning : TrackingRun
        The on-line learning run of (b).
    from_scratch : TrackingRun
        (c): on-line learning from an untrained system while doing the figure-8 (with
        exploration), all minutes joined.
    scratch_tests : list of TrackingRun
        (c): a figure-8 test (learning and exploration off) after every ``test_every`` s
        of learning, continuing from where the learning had left the arm.
    scratch_test_times : list of float
        Learning time (s) before each of ``scratch_tests``.
    rfs : dict
        Receptive fields of the inverse models.
    timings : dict
        Wall-clock seconds of each phase.
    settings : dict
    plane_normal : ndarray, shape (3,)
        Unit normal of the figure-8's plane (for :meth:`TrackingRun.plane_rms`).
    """

    after_random: TrackingRun
    after_figure8: TrackingRun
    figure8_learning: TrackingRun
    from_scratch: TrackingRun
    scratch_tests: list[TrackingRun]
    scratch_test_times: list[float]
    rfs: dict[str, int]
    timings: dict[str, float]
    settings: dict[str, Any]
    plane_normal: np.ndarray | None = None

    def summary(self) -> dict[str, Any]:
        """Scalar figures (m) of the experiment.

        ``*_in_plane_m`` / ``*_out_of_plane_m``: the same errors split into the
        components in the figure-8's plane and along its normal.
        """
        planes: dict[str, Any] = {}
        if self.plane_normal is not None:
            for key, run in (("after_random", self.after_random),
                             ("after_figure8", self.after_figure8)):  # fmt: skip
                i, o = run.plane_rms(self.plane_normal)
                planes[f"rms_{key}_in_plane_m"] = i
                planes[f"rms_{key}_out_of_plane_m"] = o
            planes["rms_from_scratch_by_minute_in_plane_m"] = [
                r.plane_rms(self.plane_normal)[0]
                for r, t in zip(self.scratch_tests, self.scratch_test_times, strict=True)
                if abs(t / 60.0 - round(t / 60.0)) < 1e-6
            ]
        return {
            **planes,
            "rms_after_random_m": self.after_random.rms(),
            "rms_after_figure8_m": self.after_figure8.rms(),
            "rms_from_scratch_by_minute_m": [
                r.rms()
                for r, t in zip(self.scratch_tests, self.scratch_test_times, strict=True)
                if abs(t / 60.0 - round(t / 60.0)) < 1e-6
            ],
            "rms_from_scratch_curve_m": [
                [t, r.rms()]
                for r, t in zip(self.scratch_tests, self.scratch_test_times, strict=True)
            ],
            "rms_from_scratch_during_learning_by_minute_m": self.from_scratch.rms_by_window(60.0),
            "rfs": self.rfs["after_figure8"],
            "rfs_from_scratch": self.rfs["from_scratch"],
        }


@dataclass
class _CasesAB:
    """Runs, wall-clock seconds and receptive-field counts of cases (a) and (b)."""

    after_random: TrackingRun
    figure8_learning: TrackingRun
    after_figure8: TrackingRun
    timings: dict[str, float]
    rfs: dict[str, int]
    random_samples: int


def _cases_a_b(
    kinematics: ArmKinematics,
    learner: LearnedInverseKinematics,
    path: Figure8Task,
    *,
    theta0: np.ndarray,
    random_minutes: float,
    random_half_range: Any,
    random_dt: float,
    rng: np.random.Generator,
    test_seconds: float,
    extra_seconds: float,
    update_every: int,
    exploration: Exploration | None,
    dt: float,
    gain: float,
) -> _CasesAB:
    """Train ``learner`` on :func:`random_arm_motion`, then cases (a) and (b).

    (a) a test from ``theta0``; (b) on-line learning on the figure-8 from ``theta0`` for
    ``extra_seconds``, then the test again, continuing from where the learning left the
    arm (hand on the path), on the path's clock.
    """
    motion = random_arm_motion(kinematics, theta0, minutes=random_minutes,
                               half_range=random_half_range, dt=random_dt, rng=rng)  # fmt: skip
    t1 = time.perf_counter()
    train_on_motion(kinematics, learner, motion, dt=random_dt)
    timings = {"random_training": time.perf_counter() - t1}
    rfs = {"after_random": learner.n_receptive_fields}
    after_random = track(
        kinematics, learner, path, theta0=theta0, duration=test_seconds, dt=dt, gain=gain
    )
    learning = track(
        kinematics,
        learner,
        path,
        theta0=theta0,
        duration=extra_seconds,
        dt=dt,
        gain=gain,
        learn=True,
        update_every=update_every,
        exploration=exploration,
    )
    after_figure8 = track(
        kinematics,
        learner,
        path,
        theta0=learning.theta[-1],
        t0=learning.t[-1],
        duration=test_seconds,
        dt=dt,
        gain=gain,
    )
    timings["test_a"] = after_random.seconds
    timings["figure8_learning"] = learning.seconds
    timings["test_b"] = after_figure8.seconds
    rfs["after_figure8"] = learner.n_receptive_fields
    return _CasesAB(after_random, learning, after_figure8, timings, rfs, motion.shape[0] - 1)


def figure3_experiment(
    kinematics: ArmKinematics, path: Figure8Task, *, theta0: Any,
    random_minutes: float = 10.0, random_half_range: Any = 0.4, random_dt: float = 0.02,
    extra_seconds: float = 60.0, scratch_minutes: float = 3.0, test_cycles: int = 2,
    test_every: float = 60.0, dt: float = 0.01, gain: float = 10.0, update_every: int = 4,
    exploration: Exploration | None = None, figure8_exploration: Exploration | None = None,
    learner_params: dict[str, Any] | None = None, seed: int = 0,
) -> Figure3Result:  # fmt: skip
    """Run the protocol of Figure 3 on an arm (cases (a), (b), (c): module docstring).

    Parameters
    ----------
    kinematics : ArmKinematics
    path : Figure8Task
    theta0 : array_like, shape (J,)
        Start posture of (a), (b)'s learning and (c), rad (the hand at ``path(0)``).
    random_minutes, random_half_range, random_dt : float
        Duration (min), per-joint half range (rad, within the joint ranges) and sample
        interval (s) of (a)'s data.
    extra_seconds : float
        Duration of (b)'s on-line learning, s.
    scratch_minutes : float
        Duration of (c), min.
    test_cycles : int
        Figure-8 periods per test.
    test_every : float, default 60
        Interval of (c)'s tests, s (must divide 60).
    dt, gain : float
        Control interval (s) and feedback gain (1/s) of :func:`track`.
    update_every : int, default 4
        On-line learning every ``update_every`` control steps (25 Hz at ``dt = 0.01``).
    exploration : Exploration, optional
        For (c); default ``Exploration(speed=0.3, seed=seed + 1)`` (constant).
    figure8_exploration : Exploration, optional
        For (b)'s on-line learning; default none.
    learner_params : dict, optional
        Keyword arguments of :class:`LearnedInverseKinematics` (e.g. ``posture``).
    seed : int
        Of the random movement (and of (c)'s default exploration, ``seed + 1``).

    Returns
    -------
    Figure3Result
    """
    th0 = as_float_array("theta0", theta0, ndim=1)
    _check_divides_a_minute(test_every)
    lp = dict(learner_params or {})
    test_T = test_cycles * path.period
    ab = _cases_a_b(kinematics, LearnedInverseKinematics(kinematics.n_joints, **lp), path,
                    theta0=th0, random_minutes=random_minutes, rng=np.random.default_rng(seed),
                    random_half_range=random_half_range, random_dt=random_dt,
                    test_seconds=test_T, extra_seconds=extra_seconds, update_every=update_every,
                    exploration=figure8_exploration, dt=dt, gain=gain)  # fmt: skip
    scratch = LearnedInverseKinematics(kinematics.n_joints, **lp)
    expl = exploration if exploration is not None else Exploration(speed=0.3, seed=seed + 1)
    segments, scratch_tests, test_times = learn_from_scratch(
        kinematics, scratch, path, theta0=th0, minutes=scratch_minutes, test_every=test_every,
        test_seconds=test_T, update_every=update_every, exploration=expl, dt=dt, gain=gain,
    )  # fmt: skip
    c = concatenate_runs(segments)
    settings = {"dt": dt, "random_dt": random_dt, "gain": gain,
                "random_minutes": random_minutes, "extra_seconds": extra_seconds,
                "scratch_minutes": scratch_minutes, "test_cycles": test_cycles,
                "test_every": test_every, "update_every": update_every, "seed": seed,
                "random_samples": ab.random_samples}  # fmt: skip
    return Figure3Result(
        after_random=ab.after_random, after_figure8=ab.after_figure8,
        figure8_learning=ab.figure8_learning, from_scratch=c, scratch_tests=scratch_tests,
        scratch_test_times=test_times, settings=settings, plane_normal=_plane_normal(path),
        rfs={**ab.rfs, "from_scratch": scratch.n_receptive_fields},
        timings={**ab.timings, "from_scratch": c.seconds},
    )  # fmt: skip


def _check_divides_a_minute(test_every: float) -> None:
    if not test_every > 0 or abs(60.0 / test_every - round(60.0 / test_every)) > 1e-9:
        raise ValueError(f"test_every: must divide 60 s, got {test_every!r}")


def _plane_normal(path: Any) -> np.ndarray | None:
    """Unit normal of a :class:`Figure8Task`'s plane (None for other paths)."""
    if not isinstance(path, Figure8Task):
        return None
    n = np.cross(np.asarray(path.horizontal, float), np.asarray(path.vertical, float))
    return n / np.linalg.norm(n)


def learn_from_scratch(
    kinematics: ArmKinematics,
    learner: InverseModel,
    path: Figure8Task,
    *,
    theta0: Any,
    minutes: float,
    test_every: float = 60.0,
    test_seconds: float,
    update_every: int = 4,
    exploration: Exploration | None = None,
    dt: float = 0.01,
    gain: float = 10.0,
) -> tuple[list[TrackingRun], list[TrackingRun], list[float]]:
    """Case (c) of Figure 3: learn on line while tracking ``path``, with periodic tests.

    Learning runs in segments of ``test_every`` s (with ``exploration``), each followed by
    a ``test_seconds`` test (learning and exploration off) from where the learning left
    the arm; learning then resumes from the end of its own segment.

    Returns
    -------
    segments : list of TrackingRun
        The learning segments, in order.
    tests : list of TrackingRun
    test_times : list of float
        Learning time (s) before each test.
    """
    segments: list[TrackingRun] = []
    tests: list[TrackingRun] = []
    test_times: list[float] = []
    theta_k, t_k = as_float_array("theta0", theta0, ndim=1), 0.0
    total = 60.0 * minutes
    while t_k < total - 1e-9:
        seg = track(
            kinematics,
            learner,
            path,
            theta0=theta_k,
            t0=t_k,
            duration=min(test_every, total - t_k),
            dt=dt,
            gain=gain,
            learn=True,
            update_every=update_every,
            exploration=exploration,
        )
        segments.append(seg)
        theta_k, t_k = seg.theta[-1], float(seg.t[-1])
        test_times.append(t_k)
        tests.append(track(kinematics, learner, path, theta0=theta_k, t0=t_k,
                           duration=test_seconds, dt=dt, gain=gain))  # fmt: skip
    return segments, tests, test_times
