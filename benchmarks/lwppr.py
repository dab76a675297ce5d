"""Benchmark of the LWPPR regressor on the "cross" function (LWPR's own test problem).

Protocol (fixed seeds):

- 2D: ``y = max(exp(-10 x1^2), exp(-50 x2^2), 1.25 exp(-5 (x1^2 + x2^2)))``, 500 training
  points uniform on [-1, 1]^2 plus N(0, 0.1^2) noise; 20 epochs in random order through
  ``partial_fit`` one row per call; test on the noise-free 41 x 41 grid,
  ``nMSE = MSE / var(y_test)``.
- 20D: the same with 18 irrelevant N(0, 0.05^2) inputs appended (training and test), 25
  epochs.
- Batch: ``fit`` on the 2D training data.

Timings (wall clock, the minimum over 3 identical repeats, so that load from other
processes on this shared machine counts less): ``us_update`` per ``partial_fit`` call of
one row (the whole training loop divided by the number of calls, Python overhead
included), ``us_predict_batch`` per row of one ``predict`` call on the whole grid,
``us_predict_single`` per one-row ``predict`` call; ``ms_fit`` the median of 20 batch
fits. The table also shows the process CPU time per update (not in the JSON line) and the
movement system's use, a 1000-row 1-D split-mode batch fit.
Settings compared on both problems: ``LWPPR()`` (defaults), LWPR's
recommended settings for its cross example (:data:`LWPR_SETTINGS_2D`; 20D
:data:`LWPR_SETTINGS_20D`, wide RFs ``init_D=0.25, w_prune=0.7`` as LWPR starts them), a
sweep of ``init_D`` over [5, 25, 100, 500] (defaults otherwise) and the tuned settings;
each with nMSE mean and std over the seeds, RF count (mean) and us per update (seed 0,
wall clock and process CPU time); also the defaults with ``n_projections=2`` (PLS
started at two projections, ``defaults_pls2``), ``n_projections=0`` (the PPLS/EM
local models, the default before decision 5l, ``defaults_ppls``) and
``metric_error="prequential"`` (the metric rule before decision 5n,
``defaults_prequential``).
``--dscan`` also times ``partial_fit`` for d in {2, 10, 20, 50, 100} inputs (cross plus
irrelevant N(0, 0.05^2) inputs, defaults, 5 epochs).

``--defaults JSON`` adds parameters to every row built on the defaults (a candidate
default; LWPR's settings and the tuned rows unchanged).

Run with ``OMP_NUM_THREADS=1 python benchmarks/lwppr.py [--seeds N] [--dscan] [--defaults
JSON]``; the table shows the figures of seed 0 and the mean (std) over seeds; the last
line is one JSON object with the seed-0 figures of the tuned settings (keys
``cross2d.*``, ``cross20d.*``, ``cross2d_batch.*``) and, per problem, the objects ``<problem>.defaults``,
``<problem>.lwpr_settings``, ``<problem>.defaults_pls2``, ``<problem>.defaults_ppls``,
``<problem>.defaults_prequential`` and ``<problem>.sweep`` (``{init_D: {...}}``), each with
``nmse_mean, nmse_std, rfs, us_update, cpu_us_update``; with ``--dscan`` also ``dscan``
(``{d: us_update}``).
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from dmp_lwppr.lwppr._params import LONG_MEMORY_RULE  # noqa: E402
from dmp_lwppr.lwppr.regressor import LWPPR  # noqa: E402

#: Started from LWPR's cross example (init_D 50 I, init_alpha 250, w_gen 0.2, meta
#: learning, meta_rate 250) and tuned on seed 0 of the 2D protocol only (grid over init_D,
#: w_gen, init_alpha, penalty, meta): smaller initial RFs (init_D 100), much faster
#: metric learning (init_alpha 1e4 with meta) and a smaller penalty; ARD on the slopes.
#: Tuned with the hat-value LOO rule (``metric_error="hat"``), which these fast-learning
#: settings keep: with the prequential default they measured 0.0261 (0.0015) / 109 RFs
#: against 0.0245 (0.0027) / 90 (seeds 0-2), and 20D 0.058 (0.009) against 0.045 (0.003).
#: Pinned to the rules they were tuned with (PPLS local models, no metric floor, refused
#: steps lowering the log-rate: decisions 5j-5l changed those defaults).
#: Also pinned to the forgetting factors, meta rate and metric start of their time
#: (decision 5w changed those defaults; SETTINGS_20D sets its own lambdas).
_TUNED_RULES = dict(
    n_projections=0,
    metric_floor=0.0,
    refused_step_keeps_rate=False,
    **LONG_MEMORY_RULE,
)
SETTINGS_2D = dict(
    _TUNED_RULES,
    metric_error="hat",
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
#: epochs (nMSE 0.071 with the default lambda schedule, 0.051 with 0.995); a stronger
#: ridge prior init_S2 = 0.01 (0.048; 0.049-0.050 for 0.005-0.03).
SETTINGS_20D = dict(
    _TUNED_RULES,
    metric_error="hat",
    init_D=50.0,
    init_alpha=2000.0,
    w_gen=0.1,
    meta=True,
    meta_rate=250.0,
    penalty=1e-6,
    ard=True,
    init_lambda=0.995,
    final_lambda=0.995,
    init_S2=0.01,
)
#: LWPR's recommended settings for its "cross" example (what a new user tries first).
LWPR_SETTINGS_2D = dict(
    init_D=25.0, init_alpha=250.0, w_gen=0.2, diag_only=False, meta=True, meta_rate=250.0
)
#: The same from wide RFs, as LWPR starts them in 20D.
LWPR_SETTINGS_20D = dict(LWPR_SETTINGS_2D, init_D=0.25, w_prune=0.7)
SWEEP_D = (5.0, 25.0, 100.0, 500.0)
#: Batch fit keeps the metric at init_D: isotropic RFs of the size the streaming model
#: ends up with on average.
SETTINGS_BATCH = dict(init_D=150.0, w_gen=0.4, n_projections=0)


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


def run_streaming(
    seed: int, n_irrelevant: int, epochs: int, settings: dict, *, repeats: int = 3
) -> dict:
    """Train ``repeats`` identical models (deterministic, so the same model each time);
    timings are the minimum over the repeats (wall clock), which discounts load spikes
    from other processes on the machine; ``cpu_us_update`` is the process CPU time."""
    X, y, Xt, yt = make_data(seed, n_irrelevant)
    rng = np.random.default_rng(1000 + seed)
    order = [rng.permutation(len(X)) for _ in range(epochs)]
    rows = [(X[i : i + 1], y[i : i + 1]) for perm in order for i in perm]
    t_update = cpu_update = np.inf
    for _ in range(repeats):
        model = LWPPR(**settings)
        t0, c0 = time.perf_counter(), time.process_time()
        for xr, yr in rows:
            model.partial_fit(xr, yr)
        t_update = min(t_update, (time.perf_counter() - t0) / len(rows))
        cpu_update = min(cpu_update, (time.process_time() - c0) / len(rows))
    pred = model.predict(Xt)
    t_batch = t_single = np.inf
    singles = [Xt[i : i + 1] for i in range(0, len(Xt), 3)]
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(10):
            model.predict(Xt)
        t_batch = min(t_batch, (time.perf_counter() - t0) / 10 / len(Xt))
        t0 = time.perf_counter()
        for xq in singles:
            model.predict(xq)
        t_single = min(t_single, (time.perf_counter() - t0) / len(singles))
    return {
        "nmse": float(np.mean((pred - yt) ** 2) / np.var(yt)),
        "rfs": int(model.n_receptive_fields_),
        "us_update": t_update * 1e6,
        "us_predict_batch": t_batch * 1e6,
        "us_predict_single": t_single * 1e6,
        "cpu_us_update": cpu_update * 1e6,
    }


def summarise(runs: list[dict]) -> dict:
    """nMSE mean and std over seeds, mean RF count, us per update of seed 0."""
    nm = np.array([r["nmse"] for r in runs])
    return {
        "nmse_mean": float(nm.mean()),
        "nmse_std": float(nm.std()),
        "rfs": float(np.mean([r["rfs"] for r in runs])),
        "us_update": float(runs[0]["us_update"]),
        "cpu_us_update": float(runs[0]["cpu_us_update"]),
    }


#: The rows of :func:`compare_settings` besides the sweep, in the table's order.
_COMPARED = ("defaults", "defaults_pls2", "defaults_ppls", "defaults_prequential", "lwpr_settings")


def compare_settings(
    n_irrelevant: int, epochs: int, seeds: int, lwpr: dict, base: dict | None = None
) -> dict:
    """Defaults, LWPR's settings and the init_D sweep on one problem (point 4).

    ``base`` (``--defaults``) is added to every row built on the defaults (not to LWPR's
    settings), to measure a candidate default.
    """
    b = dict(base or {})

    def many(settings: dict) -> dict:
        runs = [
            run_streaming(s, n_irrelevant, epochs, settings, repeats=3 if s == 0 else 1)
            for s in range(seeds)
        ]
        return summarise(runs)

    return {
        "defaults": many(b),
        "defaults_pls2": many({**b, "n_projections": 2}),
        "defaults_ppls": many({**b, "n_projections": 0}),
        "defaults_prequential": many({**b, "metric_error": "prequential"}),
        "lwpr_settings": many(lwpr),
        "sweep": {f"{d:g}": many({**b, "init_D": d}) for d in SWEEP_D},
    }


def run_dscan(dims: tuple[int, ...] = (2, 10, 20, 50, 100), epochs: int = 5) -> dict:
    """us per ``partial_fit`` row (defaults) against the input dimension (point 5)."""
    out = {}
    for d in dims:
        r = run_streaming(0, d - 2, epochs, {}, repeats=3)
        out[str(d)] = {"us_update": r["us_update"], "rfs": r["rfs"], "nmse": r["nmse"]}
    return out


def run_rf_cost(dims: tuple[int, ...] = (10, 50, 100, 200), rows: int = 4000) -> dict:
    """CPU us per update of one RF against the input dimension, per local model (point 5).

    One RF covers the data (``init_D`` 1e-6, fixed metric), so each row is one RF
    update; ``rows`` samples of a random linear map plus noise in one ``partial_fit``
    call (kernel time, no per-call Python). Returns ``{model: {d: us}}``.
    """
    out: dict[str, dict[str, float]] = {}
    for local in ("moments", "incremental_pls"):
        out[local] = {}
        for d in dims:
            rng = np.random.default_rng(d)
            X = rng.standard_normal((rows, d))
            y = X @ rng.standard_normal(d) + 0.1 * rng.standard_normal(rows)
            model = LWPPR(init_D=1e-6, update_D=False, local_model=local)
            model.partial_fit(X[:10], y[:10])  # compile, allocate
            c0 = time.process_time()
            model.partial_fit(X[10:], y[10:])
            out[local][str(d)] = (time.process_time() - c0) / (rows - 10) * 1e6
            assert model.n_receptive_fields_ == 1
    return out


def run_batch(seed: int) -> dict:
    X, y, Xt, yt = make_data(seed, 0)
    model = LWPPR(**SETTINGS_BATCH).fit(X, y)
    times = []
    for _ in range(20):
        t0 = time.perf_counter()
        LWPPR(**SETTINGS_BATCH).fit(X, y)
        times.append(time.perf_counter() - t0)
    # the median of 20 fits (wall clock)
    pred = model.predict(Xt)
    return {
        "nmse": float(np.mean((pred - yt) ** 2) / np.var(yt)),
        "rfs": int(model.n_receptive_fields_),
        "ms_fit": float(np.median(times)) * 1e3,
    }


def run_split_1d() -> dict:
    """The movement system's use: batch ``fit`` of 1000 rows, kernel ``s``, regression ``v``.

    Not part of the JSON line (its keys are fixed); printed in the table.
    """
    t = np.linspace(0.0, 1.0, 1000)
    s = np.exp(-4.0 * t)[:, None]
    v = (t * np.exp(-4.0 * t))[:, None]
    f = np.sin(5.0 * t) * v[:, 0]
    kw = dict(init_D=1000.0, w_gen=0.05, intercept=False)
    times = []
    for _ in range(30):
        t0 = time.perf_counter()
        model = LWPPR(**kw).fit(s, f, U=v)
        times.append(time.perf_counter() - t0)
    return {"ms_fit": float(np.median(times)) * 1e3, "rfs": int(model.n_receptive_fields_)}


def warm_up() -> None:
    """Compile (or load from cache) every kernel before anything is timed."""
    X, y, Xt, _ = make_data(0, 0)
    LWPPR(**SETTINGS_2D).partial_fit(X[:50], y[:50]).predict(Xt[:5])
    LWPPR(**SETTINGS_BATCH).fit(X[:50], y[:50]).predict(Xt[:5])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5, help="seeds for the mean (default 5)")
    parser.add_argument("--dscan", action="store_true", help="also time d = 2 ... 100")
    parser.add_argument(
        "--rf-cost", action="store_true", help="also time one RF update, d = 10 ... 200"
    )
    parser.add_argument(
        "--defaults",
        type=json.loads,
        default={},
        help="JSON parameters added to the rows built on the defaults, e.g. '{\"init_alpha\": 1000}'",
    )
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
            label = f"{name}.{key}"
            if key.startswith("cpu_"):
                label += " (not in JSON)"
            else:
                flat[label] = runs[0][key]
            print(f"{label:34s} {runs[0][key]:10.4g} {vals.mean():10.4g} {vals.std():9.2g}")
    for prob, ni, ep, lw in (
        ("cross2d", 0, 20, LWPR_SETTINGS_2D),
        ("cross20d", 18, 25, LWPR_SETTINGS_20D),
    ):
        comp = compare_settings(ni, ep, args.seeds, lw, args.defaults)
        rows = [(k, comp[k]) for k in _COMPARED]
        rows += [(f"init_D={d}", v) for d, v in comp["sweep"].items()]
        rows.append(("tuned", summarise(results[prob])))
        print(
            f"\n{prob}: {'settings':20s} {'nMSE mean':>10s} {'std':>8s} {'RFs':>7s} {'us/upd':>8s}"
            f" {'cpu us':>8s}"
        )
        for label, v in rows:
            print(
                f"{prob}: {label:20s} {v['nmse_mean']:10.4f} {v['nmse_std']:8.4f} "
                f"{v['rfs']:7.1f} {v['us_update']:8.2f} {v['cpu_us_update']:8.2f}"
            )
        for key in (*_COMPARED, "sweep"):
            flat[f"{prob}.{key}"] = comp[key]
    if args.dscan:
        scan = run_dscan()
        print("\nd-scan (defaults, 5 epochs): d, us/update, RFs, nMSE")
        for d, v in scan.items():
            print(f"  d={d:>3s} {v['us_update']:9.2f} {v['rfs']:6d} {v['nmse']:8.4f}")
        flat["dscan"] = {d: v["us_update"] for d, v in scan.items()}
    if args.rf_cost:
        cost = run_rf_cost()
        print(
            "\nCPU us per update of one RF (one call, fixed metric): d, moments, incremental PLS"
        )
        for d in cost["moments"]:
            print(f"  d={d:>3s} {cost['moments'][d]:9.2f} {cost['incremental_pls'][d]:9.2f}")
        flat["rf_cost"] = cost
    split = run_split_1d()
    print(f"{'split1d_batch.ms_fit (not in JSON)':34s} {split['ms_fit']:10.4g}")
    print(f"{'split1d_batch.rfs (not in JSON)':34s} {split['rfs']:10d}")
    print(json.dumps(flat))


if __name__ == "__main__":
    main()
