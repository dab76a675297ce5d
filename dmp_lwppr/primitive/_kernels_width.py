r"""Numba kernel of the forcing term's width search (:mod:`dmp_lwppr.primitive.width`).

One call evaluates the block leave-out error of one joint's forcing term for one metric
``D`` without building a regressor: the RFs the batch fit would allocate, their local
fits and the blend's leave-out residuals, in ``O(n)`` (each sample is inside a few RFs).

Inputs are in the regressor's normalised units (``x / norm_in``, ``u = v / norm_u``,
``y = f_target / norm_out``) and in time order, so ``x`` is monotone. Allocation is that
of :func:`dmp_lwppr.lwppr._kernels_batch.allocate_batch` (paper 2.4): row ``i`` makes
an RF centred on it when no RF has ``w > w_gen``; on monotone 1-D data the RF made last
is the nearest one, so only it is tested. With ``m = sqrt(D)``, ``q = (m (x_i -
c_k))^2`` (eq. 1: ``w = exp(-q / 2)``), RF ``k`` keeps the samples with ``q <
q_cut = -2 ln w_cutoff`` (a run of consecutive rows) and, with ridge ``S2``::

    S_k = sum_i w_ki u_i^2 + S2,   beta_k = sum_i w_ki u_i y_i / S_k,   e_ki = y_i - beta_k u_i
    r_ki = e_ki + u_i sum_{j in B_i} w_kj u_j e_kj / (S_k - sum_{j in B_i} w_kj u_j^2)
    r_i  = sum_k w_ki r_ki / sum_k w_ki,       PRESS = sum_i r_i^2

(``B_i = {j : |j - i| <= half}``, Sherman-Morrison on the rank-one fit; samples in no
RF are left out of the sum).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def allocate_centres(x, m, q_gen):
    """Indices (K,) of the rows that make an RF: ``(m (x_i - c_last))^2 >= q_gen``."""
    n = x.shape[0]
    out = np.empty(n, dtype=np.int64)
    k = 0
    for i in range(n):
        if k > 0:
            a = m * (x[i] - x[out[k - 1]])
            if a * a < q_gen:
                continue
        out[k] = i
        k += 1
    return out[:k]


@njit(cache=True)
def block_press(x, u, y, m, q_gen, q_cut, ridge, half):
    """PRESS of the blend for metric ``m^2`` (module formulas); inf where undefined."""
    n = x.shape[0]
    centres = allocate_centres(x, m, q_gen)
    num = np.zeros(n)
    wsum = np.zeros(n)
    cw = np.zeros(n + 1)  # prefix sums of w u e and of w u^2 over the RF's run of rows
    cs = np.zeros(n + 1)
    ws = np.empty(n)  # the RF's activations over its run of rows
    for ic in range(centres.shape[0]):
        c = x[centres[ic]]
        lo = centres[ic]
        while lo > 0 and (m * (x[lo - 1] - c)) ** 2 < q_cut:
            lo -= 1
        hi = centres[ic] + 1
        while hi < n and (m * (x[hi] - c)) ** 2 < q_cut:
            hi += 1
        s, b = ridge, 0.0
        for i in range(lo, hi):
            w = math.exp(-0.5 * (m * (x[i] - c)) ** 2)
            ws[i - lo] = w
            s += w * u[i] * u[i]
            b += w * u[i] * y[i]
        beta = b / s
        for i in range(lo, hi):
            wu = ws[i - lo] * u[i]
            cw[i - lo + 1] = cw[i - lo] + wu * (y[i] - beta * u[i])
            cs[i - lo + 1] = cs[i - lo] + wu * u[i]
        for i in range(lo, hi):
            a, z = max(i - half, lo) - lo, min(i + half + 1, hi) - lo
            den = s - (cs[z] - cs[a])
            if not den > 0.0:
                return np.inf
            w = ws[i - lo]
            num[i] += w * (y[i] - beta * u[i] + u[i] * (cw[z] - cw[a]) / den)
            wsum[i] += w
    total = 0.0
    for i in range(n):
        if wsum[i] > 0.0:
            total += (num[i] / wsum[i]) ** 2
    return total if math.isfinite(total) else np.inf
