"""Copy shipped data files into a folder: ``python -m dmp_lwppr.data [NAME ...] [--to DIR]``.

Without a name, lists the shipped files (``swing.csv``, the example recording;
``forehand_demo.h5``, the teacher's forehand; ``humanoid.xml``, the MuJoCo scene; see
``data/README.md``). With names, copies each into ``DIR`` (default the current folder),
atomically (``dmp_lwppr.recording._files.write_bytes_atomic``: a temporary file in
``DIR``, then a rename). A file already there with the same
bytes is left alone; one with other bytes is kept, and the command fails, unless
``--force``. A user error (unknown name, missing folder, a different file in the way) ends
with exit status 2 and one line on stderr.
"""

from __future__ import annotations

import argparse
import os
import sys
from importlib import resources
from pathlib import Path

from dmp_lwppr.recording._files import write_bytes_atomic

PROG = "python -m dmp_lwppr.data"

#: Suffixes of the files this folder ships as data (the rest is code and documentation).
DATA_SUFFIXES = (".csv", ".h5", ".xml")


def shipped() -> dict[str, Path]:
    """The shipped data files, ``{name: path}``, sorted by name."""
    root = resources.files("dmp_lwppr.data")
    return {
        item.name: Path(str(item))
        for item in sorted(root.iterdir(), key=lambda i: i.name)
        if item.is_file() and item.name.endswith(DATA_SUFFIXES)
    }


def copy(
    name: str, folder: str | os.PathLike[str] = ".", *, force: bool = False
) -> tuple[Path, bool]:
    """Copy the shipped file ``name`` into ``folder``.

    Parameters
    ----------
    name : str
        A name from :func:`shipped`, e.g. ``"swing.csv"``.
    folder : str or os.PathLike, default "."
        Existing destination folder.
    force : bool, default False, keyword-only
        Replace a different file of that name in ``folder``.

    Returns
    -------
    path : Path
        The copy, ``folder / name``.
    written : bool
        False if an identical file was already there (left untouched).

    Raises
    ------
    ValueError
        For an unknown name, a missing folder, or a different file in the way without
        ``force``; the message names the file.
    """
    files = shipped()
    if name not in files:
        raise ValueError(f"{name}: not a shipped file (shipped: {', '.join(files)})")
    dest_dir = Path(folder)
    if not dest_dir.is_dir():
        raise ValueError(f"{dest_dir}: no such folder")
    dest = dest_dir / name
    data = files[name].read_bytes()
    if dest.exists():
        if dest.is_dir():
            raise ValueError(f"{dest}: is a folder")
        if dest.read_bytes() == data:
            return dest, False
        if not force:
            raise ValueError(
                f"{dest}: exists and differs from the shipped file (--force replaces it)"
            )
    write_bytes_atomic(dest, data)
    return dest, True


def main(argv: list[str] | None = None) -> int:
    """Run ``python -m dmp_lwppr.data``; returns the exit status (0, or 2 on a user error)."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="List the shipped data files, or copy some into a folder.",
        epilog="Example: python -m dmp_lwppr.data swing.csv",
    )
    parser.add_argument("names", nargs="*", metavar="NAME", help="shipped file(s) to copy")
    parser.add_argument("--to", default=".", metavar="DIR", help="folder (default .)")
    parser.add_argument("--force", action="store_true", help="replace a different file")
    args = parser.parse_args(argv)
    if not args.names:
        for name, path in shipped().items():
            print(f"{name:20s} {path.stat().st_size:>9d} bytes")
        return 0
    try:
        for name in args.names:
            dest, written = copy(name, args.to, force=args.force)
            print(f"wrote {dest}" if written else f"{dest}: already there, the same bytes")
    except (ValueError, OSError) as exc:
        print(f"{PROG}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
