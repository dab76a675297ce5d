"""Tests of LWPPR's ``slope_interval`` (PLS slopes refreshed lazily, docs/decisions.md 16c).

The moments of an RF (``W``, means, ``C``, ``b``, ``syy``) do not depend on its slopes, so
with a fixed number of projections (``add_threshold=0``) the slopes recomputed at a
refresh are the same bits as those of a model that recomputes them at every update.
"""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from dmp_lwppr import LWPPR
from dmp_lwppr.lwppr import _kernels as kr


def _data(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, (n, 4))
    Y = np.stack([np.sin(2.0 * X[:, 0]) + X[:, 1] * X[:, 2], np.cos(X[:, 3]) * X[:, 1]], 1)
    return X, Y + 0.01 * rng.standard_normal(Y.shape)


def _one_rf(k: int) -> LWPPR:
    """One wide RF (every sample in it), two fixed projections, no intercept drift."""
    return LWPPR(
        init_D=1e-4, w_gen=1e-6, w_cutoff=1e-7, update_D=False, n_projections=2,
        add_threshold=0.0, slope_interval=k,
    )  # fmt: skip


@pytest.mark.parametrize("k", [3, 8])
def test_slopes_at_a_refresh_are_the_bits_of_every_update_and_kept_in_between(k):
    X, Y = _data(200)
    y = Y[:, 0]
    ref, lazy = _one_rf(1), _one_rf(k)
    md = None
    for i in range(len(y)):
        young = i > 0 and lazy._sets[0].S[0, kr.S_NDATA] <= lazy._P[kr.P_MIN_DATA]
        ref.partial_fit(X[i : i + 1], y[i : i + 1])
        lazy.partial_fit(X[i : i + 1], y[i : i + 1])
        a, b = ref._sets[0], lazy._sets[0]
        assert a.K == b.K == 1
        md = ref._P[kr.P_MIN_DATA]
        # the moments never depend on the slopes
        np.testing.assert_array_equal(a.CC[0], b.CC[0])
        np.testing.assert_array_equal(a.V[0, kr.V_B], b.V[0, kr.V_B])
        np.testing.assert_array_equal(a.V[0, kr.V_SSE], b.V[0, kr.V_SSE])
        if i % k == 0 or young:  # i: n_seen before this update
            np.testing.assert_array_equal(a.V[0, kr.V_BETA], b.V[0, kr.V_BETA])
            kept = b.V[0, kr.V_BETA].copy()
        else:
            np.testing.assert_array_equal(b.V[0, kr.V_BETA], kept)
            assert not np.array_equal(a.V[0, kr.V_BETA], b.V[0, kr.V_BETA])
    assert md is not None and md < 150  # the loop reached the lazy regime


def test_interval_one_is_the_default_and_k_stays_close_on_shared_outputs():
    """Two outputs sharing their RFs (fixed metric, no pruning: the 3.1 learner's path);
    ``slope_interval=1`` is the same bits as the default, 4 and 16 predict within a small
    fraction of the outputs' spread."""
    X, Y = _data(3000, seed=1)
    Xt, Yt = _data(400, seed=2)
    kw = dict(init_D=4.0, update_D=False, w_prune=1.0, w_gen=0.1)
    default = LWPPR(**kw).partial_fit(X, Y).predict(Xt)
    one = LWPPR(**kw, slope_interval=1).partial_fit(X, Y).predict(Xt)
    np.testing.assert_array_equal(one, default)
    err_one = np.sqrt(np.mean((one - Yt) ** 2, axis=0))
    for k in (4, 16):
        lazy = LWPPR(**kw, slope_interval=k).partial_fit(X, Y).predict(Xt)
        assert not np.array_equal(lazy, one)
        gap = np.sqrt(np.mean((lazy - one) ** 2, axis=0))
        assert np.all(gap < 0.05 * Yt.std(axis=0)), (k, gap)
        err = np.sqrt(np.mean((lazy - Yt) ** 2, axis=0))
        assert np.all(err < 1.2 * err_one + 0.01), (k, err, err_one)


@pytest.mark.parametrize("bad", [0, -2, 1.5, "4"])
def test_bad_slope_interval_is_named(bad):
    X, Y = _data(20)
    with pytest.raises(ValueError, match="slope_interval"):
        LWPPR(slope_interval=bad).partial_fit(X, Y[:, 0])


def test_file_without_slope_interval_loads_with_every_update(tmp_path):
    X, Y = _data(300)
    lazy = LWPPR(update_D=False, slope_interval=5).partial_fit(X, Y[:, 0])
    lazy.save(tmp_path / "lazy.h5")
    assert LWPPR.load(tmp_path / "lazy.h5").slope_interval == 5
    m = LWPPR(update_D=False).partial_fit(X, Y[:, 0])
    path = tmp_path / "m.h5"
    m.save(path)
    with h5py.File(path, "r+") as f:
        del f["params"].attrs["slope_interval"]
    old = LWPPR.load(path)
    assert old.slope_interval == 1
    m.partial_fit(X[::-1], Y[::-1, 0])
    old.partial_fit(X[::-1], Y[::-1, 0])
    np.testing.assert_array_equal(old.predict(X), m.predict(X))
