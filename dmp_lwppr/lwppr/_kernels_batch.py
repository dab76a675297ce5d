"""Numba kernels of batch training (``LWPPR.fit``): allocation, moments, EM, LOO traces.

Allocation by the paper's 2.4 rule in one pass over the rows (:func:`allocate_batch`),
then per RF the weighted moments ``W, sum w u, sum w y, sum w u u^T, sum w u y, sum w
y^2`` (:func:`batch_moments`), EM on them until ``beta`` converges, or PLS (eqs. 5, B1,
PLS1, :func:`em_moments`), and the leave-one-out traces of eq. D2
(:func:`loo_traces`). Normalised units.
"""

from __future__ import annotations

import math

import numpy as np

from dmp_lwppr.lwppr._kernels_local import _e_sums, _m_step, _pls_beta, _rss
from dmp_lwppr.lwppr._kernels_update import _init_rf
from dmp_lwppr.lwppr._layout import (
    MAX_PROJ,
    P_ADD,
    P_DIAG_ONLY,
    P_INIT_S2,
    P_INTERCEPT,
    P_MAX_RFS,
    P_NPROJ,
    P_W_CUTOFF,
    P_W_GEN,
    S_B0,
    S_E,
    S_E3,
    S_NDATA,
    S_NPROJ,
    S_NSEEN,
    S_SYY,
    S_W,
    SS_FLOOR,
    V_B,
    V_BETA,
    V_BLO,
    V_R,
    V_SSE,
    V_UMEAN,
    _jit,
    _qcut,
    quad,
    quad_diag,
    quad_full,
)


@_jit
def allocate_batch(X, U, Y, K, C, MM, V, S, CC, P, M0, blocked):
    """Allocation pass of batch ``fit`` (paper 2.4 rule, no updates): returns the new K.

    Every RF gets the metric ``M0``. Caller guarantees capacity for one RF per row.
    """
    n = X.shape[0]
    diag = P[P_DIAG_ONLY] > 0.5
    qgen = _qcut(P[P_W_GEN])
    last = -1
    for i in range(n):
        covered = False
        # the RF made last is the most likely to cover the next row of ordered data
        if last >= 0 and quad(X, i, C, MM, last, diag) < qgen:
            covered = True
        else:
            for k in range(K):
                if quad(X, i, C, MM, k, diag) < qgen:
                    covered = True
                    last = k
                    break
        if not covered and K >= P[P_MAX_RFS]:
            blocked[0] += 1.0
        elif not covered:
            _init_rf(K, X[i], U[i], Y[i], C, MM, V, S, CC, P, M0, -1)
            last = K
            K += 1
    return K


@_jit
def batch_moments(X, U, Y, K, C, MM, P, Wsum, Usum, Ysum, Cuu, Cuy, Cyy, Nd, Wmat):
    """Weighted moments per RF: sum w, sum w u, sum w y, sum w u u^T, sum w u y, sum w y^2.

    Rows with ``w <= w_cutoff`` are ignored (as in the streaming update). The activations
    are stored in ``Wmat`` (K, n) if it has that shape (for :func:`loo_traces`).
    """
    n = X.shape[0]
    du = U.shape[1]
    diag = P[P_DIAG_ONLY] > 0.5
    qcut = _qcut(P[P_W_CUTOFF])
    keep = Wmat.shape[0] >= K and Wmat.shape[1] == n
    qv = np.empty(n)
    for k in range(K):
        if diag:
            for i in range(n):
                qv[i] = quad_diag(X, i, C, k)
        else:
            for i in range(n):
                qv[i] = quad_full(X, i, C, MM, k)
        # scalar sums in locals (registers), written back once per RF
        nd = 0.0
        wsum = 0.0
        ysum = 0.0
        cyy = 0.0
        for i in range(n):
            q = qv[i]
            if q >= qcut:
                if keep:
                    Wmat[k, i] = 0.0
                continue
            w = math.exp(-0.5 * q)
            if keep:
                Wmat[k, i] = w
            nd += 1.0
            wsum += w
            y = Y[i]
            ysum += w * y
            cyy += w * y * y
            for a in range(du):
                wu = w * U[i, a]
                Usum[k, a] += wu
                Cuy[k, a] += wu * y
                for b in range(a, du):
                    Cuu[k, a, b] += wu * U[i, b]
        Nd[k] += nd
        Wsum[k] += wsum
        Ysum[k] += ysum
        Cyy[k] += cyy
        for a in range(du):
            for b in range(a):
                Cuu[k, a, b] = Cuu[k, b, a]


@_jit
def em_moments(K, V, S, CC, P, Wsum, Usum, Ysum, Cuu, Cuy, Cyy, Nd, max_iter, tol):
    """Batch PPLS EM (eq. 5, corrected E-step) on the weighted moments of each RF.

    Sets each RF's moments from the raw sums (centred with intercept), then iterates
    :func:`_e_sums` / :func:`_m_step` until ``max |d beta| <= tol (1 + max |beta|)``,
    ending on an E-step so the stored sums match the final parameters. Returns the
    largest number of iterations used.
    """
    du = Cuu.shape[1]
    Cb = np.empty(du)
    wsp = np.empty((2 * MAX_PROJ, du))
    intercept = P[P_INTERCEPT] > 0.5
    it_max = 0
    for k in range(K):
        W = Wsum[k]
        S[k, S_NDATA] = Nd[k]
        S[k, S_NSEEN] = Nd[k]
        S[k, S_W] = W
        if W <= 0.0:
            continue
        yb = Ysum[k] / W if intercept else 0.0
        for m in range(du):
            V[k, V_UMEAN, m] = Usum[k, m] / W if intercept else 0.0
        for m in range(du):
            V[k, V_B, m] = Cuy[k, m] - W * V[k, V_UMEAN, m] * yb
            V[k, V_BETA, m] = 0.0
            for j in range(du):
                CC[k, m, j] = Cuu[k, m, j] - W * V[k, V_UMEAN, m] * V[k, V_UMEAN, j]
            CC[k, m, m] += P[P_INIT_S2]
        S[k, S_B0] = yb
        syy = Cyy[k] - W * yb * yb
        S[k, S_SYY] = syy if syy > 0.0 else 0.0
        if P[P_NPROJ] > 0.5:
            # r from n_projections, one more while the last one divided the weighted
            # residual sum by at least 1 / add_threshold (the batch form of LWPR's rule)
            S[k, S_NPROJ] = P[P_NPROJ]
            while True:
                _pls_beta(k, V, S, CC, P, du, wsp)
                r = S[k, S_NPROJ]
                if r >= du or r >= MAX_PROJ:
                    break
                # (for r = 1, V_BLO = 0: the intercept-only model)
                rss = _rss(k, V, S, CC, du, V_BETA)
                rlo = _rss(k, V, S, CC, du, V_BLO)
                if rss < P[P_ADD] * rlo:
                    S[k, S_NPROJ] = r + 1.0
                else:
                    break
            continue
        it = 0
        while True:
            _e_sums(k, V, S, CC, P, du, Cb)
            if it >= max_iter:
                break
            d = _m_step(k, V, S, P, du)
            it += 1
            if d <= tol:
                _e_sums(k, V, S, CC, P, du, Cb)
                break
        if it > it_max:
            it_max = it
    return it_max


@_jit
def loo_traces(X, U, Y, K, C, MM, V, S, P, Wmat):
    """Batch LOO memory traces E, E3, R of every RF (eq. D2 of :mod:`dmp_lwppr.lwppr._metric`).

    Reuses the activations in ``Wmat`` (K, n) when :func:`batch_moments` filled it.
    """
    n = X.shape[0]
    du = U.shape[1]
    diag = P[P_DIAG_ONLY] > 0.5
    wcut = P[P_W_CUTOFF]
    keep = Wmat.shape[0] >= K and Wmat.shape[1] == n
    qcut = _qcut(wcut)
    intercept = P[P_INTERCEPT] > 0.5
    for k in range(K):
        S[k, S_E] = 0.0
        S[k, S_E3] = 0.0
        for m in range(du):
            V[k, V_R, m] = 0.0
        W = S[k, S_W]
        if W <= 0.0:
            continue
        for i in range(n):
            if keep:
                w = Wmat[k, i]
                if w == 0.0:
                    continue
            else:
                q = quad(X, i, C, MM, k, diag)
                if q >= qcut:
                    continue
                w = math.exp(-0.5 * q)
            e = Y[i] - S[k, S_B0]
            h = 1.0 / W if intercept else 0.0
            for m in range(du):
                um = U[i, m] - V[k, V_UMEAN, m]
                e -= V[k, V_BETA, m] * um
                ss = V[k, V_SSE, m]
                if ss > SS_FLOOR:
                    h += um * um / ss
            wh = w * h
            if wh > 0.99:
                wh = 0.99
            q = 1.0 / (1.0 - wh)
            S[k, S_E] += w * e * e * q * q
            S[k, S_E3] += w * w * e * e * q * q * q
            for m in range(du):
                um = U[i, m] - V[k, V_UMEAN, m]
                V[k, V_R, m] += w * w * e * e * q * q * q * um * um
