"""Array layout of the LWPPR state and the helpers every kernel module shares.

Everything the kernels compute is in *normalised* units (inputs divided by ``norm_in`` /
``norm_u``, outputs by ``norm_out``); :mod:`dmp_lwppr.lwppr.regressor` does the scaling
and owns the state.

One receptive-field (RF) set (one output) is stored in five contiguous arrays, grown by
doubling on the Python side, so that the kernels loop over RFs without Python overhead:

- ``C``  (cap, 2, d_x): ``C[k, 0]`` the centre ``c_k``, ``C[k, 1]`` the diagonal of
  ``M_k`` (a copy next to the centre, so the activation of a diagonal metric reads one
  contiguous row).
- ``MM`` (cap, 4, d_x, d_x): ``MM[k, 0]`` the upper-triangular metric factor ``M_k``
  (``D_k = M_k^T M_k``), ``MM[k, 1]`` its learning rates ``alpha``, ``MM[k, 2]`` their
  logarithms (meta learning), ``MM[k, 3]`` the IDBD traces ``h``.
- ``V``  (cap, NV, d_u): per-input vectors, rows indexed by the ``V_*`` constants.
- ``S``  (cap, NS): per-RF scalars, columns indexed by the ``S_*`` constants.
- ``P``  (NP,): model parameters, indexed by the ``P_*`` constants; ``P_EENS`` and
  ``P_SWENS`` are run-time slots that streaming writes for each row (the RFs' joint
  error and activation sum of the cooperative metric rule, eq. D9); the ``P_SPLIT*``
  entries after them (RF splitting, eq. SP1 of :mod:`dmp_lwppr.lwppr._kernels_update`)
  were appended so that the earlier indices, compiled into cached kernels of other
  modules, did not move; so were the ``P_ALLOC*`` entries (error-driven allocation,
  eq. AL1 of :mod:`dmp_lwppr.lwppr._kernels_alloc`).
- ``CC`` (cap, d_u, d_u): the moments ``sum w ut ut^T`` (``local_model="moments"``;
  (cap, 0, 0) with ``"incremental_pls"``) and ``PL`` (cap, NPL, max(d_u, MAX_PROJ)): the
  per-projection statistics of the incremental PLS (rows in
  :mod:`dmp_lwppr.lwppr._kernels_ipls`; (cap, 0, 0) with ``"moments"``).

The activation of eq. (1) is ``w_k = exp(-q / 2)`` with the quadratic form ``q = (x -
c_k)^T D_k (x - c_k)`` of :func:`quad`.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from dmp_lwppr.lwppr._cache import sync_package_cache

# rows of V (per regression input m)
V_UMEAN, V_BETA, V_PSIZ, V_SZU, V_SUU, V_SZM2, V_R, V_B, V_ARD, V_SSE, V_BLO = range(11)
NV = 11
#: Rows of V in schema-1 files (before V_BLO, the slopes of r - 1 projections).
NV_SCHEMA1 = 10
# columns of S (per RF)
(
    S_W,
    S_B0,
    S_PSIY,
    S_SYY,
    S_SZY,
    S_SZZ,
    S_E,
    S_E3,
    S_LAM,
    S_NDATA,
    S_NSEEN,
    S_E2,
    S_WM,
    S_EM,
    S_E2M,
    S_NPROJ,
    S_EPR,
    S_EPRM1,
    S_NADD,
) = range(19)
NS = 19
#: Columns of S in schema-1 files (before the metric traces S_WM, S_EM, S_E2M).
NS_SCHEMA1 = 12
# planes of MM
MM_M, MM_ALPHA, MM_LOGA, MM_H = range(4)
# entries of P
(
    P_W_GEN,
    P_W_PRUNE,
    P_W_CUTOFF,
    P_INIT_LAMBDA,
    P_FINAL_LAMBDA,
    P_TAU_LAMBDA,
    P_DIAG_ONLY,
    P_UPDATE_D,
    P_META,
    P_META_RATE,
    P_PENALTY,
    P_INTERCEPT,
    P_INIT_PSI_Y,
    P_INIT_PSI_Z,
    P_INIT_ALPHA,
    P_MIN_DATA,
    P_PRUNE,
    P_MAX_STEP,
    P_INIT_S2,
    P_N_METRIC,
    P_ARD,
    P_PREQ,
    P_MAX_RFS,
    P_METRIC_LAMBDA,
    P_NPROJ,
    P_ADD,
    P_METRIC_FLOOR,
    P_KEEP_RATE,
    P_LOCAL,
    P_SLOPE_INTERVAL,
    P_EENS,
    P_SWENS,
    P_SPLIT,
    P_SPLIT_SHRINK,
    P_SPLIT_DATA,
    P_SPLIT_REL,
    P_PLS_SHRINK,
    P_FRESH,
    P_ALLOC,
    P_ALLOC_W,
    P_ALLOC_WIDE,
    P_ALLOC_REL,
) = range(42)
NP = 42
#: Largest number of PLS projections (``n_projections``).
MAX_PROJ = 8

PSI_FLOOR = 1e-12
SS_FLOOR = 1e-300

# drop cached kernels compiled from other sources before any kernel is loaded
sync_package_cache()
_jit = nb.njit(cache=True, fastmath=False, nogil=True)


@_jit
def all_finite(X, U, Yt):
    """Whether every value of X (n, d_x), U (n, d_u) and Yt (n_out, n) is finite."""
    for i in range(X.shape[0]):
        for j in range(X.shape[1]):
            if not np.isfinite(X[i, j]):
                return False
        for j in range(U.shape[1]):
            if not np.isfinite(U[i, j]):
                return False
    for o in range(Yt.shape[0]):
        for i in range(Yt.shape[1]):
            if not np.isfinite(Yt[o, i]):
                return False
    return True


@_jit
def _qcut(wcut):
    """``w > wcut`` is ``q < -2 log(wcut)`` for ``w = exp(-q / 2)``."""
    return -2.0 * math.log(wcut) if wcut > 0.0 else np.inf


# The quadratic forms are inlined at numba-IR level: they run K x n times per batch fit,
# and an out-of-line call costs more than its few flops (array arguments are
# reference-counted per call). Loops over samples call the diagonal or the full form
# chosen once outside the loop: with the branch inside, the loop is not optimised
# (``docs/decisions.md``, LWPPR 6).
_inline = nb.njit(cache=True, fastmath=False, nogil=True, inline="always")


@_inline
def quad_diag(X, i, C, k):
    """``(x_i - c_k)^T D_k (x_i - c_k)`` for a diagonal metric (``C[k, 1]`` = diag of M)."""
    q = 0.0
    for j in range(X.shape[1]):
        a = C[k, 1, j] * (X[i, j] - C[k, 0, j])
        q += a * a
    return q


@_inline
def quad_full(X, i, C, MM, k):
    """``(x_i - c_k)^T M_k^T M_k (x_i - c_k)`` for an upper-triangular ``M_k = MM[k, 0]``."""
    d = X.shape[1]
    q = 0.0
    for r in range(d):
        a = 0.0
        for j in range(r, d):
            a += MM[k, 0, r, j] * (X[i, j] - C[k, 0, j])
        q += a * a
    return q


@_inline
def quad(X, i, C, MM, k, diag):
    """``(x_i - c_k)^T D_k (x_i - c_k)`` (the exponent of eq. 1 times -2), no array views."""
    if diag:
        return quad_diag(X, i, C, k)
    return quad_full(X, i, C, MM, k)


@_inline
def rf_error(k, u, y, V, S, intercept):
    """``y - yhat_k(u)``, RF ``k``'s local model (eq. 2) error on ``(u, y)`` with its
    current means and slopes: before its update, the prequential error of eq. D7."""
    e = y - (S[k, S_B0] if intercept else 0.0)
    for m in range(u.shape[0]):
        e -= V[k, V_BETA, m] * (u[m] - (V[k, V_UMEAN, m] if intercept else 0.0))
    return e
