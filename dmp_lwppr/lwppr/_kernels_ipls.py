r"""Numba kernels of the incremental PLS local model (``local_model="incremental_pls"``).

LWPR's local model (Vijayakumar, D'Souza & Schaal 2005, Table 2; LWPR 1.2.6,
``lwpr_aux_update_regression`` and ``lwpr_aux_check_add_projection``): instead of the
moments ``C = sum w ut ut^T`` (O(d_u^2) per update) an RF keeps, for each of its ``R``
projections ``j = 0..R-1``, O(d_u) statistics, all discounted by the projection's
forgetting factor ``lambda_j`` (normalised units, ``ut = u - ubar``, ``yt = y - b0``).

Projection of a centred input (eq. IP1)
    ``z_0 = ut``; ``s_j = U_j^T z_j``; ``z_{j+1} = z_j - s_j P_j``.
Update with one sample of weight ``w`` (eq. IP2), ``s_j, z_j`` from IP1 with the old
``U, P``, targets ``t_0 = yt``, ``t_j = yt - sum_{i<j} beta_i s_i``:
    ``SXY_j <- (0.9 + 0.1 lambda_j) SXY_j + w t_j z_j``, ``U_j = SXY_j / |SXY_j|``;
    ``SS_j <- lambda_j SS_j + w s_j^2``, ``SY_j <- lambda_j SY_j + w s_j t_j``,
    ``SX_j <- lambda_j SX_j + w s_j z_j``; ``beta_j = SY_j / SS_j``, ``P_j = SX_j / SS_j``.
Prediction (eq. IP3): ``yhat = b0 + sum_j beta_j s_j`` with ``s`` from IP1 (the last
projection only once it has ``n_data_R-1 > min_data``). IP1 is linear in ``ut``:
``s_j = a_j^T ut`` with ``a_0 = U_0``, ``a_j = U_j - sum_{i<j} (U_j^T P_i) a_i``, so the
RF's slopes ``beta = sum_j beta_j a_j`` (``V_BETA``, O(R^2 d_u) per update) and every
prediction kernel of the moments model applies unchanged.
Adding a projection (eq. IP4, LWPR's rule): when ``R < min(d_u, MAX_PROJ)``,
``E_R-1 / W_R-1 < add_threshold E_R-2 / W_R-2`` (``E_j = sum w (yt - sum_{i<=j} beta_i
s_i)^2`` the prequential error of j+1 projections, ``E_-1 = sum w yt^2``), ``n_data_R-1 >
0.99 n_data_0`` and ``n_data_R-1 (1 - lambda_R-1) > 0.5``; the new projection starts at
``U = e_R``, ``SX = 0``, ``SS = max(init_S2, 1e-10)``, ``lambda = init_lambda``. As in LWPR
(whose stored ``P = SX / SS`` becomes ``~0`` after an RF's first update, where ``ut ~ 0``
because the means start at that sample), ``P_j = SX_j / SS_j`` carries no prior towards
``e_j``; with this start a model given LWPR's parameter values reproduces LWPR 1.2.6
(docs/decisions.md LWPPR 5v).

Layout of ``PL[k]`` (rows ``PL_*``): rows ``PL_SXY + j``, ``PL_U + j``, ``PL_SX + j``
(``j < MAX_PROJ``, the first ``d_u`` columns) the vectors of projection j; the scalar
rows ``PL_SS ... PL_E0`` hold projection j in column j (``PL_E0`` in column 0). No
d_u x d_u array: ``PL`` is (cap, NPL, max(d_u, MAX_PROJ)), ``CC`` is (cap, 0, 0).
"""

from __future__ import annotations

import math

import numpy as np

from dmp_lwppr.lwppr._layout import (
    MAX_PROJ,
    P_ADD,
    P_INIT_LAMBDA,
    P_INIT_S2,
    P_INTERCEPT,
    P_MIN_DATA,
    P_NPROJ,
    S_B0,
    S_NDATA,
    S_NPROJ,
    V_BETA,
    V_UMEAN,
    _jit,
)

PL_SXY = 0
PL_U = MAX_PROJ
PL_SX = 2 * MAX_PROJ
(PL_SS, PL_SY, PL_BETA, PL_SW, PL_ND, PL_ECV, PL_LAM, PL_H, PL_R, PL_E0) = range(
    3 * MAX_PROJ, 3 * MAX_PROJ + 10
)
NPL = 3 * MAX_PROJ + 10
#: Smallest initial ``SS_j`` (LWPR's default ``init_S2``).
SS_MIN = 1e-10


def pl_width(du: int) -> int:
    """Columns of ``PL``: ``max(d_u, MAX_PROJ)``."""
    return max(du, MAX_PROJ)


@_jit
def _reset_projection(k, j, PL, P, du):
    """Projection ``j`` of RF ``k`` as LWPR starts it: ``U = e_j``, ``SX = 0`` (IP4)."""
    s0 = P[P_INIT_S2] if P[P_INIT_S2] > SS_MIN else SS_MIN
    for m in range(du):
        e = 1.0 if m == j else 0.0
        PL[k, PL_SXY + j, m] = 0.0
        PL[k, PL_U + j, m] = e
        PL[k, PL_SX + j, m] = 0.0
    PL[k, PL_SS, j] = s0
    PL[k, PL_SY, j] = 0.0
    PL[k, PL_BETA, j] = 0.0
    PL[k, PL_SW, j] = 1e-10
    PL[k, PL_ND, j] = 0.0
    PL[k, PL_ECV, j] = 0.0
    PL[k, PL_LAM, j] = P[P_INIT_LAMBDA]
    PL[k, PL_H, j] = 0.0
    PL[k, PL_R, j] = 0.0


@_jit
def ipls_init(k, S, PL, P, du):
    """Projection statistics of a new RF ``k``: ``max(1, n_projections)`` projections."""
    for r in range(PL.shape[1]):
        for m in range(PL.shape[2]):
            PL[k, r, m] = 0.0
    R = int(P[P_NPROJ])
    R = max(1, min(R, du, MAX_PROJ))
    for j in range(R):
        _reset_projection(k, j, PL, P, du)
    S[k, S_NPROJ] = float(R)


@_jit
def project(k, PL, ut, R, z, s):
    """Eq. IP1: ``s[j] = U_j^T z_j`` and the residual inputs ``z[j]`` (``z[0] = ut``)."""
    du = ut.shape[0]
    for m in range(du):
        z[0, m] = ut[m]
    for j in range(R):
        sj = 0.0
        for m in range(du):
            sj += PL[k, PL_U + j, m] * z[j, m]
        s[j] = sj
        if j + 1 < R:
            inv = 1.0 / PL[k, PL_SS, j]
            for m in range(du):
                z[j + 1, m] = z[j, m] - sj * PL[k, PL_SX + j, m] * inv


@_jit
def n_used(k, S, PL, P):
    """Projections the prediction uses: R, or R - 1 while the last is untrusted (IP3)."""
    R = int(S[k, S_NPROJ])
    if R > 1 and PL[k, PL_ND, R - 1] <= P[P_MIN_DATA]:
        return R - 1
    return R


@_jit
def effective_slopes(k, V, S, PL, P, du, a):
    """``V_BETA = sum_j beta_j a_j`` over the used projections (IP3); ``a`` (MAX_PROJ, d_u)."""
    Ru = n_used(k, S, PL, P)
    for m in range(du):
        V[k, V_BETA, m] = 0.0
    for j in range(Ru):
        for m in range(du):
            a[j, m] = PL[k, PL_U + j, m]
        for i in range(j):
            c = 0.0
            for m in range(du):
                c += PL[k, PL_U + j, m] * PL[k, PL_SX + i, m]
            c /= PL[k, PL_SS, i]
            for m in range(du):
                a[j, m] -= c * a[i, m]
        bj = PL[k, PL_BETA, j]
        for m in range(du):
            V[k, V_BETA, m] += bj * a[j, m]


@_jit
def update_projections(k, ut, yt, w, PL, R, z, s, ecv):
    """Eq. IP2 for every projection of RF ``k``; ``ecv[j]`` the error of j + 1 projections.

    ``z, s`` (from :func:`project` with the old projections) are read; ``ecv`` (MAX_PROJ,)
    receives ``yt - sum_{i<=j} beta_i s_i`` (old ``beta``, the prequential errors of IP4).
    """
    du = ut.shape[0]
    acc = 0.0
    for j in range(R):
        acc += PL[k, PL_BETA, j] * s[j]
        ecv[j] = yt - acc
    for j in range(R):
        lam = PL[k, PL_LAM, j]
        PL[k, PL_SW, j] = lam * PL[k, PL_SW, j] + w
        t = yt if j == 0 else ecv[j - 1]
        lslow = 0.9 + 0.1 * lam
        wt = w * t
        nrm = 0.0
        for m in range(du):
            v = lslow * PL[k, PL_SXY + j, m] + wt * z[j, m]
            PL[k, PL_SXY + j, m] = v
            nrm += v * v
        if nrm > 1e-24:
            inv = 1.0 / math.sqrt(nrm)
            for m in range(du):
                PL[k, PL_U + j, m] = PL[k, PL_SXY + j, m] * inv
        ws = w * s[j]
        PL[k, PL_SS, j] = lam * PL[k, PL_SS, j] + ws * s[j]
        PL[k, PL_SY, j] = lam * PL[k, PL_SY, j] + ws * t
        for m in range(du):
            PL[k, PL_SX + j, m] = lam * PL[k, PL_SX + j, m] + ws * z[j, m]
        PL[k, PL_BETA, j] = PL[k, PL_SY, j] / PL[k, PL_SS, j]


@_jit
def error_traces(k, yt, w, PL, R, ecv):
    """Discounted prequential errors ``E_j`` (and ``E_-1 = sum w yt^2``) of IP4."""
    lam0 = PL[k, PL_LAM, 0]
    PL[k, PL_E0, 0] = lam0 * PL[k, PL_E0, 0] + w * yt * yt
    for j in range(R):
        PL[k, PL_ECV, j] = PL[k, PL_LAM, j] * PL[k, PL_ECV, j] + w * ecv[j] * ecv[j]


@_jit
def maybe_add_projection(k, S, PL, P, du):
    """LWPR's rule IP4: one more projection when the last one halved the error enough.

    Returns True if a projection was added.
    """
    R = int(S[k, S_NPROJ])
    if R >= du or R >= MAX_PROJ:
        return False
    j = R - 1
    mse = PL[k, PL_ECV, j] / PL[k, PL_SW, j] + 1e-10
    if j == 0:
        prev = PL[k, PL_E0, 0] / PL[k, PL_SW, 0] + 1e-10
    else:
        prev = PL[k, PL_ECV, j - 1] / PL[k, PL_SW, j - 1] + 1e-10
    nd = PL[k, PL_ND, j]
    if (
        mse < P[P_ADD] * prev
        and nd > 0.99 * PL[k, PL_ND, 0]
        and nd * (1.0 - PL[k, PL_LAM, j]) > 0.5
    ):
        _reset_projection(k, R, PL, P, du)
        S[k, S_NPROJ] = float(R + 1)
        return True
    return False


@_jit
def update_means(k, u, y, w, V, S, PL, P, ut):
    """LWPR's weighted means with ``lambda_0``; ``ut = u - ubar`` (new); returns ``yt``."""
    du = u.shape[0]
    if P[P_INTERCEPT] <= 0.5:
        for m in range(du):
            ut[m] = u[m]
        return y
    swl = PL[k, PL_SW, 0] * PL[k, PL_LAM, 0]
    f = w / (swl + w)
    for m in range(du):
        V[k, V_UMEAN, m] += f * (u[m] - V[k, V_UMEAN, m])
        ut[m] = u[m] - V[k, V_UMEAN, m]
    S[k, S_B0] += f * (y - S[k, S_B0])
    return y - S[k, S_B0]


@_jit
def anneal(k, S, PL, R, tau, final):
    """``n_data_j <- lambda_j n_data_j + 1`` and ``lambda_j`` annealed, every projection."""
    for j in range(R):
        lam = PL[k, PL_LAM, j]
        PL[k, PL_ND, j] = lam * PL[k, PL_ND, j] + 1.0
        PL[k, PL_LAM, j] = tau * lam + (1.0 - tau) * final
    S[k, S_NDATA] = PL[k, PL_ND, 0]


def new_pl(cap: int, du: int, ipls: bool) -> np.ndarray:
    """Zeroed ``PL`` (cap, NPL, max(d_u, MAX_PROJ)), or (cap, 0, 0) for the moments model."""
    return np.zeros((cap, NPL, pl_width(du)) if ipls else (cap, 0, 0))
