"""Offscreen rendering of the humanoid (``MUJOCO_GL=egl``): PNG frames and pose strips.

A movement (a joint trajectory, replayed kinematically, or a simulation) is rendered by
``mujoco.Renderer`` at ``fps`` frames per second of its time; a pose strip puts ``n``
poses evenly spread over it side by side. Images are encoded by Pillow and written
atomically (:func:`dmp_lwppr.recording._files.write_bytes_atomic`).
"""

from __future__ import annotations

import io
import os
from collections.abc import Iterator
from pathlib import Path

import mujoco
import numpy as np

from dmp_lwppr.primitive.trajectory import Trajectory
from dmp_lwppr.recording._files import write_bytes_atomic
from dmp_lwppr.sim.humanoid import BALL_BODY, PARKED_BALL, load_humanoid
from dmp_lwppr.sim.model import joint_addresses, named_to_qpos, object_id
from dmp_lwppr.sim.results import SimResult

__all__ = ["write_png", "pose_strip", "render_frames"]


def write_png(path: str | os.PathLike[str], image: np.ndarray) -> Path:
    """Write an RGB image as an 8-bit PNG with Pillow (temporary file, then rename).

    Parameters
    ----------
    path : path
    image : ndarray, shape (H, W, 3), dtype uint8

    Returns
    -------
    Path
        ``path``.
    """
    from PIL import Image

    img = np.ascontiguousarray(image, dtype=np.uint8)
    if img.ndim != 3 or img.shape[2] != 3:
        raise ValueError(f"image: expected shape (H, W, 3), got {img.shape}")
    buf = io.BytesIO()
    Image.fromarray(img, mode="RGB").save(buf, format="PNG")
    path = Path(path)
    write_bytes_atomic(path, buf.getvalue())
    return path


def _qpos_series(
    traj_or_result: Trajectory | SimResult, model: mujoco.MjModel
) -> tuple[np.ndarray, np.ndarray]:
    """``(t (T,), qpos (T, nq))`` of a simulation, or of a kinematic replay of a trajectory
    (the ball parked far away)."""
    if isinstance(traj_or_result, SimResult):
        return traj_or_result.t, traj_or_result.qpos
    if isinstance(traj_or_result, Trajectory):
        t = traj_or_result.t - traj_or_result.t[0]
        qpos = named_to_qpos(model, traj_or_result.y, traj_or_result.joint_names)
        bq = joint_addresses(model, BALL_BODY)[0]
        qpos[:, bq : bq + 3] = PARKED_BALL
        return t, qpos
    raise ValueError(
        f"traj_or_result: expected a Trajectory or SimResult, got {type(traj_or_result).__name__}"
    )


def _check_view(model: mujoco.MjModel, width: int, height: int, camera: str) -> None:
    if (
        width < 16
        or height < 16
        or width > model.vis.global_.offwidth
        or height > model.vis.global_.offheight
    ):
        raise ValueError(
            f"width/height: {width}x{height} must be >= 16 and <= "
            f"{model.vis.global_.offwidth}x{model.vis.global_.offheight}"
        )
    object_id(model, "camera", camera)


def _shots(
    model: mujoco.MjModel,
    qpos: np.ndarray,
    indices: np.ndarray,
    *,
    width: int,
    height: int,
    camera: str,
) -> Iterator[np.ndarray]:
    """Rendered RGB images (height, width, 3) uint8 of ``qpos[i]`` for each i of ``indices``."""
    d = mujoco.MjData(model)
    with mujoco.Renderer(model, height=height, width=width) as renderer:
        for i in indices:
            d.qpos[:] = qpos[int(i)]
            mujoco.mj_forward(model, d)
            renderer.update_scene(d, camera=camera)
            yield renderer.render()


def pose_strip(
    traj_or_result: Trajectory | SimResult,
    *,
    n_poses: int = 6,
    width: int = 320,
    height: int = 240,
    camera: str = "front_right",
    model: mujoco.MjModel | None = None,
) -> np.ndarray:
    """``n_poses`` poses evenly spread over a movement, rendered side by side.

    Parameters
    ----------
    traj_or_result : Trajectory or SimResult
        A joint trajectory (kinematic replay) or a simulation (ball included).
    n_poses : int
        Number of poses.
    width, height : int
        Size of one pose in pixels.
    camera : str
        A camera of the model.
    model : mujoco.MjModel, optional
        Default :func:`load_humanoid`.

    Returns
    -------
    ndarray, shape (height, n_poses * width, 3), uint8
        The strip; stack several with ``numpy.concatenate(axis=0)`` and save with
        :func:`write_png`.
    """
    model = load_humanoid() if model is None else model
    _check_view(model, width, height, camera)
    t, qpos = _qpos_series(traj_or_result, model)
    poses = np.linspace(0, len(t) - 1, max(int(n_poses), 1)).round().astype(int)
    return np.concatenate(
        list(_shots(model, qpos, poses, width=width, height=height, camera=camera)), axis=1
    )


def render_frames(
    traj_or_result: Trajectory | SimResult,
    out_dir: str | os.PathLike[str],
    *,
    fps: float = 30.0,
    width: int = 480,
    height: int = 360,
    camera: str = "front_right",
    n_poses: int = 6,
    model: mujoco.MjModel | None = None,
) -> list[Path]:
    """Render a movement to PNG frames and a filmstrip (``MUJOCO_GL=egl`` headless).

    Parameters
    ----------
    traj_or_result : Trajectory or SimResult
        A joint trajectory (kinematic replay; the ball is hidden far away) or a
        simulation (its qpos, ball included).
    out_dir : path
        Folder (created if needed): ``frame_00000.png`` ... and ``filmstrip.png``, the
        ``n_poses`` poses evenly spread over the movement, side by side.
    fps : float
        Frames per second of the movement's time.
    width, height : int
        Frame size in pixels.
    camera : str
        A camera of the model (``front_right``, ``side``, ``behind``).

    Returns
    -------
    list of Path
        The frames, then the filmstrip.
    """
    model = load_humanoid() if model is None else model
    t, qpos = _qpos_series(traj_or_result, model)
    if not fps > 0:
        raise ValueError(f"fps: {fps!r} must be > 0")
    _check_view(model, width, height, camera)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    times = np.arange(0.0, t[-1] + 1e-9, 1.0 / fps)
    idx = np.clip(np.searchsorted(t, times), 0, len(t) - 1)
    frames = _shots(model, qpos, idx, width=width, height=height, camera=camera)
    paths = [write_png(out / f"frame_{k:05d}.png", image) for k, image in enumerate(frames)]
    poses = np.linspace(0, len(t) - 1, max(int(n_poses), 1)).round().astype(int)
    shots = _shots(model, qpos, poses, width=width, height=height, camera=camera)
    strip = np.concatenate(list(shots), axis=1)
    paths.append(write_png(out / "filmstrip.png", strip))
    return paths
