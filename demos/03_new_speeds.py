"""New speeds (paper section 3.3): the same swing at half and double speed.

Speed is a change of the time constant tau alone, so the slower and faster rollouts must be
the original stretched or compressed in time, ``y_{tau'}(t) = y_tau(t tau / tau')``. Prints
the largest deviation (fraction of each joint's range) and the durations.

    python demos/03_new_speeds.py [--rerun speeds.rrd]
"""

from _common import forehand, parser

from dmp_lwppr.tennis.showcase import time_scaling_error


def main() -> None:
    args = parser(__doc__.splitlines()[0]).parse_args()
    demo, prim = forehand()
    base = prim.rollout()
    rollouts = {"reproduction": base}
    print(f"{'speed':>6s} {'duration (s)':>12s} {'max deviation / range':>22s}")
    for speed in (0.5, 0.75, 1.5, 2.0, 3.0):
        traj = prim.rollout(speed=speed)
        err = time_scaling_error(base, traj)
        print(f"{speed:6.2f} {traj.t[-1] - traj.t[0]:12.3f} {err:22.2e}")
        rollouts[f"speed x{speed:g}"] = traj
    if args.rerun:
        from dmp_lwppr.viz import write_recording

        write_recording(args.rerun, demonstration=demo, primitive=prim, rollouts=rollouts)
        print(f"wrote {args.rerun}")


if __name__ == "__main__":
    main()
