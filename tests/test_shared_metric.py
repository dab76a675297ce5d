"""``shared_rfs``: one RF set for all outputs, its metric stepped on the mean cost.

The kernel step (:func:`dmp_lwppr.lwppr._kernels_multi._update_shared_rf`) is compared
with a NumPy reference written from the equations (D6, D7, D9 and LWPR's IDBD rates of
:mod:`dmp_lwppr.lwppr._metric`, diagonal metric): the field's cost is the mean of the
outputs' costs, so ``dJ/dw`` and ``d2J/dw2`` are the outputs' means (the penalty's
weight that of one output) and the transient factor that of the summed traces.
"""

from __future__ import annotations

from types import SimpleNamespace

import h5py
import numpy as np
import pytest

from dmp_lwppr import LWPPR
from dmp_lwppr.lwppr import _layout as L
from dmp_lwppr.lwppr._params import LONG_MEMORY_RULE


def _data(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, (n, 3))
    Y = np.stack([np.sin(3 * X[:, 0]), X[:, 1] ** 2, X[:, 0] * X[:, 1]], axis=1)
    return X, Y + 0.01 * rng.standard_normal(Y.shape)


def _model(**kw: object) -> LWPPR:
    # the forgetting and metric rule of the 3.1 learner (OnlineInverseDynamics), which
    # this mechanism serves: a long memory, the metric from n_data (1 - lambda) > 0.1
    args = dict(init_D=4.0, w_gen=0.2, norm_in=1.0, norm_out=1.0, shared_rfs=True)
    args.update(LONG_MEMORY_RULE)
    args.update(kw)
    return LWPPR(**args)


def _epre(V: np.ndarray, S: np.ndarray, k: int, u: np.ndarray, y: float) -> float:
    return float(y - S[k, L.S_B0] - V[k, L.V_BETA] @ (u - V[k, L.V_UMEAN]))


def _snapshot(m: LWPPR) -> SimpleNamespace:
    """Copies of the arrays of ``m`` the reference reads."""
    sets = [
        SimpleNamespace(K=rs.K, C=rs.C.copy(), MM=rs.MM.copy(), V=rs.V.copy(), S=rs.S.copy())
        for rs in m._sets
    ]
    return SimpleNamespace(_P=m._P.copy(), _sets=sets)


def _reference_step(before: SimpleNamespace, after: LWPPR, x: np.ndarray, y: np.ndarray):
    """Expected ``(M diag, alpha, log alpha, h)`` of every RF after row ``(x, y)``."""
    P = before._P
    s0 = before._sets[0]
    K = s0.K
    MM = s0.MM[:K].copy()
    d = x.size
    n_out = y.size
    c = s0.C[:K, 0]
    Md = np.einsum("kii->ki", MM[:, L.MM_M])
    w = np.exp(-0.5 * np.sum((Md * (x - c)) ** 2, axis=1))
    # eq. D9: each output's joint error before the row, over the trusted active RFs
    trusted = (w > P[L.P_W_CUTOFF]) & (s0.S[:K, L.S_NDATA] > P[L.P_MIN_DATA])
    sw = w[trusted].sum()
    ee = np.zeros(n_out)
    for o, rs in enumerate(before._sets):
        ek = np.array([_epre(rs.V, rs.S, k, x, y[o]) for k in range(K)])
        if sw > 0:
            ee[o] = np.sum(w[trusted] * ek[trusted]) / sw
    gam = P[L.P_PENALTY] / d
    out = {
        "M": Md.copy(),
        "alpha": np.einsum("kii->ki", MM[:, L.MM_ALPHA]),
        "loga": np.einsum("kii->ki", MM[:, L.MM_LOGA]),
        "h": np.einsum("kii->ki", MM[:, L.MM_H]),
    }
    stepped = []
    for k in range(K):
        Sa = after._sets[0].S
        if not (
            w[k] > P[L.P_W_CUTOFF] and Sa[k, L.S_NDATA] > max(P[L.P_MIN_DATA], P[L.P_N_METRIC])
        ):
            continue
        stepped.append(k)
        dJ = d2J = num = den = 0.0
        for o in range(n_out):
            Vb, Sb = before._sets[o].V, before._sets[o].S
            V, S = after._sets[o].V, after._sets[o].S
            ep = _epre(Vb, Sb, k, x, y[o])
            ut = x - V[k, L.V_UMEAN]
            e = y[o] - S[k, L.S_B0] - V[k, L.V_BETA] @ ut
            ss = V[k, L.V_SSE]
            h = 1.0 / S[k, L.S_W] + np.sum(np.where(ss > L.SS_FLOOR, ut**2 / ss, 0.0))
            h = min(h, 0.99 / w[k])
            Wm, Em = S[k, L.S_WM], S[k, L.S_EM]
            dJ += (ep**2 - Em / Wm) / Wm + 2 * 2 * ee[o] * (ep - ee[o]) / Wm
            hs = h - 1.0 / S[k, L.S_W]
            d2J += (2 * (e**2 * hs - ep**2 / Wm) + Em / Wm**2) / Wm
            d2J += 2 * 2 * (ep - ee[o]) ** 2 / (sw * Wm)
            num += S[k, L.S_E2M]
            den += S[k, L.S_EM]
        trans = min(1.0, (num / den) ** 4)
        dJ, d2J = dJ / n_out, d2J / n_out  # the mean of the outputs' costs
        M = Md[k]
        maxM = np.abs(M).max()
        dxv = x - c[k]
        ar = M * dxv + np.maximum(0.0, P[L.P_METRIC_FLOOR] * maxM - M) * dxv
        dwdM = -w[k] * ar * dxv
        wW = w[k] / Wm
        g = dJ * dwdM + wW * 4 * gam * M**3
        H = wW * 4 * gam * 3 * M**2 + w[k] * dxv**2 * (ar**2 - 1) * dJ + dwdM**2 * d2J
        aux = np.clip(P[L.P_META_RATE] * trans * g * out["h"][k], -0.1, 0.1)
        b = np.clip(out["loga"][k] - aux, -10.0, 10.0)
        al = np.exp(b)
        out["h"][k] = out["h"][k] * np.maximum(0.0, 1 - al * H * trans) - al * trans * g
        step = al * trans * g
        refused = step > P[L.P_MAX_STEP] * maxM
        out["loga"][k] = b
        out["alpha"][k] = np.where(refused, 0.5 * al, al)
        out["M"][k] = np.abs(np.where(refused, M, M - step))
    return out, stepped


def test_shared_metric_step_is_the_summed_gradient_step_of_a_numpy_reference():
    X, Y = _data(900)
    m = _model().partial_fit(X[:800], Y[:800])
    assert m._rflists.shared
    n_checked = 0
    for i in range(800, 900):
        before = _snapshot(m)
        m.partial_fit(X[i : i + 1], Y[i : i + 1])
        ref, stepped = _reference_step(before, m, X[i], Y[i])
        MM = m._sets[0].MM[: before._sets[0].K]
        np.testing.assert_allclose(np.einsum("kii->ki", MM[:, L.MM_M]), ref["M"], rtol=1e-10)
        np.testing.assert_allclose(np.einsum("kii->ki", MM[:, L.MM_LOGA]), ref["loga"], rtol=1e-10)
        np.testing.assert_allclose(
            np.einsum("kii->ki", MM[:, L.MM_ALPHA]), ref["alpha"], rtol=1e-10
        )
        np.testing.assert_allclose(
            np.einsum("kii->ki", MM[:, L.MM_H]), ref["h"], rtol=1e-8, atol=1e-300
        )
        n_checked += len(stepped)
    assert n_checked > 50  # the rows did step metrics (else the comparison is empty)


def test_learned_shared_metric_moves_and_stays_one_for_all_outputs():
    X, Y = _data(3000, seed=1)
    m = _model().partial_fit(X, Y)
    sets = m._sets
    assert all(rs.MM is sets[0].MM and rs.C is sets[0].C for rs in sets)
    K = sets[0].K
    Md = np.einsum("kii->ki", sets[0].MM[:K, L.MM_M])
    trained = sets[0].S[:K, L.S_NDATA] > 200
    assert trained.sum() >= 5
    # the metric moved from init_D = 4 (M = 2), and as the outputs say: narrower along
    # x_0 (sin 3 x_0, the most curved) than along x_2 (which no output depends on)
    assert np.mean(np.abs(Md[trained] - 2.0)) > 1.0
    assert np.median(Md[trained, 0]) > 1.5 * np.median(Md[trained, 2])
    fixed = _model(update_D=False).partial_fit(X, Y)
    Xt, Yt = _data(400, seed=2)
    err = np.sqrt(np.mean((m.predict(Xt) - Yt) ** 2, axis=0))
    err_fixed = np.sqrt(np.mean((fixed.predict(Xt) - Yt) ** 2, axis=0))
    assert np.all(np.isfinite(err)) and err.mean() < 1.5 * err_fixed.mean()


def test_shared_rfs_file_round_trip_keeps_sharing_and_the_bits(tmp_path):
    X, Y = _data(600)
    m = _model().partial_fit(X[:400], Y[:400])
    m.save(tmp_path / "s.h5")
    back = LWPPR.load(tmp_path / "s.h5")
    assert back.shared_rfs and all(rs.MM is back._sets[0].MM for rs in back._sets)
    m.partial_fit(X[400:], Y[400:])
    back.partial_fit(X[400:], Y[400:])
    np.testing.assert_array_equal(back.predict(X), m.predict(X))


def test_file_without_shared_rfs_loads_with_one_rf_set_per_output(tmp_path):
    X, Y = _data(300)
    m = LWPPR(init_D=4.0, w_gen=0.2).partial_fit(X, Y)
    path = tmp_path / "m.h5"
    m.save(path)
    with h5py.File(path, "r+") as f:
        del f["params"].attrs["shared_rfs"]
    old = LWPPR.load(path)
    assert old.shared_rfs is False and old._sets[1].MM is not old._sets[0].MM
    np.testing.assert_array_equal(old.predict(X), m.predict(X))


def test_batch_fit_then_streaming_shares_the_fitted_rfs():
    X, Y = _data(400)
    m = _model().fit(X[:300], Y[:300])
    assert all(rs.MM is m._sets[0].MM for rs in m._sets)
    m.partial_fit(X[300:], Y[300:])
    assert m._rflists.shared and np.all(np.isfinite(m.predict(X)))


@pytest.mark.parametrize(
    "kw", [{"w_prune": 0.9}, {"local_model": "incremental_pls"}, {"fit_metric_passes": 1}]
)
def test_shared_learned_metric_refuses_what_it_does_not_support(kw):
    X, Y = _data(20)
    with pytest.raises(ValueError, match="shared_rfs"):
        _model(**kw).partial_fit(X, Y)
