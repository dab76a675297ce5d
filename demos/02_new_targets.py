"""Re-use for new targets (paper section 3.3, Figure 4): hit balls at new places.

For balls from the ball machine whose contact points spread +-0.5 m sideways, +-0.3 m in
height and +-0.2 m in depth around the demonstrated one, the aiming planner solves for the
primitive's goals, start, timing and speed (the rollout is affine in goal and start) so
that the ball is sent over the net to the default target; the swing is simulated in
MuJoCo with the ball (restitution model only, no rehearsal). Also
checks the spatial invariance that makes this work: for a proportional joint, a new goal
scales the movement exactly, ``y_g'(t) - y0 = (g' - y0) / (g - y0) (y_g(t) - y0)``.

    python demos/02_new_targets.py [--balls 5] [--seed 1] [--rerun new_targets.rrd]
"""

import numpy as np
from _common import forehand, parser

from dmp_lwppr.sim import humanoid as sim
from dmp_lwppr.tennis import aim, court, machine


def main() -> None:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--balls", type=int, default=5)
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
    t_c = float(demo.metadata["contact_time"])
    model = sim.load_humanoid()
    target = court.to_world(court.DEFAULT_TARGET)
    swing = aim.AffineSwing(prim, aim.AIM_JOINTS)
    hits = in_court = 0
    results, labels = [], []
    print(f"{'ball':>4s} {'dx (m)':>7s} {'dy (m)':>7s} {'dz (m)':>7s}  result  landing error (m)")
    for i, feed in enumerate(machine.sample_feeds(contact, args.balls, args.seed)):
        plan, res, _ = aim.plan_and_rehearse(prim, feed, target, contact_time=t_c, model=model,
                                             swing=swing, rehearsals=0)  # fmt: skip
        hit = res.contact is not None
        hits += hit
        inside = hit and res.outcome.in_court
        in_court += inside
        err = (
            np.linalg.norm(res.outcome.landing - target)
            if hit and res.outcome.landing is not None
            else np.nan
        )
        d = feed.contact_point - contact
        result = "MISS" if not hit else ("in  " if inside else "out ")
        print(f"{i + 1:4d} {d[0]:+7.3f} {d[1]:+7.3f} {d[2]:+7.3f}  {result}    {err:.2f}")
        results.append(res)
        labels.append(f"ball_{i + 1}")
    print(f"hit rate: {hits}/{args.balls} = {hits / args.balls:.0%}")
    print(f"in court: {in_court}/{args.balls} = {in_court / args.balls:.0%}")
    if args.rerun:
        from dmp_lwppr.viz import SceneReplay, write_recording

        write_recording(args.rerun, demonstration=demo, primitive=prim,
                        rollouts={"reproduction": base},
                        scene=[SceneReplay.from_sim(r, model, label=lab)
                               for r, lab in zip(results[:3], labels[:3], strict=False)])  # fmt: skip
        print(f"wrote {args.rerun}")


if __name__ == "__main__":
    main()
