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
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np
import rerun as rr

from dmp_lwppr._validation import as_float_array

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


@dataclass
class SceneReplay:
    """A MuJoCo model moving along a ``qpos`` time series, ready to be shown in 3D.

    Parameters
    ----------
    model : mujoco.MjModel
        Any model; every geom is drawn.
    t : ndarray, shape (T,)
        Time stamps in seconds, strictly increasing (the recording's ``time`` line).
    qpos : ndarray, shape (T, nq)
        Generalised positions per frame (for free joints: position then ``w, x, y, z``).
    site_paths : dict of str to str
        ``name -> site name`` of sites whose world path is traced (e.g. the racket head).
    body_paths : dict of str to str
        ``name -> body name`` of bodies whose origin is traced (e.g. the ball).
    point_paths : dict of str to ndarray, shape (T, 3)
        ``name -> world positions`` of points traced as given (e.g. a ball simulated
        outside the model).
    contact_point : ndarray, shape (3,), optional
        World position of a contact (e.g. racket-ball impact), in metres.
    contact_time : float, optional
        When the contact happens, in seconds; the point is shown from then on. If None it
        is shown at all times.
    label : str
        Name of this replay; its entities live under ``/world/<label>``.
    offset : ndarray, shape (3,), optional
        Shift of the whole replay in the world, metres (``Transform3D`` of
        ``/world/<label>``), to show several replays side by side; default none.
    static_paths : dict of str to ndarray, shape (N, 3)
        Paths drawn for the whole recording (``markers/<name>``), metres.
    static_points : dict of str to ndarray, shape (K, 3)
        Points drawn for the whole recording (``markers/<name>``), metres, labelled with
        the name.
    """

    model: mujoco.MjModel
    t: np.ndarray
    qpos: np.ndarray
    site_paths: dict[str, str] = field(default_factory=dict)
    body_paths: dict[str, str] = field(default_factory=dict)
    point_paths: dict[str, np.ndarray] = field(default_factory=dict)
    contact_point: np.ndarray | None = None
    contact_time: float | None = None
    label: str = "replay"
    offset: np.ndarray | None = None
    static_paths: dict[str, np.ndarray] = field(default_factory=dict)
    static_points: dict[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.model, mujoco.MjModel):
            raise ValueError(f"model: expected a mujoco.MjModel, got {type(self.model).__name__}")
        self.t = as_float_array("t", self.t, ndim=1, min_rows=1)
        if np.any(np.diff(self.t) <= 0):
            raise ValueError("t: time stamps must be strictly increasing")
        self.qpos = as_float_array("qpos", self.qpos, ndim=2)
        if self.qpos.shape != (self.t.shape[0], self.model.nq):
            raise ValueError(
                f"qpos: expected shape ({self.t.shape[0]}, {self.model.nq}) "
                f"(T, model.nq), got {self.qpos.shape}"
            )
        for name, site in self.site_paths.items():
            if mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, site) < 0:
                raise ValueError(f"site_paths[{name!r}]: no site named {site!r} in the model")
        for name, body in self.body_paths.items():
            if mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, body) < 0:
                raise ValueError(f"body_paths[{name!r}]: no body named {body!r} in the model")
        points = {}
        n = self.t.shape[0]
        for name, arr in self.point_paths.items():
            arr = as_float_array(f"point_paths[{name!r}]", arr, ndim=2)
            if arr.shape != (n, 3):
                raise ValueError(
                    f"point_paths[{name!r}]: expected shape ({n}, 3), got {arr.shape}"
                )
            points[name] = arr
        self.point_paths = points
        names = [*self.site_paths, *self.body_paths, *self.point_paths]
        if len(set(names)) != len(names):
            raise ValueError(f"site_paths/body_paths/point_paths: duplicate path names in {names}")
        if self.contact_point is not None:
            self.contact_point = as_float_array("contact_point", self.contact_point, ndim=1)
            if self.contact_point.shape != (3,):
                raise ValueError(
                    f"contact_point: expected shape (3,), got {self.contact_point.shape}"
                )
        if self.contact_time is not None:
            self.contact_time = float(self.contact_time)
            if not np.isfinite(self.contact_time):
                raise ValueError(f"contact_time: must be finite, got {self.contact_time}")
        if not str(self.label):
            raise ValueError("label: must be a non-empty string")
        if self.offset is not None:
            self.offset = as_float_array("offset", self.offset, ndim=1)
            if self.offset.shape != (3,):
                raise ValueError(f"offset: expected shape (3,), got {self.offset.shape}")
        for attr in ("static_paths", "static_points"):
            checked = {}
            for name, arr in getattr(self, attr).items():
                arr = as_float_array(f"{attr}[{name!r}]", arr, ndim=2)
                if arr.shape[1] != 3:
                    raise ValueError(f"{attr}[{name!r}]: expected shape (N, 3), got {arr.shape}")
                checked[str(name)] = arr
            setattr(self, attr, checked)
        if set(self.static_paths) & set(self.static_points):
            raise ValueError("static_paths/static_points: names must be distinct")

    @classmethod
    def from_sim(
        cls,
        result: Any,
        model: mujoco.MjModel | None = None,
        *,
        label: str = "replay",
        offset: np.ndarray | None = None,
    ) -> SceneReplay:
        """Build a replay from a ``dmp_lwppr.sim.humanoid.SimResult``.

        Parameters
        ----------
        result : SimResult
            Uses ``t (T,)``, ``qpos (T, nq)``, ``racket_pos`` and ``ball_pos`` (T, 3),
            traced as ``"racket"`` and ``"ball"``, and ``contact`` (``time``, ``point``)
            if any.
        model : mujoco.MjModel, optional
            The simulated model; default ``dmp_lwppr.sim.humanoid.load_humanoid()``.
        label : str
            Name of the replay (``/world/<label>``).
        offset : ndarray, shape (3,), optional
            Shift of the replay in the world (metres).
        """
        if model is None:
            from dmp_lwppr.sim.humanoid import load_humanoid

            model = load_humanoid()
        points = {}
        for name, attr in (("racket", "racket_pos"), ("ball", "ball_pos")):
            value = getattr(result, attr, None)
            if value is not None:
                points[name] = value
        contact = getattr(result, "contact", None)
        return cls(
            model=model,
            t=result.t,
            qpos=result.qpos,
            point_paths=points,
            contact_point=None if contact is None else contact.point,
            contact_time=None if contact is None else contact.time,
            label=label,
            offset=offset,
        )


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
        paths[name] = kin.site_xpos[:, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)]
    for name, body in scene.body_paths.items():
        paths[name] = kin.xpos[:, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)]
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
