r"""Numba kernels of one RF's local linear model: PPLS EM and PLS on its moments.

An RF's data enter only through its weighted moments (discounted in streaming): ``W =
sum w``, the means ``ubar, b0``, ``C = sum w ut ut^T`` (``CC[k]``, with the ridge
``init_S2 I``), ``b = sum w ut yt`` (``V_B``) and ``syy = sum w yt^2``, with ``ut = u -
ubar``, ``yt = y - b0`` (``u``, ``y`` without intercept). Normalised units throughout.

PPLS, eq. (5) with the corrected E-step of ``docs/formulation.md``
    ``S = psi_y + sum_m psi_z,m``, ``res = yt - beta^T ut``;
    E: ``<z_m> = beta_m ut_m + (psi_z,m / S) res``,
    ``<z_m^2> = psi_z,m - psi_z,m^2 / S + <z_m>^2``,
    ``1^T<z> = beta^T ut + (sum psi_z / S) res``,
    ``1^T<zz^T>1 = sum psi_z - (sum psi_z)^2 / S + (1^T<z>)^2``;
    M: ``beta_m = sum w <z_m> ut_m / sum w ut_m^2``,
    ``psi_y = [sum w yt^2 - 2 sum w 1^T<z> yt + sum w 1^T<zz^T>1] / W``,
    ``psi_z,m = [sum w <z_m^2> - 2 beta_m sum w <z_m> ut_m + beta_m^2 sum w ut_m^2] / W``.

E-step sums from the moments, eq. (B1)
    With ``g = b - C beta``, ``RR = syy - 2 beta^T b + beta^T C beta``, ``r_m = psi_z,m /
    S``, ``rs = sum psi_z / S``:
    ``sum w <z_m> ut_m = beta_m C_mm + r_m g_m``,
    ``sum w <z_m^2> = W (psi_z,m - r_m psi_z,m) + beta_m^2 C_mm + 2 beta_m r_m g_m + r_m^2 RR``,
    ``sum w 1^T<z> yt = beta^T b + rs (syy - beta^T b)``,
    ``sum w 1^T<zz^T>1 = W (sum psi_z - rs sum psi_z) + beta^T C beta
    + 2 rs (beta^T b - beta^T C beta) + rs^2 RR``.
    The EM fixed point is weighted (ridge) least squares, the paper's remark after eq. 5.

Relevance determination, eq. (A1) (option ``ard``)
    Prior ``beta_m ~ N(0, tau_m^2)`` with noise variance ``S``: a ridge ``Lambda_m = S /
    tau_m^2``; the slope update becomes ``beta_m = sum w <z_m> ut_m / (sum w ut_m^2 +
    Lambda_m psi_z,m / S)`` (fixed point ``(C + diag(Lambda)) beta = b``), and ``tau_m^2
    = beta_m^2 + S / (C_mm + Lambda_m)`` is re-estimated at every M-step. The hat values
    (``V_SSE``) then use ``C_mm + Lambda_m``.

Projections, eq. (PLS1) (``n_projections = r > 0``)
    With ``Q`` (r, d_u) an orthonormal basis of ``span{b, C b, ..., C^(r-1) b}`` (PLS1 is
    least squares on this Krylov space, Helland 1988), ``beta = Q^T (Q C Q^T)^-1 Q b``,
    O(r d_u^2); the hat values use ``SS_m = C_mm``.

Significance-shrunk first direction, eq. (PLS2) (``pls_shrink = kappa > 0``, the default 8)
    The Krylov space starts from ``bt`` instead of ``b``, each entry shrunk by its
    significance (a Wiener-type factor of the squared weighted correlation of input m
    with y, times ``W``)::

        bt_m = b_m t_m^2 / (t_m^2 + kappa),   t_m^2 = W b_m^2 / (C_mm syy),

    (``span{bt, C bt, ...}``, ``beta = Q^T (Q C Q^T)^-1 Q b`` as in PLS1). An RF with few
    samples per input (20-D: ~6 distinct samples for 20 inputs) finds in ``b`` the chance
    correlations of the inputs unrelated to y, and PLS1 regresses along them; PLS2 turns
    the direction towards the inputs that explain y (docs/decisions.md, LWPPR 5za). With
    ``r >= d_u`` projections it is least squares either way.

"""

from __future__ import annotations

import math

import numpy as np

from dmp_lwppr.lwppr._layout import (
    MAX_PROJ,
    P_ARD,
    P_PLS_SHRINK,
    PSI_FLOOR,
    S_NPROJ,
    S_PSIY,
    S_SYY,
    S_SZY,
    S_SZZ,
    S_W,
    SS_FLOOR,
    V_ARD,
    V_B,
    V_BETA,
    V_BLO,
    V_PSIZ,
    V_SSE,
    V_SUU,
    V_SZM2,
    V_SZU,
    _jit,
)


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
    # the first direction: b, or with pls_shrink = kappa > 0 each entry shrunk by its
    # significance (eq. PLS2), b_m t_m^2 / (t_m^2 + kappa), t_m^2 = W b_m^2 / (C_mm syy)
    kap = P[P_PLS_SHRINK]
    bn = 0.0
    for m in range(du):
        bm = V[k, V_B, m]
        if kap > 0.0:
            t2 = S[k, S_W] * bm * bm
            den = t2 + kap * CC[k, m, m] * S[k, S_SYY]
            bm = bm * t2 / den if den > 0.0 else 0.0
        Q[0, m] = bm
        bn += bm * bm
    nq = 0
    if bn > 0.0:
        for j in range(r):
            if j > 0:
                for m in range(du):
                    Q[j, m] = CQ[j - 1, m]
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
    ``S_SZY, S_SZZ`` (eq. B1, module docstring). ``Cb`` (d_u,) is workspace (receives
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

    With ``ard``, automatic relevance determination (eq. A1, module docstring): the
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
