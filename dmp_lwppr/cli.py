"""The ``dmp-lwppr`` command line: record, fit, replay, info, view, demo.

Every subcommand is a thin layer over the library: it reads its inputs, calls the public
API, and writes its outputs atomically. The heavy parts (the regressor, MuJoCo, rerun) are
imported inside the subcommand that needs them, so ``dmp-lwppr --help`` stays fast.

User errors (a missing or corrupt file, an unknown joint, NaN in the data, a malformed
``NAME=VALUE``, an output that would overwrite an input, ...) exit with status 2 and print
one line on stderr, ``dmp-lwppr: error: <file>: <problem>``; nothing is written then, and
inputs are never modified. Every output of a command appears only once all of them have
been produced.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import math
import os
import sys
import textwrap
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any, NoReturn

from dmp_lwppr.recording import _files

PROG = "dmp-lwppr"


class UserError(Exception):
    """A problem with what the user asked for; printed as one line, exit status 2."""


# ----------------------------------------------------------------------------------------
# small helpers
# ----------------------------------------------------------------------------------------


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _progress(message: str) -> None:
    """Report progress on stderr, only when it is a terminal."""
    stream = sys.stderr
    if stream is not None and hasattr(stream, "isatty") and stream.isatty():
        print(f"{PROG}: {message}", file=stream, flush=True)


@contextlib.contextmanager
def _about(path: str | os.PathLike[str] | None) -> Iterator[None]:
    """Prefix a ``ValueError`` raised inside with the file it concerns (unless it has it)."""
    try:
        yield
    except UserError:
        raise
    except ValueError as exc:
        msg = _one_line(str(exc))
        label = os.fspath(path) if path is not None else None
        if label and not msg.startswith(label):
            msg = f"{label}: {msg}"
        raise UserError(msg) from exc


def _optional_module(name: str, what: str) -> Any:
    """Import ``dmp_lwppr.<name>``; a clear user error if this installation lacks it."""
    full = f"dmp_lwppr.{name}"
    try:
        return importlib.import_module(full)
    except ModuleNotFoundError as exc:
        if exc.name in (full, "dmp_lwppr", name):
            raise UserError(f"{what}: {full} is not available in this installation") from None
        raise UserError(
            f"{what}: {full} needs the package {exc.name!r}, which is not installed"
        ) from None


def _optional_function(module: str, func: str, what: str) -> Callable[..., Any]:
    mod = _optional_module(module, what)
    fn = getattr(mod, func, None)
    if fn is None:
        raise UserError(f"{what}: dmp_lwppr.{module} has no {func}() in this installation")
    return fn


def _parse_assignments(items: Sequence[str] | None, option: str, label: str) -> dict[str, str]:
    """``["a=1", "b=2"]`` (or ``"a=1,b=2"`` in one item) -> ``{"a": "1", "b": "2"}``."""
    out: dict[str, str] = {}
    for item in items or ():
        if not item.replace(",", "").strip():
            raise UserError(f"{label}: {option} {item!r} names nothing (expected NAME=VALUE)")
        for part in item.split(","):
            part = part.strip()
            if not part:
                continue
            name, sep, value = part.partition("=")
            name, value = name.strip(), value.strip()
            if not sep or not name or not value:
                raise UserError(f"{label}: {option} {part!r} is not NAME=VALUE")
            if name in out:
                raise UserError(f"{label}: {option} gives {name!r} twice")
            out[name] = value
    return out


def _parse_float_assignments(
    items: Sequence[str] | None, option: str, label: str, joint_names: Sequence[str]
) -> dict[str, float]:
    out: dict[str, float] = {}
    for name, value in _parse_assignments(items, option, label).items():
        if name not in joint_names:
            raise UserError(
                f"{label}: {option} {name}={value}: unknown joint {name!r} "
                f"(joints: {', '.join(joint_names)})"
            )
        try:
            number = float(value)
        except ValueError:
            raise UserError(
                f"{label}: {option} {name}={value}: {value!r} is not a number"
            ) from None
        if not math.isfinite(number):
            raise UserError(f"{label}: {option} {name}={value}: {value!r} is not finite")
        out[name] = number
    return out


def _parse_trim(text: str, label: str) -> tuple[float | None, float | None]:
    lo, sep, hi = text.partition(":")
    if not sep:
        raise UserError(f"{label}: --trim {text!r} is not T0:T1 (seconds; either may be empty)")
    try:
        t0 = float(lo) if lo.strip() else None
        t1 = float(hi) if hi.strip() else None
    except ValueError:
        raise UserError(f"{label}: --trim {text!r} is not T0:T1 with numbers") from None
    return t0, t1


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be a positive number")
    return value


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} must be finite")
    return value


def _size(text: str) -> int:
    try:
        return _files.parse_bytes(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _joint_list(text: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise argparse.ArgumentTypeError(f"{text!r} names no joint")
    return names


# ----------------------------------------------------------------------------------------
# outputs: staged in their folder, moved into place together at the end
# ----------------------------------------------------------------------------------------


class _Outputs:
    """A command's outputs, staged and committed together (:class:`_files.OutputSet`).

    Problems are :class:`UserError`; a message naming a staging file names its
    destination instead.
    """

    def __init__(self, inputs: Sequence[str | os.PathLike[str]]) -> None:
        from dmp_lwppr.recording import _files

        self._set = _files.OutputSet(inputs)

    def claim(self, dest: str | os.PathLike[str], *, folder: bool = False) -> Path:
        """Check ``dest`` and return the staging path to write it to."""
        try:
            return self._set.claim(dest, folder=folder)
        except ValueError as exc:
            raise UserError(_one_line(str(exc))) from None

    def commit(self) -> None:
        """Move every staged output into place."""
        self._set.commit()

    def __enter__(self) -> _Outputs:
        return self

    def __exit__(self, exc_type: Any, exc: BaseException | None, tb: Any) -> None:
        try:
            if isinstance(exc, UserError | ValueError):
                text = self._set.relabel(str(exc))
                if text != str(exc):
                    raise UserError(_one_line(text)) from exc
            if isinstance(exc, OSError) and exc.filename is not None:
                exc.filename = self._set.relabel(os.fspath(exc.filename))
        finally:
            self._set.discard()


def _write_csv(path: Path, t: Any, y: Any, joint_names: Sequence[str]) -> None:
    """Positions as CSV: header ``t,<joint>,...``, one row per sample (readable by record)."""
    import numpy as np

    data = np.column_stack([np.asarray(t), np.asarray(y)])
    with open(path, "w", encoding="utf-8", newline="") as fh:
        fh.write(",".join(["t", *joint_names]) + "\n")
        np.savetxt(fh, data, delimiter=",", fmt="%.17g")


# ----------------------------------------------------------------------------------------
# record
# ----------------------------------------------------------------------------------------


#: ``record`` input formats, by file extension (compared in lower case).
RECORD_FORMATS: dict[str, str] = {".csv": "csv", ".npz": "npz", ".h5": "h5", ".hdf5": "h5"}


def _record_input(args: argparse.Namespace) -> tuple[str | None, str | None]:
    """``(format, path)`` of ``record``'s input: ``("csv" | "npz" | "h5", path)``, or
    ``(None, None)`` for ``--teacher``.

    A positional FILE gets its format from ``--format`` if given, else from its extension
    (:data:`RECORD_FORMATS`); ``--csv/--npz/--h5 F`` name theirs.
    """
    flags = [(f, getattr(args, f)) for f in ("csv", "npz", "h5") if getattr(args, f)]
    given = [f"--{f}" for f, _ in flags] + (["--teacher"] if args.teacher else [])
    valid = ", ".join(sorted(RECORD_FORMATS))
    if args.file is None:
        if args.format:
            src = flags[0][1] if flags else f"--teacher {args.teacher}"
            raise UserError(f"{src}: --format applies to a positional FILE only")
        if not given:
            raise UserError(
                "record: no input; give a recording FILE (" + valid + "), "
                "--csv/--npz/--h5 F or --teacher forehand"
            )
        return (flags[0][0], flags[0][1]) if flags else (None, None)
    if given:
        raise UserError(f"{args.file}: give the input once, as FILE or with {given[0]}, not both")
    if args.format:
        return args.format, args.file
    suffix = Path(args.file).suffix.lower()
    fmt = RECORD_FORMATS.get(suffix)
    if fmt is None:
        what = f"extension {suffix!r}" if suffix else "no extension"
        raise UserError(
            f"{args.file}: cannot tell the format from {what}; valid extensions "
            f"{valid} (or --format csv|npz|h5)"
        )
    return fmt, args.file


def _cmd_record(args: argparse.Namespace) -> int:
    from dmp_lwppr.recording import demonstration as recording

    fmt, src = _record_input(args)
    label = src if src is not None else f"--teacher {args.teacher}"
    if args.time_column and fmt != "csv":
        raise UserError(f"{label}: --time-column applies to CSV input only")
    if args.name is not None and not args.name.strip():
        raise UserError(f"{label}: --name {args.name!r} is empty")
    lock = _files.folder_lock(args.output) if args.append else contextlib.nullcontext()
    with lock, _Outputs([src] if src else []) as out:
        stage = out.claim(args.output)
        with _about(src):
            if fmt == "csv":
                demo = recording.from_csv(
                    src,
                    time_column=args.time_column,
                    units=args.units or "rad",
                    name=args.name if args.name is not None else "demo",
                )
            elif fmt == "npz":
                demo = recording.from_npz(
                    src,
                    units=args.units or "rad",
                    name=args.name if args.name is not None else "demo",
                )
            elif fmt == "h5":
                demo = recording.from_h5(src, name=args.name)
            else:
                make = _optional_function("tennis.teacher", "forehand_demonstration", label)
                _progress("simulating the forehand teacher ...")
                demo = make(seed=args.seed, rate_hz=args.rate)
                if args.name is not None:
                    demo = demo.with_name(args.name)
        with _about(label):
            rename = _parse_assignments(args.rename, "--rename", label)
            if args.joints or rename:
                demo = demo.select(args.joints or list(demo.joint_names), rename=rename)
            if args.trim:
                demo = demo.trim(*_parse_trim(args.trim, label))
            if args.resample:
                demo = demo.resample(args.resample)
            if args.units and fmt not in ("csv", "npz"):
                demo = demo.with_units(args.units)
        existing: list = []
        if args.append and Path(args.output).exists():
            with _about(args.output):
                existing = recording.load_demonstrations(args.output)
            if demo.name in [d.name for d in existing]:
                raise UserError(
                    f"{args.output}: already holds a demonstration named {demo.name!r}; "
                    "choose another with --name"
                )
        with _about(label):
            recording.save_demonstrations(stage, [*existing, demo])
        out.commit()
    print(
        f"wrote {args.output}: demonstration {demo.name!r}, {demo.n_joints} joint(s), "
        f"{demo.n_samples} samples, {demo.duration:.4g} s at {demo.rate_hz:.4g} Hz"
        + (f" (after {len(existing)} already there)" if existing else "")
    )
    return 0


# ----------------------------------------------------------------------------------------
# fit
# ----------------------------------------------------------------------------------------

#: ``fit`` options passed to ``Primitive.fit`` as keyword arguments: (flag, keyword, help).
FIT_CONSTANTS: tuple[tuple[str, str, str], ...] = (
    ("--a-z", "a_z", "transformation gain a_z of eq. (9), per unit of tau "
     "(default 4 a_y b_z)"),
    ("--b-z", "b_z", "transformation gain b_z of eq. (9)"),
    ("--a-y", "a_y", "transformation gain a_y of eq. (9), per unit of tau"),
    ("--a-s", "a_s", "phase gain a_s of eq. (9), per unit of tau"),
    ("--a-r", "a_r", "goal-tracker gain a_r of eq. (9), per unit of tau"),
    ("--a-v", "a_v", "scaling gain a_v of eq. (9), per unit of tau (default 4 b_v)"),
    ("--b-v", "b_v", "scaling gain b_v of eq. (9)"),
    ("--b", "b", "phase drive b of eq. (9)"),
    ("--max-step", "max_step", "largest integration substep, as a fraction of tau"),
    ("--amplitude-threshold", "amplitude_threshold",
     "|g - y0| / range of motion below which a joint gets the 'fixed' policy"),
)  # fmt: skip

#: ``fit`` options passed to each joint's LWPPR (``Primitive.fit(regressor={...})``).
FIT_REGRESSOR: tuple[tuple[str, str, str], ...] = (
    ("--init-d", "init_D", "initial distance metric D_def of new receptive fields"),
    ("--w-gen", "w_gen", "activation below which a new receptive field is created"),
    ("--w-prune", "w_prune", "activation above which overlapping receptive fields are pruned"),
    ("--init-lambda", "init_lambda", "initial forgetting factor of the LWPPR updates"),
    ("--final-lambda", "final_lambda", "final forgetting factor of the LWPPR updates"),
    ("--penalty", "penalty", "penalty on the distance metric (eq. 7)"),
)  # fmt: skip


def _bandwidth(text: str) -> float | str:
    if text == "gcv":
        return text
    value = _finite(text)
    if not 0 <= value <= 1:
        raise argparse.ArgumentTypeError(
            f"{text!r} must be 'gcv' or a fraction of the duration, in [0, 1]"
        )
    return value


def _fit_kwargs(args: argparse.Namespace, label: str, joint_names: Sequence[str]) -> dict:
    kwargs: dict[str, Any] = {}
    for _, key, _ in FIT_CONSTANTS:
        value = getattr(args, key)
        if value is not None:
            kwargs[key] = value
    regressor = {key: getattr(args, key) for _, key, _ in FIT_REGRESSOR
                 if getattr(args, key) is not None}  # fmt: skip
    if regressor:
        kwargs["regressor"] = regressor
    if args.bandwidth is not None:
        kwargs["bandwidth"] = args.bandwidth
    if args.opposite_goal is not None:
        kwargs["opposite_goal"] = args.opposite_goal
    policies = _parse_assignments(args.policy, "--policy", label)
    for name, value in policies.items():
        if name not in joint_names:
            raise UserError(
                f"{label}: --policy {name}={value}: unknown joint {name!r} "
                f"(joints: {', '.join(joint_names)})"
            )
        if value not in ("proportional", "fixed"):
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
                     _rf_count(primitive.regressors[j])))  # fmt: skip
    return _table(("joint", "RMS error", "RMS / range", "policy", "RFs"), rows)


def _cmd_fit(args: argparse.Namespace) -> int:
    from dmp_lwppr.primitive.dmp import Primitive, reproduction_errors
    from dmp_lwppr.recording.demonstration import Demonstration

    src = args.demo
    with _Outputs([src]) as out:
        stage = out.claim(args.output)
        rrd = out.claim(args.rerun) if args.rerun else None
        with _about(src):
            demo = Demonstration.load(src, name=args.name)
            if args.joints:
                demo = demo.select(args.joints)
            kwargs = _fit_kwargs(args, src, demo.joint_names)
            _progress(f"fitting {demo.n_joints} joint(s) on {demo.n_samples} samples ...")
            prim = Primitive.fit(demo.t, demo.positions, joint_names=list(demo.joint_names),
                                 **kwargs)  # fmt: skip
            _progress("checking the reproduction ...")
            rms, rel = reproduction_errors(prim, demo.t, demo.positions)
            prim.save(stage)
            if rrd is not None:
                write_recording = _optional_function("viz", "write_recording", args.rerun)
                _progress(f"writing {args.rerun} ...")
                reproduction = prim.rollout(dt=float(1.0 / demo.rate_hz))
                write_recording(
                    rrd, demonstration=demo, primitive=prim,
                    rollouts={"reproduction": reproduction},
                )  # fmt: skip
        out.commit()
    print(f"wrote {args.output}: primitive of {demo.n_joints} joint(s), tau {prim.tau:.4g} s")
    print(_error_table(demo.joint_names, rms, rel, demo.units, prim))
    return 0


# ----------------------------------------------------------------------------------------
# replay
# ----------------------------------------------------------------------------------------


def _humanoid_scene(traj: Any) -> Any:
    """The humanoid tracking ``traj`` in MuJoCo, as a rerun scene, if every joint of the
    trajectory is a joint of the shipped humanoid (a forehand replay); else None."""
    from dmp_lwppr.sim import humanoid as sim
    from dmp_lwppr.sim import model as sim_model

    model = sim.load_humanoid()
    if not set(traj.joint_names) <= set(sim_model.joint_names(model)):
        return None
    from dmp_lwppr.viz import SceneReplay

    _progress("simulating the humanoid ...")
    return SceneReplay.from_sim(sim.run_trajectory(traj, model=model), model, label="replay")


def _cmd_replay(args: argparse.Namespace) -> int:
    from dmp_lwppr.primitive.dmp import Primitive

    src = args.primitive
    with _Outputs([src]) as out:
        stage = out.claim(args.output)
        csv_stage = out.claim(args.csv) if args.csv else None
        rrd = out.claim(args.rerun) if args.rerun else None
        frames = out.claim(args.frames, folder=True) if args.frames else None
        with _about(src):
            prim = Primitive.load(src)
            names = list(prim.joint_names)
            goal = _parse_float_assignments(args.goal, "--goal", src, names)
            start = _parse_float_assignments(args.start, "--start", src, names)
            _progress("rolling out ...")
            traj = prim.rollout(
                goal=goal or None, start=start or None, speed=args.speed,
                duration=args.duration, dt=args.dt,
            )  # fmt: skip
            traj.save(stage)
            if csv_stage is not None:
                _write_csv(csv_stage, traj.t, traj.y, traj.joint_names)
        if frames is not None:
            _headless_rendering()
            render = _optional_function("sim.humanoid", "render_frames", args.frames)
            _progress(f"rendering frames into {args.frames} ...")
            with _about(args.frames):
                render(traj, frames)
        if rrd is not None:
            write_recording = _optional_function("viz", "write_recording", args.rerun)
            scene = _humanoid_scene(traj)
            _progress(f"writing {args.rerun} ...")
            with _about(args.rerun):
                write_recording(rrd, primitive=prim, rollouts={"replay": traj}, scene=scene)
        out.commit()
    print(
        f"wrote {args.output}: {len(traj)} samples over {traj.t[-1] - traj.t[0]:.4g} s, "
        f"speed {traj.speed:g}"
    )
    return 0


# ----------------------------------------------------------------------------------------
# info
# ----------------------------------------------------------------------------------------


def _table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    cells = [[str(h) for h in header]] + [[_fmt(c) for c in row] for row in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) if i == 0 else c.rjust(w)
                       for i, (c, w) in enumerate(zip(r, widths, strict=True))).rstrip()
             for r in cells]  # fmt: skip
    return "\n".join("  " + line for line in lines)


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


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
        lines.append(_table(("joint", "unit", "start", "end", "min", "max"), rows))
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
         _rf_count(p.regressors[j]))
        for j, name in enumerate(p.joint_names)
    ]  # fmt: skip
    lines.append(_table(("joint", "policy", "start y0", "goal", "RFs"), rows))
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
    lines.append(_table(("joint", "start", "goal", "final y"), rows))
    return lines


def _rf_count(model: Any) -> str:
    """Receptive fields of a regressor: ``"12"``, ``"12+9"`` (several outputs), ``"0"``."""
    try:
        n = model.n_receptive_fields_
    except AttributeError:  # a model that has seen no data
        return "0"
    return "+".join(str(int(k)) for k in n) if isinstance(n, list | tuple) else str(int(n))


def _info_lwppr(path: str) -> list[str]:
    from dmp_lwppr.lwppr.regressor import LWPPR

    model = LWPPR.load(path)
    if _rf_count(model) == "0":
        return ["lwppr: an unfitted model (no receptive field)"]
    lm = model.local_models(0)
    n_out = int(getattr(model, "n_outputs_", 1))
    return [
        f"lwppr: {_rf_count(model)} receptive field(s) over {n_out} output(s), kernel input "
        f"dimension {lm.centers.shape[1]}, regression input dimension {lm.beta.shape[1]}, "
        f"intercept {bool(model.intercept)}; output 0: {lm.centers.shape[0]} trusted for "
        "prediction"
    ]


def _cmd_info(args: argparse.Namespace) -> int:
    from dmp_lwppr.recording import _h5

    path = args.file
    with _about(path):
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


# ----------------------------------------------------------------------------------------
# view, demo
# ----------------------------------------------------------------------------------------


def _cmd_view(args: argparse.Namespace) -> int:
    from dmp_lwppr.recording import _h5

    src = args.file
    with _Outputs([src]) as out:
        rrd = out.claim(args.rrd) if args.rrd else None
        with _about(src):
            kind, _ = _h5.peek_kind(src)  # a clear error for a missing or foreign file
            _check_view_times(src, kind)
            view_file = _optional_function("viz", "view_file", src)
            _progress(f"converting {src} for rerun ...")
            extra = {"name": args.name} if args.name else {}
            result = view_file(src, out_rrd=rrd, spawn=args.spawn, **extra)
        out.commit()
    if args.rrd:
        print(f"wrote {args.rrd}")
    elif result is not None and not args.spawn:
        print(f"wrote {result}")
    return 0


def _check_view_times(path: str, kind: str) -> None:
    """rerun's time line is int64 nanoseconds: refuse times it would drop (|t| > 9.2e9 s)."""
    from dmp_lwppr._validation import check_times
    from dmp_lwppr.recording import _h5

    names = {"rollout": ["t"], "primitive": ["demo_t"]}.get(kind, [])
    with _h5.open_for_reading(path) as f:
        if kind == "demonstration" and isinstance(f.get("demonstrations"), _h5.h5py.Group):
            names = [f"demonstrations/{n}/t" for n in f["demonstrations"]]
        for name in names:
            if name in f:
                group, _, leaf = name.rpartition("/")
                t = _h5.read_array(f[group] if group else f, leaf, ndim=1)
                check_times(f"dataset '/{name}'", t - (t[0] if kind != "rollout" else 0.0))


def _supported_kwargs(fn: Callable[..., Any], kwargs: dict[str, Any]) -> dict[str, Any]:
    """The entries of ``kwargs`` that ``fn`` accepts (all of them if it takes ``**kw``)."""
    import inspect

    try:
        params = inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return kwargs
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return kwargs
    return {k: v for k, v in kwargs.items() if k in params}


def _headless_rendering() -> None:
    """Use MuJoCo's EGL backend when there is no display and the user chose none.

    Must run before ``mujoco`` is imported (it reads ``MUJOCO_GL`` then).
    """
    if not any(os.environ.get(v) for v in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY")):
        os.environ["MUJOCO_GL"] = "egl"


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

    _headless_rendering()

    run = _optional_function("tennis.showcase", "run", "demo")
    summary_text = getattr(_optional_module("tennis.showcase", "demo"), "format_summary", None)
    out_dir = Path(args.out)
    if out_dir.exists() and not out_dir.is_dir():
        raise UserError(f"{args.out}: is a file; --out needs a folder")
    if args.balls < 1:
        raise UserError(f"{args.out}: --balls {args.balls} must be at least 1")
    if args.rehearsals < 0:
        raise UserError(f"{args.out}: --rehearsals {args.rehearsals} must be at least 0")
    optional: dict[str, Any] = {"progress": _progress, "rehearsals": args.rehearsals}
    if args.seed is not None:
        optional["seed"] = args.seed
    if args.target is not None:
        optional["target"] = _demo_target(args.target)
    if args.demo_file is not None:
        if not Path(args.demo_file).is_file():
            raise UserError(f"{args.demo_file}: no such file")
        optional["demo_file"] = Path(args.demo_file)
    with _about(args.out):
        result = run(out_dir=out_dir, n_balls=args.balls, **_supported_kwargs(run, optional))
    if isinstance(result, dict) and summary_text is not None:
        print(summary_text(result))
        print(f"outputs in {out_dir}: {', '.join(map(str, result.get('outputs', [])))}")
    elif isinstance(result, dict):
        print(json.dumps(result, indent=2, default=str))
    elif result is not None:
        print(result)
    return 0


# ----------------------------------------------------------------------------------------
# the parser
# ----------------------------------------------------------------------------------------


class _Parser(argparse.ArgumentParser):
    """argparse with usage errors on one line (``dmp-lwppr: error: ...``), status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{PROG}: error: {self.prog}: {_one_line(message)} (see --help)\n")


def _wrap(text: str) -> str:
    return textwrap.fill(text, width=79)


def _epilog(text: str) -> str:
    return "Example:\n" + textwrap.indent(textwrap.dedent(text).strip("\n"), "  ")


def build_parser() -> argparse.ArgumentParser:
    """The ``dmp-lwppr`` argument parser (one sub-parser per subcommand)."""
    from dmp_lwppr import __version__

    fmt = argparse.RawDescriptionHelpFormatter
    parser = _Parser(
        prog=PROG,
        description=_wrap(
            "Learn movement primitives (eq. 9 of Schaal et al., with LWPPR forcing "
            "terms) from one demonstration, and replay them."
        ),
        formatter_class=fmt,
        epilog=_epilog("""
            dmp-lwppr record --csv swing.csv -o demo.h5
            dmp-lwppr fit demo.h5 -o prim.h5
            dmp-lwppr replay prim.h5 --goal elbow=1.2 --speed 1.5 -o rollout.h5
            dmp-lwppr info prim.h5
        """),
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    # record ------------------------------------------------------------------------------
    p = sub.add_parser(
        "record",
        help="import a recording (CSV, NPZ, HDF5 or the simulated teacher) as a demonstration",
        description=_wrap("Import a recorded movement into a demonstration file (HDF5)."),
        formatter_class=fmt,
        epilog=_epilog("""
            dmp-lwppr record swing.csv -o demo.h5 --joints shoulder,elbow \\
                --rename shoulder=r_shoulder --trim 0.1:1.3 --resample 200
            dmp-lwppr record capture.txt --format csv -o demo.h5
            dmp-lwppr record --teacher forehand --seed 3 --rate 250 -o forehand.h5
            dmp-lwppr record --teacher forehand --seed 4 --name seed4 --append -o forehand.h5
        """),
    )
    p.add_argument("file", nargs="?", metavar="FILE", help="recording to import: CSV (a "
                   "header row of names, a time column), NPZ (arrays t and positions) or "
                   "HDF5; the format from the extension (.csv, .npz, .h5/.hdf5)")  # fmt: skip
    p.add_argument("--format", choices=["csv", "npz", "h5"],
                   help="format of FILE, whatever its extension")  # fmt: skip
    src = p.add_mutually_exclusive_group()
    src.add_argument("--csv", metavar="F", help="CSV file: header row of names, a time column")
    src.add_argument("--npz", metavar="F", help="NumPy archive with arrays t and positions")
    src.add_argument("--h5", metavar="F", help="HDF5 file (demonstration, rollout, or plain "
                     "datasets t and positions)")  # fmt: skip
    src.add_argument("--teacher", choices=["forehand"], help="simulated teacher movement")
    p.add_argument("-o", "--output", required=True, metavar="DEMO.h5", help="output file")
    p.add_argument("--name", help="demonstration name (with HDF5 input: which one to read)")
    p.add_argument("--append", action="store_true",
                   help="add the demonstration to the output file if it exists")  # fmt: skip
    p.add_argument("--joints", type=_joint_list, metavar="a,b,c", help="joints to keep")
    p.add_argument("--rename", action="append", metavar="OLD=NEW", help="rename a joint "
                   "(repeatable, or comma-separated)")  # fmt: skip
    p.add_argument("--resample", type=_positive, metavar="HZ", help="resample at this rate")
    p.add_argument("--trim", metavar="T0:T1", help="keep T0 <= t <= T1 seconds")
    p.add_argument("--units", choices=["rad", "m"], help="unit of every joint (default rad)")
    p.add_argument("--time-column", metavar="NAME", help="CSV time column (default t, time "
                   "or time_s)")  # fmt: skip
    p.add_argument("--seed", type=int, default=0, help="teacher random seed (default 0)")
    p.add_argument("--rate", type=_positive, default=250.0, metavar="HZ",
                   help="teacher sampling rate (default 250)")  # fmt: skip
    p.set_defaults(func=_cmd_record)

    # fit ---------------------------------------------------------------------------------
    p = sub.add_parser(
        "fit",
        help="learn a primitive from a demonstration",
        description=_wrap(
            "Fit one movement system (eq. 9) per joint, its forcing term an LWPPR "
            "model, to a demonstration; print the reproduction error per joint."
        ),
        formatter_class=fmt,
        epilog=_epilog("""
            dmp-lwppr fit demo.h5 -o prim.h5 --w-gen 0.2 --policy elbow=fixed \\
                --rerun fit.rrd
        """),
    )
    p.add_argument("demo", metavar="DEMO.h5", help="demonstration file")
    p.add_argument("-o", "--output", required=True, metavar="PRIM.h5", help="output file")
    p.add_argument("--name", help="which demonstration of the file (if it holds several)")
    p.add_argument("--joints", type=_joint_list, metavar="a,b,c", help="joints to learn")
    for flag, key, text in FIT_CONSTANTS + FIT_REGRESSOR:
        p.add_argument(flag, dest=key, type=_finite, metavar="X", help=text)
    p.add_argument("--bandwidth", type=_bandwidth, metavar="X|gcv",
                   help="smoothing of the demonstration, fraction of its duration, or gcv "
                   "(generalised cross-validation)")  # fmt: skip
    p.add_argument("--opposite-goal", choices=["fixed", "mirror", "raise"],
                   help="what a proportional joint does with a goal on the other side of "
                   "its start (default fixed)")  # fmt: skip
    p.add_argument("--policy", action="append", metavar="NAME=proportional|fixed",
                   help="amplitude policy of a joint (repeatable, or comma-separated)")  # fmt: skip
    p.add_argument("--rerun", metavar="OUT.rrd", help="also write a rerun recording")
    p.set_defaults(func=_cmd_fit)

    # replay ------------------------------------------------------------------------------
    p = sub.add_parser(
        "replay",
        help="roll a primitive out, to a new goal, start or speed",
        description=_wrap("Integrate a primitive and write the trajectory (rollout file)."),
        formatter_class=fmt,
        epilog=_epilog("""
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
    p.add_argument("--speed", type=_positive, default=1.0, help="speed factor (default 1)")
    p.add_argument("--dt", type=_positive, metavar="S", help="time step in seconds")
    p.add_argument("--duration", type=_positive, metavar="S", help="duration in seconds")
    p.add_argument("--csv", metavar="F", help="also write the positions as CSV")
    p.add_argument("--rerun", metavar="OUT.rrd", help="also write a rerun recording")
    p.add_argument("--frames", metavar="DIR", help="also render MuJoCo frames into DIR")
    p.set_defaults(func=_cmd_replay)

    # info --------------------------------------------------------------------------------
    p = sub.add_parser(
        "info",
        help="describe a dmp_lwppr file",
        description=_wrap("Print the kind, schema version and contents of a dmp_lwppr HDF5 file."),
        formatter_class=fmt,
        epilog=_epilog("dmp-lwppr info prim.h5"),
    )
    p.add_argument("file", metavar="FILE.h5")
    p.set_defaults(func=_cmd_info)

    # view --------------------------------------------------------------------------------
    p = sub.add_parser(
        "view",
        help="show a file in the rerun viewer",
        description=_wrap("Convert a dmp_lwppr file into a rerun recording, or open the viewer."),
        formatter_class=fmt,
        epilog=_epilog("""
            dmp-lwppr view rollout.h5 --rrd rollout.rrd
            dmp-lwppr view prim.h5 --spawn
        """),
    )
    p.add_argument("file", metavar="FILE.h5")
    p.add_argument("--name", help="which demonstration of a file holding several")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--rrd", metavar="OUT.rrd", help="write the recording to this file")
    g.add_argument("--spawn", action="store_true", help="open the rerun viewer")
    p.set_defaults(func=_cmd_view)

    # demo --------------------------------------------------------------------------------
    p = sub.add_parser(
        "demo",
        help="run the tennis showcase (teacher, fit, return of launched balls)",
        description=_wrap(
            "Run the full showcase: record the teacher's forehand, fit a primitive, "
            "and return balls launched at the humanoid."
        ),
        formatter_class=fmt,
        epilog=_epilog("dmp-lwppr demo --out showcase --balls 5"),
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
    for p in sub.choices.values():
        p.add_argument(
            "--max-bytes", type=_size, metavar="N",
            help="largest input or result to allocate, bytes (suffixes K, M, G; default "
            f"{_files.DEFAULT_MAX_BYTES >> 30}G or ${_files.MAX_BYTES_ENV})",
        )  # fmt: skip
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the ``dmp-lwppr`` command line.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name; ``sys.argv[1:]`` if None.

    Returns
    -------
    int
        Exit status: 0 on success, 2 for a user error (one line on stderr).
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, usage errors
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 2)
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return 2
    if getattr(args, "max_bytes", None) is not None:
        os.environ[_files.MAX_BYTES_ENV] = str(args.max_bytes)
    import warnings

    # rerun's own log lines (e.g. its file writer's errors on a full disk) would add lines
    # to the one-line error; RUST_LOG set by the user still applies
    os.environ.setdefault("RUST_LOG", "off")
    # numpy's overflow warnings would add lines; a non-finite result is refused anyway
    warnings.filterwarnings(
        "ignore", "(overflow|invalid value|divide by zero) encountered", RuntimeWarning
    )
    try:
        with _files.signal_handlers():
            return int(args.func(args))
    except _files.Terminated as exc:
        print(f"{PROG}: {exc}; nothing was written", file=sys.stderr)
        return 143
    except UserError as exc:
        print(f"{PROG}: error: {_one_line(str(exc))}", file=sys.stderr)
        return 2
    except ValueError as exc:  # FileFormatError included; messages name the file
        print(f"{PROG}: error: {_one_line(str(exc))}", file=sys.stderr)
        return 2
    except OSError as exc:
        where = exc.filename if exc.filename is not None else args.command
        print(f"{PROG}: error: {where}: {_one_line(exc.strerror or str(exc))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except MemoryError:
        print(
            f"{PROG}: error: {args.command}: out of memory (lower --max-bytes, or use a "
            "smaller input)",
            file=sys.stderr,
        )
        return 2
    except ArithmeticError as exc:  # an overflow the checks did not foresee
        print(f"{PROG}: error: {args.command}: numeric overflow ({exc})", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
