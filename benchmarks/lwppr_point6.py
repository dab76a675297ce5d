"""Issue 12 point 6 over many data seeds: the learned metric along an irrelevant input.

The protocol of ``tests/test_regressor.py::test_metric_shrinks_along_the_relevant_input_and_widens_along_the_irrelevant``
(``y = sin(3 x1) + N(0, 0.05^2)``, x1 relevant, x2 irrelevant, 500 points, ``init_D``
10, 10 epochs of 500-row ``partial_fit`` calls) on data seeds ``first .. first + n - 1``;
a seed fails when the median ``D_22 / D_11`` over the RFs is >= 0.1 or the median
``D_11`` <= 10. Prints the failures and every seed's ratio.

Run as ``OMP_NUM_THREADS=1 python benchmarks/lwppr_point6.py '{json candidate}' [--seeds
24] [--first-seed 1]`` (``docs/decisions.md`` LWPPR 5w, 5zb, 5zc).
"""

from __future__ import annotations

import argparse
import json
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from dmp_lwppr import LWPPR  # noqa: E402


def ratio(seed: int, cand: dict) -> tuple[float, float]:
    """``(median D_22 / D_11, median D_11)`` of the protocol on data seed ``seed``."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, (500, 2))
    y = np.sin(3.0 * X[:, 0]) + 0.05 * rng.standard_normal(500)
    m = LWPPR(**{"init_D": 10.0, **cand})
    for _ in range(10):
        p = rng.permutation(500)
        m.partial_fit(X[p], y[p])
    D = m.local_models().D
    d11 = float(np.median(D[:, 0, 0]))
    return float(np.median(D[:, 1, 1])) / d11, d11


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("candidate", nargs="?", default="{}", help="JSON dict of parameters")
    ap.add_argument("--seeds", type=int, default=24)
    ap.add_argument("--first-seed", type=int, default=1)
    args = ap.parse_args()
    cand = json.loads(args.candidate)
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    res = [ratio(s, cand) for s in seeds]
    fails = sum(r >= 0.1 or d11 <= 10.0 for r, d11 in res)
    print(json.dumps(cand), "fails", fails, "of", len(res), "ratios",
          " ".join(f"{r:.3f}" for r, _ in res))  # fmt: skip


if __name__ == "__main__":
    main()
