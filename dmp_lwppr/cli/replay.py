"""``dmp-lwppr replay``: roll a primitive out (new goal, start, speed) into a rollout file,
a CSV file, a rerun recording or MuJoCo frames.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from dmp_lwppr.cli._common import (
    Outputs,
    about,
    epilog,
    headless_rendering,
    optional_function,
    parse_float_assignments,
    positive_number,
    progress,
    wrap,
)


def _write_csv(path: Path, t: Any, y: Any, joint_names: Sequence[str]) -> None:
    """Positions as CSV: header ``t,<joint>,...``, one row per sample (readable by record)."""
    import numpy as np

    data = np.column_stack([np.asarray(t), np.asarray(y)])
    with open(path, "w", encoding="utf-8", newline="") as fh:
        fh.write(",".join(["t", *joint_names]) + "\n")
        np.savetxt(fh, data, delimiter=",", fmt="%.17g")


def _humanoid_scene(traj: Any) -> Any:
    """The humanoid tracking ``traj`` in MuJoCo, as a rerun scene, if every joint of the
    trajectory is a joint of the shipped humanoid (a forehand replay); else None."""
    import importlib

    # by full name: ``from dmp_lwppr.sim import humanoid`` goes through the package's lazy
    # attributes, which do not see a module already in ``sys.modules`` under its name
    sim = importlib.import_module("dmp_lwppr.sim.humanoid")
    sim_model = importlib.import_module("dmp_lwppr.sim.model")

    model = sim.load_humanoid()
    if not set(traj.joint_names) <= set(sim_model.joint_names(model)):
        return None
    from dmp_lwppr.viz import SceneReplay  # type: ignore[import-not-found, unused-ignore]

    progress("simulating the humanoid ...")
    return SceneReplay.from_sim(sim.run_trajectory(traj, model=model), model, label="replay")


def _cmd_replay(args: argparse.Namespace) -> int:
    from dmp_lwppr.primitive.dmp import Primitive

    src = args.primitive
    with Outputs([src]) as out:
        stage = out.claim(args.output)
        csv_stage = out.claim(args.csv) if args.csv else None
        rrd = out.claim(args.rerun) if args.rerun else None
        frames = out.claim(args.frames, folder=True) if args.frames else None
        with about(src):
            prim = Primitive.load(src)
            names = list(prim.joint_names)
            goal = parse_float_assignments(args.goal, "--goal", src, names)
            start = parse_float_assignments(args.start, "--start", src, names)
            progress("rolling out ...")
            traj = prim.rollout(
                goal=goal or None, start=start or None, speed=args.speed,
                duration=args.duration, dt=args.dt,
            )  # fmt: skip
            traj.save(stage)
            if csv_stage is not None:
                _write_csv(csv_stage, traj.t, traj.y, traj.joint_names)
        if frames is not None:
            headless_rendering()
            render = optional_function("sim.humanoid", "render_frames", args.frames)
            progress(f"rendering frames into {args.frames} ...")
            with about(args.frames):
                render(traj, frames)
        if rrd is not None:
            from dmp_lwppr.viz import write_recording  # type: ignore[import-not-found, unused-ignore]

            scene = _humanoid_scene(traj)
            progress(f"writing {args.rerun} ...")
            with about(args.rerun):
                write_recording(rrd, primitive=prim, rollouts={"replay": traj}, scene=scene)
        out.commit()
    print(
        f"wrote {args.output}: {len(traj)} samples over {traj.t[-1] - traj.t[0]:.4g} s, "
        f"speed {traj.speed:g}"
    )
    return 0


def _add_replay(sub: Any) -> None:
    """The ``replay`` sub-parser (see :func:`_cmd_replay`)."""
    fmt = argparse.RawDescriptionHelpFormatter
    p = sub.add_parser(
        "replay",
        help="roll a primitive out, to a new goal, start or speed",
        description=wrap("Integrate a primitive and write the trajectory (rollout file)."),
        formatter_class=fmt,
        epilog=epilog("""
            dmp-lwppr replay prim.h5 --goal elbow=1.2 --start shoulder=0.1 --speed 2 \\
                --dt 0.002 -o rollout.h5 --csv rollout.csv --rerun replay.rrd
        """),
    )
    p.add_argument("primitive", metavar="PRIM.h5", help="primitive file")
    p.add_argument("-o", "--output", required=True, metavar="ROLLOUT.h5", help="output file")
    p.add_argument("--goal", action="append", metavar="NAME=VALUE", help="goal of a joint "
                   "(repeatable, or comma-separated; others keep the demonstrated goal)")  # fmt: skip
    p.add_argument("--start", action="append", metavar="NAME=VALUE", help="start of a joint "
                   "(repeatable, or comma-separated; others keep the demonstrated start)")  # fmt: skip
    p.add_argument("--speed", type=positive_number, default=1.0, help="speed factor (default 1)")
    p.add_argument("--dt", type=positive_number, metavar="S", help="time step in seconds")
    p.add_argument("--duration", type=positive_number, metavar="S", help="duration in seconds")
    p.add_argument("--csv", metavar="F", help="also write the positions as CSV")
    p.add_argument("--rerun", metavar="OUT.rrd", help="also write a rerun recording")
    p.add_argument("--frames", metavar="DIR", help="also render MuJoCo frames into DIR")
    p.set_defaults(func=_cmd_replay)
