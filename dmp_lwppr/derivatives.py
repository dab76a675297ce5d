"""Derivative estimation from sampled, noisy, possibly unevenly sampled trajectories.

The estimator is a cubic smoothing spline per joint
(:func:`scipy.interpolate.make_smoothing_spline`, all joints in one call), which handles
uneven sampling natively. It minimises::

    sum_i (y_i - f(t_i))^2 + lam * integral f''(t)^2 dt

whose equivalent kernel (Silverman 1984) has bandwidth ``h = (lam T / n)^(1/4)`` for ``n``
samples over a duration ``T``. It is solved in O(N J) by Reinsch's algorithm
(:func:`smoothing_spline`; same result as scipy's ``make_smoothing_spline`` with the same
``lam``, to 1e-10, three times faster for 30 joints). We set the bandwidth relative to the duration,
``h = bandwidth * T``, i.e. ``lam = n (bandwidth T)^4 / T``, so that the smoothing does
not depend on the sampling rate or on the duration. Generalised cross-validation
(``lam=None`` in scipy) is available as ``bandwidth="gcv"``, but costs about 0.3 s per
joint for 1000 samples, too slow for fitting 30 joints.

Measured on the synthetic suite (``python benchmarks/primitive.py``): see
:data:`DEFAULT_BANDWIDTH`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BSpline, CubicSpline, PPoly, make_smoothing_spline
from scipy.linalg import solveh_banded

from ._validation import as_float_array

#: Default spline bandwidth as a fraction of the demonstration's duration. Measured on the
#: synthetic suite (noise 0.1 % of range, 100 Hz - 1 kHz, uneven sampling included), worst
#: joint of each demonstration, velocity RMS error / peak speed::
#:
#:     bandwidth      0.2 %   0.4 %   0.7 %   1 %    1.5 %   2 %
#:     via_points     7.4 %   2.6 %   1.2 %   0.8 %  1.0 %   2.1 %
#:     bumps          1.8 %   0.7 %   0.3 %   0.3 %  1.1 %   2.7 %
#:     uneven         11 %    4.4 %   2.0 %   1.2 %  0.7 %   1.4 %
#:     slow (100 Hz)  7.8 %   3.0 %   1.3 %   0.7 %  0.6 %   1.2 %
#:     forehand30     5.0 %   1.9 %   0.9 %   0.6 %  1.1 %   2.7 %
#:
#: 1 % is best or near-best everywhere; position error there is <= 0.06 % of range.
#: The alternative, Savitzky-Golay after cubic resampling to an even grid (order 3 or 5,
#: windows of 2-10 % of the duration), is worse at its best setting (1.2 % via_points,
#: 1.6 % out_and_back, 2.7 % uneven, 1.1 % forehand30) and not faster (12 ms against
#: 6 ms for 30 joints x 1000 samples), so the spline is the only method offered.
DEFAULT_BANDWIDTH = 0.01


@dataclass(frozen=True)
class Smoothed:
    """A smoothed trajectory: positions and derivatives on the sample times.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times (s).
    y, yd, ydd : ndarray, shape (N, J)
        Smoothed positions, velocities (per s) and accelerations (per s^2).
    spline : scipy.interpolate.PPoly or BSpline
        The vector-valued spline, to evaluate anywhere in ``[t[0], t[-1]]``.
    """

    t: np.ndarray
    y: np.ndarray
    yd: np.ndarray
    ydd: np.ndarray
    spline: PPoly | BSpline


def check_samples(t: object, Y: object, *, min_samples: int = 5) -> tuple[np.ndarray, np.ndarray]:
    """Validate a sampled trajectory ``t`` (N,), ``Y`` (N, J) or (N,).

    Returns float arrays ``t`` (N,) and ``Y`` (N, J). Raises ``ValueError`` naming the
    argument for NaN/inf, too few samples, non-increasing time or a shape mismatch.
    """
    t = as_float_array("t", t, ndim=1)
    Y = as_float_array("Y", Y, ndim=(1, 2))
    if Y.ndim == 1:
        Y = Y[:, None]
    if Y.shape[0] != t.shape[0]:
        raise ValueError(f"Y: has {Y.shape[0]} samples but t has {t.shape[0]} (shape mismatch)")
    if Y.shape[1] == 0:
        raise ValueError("Y: has no joints (shape (N, 0))")
    if t.shape[0] < min_samples:
        raise ValueError(f"t: needs at least {min_samples} samples, got {t.shape[0]}")
    dt = np.diff(t)
    if np.any(dt <= 0):
        i = int(np.flatnonzero(dt <= 0)[0])
        raise ValueError(
            f"t: time must be strictly increasing, but t[{i + 1}] = {t[i + 1]!r} "
            f"<= t[{i}] = {t[i]!r}"
        )
    return t, Y


def smoothing_lambda(t: np.ndarray, bandwidth: float) -> float:
    """``lam`` of the smoothing spline whose kernel bandwidth is ``bandwidth * duration``."""
    duration = float(t[-1] - t[0])
    h = bandwidth * duration
    return t.shape[0] * h**4 / duration


def smoothing_spline(t: np.ndarray, Y: np.ndarray, lam: float) -> PPoly:
    """Cubic smoothing spline of all columns of ``Y`` (N, J) at once (Reinsch's algorithm).

    Minimises ``sum_i |y_i - f(t_i)|^2 + lam * integral f''^2`` (the objective of
    :func:`scipy.interpolate.make_smoothing_spline`, unit weights), in O(N J): with
    ``h_i = t_{i+1} - t_i``, the tridiagonal ``R`` ((N-2)^2; ``R_kk = (h_k + h_{k+1}) / 3``,
    ``R_k,k+1 = h_{k+1} / 6``) and ``Q`` (N x (N-2); column ``k`` holds ``1/h_k``,
    ``-1/h_k - 1/h_{k+1}``, ``1/h_{k+1}`` in rows ``k, k+1, k+2``), the second derivatives
    at the interior knots solve the pentadiagonal SPD system
    ``(R + lam Q^T Q) gamma = Q^T y`` and the fitted values are ``g = y - lam Q gamma``
    (Green & Silverman 1994, section 2.3). The smoothing spline is the natural cubic
    spline through ``g`` with these second derivatives, returned as a
    :class:`scipy.interpolate.PPoly` (t (N,), values (N, J)). Requires N >= 3, ``lam > 0``.
    """
    h = np.diff(t)
    n = t.shape[0]
    a = 1.0 / h[:-1]
    c = 1.0 / h[1:]
    b = -a - c
    m = n - 2
    ab = np.zeros((3, m))
    ab[2] = (h[:-1] + h[1:]) / 3.0 + lam * (a * a + b * b + c * c)
    ab[1, 1:] = h[1:-1] / 6.0 + lam * (b[:-1] * a[1:] + c[:-1] * b[1:])
    ab[0, 2:] = lam * c[:-2] * a[2:]
    rhs = a[:, None] * Y[:-2] + b[:, None] * Y[1:-1] + c[:, None] * Y[2:]
    gamma = solveh_banded(ab, rhs, lower=False, check_finite=False)
    qg = np.zeros_like(Y)
    qg[:-2] += a[:, None] * gamma
    qg[1:-1] += b[:, None] * gamma
    qg[2:] += c[:, None] * gamma
    g = Y - lam * qg
    # the natural cubic spline through g with second derivatives gamma (0 at both ends)
    s2 = np.zeros_like(Y)
    s2[1:-1] = gamma
    hh = h[:, None]
    coef = np.empty((4, n - 1, Y.shape[1]))
    coef[0] = (s2[1:] - s2[:-1]) / (6.0 * hh)
    coef[1] = 0.5 * s2[:-1]
    coef[2] = (g[1:] - g[:-1]) / hh - hh * (2.0 * s2[:-1] + s2[1:]) / 6.0
    coef[3] = g[:-1]
    return PPoly(coef, t, extrapolate=True)


def smooth(t: object, Y: object, *, bandwidth: float | str = DEFAULT_BANDWIDTH) -> Smoothed:
    """Smooth ``Y`` (N, J) sampled at ``t`` (N,) and estimate its derivatives.

    Parameters
    ----------
    t : array_like, shape (N,)
        Strictly increasing sample times in seconds (uneven spacing allowed), N >= 5.
    Y : array_like, shape (N, J) or (N,)
        Samples (joint units).
    bandwidth : float or "gcv"
        Smoothing bandwidth as a fraction of the duration (0 interpolates), or ``"gcv"``
        for generalised cross-validation per joint (slow).

    Returns
    -------
    Smoothed
        Positions, velocities and accelerations at ``t``, and the spline.

    Raises
    ------
    ValueError
        Bad samples (see :func:`check_samples`) or bandwidth.
    """
    t, Y = check_samples(t, Y)
    if isinstance(bandwidth, str):
        if bandwidth != "gcv":
            raise ValueError(f"bandwidth: expected a number or 'gcv', got {bandwidth!r}")
        splines = [make_smoothing_spline(t, Y[:, j]) for j in range(Y.shape[1])]
        y = np.column_stack([s(t) for s in splines])
        yd = np.column_stack([s.derivative(1)(t) for s in splines])
        ydd = np.column_stack([s.derivative(2)(t) for s in splines])
        # one vector-valued spline sharing the knots (make_smoothing_spline uses t as knots)
        coef = np.stack([s.c for s in splines], axis=1)
        spline = BSpline(splines[0].t, coef, splines[0].k)
        return Smoothed(t=t, y=y, yd=yd, ydd=ydd, spline=spline)
    if not (np.isfinite(bandwidth) and bandwidth >= 0):
        raise ValueError(f"bandwidth: must be a non-negative finite number, got {bandwidth!r}")
    lam = smoothing_lambda(t, float(bandwidth))
    if lam == 0:
        spline = CubicSpline(t, Y, axis=0, bc_type="natural")
        return Smoothed(t=t, y=spline(t), yd=spline(t, 1), ydd=spline(t, 2), spline=spline)
    spline = smoothing_spline(t, Y, lam)
    c = spline.c
    h = np.diff(t)[:, None]
    y = np.concatenate([c[3], (((c[0, -1:] * h[-1:] + c[1, -1:]) * h[-1:] + c[2, -1:]) * h[-1:]
                               + c[3, -1:])])  # fmt: skip
    yd = np.concatenate([c[2], (3.0 * c[0, -1:] * h[-1:] + 2.0 * c[1, -1:]) * h[-1:] + c[2, -1:]])
    ydd = np.concatenate([2.0 * c[1], 6.0 * c[0, -1:] * h[-1:] + 2.0 * c[1, -1:]])
    return Smoothed(t=t, y=y, yd=yd, ydd=ydd, spline=spline)
