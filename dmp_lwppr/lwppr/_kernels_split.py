"""Numba kernel of the split test of streaming training (eq. SP1 of
:mod:`dmp_lwppr.lwppr._kernels_update`, ``split_ratio``; docs/decisions.md LWPPR 5v).

:func:`split_due` decides whether a sample covered above ``w_gen`` splits its most
activated RF ``k``: ``W_k > SPLIT_DATA (d_u + intercept)``, ``e_k > split_ratio ebar``
and ``e^2 > e_k``, with ``e_k = E_m,k / W_m,k`` the RF's prequential mean error (eq. D7's
metric traces), ``ebar`` the mean of the trained RFs' ``e_j`` and ``e`` the RF's residual
on the sample. Normalised units.
"""

from __future__ import annotations

from dmp_lwppr.lwppr._layout import (
    P_INTERCEPT,
    P_MIN_DATA,
    P_N_METRIC,
    P_SPLIT,
    P_SPLIT_DATA,
    S_EM,
    S_NDATA,
    S_W,
    S_WM,
    _jit,
    rf_error,
)


@_jit
def split_due(k, u, y, K, V, S, P):
    """Whether the sample ``(u, y)`` splits RF ``k``, its most activated RF (eq. SP1).

    RF ``k`` is trained (``n_data`` above the metric's start), its prequential mean error
    ``e_k = E_m / W_m`` exceeds ``split_ratio`` times the mean ``ebar`` of the trained
    RFs' ``E_m / W_m``, and its error on the sample (after the update) exceeds ``e_k``.
    On a split the parent's record restarts at the mean (``E_m = ebar W_m``), so that it
    splits again only once its error has built up anew. O(K + d_u).
    """
    nmin = max(P[P_N_METRIC], P[P_MIN_DATA])
    if S[k, S_NDATA] <= nmin or S[k, S_WM] <= 0.0:
        return False
    # enough data for the child's local model: W_k > split_data (d_u + intercept)
    npar = u.shape[0] + (1.0 if P[P_INTERCEPT] > 0.5 else 0.0)
    if S[k, S_W] <= P[P_SPLIT_DATA] * npar:
        return False
    ek = S[k, S_EM] / S[k, S_WM]
    tot = 0.0
    cnt = 0.0
    for j in range(K):
        if S[j, S_NDATA] > nmin and S[j, S_WM] > 0.0:
            tot += S[j, S_EM] / S[j, S_WM]
            cnt += 1.0
    ref = tot / cnt
    if ek <= P[P_SPLIT] * ref:
        return False
    intercept = P[P_INTERCEPT] > 0.5
    e = rf_error(k, u, y, V, S, intercept)
    if e * e <= ek:
        return False
    S[k, S_EM] = ref * S[k, S_WM]
    return True
