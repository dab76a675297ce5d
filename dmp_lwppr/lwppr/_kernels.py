"""Numba kernels of the LWPPR regressor (pure functions on preallocated arrays).

Everything here works in *normalised* units (inputs divided by ``norm_in`` / ``norm_u``,
outputs by ``norm_out``); :mod:`dmp_lwppr.lwppr.regressor` does the scaling and owns the state.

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
- ``P``  (NP,): model parameters, indexed by the ``P_*`` constants.

The equations (paper numbers refer to Schaal et al., section 2, and the corrected
E-step of ``docs/formulation.md``) are written in the docstrings of
:mod:`dmp_lwppr.lwppr.regressor`; the comments here point to them.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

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
) = range(28)
NP = 28
#: Largest number of PLS projections (``n_projections``).
MAX_PROJ = 8

PSI_FLOOR = 1e-12
SS_FLOOR = 1e-300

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
# (measured on a 1-D split-mode fit, 47 RFs x 1001 rows: 1.76 ms -> 0.19 ms).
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


@_jit
def _init_rf(k, x, u, y, C, MM, V, S, CC, P, M0, src):
    """Create RF ``k`` at ``x``: metric copied from RF ``src`` (or ``M0`` if ``src < 0``)."""
    dx = x.shape[0]
    du = u.shape[0]
    for j in range(dx):
        C[k, 0, j] = x[j]
    if src >= 0:
        for p in range(4):
            for i in range(dx):
                for j in range(dx):
                    MM[k, p, i, j] = MM[src, p, i, j]
    else:
        a0 = P[P_INIT_ALPHA]
        for i in range(dx):
            for j in range(dx):
                MM[k, MM_M, i, j] = M0[i, j]
                MM[k, MM_ALPHA, i, j] = a0 if j >= i else 0.0
                MM[k, MM_LOGA, i, j] = math.log(a0) if j >= i else 0.0
                MM[k, MM_H, i, j] = 0.0
    for j in range(dx):
        C[k, 1, j] = MM[k, MM_M, j, j]
    for r in range(NV):
        for m in range(du):
            V[k, r, m] = 0.0
    for m in range(du):
        V[k, V_PSIZ, m] = P[P_INIT_PSI_Z]
        V[k, V_SUU, m] = P[P_INIT_S2]
        V[k, V_SSE, m] = P[P_INIT_S2]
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
def dJ1_dw(w, e, h, W, E, E3, R, ut, SS, intercept):  # noqa: N803
    """Derivative of the LOO cost J1 (regressor docstring, eq. D3) w.r.t. the sample weight.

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
    """One gradient step on M_k (eqs. D3-D6 of the regressor docstring), with IDBD meta.

    ``e`` is the sample's residual, ``h`` its hat value, ``ut`` its centred regression
    input; the traces W, E, E3, R, SS already include the sample. ``trans`` in [0, 1]
    scales the step down while the RF is in transient (LWPR's ``transMul``). With
    ``metric_error="prequential"`` (``P_PREQ``) the LOO error of the cost is the RF's
    prediction error *before* it saw the sample, ``epre`` (eq. D7: ``dJ1/dw = (epre^2 -
    E_m / W_m) / W_m`` with the metric traces ``W_m = sum w``, ``E_m = sum w epre^2``
    discounted by ``metric_lambda``, as LWPR's ``e_cv``).
    """
    dx = x.shape[0]
    diag = P[P_DIAG_ONLY] > 0.5
    W = S[k, S_W]
    E = S[k, S_E]
    gam = P[P_PENALTY] / dx
    M = MM[k, MM_M]
    preq = P[P_PREQ] > 0.5
    if preq:
        # the metric's own traces (forgetting factor metric_lambda)
        W = S[k, S_WM]
        E = S[k, S_EM]
        dJdw = (epre * epre - E / W) / W
    else:
        dJdw = dJ1_dw(w, e, h, W, E, S[k, S_E3], V[k, V_R], ut, V[k, V_SSE], intercept)
    meta = P[P_META] > 0.5
    d2Jdw2 = 0.0
    if meta and preq:
        # own-sample second derivative of D7 (the W-dependence of its two terms)
        d2Jdw2 = (2.0 * E / (W * W) - 2.0 * epre * epre / W) / W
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
    else:
        D = np.zeros((dx, dx))
        for i in range(dx):
            for j in range(i, dx):
                sd = 0.0
                for r in range(i + 1):
                    sd += M[r, i] * M[r, j]
                D[i, j] = sd
                D[j, i] = sd
    for r in range(dx):
        # a_r = (M dx)_r and sum_j M_rj^2
        if diag:
            ar = M[r, r] * (x[r] - C[k, 0, r])
            sumM2 = M[r, r] * M[r, r]
        else:
            ar = 0.0
            sumM2 = 0.0
            for j in range(r, dx):
                ar += M[r, j] * (x[j] - C[k, 0, j])
                sumM2 += M[r, j] * M[r, j]
        # metric_floor (eq. D8): the chain-rule factor of row r as if M_rr were at least
        # metric_floor * max|M|, so that an entry near 0 (an RF infinitely wide along
        # input r) still receives the gradient dJ/dD_rr, which does not vanish there
        fl = P[P_METRIC_FLOOR] * maxM
        if M[r, r] < fl:
            ar += (fl - M[r, r]) * (x[r] - C[k, 0, r])
        hi = r + 1 if diag else dx
        for col in range(r, hi):
            dxc = x[col] - C[k, 0, col]
            dwdM = -w * ar * dxc
            # (M D)_{r,col} and D_{col,col} with D = M^T M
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
                # incremental delta-bar-delta (Sutton 1992), with LWPR's clamps
                aux = mr * trans * g * MM[k, MM_H, r, col]
                if aux > 0.1:
                    aux = 0.1
                elif aux < -0.1:
                    aux = -0.1
                b = MM[k, MM_LOGA, r, col] - aux
                if b > 10.0:
                    b = 10.0
                elif b < -10.0:
                    b = -10.0
                MM[k, MM_LOGA, r, col] = b
                MM[k, MM_ALPHA, r, col] = math.exp(b)
                al = MM[k, MM_ALPHA, r, col]
                f = 1.0 - al * Hrc * trans
                if f < 0.0:
                    f = 0.0
                MM[k, MM_H, r, col] = MM[k, MM_H, r, col] * f - al * trans * g
            step = MM[k, MM_ALPHA, r, col] * trans * g
            # LWPR's safeguard: a step that shrinks M (grows the RF) by more than a tenth
            # of M's largest entry halves the learning rate instead of being taken; with
            # meta learning the log-rate is kept (LWPR: alpha = exp(b) at the next step),
            # so repeated refusals do not freeze the metric
            if step > P[P_MAX_STEP] * maxM:
                MM[k, MM_ALPHA, r, col] *= 0.5
                if not (meta and P[P_KEEP_RATE] > 0.5):
                    MM[k, MM_LOGA, r, col] = math.log(MM[k, MM_ALPHA, r, col])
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
def update_rf(k, x, u, y, w, C, MM, V, S, CC, P, do_metric, ws):
    """Incremental PPLS update of RF ``k`` by one weighted sample (paper 2.1, 2.3).

    Discounted weighted moments with the RF's forgetting factor (exact for the
    discounted data), one EM iteration of eq. (5) on them (E-step with the current
    parameters, M-step; regressor docstring eq. B1), LOO memory traces (D2) and, if
    ``do_metric``, one distance-metric step (D6); finally the forgetting factor anneals.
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
        for b in range(du):
            CC[k, a, b] = lam * CC[k, a, b] + fa * d0[b]
    S[k, S_SYY] = lam * S[k, S_SYY] + f * e0 * e0
    S[k, S_W] = Wn
    # one EM iteration on all (discounted) data: E-step sums with the current parameters,
    # then the M-step
    if P[P_NPROJ] > 0.5:
        _pls_beta(k, V, S, CC, P, du, ws[3:])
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


@_jit
def _c_beta(k, CC, V, du, Cb):
    """``Cb = C_k beta_k`` (d_u,), each entry summed over ``j = 0..d_u-1`` in order.

    Four rows at a time: four independent running sums keep the floating-point adder
    busy (one sum alone waits for its previous addition at every term), while each
    entry is still the same sequence of operations, so the same bits.
    """
    m = 0
    while m + 4 <= du:
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        s3 = 0.0
        for j in range(du):
            bj = V[k, V_BETA, j]
            s0 += CC[k, m, j] * bj
            s1 += CC[k, m + 1, j] * bj
            s2 += CC[k, m + 2, j] * bj
            s3 += CC[k, m + 3, j] * bj
        Cb[m] = s0
        Cb[m + 1] = s1
        Cb[m + 2] = s2
        Cb[m + 3] = s3
        m += 4
    while m < du:
        s0 = 0.0
        for j in range(du):
            s0 += CC[k, m, j] * V[k, V_BETA, j]
        Cb[m] = s0
        m += 1


@_jit
def _pls_beta(k, V, S, CC, P, du, ws):
    """Slopes of RF ``k`` by partial least squares with ``r = n_projections`` directions.

    From the RF's moments ``C = CC[k]`` (with the ridge ``init_S2``) and ``b = V_B``: PLS
    with r components is least squares restricted to the Krylov space ``span{b, C b, ...,
    C^(r-1) b}`` (Helland 1988), so with an orthonormal basis ``Q`` (r, d_u) of it,
    ``beta = Q^T (Q C Q^T)^-1 Q b`` (eq. PLS1). O(r d_u^2); ``r >= d_u`` is least squares.
    ``ws`` (>= 2 MAX_PROJ, d_u) is workspace. r is the RF's ``S_NPROJ``; the slopes of
    r - 1 directions go to ``V_BLO`` (the comparison of LWPR's projection-adding rule).
    Also sets ``V_SUU = V_SSE = diag C`` (the hat values' sums).
    """
    r = int(S[k, S_NPROJ])
    if r > du:
        r = du
    if r > MAX_PROJ:
        r = MAX_PROJ
    Q = ws[:MAX_PROJ]
    CQ = ws[MAX_PROJ : 2 * MAX_PROJ]
    bn = 0.0
    for m in range(du):
        bn += V[k, V_B, m] * V[k, V_B, m]
    nq = 0
    if bn > 0.0:
        for j in range(r):
            for m in range(du):
                Q[j, m] = V[k, V_B, m] if j == 0 else CQ[j - 1, m]
            for _ in range(2):  # Gram-Schmidt, twice for stability
                for i in range(j):
                    d = 0.0
                    for m in range(du):
                        d += Q[i, m] * Q[j, m]
                    for m in range(du):
                        Q[j, m] -= d * Q[i, m]
            nv = 0.0
            for m in range(du):
                nv += Q[j, m] * Q[j, m]
            nv = math.sqrt(nv)
            ref = math.sqrt(bn) if j == 0 else 0.0
            if j > 0:
                for m in range(du):
                    ref += CQ[j - 1, m] * CQ[j - 1, m]
                ref = math.sqrt(ref)
            if not nv > 1e-10 * ref:
                break
            for m in range(du):
                Q[j, m] /= nv
            for a in range(du):
                sa = 0.0
                for c in range(du):
                    sa += CC[k, a, c] * Q[j, c]
                CQ[j, a] = sa
            nq = j + 1
    # reduced system A a = g, A = Q C Q^T (nq, nq) symmetric positive definite
    A = np.zeros((MAX_PROJ, MAX_PROJ))
    g = np.zeros(MAX_PROJ)
    for i in range(nq):
        for j in range(nq):
            sa = 0.0
            for m in range(du):
                sa += Q[i, m] * CQ[j, m]
            A[i, j] = sa
        sg = 0.0
        for m in range(du):
            sg += Q[i, m] * V[k, V_B, m]
        g[i] = sg
    # Cholesky solve
    for i in range(nq):
        for j in range(i + 1):
            sa = A[i, j]
            for t in range(j):
                sa -= A[i, t] * A[j, t]
            if i == j:
                A[i, i] = math.sqrt(sa) if sa > 0.0 else 1e-300
            else:
                A[i, j] = sa / A[j, j]
    for i in range(nq):
        sa = g[i]
        for t in range(i):
            sa -= A[i, t] * g[t]
        g[i] = sa / A[i, i]
    z = g.copy()
    for i in range(nq - 1, -1, -1):
        sa = g[i]
        for t in range(i + 1, nq):
            sa -= A[t, i] * g[t]
        g[i] = sa / A[i, i]
    nlo = nq - 1 if r > 1 else 0
    for i in range(nlo - 1, -1, -1):
        sa = z[i]
        for t in range(i + 1, nlo):
            sa -= A[t, i] * z[t]
        z[i] = sa / A[i, i]
    for m in range(du):
        bm = 0.0
        bl = 0.0
        for i in range(nq):
            bm += g[i] * Q[i, m]
        for i in range(nlo):
            bl += z[i] * Q[i, m]
        V[k, V_BETA, m] = bm
        V[k, V_BLO, m] = bl
        V[k, V_SUU, m] = CC[k, m, m]
        V[k, V_SSE, m] = CC[k, m, m]


@_jit
def _rss(k, V, S, CC, du, row):
    """Weighted residual sum ``syy - 2 beta^T b + beta^T C beta`` of slopes ``V[k, row]``."""
    t = S[k, S_SYY]
    for a in range(du):
        ba = V[k, row, a]
        t -= 2.0 * ba * V[k, V_B, a]
        for c in range(du):
            t += ba * CC[k, a, c] * V[k, row, c]
    return t


@_jit
def _e_sums(k, V, S, CC, P, du, Cb):
    """Weighted sums of the E-step terms of eq. (5) over an RF's data, from its moments.

    Moments: ``W = S_W``, ``C = CC[k]``, ``b = V_B``, ``syy = S_SYY``; parameters
    ``beta, psi_z, psi_y``. Results in ``V_SZU, V_SUU (= C_mm), V_SZM2`` and
    ``S_SZY, S_SZZ`` (regressor docstring, eq. B1). ``Cb`` (d_u,) is workspace (receives
    ``C beta``).
    """
    W = S[k, S_W]
    syy = S[k, S_SYY]
    sp = 0.0
    for m in range(du):
        sp += V[k, V_PSIZ, m]
    Ssum = S[k, S_PSIY] + sp
    _c_beta(k, CC, V, du, Cb)
    bb = 0.0
    bCb = 0.0
    for m in range(du):
        bb += V[k, V_BETA, m] * V[k, V_B, m]
        bCb += V[k, V_BETA, m] * Cb[m]
    RR = syy - 2.0 * bb + bCb
    if RR < 0.0:
        RR = 0.0
    for m in range(du):
        pz = V[k, V_PSIZ, m]
        bm = V[k, V_BETA, m]
        r = pz / Ssum
        g = V[k, V_B, m] - Cb[m]
        cmm = CC[k, m, m]
        V[k, V_SZU, m] = bm * cmm + r * g
        V[k, V_SUU, m] = cmm
        V[k, V_SZM2, m] = W * (pz - pz * r) + bm * bm * cmm + 2.0 * bm * r * g + r * r * RR
    rs = sp / Ssum
    S[k, S_SZY] = bb + rs * (syy - bb)
    S[k, S_SZZ] = W * (sp - sp * rs) + bCb + 2.0 * rs * (bb - bCb) + rs * rs * RR


@_jit
def _m_step(k, V, S, P, du):
    """M-step of eq. (5) from the E-step sums of RF ``k``.

    With ``ard``, automatic relevance determination (regressor docstring, eq. A1): the
    prior ``beta_m ~ N(0, tau_m^2)`` on the whole regression (noise ``S = psi_y + sum
    psi_z``) is a ridge ``Lambda_m = S / tau_m^2`` whose PPLS form is the term
    ``Lambda_m psi_z,m / S`` added to ``sum w ut_m^2`` in the slope update (then the EM
    fixed point is ``(C + diag(Lambda)) beta = b``); ``tau_m^2 = beta_m^2 + S / (C_mm +
    Lambda_m)`` is re-estimated every M-step (diagonal approximation of the posterior).
    Returns ``max |d beta| / (1 + max |beta|)`` (the convergence measure of batch EM).
    """
    W = S[k, S_W]
    ard = P[P_ARD] > 0.5
    Stot = S[k, S_PSIY]
    if ard:
        for m in range(du):
            Stot += V[k, V_PSIZ, m]
    dmax = 0.0
    bmax = 0.0
    for m in range(du):
        suu = V[k, V_SUU, m]
        old = V[k, V_BETA, m]
        lam_full = V[k, V_ARD, m] if ard else 0.0
        extra = lam_full * V[k, V_PSIZ, m] / Stot if ard else 0.0
        if suu + extra > SS_FLOOR:
            V[k, V_BETA, m] = V[k, V_SZU, m] / (suu + extra)
        b = V[k, V_BETA, m]
        if abs(b - old) > dmax:
            dmax = abs(b - old)
        if abs(b) > bmax:
            bmax = abs(b)
        pz = (V[k, V_SZM2, m] - 2.0 * b * V[k, V_SZU, m] + b * b * suu) / W
        V[k, V_PSIZ, m] = pz if pz > PSI_FLOOR else PSI_FLOOR
        if ard:
            tau2 = b * b + Stot / (suu + lam_full)
            lam_full = Stot / tau2
            lam_full = lam_full if lam_full < 1e12 else 1e12
            V[k, V_ARD, m] = lam_full
        # the sums the hat values (LOO, D1) use: a ridge-regression hat with ARD
        V[k, V_SSE, m] = suu + lam_full
    py = (S[k, S_SYY] - 2.0 * S[k, S_SZY] + S[k, S_SZZ]) / W
    S[k, S_PSIY] = py if py > PSI_FLOOR else PSI_FLOOR
    return dmax / (1.0 + bmax)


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
def partial_fit_rows(X, U, Y, start, K, C, MM, V, S, CC, P, M0, blocked):
    """Process rows ``start..`` of (X, U, Y) one by one (paper 2.4).

    Returns ``(next_row, K)``; stops early (``next_row < n``) when the arrays are full
    and an allocation might be needed, so the caller can grow them and call again.
    ``blocked[0]`` (shape (1,)) counts the samples that would have created an RF beyond
    ``max_rfs``.
    """
    n = X.shape[0]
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
        if diag:
            _quad_diag_all(X, i, C, K, qv)
        else:
            for k in range(K):
                qv[k] = quad_full(X, i, C, MM, k)
        for k in range(K):
            w = math.exp(-0.5 * qv[k])
            if w > wmax:
                wmax = w
                kmax = k
            if w > wcut:
                update_rf(k, x, u, y, w, C, MM, V, S, CC, P, True, ws)
            if w > w1:
                w2 = w1
                k2 = k1
                w1 = w
                k1 = k
            elif w > w2:
                w2 = w
                k2 = k
        if P[P_PRUNE] > 0.5 and k2 >= 0 and w2 > P[P_W_PRUNE]:
            # remove the less trained of the two; on a tie the larger RF (smaller trace D)
            n1 = S[k1, S_NDATA]
            n2 = S[k2, S_NDATA]
            if n1 < n2:
                kill = k1
            elif n2 < n1:
                kill = k2
            else:
                t1 = 0.0
                t2 = 0.0
                for a in range(MM.shape[2]):
                    for b in range(MM.shape[3]):
                        t1 += MM[k1, MM_M, a, b] ** 2
                        t2 += MM[k2, MM_M, a, b] ** 2
                kill = k1 if t1 < t2 else k2
            K -= 1
            if kill != K:
                _copy_rf(kill, K, C, MM, V, S, CC)
        elif wmax <= P[P_W_GEN] and K >= P[P_MAX_RFS]:
            blocked[0] += 1.0
        elif wmax <= P[P_W_GEN]:
            _init_rf(K, x, u, y, C, MM, V, S, CC, P, M0, kmax)
            update_rf(K, x, u, y, 1.0, C, MM, V, S, CC, P, False, ws)
            K += 1
    return n, K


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
    if ``want_std``, ``std`` (n, n_out) the predictive standard deviation (regressor
    docstring, eq. P1) times ``norm_out``. Rows no RF covers get 0 and inf.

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
    """Batch LOO memory traces E, E3, R of every RF (regressor docstring, eq. D2).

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
