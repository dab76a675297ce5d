"""Numba kernel of the streaming distance-metric step of one RF (paper eq. 7).

The cost, its gradient and the incremental rule (eqs. D1-D9) are written in
:mod:`dmp_lwppr.lwppr._metric`; :func:`_update_metric` takes one step of eq. D6 (or D7 in
the prequential mode, with the floor of D8 and, by default, the cooperative term of D9),
with incremental delta-bar-delta learning rates as in LWPR. Normalised units.
"""

from __future__ import annotations

import math

import numpy as np

from dmp_lwppr.lwppr._layout import (
    MM_ALPHA,
    MM_H,
    MM_LOGA,
    MM_M,
    P_DIAG_ONLY,
    P_EENS,
    P_KEEP_RATE,
    P_MAX_STEP,
    P_META,
    P_META_RATE,
    P_METRIC_FLOOR,
    P_PENALTY,
    P_PREQ,
    P_SWENS,
    S_E,
    S_E3,
    S_EM,
    S_W,
    S_WM,
    SS_FLOOR,
    V_R,
    V_SSE,
    _jit,
    quad_full,
)

#: Weight of the cooperative term of eq. D9 (``metric_error="cooperative"``; 1, 2, 4
#: measured in docs/decisions.md, 5n).
COOPERATIVE_GAIN = 2.0


@_jit
def dJ1_dw(w, e, h, W, E, E3, R, ut, SS, intercept):  # noqa: N803
    """Derivative of the LOO cost J1 (eq. D3 of :mod:`~dmp_lwppr.lwppr._metric`) w.r.t. the sample weight.

    Uses the memory traces *after* they include the sample: ``W, E, E3`` scalars and
    ``R, SS`` (d_u,) vectors; ``ut`` (d_u,) the centred regression input.
    """
    q = 1.0 / (1.0 - w * h)
    val = -E / (W * W) + e * e * q * q * q * (1.0 + w * h) / W
    corr = 0.0
    if intercept:
        corr += E3 / (W * W)
    for m in range(ut.shape[0]):
        if SS[m] > SS_FLOOR:
            corr += ut[m] * ut[m] * R[m] / (SS[m] * SS[m])
    return val - 2.0 * corr / W


@_jit
def _update_metric(k, x, w, e, h, ut, intercept, trans, C, MM, V, S, P, epre):
    """One gradient step on M_k (eqs. D3-D8 of :mod:`~dmp_lwppr.lwppr._metric`), with IDBD meta.

    ``e`` is the sample's residual, ``h`` its hat value, ``ut`` its centred regression
    input; the traces W, E, E3, R, SS already include the sample. ``trans`` in [0, 1]
    scales the step down while the RF is in transient (LWPR's ``transMul``). With
    ``metric_error="prequential"`` (``P_PREQ``) the LOO error of the cost is the RF's
    prediction error *before* it saw the sample, ``epre`` (eq. D7: ``dJ1/dw = (epre^2 -
    E_m / W_m) / W_m`` with the metric traces ``W_m = sum w``, ``E_m = sum w epre^2``
    discounted by ``metric_lambda``, as LWPR's ``e_cv``).
    """
    W, dJdw, d2Jdw2 = metric_derivs(k, w, e, h, ut, intercept, V, S, P, epre)
    metric_step(k, x, w, W, dJdw, d2Jdw2, trans, P[P_PENALTY] / x.shape[0], C, MM, P)


@_jit
def metric_derivs(k, w, e, h, ut, intercept, V, S, P, epre):
    """``(W, dJ1/dw, d2J1/dw2)`` of RF ``k`` for the sample (eqs. D3, D7, D9; arguments as
    :func:`_update_metric`); ``d2J1/dw2`` is 0 without ``meta``."""
    W = S[k, S_W]
    E = S[k, S_E]
    preq = P[P_PREQ] > 0.5
    if preq:
        # the metric's own traces (forgetting factor metric_lambda)
        W = S[k, S_WM]
        E = S[k, S_EM]
        dJdw = (epre * epre - E / W) / W
        if P[P_PREQ] > 2.5 and P[P_SWENS] > 0.0:
            # eq. D9: plus the derivative of the RFs' joint squared error (eq. 8) in w_k
            ee = P[P_EENS]
            dJdw += COOPERATIVE_GAIN * 2.0 * ee * (epre - ee) / W
    else:
        dJdw = dJ1_dw(w, e, h, W, E, S[k, S_E3], V[k, V_R], ut, V[k, V_SSE], intercept)
    meta = P[P_META] > 0.5
    d2Jdw2 = 0.0
    if meta and preq:
        # LWPR's own-sample curvature of the metric cost (lwpr_aux.c, ddJ1dwdw without its
        # projection-space H terms): its e^2 h term is the change of the sample's
        # leave-one-out factor (eq. D7 of _metric.py; docs/decisions.md, LWPPR 5s)
        hs = h - (1.0 / S[k, S_W] if intercept else 0.0)
        d2Jdw2 = (2.0 * (e * e * hs - epre * epre / W) + E / (W * W)) / W
        if P[P_PREQ] > 2.5 and P[P_SWENS] > 0.0:
            # Gauss-Newton curvature of the cooperative term of D9
            dee = epre - P[P_EENS]
            d2Jdw2 += COOPERATIVE_GAIN * 2.0 * dee * dee / (P[P_SWENS] * W)
    elif meta:
        # own-sample second derivative of J1 (derivative of the first two terms of D3)
        wh = w * h
        q = 1.0 / (1.0 - wh)
        e2 = e * e
        d2Jdw2 = (
            -e2 * q * q / W
            + 2.0 * E / (W * W)
            + e2 * h * q**4 * (4.0 + 2.0 * wh)
            - e2 * q**3 * (1.0 + wh) / W
        ) / W
    return W, dJdw, d2Jdw2


@_jit
def metric_step(k, x, w, W, dJdw, d2Jdw2, trans, gam, C, MM, P):
    """The step of eq. D6 on ``M_k`` (and IDBD rates) from ``dJ1/dw``, ``d2J1/dw2``.

    ``W`` the weight sum of :func:`metric_derivs`, ``gam`` the penalty's weight (``penalty
    / d_x`` for one output's cost).
    """
    dx = x.shape[0]
    diag = P[P_DIAG_ONLY] > 0.5
    M = MM[k, MM_M]
    meta = P[P_META] > 0.5
    maxM = 0.0
    for r in range(dx):
        hi = r + 1 if diag else dx
        for col in range(r, hi):
            if abs(M[r, col]) > maxM:
                maxM = abs(M[r, col])
    wW = w / W
    mr = P[P_META_RATE]
    if diag:
        D = np.empty((0, 0))
        MDm = D
    else:
        # D = M^T M and the penalty's M D (eq. D5), both from the metric before this step
        # (as LWPR, which takes every derivative before it updates M), as two small BLAS
        # products: the triple loops they replace were two thirds of the cost of a
        # full-metric step in 20-D (docs/decisions.md, LWPPR 5q)
        D = np.dot(M.T, M)
        MDm = np.dot(M, D)
    # per-RF constants and 2-D views, so that the loop over entries indexes little
    dxv = np.empty(dx)
    for j in range(dx):
        dxv[j] = x[j] - C[k, 0, j]
    Ma = MM[k, MM_ALPHA]
    Mb = MM[k, MM_LOGA]
    Mh = MM[k, MM_H]
    pen = wW * 4.0 * gam
    pen2 = 4.0 * gam
    mtr = mr * trans
    thr = P[P_MAX_STEP] * maxM
    lower_rate = not (meta and P[P_KEEP_RATE] > 0.5)
    fl = P[P_METRIC_FLOOR] * maxM
    for r in range(dx):
        # a_r = (M dx)_r and sum_j M_rj^2
        if diag:
            ar = M[r, r] * dxv[r]
            sumM2 = M[r, r] * M[r, r]
        else:
            ar = 0.0
            sumM2 = 0.0
            for j in range(r, dx):
                ar += M[r, j] * dxv[j]
                sumM2 += M[r, j] * M[r, j]
        # metric_floor (eq. D8): the chain-rule factor of row r as if M_rr were at least
        # metric_floor * max|M|, so that an entry near 0 (an RF infinitely wide along
        # input r) still receives the gradient dJ/dD_rr, which does not vanish there
        if M[r, r] < fl:
            ar += (fl - M[r, r]) * dxv[r]
        hi = r + 1 if diag else dx
        for col in range(r, hi):
            dxc = dxv[col]
            dwdM = -w * ar * dxc
            # (M D)_{r,col} and D_{col,col} with D = M^T M
            if diag:
                Dcc = M[col, col] * M[col, col]
                MD = M[r, col] * Dcc
            else:
                Dcc = D[col, col]
                MD = MDm[r, col]
            g = dJdw * dwdM + pen * MD
            if meta:
                d2wdM2 = w * dxc * dxc * (ar * ar - 1.0)
                d2J2 = pen2 * (Dcc + sumM2 + M[r, col] * M[r, col])
                Hrc = wW * d2J2 + d2wdM2 * dJdw + dwdM * dwdM * d2Jdw2
                # incremental delta-bar-delta (Sutton 1992), with LWPR's clamps
                aux = mtr * g * Mh[r, col]
                if aux > 0.1:
                    aux = 0.1
                elif aux < -0.1:
                    aux = -0.1
                b = Mb[r, col] - aux
                if b > 10.0:
                    b = 10.0
                elif b < -10.0:
                    b = -10.0
                Mb[r, col] = b
                al = math.exp(b)
                Ma[r, col] = al
                f = 1.0 - al * Hrc * trans
                if f < 0.0:
                    f = 0.0
                Mh[r, col] = Mh[r, col] * f - al * trans * g
            step = Ma[r, col] * trans * g
            # LWPR's safeguard: a step that shrinks M (grows the RF) by more than a tenth
            # of M's largest entry halves the learning rate instead of being taken; with
            # meta learning the log-rate is kept (LWPR: alpha = exp(b) at the next step),
            # so repeated refusals do not freeze the metric
            if step > thr:
                Ma[r, col] *= 0.5
                if lower_rate:
                    Mb[r, col] = math.log(Ma[r, col])
            else:
                M[r, col] -= step
    for r in range(dx):
        # with the floor, keep M_rr >= 0 (D = M^T M is unchanged by the sign of a row)
        if M[r, r] < 0.0 and P[P_METRIC_FLOOR] > 0.0:
            for col in range(r, dx):
                M[r, col] = -M[r, col]
    for j in range(dx):
        C[k, 1, j] = M[j, j]


@_jit
def _quad_full_all(X, i, C, MM, K, qv):
    """``qv[k] = (x_i - c_k)^T M_k^T M_k (x_i - c_k)`` for ``k < K`` (full metrics).

    The activations of the streaming update with ``diag_only=False``: four RFs at a
    time, so that four independent running sums hide the latency of the additions; each
    RF's sums are the same sequence of operations as :func:`~dmp_lwppr.lwppr._layout.quad_full`
    (same bits). O(K d_x^2 / 2).
    """
    d = X.shape[1]
    k = 0
    while k + 4 <= K:
        q0 = 0.0
        q1 = 0.0
        q2 = 0.0
        q3 = 0.0
        for r in range(d):
            a0 = 0.0
            a1 = 0.0
            a2 = 0.0
            a3 = 0.0
            for j in range(r, d):
                xj = X[i, j]
                a0 += MM[k, 0, r, j] * (xj - C[k, 0, j])
                a1 += MM[k + 1, 0, r, j] * (xj - C[k + 1, 0, j])
                a2 += MM[k + 2, 0, r, j] * (xj - C[k + 2, 0, j])
                a3 += MM[k + 3, 0, r, j] * (xj - C[k + 3, 0, j])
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
        qv[k] = quad_full(X, i, C, MM, k)
        k += 1
