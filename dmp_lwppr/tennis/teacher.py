"""A synthetic teacher: a fast tennis forehand of the humanoid, made by inverse kinematics.

How the demonstration is made (:func:`forehand_demonstration`):

1. Racket key poses (world frame, the player faces +x): *ready* (t = 0), *backswing*
   (0.44 s), *contact* (0.62 s) and *finish* (0.92 s), perturbed by small seeded
   human-like variability (normal deviates: 1.5 cm per coordinate of each key position,
   2 % of each interval between keys, and 2 deg per scripted angle), then rounded to the
   sample grid. The contact pose is a racket-centre position and a string-bed normal
   facing the net (+x).
2. The ready and contact poses are solved by damped-least-squares inverse kinematics
   (:func:`solve_ik`, with ``mujoco.mj_jacSite``) over the torso (3) and right-arm (7)
   joints, with a null-space pull towards a human-looking posture (:data:`POSTURE_DEG`),
   5 deg clear of the joint limits, trunk joints 8x costlier.
3. The racket velocity at contact is prescribed: :data:`CONTACT_SPEED` = 24 m/s, rising
   :data:`CONTACT_ELEVATION_DEG` = 10 deg (low to high). The joint velocities at contact
   ``qd_c`` (:func:`contact_joint_velocity`) solve the bounded least-squares problem

       min || 100 (J qd - v_c) ||^2 + sum_j w_j (qd_j - qd_pref_j)^2
       s.t. q_c - qd T1 / 2 and q_c + qd T2 / 2.5 inside the joint ranges (6 deg clear),

   with ``J`` the racket-centre Jacobian at the contact pose, ``qd_pref`` a preferred
   human pattern (:data:`CONTACT_VELOCITY_PREF`: trunk rotation, shoulder flexion and
   internal rotation, pronation, wrist flexion) and ``T1``, ``T2`` the forward-swing and
   follow-through durations (0.18 s, 0.30 s). The backswing and finish angles of these
   joints are ``q_c - qd_c T1 / 2`` and ``q_c + qd_c T2 / 2.5``: each joint accelerates
   from rest to ``qd_c`` and decelerates back to rest without reversing (the quintic
   below is monotone for those ratios).
4. The other joints follow scripted key angles: the left arm points at the ball during
   the backswing and tucks in on the follow-through, knees and hips load and extend, the
   head turns to watch the contact point; the remaining joints stay still (so several
   joints end where they start: goal == start). Their velocity at contact is the
   backswing-to-finish mean.
5. Timing: per joint, the piecewise quintic through the keys with the key velocities
   (rest at ready, backswing and finish; ``qd_c`` at contact) and zero key accelerations
   (``scipy.interpolate.BPoly.from_derivatives``), which is the minimum-jerk movement
   between consecutive key states (Flash & Hogan 1985). Simulated with the tracking
   controller of :func:`dmp_lwppr.sim.humanoid.run_trajectory`, the racket centre meets the
   contact point at about 21 m/s within the actuator limits (peak torque at most 0.9 of
   a limit; see docs/decisions.md).
6. Sampled at ``rate_hz`` with exact spline velocities, all 32 model joints.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.interpolate import BPoly
from scipy.optimize import lsq_linear

from dmp_lwppr.recording.demonstration import Demonstration
from dmp_lwppr.sim import humanoid as sim
from dmp_lwppr.sim import model as sim_model

#: Joints the inverse kinematics moves: trunk then right arm.
IK_JOINTS: tuple[str, ...] = sim.TORSO_JOINTS + sim.ARM_JOINTS


@dataclass(frozen=True)
class KeyPose:
    """A racket key pose of the forehand.

    Attributes
    ----------
    name : str
    time : float
        Nominal time (s) from the start of the movement.
    racket : tuple of 3 floats
        Racket-centre position (m, world frame).
    normal : tuple of 3 floats or None
        Desired string-bed normal (unit vector), or None for free orientation.
    posture : dict of str to float
        Human-looking posture (deg) the IK is pulled towards in its null space, for the
        IK joints; and the scripted angles (deg) of the other joints.
    """

    name: str
    time: float
    racket: tuple[float, float, float]
    normal: tuple[float, float, float] | None
    posture: Mapping[str, float]


#: Joints whose key angles :data:`POSTURE_DEG` gives (IK joints: the null-space posture;
#: the others: their scripted angle). Joints not listed stay at 0.
POSTURE_JOINTS: tuple[str, ...] = (
    "torso_flex", "torso_rot", "r_shoulder_flex", "r_shoulder_abd", "r_shoulder_rot",
    "r_elbow", "r_forearm_rot", "r_wrist_flex", "r_wrist_dev",
    "l_shoulder_flex", "l_shoulder_abd", "l_elbow", "l_shoulder_rot",
    "r_hip_flex", "l_hip_flex", "r_knee", "l_knee", "r_ankle_flex", "l_ankle_flex",
    "neck_flex", "neck_rot",
)  # fmt: skip

#: Key angles (deg) per key pose, in :data:`POSTURE_JOINTS` order.
POSTURE_DEG: dict[str, tuple[float, ...]] = {
    # trunk | right arm (IK null-space posture) | left arm | hips, knees, ankles | neck
    "ready": (10, 0, 35, 15, 20, 70, 0, 0, 0, 30, 10, 70, 30, 20, 20, 25, 25, 5, 5, 10, 0),
    "backswing": (10, -35, 10, 60, -40, 40, 20, -20, 0, 80, 5, 20, 20, 30, 25, 40, 35, 5, 5,
                  15, 35),
    "contact": (10, 10, 30, 35, 0, 30, 10, -20, 0, 45, 15, 60, 40, 15, 15, 15, 20, 5, 5, 25, -15),
    "finish": (10, 40, 110, 20, 60, 100, 30, 0, 0, 30, 10, 70, 30, 20, 20, 25, 25, 5, 5, 10, 0),
}  # fmt: skip


def _posture(name: str) -> dict[str, float]:
    return dict(zip(POSTURE_JOINTS, POSTURE_DEG[name], strict=True))


#: The forehand's key poses (open stance, the net is at +x): time (s), racket centre (m),
#: string-bed normal at contact (facing the net). The backswing and finish racket
#: positions only seed the inverse kinematics: the angles of the IK joints there follow
#: from the contact velocity (module docstring, step 3).
FOREHAND_KEYS: tuple[KeyPose, ...] = (
    KeyPose("ready", 0.0, (0.50, -0.30, 1.05), None, _posture("ready")),
    KeyPose("backswing", 0.44, (-0.30, -0.85, 1.30), None, _posture("backswing")),
    KeyPose("contact", 0.62, (0.20, -0.90, 1.00), (1.0, 0.0, 0.0), _posture("contact")),
    KeyPose("finish", 0.92, (0.00, 0.35, 1.50), None, _posture("finish")),
)

#: Racket-centre speed (m/s) and elevation (deg, low to high) asked for at contact.
CONTACT_SPEED = 24.0
CONTACT_ELEVATION_DEG = 10.0
#: Preferred joint velocities at contact (rad/s) and the cost of leaving them, in
#: :data:`IK_JOINTS` order (trunk flexion, bend, rotation; shoulder flexion, abduction,
#: rotation; elbow; pronation; wrist flexion, deviation).
CONTACT_VELOCITY_PREF = (0.0, 0.0, 8.0, 6.0, -3.0, 6.0, -2.0, 3.0, 5.0, 0.0)
CONTACT_VELOCITY_WEIGHT = (8.0, 8.0, 1.0, 1.0, 1.0, 1.0, 2.0, 2.0, 3.0, 3.0)
#: Follow-through displacement is ``qd_c T2 / FOLLOW_THROUGH_RATIO`` (a quintic from
#: ``(qd_c, 0)`` to rest is monotone for ratios up to 2.5).
FOLLOW_THROUGH_RATIO = 2.5
#: Clearance of the backswing and finish angles from the joint limits (deg).
SWING_RANGE_MARGIN_DEG = 6.0


def contact_joint_velocity(
    model: mujoco.MjModel,
    qpos: np.ndarray,
    forward_time: float,
    follow_time: float,
    *,
    speed: float = CONTACT_SPEED,
    elevation_deg: float = CONTACT_ELEVATION_DEG,
) -> np.ndarray:
    """Joint velocities of the IK joints at contact (step 3 of the module docstring).

    Parameters
    ----------
    qpos : ndarray, shape (nq,)
        Contact configuration.
    forward_time, follow_time : float
        ``T1`` (backswing to contact) and ``T2`` (contact to finish), s.
    speed : float
        Racket-centre speed asked for (m/s), along ``(cos e, 0, sin e)``.

    Returns
    -------
    ndarray, shape (len(IK_JOINTS),)
        rad/s; the racket velocity ``J qd`` falls short of the request where the range
        bounds bind.
    """
    d = mujoco.MjData(model)
    d.qpos[:] = qpos
    mujoco.mj_kinematics(model, d)
    mujoco.mj_comPos(model, d)
    jacp = np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, d, jacp, None, model.site(sim.RACKET_SITE).id)
    jac = jacp[:, sim_model.joint_dof_indices(model, IK_JOINTS)]
    e = np.radians(elevation_deg)
    v_c = speed * np.array([np.cos(e), 0.0, np.sin(e)])
    q = sim_model.qpos_to_named(model, qpos, IK_JOINTS)
    rng = sim_model.joint_ranges(model, IK_JOINTS)
    m = np.radians(SWING_RANGE_MARGIN_DEG)
    lo, hi = rng[:, 0] + m, rng[:, 1] - m
    r = FOLLOW_THROUGH_RATIO
    lb = np.maximum((q - hi) * 2.0 / forward_time, (lo - q) * r / follow_time)
    ub = np.minimum((q - lo) * 2.0 / forward_time, (hi - q) * r / follow_time)
    lb, ub = np.minimum(lb, -1e-6), np.maximum(ub, 1e-6)  # a joint at a margin: ~still
    w = np.sqrt(np.asarray(CONTACT_VELOCITY_WEIGHT))
    a = np.vstack([100.0 * jac, np.diag(w)])
    b = np.concatenate([100.0 * v_c, w * np.asarray(CONTACT_VELOCITY_PREF)])
    return lsq_linear(a, b, bounds=(lb, ub)).x


def _swing_knots(
    model: mujoco.MjModel, times: np.ndarray, key_q: np.ndarray, names: Sequence[str]
) -> tuple[np.ndarray, np.ndarray]:
    """Key angles and velocities (K, J) of the four keys (steps 3 and 4)."""
    ib, ic, iff = 1, 2, 3
    t1, t2 = times[ic] - times[ib], times[iff] - times[ic]
    y = key_q.copy()
    v = np.zeros_like(y)
    v[ic] = (key_q[iff] - key_q[ib]) / (times[iff] - times[ib])
    cols = [list(names).index(n) for n in IK_JOINTS]
    qd = contact_joint_velocity(model, sim_model.named_to_qpos(model, key_q[ic], names), t1, t2)
    v[ic, cols] = qd
    y[ib, cols] = key_q[ic, cols] - qd * t1 / 2.0
    y[iff, cols] = key_q[ic, cols] + qd * t2 / FOLLOW_THROUGH_RATIO
    return y, v


def piecewise_quintic(
    times: np.ndarray, y: np.ndarray, v: np.ndarray, t: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per column, the quintic pieces through ``(y, v, 0)`` at ``times``, sampled at ``t``.

    Parameters
    ----------
    times : ndarray, shape (K,)
    y, v : ndarray, shape (K, J)
        Key positions and velocities (key accelerations are 0).
    t : ndarray, shape (M,)

    Returns
    -------
    position, velocity, acceleration : ndarray, shape (M, J)
    """
    out = [np.empty((len(t), y.shape[1])) for _ in range(3)]
    for j in range(y.shape[1]):
        poly = BPoly.from_derivatives(times, [[y[k, j], v[k, j], 0.0] for k in range(len(times))])
        for order in range(3):
            out[order][:, j] = poly(t, order)
    return out[0], out[1], out[2]


def solve_ik(
    model: mujoco.MjModel,
    target: Sequence[float] | np.ndarray,
    *,
    qpos_init: np.ndarray,
    joints: Sequence[str] = IK_JOINTS,
    site: str = sim.RACKET_SITE,
    normal: Sequence[float] | np.ndarray | None = None,
    normal_axis: int = 1,
    normal_weight: float = 0.3,
    posture: np.ndarray | None = None,
    posture_gain: float = 0.1,
    joint_weights: Sequence[float] | np.ndarray | None = None,
    damping: float = 1e-3,
    range_margin: float = np.radians(5.0),
    max_iter: int = 500,
    tol: float = 1e-6,
) -> tuple[np.ndarray, float]:
    """Damped-least-squares inverse kinematics of a site position (and one axis).

    Iterates ``dq = J^+ e + (I - J^+ J) k (q_nom - q)``, with the weighted damped
    pseudo-inverse ``J^+ = W^-1 J^T (J W^-1 J^T + l^2 I)^-1`` (``W`` the joint weights: a
    heavier joint moves less) and
    ``J = [J_p; w J_r]`` from ``mujoco.mj_jacSite`` restricted to ``joints``,
    ``e = [p_target - p; w (a x a_target)]`` (``a`` the site's ``normal_axis`` column of
    its rotation, included only when ``normal`` is given), clipping to the joint ranges.

    Parameters
    ----------
    target : array_like, shape (3,)
        Desired site position (m, world).
    qpos_init : ndarray, shape (nq,)
        Start configuration; joints not in ``joints`` keep its values.
    joints : sequence of str
        Joints the IK may move.
    normal : array_like, shape (3,), optional
        Desired direction of the site's ``normal_axis`` axis (unit vector, world).
    normal_weight : float
        Metres per radian of axis misalignment in the stacked error.
    posture : ndarray, shape (len(joints),), optional
        Null-space target (rad); default the initial angles.
    posture_gain : float
        Null-space gain per iteration (0..1).
    joint_weights : array_like, shape (len(joints),), optional
        Cost of moving each joint (default: 1 each, 8 for the trunk joints).
    damping : float
        DLS damping ``l`` (m).
    range_margin : float
        The solution stays this far (rad) inside the joint ranges.

    Returns
    -------
    qpos : ndarray, shape (nq,)
    error : float
        Final position error (m) plus ``normal_weight`` times the axis error (rad).
    """
    target = np.asarray(target, dtype=float)
    qidx = sim_model.joint_qpos_indices(model, joints)
    didx = sim_model.joint_dof_indices(model, joints)
    rng = sim_model.joint_ranges(model, joints)
    lo, hi = rng[:, 0] + range_margin, rng[:, 1] - range_margin
    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
    if sid < 0:
        raise ValueError(f"site: {site!r} is not a site of the model")
    d = mujoco.MjData(model)
    d.qpos[:] = qpos_init
    q = np.clip(d.qpos[qidx].copy(), lo, hi)
    if joint_weights is None:
        joint_weights = [8.0 if n in sim.TORSO_JOINTS else 1.0 for n in joints]
    w_inv = 1.0 / np.asarray(joint_weights, dtype=float)
    q_nom = q.copy() if posture is None else np.clip(np.asarray(posture, dtype=float), lo, hi)
    jacp = np.zeros((3, model.nv))
    jacr = np.zeros((3, model.nv))
    n_des = None if normal is None else np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    err = np.inf
    for _ in range(max_iter):
        d.qpos[qidx] = q
        mujoco.mj_kinematics(model, d)
        mujoco.mj_comPos(model, d)
        e_p = target - d.site_xpos[sid]
        mujoco.mj_jacSite(model, d, jacp, jacr, sid)
        if n_des is not None:
            a = d.site_xmat[sid].reshape(3, 3)[:, normal_axis]
            e_r = np.cross(a, n_des)
            e = np.concatenate([e_p, normal_weight * e_r])
            jac = np.vstack([jacp[:, didx], normal_weight * jacr[:, didx]])
            err = float(np.linalg.norm(e_p) + normal_weight * np.linalg.norm(e_r))
        else:
            e = e_p
            jac = jacp[:, didx]
            err = float(np.linalg.norm(e_p))
        if err < tol:
            break
        jw = jac * w_inv
        pinv = jw.T @ np.linalg.inv(jac @ jw.T + damping**2 * np.eye(jac.shape[0]))
        dq = pinv @ e + (np.eye(len(q)) - pinv @ jac) @ (posture_gain * (q_nom - q))
        q = np.clip(q + dq, lo, hi)
    d.qpos[qidx] = q
    return d.qpos.copy(), err


def _key_configurations(
    model: mujoco.MjModel, keys: Sequence[KeyPose], rng: np.random.Generator, spread: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Solve every key pose; returns key times (K,), qpos (K, nq) and IK errors (K,)."""
    names = sim_model.joint_names(model)
    times = np.array([k.time for k in keys], dtype=float)
    # timing variability: each interval scaled by ~2 %, then rounded later to the grid
    intervals = np.diff(times) * (1.0 + spread * 0.02 * rng.standard_normal(len(times) - 1))
    times = np.concatenate([[0.0], np.cumsum(intervals)])
    qpos_prev = model.qpos0.copy()
    configs = []
    errors = []
    for key in keys:
        angles = {
            n: np.radians(v + spread * 2.0 * rng.standard_normal()) for n, v in key.posture.items()
        }
        base = sim_model.named_to_qpos(model, angles, qpos=model.qpos0.copy())
        posture = sim_model.qpos_to_named(model, base, IK_JOINTS)
        start = base.copy()
        start[sim_model.joint_qpos_indices(model, IK_JOINTS)] = sim_model.qpos_to_named(
            model, qpos_prev, IK_JOINTS
        )
        target = np.asarray(key.racket) + spread * 0.015 * rng.standard_normal(3)
        qpos, err = solve_ik(model, target, qpos_init=start, normal=key.normal, posture=posture)
        configs.append(qpos)
        errors.append(err)
        qpos_prev = qpos
    del names
    return times, np.array(configs), np.array(errors)


def forehand_demonstration(
    seed: int = 0,
    rate_hz: float = 250.0,
    *,
    variability: float = 1.0,
    model: mujoco.MjModel | None = None,
) -> Demonstration:
    """A synthetic tennis forehand of the humanoid (see the module docstring).

    Parameters
    ----------
    seed : int
        Seed of the human-like variability (seed 0 is ``data/forehand_demo.h5``).
    rate_hz : float
        Sampling rate (Hz), 50..2000.
    variability : float
        Scale of the variability (0: the nominal key poses).
    model : mujoco.MjModel, optional
        Default :func:`dmp_lwppr.sim.humanoid.load_humanoid`.

    Returns
    -------
    Demonstration
        All model joints (rad), ``source="synthetic teacher"``, name ``"forehand"``, with
        velocities, and metadata ``contact_time`` (s), ``contact_x/y/z`` (racket centre at
        contact, m), ``contact_nx/ny/nz`` (string-bed normal), ``contact_speed`` (racket
        centre speed, m/s), ``seed``, ``ik_max_error_m``.
    """
    if not (isinstance(rate_hz, int | float) and 50.0 <= float(rate_hz) <= 2000.0):
        raise ValueError(f"rate_hz: {rate_hz!r} must be a number in [50, 2000]")
    if not (isinstance(seed, int | np.integer) and seed >= 0):
        raise ValueError(f"seed: {seed!r} must be a non-negative integer")
    if not (np.isfinite(variability) and variability >= 0):
        raise ValueError(f"variability: {variability!r} must be >= 0")
    model = sim.load_humanoid() if model is None else model
    rng = np.random.default_rng(int(seed))
    times, configs, errors = _key_configurations(model, FOREHAND_KEYS, rng, float(variability))
    dt = 1.0 / float(rate_hz)
    times = np.round(times / dt) * dt  # keys on the sample grid: the contact is a sample
    names = sim_model.joint_names(model)
    qidx = sim_model.joint_qpos_indices(model, names)
    key_y, key_v = _swing_knots(model, times, configs[:, qidx], names)
    n = int(round(times[-1] / dt)) + 1
    t = np.arange(n) * dt
    y, yd, _ = piecewise_quintic(times, key_y, key_v, t)

    ic = [k.name for k in FOREHAND_KEYS].index("contact")
    t_c = float(times[ic])
    q_c = sim_model.named_to_qpos(model, key_y[ic], names)
    d = mujoco.MjData(model)
    d.qpos[:] = q_c
    d.qvel[sim_model.joint_dof_indices(model, names)] = key_v[ic]
    mujoco.mj_forward(model, d)
    sid = model.site(sim.RACKET_SITE).id
    p_c = d.site_xpos[sid].copy()
    n_c = d.site_xmat[sid].reshape(3, 3)[:, 1].copy()
    vel6 = np.zeros(6)
    mujoco.mj_objectVelocity(model, d, mujoco.mjtObj.mjOBJ_SITE, sid, vel6, 0)
    meta = {
        "contact_time": t_c,
        "contact_x": float(p_c[0]),
        "contact_y": float(p_c[1]),
        "contact_z": float(p_c[2]),
        "contact_nx": float(n_c[0]),
        "contact_ny": float(n_c[1]),
        "contact_nz": float(n_c[2]),
        "contact_speed": float(np.linalg.norm(vel6[3:])),
        "seed": int(seed),
        "variability": float(variability),
        "ik_max_error_m": float(errors.max()),
        "generator": "dmp_lwppr.tennis.teacher.forehand_demonstration",
        "model": "dmp_lwppr/data/humanoid.xml",
    }
    return Demonstration(
        t, y, names, units="rad", source="synthetic teacher", metadata=meta, velocities=yd,
        name="forehand",
    )  # fmt: skip


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m dmp_lwppr.tennis.teacher [OUT.h5] [--seed S] [--rate HZ]``: write the demo."""
    import argparse

    p = argparse.ArgumentParser(
        prog="python -m dmp_lwppr.tennis.teacher", description=__doc__.splitlines()[0]
    )
    p.add_argument("output", nargs="?", default="data/forehand_demo.h5")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--rate", type=float, default=250.0)
    args = p.parse_args(argv)
    demo = forehand_demonstration(seed=args.seed, rate_hz=args.rate)
    demo.save(args.output)
    meta = demo.metadata
    print(
        f"wrote {args.output}: {demo.n_joints} joints, {demo.n_samples} samples, "
        f"{demo.duration:.3f} s; contact at t = {meta['contact_time']:.3f} s, "
        f"({meta['contact_x']:.3f}, {meta['contact_y']:.3f}, {meta['contact_z']:.3f}) m, "
        f"racket speed {meta['contact_speed']:.2f} m/s"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
