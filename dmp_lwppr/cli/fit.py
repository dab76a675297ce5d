"""``dmp-lwppr fit``: learn a primitive from a demonstration, print its reproduction error.

The flags of the primitive's constants come from the one list,
:data:`dmp_lwppr.primitive.constants.CONSTANTS`; the regressor's from :data:`FIT_REGRESSOR`.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from typing import Any

from dmp_lwppr.cli._common import (
    Outputs,
    UserError,
    about,
    epilog,
    finite_number,
    joint_list,
    parse_assignments,
    progress,
    rf_count,
    table,
    wrap,
)
from dmp_lwppr.primitive.constants import CONSTANTS, POLICIES, Constant

#: ``fit`` options passed to each joint's LWPPR (``Primitive.fit(regressor={...})``).
FIT_REGRESSOR: tuple[tuple[str, str, str], ...] = (
    ("--init-d", "init_D", "initial distance metric D_def of new receptive fields (with "
                "--rf-width loo, the centre of the width search)"),
    ("--w-gen", "w_gen", "activation below which a new receptive field is created"),
    ("--w-prune", "w_prune", "activation above which overlapping receptive fields are pruned"),
    ("--init-lambda", "init_lambda", "initial forgetting factor of the LWPPR updates"),
    ("--final-lambda", "final_lambda", "final forgetting factor of the LWPPR updates"),
    ("--penalty", "penalty", "penalty on the distance metric (eq. 7)"),
)  # fmt: skip


def _bandwidth(text: str) -> float | str:
    """argparse type of ``--bandwidth``: ``gcv`` or a fraction of the duration."""
    if text == "gcv":
        return text
    value = finite_number(text)
    if not 0 <= value <= 1:
        raise argparse.ArgumentTypeError(
            f"{text!r} must be 'gcv' or a fraction of the duration, in [0, 1]"
        )
    return value


def _none_or_number(text: str) -> float | None:
    """argparse type of a constant that may be None: ``none`` or a finite number."""
    return None if text.strip().lower() == "none" else finite_number(text)


def _add_constant(p: argparse.ArgumentParser, c: Constant) -> None:
    """The flag of one constant of :data:`dmp_lwppr.primitive.constants.CONSTANTS`."""
    kw: dict[str, Any] = {"dest": c.name, "help": c.help, "default": argparse.SUPPRESS}
    if c.kind == "choice":
        kw["choices"] = list(c.choices)
    elif c.kind == "bandwidth":
        kw.update(type=_bandwidth, metavar="X|gcv")
    elif c.kind in ("optional_positive", "floor"):
        kw.update(type=_none_or_number, metavar="X|none")
    else:
        kw.update(type=finite_number, metavar="X")
    p.add_argument(c.flag, **kw)


def _fit_kwargs(args: argparse.Namespace, label: str, joint_names: Sequence[str]) -> dict:
    """The keywords of ``Primitive.fit`` that the flags set (checked by ``fit`` itself)."""
    given = vars(args)
    kwargs: dict[str, Any] = {c.name: given[c.name] for c in CONSTANTS if c.name in given}
    regressor = {key: given[key] for _, key, _ in FIT_REGRESSOR if given[key] is not None}
    if regressor:
        kwargs["regressor"] = regressor
    policies = parse_assignments(args.policy, "--policy", label)
    for name, value in policies.items():
        if name not in joint_names:
            raise UserError(
                f"{label}: --policy {name}={value}: unknown joint {name!r} "
                f"(joints: {', '.join(joint_names)})"
            )
        if value not in POLICIES:
            raise UserError(
                f"{label}: --policy {name}={value}: expected 'proportional' or 'fixed'"
            )
    if policies:
        kwargs["policies"] = policies
    return kwargs


def _error_table(names: Sequence[str], rms: Any, rel: Any, units: Sequence[str],
                 primitive: Any) -> str:  # fmt: skip
    """The per-joint reproduction table printed by ``fit``."""
    rows = []
    for j, (name, e, r, u) in enumerate(zip(names, rms, rel, units, strict=True)):
        rr = "-" if not math.isfinite(r) else f"{100 * r:.3f}%"
        rows.append((name, f"{e:.3g} {u}", rr, primitive.policies[j],
                     rf_count(primitive.regressors[j])))  # fmt: skip
    return table(("joint", "RMS error", "RMS / range", "policy", "RFs"), rows)


def _cmd_fit(args: argparse.Namespace) -> int:
    from dmp_lwppr.primitive.dmp import Primitive, reproduction_errors
    from dmp_lwppr.recording.demonstration import Demonstration

    src = args.demo
    with Outputs([src]) as out:
        stage = out.claim(args.output)
        rrd = out.claim(args.rerun) if args.rerun else None
        with about(src):
            demo = Demonstration.load(src, name=args.name)
            if args.joints:
                demo = demo.select(args.joints)
            kwargs = _fit_kwargs(args, src, demo.joint_names)
            progress(f"fitting {demo.n_joints} joint(s) on {demo.n_samples} samples ...")
            prim = Primitive.fit(demo.t, demo.positions, joint_names=list(demo.joint_names),
                                 **kwargs)  # fmt: skip
            progress("checking the reproduction ...")
            rms, rel = reproduction_errors(prim, demo.t, demo.positions)
            prim.save(stage)
            if rrd is not None:
                from dmp_lwppr.viz import write_recording  # type: ignore[import-not-found, unused-ignore]

                progress(f"writing {args.rerun} ...")
                reproduction = prim.rollout(dt=float(1.0 / demo.rate_hz))
                write_recording(
                    rrd, demonstration=demo, primitive=prim,
                    rollouts={"reproduction": reproduction},
                )  # fmt: skip
        out.commit()
    print(f"wrote {args.output}: primitive of {demo.n_joints} joint(s), tau {prim.tau:.4g} s")
    print(_error_table(demo.joint_names, rms, rel, demo.units, prim))
    return 0


def _add_fit(sub: Any) -> None:
    """The ``fit`` sub-parser (see :func:`_cmd_fit`)."""
    fmt = argparse.RawDescriptionHelpFormatter
    p = sub.add_parser(
        "fit",
        help="learn a primitive from a demonstration",
        description=wrap(
            "Fit one movement system (eq. 9) per joint, its forcing term an LWPPR "
            "model, to a demonstration; print the reproduction error per joint."
        ),
        formatter_class=fmt,
        epilog=epilog("""
            dmp-lwppr fit demo.h5 -o prim.h5 --w-gen 0.2 --policy elbow=fixed \\
                --rerun fit.rrd
        """),
    )
    p.add_argument("demo", metavar="DEMO.h5", help="demonstration file")
    p.add_argument("-o", "--output", required=True, metavar="PRIM.h5", help="output file")
    p.add_argument("--name", help="which demonstration of the file (if it holds several)")
    p.add_argument("--joints", type=joint_list, metavar="a,b,c", help="joints to learn")
    for c in CONSTANTS:
        _add_constant(p, c)
    for flag, key, text in FIT_REGRESSOR:
        p.add_argument(flag, dest=key, type=finite_number, metavar="X", help=text)
    p.add_argument("--policy", action="append", metavar="NAME=proportional|fixed",
                   help="amplitude policy of a joint (repeatable, or comma-separated)")  # fmt: skip
    p.add_argument("--rerun", metavar="OUT.rrd", help="also write a rerun recording")
    p.set_defaults(func=_cmd_fit)
