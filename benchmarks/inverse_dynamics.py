"""Benchmark: on-line inverse dynamics learning on the humanoid (paper section 3.1, Fig. 2).

Protocol (``dmp_lwppr.experiments.inverse_dynamics``): computed-torque control of the 32-joint
humanoid with low PD gains (4 Hz natural frequency per joint), 500 Hz control, LWPPR
learning the feedforward on line (one update per control step) from the measured
``(q, qd, qdd)`` (96 inputs) and applied torques of **all 32 joints** (``n_outputs``),
while a pseudo-randomly drifting version of the task is performed; learning is frozen
every 10 s and the fixed test pattern is performed (started on the trajectory). Two tasks:

- ``figure8`` (the paper's): the right hand draws an upright 0.1 m x 0.2 m figure-8 at 2 Hz
  in front of the chest; score: Cartesian RMS of the hand over t >= 0.5 s of 2.5 s (m);
- ``whole_body``: a squat of the (hanging) legs with a +-30 deg torso twist and arm swing,
  one per second; score: joint-space RMS over all 32 joints over t >= 0.5 s of 3.5 s (rad).

Baselines: ``pd_only``; ``exact_model`` (``mj_inverse`` of the simulated model);
``rigid_body_wrong`` (all masses and inertias +20 %); ``identified_rigid_body`` (the
rigid-body parameters, 10 per link plus rotor inertia and damping per joint, identified
by least squares from the same 60 s of measured training data the learner saw,
``dmp_lwppr.sim.identification``).

The learning curve and the identified model are measured for every training seed
(``--seeds``, default 0-4: the drift of the training pattern); the headline keys
(``lwppr_<T>s``, rates) are seed 0's. ``chain_inputs.*``: the former reduced learner
(``CHAIN_LEARNER``: inputs and outputs the 10 joints of the hand's chain), seed 0.
``lookup_hz_in_loop`` / ``update_hz_in_loop``: ``predict`` / ``update`` calls per second
of wall time spent in them inside the closed training loop (seed 0, whole 60 s;
``*_in_loop_cpu``: per second of the thread's CPU time, which a loaded machine does
not inflate);
``lookup_hz`` / ``update_hz``: the same calls in a quiet loop after training (2000 each
on the samples of the last test run).

Run: ``OMP_NUM_THREADS=1 python benchmarks/inverse_dynamics.py`` (about half an hour on a
quiet 2-core machine; ``--task figure8`` or ``--task whole_body`` for one task,
``--seeds 0`` for one seed, ``--quick`` for 20 s of learning and one seed; ``--learner
'{"slope_interval": 8}'`` overrides keys of the task's preset). The last line printed is
one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from dmp_lwppr.experiments import inverse_dynamics as idn  # noqa: E402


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


def _unit(ex: idn.Experiment) -> tuple[float, str]:
    return (1000.0, "mm") if ex.metric == "cartesian" else (1000.0, "mrad")


def _baselines(task: str, ex: idn.Experiment, out: dict, rows: list[tuple[str, float]]) -> None:
    """Print the set-up and score the baseline controllers into ``out`` and ``rows``."""
    scale, unit = _unit(ex)
    print(
        f"[{task}] {ex.joints.n} joints, control {1 / ex.train.dt:.0f} Hz, score "
        f"{ex.metric} RMS over t >= {ex.rms_from} s of {ex.test.t[-1]:.1f} s",
        flush=True,
    )
    for name, ff in ex.baselines().items():
        res = idn.run_tracking(ex.model, ex.test, controller=ff, gains=ex.gains)
        out[name] = ex.score(res)
        out[f"{name}.hand_rms_m"] = res.rms(ex.rms_from)
        rows.append((name, out[name]))
        print(f"  {name:24s} {scale * out[name]:9.3f} {unit}", flush=True)


def _warm_up(ex: idn.Experiment, settings: dict) -> None:
    """Compile (or load from numba's cache) the learner's kernels before the first timed
    loop, so that the first seed's in-loop rates do not include the compilation."""
    warm = ex.make_learner(**settings)
    rng = np.random.default_rng(0)
    for _ in range(3):
        q, qd, qdd, tau = (0.01 * rng.standard_normal(warm.n_joints) for _ in range(4))
        warm.update(q, qd, qdd, tau)
        warm.predict(q, qd, qdd)


def _seed_run(
    ex: idn.Experiment, seed: int, settings: dict, checkpoints: tuple[float, ...], t_start: float
) -> tuple[dict, idn.OnlineInverseDynamics, idn.LearningCurve, idn.IdentifiedModel]:
    """Learning curve and identified model of one training seed, printed as they come."""
    scale, unit = _unit(ex)
    learner = ex.make_learner(**settings)

    def progress(sec: float, rms: float) -> None:
        print(
            f"  seed {seed} lwppr after {sec:4.0f} s {scale * rms:9.3f} {unit}  "
            f"({learner.n_receptive_fields} RFs, {time.perf_counter() - t_start:.0f} s)",
            flush=True,
        )

    curve = ex.learning_curve(learner, checkpoints, progress)
    ident = ex.identified_model(curve.training)
    res_id = idn.run_tracking(ex.model, ex.test, controller=ident, gains=ex.gains)
    s = {
        "curve": {int(c): curve.rms[c] for c in checkpoints},
        "identified_rigid_body": ex.score(res_id),
        "identified_rank": ident.identification.rank,
        "rfs": learner.n_receptive_fields,
        "lookup_hz_in_loop": curve.n_updates / curve.lookup_seconds,
        "update_hz_in_loop": curve.n_updates / curve.update_seconds,
        "lookup_hz_in_loop_cpu": curve.n_updates / curve.lookup_cpu_seconds,
        "update_hz_in_loop_cpu": curve.n_updates / curve.update_cpu_seconds,
    }
    print(
        f"  seed {seed} identified_rigid_body {scale * s['identified_rigid_body']:9.3f} "
        f"{unit} (rank {s['identified_rank']} of {ident.regressor.n_params}); "
        f"in-loop lookup {s['lookup_hz_in_loop']:.0f} Hz, update "
        f"{s['update_hz_in_loop']:.0f} Hz (per CPU second: "
        f"{s['lookup_hz_in_loop_cpu']:.0f} / {s['update_hz_in_loop_cpu']:.0f} Hz)",
        flush=True,
    )
    return s, learner, curve, ident


def _headline(
    out: dict,
    s: dict,
    learner: idn.OnlineInverseDynamics,
    curve: idn.LearningCurve,
    ident: idn.IdentifiedModel,
    settings: dict,
    metric: str,
) -> None:
    """The first seed's figures as the task's headline keys of ``out``."""
    checkpoints = curve.checkpoints
    for c in checkpoints:
        out[f"lwppr_{int(c)}s"] = curve.rms[c]
    out["identified_rigid_body"] = s["identified_rigid_body"]
    out["identified_rank"] = s["identified_rank"]
    out["identified_n_params"] = ident.regressor.n_params
    out["n_inputs"] = learner.n_inputs
    out["n_outputs"] = int(learner.outputs.size)
    out["rfs"] = learner.n_receptive_fields
    out["lookup_hz_in_loop"] = s["lookup_hz_in_loop"]
    out["update_hz_in_loop"] = s["update_hz_in_loop"]
    out["lookup_hz_in_loop_cpu"] = s["lookup_hz_in_loop_cpu"]
    out["update_hz_in_loop_cpu"] = s["update_hz_in_loop_cpu"]
    out["lookup_hz"], out["update_hz"] = call_rates(learner, curve.tests[checkpoints[-1]])
    out["metric"] = metric
    out["learner"] = {k: (v if not isinstance(v, np.ndarray) else v.tolist())
                      for k, v in settings.items()}  # fmt: skip


def _chain_inputs(
    ex: idn.Experiment, out: dict, seed: int, checkpoints: tuple[float, ...]
) -> None:
    """The reduced ``CHAIN_LEARNER`` (30 inputs, 10 outputs) on the same experiment."""
    scale, unit = _unit(ex)
    chain = ex.make_learner(**idn.CHAIN_LEARNER)
    cc = ex.learning_curve(chain, checkpoints)
    for c in checkpoints:
        out[f"chain_inputs.lwppr_{int(c)}s"] = cc.rms[c]
    out["chain_inputs.n_inputs"] = chain.n_inputs
    out["chain_inputs.n_outputs"] = int(chain.outputs.size)
    out["chain_inputs.rfs"] = chain.n_receptive_fields
    lookup, update = call_rates(chain, cc.tests[checkpoints[-1]])
    out["chain_inputs.lookup_hz"], out["chain_inputs.update_hz"] = lookup, update
    print(
        f"  chain_inputs (30 inputs, 10 outputs, seed {seed}): "
        + ", ".join(f"{int(c)} s {scale * cc.rms[c]:.3f}" for c in checkpoints)
        + f" {unit}; lookup {lookup:.0f} Hz, update {update:.0f} Hz",
        flush=True,
    )


def _summary(
    task: str,
    out: dict,
    seeds: list[int],
    checkpoints: tuple[float, ...],
    rows: list[tuple[str, float]],
    scale: float,
    unit: str,
) -> None:
    """The per-seed keys of ``out`` and the printed table of the task."""
    last = int(checkpoints[-1])
    out[f"lwppr_{last}s_by_seed"] = [out["by_seed"][str(s)]["curve"][last] for s in seeds]
    out["identified_rigid_body_by_seed"] = [
        out["by_seed"][str(s)]["identified_rigid_body"] for s in seeds
    ]
    out["seeds"] = list(seeds)
    ratio = np.asarray(out[f"lwppr_{last}s_by_seed"]) / out["exact_model"]
    out[f"lwppr_{last}s_over_exact_max"] = float(ratio.max())

    print(f"\n[{task}] test RMS ({unit}); learning curve per 10 s by training seed")
    head = "".join(f"{f'{int(c)} s':>9s}" for c in checkpoints)
    print(f"{'seed':>6s}{head}{'/ exact':>9s}{'ident.':>9s}{'RFs':>7s}")
    for seed in seeds:
        s = out["by_seed"][str(seed)]
        vals = "".join(f"{scale * s['curve'][int(c)]:9.3f}" for c in checkpoints)
        print(
            f"{seed:>6d}{vals}{s['curve'][last] / out['exact_model']:9.2f}"
            f"{scale * s['identified_rigid_body']:9.3f}{s['rfs']:7d}"
        )
    for name, v in rows:
        print(f"{name:>24s} {scale * v:9.3f}")
    print(
        f"lwppr: {out['n_inputs']} inputs, {out['n_outputs']} outputs, {out['rfs']} RFs; "
        f"in the control loop lookup {out['lookup_hz_in_loop']:.0f} Hz, update "
        f"{out['update_hz_in_loop']:.0f} Hz (per CPU second {out['lookup_hz_in_loop_cpu']:.0f}"
        f" / {out['update_hz_in_loop_cpu']:.0f} Hz); quiet loop {out['lookup_hz']:.0f} / "
        f"{out['update_hz']:.0f} Hz (paper: 480 / 70 Hz)",
        flush=True,
    )


def run_task(task: str, args: argparse.Namespace, t_start: float) -> dict:
    """All figures of one task: baselines, then learning curve + identification per seed."""
    make = idn.humanoid_experiment if task == "figure8" else idn.whole_body_experiment
    settings = idn.HUMANOID_LEARNER if task == "figure8" else idn.WHOLE_BODY_LEARNER
    settings = {**settings, **args.learner}
    T = args.train_seconds
    checkpoints = tuple(float(c) for c in np.arange(10.0, T + 1e-9, 10.0))
    scale, unit = 1.0, ""
    out: dict = {"by_seed": {}}
    rows: list[tuple[str, float]] = []
    for si, seed in enumerate(args.seeds):
        ex = make(train_seconds=T, seed=seed)
        scale, unit = _unit(ex)
        if si == 0:
            _baselines(task, ex, out, rows)
            _warm_up(ex, settings)
        s, learner, curve, ident = _seed_run(ex, seed, settings, checkpoints, t_start)
        if si == 0:
            _headline(out, s, learner, curve, ident, settings, ex.metric)
        out["by_seed"][str(seed)] = s
        if si == 0 and task == "figure8" and not args.no_chain_inputs:
            _chain_inputs(ex, out, seed, checkpoints)
    _summary(task, out, args.seeds, checkpoints, rows, scale, unit)
    return out


def _learner_json(text: str) -> dict:
    """``--learner``: a JSON object of preset keys (``make_learner`` keywords)."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as err:
        raise argparse.ArgumentTypeError(f"not JSON ({err}): {text!r}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"expected a JSON object, got {text!r}")
    return value


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--train-seconds", type=float, default=60.0)
    ap.add_argument("--seeds", default="0,1,2,3,4", help="training seeds, comma separated")
    ap.add_argument("--task", choices=("both", "figure8", "whole_body"), default="both")
    ap.add_argument("--quick", action="store_true", help="20 s of learning, seed 0")
    ap.add_argument(
        "--no-chain-inputs", action="store_true", help="skip the 30-input, 10-output alternative"
    )
    ap.add_argument(
        "--learner",
        type=_learner_json,
        default={},
        help="JSON object of keys overriding the preset, e.g. '{\"slope_interval\": 8}'",
    )
    args = ap.parse_args(argv)
    args.seeds = [int(s) for s in str(args.seeds).split(",") if s.strip()]
    if args.quick:
        args.train_seconds, args.seeds = 20.0, [0]
    t0 = time.perf_counter()
    result: dict = {}
    if args.task in ("both", "figure8"):
        result.update(run_task("figure8", args, t0))
        result["control_hz"] = 500.0
        result["test_frequency_hz"] = 2.0
    if args.task in ("both", "whole_body"):
        result["whole_body"] = run_task("whole_body", args, t0)
    result["wall_seconds"] = time.perf_counter() - t0
    print(json.dumps(result, default=float))
    return result


if __name__ == "__main__":
    main()
