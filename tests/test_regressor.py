"""Tests of the LWPPR regressor (dmp_lwppr.lwppr.regressor)."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dmp_lwppr import FileFormatError
from dmp_lwppr.lwppr._params import DEFAULTS_BEFORE_5W
from dmp_lwppr.lwppr.regressor import LWPPR, LocalModels, metric_cost_and_gradient


def _sin_data(n=400, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, (n, 1))
    y = np.sin(3.0 * X[:, 0]) + noise * rng.standard_normal(n)
    return X, y


# ---------------------------------------------------------------------- EM = least squares
def test_batch_em_one_huge_rf_reaches_least_squares():
    rng = np.random.default_rng(1)
    n, d = 300, 3
    X = rng.standard_normal((n, d))
    X[:, 1] += 0.6 * X[:, 0]  # correlated inputs: EM must still reach OLS
    coef = np.array([1.5, -2.0, 0.7])
    y = X @ coef + 0.3 + 0.1 * rng.standard_normal(n)
    m = LWPPR(init_D=1e-8, w_gen=0.5, init_S2=0.0, tol=1e-14, max_iter=20000).fit(X, y)
    assert m.n_receptive_fields_ == 1
    lm = m.local_models()
    A = np.c_[X - X.mean(axis=0), np.ones(n)]
    sol = np.linalg.lstsq(A, y, rcond=None)[0]
    # weights are 1 - O(1e-8): compare with the weighted solution of those exact weights
    w = np.exp(-0.5 * 1e-8 * np.sum((X - lm.centers[0]) ** 2, axis=1))
    um = w @ X / w.sum()
    Aw = np.c_[X - um, np.ones(n)] * np.sqrt(w)[:, None]
    solw = np.linalg.lstsq(Aw, y * np.sqrt(w), rcond=None)[0]
    np.testing.assert_allclose(lm.beta[0], solw[:d], rtol=0, atol=1e-9)
    np.testing.assert_allclose(lm.b0[0], solw[d], rtol=0, atol=1e-9)
    np.testing.assert_allclose(lm.beta[0], sol[:d], atol=1e-6)
    np.testing.assert_allclose(m.predict(X), A @ sol, atol=1e-6)


def test_streaming_and_batch_agree_on_linear_data():
    rng = np.random.default_rng(2)
    n = 3000
    X = rng.uniform(-1, 1, (n, 2))
    y = X @ np.array([0.8, -1.2]) + 0.5 + 0.05 * rng.standard_normal(n)
    kw = dict(init_D=1e-4, w_gen=0.5, update_D=False, final_lambda=1.0, init_lambda=1.0)
    mb = LWPPR(**kw).fit(X, y)
    ms = LWPPR(**kw).partial_fit(X, y)
    assert mb.n_receptive_fields_ == ms.n_receptive_fields_ == 1
    Xq = rng.uniform(-1, 1, (50, 2))
    np.testing.assert_allclose(ms.predict(Xq), mb.predict(Xq), atol=5e-3)
    np.testing.assert_allclose(ms.local_models().beta, mb.local_models().beta, atol=5e-3)


# ---------------------------------------------------------------------- nonlinear fits
def test_noise_free_sin_learned_batch_and_streaming():
    X, y = _sin_data(400)
    Xq = np.linspace(-0.95, 0.95, 200)[:, None]
    yq = np.sin(3.0 * Xq[:, 0])
    mb = LWPPR(init_D=200.0, w_gen=0.3).fit(X, y)
    nmse_b = np.mean((mb.predict(Xq) - yq) ** 2) / np.var(yq)
    assert nmse_b < 1e-3
    ms = LWPPR(init_D=200.0, w_gen=0.3, init_alpha=20.0)
    for _ in range(10):
        ms.partial_fit(X, y)
    nmse_s = np.mean((ms.predict(Xq) - yq) ** 2) / np.var(yq)
    assert nmse_s < 1e-3


def test_predictive_std_coverage_of_held_out_noisy_targets():
    rng = np.random.default_rng(3)
    X = rng.uniform(-1, 1, (2000, 1))
    f = np.sin(3.0 * X[:, 0])
    y = f + 0.1 * rng.standard_normal(len(X))
    m = LWPPR(init_D=100.0, w_gen=0.3).fit(X, y)
    Xq = rng.uniform(-0.95, 0.95, (2000, 1))
    yq = np.sin(3.0 * Xq[:, 0]) + 0.1 * rng.standard_normal(len(Xq))
    mu, sd = m.predict(Xq, return_std=True)
    cover = np.mean(np.abs(yq - mu) <= 2.0 * sd)
    assert 0.85 <= cover <= 0.99
    # the std tracks the noise level: neither tiny nor huge
    assert 0.07 < np.median(sd) < 0.2
    # streaming model too
    ms = LWPPR(init_D=100.0, w_gen=0.3, init_alpha=20.0)
    for _ in range(3):
        ms.partial_fit(X, y)
    mu, sd = ms.predict(Xq, return_std=True)
    cover = np.mean(np.abs(yq - mu) <= 2.0 * sd)
    # the learned (wider) RFs of the prequential metric rule make the std a little
    # conservative (median 0.129 for noise 0.1: coverage 0.9905, 0.981 with the old rule)
    assert 0.85 <= cover <= 0.995


def test_no_rf_active_gives_zero_and_infinite_std():
    X, y = _sin_data(100)
    m = LWPPR(init_D=400.0, w_gen=0.3).fit(X, y)
    mu, sd = m.predict(np.array([[50.0]]), return_std=True)
    assert mu[0] == 0.0 and np.isinf(sd[0])


def test_ard_shrinks_irrelevant_slopes_and_generalises_better():
    rng = np.random.default_rng(10)
    n = 60
    X = np.c_[rng.uniform(-0.1, 0.1, (n, 2)), rng.normal(0, 0.05, (n, 18))]
    y = 2 * X[:, 0] - X[:, 1] + 0.1 * rng.standard_normal(n)
    Xq = np.c_[rng.uniform(-0.1, 0.1, (500, 2)), rng.normal(0, 0.05, (500, 18))]
    yq = 2 * Xq[:, 0] - Xq[:, 1]
    kw = dict(init_D=1e-6, w_gen=0.1, n_projections=0)  # ARD is a PPLS option
    plain = LWPPR(**kw).fit(X, y)
    ard = LWPPR(ard=True, **kw).fit(X, y)
    mse_plain = np.mean((plain.predict(Xq) - yq) ** 2)
    mse_ard = np.mean((ard.predict(Xq) - yq) ** 2)
    assert mse_ard < 0.6 * mse_plain
    b_plain = plain.local_models().beta[0]
    b_ard = ard.local_models().beta[0]
    assert np.sum(np.abs(b_ard[2:])) < 0.5 * np.sum(np.abs(b_plain[2:]))
    assert np.abs(b_ard[0] - 2.0) < 0.5


# ---------------------------------------------------------------------- split mode
def test_split_mode_no_intercept_f_vanishes_with_v_and_recovers_beta():
    t = np.linspace(0.0, 1.0, 1000)
    s = np.exp(-3.0 * t)
    v = np.sin(6.0 * t) + 0.2
    beta_true = np.cos(2.0 * s)
    f = beta_true * v
    m = LWPPR(init_D=2000.0, w_gen=0.2, intercept=False).fit(s[:, None], f, U=v[:, None])
    assert m.split_
    # f -> 0 as v -> 0, exactly (no intercept)
    np.testing.assert_array_equal(m.predict(s[:, None], U=np.zeros((1000, 1))), 0.0)
    small = m.predict(s[:, None], U=np.full((1000, 1), 1e-6))
    assert np.max(np.abs(small)) < 2e-6
    # each RF's slope is the weighted ridge slope of f on v (closed form, init_S2 = 1e-3)
    lm = m.local_models()
    for k in range(len(lm.b0)):
        w = np.exp(-0.5 * lm.D[k, 0, 0] * (s - lm.centers[k, 0]) ** 2)
        w = np.where(w > lm.w_cutoff, w, 0.0)
        expected = np.sum(w * f * v) / (np.sum(w * v * v) + 1e-3)
        assert lm.beta[k, 0] == pytest.approx(expected, rel=1e-4, abs=1e-5)
    # and the prediction per unit v follows beta(s)
    slope = m.predict(s[:, None], U=np.ones((1000, 1)))
    inner = (s > 0.07) & (s < 0.97)
    assert np.max(np.abs(slope[inner] - beta_true[inner])) < 0.03
    # the exported local models give the same prediction, intercept 0
    assert np.all(lm.b0 == 0) and np.all(lm.u_mean == 0)
    np.testing.assert_allclose(
        lm.predict(s[:, None], v[:, None]), m.predict(s[:, None], U=v[:, None]), atol=1e-12
    )


def test_batch_fit_speed_shape_for_primitive_use_runs():
    # the movement system's use: 1000 samples, kernel s, regression v, no intercept
    t = np.linspace(0.0, 1.0, 1000)
    s = np.exp(-4.0 * t)
    v = t * np.exp(-4 * t)
    m = LWPPR(init_D=1000.0, intercept=False).fit(s[:, None], np.sin(5 * t) * v, U=v[:, None])
    assert m.n_receptive_fields_ >= 5


# ---------------------------------------------------------------------- outputs, exports
def test_several_outputs_are_independent_models():
    rng = np.random.default_rng(4)
    X = rng.uniform(-1, 1, (500, 2))
    Y = np.c_[np.sin(2 * X[:, 0]), X[:, 1] ** 2, X[:, 0] * X[:, 1]]
    m = LWPPR(init_D=30.0, w_gen=0.3).fit(X, Y)
    assert m.n_outputs_ == 3 and len(m.n_receptive_fields_) == 3
    P = m.predict(X)
    assert P.shape == (500, 3)
    for o in range(3):
        single = LWPPR(init_D=30.0, w_gen=0.3).fit(X, Y[:, o])
        np.testing.assert_allclose(P[:, o], single.predict(X), atol=1e-12)
        np.testing.assert_allclose(m.local_models(o).predict(X), P[:, o], atol=1e-10)
    # streaming with several outputs == streaming each output alone
    ms = LWPPR(init_D=30.0, w_gen=0.3).partial_fit(X, Y)
    for o in range(3):
        single = LWPPR(init_D=30.0, w_gen=0.3).partial_fit(X, Y[:, o])
        np.testing.assert_array_equal(ms.predict(X)[:, o], single.predict(X))


def test_local_models_raw_units_with_normalisation():
    rng = np.random.default_rng(5)
    X = rng.uniform(-1, 1, (600, 2)) * np.array([10.0, 0.1])
    y = 100.0 * np.sin(0.3 * X[:, 0]) + 500.0 * X[:, 1]
    # update_D=False: the metric stays init_D (in normalised units), so its raw value is
    # known exactly (with metric learning on, D adapts and the ratio below is not fixed)
    m = LWPPR(init_D=20.0, w_gen=0.3, norm_in=[10.0, 0.1], norm_out=100.0, update_D=False)
    for _ in range(3):
        m.partial_fit(X, y)
    lm = m.local_models()
    assert isinstance(lm, LocalModels)
    Xq = rng.uniform(-0.9, 0.9, (100, 2)) * np.array([10.0, 0.1])
    np.testing.assert_allclose(lm.predict(Xq), m.predict(Xq), rtol=1e-10, atol=1e-8)
    # D in raw units: D_raw = diag(1/n) D_norm diag(1/n) (init_D=20 in normalised units)
    np.testing.assert_allclose(lm.D[:, 0, 0], 20.0 / 10.0**2, rtol=1e-12)
    np.testing.assert_allclose(lm.D[:, 1, 1], 20.0 / 0.1**2, rtol=1e-12)


# ---------------------------------------------------------------------- prediction paths
def _reference_prediction(m, X, U=None):
    """Eq. (8) and (P1) in NumPy from the model's raw RF arrays, (n, n_out) each."""
    from dmp_lwppr.lwppr import _kernels as kr

    Xn = X / m._norm_in
    Un = (X if U is None else U) / m._norm_u
    mean = np.zeros((len(X), m.n_outputs_))
    std = np.full((len(X), m.n_outputs_), np.inf)
    for o, rs in enumerate(m._sets):
        k = np.flatnonzero(rs.S[: rs.K, kr.S_NDATA] > m._P[kr.P_MIN_DATA])
        M = rs.MM[k, kr.MM_M]
        a = np.einsum("krj,nkj->nkr", M, Xn[:, None, :] - rs.C[k, 0][None])
        w = np.exp(-0.5 * np.sum(a * a, axis=2))
        w = np.where(w > m.w_cutoff, w, 0.0)
        d = Un[:, None, :] - rs.V[k, kr.V_UMEAN][None]
        yk = rs.S[k, kr.S_B0][None] + np.einsum("km,nkm->nk", rs.V[k, kr.V_BETA], d)
        h = np.einsum("nkm,km->nk", d * d, 1.0 / rs.V[k, kr.V_SSE])
        if m.intercept:
            h = h + 1.0 / rs.S[k, kr.S_W][None]
        var_k = (rs.S[k, kr.S_E] / rs.S[k, kr.S_W])[None] * (1.0 + h)
        sw = w.sum(axis=1)
        cov = sw > 0
        mu = (w * yk).sum(axis=1)[cov] / sw[cov]
        mean[cov, o] = mu * m._norm_out[o]
        if cov.any():
            wc, ykc, vkc = w[cov], yk[cov], var_k[cov]
            v = (wc * (vkc + (ykc - mu[:, None]) ** 2)).sum(axis=1) / sw[cov]
            std[cov, o] = np.sqrt(v) * m._norm_out[o]
    return mean, std


@pytest.mark.parametrize(
    "kw",
    [
        dict(update_D=False),  # all outputs share their RFs: activations computed once
        dict(meta=True, diag_only=False, w_prune=0.9),  # each output its own RFs
        dict(split=True, intercept=False, norm_u=[0.5, 2.0]),
    ],
)
def test_fast_prediction_paths_match_fresh_model_and_reference(tmp_path, kw):
    # predict() keeps a compact copy of the trusted RFs for repeated calls and predicts
    # straight from the RF arrays on the first call after a change: interleaved with
    # partial_fit, both must give exactly what a freshly loaded model gives (so no stale
    # copy is ever used), and eq. (8) / (P1) as computed independently in NumPy
    kw = dict(kw)
    split = kw.pop("split", False)
    rng = np.random.default_rng(21)
    n = 360
    X = rng.uniform(-1, 1, (n, 3))
    U = rng.uniform(0.2, 1.0, (n, 2)) if split else None
    Y = np.c_[np.sin(3 * X[:, 0]), X[:, 1] ** 2, X[:, 0] * X[:, 2]] + 0.05 * rng.standard_normal(
        (n, 3)
    )
    m = LWPPR(init_D=8.0, init_alpha=50.0, w_gen=0.3, norm_out=[1.0, 0.5, 2.0], **kw)
    Xq = rng.uniform(-1.2, 1.2, (40, 3))
    Uq = rng.uniform(0.2, 1.0, (40, 2)) if split else None
    previous = None
    for c in np.array_split(np.arange(n), 6):
        m.partial_fit(X[c], Y[c], None if U is None else U[c])
        path = tmp_path / "m.h5"
        m.save(path)
        fresh = LWPPR.load(path)
        want, want_std = fresh.predict(Xq, Uq, return_std=True)
        # single rows, first call after the update (uncached) then cached
        for _rep in range(3):
            for i in (0, 17, 39):
                ui = None if Uq is None else Uq[i : i + 1]
                got = m.predict(Xq[i : i + 1], ui)
                np.testing.assert_array_equal(got, want[i : i + 1])
                assert got.flags.c_contiguous and got.shape == (1, 3)
        assert m._pcache is not None
        got, got_std = m.predict(Xq, Uq, return_std=True)
        np.testing.assert_array_equal(got, want)
        np.testing.assert_array_equal(got_std, want_std)
        # the fresh model's first call was uncached; its cached calls agree too
        np.testing.assert_array_equal(fresh.predict(Xq, Uq), want)
        np.testing.assert_array_equal(fresh.predict(Xq, Uq, return_std=True)[1], want_std)
        ref, ref_std = _reference_prediction(m, Xq, Uq)
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(got_std, ref_std, rtol=1e-12)
        if previous is not None:
            assert not np.array_equal(got, previous)  # the update changed the predictions
        previous = got
    lead = m._pcache.lead
    if kw.get("update_D", True):
        assert np.array_equal(lead, np.arange(3))
    else:
        assert np.array_equal(lead, np.zeros(3))
    # a one-output model returns 1-D results on both paths
    m1 = LWPPR(init_D=8.0, w_gen=0.3).partial_fit(X, Y[:, 0])
    first, second = m1.predict(Xq), m1.predict(Xq)
    assert first.shape == (40,) and np.array_equal(first, second)


# ---------------------------------------------------------------------- streaming invariants
def test_row_by_row_equals_chunked_partial_fit():
    rng = np.random.default_rng(6)
    X = rng.uniform(-1, 1, (400, 2))
    y = np.sin(3 * X[:, 0]) * np.cos(2 * X[:, 1]) + 0.05 * rng.standard_normal(400)
    kw = dict(init_D=30.0, init_alpha=100.0, w_gen=0.3, meta=True, w_prune=0.9, diag_only=False)
    a = LWPPR(**kw)
    for i in range(len(X)):
        a.partial_fit(X[i : i + 1], y[i : i + 1])
    b = LWPPR(**kw)
    for chunk in np.array_split(np.arange(len(X)), 7):
        b.partial_fit(X[chunk], y[chunk])
    assert a.n_receptive_fields_ == b.n_receptive_fields_
    Xq = rng.uniform(-1, 1, (100, 2))
    np.testing.assert_array_equal(a.predict(Xq), b.predict(Xq))
    for name in ("C", "MM", "V", "S", "CC"):
        K = a._sets[0].K
        np.testing.assert_array_equal(getattr(a._sets[0], name)[:K], getattr(b._sets[0], name)[:K])


@pytest.mark.filterwarnings("ignore:overflow encountered")
def test_fast_row_path_equals_checked_path_and_keeps_its_errors():
    """``partial_fit`` of C-contiguous float64 rows skips the conversions (``_stream_fast``):
    the model is bit for bit the one fed the same rows as lists (the checked path), with
    non-unit scales, and bad rows still raise the checked path's errors, changing nothing."""
    rng = np.random.default_rng(11)
    X = rng.uniform(-1, 1, (300, 2)) * [1.7, 0.3]
    y = 3.0 * np.sin(1.5 * X[:, 0]) + 0.1 * rng.standard_normal(300)
    kw = dict(init_D=20.0, w_gen=0.3, norm_in=[1.7, 0.3], norm_out=2.9, diag_only=False)
    a, b = LWPPR(**kw), LWPPR(**kw)
    for i in range(len(X)):
        a.partial_fit(X[i : i + 1], y[i : i + 1])
        b.partial_fit(X[i : i + 1].tolist(), y[i : i + 1].tolist())
    assert a._fast and a.n_receptive_fields_ == b.n_receptive_fields_ > 3
    K = a._sets[0].K
    for name in ("C", "MM", "V", "S", "CC"):
        np.testing.assert_array_equal(getattr(a._sets[0], name)[:K], getattr(b._sets[0], name)[:K])
    Xq = rng.uniform(-1, 1, (50, 2))
    np.testing.assert_array_equal(a.predict(Xq), b.predict(Xq))
    S = a._sets[0].S[:K].copy()
    with pytest.raises(ValueError, match=r"X: non-finite value .*nan.* at index \(0, 1\)"):
        a.partial_fit(np.array([[0.1, np.nan]]), np.array([0.0]))
    with pytest.raises(ValueError, match=r"y: non-finite value .*inf.* at index \(0,\)"):
        a.partial_fit(np.array([[0.1, 0.2]]), np.array([np.inf]))
    with pytest.raises(ValueError, match="X: has 3 features, the model was trained with 2"):
        a.partial_fit(np.zeros((1, 3)), np.zeros(1))
    with pytest.raises(ValueError, match=r"y: expected shape \(1,\) or \(1, n_outputs\)"):
        a.partial_fit(np.zeros((1, 2)), np.zeros(2))
    with pytest.raises(ValueError, match="overflow after scaling"):
        a.partial_fit(np.array([[0.0, 1e308]]), np.array([0.0]))  # 1e308 / 0.3 = inf
    assert a._sets[0].K == K and np.array_equal(a._sets[0].S[:K], S)
    c = LWPPR(init_D=1e5, max_rfs=3).partial_fit(X[:1], y[:1])
    with pytest.warns(RuntimeWarning, match="max_rfs=3") as rec:
        for i in range(1, 20):
            c.partial_fit(X[i : i + 1], y[i : i + 1])
    assert c._fast and c.n_receptive_fields_ == 3 and len(rec) == 1
    assert rec[0].filename == __file__  # the warning points at the caller


def test_allocation_and_pruning_counts():
    # allocation: points far apart each get an RF; a repeated point does not
    X = np.array([[0.0], [10.0], [20.0], [0.0], [10.0]])
    y = np.arange(5.0)
    m = LWPPR(init_D=1.0, w_gen=0.1).partial_fit(X, y)
    assert m.n_receptive_fields_ == 3
    # the exact threshold: w = exp(-0.5 D dx^2) > w_gen covers; just outside allocates
    dx_gen = np.sqrt(-2 * np.log(0.1))
    m2 = LWPPR(init_D=1.0, w_gen=0.1, update_D=False)
    m2.partial_fit(np.array([[0.0], [0.99 * dx_gen]]), np.zeros(2))
    assert m2.n_receptive_fields_ == 1
    m2.partial_fit(np.array([[-1.01 * dx_gen]]), np.zeros(1))
    assert m2.n_receptive_fields_ == 2
    # pruning: two RFs allocated far apart, the data then lands between them where both
    # are activated above w_prune: one (the less trained) is removed
    mp = LWPPR(init_D=1.0, w_gen=0.5, w_prune=0.6, update_D=False)
    mp.partial_fit(np.array([[0.0], [0.0], [0.0], [1.2]]), np.zeros(4))
    assert mp.n_receptive_fields_ == 2
    mp.partial_fit(np.array([[0.6]]), np.zeros(1))  # w = exp(-0.18) = 0.84 for both
    assert mp.n_receptive_fields_ == 1
    assert mp.local_models().centers.shape[0] <= 1
    assert np.allclose(mp._sets[0].C[0, 0], 0.0)  # the better-trained RF at 0 survives
    # without pruning both stay
    mn = LWPPR(init_D=1.0, w_gen=0.5, update_D=False)
    mn.partial_fit(np.array([[0.0], [0.0], [0.0], [1.2], [0.6]]), np.zeros(5))
    assert mn.n_receptive_fields_ == 2


def test_new_rf_copies_metric_of_closest_rf():
    m = LWPPR(init_D=4.0, w_gen=0.2, update_D=False)
    m.partial_fit(np.array([[0.0]]), np.zeros(1))
    m._sets[0].MM[0, 0, 0, 0] = 3.0  # pretend the metric was learned: D = 9
    m._sets[0].C[0, 1, 0] = 3.0
    m.partial_fit(np.array([[1.0]]), np.zeros(1))  # w = exp(-4.5) < 0.2: new RF
    assert m.n_receptive_fields_ == 2
    assert m._sets[0].MM[1, 0, 0, 0] == 3.0


# ---------------------------------------------------------------------- distance metric
@pytest.mark.parametrize("diag_only", [True, False])
@pytest.mark.parametrize("intercept", [True, False])
def test_metric_gradient_matches_finite_differences(diag_only, intercept):
    rng = np.random.default_rng(7)
    X = rng.uniform(-1, 1, (300, 2))
    U = X if intercept else rng.uniform(0.2, 1.0, (300, 1))
    y = np.sin(3 * X[:, 0]) + X[:, 1] ** 2 + 0.1 * rng.standard_normal(300)
    M = np.array([[2.0, 0.0 if diag_only else 0.7], [0.0, 3.0]])
    c = np.array([0.1, -0.2])
    beta = np.array([1.0, 0.5]) if intercept else np.array([0.8])
    um = np.array([0.05, 0.0]) if intercept else None
    kw = dict(beta=beta, u_mean=um, b0=0.3, penalty=1e-3, diag_only=diag_only)
    J, G = metric_cost_and_gradient(M, c, X, U, y, **kw)
    eps = 1e-6
    for r in range(2):
        for col in range(r, 2):
            if diag_only and r != col:
                assert G[r, col] == 0.0
                continue
            E = np.zeros((2, 2))
            E[r, col] = eps
            Jp = metric_cost_and_gradient(M + E, c, X, U, y, **kw)[0]
            Jm = metric_cost_and_gradient(M - E, c, X, U, y, **kw)[0]
            assert G[r, col] == pytest.approx((Jp - Jm) / (2 * eps), rel=1e-5, abs=1e-9)
    assert G[1, 0] == 0.0


@pytest.mark.parametrize("intercept", [True, False])
def test_kernel_weight_derivative_sums_to_the_batch_gradient(intercept):
    # the incremental rule's per-sample dJ1/dw (numba kernel, eq. D3), fed with the batch
    # traces, summed with dw/dM over the data is the finite-difference-checked gradient
    from dmp_lwppr.lwppr import _kernels as kr

    rng = np.random.default_rng(11)
    X = rng.uniform(-1, 1, (200, 2))
    U = X if intercept else rng.uniform(0.2, 1.0, (200, 2))
    y = np.sin(3 * X[:, 0]) + 0.1 * rng.standard_normal(200)
    M = np.diag([2.0, 1.5])
    c = np.array([0.2, 0.1])
    beta = np.array([0.7, -0.4])
    um = np.array([0.1, 0.0]) if intercept else None
    _, G = metric_cost_and_gradient(M, c, X, U, y, beta=beta, u_mean=um, b0=0.2)
    d = X - c
    w = np.exp(-0.5 * np.sum((d @ M.T) ** 2, axis=1))
    ut = U - (um if intercept else 0.0)
    e = y - (0.2 if intercept else 0.0) - ut @ beta
    W = w.sum()
    SS = (w[:, None] * ut**2).sum(axis=0)
    h = ut**2 @ (1 / SS) + (1 / W if intercept else 0.0)
    q = 1 / (1 - w * h)
    E, E3 = np.sum(w * e**2 * q**2), np.sum(w**2 * e**2 * q**3)
    R = (w**2 * e**2 * q**3) @ ut**2
    Gk = np.zeros((2, 2))
    for i in range(len(X)):
        g = kr.dJ1_dw(w[i], e[i], h[i], W, E, E3, R, np.ascontiguousarray(ut[i]), SS, intercept)
        a = M @ d[i]
        Gk -= g * w[i] * np.diag(a * d[i])
    np.testing.assert_allclose(Gk, G, rtol=1e-10, atol=1e-14)


def test_streaming_metric_shrinks_rf_on_curved_data_and_grows_on_linear_data():
    rng = np.random.default_rng(8)
    X = rng.uniform(-1, 1, (4000, 1))
    curved = LWPPR(init_D=5.0, w_gen=0.1, init_alpha=50.0)
    curved.partial_fit(X, np.sin(6 * X[:, 0]))
    linear = LWPPR(init_D=5.0, w_gen=0.1, init_alpha=50.0, penalty=1e-4)
    linear.partial_fit(X, 2 * X[:, 0] + 0.1 * rng.standard_normal(len(X)))
    assert np.median(curved.local_models().D[:, 0, 0]) > 1.5 * 5.0
    assert np.median(linear.local_models().D[:, 0, 0]) < 5.0


# ---------------------------------------------------------------------- files
def test_save_load_round_trip_predicts_and_trains_identically(tmp_path):
    rng = np.random.default_rng(9)
    X = rng.uniform(-1, 1, (600, 2))
    y = np.c_[np.sin(3 * X[:, 0]), X[:, 1] ** 2] + 0.05 * rng.standard_normal((600, 2))
    m = LWPPR(init_D=[30.0, 20.0], w_gen=0.3, meta=True, norm_in=[1.0, 2.0], diag_only=True)
    m.partial_fit(X[:300], y[:300])
    path = tmp_path / "model.h5"
    m.save(path)
    m2 = LWPPR.load(path)
    assert m2.get_params().keys() == m.get_params().keys()
    np.testing.assert_array_equal(m2.predict(X), m.predict(X))
    np.testing.assert_array_equal(
        m2.predict(X, return_std=True)[1], m.predict(X, return_std=True)[1]
    )
    m.partial_fit(X[300:], y[300:])
    m2.partial_fit(X[300:], y[300:])
    np.testing.assert_array_equal(m2.predict(X), m.predict(X))
    assert m2.n_receptive_fields_ == m.n_receptive_fields_
    # embedded in another file's group, split mode, batch model
    s = np.linspace(0.05, 0.9, 300)[:, None]
    v = np.sin(4 * s)
    mb = LWPPR(init_D=500.0, intercept=False).fit(s, np.cos(3 * s[:, 0]) * v[:, 0], U=v)
    with h5py.File(tmp_path / "other.h5", "w") as f:
        mb.write_group(f.create_group("joint_0"))
    with h5py.File(tmp_path / "other.h5", "r") as f:
        mb2 = LWPPR.read_group(f["joint_0"])
    np.testing.assert_array_equal(mb2.predict(s, U=v), mb.predict(s, U=v))
    # an unfitted model round-trips too
    LWPPR(init_D=3.0).save(tmp_path / "empty.h5")
    assert not LWPPR.load(tmp_path / "empty.h5").is_fitted


def test_load_errors_name_file_and_field(tmp_path):
    X, y = _sin_data(100)
    path = tmp_path / "m.h5"
    LWPPR(init_D=50.0).fit(X, y).save(path)
    with h5py.File(path, "a") as f:
        del f["output_0/CC"]
    with pytest.raises(FileFormatError, match=r"m\.h5.*output_0/CC"):
        LWPPR.load(path)
    with pytest.raises(FileFormatError, match="no such file"):
        LWPPR.load(tmp_path / "missing.h5")


# ---------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    ("name", "zero_ok"),
    [
        ("init_alpha", False),
        ("meta_rate", False),
        ("penalty", True),
        ("tol", True),
        ("init_S2", True),
        ("add_threshold", True),
        ("metric_floor", True),
        ("min_data", True),
    ],
)
def test_bad_positive_parameter_names_itself_and_its_value(name, zero_ok):
    X, y = _sin_data(20)
    what = "non-negative" if zero_ok else "positive"
    for bad in (-1.0, float("nan"), "x") if zero_ok else (0.0, -1.0, float("inf")):
        with pytest.raises(ValueError, match=rf"^{name}: must be a {what} finite number, got "):
            LWPPR(**{name: bad}).fit(X, y)
    LWPPR(**{name: 0.0 if zero_ok else 1.0}).fit(X, y)  # the boundary is accepted


def test_bad_input_errors_name_the_argument():
    X, y = _sin_data(50)
    with pytest.raises(ValueError, match="^X: cannot predict"):
        LWPPR().predict(X)
    with pytest.raises(ValueError, match="^X: expected shape"):
        LWPPR().fit(X[:, 0], y)
    with pytest.raises(ValueError, match=r"^y: expected shape \(50,\)"):
        LWPPR().fit(X, y[:-1])
    Xn = X.copy()
    Xn[3, 0] = np.nan
    with pytest.raises(ValueError, match=r"^X: non-finite value .*nan.* at index \(3, 0\)"):
        LWPPR().partial_fit(Xn, y)
    yi = y.copy()
    yi[7] = np.inf
    with pytest.raises(ValueError, match="^y: non-finite"):
        LWPPR().fit(X, yi)
    m = LWPPR(intercept=False).fit(X, y, U=X)
    with pytest.raises(ValueError, match="^U: the model is in split mode"):
        m.predict(X)
    with pytest.raises(ValueError, match="^U: expected shape"):
        m.predict(X, U=X[:10])
    with pytest.raises(ValueError, match="^X: has 2 features"):
        m.partial_fit(np.c_[X, X], y, U=X)
    m1 = LWPPR().fit(X, y)
    with pytest.raises(ValueError, match="^U: the model was trained without U"):
        m1.predict(X, U=X)
    with pytest.raises(ValueError, match="^init_D: expected a scalar"):
        LWPPR(init_D=np.ones(3)).fit(X, y)
    with pytest.raises(ValueError, match="^init_D: must be positive definite"):
        LWPPR(init_D=-1.0).fit(X, y)
    with pytest.raises(ValueError, match="^w_gen: must be in"):
        LWPPR(w_gen=2.0).fit(X, y)
    with pytest.raises(ValueError, match="^norm_in: expected 1"):
        LWPPR(norm_in=[1.0, 2.0]).fit(X, y)
    with pytest.raises(ValueError, match="^output: expected an integer"):
        m1.local_models(output=1)


@settings(max_examples=30, deadline=None)
@given(
    n=st.integers(1, 6),
    dx=st.integers(1, 3),
    extra=st.sampled_from(["X1d", "y_rows", "X_cols", "U_rows", "y3d"]),
)
def test_random_bad_shapes_raise_value_error_naming_argument(n, dx, extra):
    rng = np.random.default_rng(0)
    m = LWPPR().partial_fit(rng.standard_normal((3, dx)), rng.standard_normal(3))
    X = rng.standard_normal((n, dx))
    y = rng.standard_normal(n)
    U = None
    if extra == "X1d":
        X, name = X[:, 0], "X"
    elif extra == "y_rows":
        y, name = rng.standard_normal(n + 1), "y"
    elif extra == "X_cols":
        X, name = rng.standard_normal((n, dx + 1)), "X"
    elif extra == "U_rows":
        U, name = rng.standard_normal((n + 2, 1)), "U"
    else:
        y, name = rng.standard_normal((n, 1, 2)), "y"
    with pytest.raises(ValueError, match=f"^{name}: "):
        m.partial_fit(X, y, U=U)


def test_schema_1_file_written_before_metric_learning_rework_still_loads():
    """``tests/data/lwppr_schema1.h5`` was written by the schema-1 code (commit dd7ebf2,
    before issue 12); it must load and predict what it predicted then."""
    data = Path(__file__).parent / "data"
    ref = np.loadtxt(data / "lwppr_schema1_predictions.txt")
    m = LWPPR.load(data / "lwppr_schema1.h5")
    assert m.n_receptive_fields_ == 12
    np.testing.assert_allclose(m.predict(ref[:, :2]), ref[:, 2], rtol=0, atol=1e-12)
    # and it keeps training
    m.partial_fit(ref[:, :2], np.sin(3 * ref[:, 0]))


def test_schema_2_file_without_the_new_metric_rules_loads_with_its_old_rules(tmp_path):
    """A schema-2 file written before ``metric_floor`` and ``refused_step_keeps_rate``
    existed (no such attributes) loads with the rules it was trained with (0, False) and
    continues training exactly like a model given those values."""
    X, y = _sin_data(200, noise=0.05)
    kw = dict(n_projections=1, metric_floor=0.0, refused_step_keeps_rate=False)
    m = LWPPR(**kw)
    m.partial_fit(X, y)
    path = tmp_path / "old.h5"
    m.save(path)
    with h5py.File(path, "r+") as f:
        del f["params"].attrs["metric_floor"]
        del f["params"].attrs["refused_step_keeps_rate"]
    old = LWPPR.load(path)
    assert old.metric_floor == 0.0 and old.refused_step_keeps_rate is False
    m.partial_fit(X[::-1], y[::-1])
    old.partial_fit(X[::-1], y[::-1])
    np.testing.assert_array_equal(old.predict(X), m.predict(X))


# ---------------------------------------------------------------------- issue 12 / 15.13
@pytest.mark.parametrize("scale", [1e8, 1e-8])
def test_defaults_survive_any_input_scale(scale, tmp_path):
    """Issue 15 item 13: with default settings, inputs around 1e8 made one RF per sample
    and inputs around 1e-8 one RF for all; the default normalisation now follows the
    data's scale, so the model is the same as on unit-scale inputs."""
    rng = np.random.default_rng(3)
    X = rng.uniform(-1.0, 1.0, (600, 2))
    y = np.sin(3.0 * X[:, 0]) + X[:, 1] ** 2
    Xt = rng.uniform(-0.9, 0.9, (200, 2))
    yt = np.sin(3.0 * Xt[:, 0]) + Xt[:, 1] ** 2
    unit = LWPPR()
    scaled = LWPPR()
    for _ in range(3):
        unit.partial_fit(X, y)
        scaled.partial_fit(X * scale, y)
    assert scaled.n_receptive_fields_ < 60
    nmse = np.mean((scaled.predict(Xt * scale) - yt) ** 2) / np.var(yt)
    nmse_unit = np.mean((unit.predict(Xt) - yt) ** 2) / np.var(yt)
    assert nmse < 0.05 and nmse < 2.0 * nmse_unit + 0.01
    assert 0.5 < scaled.norm_in_[0] / scale < 2.0
    # row by row (the first call sees one row: its magnitude, rounded up to a power of 10)
    rows = LWPPR()
    for _ in range(2):
        for i in range(600):
            rows.partial_fit(X[i : i + 1] * scale, y[i : i + 1])
    assert rows.n_receptive_fields_ < 60
    assert np.mean((rows.predict(Xt * scale) - yt) ** 2) / np.var(yt) < 0.05
    # natural units keep norm_in = 1 (init_D keeps its meaning)
    np.testing.assert_array_equal(unit.norm_in_, np.ones(2))
    # the estimated scales are saved with the model
    path = tmp_path / "scaled.h5"
    scaled.save(path)
    np.testing.assert_array_equal(LWPPR.load(path).predict(Xt * scale), scaled.predict(Xt * scale))


def test_rf_growth_is_bounded_with_a_warning():
    rng = np.random.default_rng(4)
    X = rng.uniform(-1.0, 1.0, (400, 2))
    y = X[:, 0]
    m = LWPPR(init_D=1e5, max_rfs=30)
    with pytest.warns(RuntimeWarning, match="max_rfs=30"):
        m.partial_fit(X, y)
    assert m.n_receptive_fields_ == 30
    with pytest.warns(RuntimeWarning, match="max_rfs=30"):
        mb = LWPPR(init_D=1e5, max_rfs=30).fit(X, y)
    assert mb.n_receptive_fields_ == 30
    with pytest.raises(ValueError, match="max_rfs"):
        LWPPR(max_rfs=0).fit(X, y)
    with pytest.raises(ValueError, match="metric_error"):
        LWPPR(metric_error="exact").fit(X, y)


def test_too_wide_rf_shrinks_until_a_sharp_feature_is_resolved():
    """A bump of width 0.15 seen by RFs of width 0.45 (init_D = 5): the metric learning
    must narrow the RF at the bump below the bump's width and then fit its peak."""
    rng = np.random.default_rng(0)
    sig = 0.15
    X = rng.uniform(-1.0, 1.0, (400, 1))
    y = np.exp(-0.5 * (X[:, 0] / sig) ** 2) + 0.02 * rng.standard_normal(400)
    xx = np.linspace(-0.3, 0.3, 61)[:, None]
    truth = np.exp(-0.5 * (xx[:, 0] / sig) ** 2)
    models = {ud: LWPPR(init_D=5.0, update_D=ud) for ud in (True, False)}
    for _ in range(30):
        p = rng.permutation(400)
        for m in models.values():
            m.partial_fit(X[p], y[p])
    lm = models[True].local_models()
    near = np.abs(lm.centers[:, 0]) < 0.2
    assert near.any() and lm.D[near, 0, 0].max() > 1.0 / sig**2
    assert np.max(np.abs(models[True].predict(xx) - truth)) < 0.2
    # without metric learning the wide RFs cannot resolve the peak
    assert np.max(np.abs(models[False].predict(xx) - truth)) > 0.3


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_metric_shrinks_along_the_relevant_input_and_widens_along_the_irrelevant(seed):
    """Issue 12 point 6. Data seed 3 failed (median ratio 0.135) with the curvature of
    D7 before decision 5s, LWPR's curvature gives 0.006. With the defaults of decision
    5w seeds 1 / 2 / 3 gave 0.042 / 0.090 / 0.066 and the property held on 18 of data
    seeds 1-24 (the defaults before 5w: 12; ``metric_floor=0``: 23, see 5w); with those
    of 5zc 0.018 / 0.064 / 0.028, on 22 of seeds 1-24 and 19 of 25-48 (5zb: a rate cap
    in the floor's region makes it 48 of 48, at a cost elsewhere)."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, (500, 2))
    y = np.sin(3.0 * X[:, 0]) + 0.05 * rng.standard_normal(500)
    m = LWPPR(init_D=10.0)
    for _ in range(10):
        p = rng.permutation(500)
        m.partial_fit(X[p], y[p])
    D = m.local_models().D
    assert np.median(D[:, 0, 0]) > 10.0  # shrank along x1
    assert np.median(D[:, 1, 1]) < 0.1 * np.median(D[:, 0, 0])


def test_metric_floor_lets_a_collapsed_metric_entry_recover():
    """An RF started infinitely wide along the relevant input x2 (D_22 = 1e-6): the
    gradient in M_22 vanishes with M_22, so without the floor (eq. D8) the entry stays
    collapsed; with it the RFs shrink along x2 until they resolve the exp(-20 x2^2)
    ridge (width 0.16, D ~ 40)."""
    rng = np.random.default_rng(0)
    X = rng.uniform(-1.0, 1.0, (400, 2))
    y = np.exp(-20.0 * X[:, 1] ** 2) + 0.05 * rng.standard_normal(400)
    models = {f: LWPPR(init_D=[25.0, 1e-6], metric_floor=f) for f in (0.0, 0.5)}
    for _ in range(15):
        p = rng.permutation(400)
        for m in models.values():
            m.partial_fit(X[p], y[p])
    d22 = {f: np.median(m.local_models().D[:, 1, 1]) for f, m in models.items()}
    assert d22[0.0] < 1e-3
    assert d22[0.5] > 10.0
    with pytest.raises(ValueError, match="metric_floor"):
        LWPPR(metric_floor=1.5).fit(X, y)


def test_step_safeguard_under_meta_learning_skips_the_step_without_lowering_the_log_rate():
    """A metric step that would grow the RF by more than a tenth of max M is not taken and
    halves that step's rate, but with meta learning (as in LWPR 1.2.6, where alpha =
    exp(b) at the next update) the log-rate b keeps its value: before, the halving was
    written into b and repeated refusals froze the RF's metric for good."""
    import math

    from dmp_lwppr.lwppr import _kernels as kr

    X, y = _sin_data(300)
    for keep in (True, False):
        m = LWPPR(init_D=1.0, w_gen=0.01, refused_step_keeps_rate=keep).fit(X, y)
        m.partial_fit(X, y)
        rs = m._sets[0]
        rs.MM[0, kr.MM_LOGA, 0, 0] = 10.0
        rs.MM[0, kr.MM_ALPHA, 0, 0] = math.exp(10.0)
        rs.MM[0, kr.MM_H, 0, 0] = 0.0
        M0 = rs.MM[0, kr.MM_M, 0, 0]
        x = rs.C[0, 0] + 0.5 / M0  # a sample with zero error away from the centre: grow
        args = (rs.C, rs.MM, rs.V, rs.S, m._P, 0.0)
        kr._update_metric(0, x, math.exp(-0.125), 0.0, 0.0, np.zeros(1), True, 1.0, *args)
        assert rs.MM[0, kr.MM_M, 0, 0] == M0  # refused
        assert rs.MM[0, kr.MM_ALPHA, 0, 0] == pytest.approx(0.5 * math.exp(10.0))
        expected = 10.0 if keep else 10.0 - math.log(2.0)
        assert rs.MM[0, kr.MM_LOGA, 0, 0] == pytest.approx(expected)


def test_batch_fit_learns_the_metric_from_too_small_rfs():
    """fit_metric_passes: the batch cost (D1) is lowered RF by RF; from RFs far too small
    (init_D 500 on the 2-D cross) they grow and the fit improves."""
    rng = np.random.default_rng(2)
    X = rng.uniform(-1.0, 1.0, (500, 2))
    f = lambda Z: np.maximum(np.exp(-10 * Z[:, 0] ** 2), np.exp(-50 * Z[:, 1] ** 2))  # noqa: E731
    y = f(X) + 0.1 * rng.standard_normal(500)
    Xt = rng.uniform(-1.0, 1.0, (400, 2))
    plain = LWPPR(init_D=500.0).fit(X, y)
    learned = LWPPR(init_D=500.0, fit_metric_passes=10).fit(X, y)
    assert np.median(learned.local_models().D[:, 0, 0]) < 0.5 * 500.0
    nm = [np.mean((m.predict(Xt) - f(Xt)) ** 2) for m in (plain, learned)]
    assert nm[1] < 0.7 * nm[0]
    # update_D=False keeps init_D whatever the passes
    fixed = LWPPR(init_D=500.0, fit_metric_passes=10, update_D=False).fit(X, y)
    np.testing.assert_array_equal(fixed.local_models().D, plain.local_models().D)
    with pytest.raises(ValueError, match="fit_metric_passes"):
        LWPPR(fit_metric_passes=-1).fit(X, y)
    with pytest.raises(ValueError, match="metric_lambda"):
        LWPPR(metric_lambda=0.0).fit(X, y)


def test_pls_projections_full_rank_is_least_squares_and_few_resist_noise_inputs():
    """n_projections: PLS on the RF's moments. With r >= d_u it is weighted least squares
    (batch and streaming, the Krylov space is the whole input space); with r = 1 on 2
    relevant + 18 noise inputs it generalises better than the full regression."""
    rng = np.random.default_rng(1)
    n, d = 300, 3
    X = rng.standard_normal((n, d))
    X[:, 1] += 0.6 * X[:, 0]
    y = X @ np.array([1.5, -2.0, 0.7]) + 0.3 + 0.1 * rng.standard_normal(n)
    kw = dict(init_D=1e-8, w_gen=0.5, init_S2=0.0, update_D=False)
    streaming = LWPPR(n_projections=5, init_lambda=1.0, final_lambda=1.0, **kw)
    for m in (LWPPR(n_projections=3, **kw).fit(X, y), streaming.partial_fit(X, y)):
        lm = m.local_models()
        w = np.exp(-0.5 * 1e-8 * np.sum((X - lm.centers[0]) ** 2, axis=1))
        um = w @ X / w.sum()
        Aw = np.c_[X - um, np.ones(n)] * np.sqrt(w)[:, None]
        solw = np.linalg.lstsq(Aw, y * np.sqrt(w), rcond=None)[0]
        np.testing.assert_allclose(lm.beta[0], solw[:d], rtol=0, atol=1e-8)
    # PLS1 with one direction is the regression on b = sum w ut yt (plain PLS, PLS2 off)
    m1 = LWPPR(n_projections=1, add_threshold=0.0, pls_shrink=0.0, **kw).fit(X, y)
    b1 = m1.local_models().beta[0]
    Xc = X - X.mean(axis=0)
    bvec = Xc.T @ (y - y.mean())
    t = Xc @ bvec
    np.testing.assert_allclose(b1, bvec * (t @ (y - y.mean())) / (t @ t), rtol=1e-6)
    # noise inputs: 2 relevant + 18 irrelevant, 60 samples, three data sets
    mse = np.zeros(2)
    for seed in (10, 11, 12):
        rng = np.random.default_rng(seed)
        n = 60
        X = np.c_[rng.uniform(-0.1, 0.1, (n, 2)), rng.normal(0, 0.05, (n, 18))]
        y = 2 * X[:, 0] - X[:, 1] + 0.1 * rng.standard_normal(n)
        Xq = np.c_[rng.uniform(-0.1, 0.1, (500, 2)), rng.normal(0, 0.05, (500, 18))]
        yq = 2 * Xq[:, 0] - Xq[:, 1]
        for i, r in enumerate((0, 2)):
            m = LWPPR(n_projections=r, add_threshold=0.0, init_D=1e-6, w_gen=0.1).fit(X, y)
            mse[i] += np.mean((m.predict(Xq) - yq) ** 2)
    assert mse[1] < 0.75 * mse[0]  # measured 0.0106 against 0.0178
    with pytest.raises(ValueError, match="n_projections"):
        LWPPR(n_projections=99).fit(X, y)


def test_projections_are_added_while_they_halve_the_error():
    """add_threshold (LWPR's rule): starting from one projection on a 4-D linear map of
    inputs of unequal spread, the RF adds projections until it is least squares (batch and
    streaming); with add_threshold=0 it keeps one."""
    from dmp_lwppr.lwppr import _kernels as kr

    rng = np.random.default_rng(6)
    X = rng.standard_normal((2000, 4)) * [1.0, 0.5, 0.25, 0.125]  # one PLS direction is not LS
    y = X @ np.array([1.0, -0.8, 0.6, 0.4]) + 0.01 * rng.standard_normal(2000)
    kw = dict(init_D=1e-8, w_gen=0.5, update_D=False, n_projections=1)
    for m in (LWPPR(**kw).fit(X, y), LWPPR(**kw).partial_fit(X, y)):
        assert m._sets[0].S[0, kr.S_NPROJ] == 4
        np.testing.assert_allclose(m.local_models().beta[0], [1.0, -0.8, 0.6, 0.4], atol=0.02)
    fixed = LWPPR(add_threshold=0.0, **kw).fit(X, y)
    b = fixed.local_models().beta[0]
    assert np.max(np.abs(b - [1.0, -0.8, 0.6, 0.4])) > 0.1


def test_a_held_input_beside_ordinary_ones_keeps_the_unit_scale():
    """A column that is ~0 in the first call (a joint held still: 1e-17) beside ordinary
    columns is no evidence of tiny units; taking 1e-17 as its scale made every later
    sample a receptive field of its own and the model predicted nothing."""
    rng = np.random.default_rng(5)
    X = rng.uniform(-1.0, 1.0, (800, 2))
    y = np.sin(3.0 * X[:, 0]) + X[:, 1] ** 2
    first = np.array([[0.3, 1e-17]])
    m = LWPPR()
    m.partial_fit(first, np.array([np.sin(0.9)]))
    np.testing.assert_array_equal(m.norm_in_, np.ones(2))
    for _ in range(2):
        for i in range(800):
            m.partial_fit(X[i : i + 1], y[i : i + 1])
    assert m.n_receptive_fields_ < 60
    Xt = rng.uniform(-0.9, 0.9, (200, 2))
    yt = np.sin(3.0 * Xt[:, 0]) + Xt[:, 1] ** 2
    assert np.mean((m.predict(Xt) - yt) ** 2) / np.var(yt) < 0.1


# ---------------------------------------------------------------------- issue 12 / 5n
def _cross_stream(metric_error, init_D, epochs=20, **kw):
    """The 2-D cross of ``benchmarks/lwppr.py`` (seed 0): nMSE on its 41 x 41 grid, without
    RF splitting (decision 5v), so that the metric rule alone is measured."""
    rng = np.random.default_rng(0)
    X = rng.uniform(-1.0, 1.0, (500, 2))

    def cross(A):
        a, b = A[:, 0], A[:, 1]
        return np.maximum.reduce(
            [np.exp(-10 * a**2), np.exp(-50 * b**2), 1.25 * np.exp(-5 * (a**2 + b**2))]
        )

    y = cross(X) + rng.normal(0.0, 0.1, 500)
    order = np.random.default_rng(1000)
    m = LWPPR(metric_error=metric_error, init_D=init_D, **{"split_ratio": 0.0, **kw})
    for _ in range(epochs):
        for i in order.permutation(500):
            m.partial_fit(X[i : i + 1], y[i : i + 1])
    g = np.linspace(-1.0, 1.0, 41)
    Xt = np.array([[a, b] for a in g for b in g])
    yt = cross(Xt)
    return float(np.mean((m.predict(Xt) - yt) ** 2) / np.var(yt)), m


def test_cooperative_metric_rule_lets_too_wide_rfs_leave_the_diluted_minimum():
    """Decision 5n: from too-wide RFs (init_D 5) on the cross, the RF on the sharp ridge
    widens into the flat regions under D7 alone (its own mean error falls by dilution);
    with the cooperative term of D9 it shrinks where its neighbours predict better.
    Measured with the defaults of that decision (long memory from the start, metric from
    n_data (1 - lambda) > 0.1): with those of decision 5w (short early memory) D7 alone
    reaches 0.046 here, the dilution no longer trapping the ridge RF. Plain PLS (the local
    model of 5n; decision 5za's significance-shrunk direction changes the local fits)."""
    rule = {**DEFAULTS_BEFORE_5W, "pls_shrink": 0.0}
    coop, m = _cross_stream("cooperative", 5.0, **rule)
    alone, _ = _cross_stream("prequential", 5.0, **rule)
    assert m.metric_error == "cooperative"
    assert alone > 0.2
    assert coop < 0.1


def test_cooperative_rule_touches_only_the_metric():
    """Without metric learning (``update_D=False``) the cooperative and the prequential
    rules train the same model: the ensemble error enters only the metric step."""
    X, y = _sin_data(300, noise=0.05)
    a = LWPPR(metric_error="cooperative", update_D=False).partial_fit(X, y)
    b = LWPPR(metric_error="prequential", update_D=False).partial_fit(X, y)
    np.testing.assert_array_equal(a.predict(X), b.predict(X))


def test_full_metric_activations_four_at_a_time_equal_the_one_rf_form():
    """The streaming kernel's activations with full metrics (``_quad_full_all``, four RFs
    per pass) are bit-identical to the one-RF form and equal ``|M (x - c)|^2``, for a
    count of RFs that is not a multiple of four."""
    from dmp_lwppr.lwppr import _kernels as kr
    from dmp_lwppr.lwppr._kernels_metric import _quad_full_all

    rng = np.random.default_rng(3)
    K, d = 7, 5
    X = rng.normal(size=(4, d))
    C = rng.normal(size=(K + 2, 2, d))
    MM = np.zeros((K + 2, 4, d, d))
    MM[:, 0] = np.triu(rng.normal(size=(K + 2, d, d)))
    qv = np.full(K + 2, -1.0)
    for i in range(X.shape[0]):
        _quad_full_all(X, i, C, MM, K, qv)
        one = np.array([kr.quad_full(X, i, C, MM, k) for k in range(K)])
        np.testing.assert_array_equal(qv[:K], one)
        a = np.einsum("krj,kj->kr", MM[:K, 0], X[i] - C[:K, 0])
        np.testing.assert_allclose(qv[:K], np.sum(a * a, axis=1), rtol=1e-12)
        assert np.all(qv[K:] == -1.0)  # RFs beyond K untouched


def test_schema_2_file_written_before_the_cooperative_default_still_loads():
    """``tests/data/lwppr_schema2.h5`` was written by the code before decision 5n (commit
    c986387, default ``metric_error="prequential"``); it must load with that rule and
    predict what it predicted then."""
    data = Path(__file__).parent / "data"
    ref = np.loadtxt(data / "lwppr_schema2_predictions.txt")
    m = LWPPR.load(data / "lwppr_schema2.h5")
    assert m.metric_error == "prequential" and m.n_receptive_fields_ == 19
    np.testing.assert_allclose(m.predict(ref[:, :2]), ref[:, 2], rtol=0, atol=1e-12)
    m.partial_fit(ref[:, :2], np.sin(3 * ref[:, 0]))


# ---------------------------------------------------------------------- shared moments
def _three_outputs(n=600, seed=7):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, (n, 3))
    Y = np.c_[np.sin(3.0 * X[:, 0]), X[:, 1] * X[:, 2], np.cos(2.0 * X[:, 2]) + X[:, 0]]
    return X, Y


@pytest.mark.parametrize("update_D", [False, True])
def test_multi_output_streaming_equals_one_model_per_output(update_D):
    """With a fixed metric the outputs share one copy of the RF centres, metrics and
    moments (updated once per sample); with metric learning each output has its own.
    Either way each output's model is bit for bit the one-output model of that output,
    through several growths of the arrays, one row per call and many rows per call."""
    X, Y = _three_outputs()
    kw = {"init_D": 9.0, "w_gen": 0.3, "update_D": update_D, "norm_in": 1.0, "norm_out": 1.0}
    multi = LWPPR(**kw)
    for i in range(300):
        multi.partial_fit(X[i : i + 1], Y[i : i + 1])
    multi.partial_fit(X[300:], Y[300:])
    sets = multi._sets
    shares = [rs.CC is sets[0].CC and rs.MM is sets[0].MM for rs in sets[1:]]
    assert all(shares) == (not update_D) and any(shares) == (not update_D)
    assert sets[0].C.shape[0] > 8  # the arrays grew
    Xq = np.random.default_rng(8).uniform(-1.0, 1.0, (50, 3))
    mean, std = multi.predict(Xq, return_std=True)  # first after training: from the RFs
    assert multi._pcache is None
    for o in range(Y.shape[1]):
        single = LWPPR(**kw)
        for i in range(300):
            single.partial_fit(X[i : i + 1], Y[i : i + 1, o])
        single.partial_fit(X[300:], Y[300:, o])
        K = single._sets[0].K
        assert multi._sets[o].K == K > 1
        for name in ("C", "MM", "V", "S", "CC"):
            np.testing.assert_array_equal(getattr(multi._sets[o], name)[:K],
                                          getattr(single._sets[0], name)[:K])  # fmt: skip
        mean_o, std_o = single.predict(Xq, return_std=True)
        np.testing.assert_array_equal(mean[:, o], mean_o)
        np.testing.assert_array_equal(std[:, o], std_o)
        np.testing.assert_array_equal(multi.predict(Xq)[:, o], single.predict(Xq))


def test_shared_moments_survive_save_and_load(tmp_path):
    """A model with shared moments saves and loads to the same predictions, and the
    loaded (unshared) model trains on exactly as the shared one does."""
    X, Y = _three_outputs(400)
    m = LWPPR(init_D=9.0, w_gen=0.3, update_D=False, norm_in=1.0, norm_out=1.0)
    m.partial_fit(X[:200], Y[:200])
    m.save(tmp_path / "m.h5")
    back = LWPPR.load(tmp_path / "m.h5")
    np.testing.assert_array_equal(back.predict(X[200:]), m.predict(X[200:]))
    m.partial_fit(X[200:], Y[200:])
    back.partial_fit(X[200:], Y[200:])
    np.testing.assert_array_equal(back.predict(X[:50]), m.predict(X[:50]))


def test_metric_start_delays_the_metric_until_that_fraction_of_the_memory():
    """Decision 5w: an RF's metric learns once ``n_data (1 - init_lambda) >
    metric_start``. One RF covering the data (w ~ 1), ``init_lambda`` 0.99: after 30
    updates ``n_data = (1 - 0.99^30) / 0.01 = 26``, past LWPR's 0.1 (10) but not the
    default 0.5 (50); after 120 updates (70) past both."""
    rng = np.random.default_rng(0)
    X = rng.uniform(-1.0, 1.0, (120, 1))
    y = np.sin(3.0 * X[:, 0]) + 0.05 * rng.standard_normal(120)
    moved = {}
    for start in (0.1, 0.5):
        m = LWPPR(init_D=1e-2, init_lambda=0.99, tau_lambda=1.0, metric_start=start)
        D0 = np.sqrt(1e-2) ** 2  # M0^2 (M0 the Cholesky factor), not exactly 1e-2
        m.partial_fit(X[:30], y[:30])
        assert m.n_receptive_fields_ == 1
        early = m.local_models().D[0, 0, 0]
        m.partial_fit(X[30:], y[30:])
        moved[start] = (early != D0, m.local_models().D[0, 0, 0] != D0)
    assert moved[0.1] == (True, True)
    assert moved[0.5] == (False, True)
    assert LWPPR().metric_start == 0.5
    for bad in (0.0, 1.0):
        with pytest.raises(ValueError, match="metric_start"):
            LWPPR(metric_start=bad).fit(X, y)


def test_file_written_before_metric_start_keeps_its_training_rule(tmp_path):
    """A file without ``metric_start`` (``tests/data/lwppr_schema2.h5``) loads with LWPR's
    0.1 and the forgetting factors it stored (0.999), not today's defaults; a file
    written now keeps its ``metric_start``."""
    data = Path(__file__).parent / "data"
    m = LWPPR.load(data / "lwppr_schema2.h5")
    assert m.metric_start == 0.1 and m.init_lambda == 0.999 and m.w_gen == 0.1
    rng = np.random.default_rng(1)
    X = rng.uniform(-1.0, 1.0, (200, 2))
    new = LWPPR(metric_start=0.3).partial_fit(X, X[:, 0] ** 2)
    new.save(tmp_path / "m.h5")
    back = LWPPR.load(tmp_path / "m.h5")
    assert back.metric_start == 0.3 and back.init_lambda == 0.99
    np.testing.assert_array_equal(back.predict(X), new.predict(X))
