"""The aiming planner: a forehand that sends an incoming ball over the net to a target.

Given a fitted primitive, an incoming ball (its MuJoCo flight, :mod:`dmp_lwppr.tennis.machine`)
and a landing target in the opponent's singles court, :func:`plan_return` chooses

- the goal ``g`` and the start ``y0`` of the aimed joints (default the ten trunk and
  right-arm joints, :data:`AIM_JOINTS`; the player prepares in a shifted posture),
- the phase of the swing at contact ``t_p = t_c + delta`` (speed-1 clock),
- the speed factor ``kappa`` and the ball's time at contact ``tau``,
- the spot on the face where the ball is met (within 3 cm of the centre, both ways),

so that the ball touches the string bed at that spot at ``t_p`` with the racket's
velocity and face orientation that send it to the target.

**Affine swing.** The primitive's rollout is affine in its goal and start, joint by
joint (``docs/formulation.md`` section 3; exact to rounding for
:class:`~dmp_lwppr.primitive.dmp.Primitive`), and time-scales exactly with the speed factor, so three rollouts at speed 1
give every candidate's joint angles and velocities:

    q_j(t) = a_j(t) + B_j(t) dg_j + C_j(t) dy0_j,      qd at speed kappa = kappa dq/dt,

with ``a`` the rollout at the default goal and start, ``B``, ``C`` from rollouts with all
goals / all starts shifted by ``delta`` (:class:`~dmp_lwppr.tennis.affine.AffineSwing`).

**Outgoing ball.** A restitution model of the string-bed impact (:class:`Restitution`):
with the string-bed normal ``n``, the racket-centre velocity ``v_r`` and the ball velocity
``v_b`` before the impact, ``u = v_b - v_r``, ``u_n = (u . n) n``, ``u_t = u - u_n``,

    v_out = v_r - e u_n + alpha u_t,

``e`` the apparent coefficient of restitution along the normal (racket recoil included)
and ``alpha`` the tangential retention, calibrated by linear least squares on MuJoCo's
contacts (:mod:`dmp_lwppr.tennis.restitution`; command in docs/decisions.md). The landing
point follows from the drag flight (:func:`dmp_lwppr.tennis.ball.predict_flight`).

**Solve.** ``scipy.optimize.least_squares`` (trust region reflective, finite
differences, bounds) on the residuals

    (b(tau) - (p_r + A s + r n)) / 5 mm            ball on the face at spot s at t_p
                                                   (A: the face's in-plane axes)
    (landing - target) / 0.3 m                     aim
    max(0, 0.25 m - net margin) / 0.01 m           over the net with room (stiff: a ball
                                                   that grazes the cord in the plan can
                                                   clip the net box in MuJoCo)
    max_t max(0, q_j(t) - (hi_j - 3 deg)) / 0.01 rad   (and the lower bound), per joint:
                                                   the whole swing inside the ranges
    max(0, 0.4 - rho_j, rho_j - 1.5) / 0.02        amplitude ratio rho_j = (g - y0) /
                                                   (g_d - y0_d) of proportional joints
    max(0, 21 m/s - |v_r|) / 0.2 m/s               a club player's racket speed
    regularisers: dg, dy0 (per 0.5 rad), delta (per 20 ms), kappa - 1 (per 0.2),
                  tau - tau_0 (per 50 ms), s (per 2 cm)

with a restart from two spread starting points when the first solve ends with the ball
off the face or the landing off target.

**Rehearsal.** :func:`plan_and_rehearse` then lets MuJoCo predict the outcome: it
simulates the planned swing, moves the aim point by the landing error and plans again,
keeping the swing that lands closer (default two corrections).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from scipy.optimize import least_squares

from dmp_lwppr.sim import humanoid as sim
from dmp_lwppr.sim import model as sim_model
from dmp_lwppr.sim.configuration import Configuration
from dmp_lwppr.tennis import ball
from dmp_lwppr.tennis.affine import AffineSwing
from dmp_lwppr.tennis.restitution import (
    RESTITUTION,
    Restitution,
    calibrate_restitution,
    impact_sample,
)

__all__ = [
    "AIM_JOINTS", "AffineSwing", "AimPlan", "RESTITUTION", "Restitution",
    "calibrate_restitution", "impact_sample", "plan_and_rehearse", "plan_return",
]  # fmt: skip

#: Smallest racket-centre speed at contact the planner accepts (m/s): a club forehand.
MIN_RACKET_SPEED = 21.0
#: Allowed ``(g - y0) / (g_d - y0_d)`` of the aimed proportional joints: the rollout is
#: affine while the amplitude keeps its sign, and torques grow with it.
AMPLITUDE_RATIO = (0.4, 1.5)
#: Joints whose goal and start the planner adjusts: trunk then right arm.
AIM_JOINTS: tuple[str, ...] = sim.TORSO_JOINTS + sim.ARM_JOINTS


@dataclass
class AimPlan:
    """A planned return (see :func:`plan_return`).

    Attributes
    ----------
    goal, start : ndarray, shape (J,)
        Goal and start of every primitive joint (rad).
    speed : float
        Speed factor.
    phase : float
        Phase of the swing at contact (s, speed-1 clock).
    trajectory : Trajectory
        The rollout at ``goal``, ``start``, ``speed``.
    incoming : dmp_lwppr.tennis.ball.IncomingBall
        The ball, with the simulation's time 0 at the swing's start.
    contact_time : float
        Planned contact time (s, simulation clock).
    contact_point : ndarray, shape (3,)
        Ball centre at contact (m).
    racket_velocity, normal, exit_velocity : ndarray, shape (3,)
        Planned racket-centre velocity, string-bed normal, predicted ball exit velocity.
    landing, target : ndarray, shape (2,)
        Predicted landing point and the target (world x, y; m).
    net_margin : float
        Predicted height of the ball's bottom over the net cord (m).
    face_miss : float
        Planned distance of the ball centre from its spot on the face (m).
    solution : ndarray
        The solver's ``[dg, dy0, delta, kappa, dtau]``.
    problem : object
        The residuals' owner (``racket(phase, dg, ds, kappa)`` gives the planned racket
        state at any phase, for calibration).
    """

    goal: np.ndarray
    start: np.ndarray
    speed: float
    phase: float
    trajectory: Any
    incoming: ball.IncomingBall
    contact_time: float
    contact_point: np.ndarray
    racket_velocity: np.ndarray
    normal: np.ndarray
    exit_velocity: np.ndarray
    landing: np.ndarray
    target: np.ndarray
    net_margin: float
    face_miss: float
    solution: np.ndarray | None = None
    problem: Any = None


def _landing(pos: np.ndarray, vel: np.ndarray) -> tuple[np.ndarray, float]:
    """Predicted landing (x, y) and net margin of a ball leaving ``pos`` at ``vel``."""
    f = ball.predict_flight(pos, vel)
    out = ball.flight_outcome(f.t, f.pos)
    if out.landing is None:  # never reached the net: land where it comes down
        return f.pos[-1, :2].copy(), -1.0
    return out.landing, out.net_margin if np.isfinite(out.net_margin) else -1.0


class _Problem:
    """Residuals of :func:`plan_return` (module docstring) over
    ``x = [dg (n), ds (n), delta, kappa, dtau, spot (2)]``."""

    def __init__(
        self, swing: AffineSwing, model: mujoco.MjModel, flight: Any, tau0: float,
        contact_phase: float, target: np.ndarray, restitution: Restitution, n: int,
    ) -> None:  # fmt: skip
        self.swing, self.model, self.flight = swing, model, flight
        self.tau0, self.tc, self.target = tau0, contact_phase, target
        self.rest, self.n = restitution, n
        self.cfg = Configuration(model)
        self.qpos0 = np.asarray(model.qpos0, dtype=float).copy()
        self.qidx = sim_model.joint_qpos_indices(model, swing.base.joint_names)
        self.didx = sim_model.joint_dof_indices(model, swing.base.joint_names)
        self.site = sim_model.site_id(model, sim.RACKET_SITE)
        rng = sim_model.joint_ranges(model, [swing.base.joint_names[i] for i in swing.sel])
        margin = np.radians(3.0)
        self.lo, self.hi = rng[:, 0] + margin, rng[:, 1] - margin
        self.axes = np.zeros((3, 2))

    def racket(
        self, phase: float, dg: np.ndarray, ds: np.ndarray, kappa: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Racket centre (m), string-bed normal and centre velocity (m/s) at ``phase``;
        ``self.axes`` keeps the face's in-plane axes (across, along the handle)."""
        q, qd = self.swing.state(phase, dg, ds, kappa)
        qpos = self.qpos0.copy()
        qpos[self.qidx] = q
        self.cfg.update(qpos)
        p_r = self.cfg.site_position(self.site)
        frame = self.cfg.site_rotation(self.site)
        self.axes = frame[:, [0, 2]].copy()
        return p_r, frame[:, 1].copy(), self.cfg.site_jacobian(self.site, self.didx) @ qd

    def contact(self, x: np.ndarray) -> dict[str, Any]:
        n = self.n
        dg, ds, delta, kappa, dtau = x[:n], x[n : 2 * n], x[2 * n], x[2 * n + 1], x[2 * n + 2]
        spot = x[2 * n + 3 : 2 * n + 5]
        p_r, normal, v_r = self.racket(self.tc + delta, dg, ds, kappa)
        p_r = p_r + self.axes @ spot  # where on the face the ball is met
        if self.rest.delay:
            _, normal, v_r = self.racket(self.tc + delta + self.rest.delay * kappa, dg, ds, kappa)
        tau = self.tau0 + dtau
        b, v_b = self.flight.state_at(tau)
        v_out = self.rest.outgoing(v_b, v_r, normal)
        landing, margin = _landing(b, v_out)
        speed = float(np.linalg.norm(v_r))
        face = b - (p_r + ball.BALL_RADIUS * normal)
        return dict(p_r=p_r, normal=normal, v_r=v_r, b=b, v_b=v_b, v_out=v_out, landing=landing,
                    margin=margin, face=face, tau=tau, dg=dg, ds=ds, delta=delta, kappa=kappa,
                    speed=speed, spot=spot)  # fmt: skip

    def residual(self, x: np.ndarray) -> np.ndarray:
        c = self.contact(x)
        path = self.swing.path(c["dg"], c["ds"])
        over = np.concatenate([np.maximum(path - self.hi, 0.0).max(axis=0),
                               np.maximum(self.lo - path, 0.0).max(axis=0)])  # fmt: skip
        ratio = 1.0 + (c["dg"] - c["ds"]) / self.swing.amplitude  # nan: not proportional
        ratio = ratio[np.isfinite(ratio)]
        return np.concatenate([
            c["face"] / 0.005,
            np.maximum(AMPLITUDE_RATIO[0] - ratio, 0.0) / 0.02,
            np.maximum(ratio - AMPLITUDE_RATIO[1], 0.0) / 0.02,
            (c["landing"] - self.target) / 0.3,
            [max(0.0, 0.25 - c["margin"]) / 0.01],
            [max(0.0, MIN_RACKET_SPEED - c["speed"]) / 0.2],
            over / 0.01,
            np.concatenate([c["dg"], c["ds"]]) / 0.5,
            [c["delta"] / 0.02, (c["kappa"] - 1.0) / 0.2, (c["tau"] - self.tau0) / 0.05],
            c["spot"] / 0.02,
        ])  # fmt: skip


def plan_return(
    primitive: Any,
    feed: Any,
    target: Sequence[float] | np.ndarray,
    *,
    contact_time: float,
    model: mujoco.MjModel | None = None,
    joints: Sequence[str] = AIM_JOINTS,
    restitution: Restitution = RESTITUTION,
    speed_bounds: tuple[float, float] = (0.92, 1.06),
    swing: AffineSwing | None = None,
) -> AimPlan:
    """Plan the forehand that returns ``feed``'s ball to ``target`` (module docstring).

    Parameters
    ----------
    primitive : Primitive
        Fitted to the forehand; its joints are humanoid joints.
    feed : dmp_lwppr.tennis.machine.Feed
        The incoming ball (``flight``, ``contact_time``: when it crosses the contact
        plane, ball clock).
    target : array_like, shape (2,)
        Landing target, world ``(x, y)`` (m); see :func:`dmp_lwppr.tennis.court.to_world`.
    contact_time : float
        Demonstrated contact time (s, speed 1).
    joints : sequence of str
        Aimed joints (their goals and starts change).
    speed_bounds : (float, float)
        Allowed speed factors (torques grow with its square).
    swing : AffineSwing, optional
        Reuse the affine model of ``primitive`` across balls.

    Returns
    -------
    AimPlan
    """
    model = sim.load_humanoid() if model is None else model
    swing = AffineSwing(primitive, joints) if swing is None else swing
    target = np.asarray(target, dtype=float)
    n = len(swing.sel)
    prob = _Problem(swing, model, feed.flight, float(feed.contact_time), float(contact_time),
                    target, restitution, n)  # fmt: skip
    lo = np.concatenate([np.full(2 * n, -0.6), [-0.03, speed_bounds[0], -0.1, -0.03, -0.03]])
    hi = np.concatenate([np.full(2 * n, 0.6), [0.03, speed_bounds[1], 0.1, 0.03, 0.03]])
    x0 = np.concatenate([np.zeros(2 * n), [0.0, 1.0, 0.0, 0.0, 0.0]])

    def solve(start: np.ndarray) -> Any:
        return least_squares(prob.residual, start, bounds=(lo, hi), method="trf",
                             diff_step=1e-4, max_nfev=25)  # fmt: skip

    def bad(x: np.ndarray) -> bool:
        c = prob.contact(x)
        return bool(
            np.linalg.norm(c["face"]) > 0.01 or np.linalg.norm(c["landing"] - target) > 0.3
        )

    sol = solve(x0)
    if bad(sol.x):
        rng = np.random.default_rng(0)
        for _ in range(2):
            cand = solve(np.clip(x0 + rng.normal(0.0, 0.15, len(x0)) * (hi - lo) / 2, lo, hi))
            if cand.cost < sol.cost:
                sol = cand
    return _finish(primitive, swing, prob, sol.x, feed, model)


def _finish(
    primitive: Any, swing: AffineSwing, prob: _Problem, x: np.ndarray, feed: Any,
    model: mujoco.MjModel,
) -> AimPlan:  # fmt: skip
    """Roll the primitive out at the solution and place the ball on the simulation clock."""
    c = prob.contact(x)
    goal = swing.goal.copy()
    start = swing.start.copy()
    goal[swing.sel] += c["dg"]
    start[swing.sel] += c["ds"]
    kappa = float(c["kappa"])
    traj = primitive.rollout(goal=goal, start=start, speed=kappa)
    phase = prob.tc + float(c["delta"])
    h = float(model.opt.timestep)
    t0 = c["tau"] - phase / kappa  # swing start on the ball's clock
    k0 = int(round((t0 - feed.flight.t[0]) / h))
    incoming = ball.IncomingBall(feed.flight, start_index=k0, timestep=h)
    return AimPlan(
        goal=goal, start=start, speed=kappa, phase=phase, trajectory=traj, incoming=incoming,
        contact_time=float(c["tau"] - incoming.start_time), contact_point=c["b"],
        racket_velocity=c["v_r"], normal=c["normal"], exit_velocity=c["v_out"],
        landing=np.asarray(c["landing"]), target=prob.target, net_margin=float(c["margin"]),
        face_miss=float(np.linalg.norm(c["face"])), solution=np.asarray(x).copy(), problem=prob,
    )  # fmt: skip


def plan_and_rehearse(
    primitive: Any,
    feed: Any,
    target: Sequence[float] | np.ndarray,
    *,
    contact_time: float,
    model: mujoco.MjModel | None = None,
    rehearsals: int = 2,
    follow_ball: float = 2.5,
    **kwargs: Any,
) -> tuple[AimPlan, Any, int]:
    """Plan with :func:`plan_return`, then correct the aim by simulating the swing.

    MuJoCo itself predicts the outcome: the planned swing is simulated with its ball
    (:func:`dmp_lwppr.sim.humanoid.run_trajectory`, the ball followed to its landing); while it
    landed beyond the net and ``rehearsals`` remain, the aim point of the best swing so
    far moves by its landing error, ``aim <- aim - (landing - target)``, the swing is
    planned again and simulated, and kept if it lands closer (else the search stops).
    ``rehearsals=0``: the restitution model alone.

    Returns
    -------
    plan : AimPlan
        The kept plan (``plan.target`` is its aim point).
    result : dmp_lwppr.sim.humanoid.SimResult
        Its simulation (the one to report: the simulation is deterministic).
    simulations : int
        Swings simulated.
    """
    model = sim.load_humanoid() if model is None else model
    target = np.asarray(target, dtype=float)

    def run(aim_at: np.ndarray) -> tuple[AimPlan, Any, float]:
        plan = plan_return(primitive, feed, aim_at, contact_time=contact_time, model=model,
                           **kwargs)  # fmt: skip
        res = sim.run_trajectory(plan.trajectory, ball=plan.incoming, model=model,
                                 follow_ball=follow_ball)  # fmt: skip
        out = res.outcome
        err = (
            np.inf
            if out is None or out.landing is None
            else float(np.linalg.norm(out.landing - target))
        )
        return plan, res, err

    best = run(target)
    count = 1
    for _ in range(int(rehearsals)):
        out = best[1].outcome
        if out is None or out.landing is None:
            break
        cand = run(best[0].target - (out.landing - target))
        count += 1
        if cand[2] >= best[2]:
            break
        best = cand
    return best[0], best[1], count
