"""The showcase's filmstrip: the forehand, the ball around the contact, the court.

Three rows, rendered offscreen by MuJoCo (``MUJOCO_GL=egl``) and composed and labelled
with Pillow:

1. the demonstrated swing (six poses, ``side`` camera);
2. one return around its contact (six frames from 0.25 s before to 0.1 s after it, a
   camera beside the contact point), the ball drawn larger and its recent path as a
   trail of small spheres, the contact point marked once it happened;
3. the court from behind the player and from above: every ball's flight after the hit
   (trails), its landing spot (red) and the aimed target (yellow).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from dmp_lwppr.sim import humanoid as sim
from dmp_lwppr.sim.render import pose_strip, write_png

_TRAIL = np.array([1.0, 0.85, 0.1, 1.0])
_LANDING = np.array([0.9, 0.1, 0.1, 1.0])
_TARGET = np.array([1.0, 0.9, 0.0, 1.0])


def _add_sphere(scene: mujoco.MjvScene, pos: np.ndarray, radius: float, rgba: np.ndarray) -> None:
    if scene.ngeom >= scene.maxgeom:
        return
    mujoco.mjv_initGeom(scene.geoms[scene.ngeom], int(mujoco.mjtGeom.mjGEOM_SPHERE),
                        np.array([radius, 0, 0]), np.asarray(pos, float), np.eye(3).ravel(),
                        rgba.astype(np.float32))  # fmt: skip
    scene.ngeom += 1


def _add_disc(scene: mujoco.MjvScene, xy: np.ndarray, radius: float, rgba: np.ndarray) -> None:
    if scene.ngeom >= scene.maxgeom:
        return
    mujoco.mjv_initGeom(scene.geoms[scene.ngeom], int(mujoco.mjtGeom.mjGEOM_CYLINDER),
                        np.array([radius, radius, 0.01]), np.array([xy[0], xy[1], 0.012]),
                        np.eye(3).ravel(), rgba.astype(np.float32))  # fmt: skip
    scene.ngeom += 1


def _free_camera(lookat: Sequence[float], distance: float, azimuth: float, elevation: float):
    cam = mujoco.MjvCamera()
    cam.type = int(mujoco.mjtCamera.mjCAMERA_FREE)
    cam.lookat[:] = lookat
    cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
    return cam


def _label(image: np.ndarray, text: str) -> np.ndarray:
    from PIL import Image, ImageDraw

    img = Image.fromarray(image)
    draw = ImageDraw.Draw(img)
    draw.rectangle([0, 0, 8 + 7 * len(text), 16], fill=(0, 0, 0))
    draw.text((4, 2), text, fill=(255, 255, 255))
    return np.asarray(img)


def _return_row(model, story, width, height) -> list[np.ndarray]:
    """Six frames around the contact of one return (row 2)."""
    d = mujoco.MjData(model)
    t_c = story.contact_time if story.contact_time is not None else story.swing_start + 0.6
    p_c = story.contact_point if story.contact_point is not None else story.ball[0]
    cam = _free_camera(p_c + np.array([0.4, 0.0, 0.1]), 3.2, 200.0, -8.0)
    frames = []
    with mujoco.Renderer(model, height=height, width=width) as r:
        for dt in (-0.25, -0.12, -0.04, 0.0, 0.03, 0.1):
            k = int(np.argmin(np.abs(story.t - (t_c + dt))))
            d.qpos[:] = story.qpos[k]
            mujoco.mj_forward(model, d)
            r.update_scene(d, camera=cam)
            recent = (story.t <= story.t[k]) & (story.t >= story.t[k] - 0.3)
            for p in story.ball[recent]:
                _add_sphere(r.scene, p, 0.012, _TRAIL)
            _add_sphere(r.scene, story.ball[k], 0.05, np.array([0.85, 1.0, 0.1, 1.0]))
            if story.contact_point is not None and story.t[k] >= t_c:
                _add_sphere(r.scene, story.contact_point, 0.02, _LANDING)
            frames.append(_label(r.render(), f"t = {1e3 * dt:+.0f} ms from contact"))
    return frames


def _court_views(model, stories, target, width, height) -> list[np.ndarray]:
    """Court from behind the player and from above, with every ball (row 3)."""
    d = mujoco.MjData(model)
    d.qpos[:] = stories[0].qpos[-1]
    mujoco.mj_forward(model, d)
    views = [(_free_camera([9.0, 0.0, 0.5], 15.0, 0.0, -20.0), "behind the player"),
             (_free_camera([14.5, 0.0, 0.0], 26.0, 90.0, -89.0), "from above")]  # fmt: skip
    out = []
    with mujoco.Renderer(model, height=height, width=width) as r:
        for cam, name in views:
            r.update_scene(d, camera=cam)
            for s in stories:
                hit = s.contact_time if s.contact_time is not None else s.t[-1]
                for p in s.ball[(s.t >= hit)][::2]:
                    _add_sphere(r.scene, p, 0.06, _TRAIL)
                if s.landing is not None:
                    _add_disc(r.scene, s.landing, 0.18, _LANDING)
            _add_disc(r.scene, target, 0.3, _TARGET)
            out.append(_label(r.render(), f"{name}: flights, landings (red), target (yellow)"))
    return out


def write_filmstrip(
    path: str | os.PathLike[str],
    demonstrated: Any,
    stories: Sequence[Any],
    shown: int,
    target: np.ndarray,
    *,
    model: mujoco.MjModel | None = None,
    width: int = 320,
    height: int = 240,
) -> Path:
    """Write the three-row filmstrip (module docstring) as a PNG.

    Parameters
    ----------
    demonstrated : dmp_lwppr.sim.results.SimResult
        The reproduction of the demonstration, simulated.
    stories : sequence of dmp_lwppr.tennis.rally.Story
        Every return; ``stories[shown]`` gets row 2.
    target : ndarray, shape (2,)
        Aimed landing point, world (x, y) (m).
    width, height : int
        Size of one frame of rows 1 and 2 (row 3: two frames of ``3 width x 2 height``).
    """
    model = sim.load_humanoid() if model is None else model
    row1 = pose_strip(demonstrated, model=model, n_poses=6, width=width, height=height,
                          camera="side")  # fmt: skip
    row1 = _label(row1, "the demonstrated forehand (teacher), simulated")
    row2 = np.concatenate(_return_row(model, stories[shown], width, height), axis=1)
    row3 = np.concatenate(_court_views(model, stories, target, 3 * width, 2 * height), axis=1)
    return write_png(path, np.concatenate([row1, row2, row3], axis=0))
