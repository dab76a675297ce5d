"""Benchmark: time to write a rerun recording of a 30-joint, 5 s rollout at 500 Hz + scene.

Recorded: the rollout (positions, velocities, canonical states ``s, r, v, x, f``) under the
label ``reproduction`` and the 3-D scene (``data/humanoid.xml`` if it exists, else the
small all-geom-types model of the tests) replayed along a 500 Hz ``qpos`` series, with
one traced site and one traced body. When ``dmp_lwppr.primitive.dmp`` is available a
primitive is fitted (untimed) to the same 30-joint movement and its receptive fields and
activations are recorded too. Target: <= 2 s. Run as
``OMP_NUM_THREADS=1 python benchmarks/viz.py``; the last line is one JSON object.
"""

from __future__ import annotations

import importlib.resources
import json
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np
from dmp_lwppr.viz import SceneReplay, write_recording

from dmp_lwppr.primitive.trajectory import Trajectory

N_JOINTS, DURATION, RATE = 30, 5.0, 500.0
REPEATS = 5

FALLBACK_MJCF = """
<mujoco>
  <asset><mesh name="tet" vertex="0 0 0  0.1 0 0  0 0.1 0  0 0 0.1"/></asset>
  <worldbody>
    <geom type="plane" size="2 2 0.1"/>
    <body name="arm" pos="0 0 1">
      <joint type="hinge" axis="0 0 1"/>
      <geom type="box" size="0.1 0.2 0.3" pos="0.5 0 0"/>
      <geom type="capsule" size="0.05 0.2"/>
      <geom type="cylinder" size="0.04 0.1" pos="0 -0.5 0"/>
      <geom type="ellipsoid" size="0.1 0.05 0.02" pos="-0.5 0 0"/>
      <geom type="mesh" mesh="tet" pos="0 0 0.4"/>
      <site name="tip" pos="1 0 0"/>
    </body>
    <body name="ball" pos="0 0 2"><freejoint/><geom type="sphere" size="0.03"/></body>
  </worldbody>
</mujoco>
"""


def movement(t: np.ndarray) -> np.ndarray:
    """A smooth 30-joint movement (M, 30), rad: minimum-jerk blends with a bump."""
    tau = t / t[-1]
    mj = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    amp = np.linspace(0.2, 1.2, N_JOINTS)
    bump = np.sin(np.pi * tau)[:, None] * np.linspace(-0.3, 0.3, N_JOINTS)
    return mj[:, None] * amp + bump


def rollout(t: np.ndarray) -> Trajectory:
    y = movement(t)
    yd = np.gradient(y, t, axis=0)
    ydd = np.gradient(yd, t, axis=0)
    s = np.repeat(np.exp(-4 * t / t[-1])[:, None], N_JOINTS, axis=1)
    states = {"s": s, "r": y, "v": yd, "x": y, "z": yd, "f": ydd * 0.01}
    return Trajectory(
        t=t,
        y=y,
        yd=yd,
        ydd=ydd,
        joint_names=tuple(f"j{i}" for i in range(N_JOINTS)),
        states=states,
        tau=float(t[-1]),
    )


def scene_model() -> tuple[mujoco.MjModel, str]:
    path = Path(str(importlib.resources.files("dmp_lwppr.data") / "humanoid.xml"))
    if path.is_file():
        return mujoco.MjModel.from_xml_path(str(path)), "humanoid"
    return mujoco.MjModel.from_xml_string(FALLBACK_MJCF), "test model"


def scene_replay(model: mujoco.MjModel, t: np.ndarray) -> SceneReplay:
    """Every hinge/slide joint swings; free joints drift; traces the first site / body."""
    qpos = np.repeat(model.qpos0[None, :], len(t), axis=0)
    for j in range(model.njnt):
        adr = int(model.jnt_qposadr[j])
        if model.jnt_type[j] in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
            qpos[:, adr] += 0.3 * np.sin(2 * np.pi * t / t[-1] + j)
        elif model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
            qpos[:, adr : adr + 3] += np.outer(t / t[-1], [0.5, 0.0, 0.2])
    sites = {"site": mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, 0)} if model.nsite else {}
    bodies = {"body": mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, model.nbody - 1)}
    return SceneReplay(
        model=model,
        t=t,
        qpos=qpos,
        site_paths=sites,
        body_paths=bodies,
        contact_point=np.zeros(3),
        contact_time=float(t[len(t) // 2]),
    )


def main() -> None:
    t = np.arange(int(DURATION * RATE) + 1) / RATE
    traj = rollout(t)
    model, model_name = scene_model()
    scene = scene_replay(model, t)
    primitive = None
    try:
        from dmp_lwppr.primitive.dmp import Primitive
    except ImportError:
        Primitive = None
    if Primitive is not None:
        primitive = Primitive.fit(t, traj.y, joint_names=traj.joint_names)
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(REPEATS):
            t0 = time.perf_counter()
            out = write_recording(
                Path(tmp) / f"bench{i}.rrd",
                primitive=primitive,
                rollouts={"reproduction": traj},
                scene=scene,
            )
            times.append(time.perf_counter() - t0)
        size = out.stat().st_size
    best = min(times)
    print(
        f"scene: {model_name} ({model.nbody} bodies, {model.ngeom} geoms); "
        f"primitive: {'yes' if primitive is not None else 'no (dmp_lwppr.primitive.dmp missing)'}"
    )
    print(f"write times (s): {', '.join(f'{x:.3f}' for x in times)}; file {size / 1e6:.1f} MB")
    print(
        json.dumps(
            {
                "write_s_30x5s_500hz_scene": round(best, 4),
                "median_s": round(float(np.median(times)), 4),
                "with_primitive": primitive is not None,
                "scene_model": model_name,
            }
        )
    )


if __name__ == "__main__":
    main()
