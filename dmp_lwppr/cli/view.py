"""``dmp-lwppr view``: convert a dmp_lwppr file into a rerun recording, or open the viewer."""

from __future__ import annotations

import argparse
from typing import Any

from dmp_lwppr.cli._common import (
    Outputs,
    about,
    epilog,
    progress,
    wrap,
)


def _cmd_view(args: argparse.Namespace) -> int:
    from dmp_lwppr.recording import _h5

    src = args.file
    with Outputs([src]) as out:
        rrd = out.claim(args.rrd) if args.rrd else None
        with about(src):
            kind, _ = _h5.peek_kind(src)  # a clear error for a missing or foreign file
            _check_view_times(src, kind)
            from dmp_lwppr.viz import view_file  # type: ignore[import-not-found, unused-ignore]

            progress(f"converting {src} for rerun ...")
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


def _add_view(sub: Any) -> None:
    """The ``view`` sub-parser (see :func:`_cmd_view`)."""
    fmt = argparse.RawDescriptionHelpFormatter
    p = sub.add_parser(
        "view",
        help="show a file in the rerun viewer",
        description=wrap("Convert a dmp_lwppr file into a rerun recording, or open the viewer."),
        formatter_class=fmt,
        epilog=epilog("""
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
