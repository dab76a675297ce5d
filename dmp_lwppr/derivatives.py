"""Derivative estimation from sampled, noisy, possibly unevenly sampled trajectories.

The estimator is a cubic smoothing spline per joint
(:func:`scipy.interpolate.make_smoothing_spline`, all joints in one call), which handles
uneven sampling natively. It minimises::

    sum_i (y_i - f(t_i))^2 + lam * integral f''(t)^2 dt

whose equivalent kernel (Silverman 1984) has bandwidth ``h = (lam T / n)^(1/4)`` for ``n``
samples over a duration ``T``. We set the bandwidth relative to the duration,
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
from scipy.interpolate import BSpline, make_smoothing_spline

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
    spline : scipy.interpolate.BSpline
        The vector-valued spline, to evaluate anywhere in ``[t[0], t[-1]]``.
    """

    t: np.ndarray
    y: np.ndarray
    yd: np.ndarray
    ydd: np.ndarray
    spline: BSpline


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
    spline = make_smoothing_spline(t, Y, lam=smoothing_lambda(t, float(bandwidth)), axis=0)
    return Smoothed(
        t=t, y=spline(t), yd=spline.derivative(1)(t), ydd=spline.derivative(2)(t), spline=spline
    )
