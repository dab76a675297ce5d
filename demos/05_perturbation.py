"""A perturbation during the movement (paper section 3.3: a globally stable attractor).

Runs the primitive as a controller loop and, at 30% of the movement, pushes every moving
joint 0.15 rad away and holds it there for 0.1 s (as a collision or a hand on the arm
would). The dynamical system pulls the movement back; the goal is still reached. Prints
the deviation at the end of the hold, how long the system takes to come back within 0.01 rad of the unperturbed rollout, and the final distance to the goal.

    python demos/05_perturbation.py [--rerun perturbation.rrd]
"""

import numpy as np
from _common import forehand, moving, parser

from dmp_lwppr import Trajectory


def main() -> None:
    args = parser(__doc__.splitlines()[0]).parse_args()
    demo, prim = forehand()
    mask = moving(demo)
    dt = 0.002
    t_push, hold = 0.3 * prim.tau, 0.1
    ref = prim.rollout(dt=dt, duration=2.0 * prim.tau)
    state = prim.start()
    ts, ys = [0.0], [state.y]
    held = None
    while state.t < 2.0 * prim.tau - dt / 2:
        if held is None and state.t >= t_push - dt / 2:
            held = state.y + np.where(mask, 0.15, 0.0)
        if held is not None and state.t < t_push + hold:
            state.perturb(y=held)  # clamp: the arm is held away from its plan
        state.step(dt)
        ts.append(state.t)
        ys.append(state.y)
    t, y = np.array(ts), np.array(ys)
    ref_y = np.stack([np.interp(t, ref.t, ref.y[:, j]) for j in range(prim.n_joints)], axis=1)
    dev = np.max(np.abs(y - ref_y)[:, mask], axis=1)
    after = t >= t_push + hold
    back = t[after][np.argmax(dev[after] < 0.01)] - (t_push + hold)
    print(f"push of 0.15 rad at t = {t_push:.3f} s, held {hold:.2f} s")
    print(f"largest deviation from the unperturbed swing: {dev.max():.3f} rad")
    print(f"back within 0.01 rad of it {back:.3f} s after release")
    print(
        f"distance to the goal at t = {t[-1]:.2f} s: {np.max(np.abs(y[-1] - prim.goal)):.2e} rad"
    )
    if args.rerun:
        from dmp_lwppr.viz import write_recording

        yd = np.gradient(y, t, axis=0)
        traj = Trajectory(
            t=t, y=y, yd=yd, ydd=np.gradient(yd, t, axis=0), joint_names=prim.joint_names
        )
        write_recording(args.rerun, demonstration=demo, primitive=prim,
                        rollouts={"reproduction": ref, "perturbed": traj})  # fmt: skip
        print(f"wrote {args.rerun}")


if __name__ == "__main__":
    main()
