"""Benchmark: on-line inverse kinematics learning on the humanoid's right arm (Figure 3).

Runs :func:`dmp_lwppr.inverse_kinematics.figure3_experiment` on the 7-DoF right arm
(end effector: site ``r_grip`` in the palm) tracking a 0.2 m x 0.3 m figure-8 in the
frontal plane in front of the right shoulder, 5 s per cycle; RMRC at 100 Hz with
feedback gain 10 /s, on-line learning at 25 Hz:

(a) after 10 minutes of pseudo-random sinusoidal arm movement (sampled at 50 Hz),
(b) after one more minute of on-line learning while tracking the figure-8,
(c) from scratch, learning while tracking the figure-8 for 3 minutes (with a constant
    0.3 rad/s pseudo-random joint exploration); a figure-8 test every 15 s (by minute in
    the table, all in ``rms_from_scratch_curve_m``).

Each test is two cycles with learning off. Two learners: the headline one has the
preferred-posture criterion (``theta_p`` = the start posture, null-space mode), the other
resolves the redundancy by the data alone. Also: the true-Jacobian reference ("perfect
model") and the posture experiment (preferred posture 0.3 rad away in the null space).

Prints a table, then one JSON object on the last line with ``rms_after_random_m``,
``rms_after_figure8_m``, ``rms_from_scratch_by_minute_m`` (list), ``rfs`` and more.
Targets: (b) <= 0.01 m; (c) after 3 minutes <= 0.02 m. Run with ``OMP_NUM_THREADS=1``.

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


def _rows(label: str, s: dict) -> list[tuple[str, float]]:
    rows = [
        (f"{label} (a) after random training", s["rms_after_random_m"]),
        (f"{label} (b) + on-line on the figure-8", s["rms_after_figure8_m"]),
    ]
    for i, (v, w) in enumerate(
        zip(
            s["rms_from_scratch_by_minute_m"],
            s["rms_from_scratch_during_learning_by_minute_m"],
            strict=True,
        )
    ):
        rows.append((f"{label} (c) from scratch, test after minute {i + 1}", v))
        rows.append((f"{label}     during minute {i + 1} (exploring)", w))
    curve = ", ".join(f"{t:.0f} s {1000 * v:.1f}" for t, v in s["rms_from_scratch_curve_m"])
    print(f"{label} (c) test RMS [mm] after learning for: {curve}")
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="shorter phases (smoke run)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    scale = 0.2 if args.quick else 1.0
    phases = {
        "random_minutes": 10.0 * scale,
        "extra_seconds": 60.0 * scale,
        "scratch_minutes": 1.0 if args.quick else 3.0,
        "test_every": 15.0,
        "seed": args.seed,
    }

    t_start = time.perf_counter()
    kin, theta0, path = humanoid_right_arm()
    ref = track(kin, JacobianPseudoInverse(kin), path, theta0=theta0, duration=2 * path.period)
    biased = figure3_experiment(
        kin, path, theta0=theta0, learner_params={"posture": theta0}, **phases
    )
    unbiased = figure3_experiment(kin, path, theta0=theta0, **phases)
    post = posture_experiment(
        kin, path, theta0=theta0, random_minutes=phases["random_minutes"], seed=args.seed
    )
    post_l = posture_experiment(
        kin,
        path,
        theta0=theta0,
        random_minutes=phases["random_minutes"],
        seed=args.seed,
        learner_params={"posture_mode": "learned"},
    )
    sb, su = biased.summary(), unbiased.summary()
    total = time.perf_counter() - t_start

    print(
        "Inverse kinematics learning, humanoid right arm (7 DoF, hand site r_grip), figure-8 "
        f"{path.width:.2f} m x {path.height:.2f} m, period {path.period:.1f} s"
    )
    print(f"{'case':<62} {'RMS error [mm]':>15}")
    rows = [("true Jacobian (perfect model, reference)", ref.rms())]
    rows += _rows("posture-biased", sb) + _rows("unbiased", su)
    rows.append(("posture experiment: biased learner, figure-8 test", post["rms_m"]))
    rows.append(("posture experiment: unbiased learner, figure-8 test", post["rms_unbiased_m"]))
    rows.append(("posture experiment: biased, bias learned into the RFs", post_l["rms_m"]))
    for name, v in rows:
        print(f"{name:<62} {1000 * v:>15.2f}")
    print(
        f"receptive fields of the inverse model (summed over the 7 outputs): posture-biased "
        f"{sb['rfs']} after (b), {sb['rfs_from_scratch']} from scratch; unbiased "
        f"{su['rfs']} / {su['rfs_from_scratch']}"
    )
    print(
        "posture experiment: mean distance to the preferred posture during the test "
        f"{post['posture_distance_biased_rad']:.3f} rad biased, "
        f"{post['posture_distance_unbiased_rad']:.3f} rad unbiased, "
        f"{post['posture_distance_reference_rad']:.3f} rad with the true Jacobian "
        f"(start {np.linalg.norm(post['posture'] - theta0):.3f} rad); bias learned into the "
        f"RFs: {post_l['posture_distance_biased_rad']:.3f} rad"
    )
    print(
        "timings [s]: "
        + ", ".join(f"{k} {v:.1f}" for k, v in biased.timings.items())
        + f" (posture-biased); total {total:.1f}"
    )
    third = sb["rms_from_scratch_by_minute_m"]
    out = {
        **sb,
        "learner": "posture-biased (theta_p = start posture, null-space mode)",
        "unbiased": su,
        "rms_true_jacobian_m": ref.rms(),
        "posture_experiment": {
            "rms_biased_m": post["rms_m"],
            "rms_unbiased_m": post["rms_unbiased_m"],
            "posture_distance_biased_rad": post["posture_distance_biased_rad"],
            "posture_distance_unbiased_rad": post["posture_distance_unbiased_rad"],
            "posture_distance_reference_rad": post["posture_distance_reference_rad"],
            "learned_mode_rms_m": post_l["rms_m"],
            "learned_mode_posture_distance_rad": post_l["posture_distance_biased_rad"],
        },
        "settings": biased.settings,
        "timings_s": {**biased.timings, "total": total},
        "targets_met": bool(
            sb["rms_after_figure8_m"] <= 0.01 and len(third) >= 3 and third[2] <= 0.02
        ),
    }
    print(json.dumps(out, default=float))


if __name__ == "__main__":
    main()
