"""Re-use for new targets (paper section 3.3, Figure 4): hit balls at new places.

For balls whose contact points are spread +-30 cm sideways and +-20 cm in height around the
demonstrated one, the primitive's goal is solved for (the rollout is affine in the goal),
the swing simulated in MuJoCo with the ball, and the racket-ball contact detected. Also
checks the spatial invariance that makes this work: for a proportional joint, a new goal
scales the movement exactly, ``y_g'(t) - y0 = (g' - y0) / (g - y0) (y_g(t) - y0)``.

    python demos/02_new_targets.py [--balls 10] [--seed 1] [--rerun new_targets.rrd]
"""

import numpy as np
from _common import forehand, parser

from dmp_lwppr import sim, tennis
from dmp_lwppr.showcase import ball_targets


def main() -> None:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--balls", type=int, default=10)
    p.add_argument("--seed", type=int, default=1)
    args = p.parse_args()
    demo, prim = forehand()

    # spatial invariance, exact: scale the goal of every proportional joint by 1.3
    base = prim.rollout()
    prop = np.array([pol == "proportional" for pol in prim.policies])
    goal = prim.goal.copy()
    goal[prop] = prim.y0[prop] + 1.3 * (prim.goal[prop] - prim.y0[prop])
    scaled = prim.rollout(goal=goal)
    expected = prim.y0 + 1.3 * (base.y - prim.y0)
    dev = np.max(np.abs(scaled.y[:, prop] - expected[:, prop]) / np.abs(base.y[:, prop]).max())
    print(f"goal x1.3 on {prop.sum()} proportional joints: max deviation from the scaled "
          f"original {dev:.1e} (relative)")  # fmt: skip

    contact = np.array([float(demo.metadata[f"contact_{a}"]) for a in "xyz"])
    model = sim.load_humanoid()
    hits, results, labels = 0, [], []
    print(f"{'ball':>4s} {'dy (m)':>7s} {'dz (m)':>7s}  result  racket-ball (cm)")
    for i, target in enumerate(ball_targets(contact, args.balls, args.seed)):
        plan = tennis.plan_forehand(prim, target, contact_time=float(demo.metadata["contact_time"]),
                                    model=model, on_unreachable="warn")  # fmt: skip
        res = sim.run_trajectory(plan.trajectory, ball=plan.launch, model=model)
        hit = res.contact is not None
        hits += hit
        d = target - contact
        print(f"{i + 1:4d} {d[1]:+7.3f} {d[2]:+7.3f}  {'hit ' if hit else 'MISS'}    "
              f"{res.ball_distance_at(plan.contact_time) * 100:.1f}")  # fmt: skip
        results.append(res)
        labels.append(f"ball_{i + 1}")
    print(f"hit rate: {hits}/{args.balls} = {hits / args.balls:.0%}")
    if args.rerun:
        from dmp_lwppr.viz import SceneReplay, write_recording

        write_recording(args.rerun, demonstration=demo, primitive=prim,
                        rollouts={"reproduction": base},
                        scene=[SceneReplay.from_sim(r, model, label=lab)
                               for r, lab in zip(results[:3], labels[:3], strict=False)])  # fmt: skip
        print(f"wrote {args.rerun}")


if __name__ == "__main__":
    main()
