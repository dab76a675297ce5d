"""Screenshot of a rerun recording in the headless viewer (the README's picture).

``python -m dmp_lwppr.viz.screenshot out/forehand.rrd docs/forehand_viewer.png`` spawns
the rerun viewer without a window (``rerun.experimental.ViewerClient.spawn(headless=True)``,
Vulkan through Mesa's lavapipe on a machine without a GPU), opens the recording, saves a
screenshot of the whole viewer and quits. :func:`scene_is_drawn` tells a drawn scene
from a blank or "loading" screen: many distinct colours and a large spread of intensity
in the picture.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import time
from pathlib import Path

import numpy as np

from dmp_lwppr.recording._files import atomic_path


def _rerun_executable() -> str | None:
    """The ``rerun`` viewer beside this interpreter (a venv's bin), or on PATH."""
    here = Path(sys.executable).parent / "rerun"
    if here.exists():
        return str(here)
    return shutil.which("rerun")


def screenshot(rrd: str | os.PathLike[str], png: str | os.PathLike[str], *,
               port: int = 9877, settle_s: float = 3.0) -> Path:  # fmt: skip
    """Render ``rrd`` in the headless rerun viewer and save the viewer as ``png``.

    Parameters
    ----------
    rrd : path
        A rerun recording (``.rrd``).
    png : path
        Where to save the picture (through :func:`dmp_lwppr.recording._files.atomic_path`:
        a temporary file beside it, renamed into place only when complete).
    port : int, default 9877
        gRPC port of the spawned viewer.
    settle_s : float, default 3.0
        Seconds to let the viewer load and lay out the recording before the shot.

    Returns
    -------
    pathlib.Path
        ``png``.

    Raises
    ------
    RuntimeError
        If the ``rerun`` executable is missing or the viewer fails (no graphics adapter).
    """
    from rerun.experimental import ViewerClient

    exe = _rerun_executable()
    if exe is None:
        raise RuntimeError("the rerun viewer executable is not installed (pip install rerun-sdk)")
    png = Path(png)
    with atomic_path(png) as tmp:
        viewer = ViewerClient.spawn(headless=True, port=port, executable_path=exe,
                                    hide_welcome_screen=True)  # fmt: skip
        try:
            viewer.open(str(Path(rrd).resolve()))
            time.sleep(settle_s)
            viewer.save_screenshot(str(tmp.resolve()))
        finally:
            viewer.quit()
    return png


def scene_is_drawn(png: str | os.PathLike[str]) -> dict[str, float]:
    """Measures telling a drawn recording from a blank or loading screen.

    Returns
    -------
    dict
        ``colors``: distinct RGB colours (quantised to 5 bits per channel);
        ``std``: standard deviation of the grey level (0-255); ``width``, ``height``.
    """
    from PIL import Image

    img = np.asarray(Image.open(png).convert("RGB"), dtype=np.int64)
    q = img >> 3
    codes = (q[..., 0] << 10) | (q[..., 1] << 5) | q[..., 2]
    return {
        "colors": float(np.unique(codes).size),
        "std": float(img.mean(axis=2).std()),
        "width": float(img.shape[1]),
        "height": float(img.shape[0]),
    }


def main(argv: list[str] | None = None) -> int:
    """Command line: ``python -m dmp_lwppr.viz.screenshot RRD PNG``."""
    ap = argparse.ArgumentParser(prog="python -m dmp_lwppr.viz.screenshot",
                                 description="Screenshot a rerun recording (headless).")  # fmt: skip
    ap.add_argument("rrd")
    ap.add_argument("png")
    ap.add_argument("--port", type=int, default=9877)
    ap.add_argument("--settle", type=float, default=3.0, help="seconds before the shot")
    args = ap.parse_args(argv)
    out = screenshot(args.rrd, args.png, port=args.port, settle_s=args.settle)
    stats = scene_is_drawn(out)
    print(f"wrote {out}: {int(stats['width'])}x{int(stats['height'])}, "
          f"{int(stats['colors'])} colours, grey std {stats['std']:.1f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
