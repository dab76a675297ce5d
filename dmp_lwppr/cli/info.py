"""``dmp-lwppr info``: describe a dmp_lwppr HDF5 file (kind, schema version, contents)."""

from __future__ import annotations

import argparse
from typing import Any

from dmp_lwppr.cli._common import (
    UserError,
    about,
    epilog,
    rf_count,
    table,
    wrap,
)


def _info_demonstration(path: str) -> list[str]:
    from dmp_lwppr.recording.demonstration import load_demonstrations

    lines = []
    for d in load_demonstrations(path):
        lines.append(
            f"demonstration {d.name!r}: {d.n_joints} joint(s), {d.n_samples} samples, "
            f"{d.duration:.4g} s at {d.rate_hz:.4g} Hz"
            + (", with velocities" if d.velocities is not None else "")
            + (f", source {d.source!r}" if d.source else "")
        )
        rows = [
            (n, u, float(d.positions[0, j]), float(d.positions[-1, j]),
             float(d.positions[:, j].min()), float(d.positions[:, j].max()))
            for j, (n, u) in enumerate(zip(d.joint_names, d.units, strict=True))
        ]  # fmt: skip
        lines.append(table(("joint", "unit", "start", "end", "min", "max"), rows))
    return lines


def _info_primitive(path: str) -> list[str]:
    import numpy as np

    from dmp_lwppr.primitive.dmp import Primitive

    p = Primitive.load(path)
    demo_t = np.asarray(p.demo_t)
    lines = [
        f"primitive: {p.n_joints} joint(s), tau {p.tau:.4g} s, learnt from "
        f"{demo_t.shape[0]} samples ({1.0 / np.median(np.diff(demo_t)):.4g} Hz)"
    ]
    rows = [
        (name, p.policies[j], float(p.y0[j]), float(p.goal[j]),
         rf_count(p.regressors[j]))
        for j, name in enumerate(p.joint_names)
    ]  # fmt: skip
    lines.append(table(("joint", "policy", "start y0", "goal", "RFs"), rows))
    return lines


def _info_rollout(path: str) -> list[str]:
    import numpy as np

    from dmp_lwppr.primitive.trajectory import Trajectory

    tr = Trajectory.load(path)
    dt = np.diff(tr.t)
    lines = [
        f"rollout: {tr.n_joints} joint(s), {len(tr)} samples, {tr.t[-1] - tr.t[0]:.4g} s"
        f" at {1.0 / np.median(dt):.4g} Hz, speed {tr.speed:g}, tau {tr.tau:.4g} s"
        + (f"; states: {', '.join(tr.states)}" if tr.states else "")
    ]
    rows = []
    for j, name in enumerate(tr.joint_names):
        start = float(tr.start[j]) if tr.start is not None else float(tr.y[0, j])
        goal = float(tr.goal[j]) if tr.goal is not None else "-"
        rows.append((name, start, goal, float(tr.y[-1, j])))
    lines.append(table(("joint", "start", "goal", "final y"), rows))
    return lines


def _info_lwppr(path: str) -> list[str]:
    from dmp_lwppr.lwppr.regressor import LWPPR

    model = LWPPR.load(path)
    if rf_count(model) == "0":
        return ["lwppr: an unfitted model (no receptive field)"]
    lm = model.local_models(0)
    n_out = int(getattr(model, "n_outputs_", 1))
    return [
        f"lwppr: {rf_count(model)} receptive field(s) over {n_out} output(s), kernel input "
        f"dimension {lm.centers.shape[1]}, regression input dimension {lm.beta.shape[1]}, "
        f"intercept {bool(model.intercept)}; output 0: {lm.centers.shape[0]} trusted for "
        "prediction"
    ]


def _cmd_info(args: argparse.Namespace) -> int:
    from dmp_lwppr.recording import _h5

    path = args.file
    with about(path):
        kind, version = _h5.peek_kind(path)
        handler = {
            "demonstration": _info_demonstration,
            "primitive": _info_primitive,
            "rollout": _info_rollout,
            "lwppr": _info_lwppr,
        }.get(kind)
        if handler is None:
            raise UserError(f"{path}: unknown kind {kind!r}")
        body = handler(path)
    print(f"{path}: dmp_lwppr {kind} file, schema version {version}")
    for line in body:
        print(line)
    return 0


def _add_info(sub: Any) -> None:
    """The ``info`` sub-parser (see :func:`_cmd_info`)."""
    fmt = argparse.RawDescriptionHelpFormatter
    p = sub.add_parser(
        "info",
        help="describe a dmp_lwppr file",
        description=wrap("Print the kind, schema version and contents of a dmp_lwppr HDF5 file."),
        formatter_class=fmt,
        epilog=epilog("dmp-lwppr info prim.h5"),
    )
    p.add_argument("file", metavar="FILE.h5")
    p.set_defaults(func=_cmd_info)
