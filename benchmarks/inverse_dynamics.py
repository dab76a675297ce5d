"""Benchmark: on-line inverse dynamics learning on the humanoid (paper section 3.1, Fig. 2).

Protocol (``dmp_lwppr.inverse_dynamics``): the right hand of the 32-joint humanoid tracks
an upright 0.1 m x 0.2 m figure-8 in front of the chest under a computed-torque
controller with low PD gains (4 Hz natural frequency per joint), 500 Hz control. Every
controller is tested on the same fixed figure-8 at 2 Hz, started on the trajectory, for
2.5 s (five traversals); the figure is the Cartesian RMS of the hand over t >= 0.5 s, in
metres.

- ``pd_only``: no feedforward; ``exact_model``: ``mj_inverse`` of the simulated model;
  ``rigid_body_wrong``: ``mj_inverse`` of a copy with all masses and inertias +20 %;
- ``lwppr_<T>s``: the LWPPR model after T seconds of on-line learning (one update per
  control step) on the pseudo-randomly drifting figure-8, frozen for the test, with the
  settings ``HUMANOID_LEARNER``: inputs q, qd, qdd of all 32 joints (96), outputs the
  torques of the 10 joints of the hand's chain (torso, right arm);
- ``chain_inputs.*``: the same with ``CHAIN_LEARNER``, inputs only the 30 of those 10
  joints (skip with ``--no-chain-inputs``).

``lookup_hz`` / ``update_hz``: single-sample ``predict`` / ``partial_fit`` calls per second
from Python through ``OnlineInverseDynamics`` after the 60 s of training (2000 calls
each on the samples of the last test run); ``*_in_loop``: the same calls timed inside the
closed training loop (between MuJoCo steps, so with colder caches).

Run: ``OMP_NUM_THREADS=1 python benchmarks/inverse_dynamics.py`` (a few minutes).
The last line printed is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from dmp_lwppr import inverse_dynamics as idn  # noqa: E402


def _curve(ex: idn.Experiment, settings: dict, checkpoints, label: str, t0: float):
    learner = ex.make_learner(**settings)

    def progress(sec: float, rms: float) -> None:
        print(
            f"  {label} after {sec:4.0f} s  {1000 * rms:8.2f} mm   "
            f"({learner.n_receptive_fields} RFs, {time.perf_counter() - t0:.0f} s)",
            flush=True,
        )

    curve = ex.learning_curve(learner, checkpoints, progress)
    return learner, curve


def call_rates(learner: idn.OnlineInverseDynamics, run: idn.TrackingResult, n: int = 2000):
    """Single-sample ``predict`` and ``update`` calls per second on the samples of ``run``.

    Timed after training, on a quiet loop (``run`` is a test-pattern run; the updates
    continue training on its measured samples). Returns ``(lookup_hz, update_hz)``.
    """
    m = len(run.t)
    learner.predict(run.q[0], run.qd[0], run.qdd[0])
    t0 = time.perf_counter()
    for i in range(n):
        k = i % m
        learner.predict(run.q[k], run.qd[k], run.qdd[k])
    lookup = n / (time.perf_counter() - t0)
    t0 = time.perf_counter()
    for i in range(n):
        k = i % m
        learner.update(run.q[k], run.qd[k], run.qdd[k], run.tau[k])
    update = n / (time.perf_counter() - t0)
    return lookup, update


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--train-seconds", type=float, default=60.0)
    ap.add_argument("--no-chain-inputs", action="store_true", help="skip the 30-input alternative")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    ex = idn.humanoid_experiment(train_seconds=args.train_seconds)
    print(
        f"humanoid: {ex.joints.n} actuated joints, control {1 / ex.train.dt:.0f} Hz; test "
        f"figure-8 {ex.test_task.width} x {ex.test_task.height} m at "
        f"{ex.test_task.frequency} Hz; setup {time.perf_counter() - t0:.1f} s",
        flush=True,
    )
    result: dict[str, float | int] = {}
    rows: list[tuple[str, float]] = []
    for name, ff in ex.baselines().items():
        rms = idn.run_tracking(ex.model, ex.test, controller=ff, gains=ex.gains).rms(0.5)
        result[name] = rms
        rows.append((name, rms))
        print(f"  {name:18s} {1000 * rms:8.2f} mm", flush=True)
    checkpoints = tuple(c for c in (10.0, 20.0, 30.0, 60.0) if c <= args.train_seconds)

    learner, curve = _curve(ex, idn.HUMANOID_LEARNER, checkpoints, "lwppr", t0)
    for c in checkpoints:
        result[f"lwppr_{int(c)}s"] = curve.rms[c]
        rows.append((f"lwppr_{int(c)}s", curve.rms[c]))
    result["n_inputs"] = learner.n_inputs
    result["n_outputs"] = int(learner.outputs.size)
    result["rfs"] = learner.n_receptive_fields
    result["lookup_hz_in_loop"] = curve.n_updates / curve.lookup_seconds
    result["update_hz_in_loop"] = curve.n_updates / curve.update_seconds
    result["lookup_hz"], result["update_hz"] = call_rates(learner, curve.tests[checkpoints[-1]])
    summary = [
        f"lwppr: {learner.n_inputs} inputs, {learner.outputs.size} outputs, "
        f"{result['rfs']} RFs; lookup {result['lookup_hz']:.0f} Hz, update "
        f"{result['update_hz']:.0f} Hz (in the control loop: "
        f"{result['lookup_hz_in_loop']:.0f} Hz, {result['update_hz_in_loop']:.0f} Hz)"
    ]

    if not args.no_chain_inputs:
        learner, curve = _curve(ex, idn.CHAIN_LEARNER, checkpoints, "chain_inputs", t0)
        for c in checkpoints:
            result[f"chain_inputs.lwppr_{int(c)}s"] = curve.rms[c]
            rows.append((f"chain_inputs.lwppr_{int(c)}s", curve.rms[c]))
        result["chain_inputs.n_inputs"] = learner.n_inputs
        result["chain_inputs.rfs"] = learner.n_receptive_fields
        lookup, update = call_rates(learner, curve.tests[checkpoints[-1]])
        result["chain_inputs.lookup_hz"], result["chain_inputs.update_hz"] = lookup, update
        summary.append(
            f"chain_inputs: {learner.n_inputs} inputs, {learner.outputs.size} outputs, "
            f"{result['chain_inputs.rfs']} RFs; lookup {lookup:.0f} Hz, update {update:.0f} Hz"
        )
    result["control_hz"] = 1.0 / ex.train.dt
    result["test_frequency_hz"] = ex.test_task.frequency
    result["wall_seconds"] = time.perf_counter() - t0

    print()
    print(f"{'controller':26s} {'RMS (mm)':>9s} {'/ exact':>8s}")
    for name, rms in rows:
        print(f"{name:26s} {1000 * rms:9.2f} {rms / result['exact_model']:8.1f}")
    print("\n".join(summary) + "  (paper: lookup 480 Hz, update 70 Hz)")
    print(
        json.dumps({k: (float(v) if isinstance(v, np.floating) else v) for k, v in result.items()})
    )
    return result


if __name__ == "__main__":
    main()
