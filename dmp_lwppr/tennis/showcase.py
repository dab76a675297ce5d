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
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from dmp_lwppr.recording._files import OutputSet

#: Files written into the output folder, all committed together (``_files.OutputSet``).
OUTPUTS = ("primitive.h5", "reproduction.h5", "filmstrip.png", "forehand.rrd", "summary.json")


def demo_path() -> Path:
    """Path of the shipped forehand demonstration (``dmp_lwppr.data/forehand_demo.h5``)."""
    return Path(str(resources.files("dmp_lwppr.data").joinpath("forehand_demo.h5")))


def _stderr_progress(message: str) -> None:
    print(f"[demo] {message}", file=sys.stderr, flush=True)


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
    from dmp_lwppr.primitive.dmp import Primitive, reproduction_errors
    from dmp_lwppr.recording.demonstration import Demonstration
    from dmp_lwppr.sim import humanoid as sim
    from dmp_lwppr.tennis import court, machine

    if n_balls < 1:
        raise ValueError(f"n_balls: {n_balls!r} must be >= 1")
    target_court = court.check_target(court.DEFAULT_TARGET if target is None else target)
    target_world = court.to_world(target_court)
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

    t0 = time.perf_counter()
    feeds = machine.sample_feeds(contact, n_balls, seed)
    timings["ball_machine_s"] = time.perf_counter() - t0
    say(f"ball machine: {n_balls} balls in {timings['ball_machine_s']:.1f} s")
    t0 = time.perf_counter()
    balls, plans, stories, sim_time, wall = _return_balls(
        prim, feeds, target_world, contact, contact_time, model, rehearsals, say
    )
    sim_time, wall = sim_time + original.t[-1], wall + original.wall_time
    timings["balls_s"] = time.perf_counter() - t0
    shown = _shown_ball(balls)
    summary: dict[str, Any] = {
        "demonstration": {
            "file": str(path),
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
        "time_scaling_error_over_range": speed_err,
        "tracking_rms_rad": float(original.tracking_rms),
        "target_m": [float(v) for v in target_court],
        "rehearsals": int(rehearsals),
        "balls": balls,
        "shown_ball": shown + 1,
        **_rates(balls),
        "realtime_factor": float(sim_time / max(wall, 1e-9)),
    }
    _write_outputs(staged, summary, timings, t_start, prim=prim, demo=demo, repro=repro,
                   half=half, double=double, original=original, plans=plans, stories=stories,
                   shown=shown, target=target_world, model=model)  # fmt: skip
    outs.commit()
    return summary


def _return_balls(prim: Any, feeds: list[Any], target: np.ndarray, contact: np.ndarray,
                  contact_time: float, model: Any, rehearsals: int,
                  say: Callable[[str], None]) -> tuple[list, list, list, float, float]:  # fmt: skip
    """Plan, rehearse and simulate every ball: (records, plans, stories, sim s, wall s)."""
    from dmp_lwppr.tennis import aim, rally

    swing = aim.AffineSwing(prim, aim.AIM_JOINTS)
    balls, plans, stories = [], [], []
    sim_time = wall = 0.0
    for i, feed in enumerate(feeds):
        plan, result, _ = aim.plan_and_rehearse(
            prim, feed, target, contact_time=contact_time, model=model, swing=swing,
            rehearsals=rehearsals,
        )  # fmt: skip
        balls.append(_ball_record(feed, result, contact, target))
        plans.append(plan)
        stories.append(rally.story(feed, plan, result, model))
        sim_time += result.t[-1]
        wall += result.wall_time
        b = balls[-1]
        say(
            f"ball {i + 1}/{len(feeds)}: "
            + ("MISS" if not b["hit"] else ("in" if b["in_court"] else "out"))
            + (f", {b['landing_error_m']:.2f} m from the target" if b["landing_m"] else "")
        )
    return balls, plans, stories, sim_time, wall


def _ball_record(
    feed: Any, result: Any, contact: np.ndarray, target: np.ndarray
) -> dict[str, Any]:
    """The summary's entry for one ball."""
    from dmp_lwppr.tennis import court

    c, out = result.contact, result.outcome
    landed = c is not None and out.landing is not None
    return {
        "contact_offset_m": [round(float(v), 4) for v in feed.contact_point - contact],
        "incoming_speed_mps": float(np.linalg.norm(feed.flight.state_at(feed.contact_time)[1])),
        "hit": c is not None,
        "racket_speed_mps": float(np.linalg.norm(c.racket_velocity)) if c else None,
        "ball_exit_speed_mps": float(np.linalg.norm(c.ball_velocity_after)) if c else None,
        "net_clear": bool(c is not None and out.net_clear),
        "in_court": bool(c is not None and out.in_court),
        "landing_m": [round(float(v), 3) for v in court.to_court(out.landing)] if landed else None,
        "landing_error_m": float(np.linalg.norm(out.landing - target)) if landed else None,
        "tracking_rms_rad": float(result.tracking_rms),
    }


def _rates(balls: list[dict[str, Any]]) -> dict[str, float | None]:
    """Rates and means over the balls (landing error: over those that landed beyond the
    net; None when no ball did)."""

    def mean(key: str) -> float | None:
        values = [b[key] for b in balls if b[key] is not None]
        return float(np.mean(values)) if values else None

    return {
        "hit_rate": float(np.mean([b["hit"] for b in balls])),
        "net_clear_rate": float(np.mean([b["net_clear"] for b in balls])),
        "in_court_rate": float(np.mean([b["in_court"] for b in balls])),
        "landing_error_m": mean("landing_error_m"),
        "racket_speed_mps": mean("racket_speed_mps"),
        "ball_exit_speed_mps": mean("ball_exit_speed_mps"),
    }


def _shown_ball(balls: list[dict[str, Any]]) -> int:
    """The return to show: the in-court ball whose contact is farthest from the
    demonstrated one (else the farthest hit, else the first)."""
    far = np.argsort([-np.linalg.norm(b["contact_offset_m"]) for b in balls])
    for key in ("in_court", "hit"):
        for i in far:
            if balls[int(i)][key]:
                return int(i)
    return 0


def _scene(run: dict[str, Any]) -> Any:
    """The 3-D scene: the shown return (swing start at time 0), every ball's flight after
    the hit, the landing spots and the aimed target."""
    from dmp_lwppr.viz import SceneReplay

    shown, st = run["shown"], run["stories"][run["shown"]]
    flights = {f"ball_{i + 1}": s.ball[s.t >= s.contact_time]
               for i, s in enumerate(run["stories"]) if s.contact_time is not None}  # fmt: skip
    landings = [np.append(s.landing, 0.02) for s in run["stories"] if s.landing is not None]
    points = {"aimed_target": np.append(run["target"], 0.02)[None]}
    if landings:
        points["landing"] = np.array(landings)
    return SceneReplay(
        model=run["model"], t=st.t - st.swing_start, qpos=st.qpos,
        site_paths={"racket": "racket_center"}, body_paths={"ball": "ball"},
        contact_point=st.contact_point,
        contact_time=None if st.contact_time is None else st.contact_time - st.swing_start,
        label=f"return_{shown + 1}", static_paths={k: v for k, v in flights.items() if len(v) > 1},
        static_points=points,
    )  # fmt: skip


def _write_outputs(staged: dict[str, Path], summary: dict[str, Any], timings: dict[str, float],
                   t_start: float, **run: Any) -> None:  # fmt: skip
    """Write the :data:`OUTPUTS` to their staging paths (``staged``: name -> path)."""
    from dmp_lwppr.sim.filmstrip import write_filmstrip
    from dmp_lwppr.viz import write_recording

    shown = run["shown"]
    t0 = time.perf_counter()
    run["prim"].save(staged["primitive.h5"])
    run["repro"].save(staged["reproduction.h5"])
    write_filmstrip(staged["filmstrip.png"], run["original"], run["stories"], shown,
                    run["target"], model=run["model"])  # fmt: skip
    timings["filmstrip_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    rollouts = {"reproduction": run["repro"], "speed x0.5": run["half"],
                "speed x2": run["double"], f"ball {shown + 1}": run["plans"][shown].trajectory}  # fmt: skip
    write_recording(staged["forehand.rrd"], demonstration=run["demo"], primitive=run["prim"],
                    rollouts=rollouts, scene=[_scene(run)])  # fmt: skip
    timings["rerun_s"] = time.perf_counter() - t0
    timings["total_s"] = time.perf_counter() - t_start
    summary["timings_s"] = {k: round(v, 3) for k, v in timings.items()}
    summary["outputs"] = sorted(OUTPUTS)
    staged["summary.json"].write_text(json.dumps(summary, indent=2) + "\n")


def _target_text(target: list[float]) -> str:
    return f"{target[0]:g},{target[1]:g} m"


def _num(value: float | None, spec: str) -> str:
    return "-" if value is None else format(value, spec)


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
        f"balls from the machine hit               {sum(b['hit'] for b in summary['balls'])}/{len(summary['balls'])} ({summary['hit_rate']:.0%})",
        f"over the net                             {summary['net_clear_rate']:.0%}",
        f"in the opponent's singles court          {summary['in_court_rate']:.0%}",
        f"{'mean landing error, target ' + _target_text(summary['target_m']):<41}{_num(summary['landing_error_m'], '.2f')} m",
        f"racket speed at contact                  {_num(summary['racket_speed_mps'], '.1f')} m/s",
        f"ball speed off the racket                {_num(summary['ball_exit_speed_mps'], '.1f')} m/s",
        f"simulation real-time factor              {summary['realtime_factor']:.1f}",
        f"fit time                                 {t['fit_s'] * 1e3:.0f} ms",
        f"total time                               {t['total_s']:.1f} s",
    ]
    return "\n".join(lines)
