"""Benchmark: on-line inverse kinematics learning on the humanoid's right arm (Figure 3).

Runs :func:`dmp_lwppr.inverse_kinematics.figure3_experiment` on the 7-DoF right arm
(end effector: site ``r_grip`` in the palm) tracking a 0.2 m x 0.3 m figure-8 in the
frontal plane, 5 s per cycle, RMRC at 100 Hz with feedback gain 10 /s:

(a) after 10 minutes of pseudo-random sinusoidal arm movement (sampled at 50 Hz),
(b) after one more minute of on-line learning while tracking the figure-8,
(c) from scratch, learning while tracking the figure-8 for 3 minutes (error by minute),

plus the reference with the true Jacobian (the "perfect model") and the posture-biased
learner (preferred posture, kinematic optimisation criterion).

Prints a table, then one JSON object on the last line with ``rms_after_random_m``,
``rms_after_figure8_m``, ``rms_from_scratch_by_minute_m`` (list), ``rfs`` and more.
Targets: (b) <= 0.01 m; (c) third minute <= 0.02 m. Run with ``OMP_NUM_THREADS=1``.

Usage: ``python benchmarks/inverse_kinematics.py [--quick] [--seed N]``
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from dmp_lwppr.inverse_kinematics import (
    JacobianPseudoInverse,
    figure3_experiment,
    humanoid_right_arm,
    posture_experiment,
    track,
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="shorter phases (smoke run)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    scale = 0.2 if args.quick else 1.0

    t_start = time.perf_counter()
    kin, theta0, path = humanoid_right_arm()
    ref = track(kin, JacobianPseudoInverse(kin), path, theta0=theta0, duration=2 * path.period)
    res = figure3_experiment(
        kin,
        path,
        theta0=theta0,
        random_minutes=10.0 * scale,
        extra_seconds=60.0 * scale,
        scratch_minutes=3.0 if not args.quick else 1.0,
        seed=args.seed,
    )
    post = posture_experiment(
        kin, path, theta0=theta0, random_minutes=10.0 * scale, seed=args.seed
    )
    summary = res.summary()
    total = time.perf_counter() - t_start

    print(
        "Inverse kinematics learning, humanoid right arm (7 DoF), figure-8 "
        f"{path.width:.2f} m x {path.height:.2f} m, period {path.period:.1f} s"
    )
    print(f"{'case':<52} {'RMS error [mm]':>15}")
    rows = [
        ("true Jacobian (perfect model, reference)", ref.rms()),
        (
            f"(a) after {res.settings['random_minutes']:.0f} min random sinusoidal training",
            summary["rms_after_random_m"],
        ),
        (
            f"(b) + {res.settings['extra_seconds']:.0f} s on-line on the figure-8",
            summary["rms_after_figure8_m"],
        ),
    ]
    for i, (v, w) in enumerate(
        zip(
            summary["rms_from_scratch_by_minute_m"],
            summary["rms_from_scratch_during_learning_by_minute_m"],
            strict=True,
        )
    ):
        rows.append((f"(c) from scratch, test after minute {i + 1}", v))
        rows.append((f"    during minute {i + 1} (learning, exploring)", w))
    rows.append(("posture-biased learner (a), figure-8 test", post["rms_m"]))
    for name, v in rows:
        print(f"{name:<52} {1000 * v:>15.2f}")
    print(
        f"receptive fields (inverse model, summed over the 7 outputs): after (b) "
        f"{summary['rfs']}, from scratch {summary['rfs_from_scratch']}"
    )
    print(
        "posture bias: mean distance to the preferred posture during the test "
        f"{post['posture_distance_biased_rad']:.3f} rad (unbiased learner "
        f"{post['posture_distance_unbiased_rad']:.3f} rad)"
    )
    print(
        "timings [s]: "
        + ", ".join(f"{k} {v:.1f}" for k, v in res.timings.items())
        + f", total {total:.1f}"
    )
    out = {
        **summary,
        "rms_true_jacobian_m": ref.rms(),
        "rms_posture_biased_m": post["rms_m"],
        "posture_distance_biased_rad": post["posture_distance_biased_rad"],
        "posture_distance_unbiased_rad": post["posture_distance_unbiased_rad"],
        "settings": res.settings,
        "timings_s": {**res.timings, "total": total},
        "targets_met": bool(
            summary["rms_after_figure8_m"] <= 0.01
            and len(summary["rms_from_scratch_by_minute_m"]) >= 3
            and summary["rms_from_scratch_by_minute_m"][2] <= 0.02
        ),
    }
    print(json.dumps(out, default=lambda o: float(o) if isinstance(o, np.floating) else str(o)))


if __name__ == "__main__":
    main()
