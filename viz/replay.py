"""A MuJoCo model moving along a ``qpos`` time series: what :mod:`.scene` draws in 3-D.

:class:`SceneReplay` holds and checks the model, the time stamps ``t`` (T,) in seconds,
``qpos`` (T, nq), the sites, bodies and points whose paths are traced, an optional
contact and static markers; :meth:`SceneReplay.from_sim` builds one from a simulation
result. Units: metres, seconds.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from dmp_lwppr._validation import as_float_array
from dmp_lwppr.sim.model import object_id

__all__ = ["SceneReplay"]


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
            object_id(self.model, "site", site, what=f"site_paths[{name!r}]")
        for name, body in self.body_paths.items():
            object_id(self.model, "body", body, what=f"body_paths[{name!r}]")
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
