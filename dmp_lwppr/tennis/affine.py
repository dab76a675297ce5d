"""A primitive's rollout as an affine function of its goal and start (aiming planner).

The rollout of :class:`~dmp_lwppr.primitive.dmp.Primitive` is affine in the goal and the start
of each joint (docs/formulation.md section 3; exact to rounding while a proportional joint's
``g - y0`` keeps its sign) and time-scales exactly with the speed factor, so three
rollouts at speed 1 give every candidate's joint angles and velocities:

    q_j(t) = a_j(t) + B_j(t) dg_j + C_j(t) dy0_j,      qd at speed kappa = kappa dq/dt,

``a`` the rollout at the default goal and start, ``B``, ``C`` from rollouts with all goals
/ all starts of the selected joints shifted by ``delta``; between the samples, piecewise
cubic Hermite interpolation with the rollout's rates.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np


class AffineSwing:
    """Joint angles and velocities of a primitive's rollout as an affine function of the
    goal and start offsets of ``joints`` (module docstring), on the speed-1 clock.

    Parameters
    ----------
    primitive : Primitive
    joints : sequence of str
        The aimed joints.
    delta : float
        Offset (rad) of the two extra rollouts.
    """

    def __init__(self, primitive: Any, joints: Sequence[str], delta: float = 0.05) -> None:
        names = list(primitive.joint_names)
        self.sel = np.array([names.index(j) for j in joints])
        self.goal = np.asarray(primitive.goal, dtype=float).copy()
        self.start = np.asarray(primitive.y0, dtype=float).copy()
        # goal - start of the aimed joints that scale with it (the others shift): the
        # rollout stays affine while it keeps its sign (else "opposite_goal" applies)
        policies = getattr(primitive, "policies", ("proportional",) * len(names))
        amp = (self.goal - self.start)[self.sel]
        prop = np.array([policies[i] == "proportional" for i in self.sel])
        self.amplitude = np.where(prop, amp, np.nan)
        r0 = primitive.rollout()
        g1 = self.goal.copy()
        g1[self.sel] += delta
        s1 = self.start.copy()
        s1[self.sel] += delta
        rg = primitive.rollout(goal=g1)
        rs = primitive.rollout(start=s1)
        self.t = r0.t - r0.t[0]
        self.dt = float(self.t[1] - self.t[0])
        if not np.allclose(np.diff(self.t), self.dt, rtol=1e-9, atol=1e-12):
            raise ValueError("primitive: rollout time stamps must be evenly spaced")
        self.base = r0
        self.y = r0.y
        self.B = (rg.y[:, self.sel] - r0.y[:, self.sel]) / delta
        self.C = (rs.y[:, self.sel] - r0.y[:, self.sel]) / delta
        # value/rate pairs for piecewise-cubic Hermite interpolation between samples:
        # positions with velocities, velocities with accelerations, B and C with rates
        self._pairs = (
            (r0.y, r0.yd), (r0.yd, r0.ydd), (self.B, (rg.yd[:, self.sel] - r0.yd[:, self.sel]) / delta),
            (self.C, (rs.yd[:, self.sel] - r0.yd[:, self.sel]) / delta),
        )  # fmt: skip

    def _hermite(self, t: float) -> tuple[np.ndarray, ...]:
        """a, da/dt (from the accelerations), B, dB/dt, C, dC/dt at phase ``t``."""
        i = int(np.clip(t // self.dt, 0, len(self.t) - 2))
        s = (t - self.t[i]) / self.dt
        h = self.dt
        w = (
            2 * s**3 - 3 * s**2 + 1,
            h * (s**3 - 2 * s**2 + s),
            -2 * s**3 + 3 * s**2,
            h * (s**3 - s**2),
        )
        dw = (
            6 * s**2 - 6 * s,
            h * (3 * s**2 - 4 * s + 1),
            -6 * s**2 + 6 * s,
            h * (3 * s**2 - 2 * s),
        )
        out = []
        for k, (v, r) in enumerate(self._pairs):
            val = w[0] * v[i] + w[1] * r[i] + w[2] * v[i + 1] + w[3] * r[i + 1]
            out.append(val)
            if k >= 2:
                der = dw[0] * v[i] + dw[1] * r[i] + dw[2] * v[i + 1] + dw[3] * r[i + 1]
                out.append(der / h)
        return tuple(out)

    def state(
        self, t: float, dg: np.ndarray, ds: np.ndarray, speed: float = 1.0
    ) -> tuple[np.ndarray, np.ndarray]:
        """All joints' angles (J,) and velocities (J,) at phase ``t`` (s, speed-1 clock)."""
        a, ad, b, bd, c, cd = self._hermite(t)
        q, qd = a.copy(), ad.copy()
        q[self.sel] += b * dg + c * ds
        qd[self.sel] += bd * dg + cd * ds
        return q, speed * qd

    def path(self, dg: np.ndarray, ds: np.ndarray, step: int = 2) -> np.ndarray:
        """Aimed joints' angles at every ``step``-th sample, shape (M, len(joints))."""
        return self.y[::step, self.sel] + self.B[::step] * dg + self.C[::step] * ds
