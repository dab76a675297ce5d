r"""Distance-metric step of an incremental-PLS RF (paper eq. 7 in projection space).

The derivative of the leave-one-out cost with respect to the sample's weight, ``dJ1/dw``,
comes in the three ``metric_error`` modes:

- ``"hat"``: LWPR's projection-space form (``lwpr_aux_update_distance_metric``;
  Vijayakumar et al. 2005, Table 3), with ``Ps_j = s_j / SS_j``, the hat value ``h = w
  sum_j s_j^2 / SS_j``, the cross-validation error ``e_cv`` (IP4's error of the used
  projections before the update), the fitted error ``e``, ``W = sum w``, ``E = sum w
  e_cv^2`` and the traces ``H_j, r_j`` (eq. IM1)::

      dJ1/dw = (e_cv^2 - E / W - sum_j (2 e Ps_j H_j + 2 Ps_j^2 r_j)) / W,
      d2J1/dw2 = (2 (e^2 h / w - e_cv^2 / W) + E / W^2
                  + 4 sum_j (e Ps_j / W + Ps_j sum_i s_i e Ps_i) H_j) / W,
      H_j <- lambda_j H_j + w s_j e_cv T / (1 - h),
      r_j <- lambda_j r_j + w^2 e_cv^2 s_j^2 T / (1 - h),

  with the transient factor ``T = min(1, (sum w e^2 / E)^4)``; only projections with
  ``n_data_j (1 - lambda_0) > 0.1`` enter.
- ``"prequential"`` and ``"cooperative"``: eqs. D7 and D9 of :mod:`dmp_lwppr.lwppr._metric`
  with the RF's prediction error before the sample ``epre`` and the metric traces
  (``metric_lambda``), as the moments model uses them (its transient factor too).

The step on ``M`` (eq. IM2) is the one of :func:`~dmp_lwppr.lwppr._kernels_metric._update_metric`
(LWPR's ``lwpr_aux_dist_derivatives``): ``dJ/dM_rc = dJ1/dw dw/dM_rc + (w / W) 4 gamma
(M D)_rc`` with ``dw/dM_rc = -w (M dx)_r dx_c``, ``gamma = penalty / d_x``, the metric
floor (D8), incremental delta-bar-delta meta learning with LWPR's clamps and the
one-sided step safeguard. O(d_x) for a diagonal metric, O(d_x^3) for a full one.
"""

from __future__ import annotations

import math

import numpy as np

from dmp_lwppr.lwppr._kernels_ipls import PL_ECV, PL_H, PL_LAM, PL_ND, PL_R, PL_SS, PL_SW
from dmp_lwppr.lwppr._kernels_metric import COOPERATIVE_GAIN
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
    P_MIN_DATA,
    P_PENALTY,
    P_PREQ,
    P_SWENS,
    S_E2,
    S_E2M,
    S_EM,
    S_NPROJ,
    S_WM,
    _jit,
)


@_jit
def _hat_terms(k, w, e, ecv, s, S, PL, P, R, meta, ok):
    """LWPR's ``(dJ1/dw, d2J1/dw2, T, h)`` of eq. IM1; ``ok`` (R,) receives derivOk."""
    lam0 = PL[k, PL_LAM, 0]
    h = 0.0
    for j in range(R):
        ok[j] = 1.0 if PL[k, PL_ND, j] * (1.0 - lam0) > 0.1 else 0.0
        if ok[j] > 0.5:
            h += s[j] * s[j] / PL[k, PL_SS, j]
    h *= w
    W = PL[k, PL_SW, 0]
    # E of the projections the prediction uses (the last one once trusted, as LWPR)
    last = R - 2 if R > 1 and PL[k, PL_ND, R - 1] <= P[P_MIN_DATA] else R - 1
    E = PL[k, PL_ECV, last]
    trans = S[k, S_E2] / (E + 1e-10)
    trans = trans * trans
    trans = trans * trans
    if trans > 1.0:
        trans = 1.0
    dJ = ecv * ecv - E / W
    sPse = 0.0
    for j in range(R):
        if ok[j] > 0.5:
            ps = s[j] / PL[k, PL_SS, j]
            dJ -= 2.0 * e * ps * PL[k, PL_H, j] + 2.0 * ps * ps * PL[k, PL_R, j]
            sPse += s[j] * e * ps
    dJ /= W
    d2 = 0.0
    if meta:
        d2 = 2.0 * (e * e * h / w - ecv * ecv / W) + E / (W * W)
        for j in range(R):
            if ok[j] > 0.5:
                ps = s[j] / PL[k, PL_SS, j]
                d2 += 4.0 * (e * ps / W + ps * sPse) * PL[k, PL_H, j]
        d2 /= W
    return dJ, d2, trans, h


@_jit
def _preq_terms(k, epre, S, P, meta):
    """``(dJ1/dw, d2J1/dw2, T)`` of eqs. D7 / D9 with the metric traces."""
    W = S[k, S_WM]
    E = S[k, S_EM]
    dJ = (epre * epre - E / W) / W
    coop = P[P_PREQ] > 2.5 and P[P_SWENS] > 0.0
    if coop:
        ee = P[P_EENS]
        dJ += COOPERATIVE_GAIN * 2.0 * ee * (epre - ee) / W
    d2 = 0.0
    if meta:
        d2 = (2.0 * E / (W * W) - 2.0 * epre * epre / W) / W
        if coop:
            dee = epre - P[P_EENS]
            d2 += COOPERATIVE_GAIN * 2.0 * dee * dee / (P[P_SWENS] * W)
    trans = S[k, S_E2M] / (S[k, S_EM] + 1e-300)
    trans = trans * trans
    trans = trans * trans
    return dJ, d2, (trans if trans < 1.0 else 1.0)


@_jit
def ipls_metric_step(k, x, w, e, ecv, epre, s, C, MM, S, PL, P, ok):
    """One step of eq. IM2 on ``M_k`` with ``dJ1/dw`` of the chosen mode (eq. IM1, D7, D9).

    ``s`` (R,) the projections of the sample with the updated ``U, P``; ``e`` the fitted
    error, ``ecv`` the cross-validation error, ``epre`` the error before the sample (D7);
    ``ok`` (>= R,) workspace. In the ``"hat"`` mode the traces ``H_j, r_j`` are updated
    after the step (IM1).
    """
    R = int(S[k, S_NPROJ])
    meta = P[P_META] > 0.5
    hat = P[P_PREQ] <= 0.5
    h = 0.0
    if hat:
        dJdw, d2Jdw2, trans, h = _hat_terms(k, w, e, ecv, s, S, PL, P, R, meta, ok)
        W = PL[k, PL_SW, 0]
    else:
        dJdw, d2Jdw2, trans = _preq_terms(k, epre, S, P, meta)
        W = S[k, S_WM]
    _m_step(k, x, w, W, dJdw, d2Jdw2, trans, C, MM, P)
    if hat:
        if h > 0.99:
            h = 0.99
        for j in range(R):
            if ok[j] > 0.5:
                lam = PL[k, PL_LAM, j]
                PL[k, PL_H, j] = lam * PL[k, PL_H, j] + w / (1.0 - h) * s[j] * ecv * trans
                PL[k, PL_R, j] = lam * PL[k, PL_R, j] + (
                    w * w * ecv * ecv / (1.0 - h) * s[j] * s[j] * trans
                )


@_jit
def _m_step(k, x, w, W, dJdw, d2Jdw2, trans, C, MM, P):
    """Eq. IM2: the gradient step (IDBD meta, floor D8, step safeguard) on ``M_k``."""
    dx = x.shape[0]
    diag = P[P_DIAG_ONLY] > 0.5
    meta = P[P_META] > 0.5
    gam = P[P_PENALTY] / dx
    M = MM[k, MM_M]
    maxM = 0.0
    for r in range(dx):
        for col in range(r, r + 1 if diag else dx):
            if abs(M[r, col]) > maxM:
                maxM = abs(M[r, col])
    wW = w / W
    mr = P[P_META_RATE]
    D = np.empty((0, 0))
    if not diag:
        D = np.zeros((dx, dx))
        for i in range(dx):
            for j in range(i, dx):
                sd = 0.0
                for r in range(i + 1):
                    sd += M[r, i] * M[r, j]
                D[i, j] = sd
                D[j, i] = sd
    fl = P[P_METRIC_FLOOR] * maxM
    for r in range(dx):
        ar = 0.0
        sumM2 = 0.0
        for j in range(r, r + 1 if diag else dx):
            ar += M[r, j] * (x[j] - C[k, 0, j])
            sumM2 += M[r, j] * M[r, j]
        if M[r, r] < fl:  # D8: the chain rule as if M_rr >= metric_floor max|M|
            ar += (fl - M[r, r]) * (x[r] - C[k, 0, r])
        for col in range(r, r + 1 if diag else dx):
            dxc = x[col] - C[k, 0, col]
            dwdM = -w * ar * dxc
            if diag:
                Dcc = M[col, col] * M[col, col]
                MD = M[r, col] * Dcc
            else:
                Dcc = D[col, col]
                MD = 0.0
                for j in range(dx):
                    MD += M[r, j] * D[j, col]
            g = dJdw * dwdM + wW * 4.0 * gam * MD
            if meta:
                d2wdM2 = w * dxc * dxc * (ar * ar - 1.0)
                d2J2 = 4.0 * gam * (Dcc + sumM2 + M[r, col] * M[r, col])
                Hrc = wW * d2J2 + d2wdM2 * dJdw + dwdM * dwdM * d2Jdw2
                aux = min(max(mr * trans * g * MM[k, MM_H, r, col], -0.1), 0.1)
                b = min(max(MM[k, MM_LOGA, r, col] - aux, -10.0), 10.0)
                MM[k, MM_LOGA, r, col] = b
                al = math.exp(b)
                MM[k, MM_ALPHA, r, col] = al
                f = max(1.0 - al * Hrc * trans, 0.0)
                MM[k, MM_H, r, col] = MM[k, MM_H, r, col] * f - al * trans * g
            step = MM[k, MM_ALPHA, r, col] * trans * g
            if step > P[P_MAX_STEP] * maxM:  # LWPR's safeguard (decision 5k for the rate)
                MM[k, MM_ALPHA, r, col] *= 0.5
                if not (meta and P[P_KEEP_RATE] > 0.5):
                    MM[k, MM_LOGA, r, col] = math.log(MM[k, MM_ALPHA, r, col])
            else:
                M[r, col] -= step
    for r in range(dx):
        if M[r, r] < 0.0 and P[P_METRIC_FLOOR] > 0.0:
            for col in range(r, dx):
                M[r, col] = -M[r, col]
    for j in range(dx):
        C[k, 1, j] = M[j, j]
