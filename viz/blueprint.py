"""The default rerun layout sent with every recording.

Tabs, in order (a tab is left out when it would be empty):

- ``scene``: the 3-D view of ``/world`` beside the position plots of the detailed joints;
- ``joints``: one time-series view per detailed joint (positions of every label), and,
  when there are more joints, one view of all of them;
- ``velocities``: the same for velocities;
- ``canonical``: ``s``; ``r``, ``v``, ``x`` of every joint; ``f`` per detailed joint (every
  rollout with its learning target), and one view of ``f`` of all joints if there are more;
- ``lwppr``: per detailed joint, the activation curves over ``s`` (2-D view), their
  activations along the reproduction, and the fields' slopes.

The *detailed* joints are at most :data:`DETAIL_JOINTS` (the caller picks them; the
recording picks those of largest range of motion).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import rerun.blueprint as rrb
from numpy.typing import ArrayLike

from .series import part

#: Joints with views of their own (see the module docstring).
DETAIL_JOINTS = 6

#: A camera: ``(eye position, look target)``, each (3,) in metres.
_Eye = tuple[ArrayLike, ArrayLike]


def _joint_view(joint: str) -> rrb.TimeSeriesView:
    root = f"/joints/{part(joint)}"
    return rrb.TimeSeriesView(
        name=f"{joint}", origin=root, contents=[f"+ {root}/**", f"- {root}/velocity/**"]
    )


def _all_joints_view(joints: Sequence[str], *, velocity: bool) -> rrb.TimeSeriesView:
    if velocity:
        contents = [f"+ /joints/{part(j)}/velocity/**" for j in joints]
    else:
        contents = ["+ /joints/**", *(f"- /joints/{part(j)}/velocity/**" for j in joints)]
    name = "all joints, velocity" if velocity else "all joints"
    return rrb.TimeSeriesView(name=name, origin="/joints", contents=contents)


def _grid(views: Sequence[rrb.View], name: str) -> rrb.Grid:
    return rrb.Grid(*views, name=name)


def default_blueprint(
    joints: Sequence[str],
    *,
    has_scene: bool,
    detail_joints: Sequence[str] | None = None,
    canonical_joints: Sequence[str] = (),
    has_phase: bool = False,
    f_joints: Sequence[str] = (),
    lwppr_joints: Sequence[str] = (),
    active_tab: str | None = None,
    eye: _Eye | None = None,
    hidden: Sequence[str] = (),
) -> rrb.Blueprint:
    """Build the layout for a recording.

    Parameters
    ----------
    joints : sequence of str
        Joints with position / velocity series under ``/joints``.
    has_scene : bool
        Whether ``/world`` holds a MuJoCo scene.
    detail_joints : sequence of str, optional
        Joints with views of their own, at most :data:`DETAIL_JOINTS` (default the first
        ones of ``joints``).
    canonical_joints : sequence of str
        Joints with ``r, v, x`` series.
    has_phase : bool
        Whether ``/canonical/s`` exists.
    f_joints : sequence of str
        Joints with forcing-term series.
    lwppr_joints : sequence of str
        Joints with receptive fields under ``/lwppr``.
    active_tab : str, optional
        Name of the tab shown first (``scene``, ``joints``, ``velocities``,
        ``canonical``, ``lwppr``); default the first one.
    eye : (position, look_target), optional
        Initial camera of the 3-D view (metres, world frame, z up).
    hidden : sequence of str
        Entity paths hidden in the 3-D view (still in the recording).

    Returns
    -------
    rerun.blueprint.Blueprint
    """
    if detail_joints is None:
        detail_joints = list(joints)[:DETAIL_JOINTS]
    detail = list(detail_joints)
    if len(detail) > DETAIL_JOINTS:
        raise ValueError(f"detail_joints: at most {DETAIL_JOINTS} joints, got {len(detail)}")
    tabs: list[rrb.Container] = []
    if has_scene:
        tabs.append(_scene_tab(detail, eye, hidden))
    if joints:
        tabs.extend(_joint_tabs(joints, detail))
    canonical = _canonical_views(detail, canonical_joints, has_phase, f_joints)
    if canonical:
        tabs.append(_grid(canonical, "canonical"))
    if lwppr_joints:
        tabs.append(_lwppr_tab(lwppr_joints, detail))
    names = [t.name for t in tabs]
    if active_tab is not None and active_tab not in names:
        raise ValueError(f"active_tab: {active_tab!r} is not one of the tabs {names}")
    index = None if active_tab is None else names.index(active_tab)
    return rrb.Blueprint(rrb.Tabs(*tabs, active_tab=index), collapse_panels=True)


def _scene_tab(detail: list[str], eye: _Eye | None, hidden: Sequence[str]) -> rrb.Container:
    """The 3-D view of ``/world`` beside the position plots of the detailed joints."""
    controls = None
    if eye is not None:
        controls = rrb.EyeControls3D(
            position=tuple(float(v) for v in np.asarray(eye[0], dtype=float)),
            look_target=tuple(float(v) for v in np.asarray(eye[1], dtype=float)),
            eye_up=(0.0, 0.0, 1.0),
        )
    scene = rrb.Spatial3DView(
        name="scene",
        origin="/world",
        eye_controls=controls,
        overrides={path: rrb.EntityBehavior(visible=False) for path in hidden},
    )
    if not detail:
        return rrb.Horizontal(scene, name="scene")
    joints = _grid([_joint_view(j) for j in detail], "joints")
    return rrb.Horizontal(scene, joints, column_shares=[3, 2], name="scene")


def _joint_tabs(joints: Sequence[str], detail: list[str]) -> list[rrb.Container]:
    """The ``joints`` and ``velocities`` tabs (one view per detailed joint, one of all)."""
    views: list[rrb.View] = [_joint_view(j) for j in detail]
    velocities: list[rrb.View] = [
        rrb.TimeSeriesView(name=f"{j} velocity", origin=f"/joints/{part(j)}/velocity")
        for j in detail
    ]
    if len(joints) > len(detail):
        views.append(_all_joints_view(joints, velocity=False))
        velocities.append(_all_joints_view(joints, velocity=True))
    return [_grid(views, "joints"), _grid(velocities, "velocities")]


def _canonical_views(
    detail: list[str], canonical_joints: Sequence[str], has_phase: bool, f_joints: Sequence[str]
) -> list[rrb.View]:
    """Views of the ``canonical`` tab: ``s``; ``r``, ``v``, ``x``; ``f`` per detailed joint."""
    canonical: list[rrb.View] = []
    if has_phase:
        canonical.append(rrb.TimeSeriesView(name="s", origin="/canonical/s"))
    if canonical_joints:
        for key in ("r", "v", "x"):
            canonical.append(rrb.TimeSeriesView(name=key, origin=f"/canonical/{key}"))
    f_detail = [j for j in f_joints if j in detail]
    for j in f_detail:
        canonical.append(rrb.TimeSeriesView(name=f"f {j}", origin=f"/canonical/f/{part(j)}"))
    if len(f_detail) < len(f_joints):
        canonical.append(rrb.TimeSeriesView(name="f, all joints", origin="/canonical/f"))
    return canonical


def _lwppr_tab(lwppr_joints: Sequence[str], detail: list[str]) -> rrb.Container:
    """Per detailed joint: fields over ``s``, slopes, and activations along the rollout."""
    columns = []
    for j in [j for j in lwppr_joints if j in detail] or list(lwppr_joints)[:DETAIL_JOINTS]:
        root = f"/lwppr/{part(j)}"
        columns.append(
            rrb.Vertical(
                rrb.Horizontal(
                    rrb.Spatial2DView(name=f"{j} fields w(s)", origin=f"{root}/fields"),
                    rrb.BarChartView(name=f"{j} slopes", origin=f"{root}/slopes"),
                ),
                rrb.TimeSeriesView(
                    name=f"{j} activation",
                    origin=f"{root}/activation",
                    axis_y=rrb.ScalarAxis(range=(0.0, 1.05)),
                ),
                name=j,
            )
        )
    return rrb.Tabs(*columns, name="lwppr")
