"""Benchmark: on-line inverse kinematics learning on the humanoid's right arm (Figure 3).

Runs :func:`dmp_lwppr.experiments.ik_experiments.figure3_experiment` on the 7-DoF right arm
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

Each error is also split into its part in the figure's plane and its part along the
plane's normal (``*_in_plane_m``, ``*_out_of_plane_m``). Case (c) is repeated for the
seeds ``--scratch-seeds`` (default 0-4: learner and exploration), test after every minute
(``rms_from_scratch_by_seed_m``).

Prints a table, then one JSON object on the last line with ``rms_after_random_m``,
``rms_after_figure8_m``, ``rms_from_scratch_by_minute_m`` (list), ``rfs`` and more.
Targets: (b) <= 0.01 m and below (a); (c) after 3 minutes <= 0.02 m on every seed. Run with ``OMP_NUM_THREADS=1``.

The learners of (a)-(c) have a local inverse affine in the posture within each receptive
field (``--local-inverse affine``, the default here); ``--local-inverse constant`` is the
paper's constant local inverse (the library's default, the figures before decision 26 of
``docs/decisions.md``). The posture experiment uses the constant one.

Usage: ``python benchmarks/inverse_kinematics.py [--quick] [--seed N] [--local-inverse K]``
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from dmp_lwppr.experiments.ik_arm import humanoid_right_arm
from dmp_lwppr.experiments.ik_experiments import figure3_experiment, learn_from_scratch
from dmp_lwppr.experiments.ik_learner import JacobianPseudoInverse, LearnedInverseKinematics
from dmp_lwppr.experiments.ik_posture import posture_experiment
from dmp_lwppr.experiments.ik_tracking import track
from dmp_lwppr.experiments.ik_training import Exploration


def _rows(label: str, s: dict) -> list[tuple[str, float]]:
    rows = [
        (f"{label} (a) after random training", s["rms_after_random_m"]),
        (f"{label}     in the figure's plane", s["rms_after_random_in_plane_m"]),
        (f"{label}     out of the plane", s["rms_after_random_out_of_plane_m"]),
        (f"{label} (b) + on-line on the figure-8", s["rms_after_figure8_m"]),
        (f"{label}     in the figure's plane", s["rms_after_figure8_in_plane_m"]),
        (f"{label}     out of the plane", s["rms_after_figure8_out_of_plane_m"]),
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


def _scratch_by_seed(
    kin, theta0, path, phases: dict, seeds: list[int], sb: dict, local_inverse: str
) -> dict:
    """(c) on several seeds (learner, exploration), the posture-biased learner, by minute."""
    out: dict[str, list[float]] = {}
    for sd in seeds:
        if sd == phases["seed"]:
            out[str(sd)] = sb["rms_from_scratch_by_minute_m"]
            continue
        _, tests, _times = learn_from_scratch(
            kin,
            LearnedInverseKinematics(kin.n_joints, posture=theta0, local_inverse=local_inverse),
            path,
            theta0=theta0,
            minutes=phases["scratch_minutes"],
            test_every=60.0,
            test_seconds=2 * path.period,
            exploration=Exploration(speed=0.3, seed=sd + 1),
        )
        out[str(sd)] = [r.rms() for r in tests]
    return out


def _print_table(path, theta0, ref, sb: dict, su: dict, post: dict, post_l: dict) -> None:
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


def _summary(sb: dict, su: dict, ref, post: dict, post_l: dict, biased, total: float,
             scratch_by_seed: dict) -> dict:  # fmt: skip
    """The JSON object of the last line."""
    third = sb["rms_from_scratch_by_minute_m"]
    last_by_seed = [vals[-1] for vals in scratch_by_seed.values()]
    return {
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
        "rms_from_scratch_by_seed_m": scratch_by_seed,
        "rms_from_scratch_final_max_m": max(last_by_seed),
        "figure8_lowers_error": bool(sb["rms_after_figure8_m"] < sb["rms_after_random_m"]),
        "figure8_lowers_in_plane_error": bool(
            sb["rms_after_figure8_in_plane_m"] < sb["rms_after_random_in_plane_m"]
        ),
        "targets_met": bool(
            sb["rms_after_figure8_m"] <= 0.01
            and len(third) >= 3
            and max(last_by_seed) <= 0.02
            and sb["rms_after_figure8_m"] < sb["rms_after_random_m"]
        ),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="shorter phases (smoke run)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--scratch-seeds", default="0,1,2,3,4", help="seeds of the from-scratch case (c)"
    )
    ap.add_argument(
        "--local-inverse",
        default="affine",
        choices=["affine", "constant"],
        help="local inverse of each RF (constant: the paper's, the figures before issue 13)",
    )
    args = ap.parse_args()
    li = {"local_inverse": args.local_inverse}
    scratch_seeds = [int(x) for x in args.scratch_seeds.split(",") if x.strip()]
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
        kin, path, theta0=theta0, learner_params={"posture": theta0, **li}, **phases
    )
    unbiased = figure3_experiment(kin, path, theta0=theta0, learner_params=li, **phases)
    # the posture experiment keeps the constant local inverse (decision 26)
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
    scratch_by_seed = _scratch_by_seed(
        kin, theta0, path, phases, scratch_seeds, sb, args.local_inverse
    )
    total = time.perf_counter() - t_start

    _print_table(path, theta0, ref, sb, su, post, post_l)
    print(
        "timings [s]: "
        + ", ".join(f"{k} {v:.1f}" for k, v in biased.timings.items())
        + f" (posture-biased); total {total:.1f}"
    )
    print(
        "(c) from scratch, test RMS [mm] after each minute, by seed: "
        + "; ".join(
            f"seed {k}: " + ", ".join(f"{1000 * v:.1f}" for v in vals)
            for k, vals in scratch_by_seed.items()
        )
    )
    out = _summary(sb, su, ref, post, post_l, biased, total, scratch_by_seed)
    out["local_inverse"] = args.local_inverse
    print(json.dumps(out, default=float))


if __name__ == "__main__":
    main()
