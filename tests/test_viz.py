"""Tests of dmp_lwppr.viz: recordings are read back with rerun.chunk.RrdReader."""

from __future__ import annotations

import dataclasses
import os
import socket
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np
import pyarrow as pa
import pytest
import rerun as rr
from dmp_lwppr.viz import SceneReplay, rerun_executable, view_file, write_recording
from dmp_lwppr.viz.scene import geom_shape, hfield_mesh, hidden_geom_paths, mesh_vertex_normals
from rerun.chunk import RrdReader

from dmp_lwppr.lwppr.regressor import LocalModels
from dmp_lwppr.primitive.trajectory import Trajectory

esc = rr.escape_entity_path_part


# --------------------------------------------------------------------------- reading back
@dataclass
class Logged:
    """Everything logged to one entity: per component, temporal rows and static rows."""

    times: dict[str, np.ndarray] = field(default_factory=dict)  # component -> ns (n,)
    rows: dict[str, list] = field(default_factory=dict)  # component -> per-row python values
    static: dict[str, list] = field(default_factory=dict)  # component -> last static row


def read_rrd(path: Path) -> dict[str, Logged]:
    """Entity path -> Logged, from the first recording store of an .rrd file."""
    out: dict[str, Logged] = {}
    for chunk in RrdReader(path).stream():
        rb = chunk.to_record_batch()
        ent = out.setdefault(chunk.entity_path, Logged())
        comps = [n for n in rb.schema.names if ":" in n]
        if chunk.is_static:
            for c in comps:
                ent.static[c] = rb.column(c).to_pylist()[-1]
            continue
        assert chunk.timeline_names == ["time"], chunk.timeline_names
        t = rb.column("time").cast(pa.int64()).to_numpy()
        for c in comps:
            prev_t = ent.times.get(c, np.empty(0, dtype=np.int64))
            ent.times[c] = np.concatenate([prev_t, t])
            ent.rows.setdefault(c, []).extend(rb.column(c).to_pylist())
    for ent in out.values():
        for c, t in ent.times.items():
            order = np.argsort(t, kind="stable")
            ent.times[c] = t[order]
            ent.rows[c] = [ent.rows[c][i] for i in order]
    return out


def scalars(logged: dict[str, Logged], path: str) -> tuple[np.ndarray, np.ndarray]:
    ent = logged[path]
    rows = ent.rows["Scalars:scalars"]
    return ent.times["Scalars:scalars"], np.array([r for r in rows], dtype=float).squeeze(-1)


def ns(t: np.ndarray) -> np.ndarray:
    return np.round(np.asarray(t) * 1e9).astype(np.int64)


def quat_rotate(q_xyzw: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors v (..., 3) by a unit quaternion (x, y, z, w)."""
    x, y, z, w = q_xyzw
    R = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    return np.asarray(v) @ R.T


# --------------------------------------------------------------------------- inputs
JOINTS = ("shoulder", "elbow joint")  # a space: entity-path escaping is exercised


def make_trajectory(
    t: np.ndarray, *, amp: float = 1.0, joints: tuple[str, ...] = JOINTS
) -> Trajectory:
    J = len(joints)
    phase = np.arange(1, J + 1)[None, :]
    y = amp * np.sin(np.pi * t[:, None] * phase)
    yd = amp * np.pi * phase * np.cos(np.pi * t[:, None] * phase)
    ydd = -amp * (np.pi * phase) ** 2 * np.sin(np.pi * t[:, None] * phase)
    s = np.repeat(np.exp(-3.0 * t)[:, None], J, axis=1)
    states = {
        "s": s,
        "r": y + 0.1,
        "v": yd * 0.5,
        "x": y * 0.25,
        "z": y * 2.0,
        "f": np.cos(3.0 * t)[:, None] * phase * amp,
    }
    return Trajectory(
        t=t, y=y, yd=yd, ydd=ydd, joint_names=joints, states=states, speed=1.0, tau=1.0
    )


@dataclass
class FakeDemonstration:
    """Duck-typed stand-in of dmp_lwppr.recording.demonstration.Demonstration (contract attributes)."""

    t: np.ndarray
    positions: np.ndarray
    joint_names: tuple[str, ...]
    velocities: np.ndarray | None = None
    name: str = "demo"


class FakeRegressor:
    """An LWPPR stand-in with chosen receptive fields (the real LocalModels type)."""

    def __init__(self, centers, widths, slopes):
        k = len(centers)
        self.lm = LocalModels(
            centers=np.asarray(centers, float)[:, None],
            D=(1.0 / np.asarray(widths, float) ** 2)[:, None, None],
            beta=np.asarray(slopes, float)[:, None],
            b0=np.zeros(k),
            u_mean=np.zeros((k, 1)),
            n_data=np.full(k, 10.0),
            w_cutoff=1e-3,
        )
        self.n_receptive_fields_ = k

    def local_models(self, output: int = 0) -> LocalModels:
        return self.lm


class FakePrimitive:
    """Duck-typed stand-in of dmp_lwppr.primitive.dmp.Primitive (contract attributes)."""

    def __init__(self, joints=JOINTS):
        self.joint_names = tuple(joints)
        self.n_joints = len(joints)
        self.y0 = np.zeros(self.n_joints)
        self.goal = np.ones(self.n_joints)
        self.tau = 1.0
        self.policies = ["proportional"] * self.n_joints
        # centres deliberately unsorted: the viz orders fields by centre
        self.regressors = [
            FakeRegressor([0.6, 0.1, 0.35], [0.05, 0.08, 0.1], [1.5, -2.0, 0.5])
            if j % 2 == 0
            else FakeRegressor([0.2, 0.8], [0.1, 0.2], [3.0, 4.0])
            for j in range(self.n_joints)
        ]
        self.rollout_calls = 0
        self.targets_args = None

    def rollout(self, goal=None, start=None, speed=1.0, duration=None, dt=None):
        self.rollout_calls += 1
        return make_trajectory(np.linspace(0.0, 1.0, 51), joints=self.joint_names)

    def learning_targets(self, t, Y):
        self.targets_args = (np.array(t), np.array(Y))
        f = np.sin(Y) + t[:, None]
        return {"t": t, "s": Y, "r": Y, "v": Y, "x": Y, "z": Y, "f_target": f}


# --------------------------------------------------------------------------- time series
def test_joint_and_canonical_series_round_trip(tmp_path):
    t = np.linspace(0.0, 1.0, 101)
    repro = make_trajectory(t)
    goal = make_trajectory(np.linspace(0.0, 0.5, 37), amp=1.2)
    t_demo = 3.0 + np.linspace(0.0, 1.0, 80)  # not starting at 0: shown relative to start
    pos = np.stack([np.sin(t_demo), np.cos(t_demo)], axis=1)
    vel = np.stack([np.cos(t_demo), -np.sin(t_demo)], axis=1)
    demo = FakeDemonstration(t=t_demo, positions=pos, joint_names=JOINTS, velocities=vel)
    out = write_recording(
        tmp_path / "r.rrd",
        demonstration=demo,
        rollouts={"reproduction": repro, "goal+0.2": goal},
    )
    assert out == tmp_path / "r.rrd" and out.is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.rrd"]  # no temp file left
    umask = os.umask(0)
    os.umask(umask)
    assert out.stat().st_mode & 0o777 == 0o666 & ~umask
    logged = read_rrd(out)
    for j, name in enumerate(JOINTS):
        root = f"/joints/{esc(name)}"
        for label, traj in (("reproduction", repro), ("goal+0.2", goal)):
            tt, yy = scalars(logged, f"{root}/{esc(label)}")
            np.testing.assert_array_equal(tt, ns(traj.t))
            np.testing.assert_array_equal(yy, traj.y[:, j])
            tt, vv = scalars(logged, f"{root}/velocity/{esc(label)}")
            np.testing.assert_array_equal(tt, ns(traj.t))
            np.testing.assert_array_equal(vv, traj.yd[:, j])
            tt, ff = scalars(logged, f"/canonical/f/{esc(name)}/{esc(label)}")
            np.testing.assert_array_equal(ff, traj.states["f"][:, j])
        tt, yy = scalars(logged, f"{root}/demonstration")
        np.testing.assert_array_equal(tt, ns(t_demo - t_demo[0]))
        np.testing.assert_array_equal(yy, pos[:, j])
        _, vv = scalars(logged, f"{root}/velocity/demonstration")
        np.testing.assert_array_equal(vv, vel[:, j])
        for key in ("r", "v", "x"):  # from the reproduction only
            tt, xx = scalars(logged, f"/canonical/{key}/{esc(name)}")
            np.testing.assert_array_equal(tt, ns(t))
            np.testing.assert_array_equal(xx, repro.states[key][:, j])
        series_style = logged[f"{root}/{esc('goal+0.2')}"].static
        assert series_style["SeriesLines:names"] == ["goal+0.2"]
    tt, ss = scalars(logged, "/canonical/s")
    np.testing.assert_array_equal(tt, ns(t))
    np.testing.assert_array_equal(ss, repro.states["s"][:, 0])
    assert "/lwppr" not in " ".join(logged)  # no primitive, no receptive fields
    assert RrdReader(out).blueprints(), "the default blueprint is sent with the recording"
    assert "# dmp_lwppr recording" in logged["/info"].static["TextDocument:text"][0]


def test_demonstration_without_velocities_is_differentiated(tmp_path):
    t = np.linspace(0.0, 2.0, 2001)
    pos = np.stack([np.sin(2 * t), t**2], axis=1)
    demo = FakeDemonstration(t=t, positions=pos, joint_names=JOINTS)
    logged = read_rrd(write_recording(tmp_path / "d.rrd", demonstration=demo))
    _, v0 = scalars(logged, f"/joints/{esc(JOINTS[0])}/velocity/demonstration")
    _, v1 = scalars(logged, f"/joints/{esc(JOINTS[1])}/velocity/demonstration")
    np.testing.assert_allclose(v0, 2 * np.cos(2 * t), atol=5e-3)  # first-order ends
    np.testing.assert_allclose(v1, 2 * t, atol=2e-3)
    assert "/canonical/s" not in logged  # a demonstration alone has no canonical states


def test_primitive_receptive_fields_and_targets(tmp_path):
    prim = FakePrimitive()
    t_demo = np.linspace(0.0, 1.0, 60)
    # demonstration joints in another order than the primitive's, plus an extra joint
    pos = np.stack([t_demo * 2, t_demo * 3, np.sin(t_demo)], axis=1)
    demo = FakeDemonstration(
        t=t_demo, positions=pos, joint_names=("elbow joint", "extra", "shoulder")
    )
    logged = read_rrd(write_recording(tmp_path / "p.rrd", demonstration=demo, primitive=prim))
    assert prim.rollout_calls == 1  # the reproduction is made when not given
    np.testing.assert_array_equal(prim.targets_args[1], pos[:, [2, 0]])
    repro = prim.rollout()
    for j, name in enumerate(JOINTS):
        lm = prim.regressors[j].lm
        order = np.argsort(lm.centers[:, 0])
        c, d, b = lm.centers[order, 0], lm.D[order, 0, 0], lm.beta[order, 0]
        root = f"/lwppr/{esc(name)}"
        bars = {
            k: np.array(logged[f"{root}/{k}"].static["BarChart:values"][0]["buffer"])
            for k in ("centers", "widths", "slopes")
        }
        np.testing.assert_array_equal(bars["centers"], c)
        np.testing.assert_allclose(bars["widths"], 1 / np.sqrt(d), rtol=1e-15)
        np.testing.assert_array_equal(bars["slopes"], b)
        # activation over time: closed form of eq. (1) on the reproduction's phase
        ent = logged[f"{root}/activation"]
        np.testing.assert_array_equal(ent.times["Scalars:scalars"], ns(repro.t))
        w = np.array(ent.rows["Scalars:scalars"])
        s = repro.states["s"][:, j]
        expected = np.exp(-0.5 * d[None, :] * (s[:, None] - c[None, :]) ** 2)
        assert w.shape == (len(repro.t), len(c))
        np.testing.assert_allclose(w, expected, rtol=1e-12, atol=1e-300)
        assert ent.static["SeriesLines:names"] == [f"rf{k}" for k in range(len(c))]
        # activation curves over s: peak of value 1 at each centre, stored as (s, -w)
        strips = logged[f"{root}/fields"].static["LineStrips2D:strips"]
        assert len(strips) == len(c)
        for k, strip in enumerate(strips):
            strip = np.array(strip)
            i = np.argmin(strip[:, 1])
            assert abs(strip[i, 0] - c[k]) <= (strip[1, 0] - strip[0, 0])
            np.testing.assert_allclose(
                strip[[0, -1], 0], c[k] + [-4, 4] / np.sqrt(d[k]), rtol=1e-6
            )
            np.testing.assert_allclose(
                -strip[:, 1], np.exp(-0.5 * d[k] * (strip[:, 0] - c[k]) ** 2), atol=1e-6
            )
        # learning target on the demonstration grid
        tt, ft = scalars(logged, f"/canonical/f/{esc(name)}/target")
        np.testing.assert_array_equal(tt, ns(t_demo))
        np.testing.assert_array_equal(ft, np.sin(pos[:, [2, 0]][:, j]) + t_demo)
    assert f"/joints/{esc('extra')}/demonstration" in logged


def test_bad_arguments_are_rejected(tmp_path):
    traj = make_trajectory(np.linspace(0, 1, 11))
    with pytest.raises(ValueError, match="nothing to record"):
        write_recording(tmp_path / "x.rrd")
    with pytest.raises(ValueError, match="'velocity' is reserved"):
        write_recording(tmp_path / "x.rrd", rollouts={"velocity": traj})
    with pytest.raises(ValueError, match=r"rollouts\['a'\]: expected a Trajectory"):
        write_recording(tmp_path / "x.rrd", rollouts={"a": np.zeros(3)})
    demo = FakeDemonstration(t=traj.t, positions=traj.y, joint_names=JOINTS)
    with pytest.raises(ValueError, match="'demonstration' is taken by the demonstration"):
        write_recording(tmp_path / "x.rrd", demonstration=demo, rollouts={"demonstration": traj})
    with pytest.raises(ValueError, match="out_rrd: folder"):
        write_recording(tmp_path / "missing" / "x.rrd", rollouts={"a": traj})
    assert not any(tmp_path.iterdir())


def test_failed_write_leaves_nothing(tmp_path):
    class Broken(FakePrimitive):
        def __init__(self):
            super().__init__()
            lm = self.regressors[1].lm  # a 2-D kernel: rejected
            self.regressors[1].lm = dataclasses.replace(lm, D=np.ones((2, 2, 2)))

    (tmp_path / "p.rrd").write_bytes(b"previous")
    with pytest.raises(ValueError, match="regressor of joint 'elbow joint'"):
        write_recording(tmp_path / "p.rrd", primitive=Broken())
    assert (tmp_path / "p.rrd").read_bytes() == b"previous"
    assert [p.name for p in tmp_path.iterdir()] == ["p.rrd"]


def test_view_file_rollout_and_errors(tmp_path, monkeypatch):
    traj = make_trajectory(np.linspace(0, 1, 21))
    traj.metadata["label"] = "speed x2"
    traj.save(tmp_path / "roll.h5")
    out = view_file(tmp_path / "roll.h5")
    assert out == tmp_path / "roll.rrd"
    logged = read_rrd(out)
    _, y = scalars(logged, f"/joints/{esc(JOINTS[1])}/{esc('speed x2')}")
    np.testing.assert_array_equal(y, traj.y[:, 1])
    # a lone rollout that has a phase drives the canonical plots
    np.testing.assert_array_equal(scalars(logged, "/canonical/s")[1], traj.states["s"][:, 0])
    from dmp_lwppr import FileFormatError

    (tmp_path / "junk.h5").write_bytes(b"not hdf5")
    with pytest.raises(FileFormatError, match="junk.h5"):
        view_file(tmp_path / "junk.h5")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(ValueError, match="no display"):
        view_file(tmp_path / "roll.h5", spawn=True)
    # with a display the viewer is started on the written file, its server on loopback
    import dmp_lwppr.viz.view as viz_view

    launched = []
    monkeypatch.setenv("DISPLAY", ":99")
    monkeypatch.setattr(viz_view.subprocess, "Popen", lambda args, **kw: launched.append(args))
    out = view_file(tmp_path / "roll.h5", tmp_path / "spawned.rrd", spawn=True)
    assert out.is_file() and len(launched) == 1
    args = launched[0]
    assert args[0] == rerun_executable() and args[1] == str(out)
    assert args[args.index("--bind") + 1] == "127.0.0.1"


# --------------------------------------------------------------------------- scene
MJCF = """
<mujoco>
  <asset>
    <mesh name="tet" vertex="0 0 0  0.1 0 0  0 0.1 0  0 0 0.1"/>
    <hfield name="hf" nrow="3" ncol="4" size="0.5 0.4 0.1 0.05"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.2 0.4 0.6" rgb2="0.2 0.4 0.6"
             width="8" height="8"/>
    <material name="floor" texture="grid" rgba="1 0.5 1 1"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="1.5 1.5 0.1" material="floor"/>
    <geom name="terrain" type="hfield" hfield="hf" pos="2 0 0"/>
    <body name="arm" pos="0 0 1">
      <joint name="hinge" type="hinge" axis="0 0 1"/>
      <geom name="box" type="box" size="0.1 0.2 0.3" pos="0.5 0 0" rgba="1 0 0 1"/>
      <geom name="capsule" type="capsule" size="0.05 0.2" pos="0 0.5 0"/>
      <geom name="sphere" type="sphere" size="0.07"/>
      <geom name="cylinder" type="cylinder" size="0.04 0.1" pos="0 -0.5 0"/>
      <geom name="ellipsoid" type="ellipsoid" size="0.1 0.05 0.02" pos="-0.5 0 0"/>
      <geom name="tet" type="mesh" mesh="tet" pos="0 0 0.4"/>
      <site name="tip" pos="1 0 0"/>
      <geom name="collision" type="box" size="0.3 0.3 0.3" group="3"/>
    </body>
    <body name="ball" pos="0 0 2"><freejoint/><geom type="sphere" size="0.03"/></body>
  </worldbody>
</mujoco>
"""


def make_scene(n: int = 40) -> tuple[SceneReplay, np.ndarray]:
    model = mujoco.MjModel.from_xml_string(MJCF)
    t = np.linspace(0.0, 1.0, n)
    theta = 1.5 * t
    ball = np.stack([0.2 + t, 0.1 * t, 2.0 - t**2], axis=1)
    qpos = np.zeros((n, model.nq))
    qpos[:, 0] = theta
    qpos[:, 1:4] = ball
    qpos[:, 4] = 1.0  # identity quaternion of the free joint
    scene = SceneReplay(
        model=model,
        t=t,
        qpos=qpos,
        site_paths={"racket head": "tip"},
        body_paths={"ball": "ball"},
        contact_point=[0.5, 0.1, 1.2],
        contact_time=0.5,
        label="replay",
    )
    return scene, theta


def test_scene_logs_every_geom_type_and_poses(tmp_path):
    scene, theta = make_scene()
    out = write_recording(tmp_path / "s.rrd", scene=scene)
    logged = read_rrd(out)
    root = "/world/replay/bodies"
    # the default blueprint hides the group-3 geom in the 3-D view and aims its camera
    reader = RrdReader(out)
    hidden, eyes = [], []
    for chunk in reader.stream(store=reader.blueprints()[0]):
        rb = chunk.to_record_batch()
        if "EntityBehavior:visible" in rb.schema.names:
            if rb.column("EntityBehavior:visible").to_pylist() == [[False]]:
                hidden.append(chunk.entity_path)
        if "EyeControls3D:look_target" in rb.schema.names:
            eyes.append(rb.column("EyeControls3D:look_target").to_pylist()[0][0])
    assert [h.split("/overrides")[1] for h in hidden] == [f"{root}/arm/collision/visualizers"]
    assert len(eyes) == 1 and np.all(np.isfinite(eyes[0]))
    expected = {
        f"{root}/world/floor": "Boxes3D",
        f"{root}/world/terrain": "Mesh3D",
        f"{root}/arm/box": "Boxes3D",
        f"{root}/arm/capsule": "Capsules3D",
        f"{root}/arm/sphere": "Ellipsoids3D",
        f"{root}/arm/cylinder": "Cylinders3D",
        f"{root}/arm/ellipsoid": "Ellipsoids3D",
        f"{root}/arm/tet": "Mesh3D",
        f"{root}/arm/collision": "Boxes3D",
        f"{root}/ball/geom9": "Ellipsoids3D",
    }
    for path, archetype in expected.items():
        comps = logged[path].static
        assert any(c.startswith(f"{archetype}:") for c in comps), (path, sorted(comps))
        assert "Transform3D:translation" in comps
    st = {p: logged[p].static for p in expected}
    np.testing.assert_allclose(
        st[f"{root}/arm/box"]["Boxes3D:half_sizes"], [[0.1, 0.2, 0.3]], rtol=1e-7
    )
    np.testing.assert_allclose(st[f"{root}/arm/box"]["Transform3D:translation"], [[0.5, 0, 0]])
    assert st[f"{root}/arm/box"]["Boxes3D:colors"] == [0xFF0000FF]
    cap = st[f"{root}/arm/capsule"]
    np.testing.assert_allclose(cap["Capsules3D:lengths"], [0.4], rtol=1e-7)
    np.testing.assert_allclose(cap["Capsules3D:radii"], [0.05], rtol=1e-7)
    np.testing.assert_allclose(cap["Capsules3D:translations"], [[0, 0, -0.2]], rtol=1e-7)
    cyl = st[f"{root}/arm/cylinder"]
    np.testing.assert_allclose(
        [cyl["Cylinders3D:lengths"][0], cyl["Cylinders3D:radii"][0]], [0.2, 0.04], rtol=1e-7
    )
    np.testing.assert_allclose(
        st[f"{root}/arm/sphere"]["Ellipsoids3D:half_sizes"], [[0.07] * 3], rtol=1e-7
    )
    np.testing.assert_allclose(
        st[f"{root}/arm/ellipsoid"]["Ellipsoids3D:half_sizes"], [[0.1, 0.05, 0.02]], rtol=1e-6
    )
    floor = st[f"{root}/world/floor"]
    # a textured material: its rgba times the texture's mean colour
    assert floor["Boxes3D:colors"] == [(51 << 24) | (51 << 16) | (153 << 8) | 255]
    assert hidden_geom_paths(scene) == [f"{root}/arm/collision"]  # group 3: hidden by default
    hs = np.array(floor["Boxes3D:half_sizes"][0])
    np.testing.assert_allclose(hs[:2], [1.5, 1.5])
    np.testing.assert_allclose(
        hs[2] - floor["Boxes3D:centers"][0][2], 2 * hs[2], rtol=1e-6
    )  # top at z=0
    # the mesh, placed by its geom pose, is the tetrahedron of the MJCF at pos (0 0 0.4)
    tet = st[f"{root}/arm/tet"]
    verts = quat_rotate(
        np.array(tet["Transform3D:quaternion"][0]), np.array(tet["Mesh3D:vertex_positions"])
    )
    verts += np.array(tet["Transform3D:translation"][0])
    xml_verts = np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]) + [0, 0, 0.4]
    np.testing.assert_allclose(
        sorted(map(tuple, np.round(verts, 5))), sorted(map(tuple, xml_verts)), atol=1e-6
    )
    assert len(tet["Mesh3D:triangle_indices"]) == 4
    # body poses per frame: the hinge turns about z at (0, 0, 1); the ball follows qpos
    arm = logged[f"{root}/arm"]
    np.testing.assert_array_equal(arm.times["Transform3D:translation"], ns(scene.t))
    np.testing.assert_allclose(
        np.array(arm.rows["Transform3D:translation"]).reshape(-1, 3),
        np.tile([0, 0, 1.0], (len(theta), 1)),
        atol=1e-7,
    )
    q = np.array(arm.rows["Transform3D:quaternion"]).reshape(-1, 4)
    q_expected = np.stack([0 * theta, 0 * theta, np.sin(theta / 2), np.cos(theta / 2)], axis=1)
    np.testing.assert_allclose(q, q_expected, atol=1e-7)
    ball = np.array(logged[f"{root}/ball"].rows["Transform3D:translation"]).reshape(-1, 3)
    np.testing.assert_allclose(ball, scene.qpos[:, 1:4], rtol=1e-7)
    # traced paths: site "tip" at (cos, sin, 1); the ball's path
    tip = np.stack([np.cos(theta), np.sin(theta), np.ones_like(theta)], axis=1)
    strip = np.array(
        logged[f"/world/replay/paths/{esc('racket head')}"].static["LineStrips3D:strips"][0]
    )
    np.testing.assert_allclose(strip, tip, atol=1e-6)
    now = logged[f"/world/replay/paths/{esc('racket head')}/now"]
    np.testing.assert_array_equal(now.times["Points3D:positions"], ns(scene.t))
    np.testing.assert_allclose(
        np.array(now.rows["Points3D:positions"]).reshape(-1, 3), tip, atol=1e-6
    )
    ball_path = np.array(logged["/world/replay/paths/ball"].static["LineStrips3D:strips"][0])
    np.testing.assert_allclose(ball_path, scene.qpos[:, 1:4], rtol=1e-7)
    contact = logged["/world/replay/contact"]
    np.testing.assert_array_equal(contact.times["Points3D:positions"], ns([0.5]))
    np.testing.assert_allclose(contact.rows["Points3D:positions"][0], [[0.5, 0.1, 1.2]], rtol=1e-7)


def test_two_scenes_side_by_side(tmp_path):
    a, _ = make_scene(6)
    b, _ = make_scene(9)
    b.label, b.offset = "ball 2", np.array([0.0, 3.0, 0.0])
    logged = read_rrd(write_recording(tmp_path / "two.rrd", scene=[a, b]))
    root_b = f"/world/{esc('ball 2')}"
    np.testing.assert_allclose(logged[root_b].static["Transform3D:translation"], [[0, 3, 0]])
    assert "Transform3D:translation" not in logged["/world/replay"].static
    assert len(logged[f"{root_b}/bodies/arm"].times["Transform3D:translation"]) == 9
    assert len(logged["/world/replay/bodies/arm"].times["Transform3D:translation"]) == 6
    with pytest.raises(ValueError, match="replay labels must be distinct"):
        write_recording(tmp_path / "x.rrd", scene=[a, a])
    with pytest.raises(ValueError, match=r"offset: expected shape \(3,\)"):
        SceneReplay(model=a.model, t=a.t, qpos=a.qpos, offset=[1.0, 2.0])


def test_scene_pure_helpers():
    model = mujoco.MjModel.from_xml_string(MJCF)
    # a unit right triangle in the xy plane has normal +z at every vertex
    n = mesh_vertex_normals(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0.0]]), np.array([[0, 1, 2]]))
    np.testing.assert_allclose(n, [[0, 0, 1]] * 3)
    verts, faces = hfield_mesh(model, 0)
    assert verts.shape == (12, 3) and faces.shape == (2 * 2 * 3, 3)
    np.testing.assert_allclose([verts[:, 0].min(), verts[:, 0].max()], [-0.5, 0.5])
    np.testing.assert_allclose([verts[:, 1].min(), verts[:, 1].max()], [-0.4, 0.4])
    assert faces.max() == 11
    for g in range(model.ngeom):
        assert geom_shape(model, g) is not None
    with pytest.raises(ValueError, match=r"qpos: expected shape \(3, 8\)"):
        SceneReplay(model=model, t=[0, 1, 2], qpos=np.zeros((3, 7)))
    with pytest.raises(
        ValueError, match=r"site_paths\['x'\]: 'nope' is not a site of the model \(valid: "
    ):
        SceneReplay(model=model, t=[0], qpos=np.zeros((1, 8)), site_paths={"x": "nope"})
    with pytest.raises(ValueError, match="strictly increasing"):
        SceneReplay(model=model, t=[0, 0], qpos=np.zeros((2, 8)))


# --------------------------------------------------------------------------- viewer
def test_blueprint_view_budget_with_30_joints(tmp_path):
    names = tuple(f"joint {i}" for i in range(30))
    traj = make_trajectory(np.linspace(0, 1, 11), joints=names)
    traj.y[:, 7] *= 50.0  # the joint that moves most gets views of its own
    scene, _ = make_scene(5)
    out = write_recording(tmp_path / "b.rrd", scene=scene, primitive=FakePrimitive(names),
                          rollouts={"reproduction": traj})  # fmt: skip
    reader = RrdReader(out)
    views = {}
    for chunk in reader.stream(store=reader.blueprints()[0]):
        rb = chunk.to_record_batch()
        if "ViewBlueprint:display_name" in rb.schema.names:
            views[chunk.entity_path] = rb.column("ViewBlueprint:display_name").to_pylist()[0][0]
    assert 20 <= len(views) <= 55, len(views)
    titles = set(views.values())
    assert {"joint 7", "joint 7 velocity", "f joint 7", "joint 7 activation"} <= titles
    assert {"all joints", "all joints, velocity", "f, all joints", "scene", "s"} <= titles
    # every joint is still recorded
    logged = read_rrd(out)
    assert all(f"/joints/{esc(n)}/reproduction" in logged for n in names)
    assert all(f"/lwppr/{esc(n)}/activation" in logged for n in names)


def _vulkan_present() -> bool:
    return any(
        Path(d).is_dir() and any(Path(d).glob("*.json"))
        for d in ("/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d")
    )


@pytest.mark.skipif(not _vulkan_present(), reason="no Vulkan ICD (mesa-vulkan-drivers absent)")
def test_headless_viewer_screenshot_shows_the_scene(tmp_path):
    from PIL import Image  # pillow is a dependency of rerun-sdk

    scene, _ = make_scene(20)
    prim = FakePrimitive()
    rrd = write_recording(tmp_path / "shot.rrd", scene=scene, primitive=prim,
                          rollouts={"goal+0.2": make_trajectory(scene.t)})  # fmt: skip
    png = tmp_path / "out.png"
    # The viewer driven over gRPC (dmp_lwppr.viz.screenshot): ``open`` waits for the file
    # to load, so the shot never races the loading ("rerun FILE --screenshot-to" shoots
    # after a few frames and, on a busy machine, showed a "failed to load" box). In its
    # own process, on a free port, outside the source tree (whose dmp_lwppr/ would shadow
    # the installed package).
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    env = {**os.environ, "XDG_RUNTIME_DIR": str(tmp_path)}
    res = subprocess.run(
        [sys.executable, "-m", "dmp_lwppr.viz.screenshot", str(rrd), str(png),
         "--port", str(port), "--settle", "1"],
        env=env, cwd=tmp_path, capture_output=True, text=True, timeout=120,
        stdin=subprocess.DEVNULL,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    img = np.asarray(Image.open(png).convert("RGB"), dtype=float)
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    red = (r > 120) & (g < 0.5 * r) & (b < 0.5 * r)  # the lit faces of the red box
    error_box = (r > 50) & (r < 80) & (g < 30) & (b > 20) & (b < 50)
    assert img.shape[0] >= 480 and img.shape[1] >= 640
    assert img.var() > 100.0, "screenshot is blank"
    assert error_box.sum() < 1000, "the viewer could not load the recording"
    assert red.sum() > 5000, f"the red box is not drawn ({red.sum()} red pixels)"


def test_rerun_executable_is_the_sdk_viewer():
    res = subprocess.run([rerun_executable(), "--version"], capture_output=True, timeout=30)
    assert res.returncode == 0 and rr.__version__ in res.stdout.decode(), res.stdout


# --------------------------------------------------------------------------- real parts
@pytest.fixture(scope="module")
def fitted():
    """A real Demonstration and the Primitive fitted to it (two joints)."""
    from dmp_lwppr.primitive.dmp import Primitive
    from dmp_lwppr.recording.demonstration import Demonstration

    t = 0.5 + np.linspace(0.0, 1.0, 201)
    tau = (t - t[0]) / (t[-1] - t[0])
    Y = np.stack([0.8 * (10 * tau**3 - 15 * tau**4 + 6 * tau**5), 0.3 * np.sin(np.pi * tau)], 1)
    demo = Demonstration(t, Y, joint_names=["r_shoulder", "r elbow"], name="swing")
    return demo, Primitive.fit(demo.t, demo.positions, joint_names=list(demo.joint_names))


def test_real_primitive_recording(tmp_path, fitted):
    demo, prim = fitted
    goal = prim.rollout(goal=prim.goal + 0.2)
    logged = read_rrd(
        write_recording(
            tmp_path / "p.rrd", demonstration=demo, primitive=prim, rollouts={"goal+0.2": goal}
        )  # fmt: skip
    )
    repro = prim.rollout()
    targets = prim.learning_targets(demo.t, demo.positions)
    for j, name in enumerate(prim.joint_names):
        jp = esc(name)
        np.testing.assert_array_equal(
            scalars(logged, f"/joints/{jp}/reproduction")[1], repro.y[:, j]
        )
        np.testing.assert_array_equal(
            scalars(logged, f"/joints/{jp}/{esc('goal+0.2')}")[1], goal.y[:, j]
        )
        np.testing.assert_array_equal(
            scalars(logged, f"/canonical/x/{jp}")[1], repro.states["x"][:, j]
        )
        tt, ft = scalars(logged, f"/canonical/f/{jp}/target")
        np.testing.assert_array_equal(tt, ns(targets["t"] - demo.t[0]))
        np.testing.assert_array_equal(ft, targets["f_target"][:, j])
        lm = prim.regressors[j].local_models()
        order = np.argsort(lm.centers[:, 0])
        bars = logged[f"/lwppr/{jp}/centers"].static["BarChart:values"][0]["buffer"]
        np.testing.assert_array_equal(bars, lm.centers[order, 0])
        w = np.array(logged[f"/lwppr/{jp}/activation"].rows["Scalars:scalars"])
        c, d = lm.centers[order, 0], lm.D[order, 0, 0]
        s = prim.forcing_table.kernel_input(repro.states["s"])[:, j]  # the RFs' input
        np.testing.assert_allclose(
            w, np.exp(-0.5 * d * (s[:, None] - c) ** 2), rtol=1e-12, atol=1e-300
        )
    np.testing.assert_array_equal(scalars(logged, "/canonical/s")[1], repro.states["s"][:, 0])


def test_view_file_demonstration_and_primitive(tmp_path, fitted):
    demo, prim = fitted
    demo.save(tmp_path / "demo.h5")
    prim.save(tmp_path / "prim.h5")
    logged = read_rrd(view_file(tmp_path / "demo.h5", tmp_path / "demo view.rrd"))
    np.testing.assert_array_equal(scalars(logged, f"/joints/{esc('r elbow')}/demonstration")[1],
                                  demo.positions[:, 1])  # fmt: skip
    logged = read_rrd(view_file(tmp_path / "prim.h5"))
    loaded = type(prim).load(tmp_path / "prim.h5")
    np.testing.assert_array_equal(scalars(logged, "/joints/r_shoulder/reproduction")[1],
                                  loaded.rollout().y[:, 0])  # fmt: skip
    assert "/lwppr/r_shoulder/activation" in logged


def test_scene_from_sim_result_on_the_humanoid(tmp_path):
    from types import SimpleNamespace

    from dmp_lwppr.sim.humanoid import load_humanoid

    model = load_humanoid()
    n = 25
    t = np.arange(n) * 0.01
    qpos = np.repeat(model.qpos0[None, :], n, axis=0)
    racket, ball = np.random.default_rng(0).normal(size=(2, n, 3))
    contact = SimpleNamespace(time=0.1, point=np.array([1.0, 2.0, 3.0]))
    result = SimpleNamespace(t=t, qpos=qpos, racket_pos=racket, ball_pos=ball, contact=contact)
    scene = SceneReplay.from_sim(result, model, label="sim")
    logged = read_rrd(write_recording(tmp_path / "h.rrd", scene=scene))
    np.testing.assert_allclose(
        logged["/world/sim/paths/racket"].static["LineStrips3D:strips"][0], racket, rtol=1e-6
    )
    np.testing.assert_allclose(
        np.array(logged["/world/sim/paths/ball/now"].rows["Points3D:positions"]).reshape(-1, 3),
        ball,
        rtol=1e-6,
    )
    assert logged["/world/sim/contact"].times["Points3D:positions"].tolist() == [100_000_000]
    n_geoms = sum(
        1
        for p, e in logged.items()
        if p.startswith("/world/sim/bodies/")
        and any(
            c.split(":")[0] in ("Boxes3D", "Capsules3D", "Ellipsoids3D", "Cylinders3D", "Mesh3D")
            for c in e.static
        )
    )
    assert n_geoms == model.ngeom
    # every moving body has one pose per frame, equal to mj_kinematics at qpos0
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    for b in range(1, model.nbody):
        name = esc(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b))
        rows = np.array(
            logged[f"/world/sim/bodies/{name}"].rows["Transform3D:translation"]
        ).reshape(-1, 3)
        assert rows.shape == (n, 3)
        np.testing.assert_allclose(rows, np.tile(data.xpos[b], (n, 1)), atol=1e-6)


def test_primitive_without_trusted_fields_logs_no_fields(tmp_path):
    prim = FakePrimitive()
    prim.regressors[1] = FakeRegressor([], [], [])
    logged = read_rrd(write_recording(tmp_path / "k0.rrd", primitive=prim))
    assert f"/lwppr/{esc(JOINTS[0])}/activation" in logged
    assert not any(p.startswith(f"/lwppr/{esc(JOINTS[1])}") for p in logged)
    assert f"/joints/{esc(JOINTS[1])}/reproduction" in logged
