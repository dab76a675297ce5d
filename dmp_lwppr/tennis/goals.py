"""Joint goals of a primitive on the humanoid: name and range checks, states, feasible goals.

For a joint whose rollout is affine in its goal, ``q(t; g) = a(t) + b(t) (g - g0)``, the
goal offsets ``dg`` that keep the whole movement inside the range ``[lo, hi]`` form one
interval (:func:`goal_intervals`):

    max_t over b>0 of (lo - a) / b, over b<0 of (hi - a) / b  <=  dg
        <=  min_t over b>0 of (hi - a) / b, over b<0 of (lo - a) / b.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import mujoco
import numpy as np
from scipy.interpolate import CubicHermiteSpline

from dmp_lwppr.primitive.trajectory import Trajectory
from dmp_lwppr.sim import model as sim_model

__all__ = ["check_goal", "check_joints", "goal_intervals", "state_at"]


def check_joints(model: mujoco.MjModel, names: Sequence[str]) -> None:
    """Raise a ValueError naming the joints of ``names`` that the model does not have."""
    known = set(sim_model.joint_names(model))
    missing = [n for n in names if n not in known]
    if missing:
        raise ValueError(
            f"primitive: joints not in the humanoid model: {', '.join(missing)} "
            f"(model joints: {', '.join(sorted(known))})"
        )


def check_goal(
    model: mujoco.MjModel, names: Sequence[str], goal: np.ndarray | Mapping[str, float]
) -> None:
    """Raise a ValueError naming each goal outside its joint's range (values in deg).

    Parameters
    ----------
    names : sequence of str, length J
    goal : array_like shape (J,) (rad), or dict name -> rad (a subset)
    """
    if isinstance(goal, Mapping):
        names, values = list(goal), np.array([goal[n] for n in goal], dtype=float)
    else:
        values = np.asarray(goal, dtype=float)
    rng = sim_model.joint_ranges(model, names)
    bad = [
        f"{n} = {np.degrees(v):.1f} deg (range {np.degrees(lo):.0f}..{np.degrees(hi):.0f})"
        for n, v, (lo, hi) in zip(names, values, rng, strict=True)
        if not (lo <= v <= hi)
    ]
    if bad:
        raise ValueError("goal: outside the joint range: " + "; ".join(bad))


def state_at(traj: Trajectory, t: float) -> np.ndarray:
    """Joint positions of a trajectory at time ``t`` (cubic Hermite), shape (J,)."""
    tt = traj.t - traj.t[0]
    if not (tt[0] <= t <= tt[-1]):
        raise ValueError(f"contact_time: {t!r} s is outside the rollout (0..{tt[-1]:.3f} s)")
    return CubicHermiteSpline(tt, traj.y, traj.yd, axis=0)(t)


def goal_intervals(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Goal offsets ``dg`` keeping ``a(t) + b(t) dg`` inside ``[lo, hi]`` for every t.

    Parameters
    ----------
    a, b : ndarray, shape (M, J)
        Affine trajectory model per joint (rad, rad per rad of goal).
    lo, hi : ndarray, shape (J,)
        Joint range (rad).

    Returns
    -------
    ndarray, shape (J, 2)
        ``[dg_min, dg_max]`` per joint (``dg_min > dg_max`` if no goal keeps the whole
        trajectory inside; +-inf where ``b`` vanishes).
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        r_lo = (lo - a) / b
        r_hi = (hi - a) / b
    pos = b > 1e-9
    neg = b < -1e-9
    lower = np.where(pos, r_lo, np.where(neg, r_hi, -np.inf)).max(axis=0)
    upper = np.where(pos, r_hi, np.where(neg, r_lo, np.inf)).min(axis=0)
    return np.stack([lower, upper], axis=1)
