"""The forcing term's RF width by the leave-out error of its blend (``rf_width="loo"``).

``dmp_lwppr.primitive.width``; measurements in ``docs/decisions.md`` (Movement primitive,
decision 21).
"""

from __future__ import annotations

import math

import h5py
import numpy as np
import pytest

from dmp_lwppr import Primitive
from dmp_lwppr.experiments import synthetic
from dmp_lwppr.lwppr.regressor import LWPPR
from dmp_lwppr.primitive import width
from dmp_lwppr.primitive.learning import reproduction_errors


def _brute_force(x, u, y, centers, D, ridge, w_cutoff, half):
    """The blend's residual at each sample, every RF refitted without the block around it."""
    n = x.shape[0]
    W = np.exp(-0.5 * D[:, None] * (x[None, :] - centers[:, None]) ** 2)
    W = np.where(W > w_cutoff, W, 0.0)
    out = np.empty(n)
    for i in range(n):
        keep = np.abs(np.arange(n) - i) > half
        beta = (W[:, keep] @ (u[keep] * y[keep])) / (W[:, keep] @ (u[keep] ** 2) + ridge)
        out[i] = np.sum(W[:, i] * (y[i] - beta * u[i])) / np.sum(W[:, i])
    return out


@pytest.mark.parametrize("half", [0, 1, 3])
def test_leave_out_residuals_equal_a_brute_force_refit(half):
    rng = np.random.default_rng(half)
    n = 60
    x = np.sort(rng.uniform(0.0, 1.0, n))
    u = rng.normal(size=n)
    y = np.sin(6.0 * x) * u + 0.1 * rng.normal(size=n)
    centers, D = np.array([0.1, 0.4, 0.7, 0.95]), np.array([30.0, 50.0, 20.0, 80.0])
    got = width.combined_loo_residuals(x, u, y, centers, D, 1e-3, 1e-3, half)
    want = _brute_force(x, u, y, centers, D, 1e-3, 1e-3, half)
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-12)
    # the leave-out residuals are larger than the in-sample ones (a real penalty)
    W = np.exp(-0.5 * D[:, None] * (x[None, :] - centers[:, None]) ** 2)
    W = np.where(W > 1e-3, W, 0.0)
    beta = (W @ (u * y)) / (W @ (u * u) + 1e-3)
    fitted = np.sum(W * (y[None, :] - beta[:, None] * u[None, :]), axis=0) / W.sum(axis=0)
    assert np.sum(got**2) > 1.05 * np.sum(fitted**2)


def test_press_uses_the_fitted_regressors_own_local_models():
    # _press rebuilds each RF's slope from its centre and metric: it must be the slope the
    # LWPPR batch fit (EM to convergence on the same weighted moments) found, so that the
    # brute-force identity above holds for the regressor the primitive keeps
    rng = np.random.default_rng(1)
    x = np.linspace(0.0, 1.0, 400)[:, None]
    v = (np.sin(3.0 * x[:, 0]) + 1.5)[:, None]
    f = np.sin(8.0 * x[:, 0]) * v[:, 0] + 0.01 * rng.normal(size=400)
    reg = LWPPR(init_D=400.0, w_gen=0.05, w_cutoff=1e-5, init_S2=1e-6, intercept=False)
    reg.fit(x, f, U=v)
    lm = reg.local_models()
    nu, no = float(reg.norm_u_[0]), float(reg.norm_out_[0])
    want = _brute_force(x[:, 0], v[:, 0] / nu, f / no, lm.centers[:, 0], lm.D[:, 0, 0],
                        1e-6, lm.w_cutoff, 0)  # fmt: skip
    assert width._press(reg, x[:, 0], v[:, 0], f) == pytest.approx(np.sum(want**2), rel=1e-6)


@pytest.fixture(scope="module")
def demo():
    t, Y, clean, names = synthetic.make_submovement_demo(250.0, seed=0, n_joints=3)
    return t, Y, clean, names


def _width_and_error(demo, **params):
    t, Y, clean, names = demo
    prim = Primitive.fit(t, Y, names, **params)
    return np.array([r.init_D for r in prim.regressors]), reproduction_errors(prim, t, clean)[1]


def test_loo_width_does_not_depend_on_the_start(demo):
    # a hand-set init_D 10x too wide (2000) reproduces badly; the leave-out width from it
    # and from 10x too narrow (200000) lands on about the same metric, as good as 20000
    _, err_wide = _width_and_error(demo, regressor={"init_D": 2000.0})
    _, err_ref = _width_and_error(demo)
    d_lo, err_lo = _width_and_error(demo, rf_width="loo", regressor={"init_D": 2000.0})
    d_hi, err_hi = _width_and_error(demo, rf_width="loo", regressor={"init_D": 200000.0})
    assert np.all(np.abs(np.log(d_hi / d_lo)) < math.log(4.0)), (d_lo, d_hi)
    assert err_lo.max() < 0.4 * err_wide.max()
    assert max(err_lo.max(), err_hi.max()) < 2.0 * err_ref.max()


def test_loo_primitive_round_trips_and_old_files_read_fixed(demo, tmp_path):
    t, Y, _, names = demo
    prim = Primitive.fit(t, Y, names, rf_width="loo")
    assert prim.params["rf_width"] == "loo"
    path = tmp_path / "loo.h5"
    prim.save(path)
    back = Primitive.load(path)
    assert back.params["rf_width"] == "loo"
    np.testing.assert_array_equal(back.rollout().y, prim.rollout().y)
    with h5py.File(path, "a") as f:
        del f["constants"].attrs["rf_width"]  # a file written before the option
    assert Primitive.load(path).params["rf_width"] == "fixed"
    with pytest.raises(ValueError, match="rf_width: expected one of"):
        Primitive.fit(t, Y, names, rf_width="gcv")
