"""Forehand benchmark: fit a primitive to the teacher's demo, return N incoming balls.

    OMP_NUM_THREADS=1 python benchmarks/forehand.py --balls 50 --seed 0

Per ball: a contact point drawn uniformly within +-5 cm forward, +-30 cm sideways and
+-20 cm in height around the demonstrated one; :func:`dmp_lwppr.tennis.plan_forehand`
chooses the goal, the primitive rolls out at it, the humanoid tracks the rollout in MuJoCo
(:func:`dmp_lwppr.sim.run_trajectory`, headless, no rendering) with the ball launched to
pass the contact point at the planned time, and the first racket-ball contact is detected.

Printed: one row per ball, then a summary; the last line is one JSON object with
``hit_rate`` (fraction of balls touched by the string bed), ``mean_miss_m`` (distance
between the simulated racket centre and the ball's planned ballistic position at the
planned contact time), ``plan_miss_m`` (the same, kinematic, from the plan),
``tracking_rms_rad`` (RMS over balls of the per-swing joint tracking RMS, over the
rollout's duration, impact included), ``tracking_rms_max_rad``,
``tracking_rms_before_contact_rad`` (the same up to the first contact), ``realtime_factor``
(simulated time / wall time of the simulation loops), ``returned_rate`` (ball leaves the
racket towards the net), ``unreachable`` (balls the planner refused) and timings.
"""

from __future__ import annotations

import argparse
import importlib.resources
import json
import time

import numpy as np

from dmp_lwppr import sim, tennis
from dmp_lwppr.primitive import Primitive
from dmp_lwppr.recording import Demonstration


def main(argv: list[str] | None = None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--balls", type=int, default=50)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--demo", default=None, help="demonstration file (default: shipped)")
    p.add_argument("--speed", type=float, default=1.0)
    p.add_argument("--joints", default=",".join(tennis.GOAL_JOINTS),
                   help="comma-separated joints whose goals are planned")  # fmt: skip
    p.add_argument("--frames", default=None,
                   help="folder: PNG frames and filmstrip of the first ball (not timed)")  # fmt: skip
    p.add_argument("--quiet", action="store_true", help="no per-ball table")
    args = p.parse_args(argv)

    path = args.demo or str(importlib.resources.files("dmp_lwppr.data") / "forehand_demo.h5")
    demo = Demonstration.load(path)
    model = sim.load_humanoid()
    t0 = time.perf_counter()
    prim = Primitive.fit(demo.t, demo.positions, joint_names=demo.joint_names)
    fit_s = time.perf_counter() - t0
    t_c = float(demo.metadata["contact_time"])
    p_c = np.array([demo.metadata[k] for k in ("contact_x", "contact_y", "contact_z")])

    joints = tuple(j.strip() for j in args.joints.split(",") if j.strip())
    rng = np.random.default_rng(args.seed)
    lo, hi = np.array([-0.05, -0.30, -0.20]), np.array([0.05, 0.30, 0.20])
    rows = []
    hits = returned = unreachable = 0
    misses, plan_misses, rms, rms_pre = [], [], [], []
    sim_time = wall = plan_s = 0.0
    if not args.quiet:
        print(f"{'ball':>4} {'dx':>6} {'dy':>6} {'dz':>6} {'plan_mm':>8} {'miss_mm':>8} "
              f"{'rms_mrad':>8} {'hit':>4} {'t_hit':>6} {'vx_out':>6}")  # fmt: skip
    for i in range(args.balls):
        off = rng.uniform(lo, hi)
        target = p_c + off
        t1 = time.perf_counter()
        try:
            plan = tennis.plan_forehand(prim, target, contact_time=t_c, speed=args.speed,
                                        model=model, joints=joints)  # fmt: skip
        except ValueError as exc:
            unreachable += 1
            print(f"{i:4d} unreachable: {exc}")
            continue
        plan_s += time.perf_counter() - t1
        res = sim.run_trajectory(plan.trajectory, ball=plan.launch, model=model)
        sim_time += res.t[-1] + model.opt.timestep
        wall += res.wall_time
        miss = res.ball_distance_at(plan.contact_time)
        hit = res.contact is not None
        hits += hit
        vx = res.contact.ball_velocity_after[0] if hit else float("nan")
        returned += hit and vx > 0
        misses.append(miss)
        plan_misses.append(plan.miss)
        rms.append(res.tracking_rms)
        before = res.t < (res.contact.time if hit else plan.contact_time)
        rms_pre.append(float(np.sqrt(np.mean(res.tracking_error[before] ** 2))))
        rows.append((i, *off, plan.miss, miss, res.tracking_rms, hit))
        if args.frames and len(rows) == 1:
            sim.render_frames(res, args.frames, camera="side", model=model)
        if not args.quiet:
            th = f"{res.contact.time:6.3f}" if hit else "     -"
            print(f"{i:4d} {off[0]:6.3f} {off[1]:6.3f} {off[2]:6.3f} {1e3 * plan.miss:8.2f} "
                  f"{1e3 * miss:8.2f} {1e3 * res.tracking_rms:8.2f} {'yes' if hit else 'no':>4} "
                  f"{th} {vx:6.2f}")  # fmt: skip
    n = args.balls
    out = {
        "balls": n,
        "seed": args.seed,
        "hit_rate": hits / n,
        "returned_rate": returned / n,
        "unreachable": unreachable,
        "mean_miss_m": float(np.mean(misses)) if misses else float("nan"),
        "max_miss_m": float(np.max(misses)) if misses else float("nan"),
        "plan_miss_m": float(np.mean(plan_misses)) if plan_misses else float("nan"),
        "tracking_rms_rad": float(np.sqrt(np.mean(np.square(rms)))) if rms else float("nan"),
        "tracking_rms_max_rad": float(np.max(rms)) if rms else float("nan"),
        "tracking_rms_before_contact_rad": (
            float(np.sqrt(np.mean(np.square(rms_pre)))) if rms_pre else float("nan")
        ),
        "realtime_factor": sim_time / wall if wall else float("nan"),
        "fit_s": fit_s,
        "plan_ms_mean": 1e3 * plan_s / max(n - unreachable, 1),
    }
    print(f"hit rate {out['hit_rate']:.2f}, returned {out['returned_rate']:.2f}, "
          f"mean miss {1e3 * out['mean_miss_m']:.1f} mm, tracking RMS "
          f"{out['tracking_rms_rad']:.4f} rad, real-time factor {out['realtime_factor']:.1f}")  # fmt: skip
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
