"""Streaming training with incremental-PLS local models (``local_model="incremental_pls"``).

Per sample and RF with ``w > w_cutoff`` (:func:`ipls_update_rf`, the order of LWPR's
``lwpr_aux_update_one_T``): the prequential error ``epre`` with the current slopes (D7),
the weighted means, eq. IP2 on every projection, the fitted error with the updated
projections (IP1, IP3), the error traces and effective slopes, one metric step (IM1 /
D7 / D9, IM2 of :mod:`~dmp_lwppr.lwppr._kernels_ipls_metric`) once the RF is trained,
LWPR's projection-adding rule (IP4), then ``n_data`` and the forgetting factors. O(R d_u)
per RF (plus O(R^2 d_u) for the slopes and O(d_x) for a diagonal metric step).

:func:`ipls_fit_rows` is :func:`~dmp_lwppr.lwppr._kernels_update.partial_fit_rows` with
this update and LWPR 1.2.6's allocation and pruning (``lwpr_aux_update_one_add_prune``,
``lwpr_aux_init_rf``): a sample whose largest activation ``w_max <= w_gen`` creates an RF
at it, which does not learn that sample (``n_data = 0``, ``b0 = y``); its metric is copied
from the most activated RF if ``w_max > w_gen / 10`` and that RF is trusted (``n_data >
min_data``; ``M`` and ``alpha`` copied, ``log alpha = log(alpha)`` and the IDBD traces
restarted), otherwise ``init_D``. When the two most activated RFs both exceed ``w_prune``
the wider one (smaller ``trace D``) is removed. With LWPR's parameter values
(``init_S2 = 1e-10, n_projections = 2, metric_floor = 0, min_data = 2 d``) and
``metric_error="hat"`` the RFs follow LWPR 1.2.6's to ~1e-5 over the 2-D benchmark's
10 000 updates (docs/decisions.md LWPPR 5v). :func:`ipls_fit_shared` is its form for
outputs sharing ``C, MM`` (a fixed metric, no pruning): each output keeps its own
projections ``PL``, means and slopes.
"""

from __future__ import annotations

import math

import numpy as np

from dmp_lwppr.lwppr._kernels_ipls import (
    PL_BETA,
    PL_LAM,
    PL_SW,
    anneal,
    effective_slopes,
    error_traces,
    ipls_init,
    maybe_add_projection,
    n_used,
    project,
    update_means,
    update_projections,
)
from dmp_lwppr.lwppr._kernels_ipls_metric import ipls_metric_step
from dmp_lwppr.lwppr._kernels_update import (
    _copy_rf,
    _ensemble_error,
    _init_rf,
    activations,
    prune_wider,
)
from dmp_lwppr.lwppr._layout import (
    MAX_PROJ,
    MM_ALPHA,
    MM_H,
    MM_LOGA,
    P_DIAG_ONLY,
    P_FINAL_LAMBDA,
    P_INTERCEPT,
    P_MAX_RFS,
    P_METRIC_LAMBDA,
    P_MIN_DATA,
    P_N_METRIC,
    P_PREQ,
    P_PRUNE,
    P_TAU_LAMBDA,
    P_UPDATE_D,
    P_W_CUTOFF,
    P_W_GEN,
    P_W_PRUNE,
    S_E,
    S_E2,
    S_E2M,
    S_EM,
    S_LAM,
    S_NDATA,
    S_NPROJ,
    S_NSEEN,
    S_W,
    S_WM,
    V_SSE,
    V_SUU,
    _jit,
    rf_error,
)


@_jit
def ipls_update_rf(k, x, u, y, w, C, MM, V, S, PL, P, do_metric, ws):
    """Incremental-PLS update of RF ``k`` by one sample of weight ``w`` (module docstring).

    ``ws`` (3 + 2 MAX_PROJ, max(d_u, MAX_PROJ)) is workspace.
    """
    du = u.shape[0]
    R = int(S[k, S_NPROJ])
    intercept = P[P_INTERCEPT] > 0.5
    ut = ws[0, :du]
    z = ws[1 : 1 + MAX_PROJ, :du]
    s = ws[1 + MAX_PROJ]
    ecv = ws[2 + MAX_PROJ]
    a = ws[3 + MAX_PROJ : 3 + 2 * MAX_PROJ, :du]
    # D7: the error before the sample, with the slopes the prediction uses
    epre = rf_error(k, u, y, V, S, intercept)
    yt = update_means(k, u, y, w, V, S, PL, P, ut)
    lam0 = PL[k, PL_LAM, 0]
    for m in range(du):
        V[k, V_SSE, m] = lam0 * V[k, V_SSE, m] + w * ut[m] * ut[m]
        V[k, V_SUU, m] = V[k, V_SSE, m]
    project(k, PL, ut, R, z, s)
    update_projections(k, ut, yt, w, PL, R, z, s, ecv)
    S[k, S_W] = PL[k, PL_SW, 0]
    project(k, PL, ut, R, z, s)  # with the updated U, P (IP1)
    Ru = n_used(k, S, PL, P)
    e = yt
    for j in range(Ru):
        e -= PL[k, PL_BETA, j] * s[j]
    ecv_used = ecv[Ru - 1]
    trained = S[k, S_NDATA] * (1.0 - lam0) > 0.1
    if trained:
        S[k, S_E2] = PL[k, PL_LAM, R - 1] * S[k, S_E2] + w * e * e
        error_traces(k, yt, w, PL, R, ecv)
    S[k, S_E] = lam0 * S[k, S_E] + w * ecv_used * ecv_used
    effective_slopes(k, V, S, PL, P, du, a)
    if S[k, S_NDATA] > P[P_MIN_DATA] and P[P_PREQ] > 0.5:
        lm = P[P_METRIC_LAMBDA]
        S[k, S_WM] = lm * S[k, S_WM] + w
        S[k, S_EM] = lm * S[k, S_EM] + w * epre * epre
        S[k, S_E2M] = lm * S[k, S_E2M] + w * e * e
    if (
        do_metric
        and P[P_UPDATE_D] > 0.5
        and trained
        and S[k, S_NDATA] > P[P_N_METRIC]
        and S[k, S_NDATA] > P[P_MIN_DATA]
    ):
        ipls_metric_step(k, x, w, e, ecv_used, epre, s, C, MM, S, PL, P, ecv)
    maybe_add_projection(k, S, PL, P, du)
    anneal(k, S, PL, int(S[k, S_NPROJ]), P[P_TAU_LAMBDA], P[P_FINAL_LAMBDA])
    S[k, S_LAM] = PL[k, PL_LAM, 0]
    S[k, S_NSEEN] += 1.0


@_jit
def template(kmax, wmax, S, P):
    """The RF whose metric a new RF copies (LWPR's ``lwpr_aux_update_one_add_prune``).

    The most activated RF ``kmax`` if its activation exceeds ``w_gen / 10`` and it is
    trusted (``n_data > min_data``); otherwise -1 (the new RF starts at ``init_D``).
    """
    if kmax >= 0 and wmax > 0.1 * P[P_W_GEN] and S[kmax, S_NDATA] > P[P_MIN_DATA]:
        return kmax
    return -1


@_jit
def ipls_init_rf(k, x, u, y, C, MM, V, S, PL, P, M0, src):
    """Create RF ``k`` at ``x`` (metric copied from ``src`` or ``M0``), fresh projections.

    As LWPR's ``lwpr_aux_init_rf``: a copied metric keeps ``M`` and the rates ``alpha``
    but restarts the meta learning (``log alpha`` from ``alpha``, IDBD traces 0); the
    creating sample is not learned (``n_data = 0``, ``b0 = y``).
    """
    _init_rf(k, x, u, y, C, MM, V, S, PL, P, M0, src, False)
    if src >= 0:
        dx = x.shape[0]
        for i in range(dx):
            for j in range(dx):
                a = MM[k, MM_ALPHA, i, j]
                MM[k, MM_LOGA, i, j] = math.log(a) if j >= i and a > 0.0 else 0.0
                MM[k, MM_H, i, j] = 0.0
    ipls_init(k, S, PL, P, u.shape[0])


@_jit
def ipls_fit_rows(X, U, Y, start, K, C, MM, V, S, PL, P, M0, blocked):
    """Rows ``start..`` one by one (paper 2.4) with incremental-PLS RFs.

    As :func:`~dmp_lwppr.lwppr._kernels_update.partial_fit_rows`: returns ``(next_row,
    K)``, stopping early when the arrays are full; ``blocked[0]`` counts the samples
    ``max_rfs`` kept from creating an RF. New RFs and pruning as in the module
    docstring (LWPR's rules).
    """
    n = X.shape[0]
    cap = C.shape[0]
    ws = np.empty((3 + 2 * MAX_PROJ, max(U.shape[1], MAX_PROJ)))
    qv = np.empty(cap)
    diag = P[P_DIAG_ONLY] > 0.5
    wcut = P[P_W_CUTOFF]
    for i in range(start, n):
        if K + 1 > cap:
            return i, K
        activations(X, i, C, MM, K, qv, diag)
        if P[P_PREQ] > 2.5 and P[P_UPDATE_D] > 0.5:
            _ensemble_error(U[i], Y[i], K, qv, V, S, P)
        wmax, kmax, w2, k1, k2 = 0.0, -1, 0.0, -1, -1
        for k in range(K):
            w = math.exp(-0.5 * qv[k])
            if w > wcut:
                ipls_update_rf(k, X[i], U[i], Y[i], w, C, MM, V, S, PL, P, True, ws)
            if w > wmax:
                w2, k2 = wmax, k1
                wmax, kmax, k1 = w, k, k
            elif w > w2:
                w2, k2 = w, k
        if wmax <= P[P_W_GEN] and K >= P[P_MAX_RFS]:
            blocked[0] += 1.0
        elif wmax <= P[P_W_GEN]:
            src = template(kmax, wmax, S, P)
            ipls_init_rf(K, X[i], U[i], Y[i], C, MM, V, S, PL, P, M0, src)
            K += 1
        elif P[P_PRUNE] > 0.5 and k2 >= 0 and w2 > P[P_W_PRUNE]:
            kill = prune_wider(k1, k2, MM)
            K -= 1
            if kill != K:
                _copy_rf(kill, K, C, MM, V, S, PL)
    return n, K


@_jit
def ipls_fit_shared(X, U, Yt, start, Ks, C, MM, Vs, Ss, PLs, P, M0, blocked):
    """Rows ``start..`` through all outputs sharing ``C, MM`` (fixed metric, no pruning).

    The activations once per row; every output updates its own projections ``PLs[o]``.
    Returns ``(n_out, 0)`` when done, ``(0, row)`` when the arrays are full at ``row``.
    """
    n = X.shape[0]
    n_out = Yt.shape[0]
    K = Ks[0]
    cap = C.shape[0]
    ws = np.empty((3 + 2 * MAX_PROJ, max(U.shape[1], MAX_PROJ)))
    qv = np.empty(cap)
    diag = P[P_DIAG_ONLY] > 0.5
    wcut = P[P_W_CUTOFF]
    for i in range(start, n):
        if K + 1 > cap:
            return 0, i
        activations(X, i, C, MM, K, qv, diag)
        wmax = 0.0
        kmax = -1
        for k in range(K):
            w = math.exp(-0.5 * qv[k])
            if w > wmax:
                wmax = w
                kmax = k
            if w > wcut:
                for o in range(n_out):
                    ipls_update_rf(k, X[i], U[i], Yt[o, i], w, C, MM, Vs[o], Ss[o], PLs[o],
                                   P, True, ws)  # fmt: skip
        if wmax <= P[P_W_GEN] and K >= P[P_MAX_RFS]:
            blocked[0] += n_out
        elif wmax <= P[P_W_GEN]:
            src = template(kmax, wmax, Ss[0], P)
            for o in range(n_out):
                ipls_init_rf(K, X[i], U[i], Yt[o, i], C, MM, Vs[o], Ss[o], PLs[o], P, M0, src)
            K += 1
        for o in range(n_out):
            Ks[o] = K
    return n_out, 0
