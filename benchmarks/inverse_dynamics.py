"""Benchmark: on-line inverse dynamics learning on the humanoid (paper section 3.1, Fig. 2).

Protocol (``dmp_lwppr.inverse_dynamics``): the right hand of the 32-joint humanoid tracks
an upright 0.1 m x 0.2 m figure-8 in front of the chest under a computed-torque
controller with low PD gains (4 Hz natural frequency per joint). Every controller is
tested on the same fixed figure-8 at 2 Hz, started on the trajectory, for 2.5 s (five
traversals); the figure is the Cartesian RMS of the hand over t >= 0.5 s, in metres.

- ``pd_only``: no feedforward; ``exact_model``: ``mj_inverse`` of the simulated model;
  ``rigid_body_wrong``: ``mj_inverse`` of a copy with all masses and inertias +20 %;
- ``lwppr_<T>s``: the LWPPR model after T seconds of on-line learning (500 Hz control,
  one update per control step) on the pseudo-randomly drifting figure-8, frozen for the
  test.

``lookup_hz`` / ``update_hz``: single-sample ``predict`` / ``partial_fit`` calls from
Python through ``OnlineInverseDynamics`` (96 inputs), measured in the training loop.

Run: ``OMP_NUM_THREADS=1 python benchmarks/inverse_dynamics.py`` (about N minutes);
``--train-seconds 20`` for a shorter run. The last line printed is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from dmp_lwppr import inverse_dynamics as idn  # noqa: E402


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--train-seconds", type=float, default=60.0)
    ap.add_argument(
        "--outputs",
        choices=("chain", "all"),
        default="chain",
        help="torques learned: the hand's kinematic chain (torso + right arm) or all 32",
    )
    args = ap.parse_args(argv)
    t_start = time.perf_counter()
    ex = idn.humanoid_experiment(train_seconds=args.train_seconds)
    joints = ex.joints
    outputs = ex.hand_chain() if args.outputs == "chain" else None
    print(
        f"humanoid: {joints.n} actuated joints, {3 * joints.n} learner inputs, "
        f"{joints.n if outputs is None else len(outputs)} torques learned; "
        f"control {1 / ex.train.dt:.0f} Hz; test figure-8 {ex.test_task.width} x "
        f"{ex.test_task.height} m at {ex.test_task.frequency} Hz; setup "
        f"{time.perf_counter() - t_start:.1f} s",
        flush=True,
    )
    result: dict[str, float | int | str] = {}
    rows = []
    for name, ff in ex.baselines().items():
        run = idn.run_tracking(ex.model, ex.test, controller=ff, gains=ex.gains)
        result[name] = run.rms(0.5)
        rows.append((name, run.rms(0.5)))
        print(f"  {name:18s} {1000 * run.rms(0.5):8.2f} mm", flush=True)
    learner = ex.make_learner(outputs=outputs)
    checkpoints = tuple(c for c in (10.0, 20.0, 30.0, 60.0) if c <= args.train_seconds)

    def progress(sec: float, rms: float) -> None:
        print(
            f"  lwppr after {sec:4.0f} s  {1000 * rms:8.2f} mm   "
            f"({learner.n_receptive_fields} RFs, {time.perf_counter() - t_start:.0f} s)",
            flush=True,
        )

    curve = idn.learning_curve(
        ex.model,
        train=ex.train,
        test=ex.test,
        gains=ex.gains,
        learner=learner,
        checkpoints=checkpoints,
        progress=progress,
    )
    for c in checkpoints:
        key = f"lwppr_{int(c)}s"
        result[key] = curve.rms[c]
        rows.append((key, curve.rms[c]))
    result["n_inputs"] = 3 * joints.n
    result["n_outputs"] = joints.n if outputs is None else len(outputs)
    result["lookup_hz"] = curve.n_updates / curve.lookup_seconds
    result["update_hz"] = curve.n_updates / curve.update_seconds
    result["rfs"] = learner.n_receptive_fields
    result["control_hz"] = 1.0 / ex.train.dt
    result["test_frequency_hz"] = ex.test_task.frequency
    result["wall_seconds"] = time.perf_counter() - t_start

    print()
    print(f"{'controller':18s} {'RMS (mm)':>9s} {'/ exact':>8s}")
    for name, rms in rows:
        print(f"{name:18s} {1000 * rms:9.2f} {rms / result['exact_model']:8.1f}")
    print(
        f"lookup {result['lookup_hz']:.0f} Hz, update {result['update_hz']:.0f} Hz "
        f"(paper: 480 Hz, 70 Hz), {result['rfs']} RFs, {result['n_inputs']} inputs, "
        f"{result['n_outputs']} outputs"
    )
    print(
        json.dumps({k: (float(v) if isinstance(v, np.floating) else v) for k, v in result.items()})
    )
    sys.stdout.flush()
    return result


if __name__ == "__main__":
    main()
