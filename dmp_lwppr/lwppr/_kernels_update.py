"""Numba kernels of streaming training (paper sections 2.3 and 2.4), one row at a time.

Per sample and per RF with ``w > w_cutoff``, :func:`update_rf`: the RF's discounted
weighted moments (``W``, means ``ubar, b0``, ``C = sum w ut ut^T``, ``b = sum w ut yt``,
``syy``; each ``Q <- lambda Q + w q``, exact for the discounted data set) are updated,
then one EM iteration of eq. (5) whose E-step sums are exact functions of the moments
(eq. B1, :mod:`dmp_lwppr.lwppr._kernels_local`; with PLS, ``n_projections > 0``, the
slopes are recomputed at every ``slope_interval``-th update of the RF, ``n_seen %
slope_interval == 0``, and at every update while ``n_data <= min_data``, else kept: the
prequential and leave-one-out errors below then use the kept slopes); then the
leave-one-out traces (D2) and, once the RF is trained (``n_data (1 - lambda) > 0.1`` as
in LWPR), one metric step (D6, D7 by default); finally ``lambda <- tau_lambda lambda + (1 - tau_lambda) final_lambda``.

:func:`partial_fit_rows` applies the paper's 2.4 rule: if no RF has ``w > w_gen`` a new
RF is created at ``x`` (metric copied from the most activated RF when one exists, as
LWPR does, else ``init_D``); if the two most activated RFs both exceed ``w_prune``, the
less trained one (smaller ``n_data``; on a tie the larger RF) is removed. With
``alloc_ratio`` a covered sample may also get an RF (eq. AL1 of
:mod:`~dmp_lwppr.lwppr._kernels_alloc`).

Splitting (``split_ratio = r > 0``, eq. SP1; only when the metric is learned, so that
the RFs of several outputs sharing their moments stay the same). The 2.4 rule adds no
RF where a too-wide RF already covers the sample above ``w_gen``. When no RF was added
or pruned, the most activated RF ``k`` is split if it is trained (``n_data`` above the
metric's start), has the data for a new local model and errs on this sample more than
on average while its mean error is well above the others'::

    W_k > SPLIT_DATA (d_u + intercept),   e_k > r ebar,   e^2 > e_k,              (SP1)
    e_k = E_m,k / W_m,k,   ebar = mean over trained RFs j of E_m,j / W_m,j,

``e`` the RF's residual on the sample after its update (:func:`split_due` of
:mod:`~dmp_lwppr.lwppr._kernels_split`). The new RF sits at ``x`` with the metric of RF
``k`` narrowed along the inputs the metric learning found relevant: row r of ``M``
times ``sqrt(SPLIT_SHRINK)`` where ``M_rr^2 >= SPLIT_REL max_j M_jj^2`` (so ``D_rr``
times ``SPLIT_SHRINK``), the other rows kept (an input along which RF ``k`` grew wide
stays wide); the rates and IDBD traces are RF ``k``'s. RF ``k``'s record restarts at
the mean, ``E_m,k = ebar W_m,k``, so that it splits again only once its error has
built up anew.
"""

from __future__ import annotations

import math

import numpy as np

from dmp_lwppr.lwppr._kernels_alloc import alloc_due, narrow_new_rf
from dmp_lwppr.lwppr._kernels_local import _e_sums, _m_step, _pls_beta
from dmp_lwppr.lwppr._kernels_metric import _quad_full_all, _update_metric
from dmp_lwppr.lwppr._kernels_split import split_due
from dmp_lwppr.lwppr._layout import (
    MAX_PROJ,
    MM_ALPHA,
    MM_H,
    MM_LOGA,
    MM_M,
    NS,
    NV,
    P_ADD,
    P_DIAG_ONLY,
    P_EENS,
    P_FINAL_LAMBDA,
    P_FRESH,
    P_INIT_ALPHA,
    P_INIT_LAMBDA,
    P_INIT_PSI_Y,
    P_INIT_PSI_Z,
    P_INIT_S2,
    P_INTERCEPT,
    P_MAX_RFS,
    P_METRIC_LAMBDA,
    P_MIN_DATA,
    P_N_METRIC,
    P_NPROJ,
    P_PREQ,
    P_PRUNE,
    P_SLOPE_INTERVAL,
    P_SPLIT,
    P_SPLIT_REL,
    P_SPLIT_SHRINK,
    P_SWENS,
    P_TAU_LAMBDA,
    P_UPDATE_D,
    P_W_CUTOFF,
    P_W_GEN,
    P_W_PRUNE,
    S_B0,
    S_E,
    S_E2,
    S_E2M,
    S_E3,
    S_EM,
    S_EPR,
    S_EPRM1,
    S_LAM,
    S_NADD,
    S_NDATA,
    S_NPROJ,
    S_NSEEN,
    S_PSIY,
    S_SYY,
    S_W,
    S_WM,
    SS_FLOOR,
    V_B,
    V_BETA,
    V_BLO,
    V_PSIZ,
    V_R,
    V_SSE,
    V_SUU,
    V_UMEAN,
    _jit,
    quad_diag,
    rf_error,
)


@_jit
def _init_rf(k, x, u, y, C, MM, V, S, CC, P, M0, src, own_cc=True):
    """Create RF ``k`` at ``x``: metric copied from RF ``src`` (or ``M0`` if ``src < 0``).

    With ``fresh_rates`` (``P_FRESH``) a copied metric starts its own learning rates
    (``init_alpha``, IDBD traces 0), as an RF made from ``M0``; else it copies ``src``'s
    rates, log-rates and traces. ``own_cc`` False leaves ``CC[k]`` alone (moments shared
    with an output that has already created and updated this RF, :func:`partial_fit_rows`).
    """
    dx = x.shape[0]
    du = u.shape[0]
    for j in range(dx):
        C[k, 0, j] = x[j]
    fresh = src < 0 or P[P_FRESH] > 0.5
    a0 = P[P_INIT_ALPHA]
    for i in range(dx):
        for j in range(dx):
            MM[k, MM_M, i, j] = M0[i, j] if src < 0 else MM[src, MM_M, i, j]
            if fresh:
                MM[k, MM_ALPHA, i, j] = a0 if j >= i else 0.0
                MM[k, MM_LOGA, i, j] = math.log(a0) if j >= i else 0.0
                MM[k, MM_H, i, j] = 0.0
            else:
                for p in range(1, 4):
                    MM[k, p, i, j] = MM[src, p, i, j]
    for j in range(dx):
        C[k, 1, j] = MM[k, MM_M, j, j]
    for r in range(NV):
        for m in range(du):
            V[k, r, m] = 0.0
    for m in range(du):
        V[k, V_PSIZ, m] = P[P_INIT_PSI_Z]
        V[k, V_SUU, m] = P[P_INIT_S2]
        V[k, V_SSE, m] = P[P_INIT_S2]
        if own_cc:
            for j in range(du):
                CC[k, m, j] = P[P_INIT_S2] if j == m else 0.0
        V[k, V_UMEAN, m] = u[m] if P[P_INTERCEPT] > 0.5 else 0.0
    for j in range(NS):
        S[k, j] = 0.0
    S[k, S_PSIY] = P[P_INIT_PSI_Y]
    S[k, S_LAM] = P[P_INIT_LAMBDA]
    S[k, S_B0] = y if P[P_INTERCEPT] > 0.5 else 0.0
    S[k, S_NPROJ] = P[P_NPROJ]


@_jit
def _copy_rf(dst, src, C, MM, V, S, CC):
    CC[dst] = CC[src]
    C[dst] = C[src]
    MM[dst] = MM[src]
    V[dst] = V[src]
    S[dst] = S[src]


@_jit
def update_rf(k, x, u, y, w, C, MM, V, S, CC, P, do_metric, ws, own_cc=True):
    """Incremental PPLS update of RF ``k`` by one weighted sample (paper 2.1, 2.3).

    Discounted weighted moments with the RF's forgetting factor (exact for the
    discounted data), one EM iteration of eq. (5) on them (E-step with the current
    parameters, M-step; eq. B1 of :mod:`~dmp_lwppr.lwppr._kernels_local`), LOO memory traces (D2) and, if
    ``do_metric``, one distance-metric step (D6); finally the forgetting factor anneals.
    ``own_cc`` False skips the update of ``CC[k]`` (``sum w ut ut^T``, O(d_u^2)): the
    moments are shared with an output that has already added this sample to them.
    Returns ``(epre, e, h)``: the error before the update (D7), the residual of the
    updated model and its hat value (clamped to ``w h <= 0.99`` once the RF has more
    than ``min_data``), the terms of the metric step; ``ws[0]`` holds ``ut``.
    """
    du = u.shape[0]
    intercept = P[P_INTERCEPT] > 0.5
    lam = S[k, S_LAM]
    Wold = S[k, S_W]
    Wn = lam * Wold + w
    ut = ws[0]  # workspace rows (3, d_u), allocated once per call of the caller
    d0 = ws[1]
    # prequential error: the RF's prediction error before it sees the sample (eq. D7)
    epre = y - (S[k, S_B0] if intercept else 0.0)
    elo = epre
    for m in range(du):
        um = u[m] - (V[k, V_UMEAN, m] if intercept else 0.0)
        epre -= V[k, V_BETA, m] * um
        elo -= V[k, V_BLO, m] * um
    if intercept:
        # centred moments: C <- lam C + w (lam W / W') d0 d0^T with d0 = u - old mean
        f = w * lam * Wold / Wn
        for m in range(du):
            d0[m] = u[m] - V[k, V_UMEAN, m]
            V[k, V_UMEAN, m] += w / Wn * d0[m]
            ut[m] = u[m] - V[k, V_UMEAN, m]
        e0 = y - S[k, S_B0]
        S[k, S_B0] += w / Wn * e0
        yt = y - S[k, S_B0]
    else:
        f = w
        for m in range(du):
            d0[m] = u[m]
            ut[m] = u[m]
        e0 = y
        yt = y
    for a in range(du):
        fa = f * d0[a]
        V[k, V_B, a] = lam * V[k, V_B, a] + fa * e0
        if own_cc:
            for b in range(du):
                CC[k, a, b] = lam * CC[k, a, b] + fa * d0[b]
    S[k, S_SYY] = lam * S[k, S_SYY] + f * e0 * e0
    S[k, S_W] = Wn
    # one EM iteration on all (discounted) data: E-step sums with the current parameters,
    # then the M-step
    if P[P_NPROJ] > 0.5:
        # PLS slopes from the exact moments, every slope_interval-th update of the RF and
        # at every update until it is trusted; in between the slopes are kept and only
        # the hat values' sums diag C follow the moments
        si = P[P_SLOPE_INTERVAL]
        if si < 1.5 or S[k, S_NDATA] <= P[P_MIN_DATA] or S[k, S_NSEEN] % si == 0.0:
            _pls_beta(k, V, S, CC, P, du, ws[3:])
        else:
            for m in range(du):
                V[k, V_SUU, m] = CC[k, m, m]
                V[k, V_SSE, m] = CC[k, m, m]
    else:
        _e_sums(k, V, S, CC, P, du, ws[2])
        _m_step(k, V, S, P, du)
    S[k, S_NDATA] = lam * S[k, S_NDATA] + 1.0
    S[k, S_NSEEN] += 1.0
    # residual of the updated model, hat value, LOO memory traces
    e = yt
    h = 1.0 / Wn if intercept else 0.0
    for m in range(du):
        e -= V[k, V_BETA, m] * ut[m]
        ss = V[k, V_SSE, m]
        if ss > SS_FLOOR:
            h += ut[m] * ut[m] / ss
    # LOO traces and the metric only once the RF has enough data: before that the LOO
    # factors 1 / (1 - w h) of a nearly empty RF are meaningless (and huge)
    if S[k, S_NDATA] > P[P_MIN_DATA]:
        wh = w * h
        if wh > 0.99:
            wh = 0.99
            h = wh / w
        q = 1.0 / (1.0 - wh)
        e2 = e * e
        S[k, S_E2] = lam * S[k, S_E2] + w * e2
        S[k, S_E] = lam * S[k, S_E] + w * e2 * q * q
        preq = P[P_PREQ] > 0.5
        S[k, S_E3] = lam * S[k, S_E3] + w * w * e2 * q * q * q
        if preq:
            lm = P[P_METRIC_LAMBDA]
            S[k, S_WM] = lm * S[k, S_WM] + w
            S[k, S_EM] = lm * S[k, S_EM] + w * epre * epre
            S[k, S_E2M] = lm * S[k, S_E2M] + w * e2
        if P[P_NPROJ] > 0.5:
            # LWPR's rule: one more projection when the last one at least divided the
            # (prequential) error by 1 / add_threshold, with enough data since the last
            # (traces with the metric's short memory, metric_lambda, so that they compare
            # the two models as they are now; 2 / (1 - metric_lambda) samples in between)
            lmp = P[P_METRIC_LAMBDA]
            S[k, S_EPR] = lmp * S[k, S_EPR] + w * epre * epre
            S[k, S_EPRM1] = lmp * S[k, S_EPRM1] + w * elo * elo
            r = S[k, S_NPROJ]
            if (
                r < du
                and r < MAX_PROJ
                and (S[k, S_NSEEN] - S[k, S_NADD]) * (1.0 - lmp) > 2.0
                and S[k, S_EPR] < P[P_ADD] * S[k, S_EPRM1]
            ):
                S[k, S_NPROJ] = r + 1.0
                S[k, S_NADD] = S[k, S_NSEEN]
                S[k, S_EPRM1] = S[k, S_EPR]
        for m in range(du):
            V[k, V_R, m] = lam * V[k, V_R, m] + w * w * e2 * q * q * q * ut[m] * ut[m]
        if do_metric and P[P_UPDATE_D] > 0.5 and S[k, S_NDATA] > P[P_N_METRIC]:
            # transient factor (LWPR): (training MSE / LOO MSE)^4, small while the LOO
            # error is far above the fit error
            if preq:
                trans = S[k, S_E2M] / (S[k, S_EM] + 1e-300)
            else:
                trans = S[k, S_E2] / (S[k, S_E] + 1e-300)
            trans = trans * trans
            trans = trans * trans
            if trans > 1.0:
                trans = 1.0
            _update_metric(k, x, w, e, h, ut, intercept, trans, C, MM, V, S, P, epre)
    # anneal the forgetting factor
    tl = P[P_TAU_LAMBDA]
    S[k, S_LAM] = tl * lam + (1.0 - tl) * P[P_FINAL_LAMBDA]
    return epre, e, h


@_jit
def _quad_diag_all(X, i, C, K, qv):
    """``qv[k] = quad_diag(X, i, C, k)`` for ``k < K`` (diagonal metrics).

    Four RFs at a time: four independent running sums instead of one dependent chain;
    each sum is the same sequence of operations as :func:`quad_diag` (same bits).
    """
    dx = X.shape[1]
    k = 0
    while k + 4 <= K:
        q0 = 0.0
        q1 = 0.0
        q2 = 0.0
        q3 = 0.0
        for j in range(dx):
            xj = X[i, j]
            a0 = C[k, 1, j] * (xj - C[k, 0, j])
            a1 = C[k + 1, 1, j] * (xj - C[k + 1, 0, j])
            a2 = C[k + 2, 1, j] * (xj - C[k + 2, 0, j])
            a3 = C[k + 3, 1, j] * (xj - C[k + 3, 0, j])
            q0 += a0 * a0
            q1 += a1 * a1
            q2 += a2 * a2
            q3 += a3 * a3
        qv[k] = q0
        qv[k + 1] = q1
        qv[k + 2] = q2
        qv[k + 3] = q3
        k += 4
    while k < K:
        qv[k] = quad_diag(X, i, C, k)
        k += 1


@_jit
def _ensemble_error(u, y, K, qv, V, S, P):
    """Error ``y - yhat`` of the RFs' joint prediction (eq. 8) before the sample, into ``P``.

    ``P[P_EENS]`` the error, ``P[P_SWENS]`` the sum of the activations of the trusted RFs
    above ``w_cutoff`` (0: none); read by the cooperative metric step (eq. D9).
    """
    intercept = P[P_INTERCEPT] > 0.5
    se = 0.0
    sw = 0.0
    for k in range(K):
        w = math.exp(-0.5 * qv[k])
        if w > P[P_W_CUTOFF] and S[k, S_NDATA] > P[P_MIN_DATA]:
            se += w * rf_error(k, u, y, V, S, intercept)
            sw += w
    P[P_EENS] = se / sw if sw > 0.0 else 0.0
    P[P_SWENS] = sw


@_jit
def activations(X, i, C, MM, K, qv, diag):
    """``qv[k]``, the quadratic form of eq. 1 of RF ``k < K`` at row ``i`` (``diag``: the
    metrics are diagonal), four RFs at a time (:func:`_quad_diag_all`,
    :func:`~dmp_lwppr.lwppr._kernels_metric._quad_full_all`; the bits of the one-RF forms).
    """
    if diag:
        _quad_diag_all(X, i, C, K, qv)
    else:
        _quad_full_all(X, i, C, MM, K, qv)


@_jit
def prune_choice(k1, k2, S, MM):
    """Which of RFs ``k1, k2`` (both above ``w_prune``) the 2.4 rule removes.

    The less trained one (smaller ``n_data``); on a tie the larger one (smaller
    ``sum M^2``, the trace of ``D = M^T M``).
    """
    n1 = S[k1, S_NDATA]
    n2 = S[k2, S_NDATA]
    if n1 < n2:
        return k1
    if n2 < n1:
        return k2
    return prune_wider(k1, k2, MM)


@_jit
def prune_wider(k1, k2, MM):
    """LWPR's pruning choice between two RFs above ``w_prune``: the wider one (the smaller
    trace of ``D = M^T M``); on a tie ``k2``."""
    t1 = 0.0
    t2 = 0.0
    for a in range(MM.shape[2]):
        for b in range(MM.shape[3]):
            t1 += MM[k1, MM_M, a, b] ** 2
            t2 += MM[k2, MM_M, a, b] ** 2
    return k1 if t1 < t2 else k2


@_jit
def _split_rf(K, k, x, u, y, C, MM, V, S, CC, P, M0, ws, own_cc):
    """New RF ``K`` at ``x`` with the metric of RF ``k`` narrowed by ``SPLIT_SHRINK`` along
    its inputs with ``M_rr^2 >= SPLIT_REL max_j M_jj^2`` (eq. SP1), trained on the sample."""
    _init_rf(K, x, u, y, C, MM, V, S, CC, P, M0, k, own_cc)
    f = math.sqrt(P[P_SPLIT_SHRINK])
    dx = x.shape[0]
    big = 0.0
    for i in range(dx):
        big = max(big, MM[K, MM_M, i, i] ** 2)
    for i in range(dx):
        if MM[K, MM_M, i, i] ** 2 >= P[P_SPLIT_REL] * big:
            for j in range(i, dx):
                MM[K, MM_M, i, j] *= f
        C[K, 1, i] = MM[K, MM_M, i, i]
    update_rf(K, x, u, y, 1.0, C, MM, V, S, CC, P, False, ws, own_cc)


@_jit
def partial_fit_rows(X, U, Y, start, K, C, MM, V, S, CC, P, M0, blocked, stop=-1, own_cc=True):
    """Process rows ``start..`` of (X, U, Y) one by one (paper 2.4).

    Returns ``(next_row, K)``; stops early (``next_row < n``) when the arrays are full
    and an allocation might be needed, so the caller can grow them and call again.
    ``blocked[0]`` (shape (1,)) counts the samples that would have created an RF beyond
    ``max_rfs``. ``stop >= 0`` processes rows ``start..stop-1`` only; ``own_cc`` False
    leaves the moments ``CC`` to the output that shares them (:func:`update_rf`).
    """
    n = X.shape[0] if stop < 0 else stop
    cap = C.shape[0]
    ws = np.empty((3 + 2 * MAX_PROJ, U.shape[1]))
    qv = np.empty(cap)
    diag = P[P_DIAG_ONLY] > 0.5
    wcut = P[P_W_CUTOFF]
    for i in range(start, n):
        if K + 1 > cap:
            return i, K
        x = X[i]
        u = U[i]
        y = Y[i]
        wmax = 0.0
        kmax = -1
        w1 = 0.0
        k1 = -1
        w2 = 0.0
        k2 = -1
        # all activations first: an update of RF k changes only RF k
        activations(X, i, C, MM, K, qv, diag)
        if P[P_PREQ] > 2.5 and P[P_UPDATE_D] > 0.5:
            _ensemble_error(u, y, K, qv, V, S, P)
        for k in range(K):
            w = math.exp(-0.5 * qv[k])
            if w > wmax:
                wmax = w
                kmax = k
            if w > wcut:
                update_rf(k, x, u, y, w, C, MM, V, S, CC, P, True, ws, own_cc)
            if w > w1:
                w2 = w1
                k2 = k1
                w1 = w
                k1 = k
            elif w > w2:
                w2 = w
                k2 = k
        if P[P_PRUNE] > 0.5 and k2 >= 0 and w2 > P[P_W_PRUNE]:
            kill = prune_choice(k1, k2, S, MM)
            K -= 1
            if kill != K:
                _copy_rf(kill, K, C, MM, V, S, CC)
        elif wmax <= P[P_W_GEN] and K >= P[P_MAX_RFS]:
            blocked[0] += 1.0
        elif wmax <= P[P_W_GEN] or (K < P[P_MAX_RFS] and alloc_due(x, K, kmax, wmax, C, MM, S, P)):
            _init_rf(K, x, u, y, C, MM, V, S, CC, P, M0, kmax, own_cc)
            if wmax > P[P_W_GEN]:
                narrow_new_rf(K, C, MM, S, P)  # eq. AL2 of _kernels_alloc
            update_rf(K, x, u, y, 1.0, C, MM, V, S, CC, P, False, ws, own_cc)
            K += 1
        elif (
            P[P_SPLIT] > 0.0
            and P[P_UPDATE_D] > 0.5
            and K < P[P_MAX_RFS]
            and split_due(kmax, u, y, K, V, S, P)
        ):
            _split_rf(K, kmax, x, u, y, C, MM, V, S, CC, P, M0, ws, own_cc)
            K += 1
    return n, K
