"""The reference tasks shared by sections 3.1 and 3.2 of the paper.

- :class:`Figure8Task`: the hand's figure-8 in a vertical plane, position, velocity and
  acceleration in closed form, with optional pseudo-random drift of centre and speed;
- :class:`WholeBodyTask`: a joint-space squat with a torso twist, in closed form, with
  drift, in which the leg and torso torques matter.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from dmp_lwppr._validation import as_float_array, positive

__all__ = ["Figure8Task", "WholeBodyTask"]

# --------------------------------------------------------------------------------------
# The figure-8 task
# --------------------------------------------------------------------------------------


def _unit(name: str, v: Any) -> np.ndarray:
    a = as_float_array(name, v, ndim=1)
    if a.shape != (3,):
        raise ValueError(f"{name}: expected a 3-vector, got shape {a.shape}")
    n = float(np.linalg.norm(a))
    if n < 1e-12:
        raise ValueError(f"{name}: must not be the zero vector, got {a.tolist()}")
    return a / n


def _drifting_phase(
    t: np.ndarray, frequency: float, eps: float, ws: float, ps: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Phase of a movement whose speed drifts, and its first two time derivatives (N,).

    ``phi'(t) = w0 (1 + eps sin(ws t + ps))`` with ``w0 = 2 pi frequency`` and
    ``phi(0) = 0``, integrated in closed form (rad, rad/s, rad/s^2).
    """
    w0 = 2 * np.pi * frequency
    phi = w0 * (t - eps / ws * (np.cos(ws * t + ps) - np.cos(ps)))
    dphi = w0 * (1 + eps * np.sin(ws * t + ps))
    ddphi = w0 * eps * ws * np.cos(ws * t + ps)
    return phi, dphi, ddphi


@dataclass(frozen=True)
class Figure8Task:
    """A planar figure-8 for the hand, optionally drifting pseudo-randomly.

    The curve (an upright "8", a Lissajous figure of frequency ratio 1:2) is

        p(t) = c(t) + (height / 2) sin(phi(t)) e_v + (width / 2) sin(2 phi(t)) e_h

    in metres, world frame, where ``e_h``, ``e_v`` span the drawing plane. With ``phi``
    running over ``[0, 2 pi)`` it is one closed traversal: the upper loop for
    ``phi in [0, pi]``, the lower one for ``[pi, 2 pi]``, crossing at the centre. Its
    extent is exactly ``width`` along ``e_h`` and ``height`` along ``e_v``.

    Drift (training pattern; the test pattern has none): every coordinate of the centre
    moves by a sum of three sinusoids of random frequency in ``drift_band`` (Hz) and
    random phase, scaled so that its amplitude is at most ``drift`` metres; the speed
    varies as ``phi'(t) = 2 pi f (1 + speed_drift sin(2 pi f_s t + p_s))``. All random
    numbers come from ``numpy.random.default_rng(seed)``, so a task is reproducible.

    Parameters
    ----------
    center : array_like, shape (3,)
        Mean centre of the figure (m, world frame).
    horizontal, vertical : array_like, shape (3,)
        Directions of the plane's axes (normalised here; should be orthogonal).
    width, height : float
        Full extents of the figure along ``horizontal`` and ``vertical`` (m).
    frequency : float
        Traversals of the whole figure per second (Hz).
    drift : float, default 0
        Amplitude bound of the centre's drift, per coordinate (m).
    speed_drift : float, default 0
        Relative amplitude of the speed variation (dimensionless, < 1).
    drift_band : tuple of float, default (0.03, 0.15)
        Frequency range of the drift sinusoids (Hz).
    seed : int, default 0
    """

    center: tuple[float, float, float]
    horizontal: tuple[float, float, float] = (0.0, 1.0, 0.0)
    vertical: tuple[float, float, float] = (0.0, 0.0, 1.0)
    width: float = 0.1
    height: float = 0.2
    frequency: float = 2.0
    drift: float = 0.0
    speed_drift: float = 0.0
    drift_band: tuple[float, float] = (0.03, 0.15)
    seed: int = 0
    _c: np.ndarray = field(init=False, repr=False, compare=False)
    _eh: np.ndarray = field(init=False, repr=False, compare=False)
    _ev: np.ndarray = field(init=False, repr=False, compare=False)
    _drift_amp: np.ndarray = field(init=False, repr=False, compare=False)
    _drift_omega: np.ndarray = field(init=False, repr=False, compare=False)
    _drift_phase: np.ndarray = field(init=False, repr=False, compare=False)
    _speed_omega: float = field(init=False, repr=False, compare=False)
    _speed_phase: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        c = as_float_array("center", self.center, ndim=1)
        if c.shape != (3,):
            raise ValueError(f"center: expected a 3-vector, got shape {c.shape}")
        for name in ("width", "height", "frequency"):
            positive(name, getattr(self, name))
        positive("drift", self.drift, allow_zero=True)
        if not (np.isfinite(self.speed_drift) and 0 <= self.speed_drift < 1):
            raise ValueError(f"speed_drift: must be in [0, 1), got {self.speed_drift!r}")
        lo, hi = (float(b) for b in self.drift_band)
        if not (0 < lo <= hi):
            raise ValueError(f"drift_band: expected 0 < low <= high, got {self.drift_band!r}")
        rng = np.random.default_rng(self.seed)
        amp = rng.uniform(0.5, 1.0, size=(3, 3))
        amp *= self.drift / amp.sum(axis=1, keepdims=True)  # |sum| <= drift per coordinate
        set_ = object.__setattr__
        set_(self, "_c", c)
        set_(self, "_eh", _unit("horizontal", self.horizontal))
        set_(self, "_ev", _unit("vertical", self.vertical))
        set_(self, "_drift_amp", amp)
        set_(self, "_drift_omega", 2 * np.pi * rng.uniform(lo, hi, size=(3, 3)))
        set_(self, "_drift_phase", rng.uniform(0, 2 * np.pi, size=(3, 3)))
        set_(self, "_speed_omega", float(2 * np.pi * rng.uniform(lo, hi)))
        set_(self, "_speed_phase", float(rng.uniform(0, 2 * np.pi)))

    @property
    def period(self) -> float:
        """Duration of one traversal without speed drift, ``1 / frequency`` (s)."""
        return 1.0 / self.frequency

    def without_drift(self) -> Figure8Task:
        """The same figure-8 at its mean centre and constant speed (the test pattern)."""
        return replace(self, drift=0.0, speed_drift=0.0)

    def phase(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Phase ``phi(t)`` (rad) and its first two time derivatives, each shape (N,)."""
        t = np.atleast_1d(as_float_array("t", t, ndim=(0, 1)))
        return _drifting_phase(
            t, self.frequency, self.speed_drift, self._speed_omega, self._speed_phase
        )

    def center_at(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Centre ``c(t)`` (m) and its first two derivatives, each shape (N, 3)."""
        t = np.atleast_1d(as_float_array("t", t, ndim=(0, 1)))
        arg = self._drift_omega[None] * t[:, None, None] + self._drift_phase[None]
        a, w = self._drift_amp[None], self._drift_omega[None]
        c = self._c + (a * np.sin(arg)).sum(axis=2)
        cd = (a * w * np.cos(arg)).sum(axis=2)
        cdd = -(a * w**2 * np.sin(arg)).sum(axis=2)
        return c, cd, cdd

    def evaluate(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired hand position (m), velocity (m/s), acceleration (m/s^2), each (N, 3).

        Closed-form chain rule of the curve in the class docstring.
        """
        phi, dphi, ddphi = self.phase(t)
        c, cd, cdd = self.center_at(t)
        av, ah = 0.5 * self.height, 0.5 * self.width
        s1, c1, s2, c2 = np.sin(phi), np.cos(phi), np.sin(2 * phi), np.cos(2 * phi)
        ev, eh = self._ev[None], self._eh[None]
        p = c + (av * s1)[:, None] * ev + (ah * s2)[:, None] * eh
        pd = cd + (av * c1 * dphi)[:, None] * ev + (2 * ah * c2 * dphi)[:, None] * eh
        pdd = (
            cdd
            + (av * (-s1 * dphi**2 + c1 * ddphi))[:, None] * ev
            + (2 * ah * (-2 * s2 * dphi**2 + c2 * ddphi))[:, None] * eh
        )
        return p, pd, pdd

    def position(self, t: Any) -> np.ndarray:
        """Desired hand position, shape (N, 3), metres."""
        return self.evaluate(t)[0]


@dataclass(frozen=True)
class WholeBodyTask:
    """A periodic whole-body joint movement, optionally drifting pseudo-randomly.

    Every joint ``j`` moves as

        q_j(t) = q_home_j + o_j(t) + g(t) (A_j s(phi(t)) + B_j sin(phi(t))),
        s(phi) = (1 - cos phi) / 2,

    in rad: ``s`` goes from 0 to 1 and back once per traversal (a squat: hips, knees,
    ankles, trunk flexion), ``sin phi`` swings to one side on the way down and to the other
    on the way up (a torso twist). ``A`` (``squat``) and ``B`` (``twist``) are per-joint
    amplitudes (rad) in actuated-joint order.

    Drift (training pattern; the test pattern has none): the offset ``o_j(t)`` of each
    moving joint (``A_j`` or ``B_j`` not 0; the others stay at ``q_home``) is a sum of
    three sinusoids of random frequency in ``drift_band`` (Hz) with amplitude at most
    ``drift`` rad; the gain ``g(t) = 1 + amp_drift sin(2 pi f_g t + p_g)`` scales the
    movement; the speed varies as in :class:`Figure8Task` (``speed_drift``). Random numbers
    from ``numpy.random.default_rng(seed)``.

    Parameters
    ----------
    q_home : array_like, shape (n,)
        Posture at ``phi = 0`` (rad), actuated-joint order.
    squat, twist : array_like, shape (n,)
        ``A``, ``B`` (rad).
    frequency : float
        Traversals per second (Hz).
    drift, amp_drift, speed_drift : float, default 0
        Offset bound (rad), relative amplitude and speed variations (< 1).
    drift_band : tuple of float, default (0.03, 0.15)
    seed : int, default 0
    """

    q_home: tuple[float, ...]
    squat: tuple[float, ...]
    twist: tuple[float, ...]
    frequency: float = 1.0
    drift: float = 0.0
    amp_drift: float = 0.0
    speed_drift: float = 0.0
    drift_band: tuple[float, float] = (0.03, 0.15)
    seed: int = 0

    def __post_init__(self) -> None:
        n = len(self.q_home)
        for name in ("squat", "twist"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"{name}: expected {n} values, got {len(getattr(self, name))}")
        positive("frequency", self.frequency)
        positive("drift", self.drift, allow_zero=True)
        for name in ("amp_drift", "speed_drift"):
            v = getattr(self, name)
            if not (np.isfinite(v) and 0 <= v < 1):
                raise ValueError(f"{name}: must be in [0, 1), got {v!r}")

    @property
    def period(self) -> float:
        """Duration of one traversal without speed drift (s)."""
        return 1.0 / self.frequency

    def without_drift(self) -> WholeBodyTask:
        """The same movement without drift (the test pattern)."""
        return replace(self, drift=0.0, amp_drift=0.0, speed_drift=0.0)

    def evaluate(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint positions (rad), velocities (rad/s), accelerations (rad/s^2), each (N, n)."""
        t = np.atleast_1d(as_float_array("t", t, ndim=(0, 1)))
        n = len(self.q_home)
        rng = np.random.default_rng(self.seed)
        lo, hi = self.drift_band
        amp = rng.uniform(0.5, 1.0, size=(n, 3))
        amp *= self.drift / amp.sum(axis=1, keepdims=True)
        moving = (np.asarray(self.squat) != 0) | (np.asarray(self.twist) != 0)
        amp[~moving] = 0.0  # joints the movement holds stay held
        om = 2 * np.pi * rng.uniform(lo, hi, size=(n, 3))
        ph = rng.uniform(0, 2 * np.pi, size=(n, 3))
        wg, pg = 2 * np.pi * rng.uniform(lo, hi), rng.uniform(0, 2 * np.pi)
        ws, ps = 2 * np.pi * rng.uniform(lo, hi), rng.uniform(0, 2 * np.pi)
        arg = om[None] * t[:, None, None] + ph[None]
        o = (amp * np.sin(arg)).sum(axis=2)
        od = (amp * om * np.cos(arg)).sum(axis=2)
        odd = -(amp * om**2 * np.sin(arg)).sum(axis=2)
        eg = self.amp_drift
        g = 1 + eg * np.sin(wg * t + pg)
        gd = eg * wg * np.cos(wg * t + pg)
        gdd = -eg * wg**2 * np.sin(wg * t + pg)
        phi, dphi, ddphi = _drifting_phase(t, self.frequency, self.speed_drift, ws, ps)
        A, B = np.asarray(self.squat, float), np.asarray(self.twist, float)
        sp, cp = np.sin(phi)[:, None], np.cos(phi)[:, None]
        m = A * (1 - cp) / 2 + B * sp  # movement shape m(phi)
        m1 = A * sp / 2 + B * cp  # dm / dphi
        m2 = A * cp / 2 - B * sp  # d2m / dphi2
        md = m1 * dphi[:, None]
        mdd = m2 * dphi[:, None] ** 2 + m1 * ddphi[:, None]
        G, Gd, Gdd = g[:, None], gd[:, None], gdd[:, None]
        q = np.asarray(self.q_home, float) + o + G * m
        qd = od + Gd * m + G * md
        qdd = odd + Gdd * m + 2 * Gd * md + G * mdd
        return q, qd, qdd
