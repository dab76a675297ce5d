"""One-shot imitation (paper section 3.3): fit the forehand from one demonstration.

Prints the reproduction error of every moving joint (RMS over the movement divided by the
joint's range of motion) of the primitive replayed on its own goal and duration.

    python demos/01_one_shot_imitation.py [--rerun forehand_fit.rrd]
"""

import time

import numpy as np
from _common import forehand, moving, parser

from dmp_lwppr.primitive.dmp import reproduction_errors


def main() -> None:
    args = parser(__doc__.splitlines()[0]).parse_args()
    t0 = time.perf_counter()
    demo, prim = forehand()
    fit_s = time.perf_counter() - t0
    repro = prim.rollout()
    _, err = reproduction_errors(prim, demo.t, demo.positions)
    mask = moving(demo)
    print(f"{demo.n_joints} joints, {demo.n_samples} samples; fit in {fit_s * 1e3:.0f} ms")
    print(f"{'joint':18s} {'range (rad)':>11s} {'RMS/range':>10s}  RFs")
    for j in np.flatnonzero(mask):
        rng = np.ptp(demo.positions[:, j])
        nrf = prim.regressors[j].n_receptive_fields_
        print(f"{demo.joint_names[j]:18s} {rng:11.4f} {err[j]:10.3%}  {nrf}")
    worst = int(np.flatnonzero(mask)[np.argmax(err[mask])])
    print(f"worst joint: {demo.joint_names[worst]} at {err[worst]:.3%} of its range")
    print(f"mean over moving joints: {np.mean(err[mask]):.3%}")
    if args.rerun:
        from dmp_lwppr.viz import write_recording

        write_recording(args.rerun, demonstration=demo, primitive=prim,
                        rollouts={"reproduction": repro})  # fmt: skip
        print(f"wrote {args.rerun}")


if __name__ == "__main__":
    main()
