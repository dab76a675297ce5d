r"""The forcing term's RF width chosen by the leave-out error of its prediction.

Issue 12 point 3: a batch fit that needs no hand-set ``init_D``. For a batch fit with a
fixed metric, each RF ``k`` of a joint's forcing term (split mode, no intercept) is a
weighted ridge least-squares fit of ``y = beta_k u`` in normalised units (``u = v /
norm_u``, ``y = f_target / norm_out``, ridge ``S2 = init_S2``)::

    w_ki  = exp(-0.5 D_k (x_i - c_k)^2)                              (eq. 1)
    S_k   = sum_i w_ki u_i^2 + S2,   beta_k = sum_i w_ki u_i y_i / S_k,   e_ki = y_i - beta_k u_i

Refitting RF ``k`` without the block ``B_i = {j : |j - i| <= m}`` of samples around
``i`` (Sherman-Morrison on the rank-one fit) gives its residual at ``i``::

    r_ki = e_ki + u_i sum_{j in B_i} w_kj u_j e_kj / (S_k - sum_{j in B_i} w_kj u_j^2)

(``m = 0``: ``e_ki / (1 - h_ki)``, ``h_ki = w_ki u_i^2 / S_k``, exact leave-one-out).
With the RFs themselves held fixed, the leave-out residual of the blended prediction
(eq. 8) is ``r_i = sum_k w_ki r_ki / sum_k w_ki`` over the RFs with ``w_ki > w_cutoff``
(:func:`combined_loo_residuals`). Unlike the per-RF cost of the batch metric passes
(``docs/decisions.md``, LWPPR decision 4) an RF that spreads into the phase where
``v ~ 0`` gains nothing from the small errors there: only the blend's error counts.

Why a block: ``f_target`` comes from the smoothed demonstration, so its errors are
correlated over the smoother's span and plain leave-one-out (``m = 0``) keeps preferring
narrower RFs down to the sample spacing (h-block cross-validation, Burman, Chow & Nolan
1994). :func:`block_half_width` takes ``m`` = :data:`LOO_BLOCK` smoothing bandwidths.

:func:`fit_width` minimises ``PRESS(c) = sum_i r_i^2`` over a scale ``c`` of
``init_D`` (bounded Brent search on ``ln c`` in ``+-ln 100``,
:func:`scipy.optimize.minimize_scalar`); each trial is a full :meth:`LWPPR.fit
<dmp_lwppr.lwppr.regressor.LWPPR.fit>` (allocation by ``w_gen`` depends on the metric),
and the fit of the best trial is returned.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

#: Bounds of ``ln c`` (the scale of ``init_D``): a factor 100 either way.
LOG_SCALE_BOUND = math.log(100.0)
#: Tolerance of the search on ``ln c`` (a 10 % change of the width ``1 / sqrt(D)``).
LOG_SCALE_TOL = 0.2
#: Half-width of the left-out block, in smoothing bandwidths.
LOO_BLOCK = 2.0


def block_half_width(bandwidth: float | str, n: int) -> int:
    """Half-width ``m`` (samples) of the left-out block for ``n`` learning samples.

    ``m = round(LOO_BLOCK * bandwidth * (n - 1))``: ``bandwidth`` is the smoothing
    bandwidth as a fraction of the duration (``"gcv"``: the default bandwidth), the
    learning samples spanning the duration about evenly.
    """
    from dmp_lwppr.primitive.constants import DEFAULT_BANDWIDTH

    bw = DEFAULT_BANDWIDTH if bandwidth == "gcv" else float(bandwidth)
    return int(round(LOO_BLOCK * bw * (n - 1)))


def _window_sums(A: np.ndarray, half: int) -> np.ndarray:
    """``out[:, i] = sum_{|j - i| <= half} A[:, j]`` (rows (K, n), the window clipped)."""
    n = A.shape[1]
    c = np.concatenate([np.zeros((A.shape[0], 1)), np.cumsum(A, axis=1)], axis=1)
    idx = np.arange(n)
    return c[:, np.minimum(idx + half + 1, n)] - c[:, np.maximum(idx - half, 0)]


def combined_loo_residuals(
    x: np.ndarray,
    u: np.ndarray,
    y: np.ndarray,
    centers: np.ndarray,
    D: np.ndarray,
    ridge: float,
    w_cutoff: float,
    half: int = 0,
) -> np.ndarray:
    """Exact leave-out residuals of the blended prediction (eq. 8), RFs held fixed.

    Parameters
    ----------
    x : ndarray, shape (n,)
        Kernel input of the samples (in their time order).
    u : ndarray, shape (n,)
        Regression input (normalised).
    y : ndarray, shape (n,)
        Targets (normalised).
    centers : ndarray, shape (K,)
        RF centres, kernel-input units.
    D : ndarray, shape (K,)
        RF metrics, 1 / kernel-input unit^2.
    ridge : float
        Ridge ``init_S2`` of each local fit (normalised units), >= 0.
    w_cutoff : float
        Activations at or below it are left out of the blend.
    half : int, default 0
        Half-width (samples) of the block left out around each sample: 0 is
        leave-one-out, ``m`` leaves out samples ``i - m .. i + m`` (h-block
        cross-validation, for targets whose errors are correlated over ``m`` samples).

    Returns
    -------
    ndarray, shape (n,)
        ``r_i = sum_k w_ki r_ki / sum_k w_ki`` with ``r_ki`` the residual at ``i`` of RF
        ``k`` refitted without the block ``B_i``: by Sherman-Morrison on the rank-one
        local fit, ``r_ki = e_ki + u_i sum_{B_i} w_kj u_j e_kj / (S_k - sum_{B_i} w_kj
        u_j^2)``, ``S_k = sum_j w_kj u_j^2 + ridge`` (``e_ki / (1 - h_ki)`` for ``half =
        0``). NaN where no RF is active, ``inf`` where an active RF has no sample left.
    """
    W = np.exp(-0.5 * D[:, None] * (x[None, :] - centers[:, None]) ** 2)  # (K, n)
    W = np.where(W > w_cutoff, W, 0.0)
    S = W @ (u * u) + ridge
    beta = (W @ (u * y)) / S
    E = y[None, :] - beta[:, None] * u[None, :]
    num = _window_sums(W * E * u[None, :], half)
    den = S[:, None] - _window_sums(W * (u * u)[None, :], half)
    with np.errstate(divide="ignore", invalid="ignore"):
        R = E + u[None, :] * num / den
        loo = np.where(W > 0, W * R, 0.0)
        return loo.sum(axis=0) / W.sum(axis=0)


def _press(reg: Any, x: np.ndarray, v: np.ndarray, f: np.ndarray, half: int = 0) -> float:
    """``sum_i r_i^2`` of a fitted one-output LWPPR, normalised units (inf if undefined)."""
    lm = reg.local_models()
    nu, no = float(reg.norm_u_[0]), float(reg.norm_out_[0])
    ridge = float(reg.init_S2)
    r = combined_loo_residuals(x, v / nu, f / no, lm.centers[:, 0], lm.D[:, 0, 0],
                               ridge, float(lm.w_cutoff), half)  # fmt: skip
    r = r[~np.isnan(r)]  # samples with no active RF: predicted 0 with or without them
    total = float(np.sum(r * r))
    return total if math.isfinite(total) else math.inf


def fit_width(
    x: np.ndarray, v: np.ndarray, f: np.ndarray, params: Mapping[str, Any], half: int = 0
) -> tuple[Any, float]:
    """One joint's forcing term with ``init_D`` scaled to minimise the blend's PRESS.

    Parameters
    ----------
    x : ndarray, shape (n, 1)
        Kernel input of the RFs.
    v : ndarray, shape (n, 1)
        Regression input (joint units per unit of tau).
    f : ndarray, shape (n,)
        ``f_target``.
    params : mapping
        LWPPR parameters; ``init_D`` (a scalar) is the centre of the search bracket
        ``init_D * exp(+-LOG_SCALE_BOUND)``.
    half : int, default 0
        Half-width of the left-out block, samples (:func:`block_half_width`).

    Returns
    -------
    reg : LWPPR
        Fitted with ``init_D * c``.
    c : float
        The chosen scale.
    """
    from scipy.optimize import minimize_scalar

    from dmp_lwppr.lwppr.regressor import LWPPR

    d0 = float(params["init_D"])
    xs, vs = x[:, 0], v[:, 0]
    fits: dict[float, tuple[float, Any]] = {}

    def cost(log_c: float) -> float:
        reg = LWPPR(**{**params, "init_D": d0 * math.exp(log_c)})
        reg.fit(x, f, U=v)
        fits[log_c] = (_press(reg, xs, vs, f, half), reg)
        return fits[log_c][0]

    minimize_scalar(cost, bounds=(-LOG_SCALE_BOUND, LOG_SCALE_BOUND), method="bounded",
                    options={"xatol": LOG_SCALE_TOL})  # fmt: skip
    best = min(fits, key=lambda k: fits[k][0])  # the search's last trial need not be best
    return fits[best][1], math.exp(best)
