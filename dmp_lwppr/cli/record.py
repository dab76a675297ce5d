"""``dmp-lwppr record``: import a recording (CSV, NPZ, HDF5 or the simulated teacher) as a
demonstration file."""

from __future__ import annotations

import argparse
import contextlib
from pathlib import Path
from typing import Any

from dmp_lwppr.cli._common import (
    Outputs,
    UserError,
    about,
    epilog,
    joint_list,
    optional_function,
    parse_assignments,
    positive_number,
    progress,
    wrap,
)
from dmp_lwppr.recording import _files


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


def _read_input(args: argparse.Namespace, fmt: str | None, src: str | None, label: str) -> Any:
    """The demonstration of ``record``'s input (a file of format ``fmt``, or the teacher)."""
    from dmp_lwppr.recording import demonstration as recording

    name = args.name if args.name is not None else "demo"
    if src is not None and fmt == "csv":
        return recording.from_csv(
            src, time_column=args.time_column, units=args.units or "rad", name=name
        )
    if src is not None and fmt == "npz":
        return recording.from_npz(src, units=args.units or "rad", name=name)
    if src is not None and fmt == "h5":
        return recording.from_h5(src, name=args.name)
    make = optional_function("tennis.teacher", "forehand_demonstration", label)
    progress("simulating the forehand teacher ...")
    demo = make(seed=args.seed, rate_hz=args.rate)
    return demo.with_name(args.name) if args.name is not None else demo


def _cmd_record(args: argparse.Namespace) -> int:
    from dmp_lwppr.recording import demonstration as recording

    fmt, src = _record_input(args)
    label = src if src is not None else f"--teacher {args.teacher}"
    if args.time_column and fmt != "csv":
        raise UserError(f"{label}: --time-column applies to CSV input only")
    if args.name is not None and not args.name.strip():
        raise UserError(f"{label}: --name {args.name!r} is empty")
    lock = _files.folder_lock(args.output) if args.append else contextlib.nullcontext()
    with lock, Outputs([src] if src else []) as out:
        stage = out.claim(args.output)
        with about(src):
            demo = _read_input(args, fmt, src, label)
        with about(label):
            rename = parse_assignments(args.rename, "--rename", label)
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
            with about(args.output):
                existing = recording.load_demonstrations(args.output)
            if demo.name in [d.name for d in existing]:
                raise UserError(
                    f"{args.output}: already holds a demonstration named {demo.name!r}; "
                    "choose another with --name"
                )
        with about(label):
            recording.save_demonstrations(stage, [*existing, demo])
        out.commit()
    print(
        f"wrote {args.output}: demonstration {demo.name!r}, {demo.n_joints} joint(s), "
        f"{demo.n_samples} samples, {demo.duration:.4g} s at {demo.rate_hz:.4g} Hz"
        + (f" (after {len(existing)} already there)" if existing else "")
    )
    return 0


def _add_record(sub: Any) -> None:
    """The ``record`` sub-parser (see :func:`_cmd_record`)."""
    fmt = argparse.RawDescriptionHelpFormatter
    p = sub.add_parser(
        "record",
        help="import a recording (CSV, NPZ, HDF5 or the simulated teacher) as a demonstration",
        description=wrap("Import a recorded movement into a demonstration file (HDF5)."),
        formatter_class=fmt,
        epilog=epilog("""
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
    p.add_argument("--joints", type=joint_list, metavar="a,b,c", help="joints to keep")
    p.add_argument("--rename", action="append", metavar="OLD=NEW", help="rename a joint "
                   "(repeatable, or comma-separated)")  # fmt: skip
    p.add_argument("--resample", type=positive_number, metavar="HZ", help="resample at this rate")
    p.add_argument("--trim", metavar="T0:T1", help="keep T0 <= t <= T1 seconds")
    p.add_argument("--units", choices=["rad", "m"], help="unit of every joint (default rad)")
    p.add_argument("--time-column", metavar="NAME", help="CSV time column (default t, time "
                   "or time_s)")  # fmt: skip
    p.add_argument("--seed", type=int, default=0, help="teacher random seed (default 0)")
    p.add_argument("--rate", type=positive_number, default=250.0, metavar="HZ",
                   help="teacher sampling rate (default 250)")  # fmt: skip
    p.set_defaults(func=_cmd_record)
