"""The constructor parameters of :class:`~dmp_lwppr.lwppr.regressor.LWPPR`.

Their names and kinds (which drive ``get_params``, the HDF5 attributes and their reading
back), their checks, the default normalisation scales, and the parameter vector ``P`` the
kernels read (indices ``P_*`` of :mod:`dmp_lwppr.lwppr._layout`).

Default scales: a column's scale ``s`` is its standard deviation in the first training
call (its largest magnitude rounded up to a power of ten when that call has one row or
the column is constant); the default 1 is replaced by ``s`` when ``s > 1e6``, or when
``s < 1e-6`` for every column of the input.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from dmp_lwppr._validation import as_float_array, positive, positive_array
from dmp_lwppr.lwppr import _kernels as kr
from dmp_lwppr.lwppr._layout import P_FRESH, P_PLS_SHRINK

if TYPE_CHECKING:  # pragma: no cover
    from dmp_lwppr.lwppr.regressor import LWPPR

PARAM_NAMES = (
    "init_D",
    "init_alpha",
    "w_gen",
    "w_prune",
    "init_lambda",
    "final_lambda",
    "tau_lambda",
    "diag_only",
    "update_D",
    "meta",
    "meta_rate",
    "penalty",
    "norm_in",
    "norm_u",
    "norm_out",
    "intercept",
    "w_cutoff",
    "min_data",
    "max_iter",
    "tol",
    "init_S2",
    "ard",
    "metric_error",
    "max_rfs",
    "metric_lambda",
    "fit_metric_passes",
    "n_projections",
    "add_threshold",
    "metric_floor",
    "refused_step_keeps_rate",
    "local_model",
    "slope_interval",
    "metric_start",
    "shared_rfs",
    "split_ratio",
    "pls_shrink",
    "fresh_rates",
    "alloc_ratio",
)
ARRAY_PARAMS = ("init_D", "norm_in", "norm_u", "norm_out")
BOOL_PARAMS = (
    "diag_only",
    "update_D",
    "meta",
    "intercept",
    "ard",
    "refused_step_keeps_rate",
    "shared_rfs",
    "fresh_rates",
)
INT_PARAMS = ("max_iter", "max_rfs", "fit_metric_passes", "n_projections", "slope_interval")
STR_PARAMS = ("metric_error", "local_model")
#: The values a schema-1 file (which has no such attribute) was trained with.
SCHEMA1_VALUES: dict[str, Any] = {
    "metric_error": "hat",
    "max_rfs": 10_000,
    "metric_lambda": 0.995,
    "fit_metric_passes": 0,
    "n_projections": 0,
    "add_threshold": 0.0,
    "metric_floor": 0.0,
    "refused_step_keeps_rate": False,
    "local_model": "moments",
    "slope_interval": 1,
    "metric_start": 0.1,
    "shared_rfs": False,
    "split_ratio": 0.0,
    "pls_shrink": 0.0,
    "fresh_rates": False,
    "alloc_ratio": 0.0,
}
METRIC_ERRORS = ("prequential", "hat", "cooperative")
#: The forgetting factors and metric start of the defaults before decision 5w (a young
#: RF's memory of ~1000 samples, LWPR's metric start n_data (1 - init_lambda) > 0.1): the
#: rule the inverse kinematics and inverse dynamics learners and the benchmark's tuned
#: settings were measured with, which they pin.
LONG_MEMORY_RULE: dict[str, Any] = {
    "init_lambda": 0.999,
    "metric_lambda": 0.99,
    "metric_start": 0.1,
}
#: Every default that decision 5w changed, at its value before 5w.
DEFAULTS_BEFORE_5W: dict[str, Any] = {**LONG_MEMORY_RULE, "w_gen": 0.1, "meta_rate": 250.0}
#: ``"moments"``: discounted moments, PPLS EM or PLS on them (O(d_u^2) per RF update);
#: ``"incremental_pls"``: LWPR's per-projection statistics (O(R d_u), docs/decisions.md
#: LWPPR 5t, :mod:`dmp_lwppr.lwppr._kernels_ipls`).
LOCAL_MODELS = ("moments", "incremental_pls")
#: A scale estimated from data replaces the unit default only outside this range, so that
#: data in natural units keep ``norm = 1`` (and the meaning of ``init_D``).
AUTO_NORM_RANGE = (1e-6, 1e6)

#: Initial PPLS noise variances (normalised units): a small output noise and unit
#: projection noises, so that the first E-steps attribute the residual to ``z``.
INIT_PSI_Y = 1e-2
INIT_PSI_Z = 1.0
#: LWPR's safeguard on one metric step (normalised units).
MAX_STEP = 0.1
#: ``split_ratio`` (eq. SP1): a split RF's ``D_rr`` times ``SPLIT_SHRINK`` along its inputs
#: with ``D_rr >= SPLIT_REL max_j D_jj``, and only from an RF with ``W > SPLIT_DATA (d_u +
#: intercept)`` (docs/decisions.md LWPPR 5v).
SPLIT_SHRINK = 4.0
SPLIT_DATA = 10.0
SPLIT_REL = 0.5
#: ``alloc_ratio`` (eq. AL1 of :mod:`~dmp_lwppr.lwppr._kernels_alloc`): no new RF where an
#: RF centre has an activation above ``ALLOC_W`` in the new RF's metric, nor where the
#: most activated RF is not ``ALLOC_WIDE`` times wider (in ``M_ii^2``) than the trusted
#: RFs' median along some input whose median is at least ``ALLOC_REL`` times the largest
#: (docs/decisions.md LWPPR 5z).
ALLOC_W = 0.3
ALLOC_WIDE = 4.0
ALLOC_REL = 0.5


def _in_range(est: LWPPR, names: tuple[str, ...], lo_open: bool) -> None:
    """Each parameter in ``names`` in [0, 1] (``(0, 1]`` when ``lo_open``)."""
    for name in names:
        v = float(getattr(est, name))
        if not ((0.0 < v) if lo_open else (0.0 <= v)) or not v <= 1.0:
            what = "(0, 1]" if lo_open else "[0, 1]"
            raise ValueError(f"{name}: must be in {what}, got {getattr(est, name)!r}")


def check_scalars(est: LWPPR) -> None:
    """Check the scalar parameters read before the metric and the scales.

    Raises
    ------
    ValueError
        Naming the first parameter out of range and its value.
    """
    if est.metric_error not in METRIC_ERRORS:
        raise ValueError(
            f"metric_error: expected one of {METRIC_ERRORS}, got {est.metric_error!r}"
        )
    if est.local_model not in LOCAL_MODELS:
        raise ValueError(f"local_model: expected one of {LOCAL_MODELS}, got {est.local_model!r}")
    if not isinstance(est.max_rfs, (int, np.integer)) or int(est.max_rfs) < 1:
        raise ValueError(f"max_rfs: must be an integer >= 1, got {est.max_rfs!r}")
    positive("init_alpha", est.init_alpha)
    positive("meta_rate", est.meta_rate)
    positive("penalty", est.penalty, allow_zero=True)
    _in_range(est, ("w_gen", "w_prune", "w_cutoff"), lo_open=False)
    if not float(est.w_cutoff) < float(est.w_gen):
        raise ValueError(f"w_cutoff: must be below w_gen={est.w_gen!r}, got {est.w_cutoff!r}")
    _in_range(est, ("init_lambda", "final_lambda", "tau_lambda"), lo_open=True)
    if int(est.max_iter) < 1:
        raise ValueError(f"max_iter: must be >= 1, got {est.max_iter!r}")
    positive("tol", est.tol, allow_zero=True)
    if (
        est.shared_rfs
        and est.update_D
        and (float(est.w_prune) < 1.0 or est.local_model != "moments" or est.fit_metric_passes)
    ):
        raise ValueError(
            "shared_rfs: a learned shared metric needs w_prune=1.0, local_model='moments' "
            f"and fit_metric_passes=0, got w_prune={est.w_prune!r}, "
            f"local_model={est.local_model!r}, fit_metric_passes={est.fit_metric_passes!r}"
        )


def shares_rfs(est: LWPPR) -> bool:
    """Whether the outputs share one RF set (:func:`~dmp_lwppr.lwppr._model.share_moments`):
    no pruning, and a fixed metric or ``shared_rfs``."""
    return float(est.w_prune) >= 1.0 and (not est.update_D or bool(est.shared_rfs))


def metric_factor(init_D: Any, dx: int, diag_only: bool) -> np.ndarray:
    """``M0`` (d_x, d_x) upper triangular with ``M0^T M0 = init_D`` (Cholesky)."""
    D = np.asarray(init_D, dtype=float)
    if D.ndim == 0:
        D = float(D) * np.eye(dx)
    elif D.ndim == 1 and D.shape == (dx,):
        D = np.diag(D)
    elif D.shape != (dx, dx):
        raise ValueError(
            f"init_D: expected a scalar, shape ({dx},) or ({dx}, {dx}), got shape {D.shape}"
        )
    if not np.all(np.isfinite(D)) or not np.allclose(D, D.T):
        raise ValueError(f"init_D: must be finite and symmetric, got {init_D!r}")
    if diag_only and np.any(D != np.diag(np.diag(D))):
        raise ValueError("init_D: must be diagonal when diag_only=True")
    try:
        L = np.linalg.cholesky(D)
    except np.linalg.LinAlgError:
        raise ValueError(f"init_D: must be positive definite, got {init_D!r}") from None
    return np.ascontiguousarray(L.T)


def auto_scale(A: np.ndarray | None, n: int) -> np.ndarray:
    """Default normalisation of the n columns of ``A`` (rows, n) (or ones if ``A`` is None).

    A column's scale is its standard deviation (its largest magnitude rounded up to a
    power of ten when ``A`` has one row or the column is constant); a scale above
    ``AUTO_NORM_RANGE`` replaces the default 1, and so does one below it when every
    column's scale is below it (a held column beside ordinary ones keeps 1).
    """
    out = np.ones(n)
    if A is None:
        return out
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[1] != n or A.shape[0] < 1 or not np.all(np.isfinite(A)):
        return out
    sd = A.std(axis=0) if A.shape[0] > 1 else np.zeros(n)
    mag = np.abs(A).max(axis=0)
    # one row (streaming): its magnitude rounded up to a power of ten, which does not
    # depend on where in its range the first sample fell
    with np.errstate(divide="ignore"):
        mag = np.where(mag > 0, 10.0 ** np.ceil(np.log10(np.where(mag > 0, mag, 1.0))), 0.0)
    sc = np.where(sd > 0, sd, mag)
    lo, hi = AUTO_NORM_RANGE
    # a large scale is evidence of the column's units on its own; a tiny one only when the
    # whole input lives at that size (a joint held still beside moving ones keeps 1)
    far = (sc > hi) | ((sc > 0) & (sc < lo) & (sc.max() < lo))
    out[far] = sc[far]
    return out


def scale(name: str, value: Any, n: int, default: Callable[[], np.ndarray]) -> np.ndarray:
    """The scales (n,) of parameter ``name``: ``value`` (scalar or (n,)), else ``default()``.

    ``default`` is called only when ``value`` is None: the automatic scales cost a pass
    over the data (:func:`auto_scale`), which a user-given scale does not need.
    """
    if value is None:
        return default()
    a = as_float_array(name, value)
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.shape != (n,):
        raise ValueError(f"{name}: expected {n} positive finite scale(s), got {value!r}")
    return positive_array(name, a).copy()


def scales(
    est: LWPPR,
    dims: tuple[int, int, int],
    split: bool,
    data: tuple[np.ndarray, np.ndarray | None, np.ndarray] | None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``norm_in`` (d_x,), ``norm_u`` (d_u,), ``norm_out`` (n_out,) in use.

    ``dims = (d_x, d_u, n_out)``; ``data = (X, U, y)`` of the first training call sets the
    defaults (:func:`auto_scale`), without it (loading a file) they are 1.
    """
    dx, du, n_out = dims
    X0, U0, y0 = data if data is not None else (None, None, None)
    norm_in = scale("norm_in", est.norm_in, dx, lambda: auto_scale(X0, dx))
    norm_u = scale("norm_u", est.norm_u, du,
                   (lambda: auto_scale(U0, du)) if split else norm_in.copy)  # fmt: skip
    y2 = None if y0 is None else (y0.reshape(-1, 1) if y0.ndim == 1 else y0)
    norm_out = scale("norm_out", est.norm_out, n_out, lambda: auto_scale(y2, n_out))
    return norm_in, norm_u, norm_out


def min_data(est: LWPPR, du: int) -> float:
    """``n_data`` above which an RF predicts (default ``2 (d_u + intercept)``)."""
    if est.min_data is None:
        return 2.0 * (du + bool(est.intercept))
    return positive("min_data", est.min_data, allow_zero=True)


def _check_counts(est: LWPPR) -> None:
    """``fit_metric_passes``, ``n_projections`` and ``metric_lambda``."""
    if not isinstance(est.fit_metric_passes, (int, np.integer)) or est.fit_metric_passes < 0:
        raise ValueError(
            f"fit_metric_passes: must be an integer >= 0, got {est.fit_metric_passes!r}"
        )
    if not isinstance(est.n_projections, (int, np.integer)) or not (
        0 <= est.n_projections <= kr.MAX_PROJ
    ):
        raise ValueError(
            f"n_projections: must be an integer in [0, {kr.MAX_PROJ}], got {est.n_projections!r}"
        )
    _in_range(est, ("metric_lambda",), lo_open=True)
    if not isinstance(est.slope_interval, (int, np.integer)) or est.slope_interval < 1:
        raise ValueError(f"slope_interval: must be an integer >= 1, got {est.slope_interval!r}")


def kernel_params(est: LWPPR, min_data: float) -> np.ndarray:
    """The parameter vector ``P`` (NP,) of the kernels, checking the remaining parameters.

    Call after :func:`check_scalars`. ``min_data`` from :func:`min_data`.
    """
    P = np.zeros(kr.NP)
    P[kr.P_W_GEN] = est.w_gen
    P[kr.P_W_PRUNE] = est.w_prune
    P[kr.P_PRUNE] = float(float(est.w_prune) < 1.0)
    P[kr.P_W_CUTOFF] = est.w_cutoff
    P[kr.P_INIT_LAMBDA] = est.init_lambda
    P[kr.P_FINAL_LAMBDA] = est.final_lambda
    P[kr.P_TAU_LAMBDA] = est.tau_lambda
    P[kr.P_DIAG_ONLY] = float(bool(est.diag_only))
    P[kr.P_UPDATE_D] = float(bool(est.update_D))
    P[kr.P_META] = float(bool(est.meta))
    P[kr.P_META_RATE] = est.meta_rate
    P[kr.P_PENALTY] = est.penalty
    P[kr.P_INTERCEPT] = float(bool(est.intercept))
    P[kr.P_INIT_PSI_Y] = INIT_PSI_Y
    P[kr.P_INIT_PSI_Z] = INIT_PSI_Z
    P[kr.P_INIT_ALPHA] = est.init_alpha
    P[kr.P_MIN_DATA] = min_data
    P[kr.P_MAX_STEP] = MAX_STEP
    P[kr.P_INIT_S2] = positive("init_S2", est.init_S2, allow_zero=True)
    P[kr.P_ARD] = float(bool(est.ard))
    P[kr.P_PREQ] = {"prequential": 1.0, "cooperative": 3.0}.get(est.metric_error, 0.0)
    P[kr.P_MAX_RFS] = float(int(est.max_rfs))
    _check_counts(est)
    P[kr.P_METRIC_LAMBDA] = float(est.metric_lambda)
    P[kr.P_NPROJ] = float(int(est.n_projections))
    P[kr.P_ADD] = positive("add_threshold", est.add_threshold, allow_zero=True)
    mf = positive("metric_floor", est.metric_floor, allow_zero=True)
    if mf > 1.0:
        raise ValueError(f"metric_floor: must be in [0, 1], got {est.metric_floor!r}")
    P[kr.P_METRIC_FLOOR] = mf
    P[kr.P_KEEP_RATE] = float(bool(est.refused_step_keeps_rate))
    P[kr.P_LOCAL] = float(est.local_model == "incremental_pls")
    P[kr.P_SLOPE_INTERVAL] = float(int(est.slope_interval))
    P[kr.P_SPLIT] = positive("split_ratio", est.split_ratio, allow_zero=True)
    P[kr.P_SPLIT_SHRINK] = SPLIT_SHRINK
    P[kr.P_SPLIT_DATA] = SPLIT_DATA
    P[kr.P_SPLIT_REL] = SPLIT_REL
    P[P_PLS_SHRINK] = positive("pls_shrink", est.pls_shrink, allow_zero=True)
    # a copied metric starts its own rates (LWPPR 5zc); incremental PLS keeps LWPR's rule
    P[P_FRESH] = float(bool(est.fresh_rates) and est.local_model != "incremental_pls")
    P[kr.P_ALLOC] = positive("alloc_ratio", est.alloc_ratio, allow_zero=True)
    P[kr.P_ALLOC_W] = ALLOC_W
    P[kr.P_ALLOC_WIDE] = ALLOC_WIDE
    P[kr.P_ALLOC_REL] = ALLOC_REL
    # the metric starts learning once n_data (1 - init_lambda) > metric_start (LWPR: 0.1)
    ms = float(est.metric_start)
    if not 0.0 < ms < 1.0:
        raise ValueError(f"metric_start: must be in (0, 1), got {est.metric_start!r}")
    lam0 = float(est.init_lambda)
    P[kr.P_N_METRIC] = min(max(ms / (1.0 - lam0), min_data) if lam0 < 1 else 100.0, 1e3)
    return P
