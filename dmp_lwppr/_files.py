"""File-system helpers with no heavy imports (the command line uses them at start-up)."""

from __future__ import annotations

import os


def default_file_mode() -> int:
    """``0o666`` less the process umask: the mode ``open()`` would give a new file.

    Files staged with :func:`tempfile.mkstemp` are created ``0600``; outputs are given
    this mode before they are renamed into place.

    Returns
    -------
    int
        Permission bits.
    """
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask
