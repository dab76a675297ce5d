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
from dmp_lwppr.primitive._kernels_width import allocate_centres, block_press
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


def _data(n, decreasing, seed):
    rng = np.random.default_rng(seed)
    x = np.linspace(0.0, 1.0, n) ** 1.3  # monotone, unevenly spaced, as W(u(s)) is
    x = x[::-1].copy() if decreasing else x
    v = (np.sin(3.0 * x) + 1.5)[:, None] * 0.7
    f = np.sin(8.0 * x) * v[:, 0] * 40.0 + 0.05 * rng.normal(size=n)
    return x[:, None], v, f


_PARAMS = {"w_gen": 0.05, "w_cutoff": 1e-5, "init_S2": 1e-6, "intercept": False}


@pytest.mark.parametrize("init_d", [50.0, 400.0, 5000.0])
@pytest.mark.parametrize("half", [0, 1, 3])
@pytest.mark.parametrize("decreasing", [False, True])
def test_block_press_equals_a_brute_force_refit_of_the_regressors_rfs(init_d, half, decreasing):
    # the kernel allocates the RFs itself: its PRESS must be that of the RFs LWPPR.fit
    # allocates (centres and metric from the fitted model), each refitted without the block
    x, v, f = _data(300, decreasing, seed=half)
    reg = LWPPR(init_D=init_d, **_PARAMS).fit(x, f, U=v)
    lm = reg.local_models()
    u, y = v[:, 0] / reg.norm_u_[0], f / reg.norm_out_[0]
    want = _brute_force(x[:, 0], u, y, lm.centers[:, 0], lm.D[:, 0, 0], 1e-6, 1e-5, half)
    got = block_press(x[:, 0], u, y, math.sqrt(init_d), -2 * math.log(0.05),
                      -2 * math.log(1e-5), 1e-6, half)  # fmt: skip
    assert got == pytest.approx(np.sum(want**2), rel=1e-9)
    assert allocate_centres(x[:, 0], math.sqrt(init_d), -2 * math.log(0.05)).shape[0] == len(
        lm.centers
    )


def test_the_local_fits_of_the_formula_are_the_regressors():
    # the formula's slopes beta_k = sum w u y / (sum w u^2 + S2) blended by eq. 8 give the
    # fitted LWPPR's own prediction, so the PRESS above is that of the model the joint keeps
    x, v, f = _data(300, False, seed=0)
    reg = LWPPR(init_D=400.0, **_PARAMS).fit(x, f, U=v)
    lm = reg.local_models()
    u, y = v[:, 0] / reg.norm_u_[0], f / reg.norm_out_[0]
    W = np.exp(-0.5 * lm.D[:, 0, 0][:, None] * (x[:, 0][None, :] - lm.centers[:, 0][:, None]) ** 2)
    W = np.where(W > 1e-5, W, 0.0)
    beta = (W @ (u * y)) / (W @ (u * u) + 1e-6)
    pred = np.sum(W * beta[:, None] * u[None, :], axis=0) / W.sum(axis=0) * reg.norm_out_[0]
    np.testing.assert_allclose(pred, reg.predict(x, U=v), rtol=1e-9, atol=1e-9)
    # and the leave-out error is a real penalty: larger than the in-sample one
    press = block_press(x[:, 0], u, y, 20.0, -2 * math.log(0.05), -2 * math.log(1e-5), 1e-6, 2)
    assert press > 1.05 * np.sum((y - pred / reg.norm_out_[0]) ** 2)


def test_fit_width_refuses_unordered_inputs_and_a_matrix_init_d():
    x, v, f = _data(100, False, seed=0)
    with pytest.raises(ValueError, match="monotone"):
        width.fit_width(x[::-1][np.argsort(np.sin(np.arange(100)))], v, f, {"init_D": 400.0})
    with pytest.raises(ValueError, match="init_D: rf_width='loo' needs a positive scalar"):
        width.fit_width(x, v, f, {"init_D": [[400.0]]})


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
    _, err_wide = _width_and_error(demo, rf_width="fixed", regressor={"init_D": 2000.0})
    _, err_ref = _width_and_error(demo, rf_width="fixed")
    d_lo, err_lo = _width_and_error(demo, rf_width="loo", regressor={"init_D": 2000.0})
    d_hi, err_hi = _width_and_error(demo, rf_width="loo", regressor={"init_D": 200000.0})
    assert np.all(np.abs(np.log(d_hi / d_lo)) < math.log(4.0)), (d_lo, d_hi)
    assert err_lo.max() < 0.4 * err_wide.max()
    assert max(err_lo.max(), err_hi.max()) < 2.0 * err_ref.max()


def test_loo_primitive_round_trips_and_old_files_read_fixed(demo, tmp_path):
    t, Y, _, names = demo
    prim = Primitive.fit(t, Y, names)
    assert prim.params["rf_width"] == "loo"  # the default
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
