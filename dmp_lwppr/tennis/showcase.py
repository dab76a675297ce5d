"""The main job (``dmp-lwppr demo``): the paper's section 3.3 / Figure 4, end to end.

From the shipped forehand demonstration (``data/forehand_demo.h5``) it

1. fits a :class:`~dmp_lwppr.primitive.dmp.Primitive` in one shot (one copy of eq. 9 per joint);
2. replays it on its own goal and measures the reproduction error per joint;
3. replays it at half and double speed and measures the temporal invariance
   ``y_{tau'}(t) = y_tau(t tau / tau')``;
4. simulates the humanoid tracking the reproduction in MuJoCo, then returns balls from
   the ball machine on the far baseline (:mod:`dmp_lwppr.tennis.machine`: contact points spread
   over +-0.2 m in depth, +-0.5 m sideways, +-0.3 m in height around the demonstrated
   one): for each, :func:`dmp_lwppr.tennis.aim.plan_and_rehearse` chooses the goals, starts,
   timing and speed that send it over the net to the target (court coordinates, default
   8 m beyond the net on the centre line), the swing is simulated with its ball and the
   ball followed to its landing;
5. writes into the output folder: ``forehand.rrd`` (rerun recording: joints, canonical
   states, receptive fields and the 3-D scene: the court, one return from the machine's
   launch to its landing, every ball's flight, landing spots and the target),
   ``filmstrip.png`` (the demonstrated swing, a return around its contact, the court with
   every flight), ``reproduction.h5`` (rollout file), ``primitive.h5`` and
   ``summary.json``.

All figures in ``summary.json`` are measured in this run; nothing is copied.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from dmp_lwppr.recording._files import OutputSet
from dmp_lwppr.tennis.summary import (
    ball_record,
    format_summary,
    rates,
    shown_ball,
    time_scaling_error,
    worst_joint,
)

__all__ = ["OUTPUTS", "demo_path", "format_summary", "run", "time_scaling_error"]

#: Files written into the output folder, all committed together (``_files.OutputSet``).
OUTPUTS = ("primitive.h5", "reproduction.h5", "filmstrip.png", "forehand.rrd", "summary.json")


def demo_path() -> Path:
    """Path of the shipped forehand demonstration (``dmp_lwppr.data/forehand_demo.h5``)."""
    return Path(str(resources.files("dmp_lwppr.data").joinpath("forehand_demo.h5")))


def _stderr_progress(message: str) -> None:
    print(f"[demo] {message}", file=sys.stderr, flush=True)


def run(
    out_dir: str | os.PathLike[str] = "out",
    *,
    n_balls: int = 8,
    seed: int = 0,
    demo_file: str | os.PathLike[str] | None = None,
    target: tuple[float, float] | None = None,
    rehearsals: int = 2,
    progress: Callable[[str], None] | None = _stderr_progress,
) -> dict[str, Any]:
    """Run the main job and write its outputs into ``out_dir``.

    Parameters
    ----------
    out_dir : path, default ``"out"``
        Output folder (created if needed).
    n_balls : int, default 8
        Number of balls from the machine.
    seed : int, default 0
        Seed of the balls.
    demo_file : path, optional
        Demonstration to learn from; default the shipped forehand.
    target : (float, float), optional
        Landing target in court coordinates (m beyond the net, m to the player's left);
        default :data:`dmp_lwppr.tennis.court.DEFAULT_TARGET`.
    rehearsals : int, default 2
        Aim corrections by simulating the planned swing (0: restitution model only).
    progress : callable, optional
        Receives one line per stage; None for silence.

    Returns
    -------
    dict
        The summary also written to ``summary.json``.
    """
    from dmp_lwppr.sim import humanoid as sim
    from dmp_lwppr.tennis import court

    if n_balls < 1:
        raise ValueError(f"n_balls: {n_balls!r} must be >= 1")
    target_court = court.check_target(court.DEFAULT_TARGET if target is None else target)
    target_world = court.to_world(target_court)
    say = progress or (lambda _m: None)
    out = Path(out_dir)
    path = Path(demo_file) if demo_file is not None else demo_path()
    # the outputs, committed together at the end (or removed on error)
    with OutputSet([path]) as outs:
        outs.make_folder(out)
        staged = {name: outs.claim(out / name) for name in OUTPUTS}
        timings: dict[str, float] = {}
        t_start = time.perf_counter()
        learned = _learn(path, timings, say)
        model = sim.load_humanoid()
        t0 = time.perf_counter()
        original = sim.run_trajectory(learned.repro, model=model)
        timings["simulate_original_s"] = time.perf_counter() - t0
        say(f"simulated the reproduction: tracking RMS {original.tracking_rms:.4f} rad")
        returns = _serve(learned, n_balls, seed, target_world, model, rehearsals, timings, say)
        summary = _summary(learned, original, returns, target_court, rehearsals)
        _write_outputs(staged, summary, timings, t_start, learned=learned, original=original,
                       returns=returns, target=target_world, model=model)  # fmt: skip
        outs.commit()
    return summary


@dataclass
class _Learned:
    """The demonstration, the primitive fitted to it and its rollouts (stage 1-3)."""

    path: Path
    demo: Any
    contact_time: float
    contact: np.ndarray
    prim: Any
    repro: Any
    half: Any
    double: Any
    errors: np.ndarray
    speed_err: dict[str, float]


@dataclass
class _Returns:
    """Every ball from the machine, planned, rehearsed and simulated (stage 4)."""

    balls: list[dict[str, Any]]
    plans: list[Any]
    stories: list[Any]
    sim_time: float
    wall: float


def _learn(path: Path, timings: dict[str, float], say: Callable[[str], None]) -> _Learned:
    """Load the demonstration, fit the primitive, replay it at speeds 1, 0.5 and 2."""
    from dmp_lwppr.primitive.dmp import Primitive, reproduction_errors
    from dmp_lwppr.recording.demonstration import Demonstration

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
    speed_err = {"x0.5": time_scaling_error(repro, half), "x2": time_scaling_error(repro, double)}
    learned = _Learned(path=path, demo=demo, contact_time=contact_time, contact=contact,
                       prim=prim, repro=repro, half=half, double=double, errors=errors,
                       speed_err=speed_err)  # fmt: skip
    worst = worst_joint(errors)
    say(f"reproduction: worst joint {demo.joint_names[worst]} at {errors[worst]:.3%} of its range")
    return learned


def _serve(
    learned: _Learned, n_balls: int, seed: int, target: np.ndarray, model: Any,
    rehearsals: int, timings: dict[str, float], say: Callable[[str], None],
) -> _Returns:  # fmt: skip
    """Draw the machine's balls and return each of them (:func:`_return_balls`)."""
    from dmp_lwppr.tennis import machine

    t0 = time.perf_counter()
    feeds = machine.sample_feeds(learned.contact, n_balls, seed)
    timings["ball_machine_s"] = time.perf_counter() - t0
    say(f"ball machine: {n_balls} balls in {timings['ball_machine_s']:.1f} s")
    t0 = time.perf_counter()
    returns = _return_balls(learned, feeds, target, model, rehearsals, say)
    timings["balls_s"] = time.perf_counter() - t0
    return returns


def _summary(
    learned: _Learned, original: Any, returns: _Returns, target_court: Any, rehearsals: int
) -> dict[str, Any]:
    """The figures of ``summary.json`` (without the timings and outputs)."""
    demo, errors = learned.demo, learned.errors
    moving = np.isfinite(errors)
    worst = worst_joint(errors)
    balls = returns.balls
    sim_time = returns.sim_time + original.t[-1]
    wall = returns.wall + original.wall_time
    return {
        "demonstration": {
            "file": str(learned.path),
            "joints": demo.n_joints,
            "samples": demo.n_samples,
            "duration_s": demo.duration,
            "racket_speed_mps": float(demo.metadata.get("contact_speed", float("nan"))),
        },
        "reproduction": {
            "worst_joint": demo.joint_names[worst],
            "worst_rms_over_range": float(errors[worst]),
            "mean_rms_over_range": float(np.mean(errors[moving])),
            "per_joint_rms_over_range": {
                n: float(e) for n, e, m in zip(demo.joint_names, errors, moving, strict=True) if m
            },
        },
        "time_scaling_error_over_range": learned.speed_err,
        "tracking_rms_rad": float(original.tracking_rms),
        "target_m": [float(v) for v in target_court],
        "rehearsals": int(rehearsals),
        "balls": balls,
        "shown_ball": shown_ball(balls) + 1,
        **rates(balls),
        "realtime_factor": float(sim_time / max(wall, 1e-9)),
    }


def _return_balls(
    learned: _Learned, feeds: list[Any], target: np.ndarray, model: Any, rehearsals: int,
    say: Callable[[str], None],
) -> _Returns:  # fmt: skip
    """Plan, rehearse and simulate every ball (:func:`dmp_lwppr.tennis.aim.plan_and_rehearse`)."""
    from dmp_lwppr.tennis import aim, rally

    prim = learned.prim
    swing = aim.AffineSwing(prim, aim.AIM_JOINTS)
    ret = _Returns(balls=[], plans=[], stories=[], sim_time=0.0, wall=0.0)
    for i, feed in enumerate(feeds):
        plan, result, _ = aim.plan_and_rehearse(
            prim, feed, target, contact_time=learned.contact_time, model=model, swing=swing,
            rehearsals=rehearsals,
        )  # fmt: skip
        b = ball_record(feed, result, learned.contact, target)
        ret.balls.append(b)
        ret.plans.append(plan)
        ret.stories.append(rally.story(feed, plan, result, model))
        ret.sim_time += result.t[-1]
        ret.wall += result.wall_time
        say(
            f"ball {i + 1}/{len(feeds)}: "
            + ("MISS" if not b["hit"] else ("in" if b["in_court"] else "out"))
            + (f", {b['landing_error_m']:.2f} m from the target" if b["landing_m"] else "")
        )
    return ret


def _scene(stories: list[Any], shown: int, target: np.ndarray, model: Any) -> Any:
    """The 3-D scene: the shown return (swing start at time 0), every ball's flight after
    the hit, the landing spots and the aimed target."""
    from dmp_lwppr.viz import SceneReplay

    st = stories[shown]
    flights = {f"ball_{i + 1}": s.ball[s.t >= s.contact_time]
               for i, s in enumerate(stories) if s.contact_time is not None}  # fmt: skip
    landings = [np.append(s.landing, 0.02) for s in stories if s.landing is not None]
    points = {"aimed_target": np.append(target, 0.02)[None]}
    if landings:
        points["landing"] = np.array(landings)
    return SceneReplay(
        model=model, t=st.t - st.swing_start, qpos=st.qpos,
        site_paths={"racket": "racket_center"}, body_paths={"ball": "ball"},
        contact_point=st.contact_point,
        contact_time=None if st.contact_time is None else st.contact_time - st.swing_start,
        label=f"return_{shown + 1}", static_paths={k: v for k, v in flights.items() if len(v) > 1},
        static_points=points,
    )  # fmt: skip


def _write_outputs(
    staged: dict[str, Path], summary: dict[str, Any], timings: dict[str, float],
    t_start: float, *, learned: _Learned, original: Any, returns: _Returns,
    target: np.ndarray, model: Any,
) -> None:  # fmt: skip
    """Write the :data:`OUTPUTS` to their staging paths (``staged``: name -> path)."""
    from dmp_lwppr.sim.filmstrip import write_filmstrip
    from dmp_lwppr.viz import write_recording

    shown, lrn = summary["shown_ball"] - 1, learned
    t0 = time.perf_counter()
    lrn.prim.save(staged["primitive.h5"])
    lrn.repro.save(staged["reproduction.h5"])
    write_filmstrip(staged["filmstrip.png"], original, returns.stories, shown, target,
                    model=model)  # fmt: skip
    timings["filmstrip_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    rollouts = {"reproduction": lrn.repro, "speed x0.5": lrn.half, "speed x2": lrn.double,
                f"ball {shown + 1}": returns.plans[shown].trajectory}  # fmt: skip
    write_recording(staged["forehand.rrd"], demonstration=lrn.demo, primitive=lrn.prim,
                    rollouts=rollouts, scene=[_scene(returns.stories, shown, target, model)])  # fmt: skip
    timings["rerun_s"] = time.perf_counter() - t0
    timings["total_s"] = time.perf_counter() - t_start
    summary["timings_s"] = {k: round(v, 3) for k, v in timings.items()}
    summary["outputs"] = sorted(OUTPUTS)
    staged["summary.json"].write_text(json.dumps(summary, indent=2) + "\n")
