"""Benchmark: how far the learned metric of the 3.1 figure-8 learner moves in 60 s.

Trains ``HUMANOID_LEARNER`` (one RF set for the 32 outputs, ``shared_rfs``, metric
learned from ``init_D = 4 r_i``) on line for ``--train-seconds`` on the figure-8 of
training seed ``--seed`` (the benchmark ``inverse_dynamics.py``'s protocol) and prints,
for the RFs past the metric's start (``n_data > n_metric``), the share of the diagonal
entries of ``M`` that moved (by more than 1e-3 relative) and the median and 90th
percentile of ``|log(M_jj / M0_jj)|`` over the inputs the task excites (``M0_jj > 0.1``),
``M0 = sqrt(init_D)``. ``docs/decisions.md`` 17a.

Run: ``OMP_NUM_THREADS=1 python benchmarks/id_metric_moves.py`` (a few minutes).
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from dmp_lwppr.experiments import inverse_dynamics as idn  # noqa: E402
from dmp_lwppr.lwppr import _layout as L  # noqa: E402


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--train-seconds", type=float, default=60.0)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    T = float(args.train_seconds)
    ex = idn.humanoid_experiment(train_seconds=T, seed=args.seed)
    learner = ex.make_learner(**idn.HUMANOID_LEARNER)
    curve = ex.learning_curve(learner, (T,))
    reg = learner.regressor
    rs = reg._sets[0]
    M = np.einsum("kii->ki", rs.MM[: rs.K, L.MM_M])
    M0 = np.sqrt(np.asarray(reg.init_D, float))
    started = rs.S[: rs.K, L.S_NDATA] > reg._P[L.P_N_METRIC]
    excited = M0 > 0.1
    moved = np.abs(M - M0) > 1e-3 * np.maximum(M0, 1e-12)
    dlog = np.abs(np.log(np.maximum(M, 1e-300) / np.maximum(M0, 1e-300)))[started][:, excited]
    out = {
        "rms_mm": 1000.0 * curve.rms[T],
        "rfs": int(rs.K),
        "rfs_learning": int(started.sum()),
        "entries_moved": float(moved[started].mean()),
        "excited_inputs": int(excited.sum()),
        "median_abs_log_ratio": float(np.median(dlog)),
        "p90_abs_log_ratio": float(np.percentile(dlog, 90)),
    }
    for key, value in out.items():
        print(f"{key:22s} {value}")
    return out


if __name__ == "__main__":
    main()
