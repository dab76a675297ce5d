"""Forehand benchmark: fit the teacher's forehand, return N balls from the ball machine.

    OMP_NUM_THREADS=1 python benchmarks/forehand.py --balls 50 --seed 0 [--target X,Y]

Per ball: the ball machine on the far baseline (:mod:`dmp_lwppr.tennis.machine`) serves a ball
that bounces 4.5-7.5 m in front of the player and passes a contact point drawn uniformly
within +-0.2 m in depth, +-0.5 m sideways and +-0.3 m in height of the demonstrated one;
:func:`dmp_lwppr.tennis.aim.plan_and_rehearse` chooses the goals, starts, timing and speed of
the swing to send it to the target, and corrects the aim ``--rehearsals`` times (default
2; 0 = the restitution model alone) by simulating the planned swing (court coordinates: metres beyond the net, metres to the
player's left; default :data:`dmp_lwppr.tennis.court.DEFAULT_TARGET`); the humanoid tracks the
rollout in MuJoCo (:func:`dmp_lwppr.sim.humanoid.run_trajectory`, headless, drag on the ball) and
the ball is followed to its landing (ball-only model: court, net, drag).

Printed: one row per ball, then a summary; the last line is one JSON object with
``hit_rate`` (fraction of balls the strings touch), ``in_court_rate`` (over the net and
first bounce in the opponent's singles court), ``net_clear_rate``, ``landing_error_m``
(mean distance of the landing point from the target, over the balls that landed beyond
the net), ``racket_speed_mps`` (mean racket-centre speed at first contact),
``ball_exit_speed_mps`` (mean ball speed after the contact), ``realtime_factor``
(simulated time / wall time of the reported swings' simulation loops),
``contact_spread_m``
(per axis, half the range of the simulated contact points), tracking figures and
timings. ``--calibrate`` also fits the restitution model of :mod:`dmp_lwppr.tennis.aim` to the
run's impacts (``--delays`` ms) and prints it.
"""

from __future__ import annotations

import argparse
import importlib.resources
import json
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dmp_lwppr.primitive.dmp import Primitive
from dmp_lwppr.recording.demonstration import Demonstration
from dmp_lwppr.sim import humanoid as sim
from dmp_lwppr.tennis import aim, court, machine


def _target(text: str | None) -> np.ndarray:
    if text is None:
        return np.asarray(court.DEFAULT_TARGET, dtype=float)
    try:
        return court.parse_target(text)
    except ValueError as exc:
        raise SystemExit(f"--{exc}") from None


def _mean(values: list[float]) -> float:
    return float(np.mean(values)) if values else float("nan")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    p.add_argument("--balls", type=int, default=50)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--demo", default=None, help="demonstration file (default: shipped)")
    p.add_argument("--target", default=None, metavar="X,Y",
                   help="landing target, m beyond the net, m to the left (default 8,0)")  # fmt: skip
    p.add_argument("--calibrate", action="store_true",
                   help="fit the restitution model to this run's impacts")  # fmt: skip
    p.add_argument("--delays", default="0,1,2,3,4", help="impact delays to try (ms)")
    p.add_argument("--rehearsals", type=int, default=2,
                   help="aim corrections from simulating the swing (0: restitution model only)")  # fmt: skip
    p.add_argument("--quiet", action="store_true", help="no per-ball table")
    return p


@dataclass
class _Tally:
    """Counts and per-ball figures of the run."""

    hits: int = 0
    in_court: int = 0
    net_clear: int = 0
    errors: list[float] = field(default_factory=list)
    racket: list[float] = field(default_factory=list)
    exit_speed: list[float] = field(default_factory=list)
    rms: list[float] = field(default_factory=list)
    points: list[np.ndarray] = field(default_factory=list)
    runs: list[tuple[Any, Any]] = field(default_factory=list)
    sim_time: float = 0.0
    wall: float = 0.0
    plan_s: float = 0.0


_HEADER = (f"{'ball':>4} {'dx':>6} {'dy':>6} {'dz':>6} {'v_in':>5} {'plan_mm':>7} {'hit':>4} "
           f"{'v_rkt':>5} {'v_out':>5} {'net':>4} {'land_X':>6} {'land_Y':>6} {'err_m':>5}")  # fmt: skip


def _count(tally: _Tally, plan: Any, res: Any, p_c: np.ndarray, target: np.ndarray) -> float:
    """Add one simulated return to ``tally``; its landing error (m, nan if none)."""
    tally.runs.append((plan, res))
    tally.wall += res.wall_time
    tally.rms.append(res.tracking_rms)
    c, out = res.contact, res.outcome
    err = float("nan")
    if c is not None:
        tally.hits += 1
        tally.racket.append(float(np.linalg.norm(c.racket_velocity)))
        tally.exit_speed.append(float(np.linalg.norm(c.ball_velocity_after)))
        tally.points.append(c.point - p_c)
        tally.in_court += out.in_court
        tally.net_clear += out.net_clear
        if out.landing is not None:
            err = float(np.linalg.norm(out.landing - target))
            tally.errors.append(err)
    return err


def _row(
    i: int, feed: Any, plan: Any, res: Any, tally: _Tally, p_c: np.ndarray, err: float
) -> str:
    """The per-ball table row."""
    hit, out = res.contact is not None, res.outcome
    off = feed.contact_point - p_c
    v_in = np.linalg.norm(feed.flight.state_at(feed.contact_time)[1])
    land = court.to_court(out.landing) if hit and out.landing is not None else (np.nan,) * 2
    return (f"{i:4d} {off[0]:6.2f} {off[1]:6.2f} {off[2]:6.2f} {v_in:5.1f} "
            f"{1e3 * plan.face_miss:7.1f} {'yes' if hit else 'no':>4} "
            f"{tally.racket[-1] if hit else np.nan:5.1f} "
            f"{tally.exit_speed[-1] if hit else np.nan:5.1f} "
            f"{'yes' if hit and out.net_clear else 'no':>4} {land[0]:6.2f} {land[1]:6.2f} "
            f"{err:5.2f}")  # fmt: skip


def _return_all(
    args: argparse.Namespace, prim: Primitive, feeds: list[Any], target: np.ndarray,
    t_c: float, p_c: np.ndarray, model: Any,
) -> _Tally:  # fmt: skip
    """Plan, rehearse and simulate every ball; print the per-ball table unless quiet."""
    swing = aim.AffineSwing(prim, aim.AIM_JOINTS)
    tally = _Tally()
    if not args.quiet:
        print(_HEADER)
    for i, feed in enumerate(feeds):
        t1 = time.perf_counter()
        plan, res, _ = aim.plan_and_rehearse(prim, feed, target, contact_time=t_c, model=model,
                                             swing=swing, rehearsals=args.rehearsals)  # fmt: skip
        tally.plan_s += time.perf_counter() - t1
        tally.sim_time += res.t[-1] + model.opt.timestep
        err = _count(tally, plan, res, p_c, target)
        if not args.quiet:
            print(_row(i, feed, plan, res, tally, p_c, err))
    return tally


def _figures(
    args: argparse.Namespace, tally: _Tally, target_court: np.ndarray, fit_s: float,
    feed_s: float,
) -> dict[str, Any]:  # fmt: skip
    """The JSON summary of the run."""
    n = args.balls
    t = tally
    spread = np.ptp(np.array(t.points), axis=0) / 2 if t.points else np.full(3, np.nan)
    return {
        "balls": n,
        "seed": args.seed,
        "target": [float(v) for v in target_court],
        "hit_rate": t.hits / n,
        "in_court_rate": t.in_court / n,
        "net_clear_rate": t.net_clear / n,
        "landing_error_m": _mean(t.errors),
        "landed": len(t.errors),
        "racket_speed_mps": _mean(t.racket),
        "ball_exit_speed_mps": _mean(t.exit_speed),
        "realtime_factor": t.sim_time / t.wall if t.wall else float("nan"),
        "contact_spread_m": [round(float(v), 3) for v in spread],
        "tracking_rms_rad": float(np.sqrt(np.mean(np.square(t.rms)))) if t.rms else float("nan"),
        "fit_s": fit_s,
        "feed_ms_mean": 1e3 * feed_s / max(n, 1),
        "plan_and_rehearse_ms_mean": 1e3 * t.plan_s / max(n, 1),
        "rehearsals": args.rehearsals,
    }


def _calibrate(runs: list[tuple[Any, Any]], delays: str) -> dict[str, float]:
    """Fit the restitution model to the run's impacts for each delay; the best fit."""
    best: tuple[aim.Restitution, float] | None = None
    for delay_ms in (float(v) for v in delays.split(",")):
        samples = [s for pl, r in runs if (s := aim.impact_sample(pl, r, delay_ms / 1e3))]
        model_fit, rms_v = aim.calibrate_restitution(samples, delay=delay_ms / 1e3)
        print(
            f"calibration: delay {delay_ms:.1f} ms -> e {model_fit.e:.3f}, "
            f"alpha {model_fit.alpha:.3f}, velocity RMS {rms_v:.3f} m/s ({len(samples)})"
        )
        if best is None or rms_v < best[1]:
            best = (model_fit, rms_v)
    if best is None:
        raise SystemExit("--delays: no delay given")
    return {"e": best[0].e, "alpha": best[0].alpha, "delay_s": best[0].delay, "rms_mps": best[1]}


def main(argv: list[str] | None = None) -> dict:
    args = _parser().parse_args(argv)
    target_court = _target(args.target)
    target = court.to_world(target_court)
    path = args.demo or str(importlib.resources.files("dmp_lwppr.data") / "forehand_demo.h5")
    demo = Demonstration.load(path)
    model = sim.load_humanoid()
    t0 = time.perf_counter()
    prim = Primitive.fit(demo.t, demo.positions, joint_names=demo.joint_names)
    fit_s = time.perf_counter() - t0
    t_c = float(demo.metadata["contact_time"])
    p_c = np.array([demo.metadata[k] for k in ("contact_x", "contact_y", "contact_z")])
    t0 = time.perf_counter()
    feeds = machine.sample_feeds(p_c, args.balls, args.seed)
    feed_s = time.perf_counter() - t0
    tally = _return_all(args, prim, feeds, target, t_c, p_c, model)
    out: dict[str, Any] = _figures(args, tally, target_court, fit_s, feed_s)
    if args.calibrate:
        out["restitution_fit"] = _calibrate(tally.runs, args.delays)
    print(f"hit {out['hit_rate']:.2f}, in court {out['in_court_rate']:.2f}, over the net "
          f"{out['net_clear_rate']:.2f}, landing error {out['landing_error_m']:.2f} m, racket "
          f"{out['racket_speed_mps']:.1f} m/s, ball out {out['ball_exit_speed_mps']:.1f} m/s, "
          f"real-time factor {out['realtime_factor']:.1f}")  # fmt: skip
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
