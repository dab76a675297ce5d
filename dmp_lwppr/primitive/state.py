"""Streaming integration of a primitive, one step at a time (paper eq. 9 per joint).

:class:`PrimitiveState` holds the (6, J) state ``y, z, s, r, v, x`` of all joints,
started at ``y = r = x = y0``, ``z = v = 0``, ``s = b / (1 + b)``, and advances it with the
RK4 substeps of :meth:`Primitive.rollout <dmp_lwppr.primitive.dmp.Primitive.rollout>`
(at most ``max_step * tau`` each, ``tau`` the demonstration's duration / speed).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from dmp_lwppr._validation import check_substeps, positive
from dmp_lwppr.primitive import _kernels as _k

if TYPE_CHECKING:  # pragma: no cover
    from dmp_lwppr.primitive.dmp import Primitive


#: Shortest time constant ``tau / speed`` (s) a rollout accepts.
MIN_TAU = 1e-9


def _time_constant(tau: float, speed: float) -> float:
    """``tau / speed``, refused when it underflows (a speed like 1e308)."""
    out = tau / speed
    if not (math.isfinite(out) and out >= MIN_TAU):
        raise ValueError(
            f"speed: {speed!r} makes tau = {tau:g} s / speed = {out!r} s, below {MIN_TAU:g} s"
        )
    return out


def _check_finite(what: str, rec: np.ndarray, names: Sequence[str], dt: float) -> None:
    """Refuse a rollout record (rows, M, J) holding NaN or infinity, naming where."""
    bad = ~np.isfinite(rec)
    if bad.any():
        _, i, j = (int(v) for v in np.argwhere(bad)[0])
        raise ValueError(
            f"{what}: joint {names[j]!r} becomes non-finite at t = {i * dt:.6g} s (a goal, "
            "start or constant too large for float64)"
        )


def _initial_state(start: np.ndarray, b: float) -> np.ndarray:
    """(6, J) state: ``y = r = x = start``, ``z = v = 0``, ``s = b / (1 + b)``."""
    st = np.empty((6, start.shape[0]))
    st[_k.Y] = start
    st[_k.Z] = 0.0
    st[_k.S] = b / (1.0 + b)
    st[_k.R] = start
    st[_k.V] = 0.0
    st[_k.X] = start
    return st


class PrimitiveState:
    """Streaming integration of a :class:`Primitive`: all joints advance together.

    Create with :meth:`Primitive.start`. :meth:`step` advances by ``dt`` seconds (the
    substeps of :meth:`Primitive.rollout`, at most ``max_step * tau``); :meth:`set_goal`
    changes the goal at any time with continuous position and velocity (the states are
    untouched; only ``g``, the canonical goal and ``A = g_c - y0`` change). Note that a
    proportional joint's phase follows ``(g_c - r) / A``: a new goal that shrinks ``A``
    moves ``s`` back towards ``s(0)`` (quickly when ``A`` shrinks a lot), i.e. the rest of
    the movement replays the demonstration's shape from an earlier phase.

    Attributes
    ----------
    t : float
        Time since the start (s).
    y, yd, ydd : ndarray, shape (J,)
        Current position, velocity, acceleration (copies).
    """

    def __init__(self, primitive: Primitive, *, goal: Any = None, start: Any = None,
                 speed: float = 1.0) -> None:  # fmt: skip
        self.primitive = primitive
        self.speed = positive("speed", speed)
        self.tau = _time_constant(primitive.tau, self.speed)
        self.start_position = primitive._vector("start", start, primitive.y0)
        goal_v = primitive._vector("goal", goal, primitive.goal)
        self._st = _initial_state(self.start_position, primitive.params["b"])
        self._out = np.empty((3, primitive.n_joints))
        self._max_h = primitive.params["max_step"] * self.tau
        self.t = 0.0
        self.set_goal(goal_v)

    def set_goal(self, goal: Any) -> None:
        """Change the goal (array (J,) or {joint name: value}); y and yd stay continuous."""
        p = self.primitive
        current = getattr(self, "goal", p.goal)
        goal_v = p._vector("goal", goal, current)
        g, gc, inv_a2, switched = p._lanes(goal_v, self.start_position)
        self.goal = g
        self.switched = switched
        self._lanes = (g, gc, inv_a2)
        _k.outputs(self._st, self.tau, self._lanes, p._c, p._rf, self._out)

    def perturb(self, *, y: Any = None, yd: Any = None) -> None:
        """Overwrite the current position and/or velocity: a perturbation from outside.

        A collision, a hand holding the arm, or a robot whose measured state lags its plan
        moves the movement system's state away from where it was going. The canonical
        system (``s, r, v, x``) is untouched, so the phase runs on; the transformation
        system of eq. (9) pulls ``y`` back, and it still converges to ``g``.

        Parameters
        ----------
        y : array_like, shape (J,), or dict of str to float, optional
            New positions (rad or m); a dict sets only the named joints.
        yd : array_like, shape (J,), or dict of str to float, optional
            New velocities (per s), set through ``z``: from ``tau y' = a_y (f + z)``,
            ``z = tau yd / a_y - f``.

        Raises
        ------
        ValueError
            For a wrong shape, a non-finite value or an unknown joint name.
        """
        p = self.primitive
        if y is not None:
            self._st[_k.Y] = p._vector("y", y, self._st[_k.Y].copy())
        if yd is not None:
            new_yd = p._vector("yd", yd, self._out[0].copy())
            self._st[_k.Z] = self.tau * new_yd / p.params["a_y"] - self._out[2]
        _k.outputs(self._st, self.tau, self._lanes, p._c, p._rf, self._out)

    def step(self, dt: float) -> np.ndarray:
        """Advance all joints by ``dt`` seconds; returns the new positions (J,)."""
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"dt: must be a positive finite number, got {dt!r}")
        sub_f = dt / self._max_h - 1e-9
        check_substeps("step", 1.0, sub_f, f"dt {dt:g} s, largest substep {self._max_h:g} s")
        substeps = max(1, math.ceil(sub_f))
        p = self.primitive
        _k.step(self._st, self._out, substeps, dt, self.tau, self._lanes, p._c, p._rf)
        if not (np.all(np.isfinite(self._st)) and np.all(np.isfinite(self._out))):
            raise ValueError(
                f"step: the state became non-finite at t = {self.t + dt:.6g} s (a goal, "
                "start or constant too large for float64)"
            )
        self.t += dt
        return self._st[_k.Y].copy()

    @property
    def y(self) -> np.ndarray:
        """Positions (J,)."""
        return self._st[_k.Y].copy()

    @property
    def yd(self) -> np.ndarray:
        """Velocities (J,) per s."""
        return self._out[0].copy()

    @property
    def ydd(self) -> np.ndarray:
        """Accelerations (J,) per s^2."""
        return self._out[1].copy()

    @property
    def f(self) -> np.ndarray:
        """Forcing terms (J,)."""
        return self._out[2].copy()

    @property
    def states(self) -> dict[str, np.ndarray]:
        """Copies of ``y, z, s, r, v, x`` (J,) each."""
        return {name: self._st[i].copy() for i, name in enumerate(_k.STATE_ROWS)}
