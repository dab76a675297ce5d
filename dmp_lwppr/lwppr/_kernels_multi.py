"""Numba kernels over all outputs at once: one call per sample instead of one per output.

A multi-output model keeps one RF set per output (:class:`~dmp_lwppr.lwppr._model.RFSet`);
on-line use (one row per call, e.g. the 32 torques of section 3.1) spent most of a call
in the Python loop over the outputs and the dispatch of one kernel per output. These
kernels take the per-output arrays as typed lists (:class:`~dmp_lwppr.lwppr._model.RFLists`)
and run the single-output kernels over the outputs in order, so the arithmetic and its
order are those of the per-output calls (the same bits).

Outputs that share one RF set (``shared_rfs``, or a fixed metric without pruning) are
updated by :func:`_partial_fit_shared`; with a learned metric each RF's one metric ``M_k``
takes one step of eq. D6 per sample on the mean of the outputs' costs
(:func:`_update_shared_rf`)::

    dJ/dw = (1/n_out) sum_o dJ_o/dw,   d2J/dw2 = (1/n_out) sum_o d2J_o/dw2,
    M_k <- M_k - alpha_k trans [dJ/dw dw/dM + (w/W) 4 gamma M D].
"""

from __future__ import annotations

import math

import numpy as np

from dmp_lwppr.lwppr._kernels_ipls_rows import ipls_fit_rows, ipls_fit_shared
from dmp_lwppr.lwppr._kernels_metric import metric_derivs, metric_step
from dmp_lwppr.lwppr._kernels_predict import _finish_row, _scaled, predict_direct
from dmp_lwppr.lwppr._kernels_update import (
    _init_rf,
    activations,
    partial_fit_rows,
    update_rf,
)
from dmp_lwppr.lwppr._layout import (
    MAX_PROJ,
    P_DIAG_ONLY,
    P_EENS,
    P_INTERCEPT,
    P_MAX_RFS,
    P_MIN_DATA,
    P_N_METRIC,
    P_PENALTY,
    P_PREQ,
    P_SWENS,
    P_UPDATE_D,
    P_W_CUTOFF,
    P_W_GEN,
    S_B0,
    S_E,
    S_E2,
    S_E2M,
    S_EM,
    S_NDATA,
    S_W,
    SS_FLOOR,
    V_BETA,
    V_SSE,
    V_UMEAN,
    _jit,
    _qcut,
    all_finite,
    rf_error,
)


@_jit
def partial_fit_outputs(X, U, Yt, o0, start, Ks, Cs, MMs, Vs, Ss, CCs, P, M0, blocked,
                        shared):  # fmt: skip
    """:func:`~dmp_lwppr.lwppr._kernels_update.partial_fit_rows` for outputs ``o0..``.

    Output ``o0`` from row ``start``, the following outputs from row 0; ``Yt`` (n_out, n),
    ``Ks`` (n_out,) int64 the RF counts (updated in place), ``Cs, MMs, Vs, Ss, CCs`` the
    outputs' RF arrays. Returns ``(o, next_row)``: ``o == n_out`` when all rows of all
    outputs are done, else output ``o``'s arrays are full at row ``next_row`` and the
    caller grows them and calls again with ``o0, start = o, next_row``.

    ``shared``: the outputs share ``C, MM, CC`` (:func:`_partial_fit_shared`); a full
    array returns ``(0, row)`` and the caller grows all outputs' arrays. The moments
    model only: ``local_model="incremental_pls"`` has :func:`ipls_fit_outputs` (two
    kernels, so that neither compiles the other's).
    """
    n = X.shape[0]
    n_out = Yt.shape[0]
    if shared:
        return _partial_fit_shared(X, U, Yt, start, Ks, Cs[0], MMs[0], Vs, Ss, CCs[0], P, M0,
                                   blocked)  # fmt: skip
    i = start
    for o in range(o0, n_out):
        i, K = partial_fit_rows(
            X, U, Yt[o], i, Ks[o], Cs[o], MMs[o], Vs[o], Ss[o], CCs[o], P, M0, blocked
        )
        Ks[o] = K
        if i < n:
            return o, i
        i = 0
    return n_out, 0


@_jit
def ipls_fit_outputs(X, U, Yt, o0, start, Ks, Cs, MMs, Vs, Ss, PLs, P, M0, blocked, shared):
    """:func:`partial_fit_outputs` for ``local_model="incremental_pls"``.

    The same arguments and returns, with ``PLs`` the outputs' incremental-PLS statistics
    (:mod:`~dmp_lwppr.lwppr._kernels_ipls_rows`) in place of the moments ``CCs``.
    """
    n = X.shape[0]
    n_out = Yt.shape[0]
    if shared:
        return ipls_fit_shared(X, U, Yt, start, Ks, Cs[0], MMs[0], Vs, Ss, PLs, P, M0, blocked)
    i = start
    for o in range(o0, n_out):
        i, K = ipls_fit_rows(
            X, U, Yt[o], i, Ks[o], Cs[o], MMs[o], Vs[o], Ss[o], PLs[o], P, M0, blocked
        )
        Ks[o] = K
        if i < n:
            return o, i
        i = 0
    return n_out, 0


@_jit
def _partial_fit_shared(X, U, Yt, start, Ks, C, MM, Vs, Ss, CC, P, M0, blocked):
    """Rows ``start..`` through all outputs whose RFs share ``C, MM, CC``.

    Valid when every output has the same RFs (``share_moments`` of
    :mod:`~dmp_lwppr.lwppr._model`, no pruning): the activations are computed once per
    row, and each active RF is updated for every output in turn while its moments are in
    cache, only the first output adding the sample to ``CC`` (the others read them after
    that update, as they would their own copy). With a fixed metric each output's
    arithmetic and its order are those of
    :func:`~dmp_lwppr.lwppr._kernels_update.partial_fit_rows` (the same bits); with
    ``update_D`` the RF's one metric then takes one step on the outputs' mean cost
    (:func:`_update_shared_rf`). Returns ``(n_out, 0)`` when done, ``(0, row)`` when
    the arrays are full at ``row``.
    """
    n = X.shape[0]
    n_out = Yt.shape[0]
    K = Ks[0]
    cap = C.shape[0]
    ws = np.empty((3 + 2 * MAX_PROJ, U.shape[1]))
    qv = np.empty(cap)
    diag = P[P_DIAG_ONLY] > 0.5
    wcut = P[P_W_CUTOFF]
    metric = P[P_UPDATE_D] > 0.5
    ees = np.zeros(n_out)
    eh = np.empty((3, n_out))  # per output: (epre, e, h) of update_rf
    for i in range(start, n):
        if K + 1 > cap:
            return 0, i
        x = X[i]
        u = U[i]
        activations(X, i, C, MM, K, qv, diag)
        if metric and P[P_PREQ] > 2.5:
            _ensemble_errors(u, Yt, i, K, qv, Vs, Ss, P, ees)
        wmax = 0.0
        kmax = -1
        for k in range(K):
            w = math.exp(-0.5 * qv[k])
            if w > wmax:
                wmax = w
                kmax = k
            if w > wcut and metric:
                _update_shared_rf(k, x, u, Yt, i, w, C, MM, Vs, Ss, CC, P, ws, ees, eh)
            elif w > wcut:
                for o in range(n_out):
                    update_rf(k, x, u, Yt[o, i], w, C, MM, Vs[o], Ss[o], CC, P, True, ws,
                              o == 0)  # fmt: skip
        if wmax <= P[P_W_GEN] and K >= P[P_MAX_RFS]:
            blocked[0] += n_out
        elif wmax <= P[P_W_GEN]:
            for o in range(n_out):
                y = Yt[o, i]
                _init_rf(K, x, u, y, C, MM, Vs[o], Ss[o], CC, P, M0, kmax, o == 0)
                update_rf(K, x, u, y, 1.0, C, MM, Vs[o], Ss[o], CC, P, False, ws, o == 0)
            K += 1
        for o in range(n_out):
            Ks[o] = K
    return n_out, 0


@_jit
def _ensemble_errors(u, Yt, i, K, qv, Vs, Ss, P, ees):
    """Each output's error of the joint prediction (eq. 8) before row ``i``, into ``ees``.

    ``ees[o] = sum_k w_k (y_o - yhat_ok) / sum_k w_k`` over the trusted RFs with ``w_k >
    w_cutoff`` (the same for every output), their sum of activations into ``P[P_SWENS]``
    (0: none, and ``ees`` 0): the terms of eq. D9 for all outputs sharing the RFs.
    """
    n_out = Yt.shape[0]
    intercept = P[P_INTERCEPT] > 0.5
    S0 = Ss[0]
    sw = 0.0
    for o in range(n_out):
        ees[o] = 0.0
    for k in range(K):
        w = math.exp(-0.5 * qv[k])
        if w <= P[P_W_CUTOFF] or S0[k, S_NDATA] <= P[P_MIN_DATA]:
            continue
        sw += w
        for o in range(n_out):
            ees[o] += w * rf_error(k, u, Yt[o, i], Vs[o], Ss[o], intercept)
    if sw > 0.0:
        for o in range(n_out):
            ees[o] /= sw
    P[P_SWENS] = sw


@_jit
def _update_shared_rf(k, x, u, Yt, i, w, C, MM, Vs, Ss, CC, P, ws, ees, eh):
    """RF ``k`` of all outputs updated by row ``i``, then one step of its shared metric.

    Each output's local model is updated by
    :func:`~dmp_lwppr.lwppr._kernels_update.update_rf` without its metric step, which
    returns that output's ``(epre, e, h)`` into ``eh[:, o]`` (workspace (3, n_out)); then,
    once the RF is trained (its gates), ``M_k`` takes one step of eq. D6 on the field's
    cost, the mean of the outputs' costs ``J = (1/n_out) sum_o J_o`` (each with its
    penalty; the minimiser of their sum, on the scale of one output's cost, so that
    ``init_alpha`` and ``meta_rate`` keep their one-output meaning)::

        dJ/dw = (1/n_out) sum_o dJ_o/dw,   d2J/dw2 = (1/n_out) sum_o d2J_o/dw2,

    (:func:`~dmp_lwppr.lwppr._kernels_metric.metric_derivs` per output with its
    prequential error ``epre_o``, hat value, residual and ``ees[o]`` of eq. D9), the
    penalty ``gamma = penalty / d_x`` as for one output, the transient factor that of
    the summed traces, ``min(1, (sum_o E2_o / sum_o E_o)^4)``, and the IDBD rates (one
    per entry of ``M_k``) those of the one metric. The step on the sum (rates ``n_out``
    times larger) shrank the RFs of the 32-output figure-8 (``docs/decisions.md`` 17a).
    """
    n_out = Yt.shape[0]
    intercept = P[P_INTERCEPT] > 0.5
    for o in range(n_out):
        eh[0, o], eh[1, o], eh[2, o] = update_rf(
            k, x, u, Yt[o, i], w, C, MM, Vs[o], Ss[o], CC, P, False, ws, o == 0
        )
    nd = Ss[0][k, S_NDATA]
    if nd <= P[P_MIN_DATA] or nd <= P[P_N_METRIC]:
        return
    ut = ws[0]  # u - ubar_k after the update, the same for every output
    preq = P[P_PREQ] > 0.5
    dJ = 0.0
    d2J = 0.0
    num = 0.0
    den = 0.0
    W = 1.0
    for o in range(n_out):
        S = Ss[o]
        P[P_EENS] = ees[o]
        W, a, b = metric_derivs(k, w, eh[1, o], eh[2, o], ut, intercept, Vs[o], S, P, eh[0, o])
        dJ += a
        d2J += b
        num += S[k, S_E2M] if preq else S[k, S_E2]
        den += S[k, S_EM] if preq else S[k, S_E]
    trans = num / (den + 1e-300)
    trans = trans * trans
    trans = trans * trans
    if trans > 1.0:
        trans = 1.0
    metric_step(k, x, w, W, dJ / n_out, d2J / n_out, trans, P[P_PENALTY] / x.shape[0], C, MM,
                P)  # fmt: skip


@_jit
def predict_direct_outputs(X, U, norm_in, norm_u, norm_out, Ks, Cs, MMs, Vs, Ss, P, out, std,
                           want_std, shared):  # fmt: skip
    """:func:`~dmp_lwppr.lwppr._kernels_predict.predict_direct` for every output in turn.

    Arguments as there, with the outputs' arrays as lists and ``norm_out`` (n_out,);
    ``shared`` (the outputs share ``C``, diagonal metrics): the activations are computed
    once for all outputs (:func:`_predict_direct_shared`). Returns False (``out`` partly
    written) if ``X`` or ``U`` holds a non-finite value.
    """
    if shared and P[P_DIAG_ONLY] > 0.5:
        return _predict_direct_shared(X, U, norm_in, norm_u, norm_out, Ks[0], Cs[0], Vs, Ss,
                                      P, out, std, want_std)  # fmt: skip
    for o in range(len(Cs)):
        ok = predict_direct(
            X, U, norm_in, norm_u, o, norm_out[o], Ks[o], Cs[o], MMs[o], Vs[o], Ss[o], P,
            out, std, want_std,
        )  # fmt: skip
        if not ok:
            return False
    return True


@_jit
def _rf_mean(k, Un, i, V, S, du, intercept, want_std):
    """``(yhat_k, sigma_k^2 (1 + h_k))`` of RF ``k`` at row ``i`` (as ``predict_direct``)."""
    yh = S[k, S_B0]
    if not want_std:
        for m in range(du):
            yh += V[k, V_BETA, m] * (Un[i, m] - V[k, V_UMEAN, m])
        return yh, 0.0
    h = 1.0 / S[k, S_W] if intercept else 0.0
    for m in range(du):
        d = Un[i, m] - V[k, V_UMEAN, m]
        yh += V[k, V_BETA, m] * d
        ss = V[k, V_SSE, m]
        h += d * d * (1.0 / ss if ss > SS_FLOOR else 0.0)
    return yh, S[k, S_E] / S[k, S_W] * (1.0 + h)


@_jit
def _predict_direct_shared(X, U, norm_in, norm_u, norm_out, K, C, Vs, Ss, P, out, std,
                           want_std):  # fmt: skip
    """``predict_direct`` of all outputs sharing the centres and diagonal metrics ``C``.

    The activation of each RF (the same for every output) is computed once per row;
    each output's sums are those of ``predict_direct`` in the same order (same bits).
    """
    n_out = len(Vs)
    du = U.shape[1]
    if not all_finite(X, U, np.empty((0, 0))):
        return False
    qcut = _qcut(P[P_W_CUTOFF])
    mind = P[P_MIN_DATA]
    intercept = P[P_INTERCEPT] > 0.5
    nb_ = K if want_std else 0
    wk = np.empty(nb_)
    yk = np.empty(nb_)
    vk = np.empty(nb_)
    act = np.empty(K)
    Xn = _scaled(X, norm_in)
    Un = _scaled(U, norm_u)
    for i in range(X.shape[0]):
        for k in range(K):
            q = 0.0
            for j in range(X.shape[1]):
                a = C[k, 1, j] * (Xn[i, j] - C[k, 0, j])
                q += a * a
                if q >= qcut:
                    break
            act[k] = math.exp(-0.5 * q) if q < qcut else -1.0
        for o in range(n_out):
            V = Vs[o]
            S = Ss[o]
            sw = 0.0
            sy = 0.0
            for k in range(K):
                if want_std:
                    wk[k] = 0.0
                if S[k, S_NDATA] <= mind or act[k] < 0.0:
                    continue
                w = act[k]
                yh, vh = _rf_mean(k, Un, i, V, S, du, intercept, want_std)
                if want_std:
                    wk[k] = w
                    yk[k] = yh
                    vk[k] = vh
                sw += w
                sy += w * yh
            _finish_row(i, o, sw, sy, K, wk, yk, vk, norm_out[o], out, std, want_std)
    return True
