"""Goal from the task: choose a primitive's goal so the racket meets an incoming ball.

Position only, goals only, a drag-free ball: the racket centre reaches a point at the
demonstrated contact time. :mod:`dmp_lwppr.tennis.aim` is the aiming planner (goals and starts,
timing, speed, face orientation and velocity, so that a ball from the machine lands on a
target); this module stays for the simple case and ``demos/02_new_targets.py``.

The movement system of ``docs/formulation.md`` is linear in ``g`` per joint lane (section
3: the rollout of a ``proportional`` joint is ``y0 + (g - y0) / (g_d - y0) (y_d(t) - y0)``; a
``fixed`` joint's transformation system is linear in ``g`` too, its canonical part does not
depend on ``g``). Every joint's position at any time is therefore affine in its own goal:

    q_j(t; g_j) = a_j(t) + b_j(t) (g_j - g0_j),

with ``a = `` the rollout at the default goal ``g0`` and ``b`` from one more rollout with
the selected goals shifted by ``delta`` (two rollouts in all). At the contact time
``t_c = t_c,demo / speed`` the racket centre is ``p(g) = FK(q(t_c; g))`` and the goal
solver is

    min_g  || p(g) - p_ball ||^2 + lambda^2 sum_j (w_j (g_j - g0_j))^2
    s.t.   q_j(t; g_j) within the joint range for every t (an interval of g_j, exact),

with ``scipy.optimize.least_squares`` (trust-region reflective, bounds), over the goals of
a few joints (default trunk yaw and flexion, shoulder flexion and abduction, elbow), where
``w_j = rms_t b_j(t)`` makes the regulariser measure how much the whole movement changes
(rad) rather than the goal itself. The solution is checked with a real rollout at the
planned goal (and re-linearised once if the primitive is not exactly affine). The ball is
then launched so that it passes the target at ``t_c`` (:func:`dmp_lwppr.sim.humanoid.launch_ball`).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import mujoco
import numpy as np
from scipy.optimize import least_squares

from dmp_lwppr._validation import as_float_array, positive
from dmp_lwppr.primitive.trajectory import Trajectory
from dmp_lwppr.sim import humanoid as sim
from dmp_lwppr.sim import model as sim_model
from dmp_lwppr.sim.configuration import Configuration
from dmp_lwppr.tennis.goals import check_goal, check_joints, goal_intervals, state_at

#: Joints whose goals the solver adjusts by default: the trunk (yaw, flexion, lateral
#: bend), the shoulder (flexion, abduction, rotation) and the elbow (why seven:
#: docs/decisions.md, "Tennis").
GOAL_JOINTS: tuple[str, ...] = (
    "torso_rot",
    "torso_flex",
    "torso_bend",
    "r_shoulder_flex",
    "r_shoulder_abd",
    "r_shoulder_rot",
    "r_elbow",
)


class PrimitiveLike(Protocol):
    """What the planner needs of a :class:`dmp_lwppr.primitive.dmp.Primitive`."""

    joint_names: Sequence[str]
    goal: np.ndarray

    def rollout(self, goal: Any = None, start: Any = None, speed: float = 1.0,
                duration: float | None = None, dt: float | None = None) -> Trajectory: ...  # fmt: skip


@dataclass
class ForehandPlan:
    """A planned forehand: the goal, the predicted contact and the ball launch.

    Attributes
    ----------
    goal : ndarray, shape (J,)
        Goal of every primitive joint (rad), in ``primitive.joint_names`` order.
    speed : float
        Speed factor of the rollout.
    contact_time : float
        Planned contact time in the rollout (s) = demonstration contact time / speed.
    target : ndarray, shape (3,)
        The ball position to hit (m, world).
    racket_at_contact : ndarray, shape (3,)
        Racket centre at ``contact_time`` in the rollout at ``goal`` (forward kinematics).
    miss : float
        ``|racket_at_contact - target|`` (m), kinematic.
    adjusted_joints : tuple of str
        Joints whose goal was solved for.
    goal_change : ndarray, shape (len(adjusted_joints),)
        ``goal - default goal`` of those joints (rad).
    trajectory : Trajectory
        The rollout at ``goal``.
    launch : dmp_lwppr.sim.humanoid.BallLaunch
        Initial ball state so that the ball passes ``target`` at ``contact_time``.
    """

    goal: np.ndarray
    speed: float
    contact_time: float
    target: np.ndarray
    racket_at_contact: np.ndarray
    miss: float
    adjusted_joints: tuple[str, ...]
    goal_change: np.ndarray
    trajectory: Trajectory
    launch: sim.BallLaunch


@dataclass
class _Linearised:
    """The goal problem linearised around the base goal ``g0`` at the contact time.

    ``sel`` (K,) indexes the adjusted joints in the primitive; ``q_c0`` (J,) the joints
    at ``t_c`` in the rollout at ``g0``; ``b_c`` (K,) ``d q_sel(t_c) / d g_sel``; ``weight``
    (K,) ``rms_t b_j(t)`` (+ 1e-3); ``glo``, ``ghi`` (K,) the bounds of ``dg`` (rad).
    """

    sel: np.ndarray
    g0: np.ndarray
    q_c0: np.ndarray
    b_c: np.ndarray
    weight: np.ndarray
    glo: np.ndarray
    ghi: np.ndarray


def _checked_args(
    model: mujoco.MjModel,
    primitive: PrimitiveLike,
    target: Sequence[float] | np.ndarray,
    speed: float,
    joints: Sequence[str],
    on_unreachable: str,
) -> tuple[tuple[str, ...], np.ndarray, float, np.ndarray]:
    """The checked arguments of :func:`plan_forehand`: (names, target, speed, sel)."""
    names = tuple(primitive.joint_names)
    check_joints(model, names)
    target = as_float_array("target", target, ndim=1)
    if target.shape != (3,):
        raise ValueError(f"target: expected shape (3,), got {target.shape}")
    speed = positive("speed", speed)
    if on_unreachable not in ("raise", "warn"):
        raise ValueError(f"on_unreachable: {on_unreachable!r}, expected 'raise' or 'warn'")
    unknown = [j for j in joints if j not in names]
    if unknown:
        raise ValueError(f"joints: not joints of the primitive: {', '.join(unknown)}")
    if len(joints) == 0:
        raise ValueError("joints: at least one joint goal must be adjustable")
    return names, target, speed, np.array([names.index(j) for j in joints])


def _base_goal(
    model: mujoco.MjModel,
    names: tuple[str, ...],
    goal: np.ndarray,
    base_goal: Mapping[str, float] | Sequence[float] | np.ndarray | None,
) -> np.ndarray:
    """The goal to start from: ``goal`` with the joints ``base_goal`` names replaced (a
    dict), or ``base_goal`` itself (an array), checked against the joint ranges."""
    g0 = np.asarray(goal, dtype=float).copy()
    if isinstance(base_goal, Mapping):
        check_joints(model, list(base_goal))
        check_goal(model, list(base_goal), base_goal)
        for name, value in base_goal.items():
            if name not in names:
                raise ValueError(f"base_goal: {name!r} is not a joint of the primitive")
            g0[names.index(name)] = float(value)
    elif base_goal is not None:
        g0 = as_float_array("base_goal", base_goal, ndim=1)
        if g0.shape != (len(names),):
            raise ValueError(f"base_goal: expected shape ({len(names)},), got {g0.shape}")
        check_goal(model, names, g0)
    return g0


def _linearise(
    primitive: PrimitiveLike, g0: np.ndarray, sel: np.ndarray, *, model: mujoco.MjModel,
    speed: float, dt: float | None, delta: float, t_c: float,
) -> _Linearised:  # fmt: skip
    """Two rollouts (at ``g0``, and with the selected goals shifted by ``delta``) give
    ``q_j(t; g_j) = a_j(t) + b_j(t) (g_j - g0_j)`` and the exact goal intervals."""
    rng = sim_model.joint_ranges(model, tuple(primitive.joint_names))
    lo, hi = rng[sel, 0], rng[sel, 1]
    traj0 = primitive.rollout(goal=g0, speed=speed, dt=dt)
    g1 = g0.copy()
    g1[sel] += delta
    traj1 = primitive.rollout(goal=g1, speed=speed, dt=dt)
    a_t = traj0.y[:, sel]
    b_t = (traj1.y[:, sel] - a_t) / delta
    q_c0 = state_at(traj0, t_c)
    b_c = (state_at(traj1, t_c) - q_c0)[sel] / delta
    weight = np.sqrt(np.mean(b_t**2, axis=0)) + 1e-3
    iv = goal_intervals(a_t, b_t, lo, hi)
    glo = np.maximum(iv[:, 0], lo - g0[sel])
    ghi = np.minimum(iv[:, 1], hi - g0[sel])
    empty = glo > ghi
    if np.any(empty):
        # no goal keeps the whole movement inside the range: keep the goal itself inside
        glo[empty], ghi[empty] = (lo - g0[sel])[empty], (hi - g0[sel])[empty]
    glo = np.minimum(glo, 0.0)
    ghi = np.maximum(ghi, 0.0)
    return _Linearised(sel=sel, g0=g0, q_c0=q_c0, b_c=b_c, weight=weight, glo=glo, ghi=ghi)


class _RacketAtContact:
    """The racket centre at the contact time as a function of the goal offsets ``dg``.

    ``q(dg) = base_q + b_c dg`` on the adjusted joints (the linearisation), the other
    model joints at ``qpos0``; forward kinematics by a
    :class:`~dmp_lwppr.sim.configuration.Configuration`.
    """

    def __init__(
        self, model: mujoco.MjModel, names: tuple[str, ...], lin: _Linearised,
        target: np.ndarray, regularization: float,
    ) -> None:  # fmt: skip
        self.cfg = Configuration(model)
        self.qpos0 = np.asarray(model.qpos0, dtype=float).copy()
        self.qidx = sim_model.joint_qpos_indices(model, names)
        self.dofs = sim_model.joint_dof_indices(model, [names[i] for i in lin.sel])
        self.site = sim_model.site_id(model, sim.RACKET_SITE)
        self.lin, self.target = lin, target
        self.base_q = lin.q_c0.copy()
        self.reg = regularization * lin.weight

    def at(self, q: np.ndarray) -> np.ndarray:
        """Racket centre (m, world), shape (3,), with the primitive's joints at ``q``."""
        qpos = self.qpos0.copy()
        qpos[self.qidx] = q
        self.cfg.update(qpos)
        return self.cfg.site_position(self.site)

    def predicted_q(self, dg: np.ndarray) -> np.ndarray:
        """Primitive joints at the contact time, linearised, shape (J,)."""
        q = self.base_q.copy()
        q[self.lin.sel] += self.lin.b_c * dg
        return q

    def position(self, dg: np.ndarray) -> np.ndarray:
        return self.at(self.predicted_q(dg))

    def residual(self, dg: np.ndarray) -> np.ndarray:
        return np.concatenate([self.position(dg) - self.target, self.reg * dg])

    def jacobian(self, dg: np.ndarray) -> np.ndarray:
        # d p / d g_j = J_site[:, dof_j] b_j(t_c)  (at the contact configuration)
        self.position(dg)
        jac = self.cfg.site_jacobian(self.site, self.dofs)
        return np.vstack([jac * self.lin.b_c, np.diag(self.reg)])

    def solve(self, start: np.ndarray) -> np.ndarray:
        """``scipy.optimize.least_squares`` (trust-region reflective, bounds) from ``start``."""
        lin = self.lin
        sol = least_squares(self.residual, start, jac=self.jacobian, bounds=(lin.glo, lin.ghi),
                            method="trf", x_scale=1.0 / lin.weight, xtol=1e-9, ftol=1e-12,
                            gtol=1e-10, max_nfev=300)  # fmt: skip
        return np.asarray(sol.x)


def _solve_goals(fk: _RacketAtContact, *, tolerance: float, n_restarts: int) -> np.ndarray:
    """Goal offsets from the base goal; restarts over the goal box (fixed seed) when the
    first solve ends farther than half the tolerance (a local minimum at the bounds)."""
    lin = fk.lin
    dg = fk.solve(np.zeros(len(lin.sel)))
    if np.linalg.norm(fk.position(dg) - fk.target) > 0.5 * tolerance:
        starts = np.random.default_rng(0).uniform(
            lin.glo, lin.ghi, size=(n_restarts, len(lin.sel))
        )
        for x0 in starts:
            cand = fk.solve(x0)
            if np.sum(fk.residual(cand) ** 2) < np.sum(fk.residual(dg) ** 2):
                dg = cand
    return dg


def _check_on_rollout(
    primitive: PrimitiveLike, fk: _RacketAtContact, dg: np.ndarray, *, speed: float,
    dt: float | None, t_c: float,
) -> tuple[np.ndarray, Trajectory, np.ndarray, np.ndarray]:  # fmt: skip
    """Roll out at the planned goal; re-linearise there and solve again (at most twice)
    while the real contact posture differs from the linear prediction by 1e-6 rad.

    Returns (goal (J,), trajectory, joints at contact (J,), dg).
    """
    lin = fk.lin
    for it in range(3):
        goal = lin.g0.copy()
        goal[lin.sel] += dg
        traj = primitive.rollout(goal=goal, speed=speed, dt=dt)
        q_c = state_at(traj, t_c)
        if np.max(np.abs(q_c - fk.predicted_q(dg))) < 1e-6 or it == 2:
            break
        fk.base_q = q_c.copy()
        fk.base_q[lin.sel] -= lin.b_c * dg
        dg = fk.solve(dg)
    return goal, traj, q_c, dg


def _unreachable(
    fk: _RacketAtContact, joints: Sequence[str], dg: np.ndarray, miss: float, t_c: float,
    tolerance: float, on_unreachable: str,
) -> None:  # fmt: skip
    """Raise (or warn) that the target is out of reach, naming the goals at a limit."""
    lin, target = fk.lin, fk.target
    at_limit = [j for j, x, a, b in zip(joints, dg, lin.glo, lin.ghi, strict=True)
                if np.isclose(x, a, atol=1e-6) or np.isclose(x, b, atol=1e-6)]  # fmt: skip
    msg = (
        f"target: ({target[0]:.3f}, {target[1]:.3f}, {target[2]:.3f}) m is out of reach: "
        f"the racket centre gets within {miss:.3f} m of it at t = {t_c:.3f} s "
        f"(tolerance {tolerance:.3f} m)"
        + (f"; goals at a range limit: {', '.join(at_limit)}" if at_limit else "")
    )
    if on_unreachable == "raise":
        raise ValueError(msg)
    warnings.warn(msg, stacklevel=3)


def plan_forehand(
    primitive: PrimitiveLike, target: Sequence[float] | np.ndarray, *, contact_time: float,
    speed: float = 1.0, joints: Sequence[str] = GOAL_JOINTS, model: mujoco.MjModel | None = None,
    regularization: float = 0.02, tolerance: float = 0.02, on_unreachable: str = "raise",
    dt: float | None = None, delta: float = 0.05, n_restarts: int = 8,
    launch: Mapping[str, Any] | None = None,
    base_goal: Mapping[str, float] | Sequence[float] | np.ndarray | None = None,
) -> ForehandPlan:  # fmt: skip
    """Choose the goals of ``joints`` so that the racket centre reaches ``target`` at contact.

    Parameters
    ----------
    primitive : Primitive
        Fitted; its joints are humanoid joints (the others stay at ``qpos0``).
    target : array_like, shape (3,)
        Ball position at contact (m, world frame).
    contact_time : float
        Contact time of the demonstration (s, speed 1; the teacher's ``contact_time``).
    speed : float
        Speed factor of the rollout (> 0); contact happens at ``contact_time / speed``.
    joints : sequence of str
        Joints whose goals are solved for (default :data:`GOAL_JOINTS`).
    model : mujoco.MjModel, optional
        Default :func:`dmp_lwppr.sim.humanoid.load_humanoid`.
    regularization : float
        ``lambda``: metres of racket error worth one radian (RMS) of movement change.
    tolerance : float
        Largest acceptable kinematic miss (m).
    on_unreachable : {"raise", "warn"}
        What to do when the target cannot be reached within ``tolerance``.
    dt : float, optional
        Rollout step (s), passed to ``primitive.rollout``.
    delta : float
        Goal shift (rad) of the second rollout that measures ``b``.
    n_restarts : int
        Extra starts (spread over the goal box, fixed seed) when the first solve ends
        farther than half the tolerance.
    launch : dict, optional
        Keyword arguments for :func:`dmp_lwppr.sim.humanoid.launch_ball`.
    base_goal : array_like shape (J,) or dict name -> rad, optional
        The goal to start from and regularise towards (default ``primitive.goal``); a
        dict changes only the joints it names. Checked against the joint ranges.

    Returns
    -------
    ForehandPlan

    Raises
    ------
    ValueError
        If a primitive joint is not in the model, ``joints`` are not primitive joints,
        ``target`` is not a finite 3-vector, ``speed``, ``tolerance`` or ``delta`` is not
        a positive number, the contact time is outside the rollout, or
        (``on_unreachable="raise"``) the target is out of reach: the message says how far
        the racket stays and which joints are at a limit.
    """
    model = sim.load_humanoid() if model is None else model
    names, target, speed, sel = _checked_args(model, primitive, target, speed, joints,
                                              on_unreachable)  # fmt: skip
    tolerance, delta = positive("tolerance", tolerance), positive("delta", delta)
    regularization = positive("regularization", regularization, allow_zero=True)
    t_c = float(contact_time) / speed
    g0 = _base_goal(model, names, primitive.goal, base_goal)
    lin = _linearise(primitive, g0, sel, model=model, speed=speed, dt=dt, delta=delta, t_c=t_c)
    fk = _RacketAtContact(model, names, lin, target, regularization)
    dg = _solve_goals(fk, tolerance=tolerance, n_restarts=n_restarts)
    goal, traj, q_c, dg = _check_on_rollout(primitive, fk, dg, speed=speed, dt=dt, t_c=t_c)
    p_c = fk.at(q_c)
    miss = float(np.linalg.norm(p_c - target))
    if miss > tolerance:
        _unreachable(fk, joints, dg, miss, t_c, tolerance, on_unreachable)
    check_goal(model, names, goal)
    kw = dict(launch or {})
    kw.setdefault("timestep", float(model.opt.timestep))
    return ForehandPlan(
        goal=goal, speed=speed, contact_time=t_c, target=target, racket_at_contact=p_c,
        miss=miss, adjusted_joints=tuple(joints), goal_change=dg, trajectory=traj,
        launch=sim.launch_ball(target, t_c, **kw),
    )  # fmt: skip
