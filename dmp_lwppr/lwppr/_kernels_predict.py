"""Numba kernels of prediction: eq. (8) and the predictive variance (P1).

``yhat = sum_k w_k yhat_k / sum_k w_k`` over the trusted RFs (``n_data > min_data``)
with ``w_k > w_cutoff``, and::

    var = sum_k w_k (sigma_k^2 (1 + h_k(u)) + (yhat_k - yhat)^2) / sum_k w_k      (P1)

with ``sigma_k^2 = E_k / W_k`` the RF's weighted LOO mean squared error and ``h_k(u) =
[1 / W_k] + sum_m (u_m - ubar_k,m)^2 / SS_k,m`` its hat value at the query (the bracket
only with an intercept): noise plus parameter uncertainty plus the between-RF spread. A
query no RF covers predicts 0 with standard deviation ``inf``. Inputs arrive in raw
units and are scaled here.
"""

from __future__ import annotations

import math

import numpy as np

from dmp_lwppr.lwppr._layout import (
    MM_M,
    P_DIAG_ONLY,
    P_INTERCEPT,
    P_MIN_DATA,
    P_W_CUTOFF,
    S_B0,
    S_E,
    S_NDATA,
    S_W,
    SS_FLOOR,
    V_BETA,
    V_SSE,
    V_UMEAN,
    _inline,
    _jit,
    _qcut,
    all_finite,
)

# Prediction works on a compact copy of the trusted RFs (``n_data > min_data``) of all
# outputs, concatenated output after output (rows ``offs[o]:offs[o + 1]`` are output o):
# ``KX`` (NK, 2, d_x) centre and diagonal of M, ``MT`` (NK, d_x, d_x) the full M (shape
# (0, d_x, d_x) for a diagonal metric), ``KU`` (NK, 3, d_u) local-model centre, slope and
# reciprocal hat sums (rows ``KU_*``), ``KS`` (NK, 3) intercept, LOO variance and
# reciprocal weight (columns ``KS_*``). The regressor builds it once after each change of
# the model (:func:`gather_trusted`, :func:`share_kernels`) and reuses it for every
# prediction until the next update.
KU_UMEAN, KU_BETA, KU_ISS = range(3)
KS_B0, KS_S2, KS_IW = range(3)


@_jit
def gather_trusted(K, C, MM, V, S, P, start, KX, MT, KU, KS):
    """Copy the trusted RFs of one output into rows ``start..`` of the compact arrays.

    ``K`` RFs in the per-output arrays ``C, MM, V, S``; returns the number copied. The
    copied values are the ones eq. (8) and (P1) use: ``c_k``, ``M_k``, ``ubar_k``,
    ``beta_k``, ``1 / SS_k,m`` (0 where ``SS <= SS_FLOOR``), ``b0_k``, ``sigma_k^2 = E_k /
    W_k`` and the intercept's hat share ``1 / W_k`` (0 without intercept).
    """
    dx = C.shape[2]
    du = V.shape[2]
    full = MT.shape[0] > 0
    mind = P[P_MIN_DATA]
    intercept = P[P_INTERCEPT] > 0.5
    jj = start
    for k in range(K):
        if S[k, S_NDATA] <= mind:
            continue
        for j in range(dx):
            KX[jj, 0, j] = C[k, 0, j]
            KX[jj, 1, j] = C[k, 1, j]
        if full:
            for r in range(dx):
                for j in range(dx):
                    MT[jj, r, j] = MM[k, MM_M, r, j]
        for m in range(du):
            KU[jj, KU_UMEAN, m] = V[k, V_UMEAN, m]
            KU[jj, KU_BETA, m] = V[k, V_BETA, m]
            ss = V[k, V_SSE, m]
            KU[jj, KU_ISS, m] = 1.0 / ss if ss > SS_FLOOR else 0.0
        KS[jj, KS_B0] = S[k, S_B0]
        KS[jj, KS_S2] = S[k, S_E] / S[k, S_W]
        KS[jj, KS_IW] = 1.0 / S[k, S_W] if intercept else 0.0
        jj += 1
    return jj - start


@_jit
def share_kernels(KXb, MTb, offs, lead):
    """Find outputs whose trusted RFs have bit-identical centres and metrics.

    ``KXb`` (NK, 2 d_x), ``MTb`` (NK or 0, d_x^2) are int64 views of ``KX``, ``MT`` (so
    the test is on bit patterns); ``lead[o]`` (n_out,) receives the first output ``g <=
    o`` whose block is identical to output ``o``'s (``o`` itself if none). Identical
    inputs of the activation (eq. 1) give identical activations, which
    :func:`predict_compact` then computes once (all outputs of a model trained with
    ``update_D=False`` and no pruning share their RFs).
    """
    n_out = offs.shape[0] - 1
    full = MTb.shape[0] > 0
    for o in range(n_out):
        lead[o] = o
        a0 = offs[o]
        na = offs[o + 1] - a0
        for g in range(o):
            if lead[g] != g or offs[g + 1] - offs[g] != na:
                continue
            b0 = offs[g]
            diff = 0
            for k in range(na):
                for t in range(KXb.shape[1]):
                    diff |= KXb[a0 + k, t] ^ KXb[b0 + k, t]
                if full:
                    for t in range(MTb.shape[1]):
                        diff |= MTb[a0 + k, t] ^ MTb[b0 + k, t]
                if diff != 0:
                    break
            if diff == 0:
                lead[o] = g
                break


@_inline
def _scaled(X, norm):
    """``X / norm`` (n, d) for raw inputs X (n, d) and scales norm (d,), in one pass."""
    Xn = np.empty(X.shape)
    for i in range(X.shape[0]):
        for j in range(X.shape[1]):
            Xn[i, j] = X[i, j] / norm[j]
    return Xn


@_inline
def _finish_row(i, o, sw, sy, nk, wk, yk, vk, scale, out, std, want_std):
    """Eq. (8) mean and eq. (P1) std of row ``i``, output ``o``, times ``scale``.

    ``sw = sum w``, ``sy = sum w yhat``; with ``want_std`` the per-RF ``w`` (0 for
    inactive RFs), ``yhat`` and ``sigma^2 (1 + h)`` in ``wk, yk, vk`` (nk,).
    """
    if sw > 0.0:
        mean = sy / sw
        out[i, o] = mean * scale
        if want_std:
            sv = 0.0
            for k in range(nk):
                if wk[k] > 0.0:
                    dv = yk[k] - mean
                    sv += wk[k] * (vk[k] + dv * dv)
            std[i, o] = math.sqrt(sv / sw) * scale
    else:
        out[i, o] = 0.0
        if want_std:
            std[i, o] = np.inf


@_jit
def predict_compact(
    X, U, norm_in, norm_u, norm_out, offs, lead, KX, MT, KU, KS, P, out, std, want_std
):
    """Eq. (8) weighted average over trusted RFs with ``w > w_cutoff``, every row and output.

    ``X`` (n, d_x), ``U`` (n, d_u) in raw units (``U`` is ``X`` in standard mode), scaled
    here by ``norm_in`` (d_x,), ``norm_u`` (d_u,); compact RF arrays as built by
    :func:`gather_trusted` (output ``o`` in rows ``offs[o]:offs[o + 1]``), ``lead`` from
    :func:`share_kernels`. ``out`` (n, n_out) receives the prediction times ``norm_out``;
    if ``want_std``, ``std`` (n, n_out) the predictive standard deviation (eq. P1)
    times ``norm_out``. Rows no RF covers get 0 and inf.

    Returns False, writing nothing, if ``X`` or ``U`` holds a non-finite value.

    The quadratic form of an RF stops as soon as its partial sum reaches the cut-off
    ``-2 log w_cutoff``: the terms are non-negative, so the full sum would not be below
    it either and the RF would be skipped all the same.
    """
    n = X.shape[0]
    dx = X.shape[1]
    du = U.shape[1]
    n_out = offs.shape[0] - 1
    if not all_finite(X, U, np.empty((0, 0))):
        return False
    full = MT.shape[0] > 0
    qcut = _qcut(P[P_W_CUTOFF])
    nmax = 0
    for o in range(n_out):
        if offs[o + 1] - offs[o] > nmax:
            nmax = offs[o + 1] - offs[o]
    nb_ = nmax if want_std else 0
    wk = np.empty(nb_)
    yk = np.empty(nb_)
    vk = np.empty(nb_)
    qb = np.empty(offs[n_out])
    Xn = _scaled(X, norm_in)
    Un = _scaled(U, norm_u)
    for i in range(n):
        for o in range(n_out):
            base = offs[o]
            nk = offs[o + 1] - base
            qbase = offs[lead[o]]
            own = lead[o] == o
            sw = 0.0
            sy = 0.0
            for k in range(nk):
                kk = base + k
                if own:
                    q = 0.0
                    if full:
                        for r in range(dx):
                            a = 0.0
                            for j in range(r, dx):
                                a += MT[kk, r, j] * (Xn[i, j] - KX[kk, 0, j])
                            q += a * a
                            if q >= qcut:
                                break
                    else:
                        for j in range(dx):
                            a = KX[kk, 1, j] * (Xn[i, j] - KX[kk, 0, j])
                            q += a * a
                            if q >= qcut:
                                break
                    qb[kk] = q
                else:
                    q = qb[qbase + k]
                if want_std:
                    wk[k] = 0.0
                if q < qcut:
                    w = math.exp(-0.5 * q)
                    yh = KS[kk, KS_B0]
                    if want_std:
                        h = KS[kk, KS_IW]
                        for m in range(du):
                            d = Un[i, m] - KU[kk, KU_UMEAN, m]
                            yh += KU[kk, KU_BETA, m] * d
                            h += d * d * KU[kk, KU_ISS, m]
                        wk[k] = w
                        yk[k] = yh
                        vk[k] = KS[kk, KS_S2] * (1.0 + h)
                    else:
                        for m in range(du):
                            yh += KU[kk, KU_BETA, m] * (Un[i, m] - KU[kk, KU_UMEAN, m])
                    sw += w
                    sy += w * yh
            _finish_row(i, o, sw, sy, nk, wk, yk, vk, norm_out[o], out, std, want_std)
    return True


@_jit
def predict_direct(X, U, norm_in, norm_u, o, norm_out, K, C, MM, V, S, P, out, std, want_std):
    """:func:`predict_compact` for one output ``o``, read straight from its RF arrays.

    For the first prediction after a change of the model, when building the compact
    copy would cost more than the prediction: the same arithmetic in the same order (so
    the same bits), with the trusted test ``n_data > min_data`` and the reciprocals of
    :func:`gather_trusted` evaluated on the fly. Writes column ``o`` of ``out`` (n, n_out)
    (and of ``std`` if ``want_std``), scaled by ``norm_out``; returns False, writing
    nothing, if ``X`` or ``U`` holds a non-finite value.
    """
    n = X.shape[0]
    dx = X.shape[1]
    du = U.shape[1]
    if not all_finite(X, U, np.empty((0, 0))):
        return False
    diag = P[P_DIAG_ONLY] > 0.5
    qcut = _qcut(P[P_W_CUTOFF])
    mind = P[P_MIN_DATA]
    intercept = P[P_INTERCEPT] > 0.5
    nb_ = K if want_std else 0
    wk = np.empty(nb_)
    yk = np.empty(nb_)
    vk = np.empty(nb_)
    Xn = _scaled(X, norm_in)
    Un = _scaled(U, norm_u)
    for i in range(n):
        sw = 0.0
        sy = 0.0
        for k in range(K):
            if want_std:
                wk[k] = 0.0
            if S[k, S_NDATA] <= mind:
                continue
            q = 0.0
            if diag:
                for j in range(dx):
                    a = C[k, 1, j] * (Xn[i, j] - C[k, 0, j])
                    q += a * a
                    if q >= qcut:
                        break
            else:
                for r in range(dx):
                    a = 0.0
                    for j in range(r, dx):
                        a += MM[k, MM_M, r, j] * (Xn[i, j] - C[k, 0, j])
                    q += a * a
                    if q >= qcut:
                        break
            if q < qcut:
                w = math.exp(-0.5 * q)
                yh = S[k, S_B0]
                if want_std:
                    h = 1.0 / S[k, S_W] if intercept else 0.0
                    for m in range(du):
                        d = Un[i, m] - V[k, V_UMEAN, m]
                        yh += V[k, V_BETA, m] * d
                        ss = V[k, V_SSE, m]
                        h += d * d * (1.0 / ss if ss > SS_FLOOR else 0.0)
                    wk[k] = w
                    yk[k] = yh
                    vk[k] = S[k, S_E] / S[k, S_W] * (1.0 + h)
                else:
                    for m in range(du):
                        yh += V[k, V_BETA, m] * (Un[i, m] - V[k, V_UMEAN, m])
                sw += w
                sy += w * yh
        _finish_row(i, o, sw, sy, K, wk, yk, vk, norm_out, out, std, want_std)
    return True
