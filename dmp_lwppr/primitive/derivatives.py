"""Derivative estimation from sampled, noisy, possibly unevenly sampled trajectories.

The estimator is a smoothing spline per joint (all joints in one call,
:func:`smoothing_spline`), which handles uneven sampling natively. By default it is the
quintic spline that penalises jerk (a minimum-jerk smoother: order ``m = 3``)::

    sum_i (y_i - f(t_i))^2 + lam * integral (f^(m)(t))^2 dt

subject, with ``ends="rest"`` (the default: a demonstration starts and ends at rest), to
zero velocity and acceleration at both ends; ``ends="free"`` leaves the natural boundary
conditions. Its equivalent kernel (Silverman 1984) has bandwidth
``h = (lam T / n)^(1 / (2 m))`` for ``n`` samples over a duration ``T``; we set
``h = bandwidth * T``, i.e. ``lam = n (bandwidth T)^(2 m) / T``, so that the smoothing does
not depend on the sampling rate or on the duration. It is solved in O(N J) as a banded
penalised least-squares problem in a B-spline basis with a knot at every sample, or at
most :data:`KNOTS_PER_BANDWIDTH` knots per bandwidth (10^6 samples at the default
bandwidth: 6667 knots, one every 150 samples).
``order=2``, ``ends="free"`` is :func:`scipy.interpolate.make_smoothing_spline` with the
same ``lam`` (to 1e-10). Generalised cross-validation (``lam=None`` in scipy, cubic,
natural ends) is available as ``bandwidth="gcv"`` (one scipy fit per joint, much slower).

The choice of the quintic, the rest ends, the bandwidth (:data:`DEFAULT_BANDWIDTH`, 0.3 %
of the duration) and the knot cap, with their measurements: ``docs/decisions.md``,
decisions 9, 12 and 13.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse
from scipy.interpolate import BSpline, CubicSpline, PPoly, make_smoothing_spline
from scipy.linalg import solveh_banded

from dmp_lwppr._validation import as_float_array
from dmp_lwppr.primitive.constants import DEFAULT_BANDWIDTH, ENDS

__all__ = [
    "DEFAULT_BANDWIDTH", "ENDS", "KNOTS_PER_BANDWIDTH", "ORDER", "Smoothed", "check_samples",
    "smooth", "smoothing_lambda", "smoothing_spline",
]  # fmt: skip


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


#: Penalised derivative of the smoothing spline (3: jerk, a quintic spline).
ORDER = 3


def smoothing_lambda(t: np.ndarray, bandwidth: float, order: int = ORDER) -> float:
    """``lam`` of the smoothing spline whose kernel bandwidth is ``bandwidth * duration``.

    The equivalent kernel of a spline penalising the ``m``-th derivative has bandwidth
    ``h = (lam T / n)^(1 / (2 m))`` (Silverman 1984), so ``lam = n h^(2 m) / T``.
    """
    duration = float(t[-1] - t[0])
    h = bandwidth * duration
    return t.shape[0] * h ** (2 * order) / duration


#: Largest number of knots per bandwidth of the smoothing spline: the penalised system's
#: condition number grows like ``(knots per bandwidth)^(2 m)`` (``docs/decisions.md``,
#: decision 13).
KNOTS_PER_BANDWIDTH = 20


#: Gauss-Legendre nodes and weights on [-1, 1] by number of nodes.
_GAUSS = {n: np.polynomial.legendre.leggauss(n) for n in (2, 3)}


def _knot_indices(n: int, max_knots: int) -> np.ndarray:
    """Indices of the samples that carry a knot: all of them, or ``max_knots`` spread evenly."""
    if n <= max_knots:
        return np.arange(n)
    return np.unique(np.round(np.linspace(0.0, n - 1.0, max_knots)).astype(np.int64))


def _derivative_map(kv: np.ndarray, k: int, m: int) -> tuple[sparse.csr_array, np.ndarray]:
    """Sparse map from B-spline coefficients (degree ``k``, knots ``kv``) to those of the
    ``m``-th derivative, and that derivative's knot vector.

    One derivative of a degree-``p`` spline on knots ``T`` has coefficients
    ``d_i = p (c_{i+1} - c_i) / (T_{i+p+1} - T_{i+1})`` on the knots ``T[1:-1]``.
    """
    n = kv.shape[0] - k - 1
    D = sparse.eye_array(n, format="csr")
    T, p = kv, k
    for _ in range(m):
        i = np.arange(n - 1)
        w = p / (T[i + p + 1] - T[i + 1])
        step = sparse.csr_array(
            (np.concatenate([-w, w]), (np.concatenate([i, i]), np.concatenate([i, i + 1]))),
            shape=(n - 1, n),
        )
        D = step @ D
        T, p, n = T[1:-1], p - 1, n - 1
    return D, T


def smoothing_spline(
    t: np.ndarray,
    Y: np.ndarray,
    lam: float,
    *,
    order: int = 3,
    ends: str = "rest",
    max_knots: int | None = None,
) -> BSpline:
    """Smoothing spline of all columns of ``Y`` (N, J) at once, in O(N J).

    Minimises ``sum_i |y_i - f(t_i)|^2 + lam * integral (f^(m))^2`` with ``m = order``
    over splines of degree ``k = 2 m - 1`` (``m = 2``: the cubic smoothing spline of
    :func:`scipy.interpolate.make_smoothing_spline`; ``m = 3``, the default: a quintic
    spline penalising jerk) with knots at the sample times, or at ``max_knots`` of them
    spread evenly when there are more samples. With a knot at every sample and
    ``ends="free"`` this is the exact minimiser over all functions (its natural boundary
    conditions arise by themselves; Green & Silverman 1994, ch. 2). ``ends="rest"`` adds
    ``f^(r)(t_0) = f^(r)(t_{N-1}) = 0`` for ``r = 1 .. m - 1`` (zero velocity, and for
    ``m = 3`` zero acceleration): with the clamped knot vector ``f^(r)(t_0)`` depends on
    ``c_0 .. c_r`` only, so the constraints are ``c_0 = ... = c_{m-1}`` (and the same at
    the end), imposed by merging those coefficients (``c = Z c'``).

    The normal equations ``Z^T (B^T B + lam Omega) Z c' = Z^T B^T Y`` are banded (bandwidth
    ``k``) and solved by Cholesky (:func:`scipy.linalg.solveh_banded`). ``Omega = D^T G D``
    is exact: ``D`` maps the coefficients to those of ``f^(m)`` (:func:`_derivative_map`),
    ``G`` is the Gram matrix of the degree ``k - m`` B-splines, by Gauss-Legendre
    quadrature with ``k - m + 1`` nodes per knot interval (exact for their products).

    Parameters
    ----------
    t : ndarray, shape (N,)
        Strictly increasing sample times (s), N >= 2 m.
    Y : ndarray, shape (N, J)
    lam : float
        Smoothing parameter (> 0), units of ``s^(2 m - 1)``.
    order : int
        Penalised derivative ``m`` (2 or 3).
    ends : {"rest", "free"}
        Zero end derivatives up to ``m - 1``, or natural boundary conditions.
    max_knots : int, optional
        Cap on the number of knots (default: one per sample).

    Returns
    -------
    scipy.interpolate.BSpline
        Vector-valued (coefficients (N_basis, J)), degree ``2 m - 1``.
    """
    if ends not in ENDS:
        raise ValueError(f"ends: expected one of {ENDS}, got {ends!r}")
    if order not in (2, 3):
        raise ValueError(f"order: expected 2 or 3, got {order!r}")
    m, k = order, 2 * order - 1
    n = t.shape[0]
    knots = t[_knot_indices(n, n if max_knots is None else max(2 * m, int(max_knots)))]
    kv = np.concatenate([np.repeat(knots[0], k), knots, np.repeat(knots[-1], k)])
    nb = kv.shape[0] - k - 1
    B = BSpline.design_matrix(t, kv, k)
    BtY = np.asarray(B.T @ Y)
    A = (B.T @ B) + lam * _roughness(knots, kv, k, m)
    r = m - 1
    if ends == "rest":
        Z = _rest_merge(nb, r)
        A = Z.T @ A @ Z
        BtY = np.asarray(Z.T @ BtY)
    c = _solve_banded(sparse.csr_array(A), BtY, k)
    if ends == "rest":
        c = np.concatenate([np.repeat(c[:1], r, axis=0), c, np.repeat(c[-1:], r, axis=0)])
    return BSpline(kv, c, k)


def _roughness(knots: np.ndarray, kv: np.ndarray, k: int, m: int) -> sparse.csr_array:
    """``Omega = D^T G D``: the penalty ``integral (f^(m))^2`` as a quadratic form in the
    coefficients of the degree-``k`` B-splines on ``kv`` (Gauss-Legendre, exact)."""
    D, kq = _derivative_map(kv, k, m)
    q = k - m
    xg, wg = _GAUSS[q + 1]
    half = 0.5 * np.diff(knots)[:, None]
    xq = (half * (xg[None] + 1.0) + knots[:-1, None]).ravel()
    wq = (half * wg[None]).ravel()
    Bq = BSpline.design_matrix(np.clip(xq, knots[0], knots[-1]), kq, q)
    G = Bq.T @ (wq[:, None] * Bq)
    return sparse.csr_array(D.T @ G @ D)


def _rest_merge(nb: int, r: int) -> sparse.csr_array:
    """``Z`` (nb, nb - 2 r): merges the first and the last ``r + 1`` coefficients."""
    cols = np.concatenate([np.zeros(r, np.int64), np.arange(nb - 2 * r),
                           np.full(r, nb - 2 * r - 1)])  # fmt: skip
    return sparse.csr_array((np.ones(nb), (np.arange(nb), cols)), shape=(nb, nb - 2 * r))


def _solve_banded(A: sparse.csr_array, rhs: np.ndarray, k: int) -> np.ndarray:
    """Solve the symmetric positive definite system ``A c = rhs`` of bandwidth ``k``."""
    ab = np.zeros((k + 1, A.shape[0]))
    for d in range(k + 1):
        ab[k - d, d:] = A.diagonal(d)
    return solveh_banded(ab, rhs, lower=False, check_finite=False)


def smooth(
    t: object, Y: object, *, bandwidth: float | str = DEFAULT_BANDWIDTH, ends: str = "rest"
) -> Smoothed:
    """Smooth ``Y`` (N, J) sampled at ``t`` (N,) and estimate its derivatives.

    Parameters
    ----------
    t : array_like, shape (N,)
        Strictly increasing sample times in seconds (uneven spacing allowed), N >= 5.
    Y : array_like, shape (N, J) or (N,)
        Samples (joint units).
    bandwidth : float or "gcv"
        Smoothing bandwidth as a fraction of the duration (0 interpolates), or ``"gcv"``
        for generalised cross-validation per joint (slow; natural ends only).
    ends : {"rest", "free"}
        ``"rest"``: the spline has zero velocity at both ends (a demonstration that starts
        and ends at rest; the end values are then averages of the samples near the ends
        rather than pulled by the neighbouring motion). ``"free"``: natural boundary
        conditions (zero curvature at the ends).

    Returns
    -------
    Smoothed
        Positions, velocities and accelerations at ``t``, and the spline.

    Raises
    ------
    ValueError
        Bad samples (see :func:`check_samples`), bandwidth or ends.
    """
    t, Y = check_samples(t, Y)
    if ends not in ENDS:
        raise ValueError(f"ends: expected one of {ENDS}, got {ends!r}")
    if isinstance(bandwidth, str):
        if bandwidth != "gcv":
            raise ValueError(f"bandwidth: expected a number or 'gcv', got {bandwidth!r}")
        if ends != "free":
            raise ValueError("bandwidth: 'gcv' is only available with ends='free'")
        splines = [make_smoothing_spline(t, Y[:, j]) for j in range(Y.shape[1])]
        # one vector-valued spline sharing the knots (make_smoothing_spline uses t as knots)
        coef = np.stack([s.c for s in splines], axis=1)
        spline = BSpline(splines[0].t, coef, splines[0].k)
    else:
        if not (np.isfinite(bandwidth) and bandwidth >= 0):
            raise ValueError(f"bandwidth: must be a non-negative finite number, got {bandwidth!r}")
        lam = smoothing_lambda(t, float(bandwidth))
        if lam == 0:
            spline = CubicSpline(t, Y, axis=0, bc_type="natural" if ends == "free" else "clamped")
        else:
            max_knots = int(np.ceil(KNOTS_PER_BANDWIDTH / bandwidth))
            spline = smoothing_spline(t, Y, lam, order=ORDER, ends=ends, max_knots=max_knots)
    return Smoothed(t=t, y=spline(t), yd=spline(t, 1), ydd=spline(t, 2), spline=spline)
