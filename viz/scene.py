"""The MuJoCo scene in rerun: every geom of a model, body poses over time, traced paths.

The pure functions of :mod:`.geometry` (:func:`geom_shape`, :func:`forward_kinematics`,
re-exported here) turn a ``mujoco.MjModel`` and a ``qpos`` time series into arrays;
:func:`log_scene` (in stage functions, one per entity group) sends them to a rerun
recording stream.

Entity layout, under ``/world/<label>`` (``label`` of the :class:`SceneReplay`; that
entity has static ``ViewCoordinates`` (z up) and, with an ``offset``, a ``Transform3D``):

- ``bodies/<body>``: ``Transform3D`` per frame (world pose of the body, from
  ``mj_kinematics``), sent as columns; the world body (``bodies/world``) has none;
- ``bodies/<body>/<geom>``: static ``Transform3D`` (the geom's pose in its body frame) and
  the geom's shape in its own frame (``Boxes3D``, ``Capsules3D``, ``Ellipsoids3D``,
  ``Cylinders3D``, ``Mesh3D``; a plane is a thin box, a height field a mesh);
- ``paths/<name>``: static ``LineStrips3D`` of the whole path of a traced site, body or
  point series, and ``paths/<name>/now`` a ``Points3D`` per frame at its current position;
- ``contact``: ``Points3D`` at the contact point (from ``contact_time`` on, if given);
- ``markers/<name>``: static ``LineStrips3D`` (``static_paths``, e.g. every ball's
  flight) and ``Points3D`` (``static_points``, e.g. landing spots and the aimed target).

Units: metres, seconds; quaternions are converted from MuJoCo's ``(w, x, y, z)`` to
rerun's ``(x, y, z, w)``.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import mujoco
import numpy as np
import rerun as rr

from dmp_lwppr.sim.model import object_id

from .geometry import (
    INFINITE_PLANE_EXTENT,
    PLANE_HALF_THICKNESS,
    Kinematics,
    forward_kinematics,
    geom_rgba,
    geom_shape,
    geom_type_name,
    hfield_mesh,
    mesh_vertex_normals,
    wxyz_to_xyzw,
)
from .replay import SceneReplay
from .series import time_column

__all__ = [
    "INFINITE_PLANE_EXTENT",
    "PLANE_HALF_THICKNESS",
    "VISIBLE_GROUPS",
    "Kinematics",
    "SceneReplay",
    "body_entity_names",
    "forward_kinematics",
    "geom_entity_name",
    "geom_entity_path",
    "geom_rgba",
    "geom_shape",
    "geom_type_name",
    "hfield_mesh",
    "hidden_geom_paths",
    "log_scene",
    "mesh_vertex_normals",
    "scene_focus",
    "scene_root",
    "traced_paths",
    "validate_scenes",
    "wxyz_to_xyzw",
]


_PATH_COLORS = ((230, 80, 40), (40, 160, 230), (60, 190, 90), (200, 60, 200), (230, 190, 40))


def _name(model: mujoco.MjModel, obj: mujoco.mjtObj, index: int, prefix: str) -> str:
    name = mujoco.mj_id2name(model, obj, index)
    return name if name else f"{prefix}{index}"


def body_entity_names(model: mujoco.MjModel) -> list[str]:
    """Entity path part of each body (its name, or ``body<i>`` if unnamed), escaped."""
    return [
        rr.escape_entity_path_part(_name(model, mujoco.mjtObj.mjOBJ_BODY, b, "body"))
        for b in range(model.nbody)
    ]


def geom_entity_name(model: mujoco.MjModel, geom_id: int) -> str:
    """Entity path part of a geom (its name, or ``geom<i>``), escaped."""
    return rr.escape_entity_path_part(_name(model, mujoco.mjtObj.mjOBJ_GEOM, geom_id, "geom"))


def scene_root(scene: SceneReplay) -> str:
    """Root entity path of a replay: ``/world/<label>``."""
    return f"/world/{rr.escape_entity_path_part(str(scene.label))}"


def traced_paths(scene: SceneReplay, kin: Kinematics) -> dict[str, np.ndarray]:
    """World positions ``(T, 3)`` of every traced site, body and point, by path name."""
    model = scene.model
    paths: dict[str, np.ndarray] = {}
    for name, site in scene.site_paths.items():
        paths[name] = kin.site_xpos[:, object_id(model, "site", site)]
    for name, body in scene.body_paths.items():
        paths[name] = kin.xpos[:, object_id(model, "body", body)]
    paths.update(scene.point_paths)
    return paths


#: Geom groups MuJoCo's viewer shows by default (``mjVisOption.geomgroup``).
VISIBLE_GROUPS = (0, 1, 2)


def geom_entity_path(scene: SceneReplay, geom_id: int, bodies: list[str] | None = None) -> str:
    """Entity path of one geom: ``/world/<label>/bodies/<body>/<geom>``.

    ``bodies`` is :func:`body_entity_names` of the model, if already computed.
    """
    model = scene.model
    bodies = body_entity_names(model) if bodies is None else bodies
    body = bodies[int(model.geom_bodyid[geom_id])]
    return f"{scene_root(scene)}/bodies/{body}/{geom_entity_name(model, geom_id)}"


def hidden_geom_paths(scene: SceneReplay) -> list[str]:
    """Geoms MuJoCo does not draw by default (group not in :data:`VISIBLE_GROUPS`, or
    fully transparent): they are logged, and hidden in the default blueprint."""
    model = scene.model
    bodies = body_entity_names(model)
    return [
        geom_entity_path(scene, g, bodies)
        for g in range(model.ngeom)
        if int(model.geom_group[g]) not in VISIBLE_GROUPS or geom_rgba(model, g)[3] == 0
    ]


def scene_focus(
    scenes: Sequence[SceneReplay], *, max_frames: int = 50
) -> tuple[np.ndarray, np.ndarray]:
    """A default camera for the 3-D view: ``(eye position, look target)``, metres.

    The target is the median position of the moving bodies (and traced points) over at
    most ``max_frames`` evenly spaced frames; the eye looks at it from the ``+x, -y``
    side, 30 degrees up, from 2.5 times their spread (10th-90th percentile; at least 1.5 m).
    """
    points = []
    for sc in scenes:
        idx = np.unique(np.linspace(0, len(sc.t) - 1, min(max_frames, len(sc.t))).astype(int))
        kin = forward_kinematics(sc.model, sc.qpos[idx])
        shift = np.zeros(3) if sc.offset is None else sc.offset
        points.append(kin.xpos[:, 1:].reshape(-1, 3) + shift)
        points.extend(p[idx] + shift for p in sc.point_paths.values())
    pts = np.concatenate(points) if points else np.zeros((1, 3))
    if pts.shape[0] == 0:
        pts = np.zeros((1, 3))
    target = np.median(pts, axis=0)
    lo, hi = np.percentile(pts, [10, 90], axis=0)
    distance = max(1.5, 2.5 * float(np.max(hi - lo)))
    direction = np.array([np.cos(np.pi / 6) / np.sqrt(2), -np.cos(np.pi / 6) / np.sqrt(2), 0.5])
    return target + distance * direction, target


def log_scene(rec: rr.RecordingStream, scene: SceneReplay, *, timeline: str = "time") -> None:
    """Send one :class:`SceneReplay` to ``rec`` (layout in the module docstring).

    Geoms are logged once (static); body poses and current traced positions as columns
    on ``timeline`` (a duration in seconds), one ``send_columns`` call per entity.
    """
    model = scene.model
    root = scene_root(scene)
    kin = forward_kinematics(model, scene.qpos)
    bodies = body_entity_names(model)
    time_col = time_column(timeline, scene.t)
    rec.log(root, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    if scene.offset is not None:
        rec.log(root, rr.Transform3D(translation=scene.offset), static=True)
    for b in range(1, model.nbody):
        rec.send_columns(
            f"{root}/bodies/{bodies[b]}",
            indexes=[time_col],
            columns=rr.Transform3D.columns(
                translation=kin.xpos[:, b], quaternion=wxyz_to_xyzw(kin.xquat[:, b])
            ),
        )
    _log_geoms(rec, scene, bodies)
    # line width from the model size, capped: a court-sized scene keeps 8 mm lines
    radius = 0.004 * min(max(float(model.stat.extent), 0.25), 2.0)
    _log_paths(rec, scene, kin, radius, time_col)
    _log_markers(rec, scene, radius)
    if scene.contact_point is not None:
        _log_contact(rec, scene, scene.contact_point, radius, timeline)


def _log_geoms(rec: rr.RecordingStream, scene: SceneReplay, bodies: list[str]) -> None:
    """Every drawable geom, static, in its body's frame (a warning for the others)."""
    model = scene.model
    for g in range(model.ngeom):
        shape = geom_shape(model, g)
        if shape is None:
            warnings.warn(
                f"scene {scene.label!r}: geom {g} of type {geom_type_name(model, g)!r} "
                "cannot be drawn in rerun; skipped",
                stacklevel=3,
            )
            continue
        pose = rr.Transform3D(
            translation=model.geom_pos[g],
            quaternion=rr.Quaternion(xyzw=wxyz_to_xyzw(model.geom_quat[g])),
        )
        rec.log(geom_entity_path(scene, g, bodies), pose, shape, static=True)


def _log_paths(
    rec: rr.RecordingStream,
    scene: SceneReplay,
    kin: Kinematics,
    radius: float,
    time_col: rr.TimeColumn,
) -> None:
    """Each traced path: the whole line (static) and the current point per frame."""
    root = scene_root(scene)
    for i, (name, xyz) in enumerate(traced_paths(scene, kin).items()):
        color = _PATH_COLORS[i % len(_PATH_COLORS)]
        path = f"{root}/paths/{rr.escape_entity_path_part(name)}"
        rec.log(
            path,
            rr.LineStrips3D([xyz], radii=[radius], colors=[color], labels=[name]),
            static=True,
        )
        rec.log(
            f"{path}/now", rr.Points3D.from_fields(radii=[3 * radius], colors=[color]), static=True
        )
        rec.send_columns(
            f"{path}/now", indexes=[time_col], columns=rr.Points3D.columns(positions=xyz)
        )


def _log_markers(rec: rr.RecordingStream, scene: SceneReplay, radius: float) -> None:
    """The static lines and points of the scene (ball flights, landing spots, target)."""
    root = scene_root(scene)
    for i, (name, xyz) in enumerate(scene.static_paths.items()):
        rec.log(
            f"{root}/markers/{rr.escape_entity_path_part(name)}",
            rr.LineStrips3D([xyz], radii=[radius], colors=[_PATH_COLORS[(i + 1) % 5]]),
            static=True,
        )
    for name, xyz in scene.static_points.items():
        rec.log(
            f"{root}/markers/{rr.escape_entity_path_part(name)}",
            rr.Points3D(
                xyz, radii=[6 * radius], colors=[(250, 220, 30)], labels=[name] * len(xyz)
            ),
            static=True,
        )


def _log_contact(
    rec: rr.RecordingStream,
    scene: SceneReplay,
    point: np.ndarray,
    radius: float,
    timeline: str,
) -> None:
    """The contact point: always shown, or from ``scene.contact_time`` on."""
    path = f"{scene_root(scene)}/contact"
    radii, colors, labels = [5 * radius], [(255, 30, 30)], ["contact"]
    if scene.contact_time is None:
        rec.log(path, rr.Points3D([point], radii=radii, colors=colors, labels=labels), static=True)
        return
    rec.log(path, rr.Points3D.from_fields(radii=radii, colors=colors, labels=labels), static=True)
    rec.send_columns(
        path,
        indexes=[time_column(timeline, np.array([scene.contact_time]))],
        columns=rr.Points3D.columns(positions=point[None, :]),
    )


def validate_scenes(scene: SceneReplay | Sequence[SceneReplay] | None) -> list[SceneReplay]:
    """Normalise the ``scene`` argument of ``write_recording`` to a list of replays.

    Accepts None, one :class:`SceneReplay` or a sequence of them with distinct labels.
    """
    if scene is None:
        return []
    scenes = [scene] if isinstance(scene, SceneReplay) else list(scene)
    for i, s in enumerate(scenes):
        if not isinstance(s, SceneReplay):
            raise ValueError(f"scene[{i}]: expected a SceneReplay, got {type(s).__name__}")
    labels = [str(s.label) for s in scenes]
    if len(set(labels)) != len(labels):
        raise ValueError(f"scene: replay labels must be distinct, got {labels}")
    return scenes
