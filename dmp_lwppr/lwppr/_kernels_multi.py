"""Numba kernels over all outputs at once: one call per sample instead of one per output.

A multi-output model keeps one RF set per output (:class:`~dmp_lwppr.lwppr._model.RFSet`);
on-line use (one row per call, e.g. the 32 torques of section 3.1) spent most of a call
in the Python loop over the outputs and the dispatch of one kernel per output. These
kernels take the per-output arrays as typed lists (:class:`~dmp_lwppr.lwppr._model.RFLists`)
and run the single-output kernels over the outputs in order, so the arithmetic and its
order are those of the per-output calls (the same bits).
"""

from __future__ import annotations

import math

import numpy as np

from dmp_lwppr.lwppr._kernels_predict import predict_direct
from dmp_lwppr.lwppr._kernels_update import (
    _init_rf,
    _quad_diag_all,
    partial_fit_rows,
    update_rf,
)
from dmp_lwppr.lwppr._layout import (
    MAX_PROJ,
    P_DIAG_ONLY,
    P_MAX_RFS,
    P_W_CUTOFF,
    P_W_GEN,
    _jit,
    quad_full,
)


@_jit
def partial_fit_outputs(X, U, Yt, o0, start, Ks, Cs, MMs, Vs, Ss, CCs, P, M0, blocked, shared):
    """:func:`~dmp_lwppr.lwppr._kernels_update.partial_fit_rows` for outputs ``o0..``.

    Output ``o0`` from row ``start``, the following outputs from row 0; ``Yt`` (n_out, n),
    ``Ks`` (n_out,) int64 the RF counts (updated in place), ``Cs, MMs, Vs, Ss, CCs`` the
    outputs' RF arrays. Returns ``(o, next_row)``: ``o == n_out`` when all rows of all
    outputs are done, else output ``o``'s arrays are full at row ``next_row`` and the
    caller grows them and calls again with ``o0, start = o, next_row``.

    ``shared``: the outputs share ``C, MM, CC`` (:func:`_partial_fit_shared`); a full
    array returns ``(0, row)`` and the caller grows all outputs' arrays.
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
def _partial_fit_shared(X, U, Yt, start, Ks, C, MM, Vs, Ss, CC, P, M0, blocked):
    """Rows ``start..`` through all outputs whose RFs share ``C, MM, CC``.

    Valid when every output has the same RFs (``share_moments`` of
    :mod:`~dmp_lwppr.lwppr._model`: a fixed metric, no pruning): the activations are
    computed once per row, and each active RF is updated for every output in turn while
    its moments are in cache, only the first output adding the sample to ``CC`` (the
    others read them after that update, as they would their own copy). Each output's
    arithmetic and its order are those of
    :func:`~dmp_lwppr.lwppr._kernels_update.partial_fit_rows` (the same bits). Returns
    ``(n_out, 0)`` when done, ``(0, row)`` when the arrays are full at ``row``.
    """
    n = X.shape[0]
    n_out = Yt.shape[0]
    K = Ks[0]
    cap = C.shape[0]
    ws = np.empty((3 + 2 * MAX_PROJ, U.shape[1]))
    qv = np.empty(cap)
    diag = P[P_DIAG_ONLY] > 0.5
    wcut = P[P_W_CUTOFF]
    for i in range(start, n):
        if K + 1 > cap:
            return 0, i
        x = X[i]
        u = U[i]
        if diag:
            _quad_diag_all(X, i, C, K, qv)
        else:
            for k in range(K):
                qv[k] = quad_full(X, i, C, MM, k)
        wmax = 0.0
        kmax = -1
        for k in range(K):
            w = math.exp(-0.5 * qv[k])
            if w > wmax:
                wmax = w
                kmax = k
            if w > wcut:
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
def predict_direct_outputs(X, U, norm_in, norm_u, norm_out, Ks, Cs, MMs, Vs, Ss, P, out, std,
                           want_std):  # fmt: skip
    """:func:`~dmp_lwppr.lwppr._kernels_predict.predict_direct` for every output in turn.

    Arguments as there, with the outputs' arrays as lists and ``norm_out`` (n_out,);
    returns False (``out`` partly written) if ``X`` or ``U`` holds a non-finite value.
    """
    for o in range(len(Cs)):
        ok = predict_direct(
            X, U, norm_in, norm_u, o, norm_out[o], Ks[o], Cs[o], MMs[o], Vs[o], Ss[o], P,
            out, std, want_std,
        )  # fmt: skip
        if not ok:
            return False
    return True
