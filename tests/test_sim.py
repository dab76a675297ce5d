"""The MuJoCo humanoid scene, tracking, ball, teacher and goal-from-task planner."""

from __future__ import annotations

import struct

import mujoco
import numpy as np
import pytest
from scipy.interpolate import make_interp_spline

from dmp_lwppr.primitive.trajectory import Trajectory
from dmp_lwppr.sim import control
from dmp_lwppr.sim import humanoid as sim
from dmp_lwppr.sim import model as sim_model
from dmp_lwppr.tennis import planner as tennis
from dmp_lwppr.tennis import teacher

EXPECTED_JOINTS = (
    "torso_flex torso_bend torso_rot neck_flex neck_bend neck_rot "
    "r_shoulder_flex r_shoulder_abd r_shoulder_rot r_elbow r_forearm_rot r_wrist_flex "
    "r_wrist_dev l_shoulder_flex l_shoulder_abd l_shoulder_rot l_elbow l_forearm_rot "
    "l_wrist_flex l_wrist_dev r_hip_flex r_hip_abd r_hip_rot r_knee r_ankle_flex r_ankle_inv "
    "l_hip_flex l_hip_abd l_hip_rot l_knee l_ankle_flex l_ankle_inv"
).split()


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return sim.load_humanoid()


@pytest.fixture(scope="module")
def demo(model):
    return teacher.forehand_demonstration(seed=0, rate_hz=250, model=model)


class ScaledDemo:
    """Closed-form primitive stand-in (docs/formulation.md 3, spatial invariance).

    ``y_g(t) = y0 + (g - y0) / (g_d - y0) (y_d(t) - y0)`` for joints that move to a new
    goal, and a shift by ``g - g_d`` for joints with ``g_d == y0``; time scaled by speed.
    """

    def __init__(self, demo) -> None:
        self.joint_names = demo.joint_names
        self.t = demo.t - demo.t[0]
        self.y0 = demo.positions[0].copy()
        self.goal = demo.positions[-1].copy()
        self.spline = make_interp_spline(self.t, demo.positions, k=5)

    def rollout(self, goal=None, start=None, speed=1.0, duration=None, dt=None) -> Trajectory:
        g = self.goal if goal is None else np.asarray(goal, dtype=float)
        amp = self.goal - self.y0
        prop = np.abs(amp) > 1e-3
        scale = np.where(prop, (g - self.y0) / np.where(prop, amp, 1.0), 1.0)
        shift = np.where(prop, 0.0, g - self.goal)
        y = self.spline(self.t)
        return Trajectory(
            t=self.t / speed, y=self.y0 + scale * (y - self.y0) + shift,
            yd=scale * self.spline(self.t, 1) * speed,
            ydd=scale * self.spline(self.t, 2) * speed**2,
            joint_names=self.joint_names, goal=g, start=self.y0, speed=speed,
        )  # fmt: skip


def demo_trajectory(demo) -> Trajectory:
    spline = make_interp_spline(demo.t, demo.positions, k=5)
    return Trajectory(t=demo.t, y=demo.positions, yd=demo.velocities,
                      ydd=spline(demo.t, 2), joint_names=demo.joint_names)  # fmt: skip


def contact_point(demo) -> np.ndarray:
    return np.array([demo.metadata[k] for k in ("contact_x", "contact_y", "contact_z")])


# -- the model ---------------------------------------------------------------------------


def test_model_joints_actuators_and_ranges(model):
    assert sim_model.joint_names(model) == tuple(EXPECTED_JOINTS)
    assert sim.arm_joint_names() == tuple(EXPECTED_JOINTS[6:13])
    assert model.nu == 32 and model.opt.timestep <= 0.001
    # one torque motor per joint, in joint order, with a finite torque range
    assert [model.actuator(i).trnid[0] for i in range(model.nu)] == [
        model.joint(n).id for n in EXPECTED_JOINTS
    ]
    assert np.all(model.actuator_ctrlrange[:, 1] >= 15) and np.all(model.actuator_ctrllimited)
    deg = np.degrees(sim_model.joint_ranges(model, ["r_elbow", "r_shoulder_flex", "r_knee"]))
    np.testing.assert_allclose(deg, [[0, 150], [-60, 180], [0, 140]])
    # the racket site, the string geom and a 57 g, 33 mm ball
    assert model.site(sim.RACKET_SITE).id >= 0
    assert model.geom(sim.STRINGS_GEOM).conaffinity == 2
    assert model.body("ball").mass[0] == pytest.approx(0.057)
    assert model.geom("ball").size[0] == pytest.approx(0.033)


def test_only_ball_court_ball_net_and_ball_strings_can_collide(model):
    ct, ca = model.geom_contype, model.geom_conaffinity
    pairs = {
        tuple(sorted((model.geom(i).name, model.geom(j).name)))
        for i in range(model.ngeom)
        for j in range(i + 1, model.ngeom)
        if (ct[i] & ca[j]) or (ct[j] & ca[i])
    }
    nets = {("ball", f"net_{i}") for i in range(8)}
    assert pairs == {("ball", "court"), ("ball", sim.STRINGS_GEOM)} | nets
    assert model.npair == 0 and model.nexclude == 0


def test_segment_masses_are_human(model):
    body = lambda n: float(model.body(n).mass[0])  # noqa: E731
    total = sum(float(model.body_mass[i]) for i in range(model.nbody)
                if model.body(i).name not in ("world", "ball", "racket"))  # fmt: skip
    assert 60.0 <= total <= 85.0
    # Winter's segment mass fractions, +-30 %
    for name, frac in [("head", 0.081), ("r_upper_arm", 0.028), ("r_forearm", 0.016),
                       ("r_hand", 0.006), ("r_thigh", 0.100), ("l_shank", 0.0465),
                       ("l_foot", 0.0145)]:  # fmt: skip
        assert 0.7 * frac <= body(name) / total <= 1.3 * frac, name
    assert 0.25 <= body("racket") <= 0.35
    assert np.all(model.body_inertia[1:] > 0)


def test_ball_restitution_off_the_court_measured_by_a_drop(model):
    d = mujoco.MjData(model)
    j = model.joint("ball")
    a, v = j.qposadr[0], j.dofadr[0]
    d.qpos[a : a + 3] = (3.0, 0.0, 2.54)
    z, vz = [], []
    for _ in range(2000):
        mujoco.mj_step(model, d)
        z.append(d.qpos[a + 2])
        vz.append(d.qvel[v + 2])
    z, vz = np.array(z), np.array(vz)
    touching = z < sim.BALL_RADIUS
    first = np.argmax(touching)
    last = first + np.argmax(~touching[first:])
    e = -vz[last] / vz[first - 1]
    assert 0.70 <= e <= 0.80  # ITF: 0.73..0.76 on a hard court
    # the apex of the bounce (ball bottom) is in the ITF's 1.35..1.47 m window (+-5 cm)
    assert 1.30 <= z[last:].max() - sim.BALL_RADIUS <= 1.52


# -- ball launch -------------------------------------------------------------------------


def test_launch_ball_closed_form_and_in_the_simulator(model):
    target = np.array([0.5, -0.7, 1.0])
    origin = np.array([8.0, -1.0, 1.2])
    b = sim.launch_ball(target, 0.8, origin=origin, flight_time=0.9, timestep=0.001)
    # the ball left origin at t = -0.1 with v0; closed form p(t) = o + v0 T + g T^2 / 2
    v0 = b.velocity(-0.1)
    np.testing.assert_allclose(b.position(-0.1), origin, atol=1e-12)
    np.testing.assert_allclose(origin + v0 * 0.9 + 0.5 * sim.GRAVITY * 0.81, target, atol=1e-12)
    np.testing.assert_allclose(b.position(0.8), target, atol=1e-12)
    # MuJoCo's integrator puts the ball at the target at the arrival step
    d = mujoco.MjData(model)
    j = model.joint("ball")
    a, v = j.qposadr[0], j.dofadr[0]
    d.qpos[a : a + 3] = b.pos
    d.qpos[a + 3 : a + 7] = (1, 0, 0, 0)
    d.qvel[v : v + 3] = b.sim_velocity()
    for _ in range(800):
        mujoco.mj_step(model, d)
    np.testing.assert_allclose(d.qpos[a : a + 3], target, atol=1e-9)


def test_launch_ball_bad_input():
    with pytest.raises(ValueError, match="target"):
        sim.launch_ball([1.0, 2.0], 0.5)
    with pytest.raises(ValueError, match="arrival_time"):
        sim.launch_ball([1.0, 0.0, 1.0], -1.0)
    with pytest.raises(ValueError, match="below the court"):
        sim.launch_ball([1.0, 0.0, 0.1], 3.0, origin=[8, 0, 0.1], flight_time=1.0)


# -- tracking ----------------------------------------------------------------------------


def test_tracking_controller_follows_a_smooth_fast_trajectory(model):
    names = sim.TORSO_JOINTS + sim.ARM_JOINTS
    t = np.linspace(0.0, 1.0, 251)
    w = 2 * np.pi
    amp = np.radians([10, 5, 40, 60, 40, 30, 40, 30, 10, 10])
    off = np.radians([5, 0, 0, 30, 30, 0, 40, 0, 0, 0])
    env = 0.5 * (1 - np.cos(w * t))[:, None]
    spline = make_interp_spline(t, off + amp * np.sin(w * t)[:, None] * env, k=5)
    traj = Trajectory(t=t, y=spline(t), yd=spline(t, 1), ydd=spline(t, 2), joint_names=names)
    res = sim.run_trajectory(traj, model=model, extra_time=0.05)
    assert res.tracking_rms < 0.002
    assert np.abs(res.tracking_error).max() < 0.01
    assert res.contact is None and res.saturated == 0.0
    np.testing.assert_allclose(res.q_des[0], traj.y[0], atol=1e-12)
    # the feedforward is what makes it work: PD alone is an order of magnitude worse
    pd_only = sim.run_trajectory(traj, model=model, extra_time=0.05, feedforward=False)
    assert pd_only.tracking_rms > 10 * res.tracking_rms


def test_inverse_dynamics_reproduces_the_forward_acceleration(model):
    d = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    names = sim_model.joint_names(model)
    d.qpos[:] = sim_model.named_to_qpos(model, rng.uniform(-0.3, 0.3, len(names)), names)
    d.qvel[:32] = rng.normal(0, 1, 32)
    d.ctrl[:] = rng.uniform(-5, 5, model.nu)
    m = control.unconstrained(model)
    dd = mujoco.MjData(m)
    dd.qpos[:], dd.qvel[:], dd.ctrl[:] = d.qpos, d.qvel, d.ctrl
    mujoco.mj_forward(m, dd)
    tau = sim.inverse_dynamics(model, dd.qpos, dd.qvel, dd.qacc)[0]
    np.testing.assert_allclose(tau[:32], dd.ctrl, atol=1e-8)


def test_named_qpos_round_trip_and_errors(model):
    q = sim_model.named_to_qpos(model, {"r_elbow": 1.0, "torso_rot": -0.5})
    assert q.shape == (model.nq,)
    np.testing.assert_allclose(
        sim_model.qpos_to_named(model, q, ["torso_rot", "r_elbow"]), [-0.5, 1]
    )
    with pytest.raises(ValueError, match="r_knuckle"):
        sim_model.joint_qpos_indices(model, ["r_elbow", "r_knuckle"])
    with pytest.raises(ValueError, match="ball"):
        sim_model.joint_qpos_indices(model, ["ball"])  # the free joint is not a named joint angle


# -- the teacher -------------------------------------------------------------------------


def test_teacher_demo_reaches_the_contact_point_it_reports(model, demo):
    assert demo.joint_names == tuple(EXPECTED_JOINTS)
    assert demo.source == "synthetic teacher"
    assert 0.8 <= demo.duration <= 1.2 and demo.rate_hz == pytest.approx(250)
    t_c = demo.metadata["contact_time"]
    k = int(np.argmin(np.abs(demo.t - t_c)))
    assert demo.t[k] == pytest.approx(t_c, abs=1e-12)
    qpos = sim_model.named_to_qpos(model, demo.positions[k], demo.joint_names)
    np.testing.assert_allclose(sim.site_position(model, qpos), contact_point(demo), atol=1e-9)
    # string bed faces the net at contact, racket moving fast
    d = mujoco.MjData(model)
    d.qpos[:] = qpos
    mujoco.mj_kinematics(model, d)
    normal = d.site_xmat[model.site(sim.RACKET_SITE).id].reshape(3, 3)[:, 1]
    assert normal[0] > 0.99
    # a club player's racket speed (at least 20 m/s), rising low to high
    assert demo.metadata["contact_speed"] > 20.0
    # inside the joint ranges; some joints still, several return to their start
    rng = sim_model.joint_ranges(model, demo.joint_names)
    assert np.all(demo.positions >= rng[:, 0]) and np.all(demo.positions <= rng[:, 1])
    moved = np.ptp(demo.positions, axis=0) > np.radians(5)
    same_end = np.abs(demo.positions[-1] - demo.positions[0]) < np.radians(5)
    assert np.sum(np.ptp(demo.positions, axis=0) == 0) >= 5
    assert np.sum(moved & same_end) >= 3
    # starts and ends at rest; velocities consistent with positions
    assert np.abs(demo.velocities[[0, -1]]).max() < 1e-9
    fd = np.gradient(demo.positions, demo.t, axis=0)
    assert np.abs(fd[2:-2] - demo.velocities[2:-2]).max() < 0.05 * np.abs(demo.velocities).max()


def test_teacher_variability_is_seeded_and_small(model, demo):
    again = teacher.forehand_demonstration(seed=0, rate_hz=250, model=model)
    np.testing.assert_array_equal(again.positions, demo.positions)
    other = teacher.forehand_demonstration(seed=1, rate_hz=250, model=model)
    diff = np.linalg.norm(contact_point(other) - contact_point(demo))
    assert 1e-4 < diff < 0.1
    nominal = teacher.forehand_demonstration(seed=5, variability=0.0, model=model)
    np.testing.assert_allclose(contact_point(nominal), [0.20, -0.90, 1.00], atol=2e-3)
    with pytest.raises(ValueError, match="rate_hz"):
        teacher.forehand_demonstration(rate_hz=10)


def test_teacher_swing_hits_a_ball_in_simulation(model, demo):
    traj = demo_trajectory(demo)
    t_c = demo.metadata["contact_time"]
    ball = sim.launch_ball(contact_point(demo), t_c, timestep=model.opt.timestep)
    res = sim.run_trajectory(traj, ball=ball, model=model)
    assert res.tracking_rms < 0.02
    assert res.contact is not None and res.contact.geom == sim.STRINGS_GEOM
    assert abs(res.contact.time - t_c) < 0.01
    assert res.contact.ball_velocity_after[0] > 5.0  # returned towards the net
    assert res.ball_distance_at(t_c) < 0.03


# -- goal from the task ------------------------------------------------------------------


@pytest.mark.parametrize("offset", [(0.0, 0.25, -0.15), (0.03, -0.2, 0.15), (-0.04, 0.1, 0.1)])
def test_goal_solver_puts_the_racket_on_the_target(model, demo, offset):
    prim = ScaledDemo(demo)
    target = contact_point(demo) + offset
    plan = tennis.plan_forehand(prim, target, contact_time=demo.metadata["contact_time"],
                                model=model)  # fmt: skip
    # independent FK check on the rollout at the planned goal, at the contact sample
    traj = prim.rollout(goal=plan.goal)
    k = int(np.argmin(np.abs(traj.t - plan.contact_time)))
    qpos = sim_model.named_to_qpos(model, traj.y[k], traj.joint_names)
    assert np.linalg.norm(sim.site_position(model, qpos) - target) < 0.01
    assert plan.miss < 0.01
    rng = sim_model.joint_ranges(model, traj.joint_names)
    assert np.all(traj.y >= rng[:, 0] - 1e-9) and np.all(traj.y <= rng[:, 1] + 1e-9)
    # only the selected goals changed
    others = [i for i, n in enumerate(prim.joint_names) if n not in tennis.GOAL_JOINTS]
    np.testing.assert_array_equal(plan.goal[others], prim.goal[others])
    np.testing.assert_allclose(plan.launch.position(plan.contact_time), target, atol=1e-12)


def test_goal_solver_with_the_fitted_primitive(model, demo):
    primitive = pytest.importorskip("dmp_lwppr.primitive.dmp")
    prim = primitive.Primitive.fit(demo.t, demo.positions, joint_names=demo.joint_names)
    # goal-only planning: the fast swing fills most of the trunk's range, so the goals
    # alone reach less than before (dmp_lwppr.tennis.aim also shifts the start)
    target = contact_point(demo) + (0.05, -0.12, 0.3)
    plan = tennis.plan_forehand(prim, target, contact_time=demo.metadata["contact_time"],
                                model=model)  # fmt: skip
    q = tennis.state_at(plan.trajectory, plan.contact_time)
    qpos = sim_model.named_to_qpos(model, q, prim.joint_names)
    assert np.linalg.norm(sim.site_position(model, qpos) - target) < 0.01


def test_goal_solver_bad_input(model, demo):
    prim = ScaledDemo(demo)
    t_c = demo.metadata["contact_time"]
    with pytest.raises(ValueError, match="out of reach: .* within [0-9.]+ m"):
        tennis.plan_forehand(prim, contact_point(demo) + (0, -1.5, 0), contact_time=t_c,
                             model=model)  # fmt: skip
    with pytest.warns(UserWarning, match="out of reach"):
        tennis.plan_forehand(prim, contact_point(demo) + (0, -1.5, 0), contact_time=t_c,
                             model=model, on_unreachable="warn")  # fmt: skip
    with pytest.raises(ValueError, match="not joints of the primitive: r_hip_spin"):
        tennis.plan_forehand(prim, contact_point(demo), contact_time=t_c, model=model,
                             joints=("r_elbow", "r_hip_spin"))  # fmt: skip
    with pytest.raises(ValueError, match="contact_time"):
        tennis.plan_forehand(prim, contact_point(demo), contact_time=5.0, model=model)

    class Renamed(ScaledDemo):
        pass

    alien = Renamed(demo)
    alien.joint_names = ("shoulder_x",) + tuple(demo.joint_names[1:])
    with pytest.raises(ValueError, match="not in the humanoid model: shoulder_x"):
        tennis.plan_forehand(alien, contact_point(demo), contact_time=t_c, model=model)
    with pytest.raises(ValueError, match=r"r_elbow = 170.0 deg \(range 0..150\)"):
        tennis.check_goal(model, ["r_elbow"], np.radians([170.0]))


# -- frames ------------------------------------------------------------------------------


def _png_size(path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    w, h = struct.unpack(">II", data[16:24])
    return w, h


def test_write_png_round_trip(tmp_path):
    from PIL import Image

    img = (np.arange(5 * 7 * 3) % 251).astype(np.uint8).reshape(5, 7, 3)
    p = sim.write_png(tmp_path / "a.png", img)
    assert _png_size(p) == (7, 5)
    np.testing.assert_array_equal(np.asarray(Image.open(p).convert("RGB")), img)
    assert [f.name for f in tmp_path.iterdir()] == ["a.png"]  # no temporary left behind
    with pytest.raises(ValueError, match="shape"):
        sim.write_png(tmp_path / "b.png", img[..., 0])
    assert not (tmp_path / "b.png").exists()


def test_render_frames_and_filmstrip(tmp_path, model, demo):
    traj = demo_trajectory(demo)
    try:
        paths = sim.render_frames(traj, tmp_path / "f", fps=4, width=64, height=48, n_poses=3,
                                  model=model)  # fmt: skip
    except mujoco.FatalError as exc:  # pragma: no cover - no GL on this machine
        pytest.skip(f"no OpenGL context: {exc}")
    assert paths[-1].name == "filmstrip.png" and _png_size(paths[-1]) == (3 * 64, 48)
    assert len(paths) == 1 + len(np.arange(0, demo.duration + 1e-9, 0.25))
    assert all(_png_size(p) == (64, 48) for p in paths[:-1])
    with pytest.raises(ValueError, match="camera"):
        sim.render_frames(traj, tmp_path / "g", camera="nope", model=model)


def test_goal_solver_base_goal_and_simulated_hit(model, demo):
    prim = ScaledDemo(demo)
    t_c = demo.metadata["contact_time"]
    with pytest.raises(ValueError, match=r"r_elbow = 160.0 deg"):
        tennis.plan_forehand(prim, contact_point(demo), contact_time=t_c, model=model,
                             base_goal={"r_elbow": np.radians(160.0)})  # fmt: skip
    with pytest.raises(ValueError, match="base_goal: expected shape"):
        tennis.plan_forehand(prim, contact_point(demo), contact_time=t_c, model=model,
                             base_goal=np.zeros(3))  # fmt: skip
    # a different base goal for a joint the solver leaves alone is kept; ball hit in sim
    wrist = prim.joint_names.index("l_wrist_flex")
    plan = tennis.plan_forehand(prim, contact_point(demo) + (0, -0.2, 0.1), contact_time=t_c,
                                model=model, base_goal={"l_wrist_flex": 0.3})  # fmt: skip
    assert plan.goal[wrist] == pytest.approx(0.3)
    res = sim.run_trajectory(plan.trajectory, ball=plan.launch, model=model)
    # position only: the face is not aimed (dmp_lwppr.tennis.aim aims it) and the scaled fast
    # swing exceeds the forearm's torque (tracking error), but the ball is touched
    assert res.contact is not None and res.contact.geom == sim.STRINGS_GEOM


def test_run_trajectory_and_render_reject_unknown_joints(model, tmp_path):
    t = np.linspace(0, 0.1, 11)
    z = np.zeros((11, 1))
    traj = Trajectory(t=t, y=z, yd=z, ydd=z, joint_names=("r_wingtip",))
    with pytest.raises(ValueError, match="r_wingtip"):
        sim.run_trajectory(traj, model=model)
    with pytest.raises(ValueError, match="r_wingtip"):
        sim.render_frames(traj, tmp_path, model=model)


def test_run_trajectory_starts_the_ball_on_its_flight_at_time_zero(model):
    t = np.linspace(0.0, 0.6, 7)
    z = np.zeros((7, 1))
    still = Trajectory(t=t, y=z, yd=z, ydd=z, joint_names=("r_elbow",))
    target = np.array([1.5, 1.0, 1.2])  # away from the racket
    ball = sim.launch_ball(target, 0.5, start_time=-0.3, timestep=model.opt.timestep)
    res = sim.run_trajectory(still, ball=ball, model=model, extra_time=0.0)
    k = int(round(0.5 / model.opt.timestep))
    np.testing.assert_allclose(res.ball_pos[k], target, atol=1e-9)
    assert res.contact is None
    wrong = sim.launch_ball(target, 0.5, timestep=0.002)
    with pytest.raises(ValueError, match="timestep"):
        sim.run_trajectory(still, ball=wrong, model=model)
