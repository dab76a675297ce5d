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
(eq. 8) is ``r_i = sum_k w_ki r_ki / sum_k w_ki`` over the RFs with ``w_ki > w_cutoff``.
Unlike the per-RF cost of the batch metric passes (``docs/decisions.md``, LWPPR
decision 4) an RF that spreads into the phase where ``v ~ 0`` gains nothing from the
small errors there: only the blend's error counts.

Why a block: ``f_target`` comes from the smoothed demonstration, so its errors are
correlated over the smoother's span and plain leave-one-out (``m = 0``) keeps preferring
narrower RFs down to the sample spacing (h-block cross-validation, Burman, Chow & Nolan
1994). :func:`block_half_width` takes ``m`` = :data:`LOO_BLOCK` smoothing bandwidths.

:func:`fit_width` minimises ``PRESS(c) = sum_i r_i^2`` over a scale ``c`` of
``init_D`` (bounded Brent search on ``ln c`` in ``+-ln 100``,
:func:`scipy.optimize.minimize_scalar`). Each trial allocates the RFs the batch fit would
for that metric (the allocation by ``w_gen`` depends on it) and evaluates PRESS in one
``O(n)`` pass (:func:`dmp_lwppr.primitive._kernels_width.block_press`), without building
a regressor; the joint's :meth:`LWPPR.fit <dmp_lwppr.lwppr.regressor.LWPPR.fit>` then
runs once, with ``init_D * c``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from dmp_lwppr.primitive.constants import DEFAULT_BANDWIDTH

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
    bw = DEFAULT_BANDWIDTH if bandwidth == "gcv" else float(bandwidth)
    return int(round(LOO_BLOCK * bw * (n - 1)))


def fit_width(
    x: np.ndarray, v: np.ndarray, f: np.ndarray, params: Mapping[str, Any], half: int = 0
) -> tuple[Any, float]:
    """One joint's forcing term with ``init_D`` scaled to minimise the blend's PRESS.

    Parameters
    ----------
    x : ndarray, shape (n, 1)
        Kernel input of the RFs, in time order (monotone).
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

    Raises
    ------
    ValueError
        If ``x`` is not monotone or ``init_D`` is not a positive scalar.
    """
    # the regressor and its kernels load with the first fit, as in Primitive.fit
    from scipy.optimize import minimize_scalar

    from dmp_lwppr.lwppr._layout import _qcut
    from dmp_lwppr.lwppr.regressor import LWPPR
    from dmp_lwppr.primitive._kernels_width import block_press

    est = LWPPR(**params)
    xs, (nx, nu, no) = x[:, 0], _norms(est, x, v, f)
    steps = np.diff(xs)
    if not (np.all(steps >= 0) or np.all(steps <= 0)):
        raise ValueError("fit_width: x must be monotone (the learning samples in time order)")
    d0 = params.get("init_D")
    if isinstance(d0, bool) or not isinstance(d0, (int, float)) or not d0 > 0:
        raise ValueError(f"init_D: rf_width='loo' needs a positive scalar, got {d0!r}")
    args = (xs / nx, v[:, 0] / nu, f / no)
    cuts = (_qcut(float(est.w_gen)), _qcut(float(est.w_cutoff)), float(est.init_S2), int(half))
    trials: dict[float, float] = {}

    def cost(log_c: float) -> float:
        trials[log_c] = float(block_press(*args, math.sqrt(d0 * math.exp(log_c)), *cuts))
        return trials[log_c]

    minimize_scalar(cost, bounds=(-LOG_SCALE_BOUND, LOG_SCALE_BOUND), method="bounded",
                    options={"xatol": LOG_SCALE_TOL})  # fmt: skip
    c = math.exp(min(trials, key=trials.__getitem__))  # the last trial need not be best
    return LWPPR(**{**params, "init_D": d0 * c}).fit(x, f, U=v), c


def _norms(est: Any, x: np.ndarray, v: np.ndarray, f: np.ndarray) -> tuple[float, float, float]:
    """``norm_in``, ``norm_u``, ``norm_out`` the batch fit of ``est`` will use (scalars)."""
    from dmp_lwppr.lwppr._params import scales

    n_in, n_u, n_out = scales(est, (1, 1, 1), True, (x, v, f))
    return float(n_in[0]), float(n_u[0]), float(n_out[0])
