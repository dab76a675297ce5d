"""Benchmark of the LWPPR regressor on the "cross" function (LWPR's own test problem).

Protocol (fixed seeds):

- 2D: ``y = max(exp(-10 x1^2), exp(-50 x2^2), 1.25 exp(-5 (x1^2 + x2^2)))``, 500 training
  points uniform on [-1, 1]^2 plus N(0, 0.1^2) noise; 20 epochs in random order through
  ``partial_fit`` one row per call; test on the noise-free 41 x 41 grid,
  ``nMSE = MSE / var(y_test)``.
- 20D: the same with 18 irrelevant N(0, 0.05^2) inputs appended (training and test), 25
  epochs.
- Batch: ``fit`` on the 2D training data.

Timings: ``us_update`` per ``partial_fit`` call of one row (the whole training loop divided
by the number of calls, so Python overhead included), ``us_predict_batch`` per row of one
``predict`` call on the whole grid, ``us_predict_single`` per one-row ``predict`` call.
Run with ``OMP_NUM_THREADS=1 python benchmarks/lwppr.py [--seeds N]``; the table shows the
figures of seed 0 and the mean (std) over seeds; the last line is one JSON object with the
seed-0 figures.
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from dmp_lwppr.regressor import LWPPR  # noqa: E402

#: Started from LWPR's cross example (init_D 50 I, init_alpha 250, w_gen 0.2, meta
#: learning, meta_rate 250) and tuned on seed 0 of the 2D protocol only (grid over init_D,
#: w_gen, init_alpha, penalty, meta): smaller initial RFs (init_D 100), much faster
#: metric learning (init_alpha 1e4 with meta) and a smaller penalty; ARD on the slopes.
SETTINGS_2D = dict(
    init_D=100.0,
    init_alpha=1e4,
    w_gen=0.2,
    meta=True,
    meta_rate=250.0,
    penalty=1e-8,
    ard=True,
)
#: 20D (tuned on seed 0 of the 20D protocol): init_D 100 would allocate an RF for nearly
#: every sample (the 18 irrelevant inputs lower every activation), so LWPR's init_D 50
#: with w_gen 0.1; ARD keeps the 20-input local models from fitting the noise, and a
#: constant forgetting factor 0.995 (instead of annealing to 0.99999) keeps the metric
#: learning alive and stops ARD from growing over-confident on data repeated for 25
#: epochs (nMSE 0.071 with the default lambda schedule, 0.051 with 0.995).
SETTINGS_20D = dict(
    init_D=50.0,
    init_alpha=2000.0,
    w_gen=0.1,
    meta=True,
    meta_rate=250.0,
    penalty=1e-6,
    ard=True,
    init_lambda=0.995,
    final_lambda=0.995,
)
#: Batch fit keeps the metric at init_D: isotropic RFs of the size the streaming model
#: ends up with on average.
SETTINGS_BATCH = dict(init_D=150.0, w_gen=0.4)


def cross(X: np.ndarray) -> np.ndarray:
    """The cross function of the first two columns of ``X`` (n, >= 2) -> (n,)."""
    x1, x2 = X[:, 0], X[:, 1]
    return np.maximum.reduce(
        [np.exp(-10.0 * x1**2), np.exp(-50.0 * x2**2), 1.25 * np.exp(-5.0 * (x1**2 + x2**2))]
    )


def make_data(seed: int, n_irrelevant: int) -> tuple[np.ndarray, ...]:
    """Training inputs/targets (noisy) and the noise-free test grid."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, (500, 2))
    y = cross(X) + rng.normal(0.0, 0.1, 500)
    g = np.linspace(-1.0, 1.0, 41)
    Xt = np.array([[a, b] for a in g for b in g])
    yt = cross(Xt)
    if n_irrelevant:
        X = np.c_[X, rng.normal(0.0, 0.05, (500, n_irrelevant))]
        Xt = np.c_[Xt, rng.normal(0.0, 0.05, (len(Xt), n_irrelevant))]
    return X, y, Xt, yt


def run_streaming(seed: int, n_irrelevant: int, epochs: int, settings: dict) -> dict:
    X, y, Xt, yt = make_data(seed, n_irrelevant)
    model = LWPPR(**settings)
    rng = np.random.default_rng(1000 + seed)
    order = [rng.permutation(len(X)) for _ in range(epochs)]
    rows = [(X[i : i + 1], y[i : i + 1]) for perm in order for i in perm]
    t0 = time.perf_counter()
    for xr, yr in rows:
        model.partial_fit(xr, yr)
    t_update = (time.perf_counter() - t0) / len(rows)
    pred = model.predict(Xt)
    reps = 20
    t0 = time.perf_counter()
    for _ in range(reps):
        model.predict(Xt)
    t_batch = (time.perf_counter() - t0) / reps / len(Xt)
    singles = [Xt[i : i + 1] for i in range(0, len(Xt), 3)]
    t0 = time.perf_counter()
    for xq in singles:
        model.predict(xq)
    t_single = (time.perf_counter() - t0) / len(singles)
    return {
        "nmse": float(np.mean((pred - yt) ** 2) / np.var(yt)),
        "rfs": int(model.n_receptive_fields_),
        "us_update": t_update * 1e6,
        "us_predict_batch": t_batch * 1e6,
        "us_predict_single": t_single * 1e6,
    }


def run_batch(seed: int) -> dict:
    X, y, Xt, yt = make_data(seed, 0)
    model = LWPPR(**SETTINGS_BATCH).fit(X, y)
    times = []
    for _ in range(20):
        t0 = time.perf_counter()
        LWPPR(**SETTINGS_BATCH).fit(X, y)
        times.append(time.perf_counter() - t0)
    pred = model.predict(Xt)
    return {
        "nmse": float(np.mean((pred - yt) ** 2) / np.var(yt)),
        "rfs": int(model.n_receptive_fields_),
        "ms_fit": float(np.median(times)) * 1e3,
    }


def warm_up() -> None:
    """Compile (or load from cache) every kernel before anything is timed."""
    X, y, Xt, _ = make_data(0, 0)
    LWPPR(**SETTINGS_2D).partial_fit(X[:50], y[:50]).predict(Xt[:5])
    LWPPR(**SETTINGS_BATCH).fit(X[:50], y[:50]).predict(Xt[:5])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3, help="seeds for the mean (default 3)")
    args = parser.parse_args()
    warm_up()
    cases = {
        "cross2d": lambda s: run_streaming(s, 0, 20, SETTINGS_2D),
        "cross20d": lambda s: run_streaming(s, 18, 25, SETTINGS_20D),
        "cross2d_batch": run_batch,
    }
    results: dict[str, list[dict]] = {}
    for name, fn in cases.items():
        results[name] = [fn(seed) for seed in range(args.seeds)]
    print(f"{'figure':34s} {'seed 0':>10s} {'mean':>10s} {'std':>9s}")
    flat: dict[str, float] = {}
    for name, runs in results.items():
        for key in runs[0]:
            vals = np.array([r[key] for r in runs], dtype=float)
            flat[f"{name}.{key}"] = runs[0][key]
            print(
                f"{name + '.' + key:34s} {runs[0][key]:10.4g} {vals.mean():10.4g} {vals.std():9.2g}"
            )
    print(json.dumps(flat))


if __name__ == "__main__":
    main()
