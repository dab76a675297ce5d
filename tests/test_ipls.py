"""Tests of the incremental-PLS local model (``local_model="incremental_pls"``, issue 12.5)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dmp_lwppr.lwppr import _kernels as kr
from dmp_lwppr.lwppr._kernels_ipls import NPL, PL_BETA, PL_ND, PL_SS, PL_SX, PL_U
from dmp_lwppr.lwppr.regressor import LWPPR

IPLS = {"local_model": "incremental_pls"}


def _linear(n, d=4, seed=0, noise=0.01):
    """A linear map on correlated inputs of unequal scales (PLS needs all d directions)."""
    rng = np.random.default_rng(seed)
    L = np.diag([1.0, 0.5, 0.25, 0.1, 0.05, 0.02][:d]) @ rng.normal(size=(d, d))
    X = rng.uniform(-1.0, 1.0, (n, d)) @ L
    A = np.array([1.0, -0.7, 0.4, 0.2, 0.1, -0.1][:d])
    return X, X @ A + 0.5 + noise * rng.normal(size=n)


def test_incremental_pls_with_d_projections_reaches_least_squares():
    """One global RF (fixed wide metric) with d projections: its slopes and intercept
    approach the closed-form least squares fit of the data (numpy lstsq); one projection
    does not (the inputs are correlated, so PLS1 with r < d is not least squares)."""
    X, y = _linear(20_000)
    ls = np.linalg.lstsq(np.c_[X, np.ones(len(X))], y, rcond=None)[0]
    slopes = {}
    for r in (1, 4):
        m = LWPPR(init_D=1e-6, update_D=False, n_projections=r, add_threshold=0.0, **IPLS)
        m.fit(X, y)
        assert m.n_receptive_fields_ == 1
        lm = m.local_models()
        slopes[r] = lm.beta[0]
        b = lm.b0[0] - lm.beta[0] @ lm.u_mean[0]
        if r == 4:
            assert np.abs(slopes[r] - ls[:4]).max() < 0.02
            assert abs(b - ls[4]) < 0.01
    assert np.abs(slopes[1] - ls[:4]).max() > 0.1


def test_projections_are_added_by_lwprs_rule():
    """From one projection, LWPR's rule (IP4) adds one when the last halved the error."""
    X, y = _linear(6000)
    m = LWPPR(init_D=1e-6, update_D=False, n_projections=1, **IPLS).fit(X, y)
    rs = m._sets[0]
    assert rs.S[0, kr.S_NPROJ] >= 2
    assert rs.PL[0, PL_ND, 1] > 0.0
    m0 = LWPPR(init_D=1e-6, update_D=False, n_projections=1, add_threshold=0.0, **IPLS)
    assert m0.fit(X, y)._sets[0].S[0, kr.S_NPROJ] == 1


def test_state_holds_no_d_by_d_moments():
    """With d = 40 the RF keeps O(d) projection statistics, no (d, d) moment matrix."""
    rng = np.random.default_rng(1)
    X = rng.uniform(-1, 1, (300, 40))
    y = np.sin(2 * X[:, 0])
    m = LWPPR(init_D=0.5, **IPLS).fit(X, y)
    rs = m._sets[0]
    assert rs.CC.shape[1:] == (0, 0)
    assert rs.PL.shape[1:] == (NPL, 40)
    for name in ("C", "V", "S", "PL"):
        assert getattr(rs, name)[0].size <= NPL * 40  # linear in d (MM: the metric)
    moments = LWPPR(init_D=0.5).fit(X, y)._sets[0]
    assert moments.CC.shape[1:] == (40, 40) and moments.PL.shape[1:] == (0, 0)


def test_streaming_learns_a_nonlinear_function_with_metric_learning():
    """2-D cross-like function, defaults plus incremental PLS: a usable fit (nMSE < 0.2)."""
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, (500, 2))

    def f(X):
        return np.maximum(np.exp(-10 * X[:, 0] ** 2), np.exp(-50 * X[:, 1] ** 2))

    y = f(X) + 0.1 * rng.normal(size=500)
    m = LWPPR(**IPLS)
    for _ in range(10):
        for i in rng.permutation(500):
            m.partial_fit(X[i : i + 1], y[i : i + 1])
    Xt = rng.uniform(-1, 1, (2000, 2))
    nmse = np.mean((m.predict(Xt) - f(Xt)) ** 2) / np.var(f(Xt))
    assert nmse < 0.2
    lm = m.local_models()
    assert not np.allclose(lm.D, lm.D[0])  # the metrics moved


def test_save_load_predicts_and_trains_identically(tmp_path):
    X, y = _linear(800, d=3, noise=0.05)
    y = y + np.sin(3 * X[:, 0])
    m = LWPPR(init_D=2.0, **IPLS).partial_fit(X[:600], y[:600])
    m.save(tmp_path / "m.h5")
    m2 = LWPPR.load(tmp_path / "m.h5")
    assert m2.local_model == "incremental_pls"
    np.testing.assert_array_equal(m2.predict(X), m.predict(X))
    m.partial_fit(X[600:], y[600:])
    m2.partial_fit(X[600:], y[600:])
    np.testing.assert_array_equal(m2.predict(X), m.predict(X))


@pytest.mark.parametrize("update_D", [False, True])
def test_multi_output_equals_one_model_per_output(update_D):
    """Several outputs in one call (shared centres and metrics when ``update_D=False``)
    give each output the model of that output alone, bit for bit."""
    rng = np.random.default_rng(3)
    X = rng.uniform(-1, 1, (500, 3))
    Y = np.c_[np.sin(3 * X[:, 0]), X[:, 1] * X[:, 2], np.cos(2 * X[:, 2]) + X[:, 0]]
    kw = {"init_D": 4.0, "update_D": update_D, **IPLS}
    multi = LWPPR(**kw)
    for i in range(0, 500, 7):
        multi.partial_fit(X[i : i + 7], Y[i : i + 7])
    shared = [rs.MM is multi._sets[0].MM for rs in multi._sets[1:]]
    assert all(shared) == (not update_D)
    assert not any(rs.PL is multi._sets[0].PL for rs in multi._sets[1:])
    P = multi.predict(X)
    for o in range(3):
        single = LWPPR(**kw)
        for i in range(0, 500, 7):
            single.partial_fit(X[i : i + 7], Y[i : i + 7, o])
        np.testing.assert_array_equal(P[:, o], single.predict(X))


def test_schema_2_file_loads_as_moments_model():
    """A file written before the parameter existed loads with ``local_model="moments"``
    and predicts what it predicted then."""
    data = Path(__file__).parent / "data"
    ref = np.loadtxt(data / "lwppr_schema2_predictions.txt")
    m = LWPPR.load(data / "lwppr_schema2.h5")
    assert m.local_model == "moments"
    np.testing.assert_allclose(m.predict(ref[:, :2]), ref[:, 2], rtol=0, atol=1e-12)


def test_bad_local_model_is_refused():
    with pytest.raises(ValueError, match="local_model"):
        LWPPR(local_model="pls").fit(np.zeros((3, 1)), np.zeros(3))


def test_exported_local_models_and_std_match_the_projections():
    """The effective slopes (IP3) give ``local_models().predict`` the model's prediction,
    each RF's slope-form prediction equals ``b0 + sum_j beta_j s_j`` from IP1, and the
    predictive std is finite and positive where RFs are active."""
    X, y = _linear(3000, d=3, noise=0.05)
    y = y + np.sin(2 * X[:, 0])
    m = LWPPR(init_D=1.0, n_projections=2, **IPLS).fit(X, y)
    Xt = X[:50]
    mean, std = m.predict(Xt, return_std=True)
    np.testing.assert_allclose(m.local_models().predict(Xt), mean, rtol=0, atol=1e-9)
    assert np.all(np.isfinite(std)) and np.all(std > 0)
    rs = m._sets[0]
    k = int(np.argmax(rs.S[: rs.K, kr.S_NDATA]))
    R = int(rs.S[k, kr.S_NPROJ])
    z = Xt[0] / m.norm_in_ - rs.V[k, kr.V_UMEAN]
    yk = rs.S[k, kr.S_B0]
    for j in range(R):
        if j == R - 1 and R > 1 and rs.PL[k, PL_ND, j] <= m._P[kr.P_MIN_DATA]:
            break
        s = rs.PL[k, PL_U + j, :3] @ z
        yk += rs.PL[k, PL_BETA, j] * s
        z = z - s * rs.PL[k, PL_SX + j, :3] / rs.PL[k, PL_SS, j]
    ubar = rs.V[k, kr.V_UMEAN]
    slope_form = rs.S[k, kr.S_B0] + rs.V[k, kr.V_BETA] @ (Xt[0] / m.norm_in_ - ubar)
    np.testing.assert_allclose(slope_form, yk, rtol=1e-12, atol=1e-12)


def _one_d(**kw):
    """A 1-D incremental-PLS model with a fixed metric, unit scales (rules tests)."""
    return LWPPR(init_D=25.0, update_D=False, norm_in=1.0, norm_out=1.0, **IPLS, **kw)


def _row(m, x, y=0.0):
    m.partial_fit(np.array([[x]]), np.array([y]))


def test_new_rf_does_not_learn_its_creating_sample():
    """As LWPR's ``lwpr_aux_init_rf``: the RF created at a sample starts with ``n_data = 0``
    and ``b0 = y`` (the sample is not counted; before decision 5v it was, n_data = 1)."""
    m = _one_d()
    _row(m, 0.3, 0.7)
    rs = m._sets[0]
    assert rs.K == 1
    assert rs.PL[0, PL_ND, 0] == 0.0 and rs.S[0, kr.S_NDATA] == 0.0
    assert rs.S[0, kr.S_B0] == 0.7


def test_new_rf_copies_the_metric_only_from_a_trusted_rf_above_a_tenth_of_w_gen():
    """LWPR's template rule: a new RF copies ``M`` and ``alpha`` of the most activated RF
    (restarting its meta learning) only if that RF is trusted and activated above
    ``w_gen / 10``; otherwise it starts at ``init_D``."""
    m = _one_d(w_gen=0.1)
    rng = np.random.default_rng(0)
    for x in 0.02 * rng.normal(size=100):
        _row(m, x, 1.0 + x)
    rs = m._sets[0]
    assert rs.K == 1 and rs.S[0, kr.S_NDATA] > m._P[kr.P_MIN_DATA]
    rs.MM[0, kr.MM_M, 0, 0] = 7.0  # a learned metric D = 49
    rs.C[0, 1, 0] = 7.0
    rs.MM[0, kr.MM_ALPHA, 0, 0] = 40.0
    rs.MM[0, kr.MM_H, 0, 0] = 0.3
    dx = np.sqrt(2.0 * np.log(1.0 / 0.05) / 49.0)  # w = 0.05: in (w_gen / 10, w_gen]
    _row(m, dx)
    assert rs.K == 2
    assert rs.MM[1, kr.MM_M, 0, 0] == 7.0 and rs.MM[1, kr.MM_ALPHA, 0, 0] == 40.0
    assert rs.MM[1, kr.MM_LOGA, 0, 0] == pytest.approx(np.log(40.0))
    assert rs.MM[1, kr.MM_H, 0, 0] == 0.0
    far = -np.sqrt(2.0 * np.log(1.0 / 0.005) / 49.0)  # w = 0.005 < w_gen / 10
    _row(m, far)
    assert rs.K == 3 and rs.MM[2, kr.MM_M, 0, 0] == pytest.approx(5.0)
    _row(m, 2.0 * dx)  # most activated: RF 1 (w = 0.05), not yet trusted
    assert rs.K == 4 and rs.MM[3, kr.MM_M, 0, 0] == pytest.approx(5.0)


def test_pruning_removes_the_wider_of_two_rfs():
    """LWPR's pruning: of two RFs both above ``w_prune`` the one with the smaller trace
    of D goes, even when it is the more trained (the rule before decision 5v kept it)."""
    m = _one_d(w_gen=0.1, w_prune=0.5)
    _row(m, 0.0)
    _row(m, 0.5)  # w = 0.044 under RF 0: a second RF
    rs = m._sets[0]
    assert rs.K == 2 and rs.S[0, kr.S_NDATA] > rs.S[1, kr.S_NDATA]
    rs.MM[0, kr.MM_M, 0, 0] = 2.0  # RF 0 wider (D = 4 against 25)
    rs.C[0, 1, 0] = 2.0
    _row(m, 0.3)  # w = 0.84 and 0.61, both above w_prune
    assert rs.K == 1
    assert rs.C[0, 0, 0] == 0.5
