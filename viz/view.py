"""Open dmp_lwppr files in rerun: a file's recording, and the viewer executable.

:func:`view_file` reads the kind of a demonstration, primitive or rollout file and writes
its recording with :func:`~.recording.write_recording` (a primitive with its
reproduction); with ``spawn=True`` it also starts the ``rerun`` viewer
(:func:`rerun_executable`) on it, its server bound to 127.0.0.1.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from . import series as _series
from .recording import write_recording

__all__ = ["rerun_executable", "view_file"]


def _display_available() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def rerun_executable() -> str:
    """Path of the ``rerun`` viewer executable (next to ``sys.executable``, else on PATH).

    Raises
    ------
    ValueError
        If no ``rerun`` executable can be found.
    """
    candidate = Path(sys.executable).parent / "rerun"
    if candidate.is_file() and os.access(candidate, os.X_OK):
        return str(candidate)
    found = shutil.which("rerun")
    if found is None:
        raise ValueError(
            "rerun viewer: no 'rerun' executable next to the Python interpreter or on PATH"
        )
    return found


def view_file(
    in_h5: str | os.PathLike[str],
    out_rrd: str | os.PathLike[str] | None = None,
    spawn: bool = False,
    *,
    name: str | None = None,
) -> Path:
    """Turn a demonstration, primitive or rollout file into a rerun recording.

    Parameters
    ----------
    in_h5 : str or os.PathLike
        A dmp_lwppr HDF5 file; its kind is read with ``_h5.peek_kind``. A primitive is
        recorded with its reproduction (``primitive.rollout()``); a rollout file under the
        label of its ``metadata["label"]`` (else ``"rollout"``).
    out_rrd : str or os.PathLike, optional
        Destination; default ``in_h5`` with suffix ``.rrd``.
    spawn : bool
        Also open the rerun viewer on the recording (needs a display; its local server
        is bound to 127.0.0.1).
    name : str, optional
        For a file of several demonstrations: which one (default: the first one).

    Returns
    -------
    Path
        The recording written.

    Raises
    ------
    FileFormatError
        If ``in_h5`` is not a readable dmp_lwppr file.
    ValueError
        If the kind cannot be shown (``lwppr``), or ``spawn`` is asked without a display.
    """
    from dmp_lwppr.recording import _h5

    if spawn and not _display_available():
        raise ValueError(
            "spawn=True: no display (DISPLAY and WAYLAND_DISPLAY are unset); write the "
            "recording and open it with `rerun FILE.rrd` on a machine with a display"
        )
    kind, _ = _h5.peek_kind(in_h5)
    out = Path(out_rrd) if out_rrd is not None else Path(in_h5).with_suffix(".rrd")
    if kind == "demonstration":
        from dmp_lwppr.recording.demonstration import Demonstration, load_demonstrations

        if name is None:
            demo = load_demonstrations(in_h5)[0]
        else:
            demo = Demonstration.load(in_h5, name=name)
        write_recording(out, demonstration=demo)
    elif kind == "primitive":
        from dmp_lwppr.primitive.dmp import Primitive

        write_recording(out, primitive=Primitive.load(in_h5))
    elif kind == "rollout":
        from dmp_lwppr.primitive.trajectory import Trajectory

        traj = Trajectory.load(in_h5)
        label = str(traj.metadata.get("label", "rollout")) or "rollout"
        if label in _series.RESERVED_LABELS:
            label = f"rollout {label}"
        write_recording(out, rollouts={label: traj})
    else:
        raise ValueError(f"in_h5: {os.fspath(in_h5)!r} holds a {kind!r} file, which has no view")
    if spawn:
        subprocess.Popen(
            [rerun_executable(), str(out), "--bind", "127.0.0.1", "--port", "auto"],
            stdin=subprocess.DEVNULL,
            start_new_session=True,
        )
    return out
