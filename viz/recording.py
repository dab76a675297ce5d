"""Write rerun recordings (``.rrd``) of demonstrations, primitives, rollouts and scenes.

The layout of the entities is described in :mod:`dmp_lwppr.viz.series` (time series) and
:mod:`dmp_lwppr.viz.scene` (3-D scene); the default view layout in
:mod:`dmp_lwppr.viz.blueprint`. Everything shares one time line, ``time`` (seconds).
"""

from __future__ import annotations

import errno
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import rerun as rr

from dmp_lwppr.recording._files import check_output_path, write_bytes_atomic

from . import series as _series
from .blueprint import DETAIL_JOINTS, default_blueprint
from .scene import SceneReplay, hidden_geom_paths, log_scene, scene_focus, validate_scenes

TIMELINE = "time"
REPRODUCTION = "reproduction"
DEMONSTRATION = "demonstration"


class _Targets(NamedTuple):
    """Forcing-term learning targets: ``t`` (M,) s from the start, ``f`` (M, J)."""

    t: np.ndarray
    f: np.ndarray
    joint_names: tuple[str, ...]


def _demo_series(demo: Any) -> _series.JointSeries:
    t = np.asarray(demo.t, dtype=float)
    y = np.asarray(demo.positions, dtype=float)
    vel = getattr(demo, "velocities", None)
    yd = np.asarray(vel, dtype=float) if vel is not None else np.gradient(y, t, axis=0)
    return _series.JointSeries(
        label=DEMONSTRATION,
        t=t - t[0],
        y=y,
        yd=yd,
        joint_names=tuple(demo.joint_names),
        color=_series.DEMO_COLOR,
    )


def _check_trajectory(label: str, traj: Any) -> None:
    from dmp_lwppr.primitive.trajectory import Trajectory

    if not isinstance(traj, Trajectory):
        raise ValueError(f"rollouts[{label!r}]: expected a Trajectory, got {type(traj).__name__}")


def _unique(names: Sequence[str]) -> list[str]:
    return list(dict.fromkeys(names))


def _most_moving(series: list[_series.JointSeries], n: int) -> list[str]:
    """The ``n`` joints of largest range of motion (first series that has each), in
    their original order."""
    ranges: dict[str, float] = {}
    for s in series:
        for j, name in enumerate(s.joint_names):
            if name not in ranges and s.y.shape[0]:
                ranges[name] = float(np.ptp(s.y[:, j]))
    keep = set(sorted(ranges, key=lambda k: -ranges[k])[:n])
    return [name for name in ranges if name in keep]


def _info_markdown(primitive: Any, demonstration: Any, rollouts: Mapping[str, Any]) -> str:
    lines = ["# dmp_lwppr recording", ""]
    if demonstration is not None:
        t = np.asarray(demonstration.t)
        lines.append(
            f"- demonstration `{getattr(demonstration, 'name', '')}`: {len(t)} samples, "
            f"{t[-1] - t[0]:.3f} s, {len(demonstration.joint_names)} joints"
        )
    if primitive is not None:
        lines.append(
            f"- primitive: {primitive.n_joints} joints, tau = {float(primitive.tau):.3f} s"
        )
        lines.append("")
        lines.append("| joint | y0 | goal | policy | RFs |")
        lines.append("|---|---|---|---|---|")
        for j, name in enumerate(primitive.joint_names):
            n_rf = primitive.regressors[j].n_receptive_fields_
            lines.append(
                f"| {name} | {float(primitive.y0[j]):.4g} | {float(primitive.goal[j]):.4g} | "
                f"{primitive.policies[j]} | {n_rf} |"
            )
        lines.append("")
    for label, traj in rollouts.items():
        lines.append(
            f"- rollout `{label}`: {len(traj)} samples, {traj.t[-1] - traj.t[0]:.3f} s, "
            f"speed {traj.speed:g}"
        )
    return "\n".join(lines) + "\n"


def write_recording(
    out_rrd: str | os.PathLike[str],
    *,
    demonstration: Any | None = None,
    primitive: Any | None = None,
    rollouts: Mapping[str, Any] | None = None,
    scene: SceneReplay | Sequence[SceneReplay] | None = None,
    application_id: str = "dmp_lwppr",
    active_tab: str | None = None,
) -> Path:
    """Write a rerun recording of a demonstration, a primitive, its rollouts and a scene.

    Parameters
    ----------
    out_rrd : str or os.PathLike
        Destination ``.rrd`` file; its folder must exist. Written to a temporary file in
        the same folder and renamed into place only when complete.
    demonstration : Demonstration, optional
        Logged as label ``demonstration``; its time is shifted to start at 0. With a
        primitive, it also gives the learning targets ``f_target``
        (``primitive.learning_targets(t, Y)``) of the joints they share.
    primitive : Primitive, optional
        Its receptive fields are logged under ``/lwppr``. If ``rollouts`` has no
        ``"reproduction"``, one is made with ``primitive.rollout()``.
    rollouts : dict of str to Trajectory, optional
        ``label -> trajectory``, e.g. ``"reproduction"``, ``"goal+0.2"``, ``"speed x2"``.
        The canonical states ``s, r, v, x`` and the RF activations come from
        ``"reproduction"`` (else the first rollout that has the phase ``s``).
    scene : SceneReplay or sequence of SceneReplay, optional
        MuJoCo replays shown under ``/world/<label>``.
    application_id : str
        rerun application id.
    active_tab : str, optional
        Tab of the default blueprint shown first (``scene``, ``joints``, ``velocities``,
        ``canonical``, ``lwppr``); default the first tab (``scene`` when there is one).

    Returns
    -------
    Path
        ``out_rrd``.

    Raises
    ------
    ValueError
        If there is nothing to record, a label is empty or reserved (``velocity``,
        ``target``), a rollout is not a Trajectory, or the destination folder is missing.
    """
    out = Path(out_rrd)
    folder = out.parent if str(out.parent) else Path(".")
    if not folder.is_dir():
        raise ValueError(f"out_rrd: folder {str(folder)!r} does not exist")
    rollouts, scenes = _checked_inputs(demonstration, primitive, rollouts, scene)
    series, colors, canonical_label = _joint_series(demonstration, rollouts)
    check_output_path(out)  # a device or FIFO is never replaced
    try:
        data = _log_everything(
            application_id=application_id,
            series=series,
            rollouts=rollouts,
            colors=colors,
            canonical_label=canonical_label,
            demonstration=demonstration,
            primitive=primitive,
            scenes=scenes,
            active_tab=active_tab,
        )
    except RuntimeError as exc:  # rerun failed to encode the recording
        raise OSError(
            errno.EIO, f"rerun could not write the recording ({exc})", os.fspath(out)
        ) from None
    write_bytes_atomic(out, data)  # a full disk, ...: an OSError named by the destination
    return out


def _checked_inputs(
    demonstration: Any | None,
    primitive: Any | None,
    rollouts: Mapping[str, Any] | None,
    scene: SceneReplay | Sequence[SceneReplay] | None,
) -> tuple[dict[str, Any], list[SceneReplay]]:
    """Validate the arguments of :func:`write_recording`: ``(rollouts, scenes)``, with the
    primitive's reproduction added to the rollouts when it is not given."""
    rollouts = dict(rollouts or {})
    for label, traj in rollouts.items():
        _series.check_label(label, argument="rollouts")
        _check_trajectory(label, traj)
    if demonstration is not None and DEMONSTRATION in rollouts:
        raise ValueError(
            f"rollouts: label {DEMONSTRATION!r} is taken by the demonstration; rename the rollout"
        )
    scenes = validate_scenes(scene)
    if demonstration is None and primitive is None and not rollouts and not scenes:
        raise ValueError(
            "write_recording: nothing to record (give demonstration, primitive, rollouts or scene)"
        )
    if primitive is not None and REPRODUCTION not in rollouts:
        rollouts = {REPRODUCTION: primitive.rollout(), **rollouts}
    return rollouts, scenes


def _joint_series(
    demonstration: Any | None, rollouts: dict[str, Any]
) -> tuple[list[_series.JointSeries], dict[str, tuple[int, int, int]], str | None]:
    """The joint series to log, each rollout's colour, and the label whose canonical
    states are shown in full (``reproduction``, else the first rollout with a phase)."""
    series: list[_series.JointSeries] = []
    if demonstration is not None:
        series.append(_demo_series(demonstration))
    others = iter(_series.PALETTE * (1 + len(rollouts) // len(_series.PALETTE)))
    colors = {
        label: _series.REPRO_COLOR if label == REPRODUCTION else next(others) for label in rollouts
    }
    for label, traj in rollouts.items():
        series.append(
            _series.JointSeries(
                label=label,
                t=traj.t,
                y=traj.y,
                yd=traj.yd,
                joint_names=traj.joint_names,
                color=colors[label],
            )
        )
    canonical_label = REPRODUCTION if REPRODUCTION in rollouts else None
    if canonical_label is None:
        canonical_label = next((k for k, v in rollouts.items() if "s" in v.states), None)
    return series, colors, canonical_label


def _learning_targets(primitive: Any | None, demonstration: Any | None) -> _Targets | None:
    """``(t - t0, f_target)`` of the demonstration on the primitive's learning grid, when
    the demonstration has every joint of the primitive."""
    if primitive is None or demonstration is None:
        return None
    names = list(demonstration.joint_names)
    if not all(j in names for j in primitive.joint_names):
        return None
    cols = [names.index(j) for j in primitive.joint_names]
    t_demo = np.asarray(demonstration.t, dtype=float)
    Y = np.asarray(demonstration.positions, dtype=float)[:, cols]
    learned = primitive.learning_targets(t_demo, Y)  # on the learning grid
    return _Targets(learned["t"] - t_demo[0], learned["f_target"], tuple(primitive.joint_names))


def _blueprint(
    series: list[_series.JointSeries],
    rollouts: dict[str, Any],
    canonical_label: str | None,
    primitive: Any | None,
    targets: _Targets | None,
    scenes: list[SceneReplay],
    active_tab: str | None,
) -> Any:
    """The default blueprint for what is logged (:func:`.blueprint.default_blueprint`)."""
    canonical_joints: list[str] = []
    has_phase = False
    if canonical_label is not None:
        traj = rollouts[canonical_label]
        has_phase = "s" in traj.states
        if any(k in traj.states for k in ("r", "v", "x")):
            canonical_joints = list(traj.joint_names)
    f_joints = [j for traj in rollouts.values() if "f" in traj.states for j in traj.joint_names]
    if targets is not None:
        f_joints.extend(targets.joint_names)
    return default_blueprint(
        _unique([j for s in series for j in s.joint_names]),
        detail_joints=_most_moving(series, DETAIL_JOINTS),
        has_scene=bool(scenes),
        canonical_joints=canonical_joints,
        has_phase=has_phase,
        f_joints=_unique(f_joints),
        lwppr_joints=list(primitive.joint_names) if primitive is not None else [],
        active_tab=active_tab,
        eye=scene_focus(scenes) if scenes else None,
        hidden=[path for sc in scenes for path in hidden_geom_paths(sc)],
    )


def _log_primitive(rec: rr.RecordingStream, primitive: Any, repro: Any | None) -> None:
    """The receptive fields of every joint, with their activations along ``repro``."""
    for j, joint in enumerate(primitive.joint_names):
        t = s = None
        if repro is not None and "s" in repro.states and joint in repro.joint_names:
            t = repro.t
            s = repro.states["s"][:, repro.joint_names.index(joint)]
            # the RFs' input: a fixed function of s (Primitive.forcing_table)
            table = getattr(primitive, "forcing_table", None)
            if table is not None:
                lanes = np.repeat(s[:, None], len(primitive.joint_names), axis=1)
                s = table.kernel_input(lanes)[:, j]
        _series.log_lwppr(
            rec, joint, primitive.regressors[j].local_models(), t=t, s=s, timeline=TIMELINE
        )


def _log_everything(
    *,
    application_id: str,
    series: list[_series.JointSeries],
    rollouts: dict[str, Any],
    colors: dict[str, tuple[int, int, int]],
    canonical_label: str | None,
    demonstration: Any | None,
    primitive: Any | None,
    scenes: list[SceneReplay],
    active_tab: str | None,
) -> bytes:
    """Log everything into a memory recording and return its encoded ``.rrd`` bytes."""
    targets = _learning_targets(primitive, demonstration)
    blueprint = _blueprint(
        series, rollouts, canonical_label, primitive, targets, scenes, active_tab
    )
    rec = rr.RecordingStream(application_id)
    # Logged into memory and written by us: rerun's own file writer (``rec.save``) can
    # hang for good when a write fails (a full disk: 1 run in 12 under RLIMIT_FSIZE).
    mem = rec.memory_recording()
    try:
        rec.send_blueprint(blueprint, make_active=False, make_default=True)
        info = _info_markdown(primitive, demonstration, rollouts)
        rec.log("/info", rr.TextDocument(info, media_type="text/markdown"), static=True)
        _series.log_joints(rec, series, timeline=TIMELINE)
        for label, traj in rollouts.items():
            _series.log_canonical(rec, traj, label=label, color=colors[label],
                                  full=label == canonical_label, timeline=TIMELINE)  # fmt: skip
        if targets is not None:
            _series.log_targets(rec, targets.t, targets.f, targets.joint_names, timeline=TIMELINE)
        if primitive is not None:
            repro = rollouts.get(canonical_label) if canonical_label is not None else None
            _log_primitive(rec, primitive, repro)
        for sc in scenes:
            log_scene(rec, sc, timeline=TIMELINE)
        rec.flush()
        data = mem.drain_as_bytes()
    finally:
        rec.disconnect()
    return data
