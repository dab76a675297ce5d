"""Error-driven RF allocation (``alloc_ratio``, eqs. AL1 and AL2 of
``dmp_lwppr/lwppr/_kernels_alloc.py``; docs/decisions.md LWPPR 5z): a covered sample
that the RFs together mispredict, whose most activated RF is much wider than the
trusted RFs along a relevant input, gets a new RF with that metric narrowed to the
trusted median, unless an RF centre is near it in that metric."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dmp_lwppr.lwppr import _kernels as kr
from dmp_lwppr.lwppr import _params
from dmp_lwppr.lwppr._kernels_alloc import (
    alloc_due,
    median_metric,
    narrow_metric,
    narrow_new_rf,
)
from dmp_lwppr.lwppr._kernels_update import _init_rf, partial_fit_rows
from dmp_lwppr.lwppr.regressor import LWPPR

#: Centres of the four trained 2-D RFs of :func:`_four_rfs`; RF 0, at the origin, is the
#: wide one.
_CENTRES = [(0.0, 0.0), (0.9, 0.9), (-0.9, 0.9), (0.9, -0.9)]


def _four_rfs(m0: tuple[float, float] = (10.0, 1.0), m_other: tuple[float, float] = (10.0, 10.0)):
    """Four trained 2-D RFs with diagonal metrics (``M = diag(m)``, ``D = M^2``), each
    with prequential mean error ``E_m / W_m = 0.01`` and the local model ``y = 0``; RF 0
    at the origin has ``M = diag(m0)``, the others ``diag(m_other)``. One free slot."""
    est = LWPPR(alloc_ratio=1.5)
    _params.check_scalars(est)
    P = _params.kernel_params(est, _params.min_data(est, 2))
    K, cap = 4, 5
    C = np.zeros((cap, 2, 2))
    MM = np.zeros((cap, 4, 2, 2))
    V = np.zeros((cap, kr.NV, 2))
    S = np.zeros((cap, kr.NS))
    CC = np.zeros((cap, 2, 2))
    for k, c in enumerate(_CENTRES):
        m = m0 if k == 0 else m_other
        C[k, 0] = c
        for i in range(2):
            MM[k, kr.MM_M, i, i] = m[i]
            C[k, 1, i] = m[i]
            MM[k, kr.MM_ALPHA, i, i] = 250.0
            MM[k, kr.MM_LOGA, i, i] = np.log(250.0)
            CC[k, i, i] = 1.0
            V[k, kr.V_SSE, i] = 1.0
            V[k, kr.V_SUU, i] = 1.0
        S[k, kr.S_NDATA] = 500.0
        S[k, kr.S_W] = 100.0
        S[k, kr.S_WM] = 50.0
        S[k, kr.S_EM] = 0.5
        S[k, kr.S_LAM] = 0.999
    P[kr.P_SWENS] = 1.0  # a trusted RF was active (written by streaming per row)
    return K, C, MM, V, S, CC, P


def test_median_metric_is_the_trusted_rfs_median_of_the_squared_diagonal():
    K, C, MM, V, S, CC, P = _four_rfs(m0=(10.0, 1.0), m_other=(10.0, 10.0))
    t = np.zeros(2)
    assert median_metric(K, MM, S, P, t) == 4
    np.testing.assert_allclose(t, [100.0, 100.0])  # median of (1, 100, 100, 100) along x2
    # an untrusted RF (its metric not learning yet) does not count
    S[1:, kr.S_NDATA] = 1.0
    t[:] = -1.0
    assert median_metric(K, MM, S, P, t) == 1
    np.testing.assert_array_equal(t, [-1.0, -1.0])  # fewer than ALLOC_MIN_TRUSTED: left alone


def test_narrow_metric_scales_the_rows_whose_diagonal_is_below_the_target():
    """AL2 on an upper-triangular factor: row 1 times sqrt(4) / 0.5 = 4, row 0 kept
    (2^2 >= 1); a zero row gets ``sqrt(t_i)`` on the diagonal."""
    M = np.array([[2.0, 1.0], [0.0, 0.5]])
    narrow_metric(M, np.array([1.0, 4.0]))
    np.testing.assert_allclose(M, [[2.0, 1.0], [0.0, 2.0]])
    Z = np.array([[3.0, 0.5], [0.0, 0.0]])
    narrow_metric(Z, np.array([1.0, 9.0]))
    np.testing.assert_allclose(Z, [[3.0, 0.5], [0.0, 3.0]])


def test_alloc_due_needs_a_large_joint_error():
    """``ebar^2 > alloc_ratio eref`` with ``eref = 0.01``: 0.014 < 0.015 < 0.016."""
    K, C, MM, V, S, CC, P = _four_rfs()
    x = np.array([0.0, 0.5])  # on RF 0's wide axis, far from every centre in D = 100
    P[kr.P_EENS] = np.sqrt(0.014)
    assert not alloc_due(x, K, 0, 0.5, C, MM, S, P)
    P[kr.P_EENS] = -np.sqrt(0.016)
    assert alloc_due(x, K, 0, 0.5, C, MM, S, P)
    P[kr.P_SWENS] = 0.0  # no trusted RF active: no joint error
    assert not alloc_due(x, K, 0, 0.5, C, MM, S, P)
    P[kr.P_SWENS] = 1.0
    P[kr.P_ALLOC] = 0.0  # off
    assert not alloc_due(x, K, 0, 0.5, C, MM, S, P)


def test_alloc_due_not_near_a_centre_in_the_new_rfs_metric():
    """With ``Mn = diag(10, 10)`` RF 0's centre has activation exp(-100 d^2 / 2) at
    distance d along x2: 0.88 at 0.05 (> ALLOC_W = 0.3), 0.29 at 0.157."""
    K, C, MM, V, S, CC, P = _four_rfs()
    P[kr.P_EENS] = 1.0
    assert not alloc_due(np.array([0.0, 0.05]), K, 0, 0.5, C, MM, S, P)
    d = np.sqrt(-2.0 * np.log(_params.ALLOC_W) / 100.0)
    assert not alloc_due(np.array([0.0, 0.99 * d]), K, 0, 0.5, C, MM, S, P)
    assert alloc_due(np.array([0.0, 1.01 * d]), K, 0, 0.5, C, MM, S, P)


def test_alloc_due_not_where_the_24_rule_would_prune_the_new_rf():
    """With pruning (``w_prune < 1``) no RF is added where ``kmax`` is above ``w_prune``."""
    K, C, MM, V, S, CC, P = _four_rfs()
    P[kr.P_EENS] = 1.0
    P[kr.P_PRUNE] = 1.0
    P[kr.P_W_PRUNE] = 0.7
    x = np.array([0.0, 0.5])
    assert alloc_due(x, K, 0, 0.69, C, MM, S, P)
    assert not alloc_due(x, K, 0, 0.71, C, MM, S, P)


def test_alloc_due_only_where_the_most_activated_rf_is_much_wider_than_the_median():
    """``t_2 / M_0,22^2 >= ALLOC_WIDE = 4``: RF 0 with ``M_22`` 6 (ratio 2.8) is not relieved,
    with ``M_22`` 4.9 (ratio 4.2) it is."""
    x = np.array([0.0, 0.5])
    for m22, due in ((6.0, False), (4.9, True)):
        K, C, MM, V, S, CC, P = _four_rfs(m0=(10.0, m22))
        P[kr.P_EENS] = 1.0
        assert alloc_due(x, K, 0, 0.5, C, MM, S, P) == due


def test_alloc_due_ignores_how_wide_an_rf_is_along_an_irrelevant_input():
    """Inputs whose median ``M_ii^2`` is below ``ALLOC_REL`` times the largest do not count:
    x2 median 0.25 against 100 along x1, below ALLOC_REL = 0.5 times it (the spread of widths along irrelevant inputs
    would trigger everywhere in 20-D)."""
    K, C, MM, V, S, CC, P = _four_rfs(m0=(10.0, 0.01), m_other=(10.0, 0.5))
    P[kr.P_EENS] = 1.0
    assert not alloc_due(np.array([0.5, 0.0]), K, 0, 0.5, C, MM, S, P)
    # the same RF 0 is relieved when x2 is relevant to the others
    K, C, MM, V, S, CC, P = _four_rfs(m0=(10.0, 0.01), m_other=(10.0, 10.0))
    P[kr.P_EENS] = 1.0
    assert alloc_due(np.array([0.0, 0.5]), K, 0, 0.5, C, MM, S, P)


def test_new_rf_has_the_wide_rfs_metric_narrowed_to_the_median():
    K, C, MM, V, S, CC, P = _four_rfs(m0=(12.0, 1.0))
    x = np.array([0.0, 0.5])
    _init_rf(K, x, x, 1.0, C, MM, V, S, CC, P, np.eye(2), 0, True)
    narrow_new_rf(K, C, MM, S, P)
    D = MM[K, kr.MM_M].T @ MM[K, kr.MM_M]
    np.testing.assert_allclose(np.diag(D), [144.0, 100.0])  # x1 kept (narrower), x2 raised
    np.testing.assert_array_equal(C[K, 1], np.diag(MM[K, kr.MM_M]))
    assert MM[K, kr.MM_LOGA, 1, 1] == MM[0, kr.MM_LOGA, 1, 1]  # rates copied as in 2.4


@pytest.mark.parametrize("ratio", [0.0, 1.5])
def test_streaming_adds_an_rf_at_a_covered_sample_only_with_allocation(ratio):
    """One row through ``partial_fit_rows``: ``y = 1`` where every RF predicts 0, at
    ``x = (0, 0.5)``, covered by RF 0 (``w = exp(-0.125) > w_gen``)."""
    K, C, MM, V, S, CC, P = _four_rfs()
    P[kr.P_ALLOC] = ratio
    X = np.array([[0.0, 0.5]])
    _, K1 = partial_fit_rows(
        X, X, np.array([1.0]), 0, K, C, MM, V, S, CC, P, np.eye(2), np.zeros(1)
    )
    if ratio == 0.0:
        assert K1 == K
        return
    assert K1 == K + 1
    np.testing.assert_array_equal(C[K, 0], X[0])
    D = MM[K, kr.MM_M].T @ MM[K, kr.MM_M]
    np.testing.assert_allclose(np.diag(D), [100.0, 100.0], rtol=0.05)  # one metric step off


def _cross(A: np.ndarray) -> np.ndarray:
    a, b = A[:, 0], A[:, 1]
    return np.maximum.reduce(
        [np.exp(-10 * a**2), np.exp(-50 * b**2), 1.25 * np.exp(-5 * (a**2 + b**2))]
    )


#: The rules allocation was measured with in 5z: plain PLS (before 5za) and new RFs
#: copying their neighbour's rates (before 5zc).
_RULES_5Z = {"pls_shrink": 0.0, "fresh_rates": False}


def _cross_nmse(seed: int, **kw) -> tuple[float, int]:
    """The 2-D cross of ``benchmarks/lwppr.py`` (its data and order for ``seed``, 20
    epochs row by row); returns nMSE and how many RFs were added at covered samples."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, (500, 2))
    y = _cross(X) + rng.normal(0.0, 0.1, 500)
    order = np.random.default_rng(1000 + seed)
    m = LWPPR(**kw)
    covered = 0
    for _ in range(20):
        for i in order.permutation(500):
            k0 = m.n_receptive_fields_ if hasattr(m, "_sets") else 0
            wmax = 0.0
            if k0:
                rs = m._sets[0]
                a = rs.C[:k0, 1] * (X[i] - rs.C[:k0, 0])
                wmax = float(np.exp(-0.5 * (a**2).sum(1)).max())
            m.partial_fit(X[i : i + 1], y[i : i + 1])
            covered += int(m.n_receptive_fields_ > k0 and wmax > m.w_gen)
    g = np.linspace(-1.0, 1.0, 41)
    Xt = np.array([[a, b] for a in g for b in g])
    yt = _cross(Xt)
    return float(np.mean((m.predict(Xt) - yt) ** 2) / np.var(yt)), covered


def test_allocation_relieves_the_wide_rf_at_the_origin_of_the_cross():
    """Decision 5z, data seed 1 from ``init_D`` 5: without allocation an RF wide along x2
    (D_22 ~ 2.6) dominates the origin, nMSE 0.047; with ``alloc_ratio = 1.5`` 0.036
    (16 RFs added at covered samples). The 2.4 rule alone never adds at a covered sample."""
    without, n0 = _cross_nmse(1, init_D=5.0, alloc_ratio=0.0, **_RULES_5Z)
    with_alloc, n1 = _cross_nmse(1, init_D=5.0, alloc_ratio=1.5, **_RULES_5Z)
    assert n0 == 0 and n1 > 0
    assert without > 0.042
    assert with_alloc < 0.04


def test_files_written_before_load_without_allocation():
    m = LWPPR.load(Path(__file__).parent / "data" / "lwppr_schema2.h5")
    assert m.alloc_ratio == 0.0
    assert LWPPR().alloc_ratio == 1.5  # the default since 5zc
    with pytest.raises(ValueError, match="alloc_ratio"):
        LWPPR(alloc_ratio=-1.0).partial_fit(np.zeros((1, 1)), np.zeros(1))
