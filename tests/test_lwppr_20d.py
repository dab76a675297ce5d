"""LWPPR in many dimensions with few samples per RF (docs/decisions.md, LWPPR 5za).

The significance-shrunk first PLS direction (``pls_shrink``, eq. PLS2 of
``dmp_lwppr/lwppr/_kernels_local.py``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dmp_lwppr import LWPPR


def _one_rf(**kw) -> dict:
    """One RF that weights every sample ~1 (tiny fixed metric), streaming with no
    forgetting, so that its moments are the plain centred sums of the data."""
    return dict(
        init_D=1e-10,
        w_gen=0.5,
        init_S2=0.0,
        update_D=False,
        init_lambda=1.0,
        final_lambda=1.0,
        add_threshold=0.0,
        **kw,
    )


def test_shrunk_first_direction_is_pls_on_the_significance_weighted_b():
    """With one projection the slopes are the regression on ``Q ut``, ``Q`` the unit
    vector along ``b_m t_m^2 / (t_m^2 + kappa)``, ``t_m^2 = W b_m^2 / (C_mm syy)``
    (PLS2), computed here from the data; kappa 0 is plain PLS1 (along ``b``)."""
    rng = np.random.default_rng(4)
    n, d = 200, 6
    X = rng.standard_normal((n, d))
    y = X @ np.array([1.0, -0.5, 0.0, 0.0, 0.2, 0.0]) + 0.3 * rng.standard_normal(n)
    Xc = X - X.mean(axis=0)
    yc = y - y.mean()
    b = Xc.T @ yc
    C = Xc.T @ Xc
    for kappa in (0.0, 8.0, 50.0):
        m = LWPPR(n_projections=1, pls_shrink=kappa, **_one_rf()).partial_fit(X, y)
        t2 = n * b**2 / (np.diag(C) * (yc @ yc))
        q = b * t2 / (t2 + kappa)
        q /= np.linalg.norm(q)
        beta = q * (q @ b) / (q @ C @ q)
        assert m.n_receptive_fields_ == 1
        np.testing.assert_allclose(m.local_models().beta[0], beta, rtol=1e-7, atol=1e-12)
    # the shrink turns the direction towards the inputs that explain y
    plain = LWPPR(n_projections=1, pls_shrink=0.0, **_one_rf()).partial_fit(X, y)
    shrunk = LWPPR(n_projections=1, pls_shrink=50.0, **_one_rf()).partial_fit(X, y)
    off = [2, 3, 5]
    assert (
        np.abs(shrunk.local_models().beta[0][off]).sum()
        < 0.5 * np.abs(plain.local_models().beta[0][off]).sum()
    )


def test_shrunk_direction_generalises_better_with_few_samples_and_many_noise_inputs():
    """1 relevant and 19 irrelevant inputs (the benchmark's N(0, 0.05^2)), 60 samples
    repeated over 5 epochs, one RF with one projection: the plain PLS direction ``b``
    takes up the irrelevant inputs' chance correlations with ``y``; shrunk (kappa 8)
    much less. Mean test error over four data sets (measured 0.00032 against 0.00053)."""
    mse = np.zeros(2)
    for seed in range(4):
        rng = np.random.default_rng(20 + seed)
        n = 60
        X = np.c_[rng.uniform(-0.3, 0.3, (n, 1)), rng.normal(0, 0.05, (n, 19))]
        y = 2 * X[:, 0] + 0.1 * rng.standard_normal(n)
        Xq = np.c_[rng.uniform(-0.3, 0.3, (2000, 1)), rng.normal(0, 0.05, (2000, 19))]
        yq = 2 * Xq[:, 0]
        for i, kappa in enumerate((0.0, 8.0)):
            m = LWPPR(n_projections=1, pls_shrink=kappa, **_one_rf())
            for _ in range(5):
                m.partial_fit(X, y)
            mse[i] += np.mean((m.predict(Xq) - yq) ** 2) / 4
    assert mse[1] < 0.8 * mse[0], mse


def test_files_without_pls_shrink_keep_plain_pls_and_bad_values_fail():
    """A schema-2 file written before 5za loads with plain PLS; a negative value is
    refused by name."""
    m = LWPPR.load(Path(__file__).parent / "data" / "lwppr_schema2.h5")
    assert m.pls_shrink == 0.0
    assert LWPPR().pls_shrink == 8.0
    with pytest.raises(ValueError, match="pls_shrink"):
        LWPPR(pls_shrink=-1.0).partial_fit(np.zeros((1, 1)), np.zeros(1))
