"""The ``dmp-lwppr`` command line: record, fit, replay, info, view, demo.

Every subcommand is a thin layer over the library: it reads its inputs, calls the public
API, and writes its outputs atomically. Each has its module here, with its
``_cmd_<command>`` and the ``_add_<command>`` that builds its sub-parser. The heavy parts
(the regressor, MuJoCo, rerun) are imported inside the subcommand that needs them, so
``dmp-lwppr --help`` stays fast.

User errors (a missing or corrupt file, an unknown joint, NaN in the data, a malformed
``NAME=VALUE``, an output that would overwrite an input, ...) exit with status 2 and print
one line on stderr, ``dmp-lwppr: error: <file>: <problem>``; nothing is written then, and
inputs are never modified. Every output of a command appears only once all of them have
been produced.
"""

from __future__ import annotations

import argparse
import os
import sys

from dmp_lwppr.cli._common import (
    PROG,
    Parser,
    UserError,
    byte_size,
    epilog,
    headless_rendering,
    one_line,
    wrap,
)
from dmp_lwppr.cli.demo import _add_demo
from dmp_lwppr.cli.fit import _add_fit
from dmp_lwppr.cli.info import _add_info
from dmp_lwppr.cli.record import RECORD_FORMATS, _add_record
from dmp_lwppr.cli.replay import _add_replay
from dmp_lwppr.cli.view import _add_view
from dmp_lwppr.recording import _files

__all__ = ["PROG", "RECORD_FORMATS", "UserError", "build_parser", "main"]

#: Deprecated private name (the function is ``dmp_lwppr.cli._common.headless_rendering``).
_headless_rendering = headless_rendering


def build_parser() -> argparse.ArgumentParser:
    """The ``dmp-lwppr`` argument parser (one sub-parser per subcommand)."""
    from dmp_lwppr import __version__

    parser = Parser(
        prog=PROG,
        description=wrap(
            "Learn movement primitives (eq. 9 of Schaal et al., with LWPPR forcing "
            "terms) from one demonstration, and replay them."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=epilog("""
            dmp-lwppr record --csv swing.csv -o demo.h5
            dmp-lwppr fit demo.h5 -o prim.h5
            dmp-lwppr replay prim.h5 --goal elbow=1.2 --speed 1.5 -o rollout.h5
            dmp-lwppr info prim.h5
        """),
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)

    for add in (_add_record, _add_fit, _add_replay, _add_info, _add_view, _add_demo):
        add(sub)
    for p in sub.choices.values():
        p.add_argument(
            "--max-bytes", type=byte_size, metavar="N",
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
        print(f"{PROG}: error: {one_line(str(exc))}", file=sys.stderr)
        return 2
    except ValueError as exc:  # FileFormatError included; messages name the file
        print(f"{PROG}: error: {one_line(str(exc))}", file=sys.stderr)
        return 2
    except OSError as exc:
        where = exc.filename if exc.filename is not None else args.command
        print(f"{PROG}: error: {where}: {one_line(exc.strerror or str(exc))}", file=sys.stderr)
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
