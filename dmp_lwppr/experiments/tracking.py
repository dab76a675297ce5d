"""The Cartesian tracking error of a closed-loop run, shared by sections 3.1 and 3.2.

For a run sampled at times ``t_k`` with hand positions ``x_k`` and targets ``x*_k`` (m):

    e_k = x_k - x*_k,   rms(a, b) = sqrt(mean_{a <= t_k - t_0 < b} |e_k|^2)

Times ``a, b`` count from the start of the run ``t_0``. For a plane of unit normal ``n``
the error splits into ``e_out = n^T e`` and ``e_in = e - n e_out``, whose mean squares add
up to ``rms^2``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from dmp_lwppr._validation import as_float_array

__all__ = ["CartesianTracking"]


class CartesianTracking:
    """Mixin for a run with attributes ``t`` (M,), ``x`` and ``x_des`` (M, 3)."""

    t: np.ndarray
    x: np.ndarray
    x_des: np.ndarray

    @property
    def error(self) -> np.ndarray:
        """Tracking error ``|x - x_des|`` (M,), m."""
        return np.linalg.norm(self.x - self.x_des, axis=1)

    def _window(self, t_from: float | None, t_to: float | None) -> np.ndarray:
        rel = self.t - self.t[0]
        lo = -np.inf if t_from is None else t_from
        hi = np.inf if t_to is None else t_to
        m = (rel >= lo) & (rel < hi)
        if not np.any(m):
            raise ValueError(f"t_from, t_to: no samples in [{lo}, {hi}) s from the start")
        return m

    def rms(self, t_from: float | None = None, t_to: float | None = None) -> float:
        """RMS tracking error (m) over ``t_from <= t - t[0] < t_to`` (s from the start)."""
        return float(np.sqrt(np.mean(self.error[self._window(t_from, t_to)] ** 2)))

    def plane_rms(self, normal: Any, t_from: float | None = None) -> tuple[float, float]:
        """In-plane and out-of-plane RMS errors (m) for a plane of unit normal ``normal``."""
        n = as_float_array("normal", normal, ndim=1)
        if n.shape != (3,) or not np.isclose(np.linalg.norm(n), 1.0):
            raise ValueError(f"normal: expected a unit 3-vector, got {n.tolist()}")
        e = (self.x - self.x_des)[self._window(t_from, None)]
        out = e @ n
        inp = e - out[:, None] * n
        return float(np.sqrt(np.mean(np.sum(inp**2, axis=1)))), float(np.sqrt(np.mean(out**2)))

    def rms_by_window(self, window: float) -> list[float]:
        """RMS error (m) of each consecutive window of ``window`` s (last one if complete)."""
        n = int(np.floor((self.t[-1] - self.t[0] + 1e-9) / window))
        return [self.rms(i * window, (i + 1) * window) for i in range(max(n, 1))]
