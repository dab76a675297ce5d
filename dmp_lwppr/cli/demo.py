"""``dmp-lwppr demo``: run the tennis showcase (teacher, fit, return of launched balls)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from dmp_lwppr.cli._common import (
    UserError,
    about,
    epilog,
    headless_rendering,
    optional_function,
    optional_module,
    progress,
    supported_kwargs,
    wrap,
)


def _demo_target(text: str) -> tuple[float, float]:
    """``--target X,Y`` as two numbers inside the opponent's singles court."""
    from dmp_lwppr.tennis.court import parse_target

    try:
        x, y = parse_target(text)
    except ValueError as exc:
        raise UserError(f"--{exc}") from None
    return float(x), float(y)


def _cmd_demo(args: argparse.Namespace) -> int:
    import json

    headless_rendering()

    run = optional_function("tennis.showcase", "run", "demo")
    summary_text = getattr(optional_module("tennis.showcase", "demo"), "format_summary", None)
    out_dir = Path(args.out)
    if out_dir.exists() and not out_dir.is_dir():
        raise UserError(f"{args.out}: is a file; --out needs a folder")
    if args.balls < 1:
        raise UserError(f"{args.out}: --balls {args.balls} must be at least 1")
    if args.rehearsals < 0:
        raise UserError(f"{args.out}: --rehearsals {args.rehearsals} must be at least 0")
    optional: dict[str, Any] = {"progress": progress, "rehearsals": args.rehearsals}
    if args.seed is not None:
        optional["seed"] = args.seed
    if args.target is not None:
        optional["target"] = _demo_target(args.target)
    if args.demo_file is not None:
        if not Path(args.demo_file).is_file():
            raise UserError(f"{args.demo_file}: no such file")
        optional["demo_file"] = Path(args.demo_file)
    with about(args.out):
        result = run(out_dir=out_dir, n_balls=args.balls, **supported_kwargs(run, optional))
    if isinstance(result, dict) and summary_text is not None:
        print(summary_text(result))
        print(f"outputs in {out_dir}: {', '.join(map(str, result.get('outputs', [])))}")
    elif isinstance(result, dict):
        print(json.dumps(result, indent=2, default=str))
    elif result is not None:
        print(result)
    return 0


def _add_demo(sub: Any) -> None:
    """The ``demo`` sub-parser (see :func:`_cmd_demo`)."""
    fmt = argparse.RawDescriptionHelpFormatter
    p = sub.add_parser(
        "demo",
        help="run the tennis showcase (teacher, fit, return of launched balls)",
        description=wrap(
            "Run the full showcase: record the teacher's forehand, fit a primitive, "
            "and return balls launched at the humanoid."
        ),
        formatter_class=fmt,
        epilog=epilog("dmp-lwppr demo --out showcase --balls 5"),
    )
    p.add_argument("--out", default="out", metavar="DIR",
                   help="output folder (default ./out)")  # fmt: skip
    p.add_argument("--balls", type=int, default=8, metavar="N", help="balls to hit (default 8)")
    p.add_argument("--seed", type=int, help="seed of the ball positions (default 0)")
    p.add_argument("--demo", dest="demo_file", metavar="DEMO.h5",
                   help="demonstration to learn from (default the shipped forehand)")  # fmt: skip
    p.add_argument("--target", metavar="X,Y",
                   help="landing target, m beyond the net and m to the player's left "
                   "(default 8,0)")  # fmt: skip
    p.add_argument("--rehearsals", type=int, default=2, metavar="N",
                   help="aim corrections by simulating the swing (0: restitution model "
                   "only; default 2)")  # fmt: skip
    p.set_defaults(func=_cmd_demo)
