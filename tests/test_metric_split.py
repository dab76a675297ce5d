"""RF splitting (``split_ratio``, eq. SP1 of ``dmp_lwppr/lwppr/_kernels_update.py``;
docs/decisions.md LWPPR 5x): a trained RF whose prequential error is well above the
others' gets a narrower RF at a sample it mispredicts, if it has the data for it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dmp_lwppr.lwppr import _kernels as kr
from dmp_lwppr.lwppr import _params
from dmp_lwppr.lwppr._kernels_split import split_due
from dmp_lwppr.lwppr._kernels_update import _split_rf
from dmp_lwppr.lwppr.regressor import LWPPR


def _three_rfs(W_bad: float = 100.0):
    """Three trained 1-D RFs (d_x = d_u = 1, intercept): RF 0 errs 6 times more than the
    others (``E_m / W_m`` 0.06 against 0.01); its local model is ``y = 0.5``."""
    est = LWPPR(split_ratio=2.0)
    _params.check_scalars(est)
    P = _params.kernel_params(est, _params.min_data(est, 1))
    K = 3
    C = np.zeros((4, 2, 1))
    MM = np.zeros((4, 4, 1, 1))
    V = np.zeros((4, kr.NV, 1))
    S = np.zeros((4, kr.NS))
    CC = np.zeros((4, 1, 1))
    for k, (c, m) in enumerate([(0.0, 2.0), (0.8, 3.0), (-0.8, 3.0)]):
        C[k, 0, 0] = c
        MM[k, kr.MM_M, 0, 0] = m
        C[k, 1, 0] = m
        MM[k, kr.MM_ALPHA, 0, 0] = 250.0
        MM[k, kr.MM_LOGA, 0, 0] = np.log(250.0)
        S[k, kr.S_NDATA] = 500.0
        S[k, kr.S_WM] = 50.0
        S[k, kr.S_EM] = 0.5
        S[k, kr.S_W] = 100.0
        S[k, kr.S_LAM] = 0.999
    S[0, kr.S_EM] = 3.0
    S[0, kr.S_W] = W_bad
    S[0, kr.S_B0] = 0.5
    return K, C, MM, V, S, CC, P


def test_split_due_only_for_a_mispredicted_sample_of_an_rf_that_errs_more_than_the_others():
    K, C, MM, V, S, CC, P = _three_rfs()
    u = np.array([0.1])
    ref = (0.06 + 0.01 + 0.01) / 3.0
    # the sample's error 0.1^2 is below the RF's mean error 0.06: no split
    assert not split_due(0, u, 0.6, K, V, S, P)
    # an RF at the others' error level never splits
    assert not split_due(1, u, 5.0, K, V, S, P)
    assert S[0, kr.S_EM] == 3.0
    # error 0.5^2 > 0.06 and 0.06 > 2 * ref: split, and the record restarts at the mean
    assert split_due(0, u, 1.0, K, V, S, P)
    assert S[0, kr.S_EM] == pytest.approx(ref * S[0, kr.S_WM])
    # then RF 0 is at the mean: no second split on the same sample
    assert not split_due(0, u, 1.0, K, V, S, P)


def test_split_needs_the_data_for_the_new_local_model():
    """``W_k > SPLIT_DATA (d_u + intercept)``: 10 * 2 = 20 here."""
    u = np.array([0.1])
    K, C, MM, V, S, CC, P = _three_rfs(W_bad=_params.SPLIT_DATA * 2.0 - 1.0)
    assert not split_due(0, u, 1.0, K, V, S, P)
    K, C, MM, V, S, CC, P = _three_rfs(W_bad=_params.SPLIT_DATA * 2.0 + 1.0)
    assert split_due(0, u, 1.0, K, V, S, P)


def test_split_rf_is_at_the_sample_with_the_parents_metric_times_split_shrink():
    K, C, MM, V, S, CC, P = _three_rfs()
    x = np.array([0.1])
    ws = np.empty((3 + 2 * kr.MAX_PROJ, 1))
    _split_rf(K, 0, x, x, 1.0, C, MM, V, S, CC, P, np.eye(1), ws, True)
    D_new = MM[K, kr.MM_M, 0, 0] ** 2
    assert D_new == pytest.approx(_params.SPLIT_SHRINK * MM[0, kr.MM_M, 0, 0] ** 2)
    assert C[K, 0, 0] == 0.1 and C[K, 1, 0] == MM[K, kr.MM_M, 0, 0]
    assert S[K, kr.S_NDATA] == 1.0 and S[K, kr.S_B0] == 1.0
    # the rates and IDBD traces are the parent's, as for a new RF in the 2.4 rule
    assert MM[K, kr.MM_LOGA, 0, 0] == MM[0, kr.MM_LOGA, 0, 0]


def test_split_rf_stays_wide_along_an_input_its_parent_grew_wide_along():
    """D = diag(9, 0.01) (x2 irrelevant to the parent): the new RF narrows along x1 only."""
    est = LWPPR(split_ratio=2.0)
    _params.check_scalars(est)
    P = _params.kernel_params(est, _params.min_data(est, 2))
    C = np.zeros((2, 2, 2))
    MM = np.zeros((2, 4, 2, 2))
    MM[0, kr.MM_M] = [[3.0, 0.0], [0.0, 0.1]]
    V, S, CC = np.zeros((2, kr.NV, 2)), np.zeros((2, kr.NS)), np.zeros((2, 2, 2))
    ws = np.empty((3 + 2 * kr.MAX_PROJ, 2))
    x = np.array([0.2, -0.3])
    _split_rf(1, 0, x, x, 0.5, C, MM, V, S, CC, P, np.eye(2), ws, True)
    D = MM[1, kr.MM_M].T @ MM[1, kr.MM_M]
    np.testing.assert_allclose(np.diag(D), [_params.SPLIT_SHRINK * 9.0, 0.01])


def _cross(A: np.ndarray) -> np.ndarray:
    a, b = A[:, 0], A[:, 1]
    return np.maximum.reduce(
        [np.exp(-10 * a**2), np.exp(-50 * b**2), 1.25 * np.exp(-5 * (a**2 + b**2))]
    )


def _cross_nmse(**kw) -> tuple[float, LWPPR]:
    """The 2-D cross of ``benchmarks/lwppr.py`` (seed 0, 20 epochs row by row)."""
    rng = np.random.default_rng(0)
    X = rng.uniform(-1.0, 1.0, (500, 2))
    y = _cross(X) + rng.normal(0.0, 0.1, 500)
    order = np.random.default_rng(1000)
    m = LWPPR(**kw)
    for _ in range(20):
        for i in order.permutation(500):
            m.partial_fit(X[i : i + 1], y[i : i + 1])
    g = np.linspace(-1.0, 1.0, 41)
    Xt = np.array([[a, b] for a in g for b in g])
    yt = _cross(Xt)
    return float(np.mean((m.predict(Xt) - yt) ** 2) / np.var(yt)), m


#: The defaults before 5w, with which the RFs on the cross's ridge stay too wide from
#: init_D 5 (with 5w's short early memory they narrow without splitting on this seed:
#: 0.046 either way).
#: The rules splitting was measured with (5x): before 5w, and plain PLS (before 5za).
_BEFORE_5W = {**_params.DEFAULTS_BEFORE_5W, "pls_shrink": 0.0}


def test_splitting_resolves_the_cross_from_too_wide_rfs():
    """Decision 5x: from init_D 5 the RFs on the ridge stay too wide (0.077 on seed 0);
    splitting them (``split_ratio = 2``) gives 0.040."""
    without, m0 = _cross_nmse(init_D=5.0, split_ratio=0.0, **_BEFORE_5W)
    with_split, m1 = _cross_nmse(init_D=5.0, split_ratio=2.0, **_BEFORE_5W)
    assert without > 0.06
    assert with_split < 0.05
    assert m1.n_receptive_fields_ > m0.n_receptive_fields_


def test_files_written_before_load_without_splitting():
    """A file without ``split_ratio`` (written before 5x) keeps training by the rules it
    was trained with."""
    m = LWPPR.load(Path(__file__).parent / "data" / "lwppr_schema2.h5")
    assert m.split_ratio == 0.0 and m.metric_start == 0.1
    assert LWPPR().split_ratio == 0.0  # off by default (5x: inert with 5w's defaults)
    with pytest.raises(ValueError, match="split_ratio"):
        LWPPR(split_ratio=-1.0).partial_fit(np.zeros((1, 1)), np.zeros(1))
