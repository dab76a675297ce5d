"""The canonical system of the movement primitive (paper eq. 9, lines 3-6).

For each joint (lane) ``j``, with canonical goal ``g_c``, start ``y0`` and amplitude
``A = g_c - y0`` (``docs/formulation.md`` section 2)::

    tau s' = a_s (-s + (1 - s) b (g_c - r)^2 / A^2)      timing / phase variable s
    tau r' = a_r (g_c - r)                               goal tracker r
    tau v' = a_v (b_v (g_c - x) - v)                     scaling variable v (= tau x')
    tau x' = v

started at ``s = b / (1 + b)``, ``r = x = y0``, ``v = 0``. Every state is a function of
the phase ``t / tau`` alone; ``r`` and ``x`` are in joint units, ``v`` in joint units per
unit of ``tau``, ``s`` is dimensionless.

Closed forms used by the tests (critical damping ``a_v = 4 b_v``, ``lam = a_v / 2``,
``p = t / tau``)::

    r(p) = g_c - A exp(-a_r p)
    x(p) = g_c - A (1 + lam p) exp(-lam p)
    v(p) = A lam^2 p exp(-lam p)

and ``s`` obeys the linear ODE ``ds/dp = a_s (-(1 + b q) s + b q)``, ``q = exp(-2 a_r p)``,
so it falls monotonically from ``b / (1 + b)`` to 0 (its drive ``b q / (1 + b q)`` falls).

This module holds pure functions (:func:`derivatives`, :func:`initial_state`,
:func:`phase_start`) and a small immutable :class:`CanonicalSystem` holding the constants;
the integrators are numba kernels in :mod:`dmp_lwppr.primitive._kernels`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from dmp_lwppr._validation import as_float_array, check_substeps
from dmp_lwppr.primitive import _kernels as _k
from dmp_lwppr.primitive.constants import (
    DEFAULT_A_R,
    DEFAULT_A_S,
    DEFAULT_B,
    DEFAULT_B_V,
    DEFAULT_MAX_STEP,
)

__all__ = [
    "DEFAULT_A_R", "DEFAULT_A_S", "DEFAULT_B", "DEFAULT_B_V", "DEFAULT_MAX_STEP",
    "CanonicalSystem", "derivatives", "initial_state", "phase_start",
]  # fmt: skip


def phase_start(b: float) -> float:
    """Initial phase ``s(0) = b / (1 + b)``, the equilibrium of its own drive at t = 0."""
    return b / (1.0 + b)


def initial_state(y0: np.ndarray, b: float) -> dict[str, np.ndarray]:
    """Initial canonical state for starts ``y0`` (J,): ``s = b/(1+b)``, ``r = x = y0``, ``v = 0``.

    Returns a dict of (J,) arrays.
    """
    y0 = np.asarray(y0, dtype=float)
    return {
        "s": np.full(y0.shape, phase_start(b)),
        "r": y0.copy(),
        "v": np.zeros_like(y0),
        "x": y0.copy(),
    }


def derivatives(
    s: np.ndarray,
    r: np.ndarray,
    v: np.ndarray,
    x: np.ndarray,
    *,
    gc: np.ndarray,
    amplitude: np.ndarray,
    tau: float,
    a_s: float,
    a_r: float,
    b: float,
    a_v: float,
    b_v: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Time derivatives ``(s', r', v', x')`` in 1/s of the canonical states (eq. 9).

    All arrays broadcast together (typically (J,)); ``amplitude`` is ``A = g_c - y0``
    (non-zero), ``tau`` in seconds.
    """
    e = gc - r
    ds = a_s * (-s + (1.0 - s) * b * e * e / (amplitude * amplitude)) / tau
    dr = a_r * e / tau
    dv = a_v * (b_v * (gc - x) - v) / tau
    dx = v / tau
    return ds, dr, dv, dx


@dataclass(frozen=True)
class CanonicalSystem:
    """Constants of the canonical system and its integration on a time grid.

    Parameters
    ----------
    a_s, a_r, b : float
        Phase rate, goal-tracker rate and phase gain (per unit of ``tau``).
    b_v : float
        Spring constant of the scaling system.
    a_v : float, optional
        Its damping; default ``4 b_v`` (critical damping, ``docs/formulation.md`` section 2).
    max_step : float
        Largest RK4 substep as a fraction of ``tau``.

    Notes
    -----
    The defaults ``a_s = 20, a_r = 2.5, b = 8, b_v = 3`` (``a_v = 12``) and their
    measurement: ``docs/decisions.md``, decision 6. With them the canonical system has
    settled at ``t = tau``: ``s`` is down to 7 % of ``s(0) = 0.89`` and ``x`` has covered
    98.3 % of ``A``.
    """

    a_s: float = DEFAULT_A_S
    a_r: float = DEFAULT_A_R
    b: float = DEFAULT_B
    b_v: float = DEFAULT_B_V
    a_v: float | None = None
    max_step: float = DEFAULT_MAX_STEP

    def __post_init__(self) -> None:
        for name in ("a_s", "a_r", "b", "b_v", "max_step"):
            val = getattr(self, name)
            if not (np.isfinite(val) and val > 0):
                raise ValueError(f"{name}: must be a positive finite number, got {val!r}")
        if self.a_v is None:
            object.__setattr__(self, "a_v", 4.0 * self.b_v)
        elif not (np.isfinite(self.a_v) and self.a_v > 0):
            raise ValueError(f"a_v: must be a positive finite number, got {self.a_v!r}")

    @property
    def _damping(self) -> float:
        """``a_v`` as a float (``__post_init__`` has replaced a None by ``4 b_v``)."""
        assert self.a_v is not None
        return self.a_v

    @property
    def s0(self) -> float:
        """Initial phase ``b / (1 + b)``."""
        return phase_start(self.b)

    def params(self) -> dict[str, float]:
        """The constants as a dict (``a_s, a_r, b, b_v, a_v, max_step``)."""
        return {k: float(v) for k, v in asdict(self).items()}

    def derivatives(
        self,
        state: dict[str, np.ndarray],
        *,
        gc: np.ndarray,
        amplitude: np.ndarray,
        tau: float,
    ) -> dict[str, np.ndarray]:
        """Time derivatives (1/s) of a state dict with keys ``s, r, v, x``."""
        ds, dr, dv, dx = derivatives(
            state["s"], state["r"], state["v"], state["x"], gc=gc, amplitude=amplitude,
            tau=tau, a_s=self.a_s, a_r=self.a_r, b=self.b, a_v=self._damping, b_v=self.b_v,
        )  # fmt: skip
        return {"s": ds, "r": dr, "v": dv, "x": dx}

    def integrate(
        self,
        t: np.ndarray,
        *,
        y0: np.ndarray,
        gc: np.ndarray,
        tau: float,
    ) -> dict[str, np.ndarray]:
        """Integrate from the initial state at ``t[0]`` over the grid ``t``.

        Parameters
        ----------
        t : ndarray, shape (N,)
            Strictly increasing times in seconds (uneven spacing allowed).
        y0, gc : ndarray, shape (J,)
            Starts and canonical goals (``gc != y0``).
        tau : float
            Time constant in seconds.

        Returns
        -------
        dict
            ``s, r, v, x`` each of shape (N, J): classical RK4 with substeps of at most
            ``max_step * tau``, the scheme of the rollouts (``s`` is integrated
            exponentially in the rare steps where its equation is stiff, see
            :func:`dmp_lwppr.primitive._kernels._canon_stages`).
        """
        t = as_float_array("t", t, ndim=1, min_rows=1)
        if t.shape[0] > 1 and np.any(np.diff(t) <= 0):
            raise ValueError("t: must be strictly increasing")
        y0 = as_float_array("y0", y0, ndim=1)
        gc = as_float_array("gc", gc, ndim=1)
        if gc.shape != y0.shape:
            raise ValueError(f"gc: expected shape {y0.shape}, got {gc.shape}")
        amp = gc - y0
        if np.any(amp == 0):
            raise ValueError(f"gc: equals y0 for lane(s) {np.flatnonzero(amp == 0).tolist()}")
        if not (np.isfinite(tau) and tau > 0):
            raise ValueError(f"tau: must be a positive finite number, got {tau!r}")
        if t.shape[0] > 1:
            sub = np.maximum(1.0, np.ceil(np.diff(t) / tau / float(self.max_step) - 1e-9))
            check_substeps("canonical", 1.0, float(np.sum(sub)), f"max_step {self.max_step:g}")
        rec = _k.canonical_on_grid(
            np.ascontiguousarray(t), float(tau), y0, gc, 1.0 / (amp * amp), self.constants(),
            float(self.max_step),
        )  # fmt: skip
        return {"s": rec[0], "r": rec[1], "v": rec[2], "x": rec[3]}

    def constants(self, *, a_z: float = 0.0, b_z: float = 0.0, a_y: float = 0.0) -> np.ndarray:
        """Constant vector in the kernels' layout (:data:`_primitive_kernels.CONST_NAMES`)."""
        vals = {"a_z": a_z, "b_z": b_z, "a_y": a_y, "a_s": self.a_s, "a_r": self.a_r,
                "b": self.b, "a_v": self._damping, "b_v": self.b_v}  # fmt: skip
        return np.array([float(vals[n]) for n in _k.CONST_NAMES])
