"""The main job (``dmp-lwppr demo``): the paper's section 3.3 / Figure 4, end to end.

From the shipped forehand demonstration (``data/forehand_demo.h5``) it

1. fits a :class:`~dmp_lwppr.primitive.Primitive` in one shot (one copy of eq. 9 per joint);
2. replays it on its own goal and measures the reproduction error per joint;
3. replays it at half and double speed and measures the temporal invariance
   ``y_{tau'}(t) = y_tau(t tau / tau')``;
4. simulates the humanoid tracking the reproduction in MuJoCo, then plans new goals for a
   set of incoming balls spread around the demonstrated contact point
   (:func:`dmp_lwppr.tennis.plan_forehand`) and simulates each swing with its ball;
5. writes into the output folder: ``forehand.rrd`` (rerun recording: joints, canonical
   states, receptive fields and the 3-D scene), ``filmstrip.png`` (the original swing above
   a generalised one), ``reproduction.h5`` (rollout file), ``primitive.h5`` and
   ``summary.json``.

All figures in ``summary.json`` are measured in this run; nothing is copied.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ._files import OutputSet

#: Files written into the output folder, all committed together (``_files.OutputSet``).
OUTPUTS = ("primitive.h5", "reproduction.h5", "filmstrip.png", "forehand.rrd", "summary.json")

#: Region of the new contact points around the demonstrated one (m): sideways (y),
#: forward (x) and height (z) half-widths. The issue asks for at least +-0.30 m sideways
#: and +-0.20 m in height.
BALL_REGION = {"x": 0.10, "y": 0.30, "z": 0.20}


def demo_path() -> Path:
    """Path of the shipped forehand demonstration (``dmp_lwppr.data/forehand_demo.h5``)."""
    return Path(str(resources.files("dmp_lwppr.data").joinpath("forehand_demo.h5")))


def _stderr_progress(message: str) -> None:
    print(f"[demo] {message}", file=sys.stderr, flush=True)


def ball_targets(contact: np.ndarray, n: int, seed: int) -> np.ndarray:
    """Contact points for ``n`` new balls, uniform in :data:`BALL_REGION` around ``contact``.

    Parameters
    ----------
    contact : ndarray, shape (3,)
        Demonstrated contact point (m, world frame).
    n : int
        Number of balls.
    seed : int
        Seed of the generator (the same seed gives the same balls).

    Returns
    -------
    ndarray, shape (n, 3)
        Target points (m).
    """
    rng = np.random.default_rng(seed)
    half = np.array([BALL_REGION["x"], BALL_REGION["y"], BALL_REGION["z"]])
    return contact + rng.uniform(-1.0, 1.0, size=(n, 3)) * half


def _resampled(traj: Any, t: np.ndarray) -> np.ndarray:
    """Positions of ``traj`` (M, J) linearly interpolated at times ``t`` (N,) -> (N, J)."""
    return np.stack([np.interp(t, traj.t, traj.y[:, j]) for j in range(traj.n_joints)], axis=1)


def time_scaling_error(base: Any, scaled: Any) -> float:
    """Worst joint of ``max_t |y_scaled(t) - y_base(t * speed)| / range`` (dimensionless)."""
    k = scaled.speed / base.speed
    t = scaled.t[scaled.t * k <= base.t[-1]]
    yb = _resampled(base, t * k)
    ys = _resampled(scaled, t)
    rng = np.maximum(np.ptp(base.y, axis=0), 1e-9)
    return float(np.max(np.abs(ys - yb) / rng))


def run(
    out_dir: str | os.PathLike[str] = "out",
    *,
    n_balls: int = 8,
    seed: int = 0,
    demo_file: str | os.PathLike[str] | None = None,
    progress: Callable[[str], None] | None = _stderr_progress,
) -> dict[str, Any]:
    """Run the main job and write its outputs into ``out_dir``.

    Parameters
    ----------
    out_dir : path, default ``"out"``
        Output folder (created if needed).
    n_balls : int, default 8
        Number of new balls to hit.
    seed : int, default 0
        Seed of the ball positions.
    demo_file : path, optional
        Demonstration to learn from; default the shipped forehand.
    progress : callable, optional
        Receives one line per stage; None for silence.

    Returns
    -------
    dict
        The summary also written to ``summary.json``.
    """
    from . import sim, tennis
    from .primitive import Primitive, reproduction_errors
    from .recording import Demonstration

    if n_balls < 1:
        raise ValueError(f"n_balls: {n_balls!r} must be >= 1")
    say = progress or (lambda _m: None)
    out = Path(out_dir)
    path = Path(demo_file) if demo_file is not None else demo_path()
    # the outputs, committed together at the end (or removed on error; issue 15)
    outs = OutputSet([path])
    outs.make_folder(out)
    staged = {name: outs.claim(out / name) for name in OUTPUTS}
    timings: dict[str, float] = {}
    t_start = time.perf_counter()

    demo = Demonstration.load(path)
    contact_time = float(demo.metadata["contact_time"])
    contact = np.array([float(demo.metadata[f"contact_{a}"]) for a in "xyz"])
    say(
        f"loaded {path.name}: {demo.n_joints} joints, {demo.n_samples} samples, {demo.duration:.2f} s"
    )

    t0 = time.perf_counter()
    prim = Primitive.fit(demo.t, demo.positions, joint_names=demo.joint_names)
    timings["fit_s"] = time.perf_counter() - t0
    say(f"fitted the primitive in {timings['fit_s'] * 1e3:.0f} ms")

    t0 = time.perf_counter()
    repro = prim.rollout()
    half = prim.rollout(speed=0.5)
    double = prim.rollout(speed=2.0)
    timings["rollouts_s"] = time.perf_counter() - t0
    _, errors = reproduction_errors(prim, demo.t, demo.positions)
    moving = np.isfinite(errors)
    worst = int(np.argmax(np.where(moving, errors, -1.0)))
    speed_err = {"x0.5": time_scaling_error(repro, half), "x2": time_scaling_error(repro, double)}
    say(f"reproduction: worst joint {demo.joint_names[worst]} at {errors[worst]:.3%} of its range")

    model = sim.load_humanoid()
    t0 = time.perf_counter()
    original = sim.run_trajectory(repro, model=model)
    timings["simulate_original_s"] = time.perf_counter() - t0
    say(f"simulated the reproduction: tracking RMS {original.tracking_rms:.4f} rad")

    targets = ball_targets(contact, n_balls, seed)
    balls: list[dict[str, Any]] = []
    sims: list[Any] = []
    plans: list[Any] = []
    sim_time = original.t[-1]
    wall = original.wall_time
    t0 = time.perf_counter()
    for i, target in enumerate(targets):
        plan = tennis.plan_forehand(
            prim, target, contact_time=contact_time, model=model, on_unreachable="warn"
        )
        result = sim.run_trajectory(plan.trajectory, ball=plan.launch, model=model)
        hit = result.contact is not None
        miss = result.ball_distance_at(plan.contact_time)
        balls.append(
            {
                "target_m": [round(float(v), 4) for v in target],
                "hit": bool(hit),
                "planned_miss_m": float(plan.miss),
                "miss_m": float(miss),
                "tracking_rms_rad": float(result.tracking_rms),
                "ball_speed_after_mps": (
                    float(np.linalg.norm(result.contact.ball_velocity_after)) if hit else None
                ),
            }
        )
        sims.append(result)
        plans.append(plan)
        sim_time += result.t[-1]
        wall += result.wall_time
        say(
            f"ball {i + 1}/{n_balls}: {'hit' if hit else 'MISS'} (racket-ball {miss * 100:.1f} cm)"
        )
    timings["balls_s"] = time.perf_counter() - t0
    hit_rate = float(np.mean([b["hit"] for b in balls]))

    # A generalised swing to show: the hit ball farthest from the demonstrated contact.
    order = np.argsort(-np.linalg.norm(targets - contact, axis=1))
    shown = next((int(i) for i in order if balls[int(i)]["hit"]), int(order[0]))

    t0 = time.perf_counter()
    prim.save(staged["primitive.h5"])
    repro.save(staged["reproduction.h5"])
    _write_filmstrip(staged["filmstrip.png"], [original, sims[shown]], model)
    timings["filmstrip_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    from .viz import SceneReplay, write_recording

    write_recording(
        staged["forehand.rrd"],
        demonstration=demo,
        primitive=prim,
        rollouts={
            "reproduction": repro,
            "speed x0.5": half,
            "speed x2": double,
            f"ball {shown + 1}": plans[shown].trajectory,
        },
        scene=[
            SceneReplay.from_sim(original, model, label="demonstrated"),
            SceneReplay.from_sim(
                sims[shown], model, label=f"ball_{shown + 1}", offset=[0.0, 3.0, 0.0]
            ),
        ],
    )
    timings["rerun_s"] = time.perf_counter() - t0
    timings["total_s"] = time.perf_counter() - t_start

    summary: dict[str, Any] = {
        "demonstration": {
            "file": str(path),
            "joints": demo.n_joints,
            "samples": demo.n_samples,
            "duration_s": demo.duration,
        },
        "reproduction": {
            "worst_joint": demo.joint_names[worst],
            "worst_rms_over_range": float(errors[worst]),
            "mean_rms_over_range": float(np.mean(errors[moving])),
            "per_joint_rms_over_range": {
                n: float(e) for n, e, m in zip(demo.joint_names, errors, moving, strict=True) if m
            },
        },
        "time_scaling_error_over_range": speed_err,
        "tracking_rms_rad": float(original.tracking_rms),
        "balls": balls,
        "hit_rate": hit_rate,
        "mean_miss_m": float(np.mean([b["miss_m"] for b in balls])),
        "realtime_factor": float(sim_time / max(wall, 1e-9)),
        "timings_s": {k: round(v, 3) for k, v in timings.items()},
        "outputs": sorted(OUTPUTS),
    }
    staged["summary.json"].write_text(json.dumps(summary, indent=2) + "\n")
    outs.commit()
    return summary


def _write_filmstrip(path: Path, results: list[Any], model: Any) -> None:
    """One PNG: each simulated swing of ``results`` as a row of poses."""
    from . import sim

    rows = [sim.pose_strip(r, model=model, n_poses=6, width=320, height=240) for r in results]
    sim.write_png(path, np.concatenate(rows, axis=0))


def format_summary(summary: dict[str, Any]) -> str:
    """The short table ``dmp-lwppr demo`` prints.

    Parameters
    ----------
    summary : dict
        As returned by :func:`run`.

    Returns
    -------
    str
    """
    r = summary["reproduction"]
    t = summary["timings_s"]
    lines = [
        "figure                                   value",
        "---------------------------------------  ----------------",
        f"reproduction, worst joint RMS / range    {r['worst_rms_over_range']:.3%} ({r['worst_joint']})",
        f"reproduction, mean joint RMS / range     {r['mean_rms_over_range']:.3%}",
        f"speed x0.5 vs time-stretched original    {summary['time_scaling_error_over_range']['x0.5']:.1e} of range",
        f"speed x2 vs time-compressed original     {summary['time_scaling_error_over_range']['x2']:.1e} of range",
        f"tracking RMS in MuJoCo (reproduction)    {summary['tracking_rms_rad']:.4f} rad",
        f"new balls hit                            {sum(b['hit'] for b in summary['balls'])}/{len(summary['balls'])} ({summary['hit_rate']:.0%})",
        f"mean racket-ball distance at contact     {summary['mean_miss_m'] * 100:.1f} cm",
        f"simulation real-time factor              {summary['realtime_factor']:.1f}",
        f"fit time                                 {t['fit_s'] * 1e3:.0f} ms",
        f"total time                               {t['total_s']:.1f} s",
    ]
    return "\n".join(lines)
