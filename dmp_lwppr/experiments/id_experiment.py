"""The set-up of one inverse dynamics experiment (paper section 3.1, Figure 2).

An :class:`Experiment` holds a model, the drifting training and the fixed test
trajectories, the PD gains and the learner's input and output scales:

    K_p = M_jj(q_0) (2 pi f_gain)^2,   K_d = 2 M_jj(q_0) (2 pi f_gain)   (critically damped)
    input_scale_i  = max(n_std std_i(desired), n_std std_i(PD-only probe), floor_i)
    output_scale_j = max(2 std_j(tau applied in the PD-only probe), 1 Nm)
    r_i = clip((n_std std_i(desired training trajectory) / input_scale_i)^2, floor, 1)

(``r_i``, :meth:`Experiment.task_excitation`, gives a task-derived initial metric
``init_D = a r_i``). Its baselines are the feedforward models ``pd_only``,
``exact_model`` (``mj_inverse`` of the simulated model), ``rigid_body_wrong`` (masses and
inertias scaled) and ``identified_rigid_body`` (least squares on the measured training
data, :mod:`dmp_lwppr.sim.identification`). The humanoid's two set-ups are in
:mod:`dmp_lwppr.experiments.id_presets`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import mujoco
import numpy as np

from dmp_lwppr._validation import as_float_array
from dmp_lwppr.experiments.id_curve import LearningCurve, learning_curve
from dmp_lwppr.experiments.id_learner import OnlineInverseDynamics
from dmp_lwppr.experiments.id_loop import TrackingResult, run_tracking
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
from dmp_lwppr.sim.identification import (
    Identification,
    IdentifiedFeedforward,
    RigidBodyRegressor,
    identify,
)
from dmp_lwppr.sim.model import ActuatedJoints, actuated_joints, chain_dofs

__all__ = [
    "Experiment",
    "IdentifiedModel",
    "expected_input_scale",
    "make_experiment",
    "experiment_from_trajectories",
]


class IdentifiedModel(IdentifiedFeedforward):
    """The identified rigid-body feedforward, with its :class:`Identification`.

    Parameters
    ----------
    regressor : RigidBodyRegressor
    identification : Identification
        Its parameters ``phi`` are the model's.
    """

    def __init__(self, regressor: RigidBodyRegressor, identification: Identification) -> None:
        super().__init__(regressor, identification.phi)
        self.identification = identification


@dataclass
class Experiment:
    """Everything one run of the paper's Figure 2 protocol needs.

    Attributes
    ----------
    model : mujoco.MjModel
    train_task, test_task : Figure8Task or WholeBodyTask
        The drifting training pattern and the fixed test pattern (same movement, no drift).
    train, test : DesiredTrajectory
    gains : PDGains
    input_scale : ndarray, shape (3 n,)
        Expected range of every learner input (:func:`expected_input_scale`).
    output_scale : ndarray, shape (n,)
        Expected range of every torque (Nm): twice the standard deviation of the torques
        applied during the PD-only probe run, at least 1 Nm.
    q_home : ndarray, shape (nq,)
    metric : {"cartesian", "joint"}
        The test score (:meth:`TrackingResult.score`): the hand's Cartesian RMS (m) for
        the figure-8, the joint-space RMS over all joints (rad) for the whole-body task.
    rms_from : float
        Start of the RMS window of every test (s).
    """

    model: mujoco.MjModel
    train_task: Figure8Task | WholeBodyTask
    test_task: Figure8Task | WholeBodyTask
    train: DesiredTrajectory
    test: DesiredTrajectory
    gains: PDGains
    input_scale: np.ndarray
    output_scale: np.ndarray
    q_home: np.ndarray
    metric: str = "cartesian"
    rms_from: float = 0.5

    def task_excitation(self, n_std: float = 2.0, floor: float = 1e-4) -> np.ndarray:
        """How much the task itself moves each input, relative to its scale, shape (3 n,).

        ``r_i = min(1, (n_std std_i(desired training trajectory) / input_scale_i)^2)``,
        at least ``floor``: 1 for an input the task moves over its whole expected range,
        near 0 for one that only varies by tracking errors and reactions (its scale is
        set by the PD probe run or the floor of :func:`expected_input_scale`). Used as a
        data-derived diagonal of the initial metric (``init_D={"task": a}``).
        """
        X = np.hstack([self.train.q, self.train.qd, self.train.qdd])
        r = (n_std * X.std(axis=0) / self.input_scale) ** 2
        return np.clip(r, floor, 1.0)

    def score(self, result: TrackingResult) -> float:
        """The experiment's test score of ``result`` (:attr:`metric` over ``t >= rms_from``)."""
        return result.score(self.metric, self.rms_from)

    @property
    def joints(self) -> ActuatedJoints:
        """The actuated joints (learner inputs and outputs, in this order)."""
        return actuated_joints(self.model)

    def hand_chain(self) -> np.ndarray:
        """Indices (into :attr:`joints`) of the joints between the hand site and the world.

        These are the joints whose torques decide where the hand goes (for the humanoid:
        the 3 torso and 7 right-arm joints).
        """
        chain = set(chain_dofs(self.model, self.model.site_bodyid[self.train.site]).tolist())
        return np.array([i for i, d in enumerate(self.joints.dof_ids) if d in chain])

    def baselines(
        self, wrong_factor: float = 1.2, training: list[TrackingResult] | None = None
    ) -> dict[str, Feedforward]:
        """``pd_only``, ``exact_model`` and ``rigid_body_wrong`` feedforward models.

        With ``training`` (measured runs, e.g. :attr:`LearningCurve.training`), also
        ``identified_rigid_body`` (:meth:`identified_model`).
        """
        out: dict[str, Feedforward] = {
            "pd_only": NoFeedforward(self.joints.n),
            "exact_model": MjInverseFeedforward(self.model, self.q_home),
            "rigid_body_wrong": MjInverseFeedforward(
                scaled_inertia_model(self.model, wrong_factor),
                self.q_home,
                name="rigid_body_wrong",
            ),
        }
        if training is not None:
            out["identified_rigid_body"] = self.identified_model(training)
        return out

    def identified_model(
        self, training: list[TrackingResult], *, stride: int = 5, **identify_kw: Any
    ) -> IdentifiedModel:
        """The rigid-body model identified by least squares from measured runs.

        :func:`dmp_lwppr.sim.identification.identify` on every ``stride``-th sample
        (default 5) of the concatenated ``training`` runs: measured ``q, qd, qdd`` and
        applied torque, the same data the learner is trained on.
        """
        if not training or int(stride) < 1:
            raise ValueError(f"training, stride: need runs and stride >= 1, got {stride!r}")
        reg = RigidBodyRegressor(self.model, self.q_home)
        cat = {k: np.concatenate([getattr(r, k)[:: int(stride)] for r in training])
               for k in ("q", "qd", "qdd", "tau")}  # fmt: skip
        ident = identify(reg, cat["q"], cat["qd"], cat["qdd"], cat["tau"], **identify_kw)
        return IdentifiedModel(reg, ident)

    def learning_curve(
        self,
        learner: OnlineInverseDynamics,
        checkpoints: tuple[float, ...] = (10.0, 20.0, 30.0, 60.0),
        progress: Callable[[float, float], object] | None = None,
    ) -> LearningCurve:
        """:func:`~dmp_lwppr.experiments.id_curve.learning_curve` on this experiment."""
        return learning_curve(
            self.model,
            train=self.train,
            test=self.test,
            gains=self.gains,
            learner=learner,
            checkpoints=checkpoints,
            progress=progress,
            metric=self.metric,
            rms_from=self.rms_from,
        )

    def _joints_of(self, name: str, v: Any) -> Any:
        """``"all"`` / None -> None, ``"chain"`` -> :meth:`hand_chain`, indices as given."""
        if v is None or (isinstance(v, str) and v == "all"):
            return None
        if isinstance(v, str):
            if v != "chain":
                raise ValueError(f"{name}: expected 'all', 'chain' or indices, got {v!r}")
            return self.hand_chain()
        return v

    def _per_input_init_D(self, init_D: dict[str, float], ins: Any) -> np.ndarray:
        """The diagonal initial metric of a dict ``init_D`` over the inputs ``ins``."""
        n = self.joints.n
        if set(init_D) == {"task"}:
            cols = np.arange(3 * n)
            if ins is not None:
                j = np.unique(np.asarray(ins, dtype=int))
                cols = np.concatenate([j, j + n, j + 2 * n])
            return float(init_D["task"]) * self.task_excitation()[cols]
        if set(init_D) != {"chain", "other"}:
            raise ValueError(
                f"init_D: a dict needs keys 'chain' and 'other' (or only 'task'), got {init_D!r}"
            )
        on_chain = np.zeros(n, dtype=bool)
        on_chain[self.hand_chain()] = True
        sel = on_chain if ins is None else on_chain[np.unique(np.asarray(ins, dtype=int))]
        per_joint = np.where(sel, float(init_D["chain"]), float(init_D["other"]))
        return np.tile(per_joint, 3)

    def make_learner(
        self, *, outputs: Any | None = None, inputs: Any | None = None, **regressor_params: Any
    ) -> OnlineInverseDynamics:
        """A fresh :class:`OnlineInverseDynamics` (default: all joints in and out).

        ``outputs`` / ``inputs``: joint indices, ``"all"`` (or None) or ``"chain"``
        (:meth:`hand_chain`); further keywords are LWPPR parameters, on top of
        :attr:`OnlineInverseDynamics.DEFAULT_REGRESSOR_PARAMS`. ``init_D`` may also be a
        dict ``{"chain": a, "other": b}``: a diagonal initial metric with ``a`` on the
        inputs (q, qd, qdd) of the hand-chain joints and ``b`` on all others; or
        ``{"task": a}``: ``a`` times :meth:`task_excitation` per input (no input named).
        """
        ins = self._joints_of("inputs", inputs)
        init_D = regressor_params.get("init_D")
        if isinstance(init_D, dict):
            regressor_params = dict(regressor_params, init_D=self._per_input_init_D(init_D, ins))
        return OnlineInverseDynamics(
            self.joints.n,
            input_scale=self.input_scale,
            output_scale=self.output_scale,
            outputs=self._joints_of("outputs", outputs),
            inputs=ins,
            regressor_params=regressor_params or None,
        )


def expected_input_scale(
    trajectory: DesiredTrajectory,
    measured: TrackingResult | None = None,
    *,
    n_std: float = 2.0,
    floor: tuple[float, float, float] = (0.05, 0.5, 5.0),
) -> np.ndarray:
    """Expected range of each learner input ``[q, qd, qdd]``, shape (3 n,).

    ``scale_i = max(n_std * std_i(desired), n_std * std_i(measured), floor)``: the
    spread of the desired training trajectory and, if given, of a run of the robot
    on it (e.g. the first seconds under the PD controller alone, before any learning:
    joints the task does not move still move by their tracking errors and by the
    reactions of the moving arm, most of all light, low-gain joints such as the
    forearm rotation). The floors (rad, rad/s, rad/s^2) keep joints that do not move at
    all from being blown up.
    """
    X = np.hstack([trajectory.q, trajectory.qd, trajectory.qdd])
    n = trajectory.q.shape[1]
    scale = np.maximum(n_std * X.std(axis=0), np.repeat(np.asarray(floor, dtype=float), n))
    if measured is not None:
        Xm = np.hstack([measured.q, measured.qd, measured.qdd])
        scale = np.maximum(scale, n_std * Xm.std(axis=0))
    return scale


def make_experiment(
    model: mujoco.MjModel,
    test_task: Figure8Task,
    *,
    site: str | int,
    q_home: Any,
    ik_joints: list[str] | tuple[str, ...] | None = None,
    drift: float = 0.08,
    speed_drift: float = 0.25,
    seed: int = 0,
    train_seconds: float = 60.0,
    test_seconds: float = 2.5,
    control_dt: float = 0.002,
    gain_hz: float = 4.0,
    scale_probe_seconds: float = 5.0,
) -> Experiment:
    """Build the training and test trajectories, the gains and the input scales.

    The training pattern is ``test_task`` with centre drift ``drift`` (m) and speed
    drift ``speed_drift`` (seeded by ``seed``); the test pattern is ``test_task``
    itself. Gains and scales: :func:`experiment_from_trajectories`.
    """
    train_task = replace(test_task, drift=drift, speed_drift=speed_drift, seed=seed)
    q_home = as_float_array("q_home", q_home, ndim=1)
    joints = list(ik_joints) if ik_joints else None
    train, test = (
        DesiredTrajectory.from_task(
            model, task, site=site, q_home=q_home, ik_joints=joints, duration=sec, dt=control_dt
        )
        for task, sec in ((train_task, train_seconds), (test_task, test_seconds))
    )
    return experiment_from_trajectories(
        model,
        (train_task, test_task),
        (train, test),
        q_home=q_home,
        gain_hz=gain_hz,
        scale_probe_seconds=scale_probe_seconds,
    )


def experiment_from_trajectories(
    model: mujoco.MjModel,
    tasks: tuple[Figure8Task | WholeBodyTask, Figure8Task | WholeBodyTask],
    trajectories: tuple[DesiredTrajectory, DesiredTrajectory],
    *,
    q_home: np.ndarray,
    gain_hz: float,
    scale_probe_seconds: float,
    metric: str = "cartesian",
) -> Experiment:
    """The :class:`Experiment` of (training, test) tasks and their trajectories.

    The PD gains (:func:`~dmp_lwppr.sim.control.pd_gains`, ``gain_hz``) are evaluated at
    the start of the test trajectory. The input and output scales
    (:func:`expected_input_scale`) come from the training trajectory and its first
    ``scale_probe_seconds`` tracked by the PD controller alone (what the robot sees
    before it has learned anything).
    """
    (train_task, test_task), (train, test) = tasks, trajectories
    gains = pd_gains(model, test.q_full0, frequency_hz=gain_hz)
    probe = run_tracking(
        model,
        train,
        controller=NoFeedforward(actuated_joints(model).n),
        gains=gains,
        seconds=min(scale_probe_seconds, train.t[-1]),
    )
    return Experiment(
        model=model,
        train_task=train_task,
        test_task=test_task,
        train=train,
        test=test,
        gains=gains,
        input_scale=expected_input_scale(train, probe),
        output_scale=np.maximum(2.0 * probe.tau.std(axis=0), 1.0),
        q_home=q_home,
        metric=metric,
    )
