"""Per-call cost of LWPPR's ``partial_fit`` on the rows of ``benchmarks/lwppr.py`` (issue 12).

For the benchmark's four streaming rows (seed 0: 2-D defaults, 2-D LWPR settings, 20-D
defaults, 20-D LWPR settings, the same data, order and epochs as ``lwppr.py``) it prints
the process CPU time per update (us):

- ``per_call``: one ``partial_fit`` call per row, as the benchmark streams;
- ``one_call``: all the rows in one ``partial_fit`` call (the same model: the kernel's own
  cost, so ``per_call - one_call`` is the Python and dispatch cost of a call);
- ``online``: one ``partial_fit`` and one one-row ``predict`` per row (on-line use);

each the minimum over ``--repeats`` identical runs. ``--dump FILE.npz`` saves the grid
predictions, their standard deviations and the on-line predictions of every row, to
check that two versions of the code give the same bits (``--compare OTHER.npz``).

Run with ``OMP_NUM_THREADS=1 python benchmarks/lwppr_call_cost.py [--repeats 3]
[--dump A.npz] [--compare B.npz]``; the last line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import time

import lwppr as bench
import numpy as np

from dmp_lwppr import LWPPR

#: name -> (irrelevant inputs, epochs, settings), as in ``lwppr.py``.
ROWS = {
    "cross2d.defaults": (0, 20, {}),
    "cross2d.lwpr_settings": (0, 20, bench.LWPR_SETTINGS_2D),
    "cross20d.defaults": (18, 25, {}),
    "cross20d.lwpr_settings": (18, 25, bench.LWPR_SETTINGS_20D),
}


def _cpu_per_row(fn, n_rows: int, repeats: int) -> tuple[float, object]:
    """Minimum over ``repeats`` of the CPU seconds of ``fn()`` per row, and its last value."""
    best, value = np.inf, None
    for _ in range(repeats):
        c0 = time.process_time()
        value = fn()
        best = min(best, (time.process_time() - c0) / n_rows)
    return best * 1e6, value


def measure(ni: int, epochs: int, settings: dict, repeats: int) -> tuple[dict, dict]:
    """CPU us per update of one row of the benchmark, and the predictions to compare."""
    X, y, Xt, _ = bench.make_data(0, ni)
    rng = np.random.default_rng(1000)
    order = np.concatenate([rng.permutation(len(X)) for _ in range(epochs)])
    rows = [(X[i : i + 1], y[i : i + 1]) for i in order]

    def per_call() -> LWPPR:
        model = LWPPR(**settings)
        for xr, yr in rows:
            model.partial_fit(xr, yr)
        return model

    def online() -> np.ndarray:
        model = LWPPR(**settings)
        return np.array([model.partial_fit(xr, yr).predict(xr)[0] for xr, yr in rows])

    t_call, model = _cpu_per_row(per_call, len(rows), repeats)
    t_one, whole = _cpu_per_row(
        lambda: LWPPR(**settings).partial_fit(X[order], y[order]), len(rows), repeats
    )
    t_online, seq = _cpu_per_row(online, len(rows), repeats)
    mean, std = model.predict(Xt, return_std=True)
    if not np.array_equal(mean, whole.predict(Xt)):
        raise RuntimeError("one call per row and one call for all rows differ")
    fig = {"per_call": t_call, "one_call": t_one, "online": t_online}
    return fig, {"mean": mean, "std": std, "online": seq}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--dump", help="save the predictions to this .npz")
    parser.add_argument("--compare", help="check the predictions against this .npz")
    args = parser.parse_args()
    bench.warm_up()
    figs, dump = {}, {}
    print(f"{'row':24s} {'per_call':>9s} {'one_call':>9s} {'online':>9s}  (CPU us per update)")
    for name, (ni, epochs, settings) in ROWS.items():
        fig, preds = measure(ni, epochs, settings, args.repeats)
        figs[name] = fig
        dump.update({f"{name}.{k}": v for k, v in preds.items()})
        print(f"{name:24s} {fig['per_call']:9.2f} {fig['one_call']:9.2f} {fig['online']:9.2f}")
    if args.dump:
        np.savez(args.dump, **dump)
    if args.compare:
        other = np.load(args.compare)
        same = all(np.array_equal(other[k], v) for k, v in dump.items())
        print(f"bit-identical to {args.compare}: {same}")
        figs["bit_identical"] = same
    print(json.dumps(figs))


if __name__ == "__main__":
    main()
