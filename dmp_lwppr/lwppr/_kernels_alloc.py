"""Numba kernels of error-driven RF allocation in streaming training (``alloc_ratio``,
eq. AL1; docs/decisions.md LWPPR 5z).

The paper's 2.4 rule adds an RF only where no RF is active above ``w_gen``; an RF that
grew wide along an input where the function is mostly flat covers a region where it is
biased (the origin of the cross, from a wide start) and nothing relieves it. As in a
resource-allocating network (Platt 1991), a sample covered above ``w_gen`` gets a new
RF when the RFs together mispredict it, its most activated RF ``kmax`` is much wider than
the trusted RFs along a relevant input, and no RF centre is near it in the new RF's own
metric ``Mn`` (AL1)::

    ebar^2 > alloc_ratio * eref,   eref = mean over trusted RFs j of E_m,j / W_m,j,
    max over i with t_i >= ALLOC_REL max_l t_l of t_i / M_kmax,ii^2 >= ALLOC_WIDE,
    max_j exp(-||Mn (x - c_j)||^2 / 2) <= ALLOC_W,                              (AL1)

``ebar`` the joint prequential error of eq. D9 (``P[P_EENS]``, over the trusted RFs above
``w_cutoff``, before the sample), trusted RFs those whose metric learns (``n_data``
above the metric's start), ``t`` below, and with pruning ``wmax <= w_prune``. ``Mn`` is
``kmax``'s ``M`` narrowed to the trusted RFs' median along the relevant inputs (AL2)::

    t_i = median over trusted j of M_j,ii^2,
    row i of Mn = row i of M_kmax * sqrt(t_i) / M_kmax,ii
                  where M_kmax,ii^2 < t_i and t_i >= ALLOC_REL max_l t_l,          (AL2)

(``M_ii^2`` is ``D_ii`` for a diagonal metric; for a full one the diagonal of the factor
stands for it), so that the new RF is not the wide RF it relieves; along an input the
trusted RFs grew wide it stays as wide as ``kmax``; its rates and IDBD traces are
``kmax``'s, as in the 2.4 rule. The relevance condition keeps the spread of the widths
along irrelevant inputs from triggering and from being narrowed (the point-6 protocol of
issue 12 fails on 14 of 24 data seeds with ``ALLOC_REL`` 0.1, on 6 with 0.5 as without
allocation). ``ALLOC_W``, ``ALLOC_WIDE``, ``ALLOC_REL`` in :mod:`dmp_lwppr.lwppr._params`.
Normalised units. Off (``alloc_ratio = 0``) the test costs one comparison per sample.
"""

from __future__ import annotations

import math

import numpy as np

from dmp_lwppr.lwppr._layout import (
    MM_M,
    P_ALLOC,
    P_ALLOC_REL,
    P_ALLOC_W,
    P_ALLOC_WIDE,
    P_DIAG_ONLY,
    P_EENS,
    P_MIN_DATA,
    P_N_METRIC,
    P_PREQ,
    P_PRUNE,
    P_SWENS,
    P_UPDATE_D,
    P_W_PRUNE,
    S_EM,
    S_NDATA,
    S_WM,
    _jit,
)

#: Fewest trusted RFs for AL1 / AL2 (a median over fewer says little).
ALLOC_MIN_TRUSTED = 3


@_jit
def _trusted(j, S, P):
    nmin = max(P[P_N_METRIC], P[P_MIN_DATA])
    return S[j, S_NDATA] > nmin and S[j, S_WM] > 0.0


@_jit
def median_metric(K, MM, S, P, t):
    """``t[i]``, the median over the trusted RFs ``j < K`` of ``M_j,ii^2`` (AL2).

    Returns the number of trusted RFs; ``t`` is left alone when there are fewer than
    ``ALLOC_MIN_TRUSTED``. O(K d_x log K).
    """
    dx = t.shape[0]
    n = 0
    for j in range(K):
        if _trusted(j, S, P):
            n += 1
    if n < ALLOC_MIN_TRUSTED:
        return n
    buf = np.empty(n)
    for i in range(dx):
        m = 0
        for j in range(K):
            if _trusted(j, S, P):
                buf[m] = MM[j, MM_M, i, i] ** 2
                m += 1
        t[i] = np.median(buf)
    return n


@_jit
def relevant_targets(t, P):
    """``t_i = 0`` (no narrowing, AL2) along the inputs with ``t_i < ALLOC_REL max_l t_l``,
    in place: an input along which the trusted RFs grew wide stays as wide as ``kmax``."""
    tmax = 0.0
    for i in range(t.shape[0]):
        tmax = max(tmax, t[i])
    for i in range(t.shape[0]):
        if t[i] < P[P_ALLOC_REL] * tmax:
            t[i] = 0.0


@_jit
def narrow_metric(Mn, t):
    """Rows of the upper-triangular factor ``Mn`` (d_x, d_x) scaled up where ``Mn_ii^2 <
    t_i`` so that ``Mn_ii^2 = t_i`` (AL2), in place; a zero row gets ``Mn_ii = sqrt(t_i)``."""
    dx = t.shape[0]
    for i in range(dx):
        m = Mn[i, i]
        if m * m >= t[i]:
            continue
        if m > 0.0:
            f = math.sqrt(t[i]) / m
            for j in range(i, dx):
                Mn[i, j] *= f
        else:
            Mn[i, i] = math.sqrt(t[i])


@_jit
def alloc_due(x, K, kmax, wmax, C, MM, S, P):
    """Whether the sample at ``x`` gets a new RF by AL1 (``kmax`` its most activated RF,
    ``wmax`` its activation).

    Off when ``alloc_ratio = 0``, without the cooperative rule's joint error (``metric_error
    = "cooperative"`` and ``update_D``) or when no trusted RF was active (``P[P_SWENS] =
    0``), and, with pruning, where ``wmax > w_prune`` (the 2.4 rule would remove the new
    RF or ``kmax`` at the next sample there). The
    O(K) error test first; the metric of AL2 and the distances to the K centres only
    when it passes.
    """
    r = P[P_ALLOC]
    if r <= 0.0 or P[P_PREQ] < 2.5 or P[P_UPDATE_D] < 0.5 or P[P_SWENS] <= 0.0 or kmax < 0:
        return False
    if P[P_PRUNE] > 0.5 and wmax > P[P_W_PRUNE]:
        return False  # the 2.4 rule would prune the new RF or kmax at the next sample
    tot = 0.0
    cnt = 0
    for j in range(K):
        if _trusted(j, S, P):
            tot += S[j, S_EM] / S[j, S_WM]
            cnt += 1
    if cnt < ALLOC_MIN_TRUSTED:
        return False
    ee = P[P_EENS]
    if ee * ee <= r * tot / cnt:
        return False
    dx = x.shape[0]
    t = np.zeros(dx)
    median_metric(K, MM, S, P, t)
    Mn = MM[kmax, MM_M].copy()
    # how much wider than the median RF kmax is, along the inputs the RFs found relevant
    relevant_targets(t, P)
    wide = 0.0
    for i in range(dx):
        if t[i] > 0.0:
            wide = max(wide, t[i] / max(Mn[i, i] ** 2, 1e-300))
    if wide < P[P_ALLOC_WIDE]:
        return False
    narrow_metric(Mn, t)
    qmin = -2.0 * math.log(P[P_ALLOC_W])
    diag = P[P_DIAG_ONLY] > 0.5
    for j in range(K):
        q = 0.0
        for a in range(dx):
            s = 0.0
            if diag:
                s = Mn[a, a] * (x[a] - C[j, 0, a])
            else:
                for b in range(a, dx):
                    s += Mn[a, b] * (x[b] - C[j, 0, b])
            q += s * s
            if q >= qmin:
                break
        if q < qmin:
            return False
    return True


@_jit
def narrow_new_rf(k, C, MM, S, P):
    """RF ``k`` (just created with a copied metric) narrowed by AL2 to the median of the
    trusted RFs ``j < k``, in place (``C[k, 1]`` follows the diagonal)."""
    dx = C.shape[2]
    t = np.zeros(dx)
    median_metric(k, MM, S, P, t)
    relevant_targets(t, P)
    narrow_metric(MM[k, MM_M], t)
    for i in range(dx):
        C[k, 1, i] = MM[k, MM_M, i, i]
