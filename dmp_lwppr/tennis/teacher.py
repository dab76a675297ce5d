"""A synthetic teacher: a fast tennis forehand of the humanoid, made by inverse kinematics.

How the demonstration is made (:func:`forehand_demonstration`):

1. Racket key poses (:data:`~dmp_lwppr.tennis.forehand_keys.FOREHAND_KEYS`, world frame, the player faces +x): *ready* (t = 0), *backswing*
   (0.44 s), *contact* (0.62 s) and *finish* (0.92 s), perturbed by small seeded
   human-like variability (normal deviates: 1.5 cm per coordinate of each key position,
   2 % of each interval between keys, and 2 deg per scripted angle), then rounded to the
   sample grid. The contact pose is a racket-centre position and a string-bed normal
   facing the net (+x).
2. The key poses are solved by weighted damped-least-squares inverse kinematics
   (:func:`dmp_lwppr.sim.ik.solve_ik`, settings :data:`KEY_IK`) over the torso (3) and
   right-arm (7) joints, with a null-space pull towards a human-looking posture
   (:data:`~dmp_lwppr.tennis.forehand_keys.POSTURE_DEG`), 5 deg clear of the joint limits, trunk joints 8x costlier
   (:data:`TRUNK_IK_WEIGHT`), the string-bed normal aimed at the contact.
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
   between consecutive key states (Flash & Hogan 1985). The speed reached in simulation
   (:func:`dmp_lwppr.sim.tracking.run_trajectory`) and the torque margins are in
   docs/decisions.md ("Simulation").
6. Sampled at ``rate_hz`` with exact spline velocities, all 32 model joints.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np
from scipy.interpolate import BPoly
from scipy.optimize import lsq_linear

from dmp_lwppr.recording.demonstration import Demonstration
from dmp_lwppr.sim import humanoid as sim
from dmp_lwppr.sim import ik as sim_ik
from dmp_lwppr.sim import model as sim_model
from dmp_lwppr.sim.configuration import Configuration
from dmp_lwppr.tennis.forehand_keys import (
    CONTACT_ELEVATION_DEG,
    CONTACT_SPEED,
    CONTACT_VELOCITY_PREF,
    CONTACT_VELOCITY_WEIGHT,
    FOLLOW_THROUGH_RATIO,
    FOREHAND_KEYS,
    IK_JOINTS,
    SWING_RANGE_MARGIN_DEG,
    KeyPose,
)
from dmp_lwppr.tennis.forehand_keys import POSTURE_DEG as POSTURE_DEG  # noqa: F401  (0.1 API)
from dmp_lwppr.tennis.forehand_keys import POSTURE_JOINTS as POSTURE_JOINTS  # noqa: F401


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
    cfg = Configuration(model, qpos)
    jac = cfg.site_jacobian(sim.RACKET_SITE, sim_model.joint_dof_indices(model, IK_JOINTS))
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


#: Settings of the key-pose inverse kinematics (step 2 of the module docstring), for
#: :func:`dmp_lwppr.sim.ik.solve_ik`: posture pull 0.1 per iteration with a damped
#: projector, 5 deg clear of the joint limits, 500 iterations.
KEY_IK = {"damping": 1e-3, "nullspace_gain": 0.1, "nullspace_damping": 1e-3, "tol": 1e-6,
          "max_iter": 500, "converge_on_step": False, "normal_axis": 1, "normal_weight": 0.3,
          "range_margin": float(np.radians(5.0))}  # fmt: skip
#: Cost of moving a joint in the key-pose IK: the trunk is 8x costlier than the arm.
TRUNK_IK_WEIGHT = 8.0


def _solve_key(
    model: mujoco.MjModel,
    target: Sequence[float] | np.ndarray,
    *,
    qpos_init: np.ndarray,
    normal: Sequence[float] | np.ndarray | None = None,
    posture: np.ndarray | None = None,
    joints: Sequence[str] = IK_JOINTS,
    **options: Any,
) -> tuple[np.ndarray, float]:
    """One key pose by :func:`dmp_lwppr.sim.ik.solve_ik` over ``joints`` (step 2).

    Parameters
    ----------
    target : array_like, shape (3,)
        Racket-centre position (m, world).
    qpos_init : ndarray, shape (nq,)
        Start configuration; joints not in ``joints`` keep its values.
    normal : array_like, shape (3,), optional
        Desired string-bed normal (the site's y axis).
    posture : ndarray, shape (len(joints),), optional
        Null-space target (rad); default the initial angles.
    **options
        Override :data:`KEY_IK` (and ``joint_weights``).

    Returns
    -------
    qpos : ndarray, shape (nq,)
    error : float
        Position error (m) plus ``normal_weight`` times the axis error (rad).
    """
    q0 = np.asarray(qpos_init, dtype=float)
    rest = q0.copy()
    if posture is not None:
        rest[sim_model.joint_qpos_indices(model, joints)] = posture
    weights = [TRUNK_IK_WEIGHT if n in sim.TORSO_JOINTS else 1.0 for n in joints]
    kw: dict[str, Any] = {**KEY_IK, "joint_weights": weights, **options}
    Q, err = sim_ik.solve_ik(
        model, np.asarray(target, dtype=float)[None], site=sim.RACKET_SITE, q_init=q0,
        dofs=sim_model.joint_dof_indices(model, joints), q_rest=rest, normal=normal, **kw,
    )  # fmt: skip
    return Q[0], float(err[0])


def solve_ik(
    model: mujoco.MjModel,
    target: Sequence[float] | np.ndarray,
    *,
    qpos_init: np.ndarray,
    joints: Sequence[str] = IK_JOINTS,
    normal: Sequence[float] | np.ndarray | None = None,
    posture: np.ndarray | None = None,
    posture_gain: float = 0.1,
    **options: Any,
) -> tuple[np.ndarray, float]:
    """Deprecated: the key-pose IK; use :func:`dmp_lwppr.sim.ik.solve_ik`.

    The 0.1 signature (one target, joint names, ``posture_gain``); the other keywords
    (``normal_axis``, ``normal_weight``, ``joint_weights``, ``damping``,
    ``range_margin``, ``max_iter``, ``tol``) are those of the new function.
    """
    warnings.warn(
        "dmp_lwppr.tennis.teacher.solve_ik is deprecated: use dmp_lwppr.sim.ik.solve_ik",
        DeprecationWarning,
        stacklevel=2,
    )
    if "site" in options and options.pop("site") != sim.RACKET_SITE:
        raise ValueError("site: the teacher's IK drives the racket centre only")
    return _solve_key(model, target, qpos_init=qpos_init, joints=joints, normal=normal,
                      posture=posture, nullspace_gain=posture_gain, **options)  # fmt: skip


def _key_configurations(
    model: mujoco.MjModel, keys: Sequence[KeyPose], rng: np.random.Generator, spread: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Solve every key pose; returns key times (K,), qpos (K, nq) and IK errors (K,)."""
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
        qpos, err = _solve_key(model, target, qpos_init=start, normal=key.normal, posture=posture)
        configs.append(qpos)
        errors.append(err)
        qpos_prev = qpos
    return times, np.array(configs), np.array(errors)


def _check_arguments(seed: Any, rate_hz: Any, variability: Any) -> None:
    if not (isinstance(rate_hz, int | float) and 50.0 <= float(rate_hz) <= 2000.0):
        raise ValueError(f"rate_hz: {rate_hz!r} must be a number in [50, 2000]")
    if not (isinstance(seed, int | np.integer) and seed >= 0):
        raise ValueError(f"seed: {seed!r} must be a non-negative integer")
    if not (np.isfinite(variability) and variability >= 0):
        raise ValueError(f"variability: {variability!r} must be >= 0")


def _contact_metadata(
    model: mujoco.MjModel, names: Sequence[str], t_c: float, q_c: np.ndarray, qd_c: np.ndarray
) -> dict[str, float]:
    """Racket centre, string-bed normal and racket speed at the contact key (metadata)."""
    cfg = Configuration(model, sim_model.named_to_qpos(model, q_c, names))
    qvel = np.zeros(model.nv)
    qvel[sim_model.joint_dof_indices(model, names)] = qd_c
    p_c = cfg.site_position(sim.RACKET_SITE)
    n_c = cfg.site_rotation(sim.RACKET_SITE)[:, 1]
    meta = {"contact_time": t_c}
    meta.update({f"contact_{a}": float(v) for a, v in zip("xyz", p_c, strict=True)})
    meta.update({f"contact_n{a}": float(v) for a, v in zip("xyz", n_c, strict=True)})
    meta["contact_speed"] = float(np.linalg.norm(cfg.site_velocity(sim.RACKET_SITE, qvel)))
    return meta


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
    _check_arguments(seed, rate_hz, variability)
    model = sim.load_humanoid() if model is None else model
    rng = np.random.default_rng(int(seed))
    times, configs, errors = _key_configurations(model, FOREHAND_KEYS, rng, float(variability))
    dt = 1.0 / float(rate_hz)
    times = np.round(times / dt) * dt  # keys on the sample grid: the contact is a sample
    names = sim_model.joint_names(model)
    qidx = sim_model.joint_qpos_indices(model, names)
    key_y, key_v = _swing_knots(model, times, configs[:, qidx], names)
    t = np.arange(int(round(times[-1] / dt)) + 1) * dt
    y, yd, _ = piecewise_quintic(times, key_y, key_v, t)
    ic = [k.name for k in FOREHAND_KEYS].index("contact")
    meta: dict[str, Any] = _contact_metadata(model, names, float(times[ic]), key_y[ic], key_v[ic])
    meta.update({
        "seed": int(seed), "variability": float(variability),
        "ik_max_error_m": float(errors.max()),
        "generator": "dmp_lwppr.tennis.teacher.forehand_demonstration",
        "model": "dmp_lwppr/data/humanoid.xml",
    })  # fmt: skip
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
