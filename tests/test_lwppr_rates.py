"""A new RF's metric learning rates (``fresh_rates``, docs/decisions.md LWPPR 5zc).

The 2.4 rule creates an RF with the metric of the most activated RF. Before 5zc it also
copied that RF's learning rates, log-rates and IDBD traces, so a rate learned down (the x2
log-rate of the cross's x1 ridge fell from 5.5 to 0 along a lineage of copies, 5z) froze
the width of every descendant; with ``fresh_rates`` the new RF starts at ``init_alpha``
with zero traces, as an RF made from ``init_D``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from dmp_lwppr import LWPPR
from dmp_lwppr.lwppr._layout import P_FRESH


def _cross(X: np.ndarray) -> np.ndarray:
    x1, x2 = X[:, 0], X[:, 1]
    return np.maximum.reduce(
        [np.exp(-10.0 * x1**2), np.exp(-50.0 * x2**2), 1.25 * np.exp(-5.0 * (x1**2 + x2**2))]
    )


def _stream_and_catch_copies(fresh: bool) -> list[tuple[np.ndarray, np.ndarray]]:
    """Stream the cross row by row; for each RF the 2.4 rule creates at a covered-enough
    sample (a source RF exists), return (new RF's rate planes, source RF's rate planes
    after the row, whose update of the source precedes the creation)."""
    rng = np.random.default_rng(3)
    X = rng.uniform(-1.0, 1.0, (1500, 2))
    y = _cross(X) + rng.normal(0.0, 0.1, 1500)
    m = LWPPR(init_D=5.0, fresh_rates=fresh, alloc_ratio=0.0)
    caught = []
    for i in range(len(X)):
        k0 = m.n_receptive_fields_ if hasattr(m, "_sets") else 0
        src = -1
        if k0:
            rs = m._sets[0]
            a = rs.C[:k0, 1] * (X[i] - rs.C[:k0, 0])
            src = int(np.argmax(np.exp(-0.5 * (a**2).sum(1))))
        m.partial_fit(X[i : i + 1], y[i : i + 1])
        if src >= 0 and m.n_receptive_fields_ == k0 + 1:
            rs = m._sets[0]
            caught.append((rs.MM[k0, 1:].copy(), rs.MM[src, 1:].copy()))
    return caught


def test_a_copied_metric_starts_its_own_rates():
    """fresh_rates: the new RF's alpha is init_alpha and its traces 0 on the upper
    triangle; without it, the new RF's rate planes are the source RF's."""
    a0 = LWPPR().init_alpha
    fresh = _stream_and_catch_copies(True)
    assert fresh
    for planes, _ in fresh:
        up = np.triu(np.ones((2, 2), bool))
        assert np.allclose(planes[0][up], a0) and np.allclose(planes[1][up], math.log(a0))
        assert np.all(planes[2] == 0.0)
    copied = _stream_and_catch_copies(False)
    assert copied
    assert all(np.array_equal(p, b) for p, b in copied)
    # the copies are not trivially equal to the fresh start: some source learned its rates
    assert any(not np.allclose(b[0][np.triu(np.ones((2, 2), bool))], a0) for _, b in copied)


def test_fresh_rates_let_the_cross_recover_from_too_wide_rfs():
    """The benchmark's 2-D cross (data seed 4, its order, 20 epochs row by row) from
    init_D 5 without allocation: nMSE 0.073 with the copied rates, 0.023 with fresh ones
    (5zc; the mean over seeds 0-9 0.039 -> 0.034)."""
    rng = np.random.default_rng(4)
    X = rng.uniform(-1.0, 1.0, (500, 2))
    y = _cross(X) + rng.normal(0.0, 0.1, 500)
    order = np.random.default_rng(1004)
    perms = [order.permutation(500) for _ in range(20)]
    g = np.linspace(-1.0, 1.0, 41)
    Xt = np.array([[a, b] for a in g for b in g])
    nmse = {}
    for fresh in (False, True):
        m = LWPPR(init_D=5.0, alloc_ratio=0.0, fresh_rates=fresh)
        for p in perms:
            for i in p:
                m.partial_fit(X[i : i + 1], y[i : i + 1])
        nmse[fresh] = float(np.mean((m.predict(Xt) - _cross(Xt)) ** 2) / np.var(_cross(Xt)))
    assert nmse[False] > 0.05 and nmse[True] < 0.035, nmse


def test_files_without_fresh_rates_copy_the_rates_and_incremental_pls_keeps_lwprs_rule():
    m = LWPPR.load(Path(__file__).parent / "data" / "lwppr_schema2.h5")
    assert not m.fresh_rates
    assert LWPPR().fresh_rates is True
    X = np.zeros((1, 2))
    P = LWPPR(local_model="incremental_pls", metric_error="hat").partial_fit(X, [0.0])._P
    assert P[P_FRESH] == 0.0
    assert LWPPR().partial_fit(X, [0.0])._P[P_FRESH] == 1.0
