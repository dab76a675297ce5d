"""The main job's recording loads and renders in the rerun viewer (issue 15, item 16).

``dmp-lwppr demo`` writes ``forehand.rrd``; the headless viewer
(``rerun.experimental.ViewerClient.spawn(headless=True)``) opens it and saves a
screenshot, which must show a drawn scene, not a blank or "loading" screen: in the 3-D
view (the left part of the default layout, between the tab bar and the time panel) many
distinct colours and a large spread of grey levels. Nothing here depends on what the
scene holds (humanoid, court, net), only that it is drawn.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys

import pytest

viz_screenshot = pytest.importorskip("dmp_lwppr.viz.screenshot")


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def test_the_demo_recording_renders_in_the_headless_viewer(tmp_path):
    if viz_screenshot._rerun_executable() is None:
        pytest.skip("the rerun viewer executable is not installed")
    # both in their own processes (and outside the source tree): no rerun or MuJoCo state
    # is left in the test process for the tests after this one
    env = dict(os.environ, MUJOCO_GL="egl", OMP_NUM_THREADS="1")
    run = subprocess.run(
        [sys.executable, "-m", "dmp_lwppr.cli", "demo", "--out", "out", "--balls", "1"],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    rrd = tmp_path / "out" / "forehand.rrd"
    png = tmp_path / "shot.png"
    shot = subprocess.run(
        [sys.executable, "-m", "dmp_lwppr.viz.screenshot", str(rrd), str(png),
         "--port", str(_free_port()), "--settle", "1"],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    if shot.returncode != 0 and "adapter" in shot.stderr.lower():
        pytest.skip(f"no graphics adapter for the headless viewer: {shot.stderr[-300:]}")
    assert shot.returncode == 0, shot.stderr[-2000:]
    whole = viz_screenshot.scene_is_drawn(png)
    assert whole["width"] >= 640 and whole["height"] >= 480

    from PIL import Image

    img = Image.open(png)
    w, h = img.size
    view = tmp_path / "view.png"
    img.crop((0, int(0.1 * h), int(0.55 * w), int(0.9 * h))).save(view)
    stats = viz_screenshot.scene_is_drawn(view)
    # measured: the 3-D view of the forehand scene 643 colours, grey std 29.8; a blank
    # viewer is one or two colours, std ~0
    assert stats["colors"] >= 100, stats
    assert stats["std"] >= 10, stats
