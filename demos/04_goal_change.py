"""A goal changed during the movement (paper section 3.3: the attractor follows the goal).

Runs the primitive as a controller loop (``Primitive.start`` / ``step``) and moves the goal
of the shoulder and trunk joints at 40% of the movement, as when the ball's predicted
position is updated mid-swing. Prints the largest jump of position and velocity at the
switch (continuity) and the final distance to the new goal (convergence).

    python demos/04_goal_change.py [--rerun goal_change.rrd]
"""

import numpy as np
from _common import forehand, parser

from dmp_lwppr import Trajectory


def main() -> None:
    args = parser(__doc__.splitlines()[0]).parse_args()
    demo, prim = forehand()
    dt = 0.002
    switch_at = 0.4 * prim.tau
    new_goal = {"torso_rot": prim.goal[prim.joint_names.index("torso_rot")] + 0.25,
                "r_shoulder_flex": prim.goal[prim.joint_names.index("r_shoulder_flex")] - 0.2}  # fmt: skip
    state = prim.start()
    t, y, yd, ydd = [0.0], [state.y], [state.yd], [state.ydd]
    jump_y = jump_yd = 0.0
    while state.t < 2.0 * prim.tau:
        if abs(state.t - switch_at) < dt / 2:
            before_y, before_yd = state.y, state.yd
            state.set_goal(new_goal)
            jump_y = float(np.max(np.abs(state.y - before_y)))
            jump_yd = float(np.max(np.abs(state.yd - before_yd)))
        state.step(dt)
        t.append(state.t)
        y.append(state.y)
        yd.append(state.yd)
        ydd.append(state.ydd)
    y_end = y[-1]
    err = max(abs(y_end[prim.joint_names.index(n)] - g) for n, g in new_goal.items())
    print(f"goal changed at t = {switch_at:.3f} s on {', '.join(new_goal)}")
    print(f"jump at the switch: position {jump_y:.2e} rad, velocity {jump_yd:.2e} rad/s")
    print(f"distance to the new goal at t = {state.t:.2f} s: {err:.2e} rad")
    if args.rerun:
        from dmp_lwppr.viz import write_recording

        traj = Trajectory(t=np.array(t), y=np.array(y), yd=np.array(yd), ydd=np.array(ydd),
                          joint_names=prim.joint_names)  # fmt: skip
        write_recording(args.rerun, demonstration=demo, primitive=prim,
                        rollouts={"reproduction": prim.rollout(), "goal changed": traj})  # fmt: skip
        print(f"wrote {args.rerun}")


if __name__ == "__main__":
    main()
