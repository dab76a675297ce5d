"""The MuJoCo layer's single definitions: inverse dynamics, PD gains, IK, kinematics, names."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from dmp_lwppr.sim import ball_scene, control, ik, render, results, tracking
from dmp_lwppr.sim import humanoid as sim
from dmp_lwppr.sim import model as sim_model
from dmp_lwppr.sim.configuration import Configuration
from dmp_lwppr.tennis import teacher


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return sim.load_humanoid()


def _state(model: mujoco.MjModel, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    names = sim_model.joint_names(model)
    q = sim_model.named_to_qpos(model, rng.uniform(-0.4, 0.4, len(names)), names)
    return q, rng.normal(0, 1, model.nv), rng.normal(0, 3, model.nv)


def test_one_inverse_dynamics_behind_the_feedforward_and_the_tracking(model):
    q, qd, qdd = _state(model, 0)
    act = sim_model.actuated_joints(model)
    qd[~np.isin(np.arange(model.nv), act.dof_ids)] = 0.0
    qdd[~np.isin(np.arange(model.nv), act.dof_ids)] = 0.0
    ff = control.MjInverseFeedforward(model, q)
    tau = ff(q[act.qpos_ids], qd[act.dof_ids], qdd[act.dof_ids])
    np.testing.assert_array_equal(tau, control.inverse_dynamics(model, q, qd, qdd)[act.dof_ids])
    # the tracking's feedforward: the same function on the unconstrained copy
    free = control.unconstrained(model)
    assert free.opt.disableflags & int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    assert not model.opt.disableflags & int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    batch = sim.inverse_dynamics(model, np.stack([q, q]), np.stack([qd, qd]), np.stack([qdd] * 2))
    np.testing.assert_array_equal(batch[1], control.inverse_dynamics(free, q, qd, qdd))
    # and it is the inverse of the forward dynamics: M qdd + bias - passive = tau
    d = mujoco.MjData(free)
    d.qpos[:], d.qvel[:], d.qfrc_applied[:] = q, qd, batch[0]
    mujoco.mj_forward(free, d)
    np.testing.assert_allclose(d.qacc, qdd, atol=1e-7)


def test_one_pd_gains_the_deprecated_rad_per_s_form_agrees(model):
    q = _state(model, 1)[0]
    act = sim_model.actuated_joints(model)
    gains = control.pd_gains(model, q, frequency_hz=60.0 / (2 * np.pi), damping_ratio=0.7)
    with pytest.warns(DeprecationWarning, match="control.pd_gains"):
        kp, kd = sim.pd_gains(model, q, omega=60.0, zeta=0.7)
    assert kp.shape == (model.nv,)
    np.testing.assert_allclose(gains.kp, kp[act.dof_ids], rtol=1e-12)
    np.testing.assert_allclose(gains.kd, kd[act.dof_ids], rtol=1e-12)
    m_jj = np.diag(Configuration(model, q).inertia_matrix())[act.dof_ids]
    np.testing.assert_allclose(gains.kp, m_jj * 60.0**2, rtol=1e-12)


def test_solve_ik_aims_an_axis_and_honours_weights_and_margins(model):
    joints = sim.TORSO_JOINTS + sim.ARM_JOINTS
    dofs = sim_model.joint_dof_indices(model, joints)
    q0 = sim_model.named_to_qpos(model, {"r_elbow": 1.0, "r_shoulder_flex": 0.5})
    x0 = Configuration(model, q0).site_position(sim.RACKET_SITE)
    # a reachable pose: the site position and axis of another configuration
    goal = Configuration(model, sim_model.named_to_qpos(
        model, {"r_elbow": 0.7, "r_shoulder_flex": 0.9, "r_forearm_rot": 0.4, "torso_rot": 0.2}
    ))  # fmt: skip
    target = goal.site_position(sim.RACKET_SITE)
    normal = goal.site_rotation(sim.RACKET_SITE)[:, 1]
    opts = {"site": sim.RACKET_SITE, "q_init": q0, "dofs": dofs, "damping": 1e-4,
            "max_iter": 300, "tol": 1e-9}  # fmt: skip
    Q, err = ik.solve_ik(model, [target], normal=normal, normal_weight=0.3, **opts)
    cfg = Configuration(model, Q[0])
    e_p = np.linalg.norm(cfg.site_position(sim.RACKET_SITE) - target)
    axis = cfg.site_rotation(sim.RACKET_SITE)[:, 1]
    assert e_p < 1e-6 and axis @ normal > 1 - 1e-9
    assert err[0] == pytest.approx(e_p + 0.3 * np.linalg.norm(np.cross(axis, normal)))
    # a costly trunk moves less; a range margin keeps every joint inside
    heavy = np.where(np.isin(joints, sim.TORSO_JOINTS), 50.0, 1.0)
    Qh, _ = ik.solve_ik(model, [target], joint_weights=heavy, **opts)
    Ql, _ = ik.solve_ik(model, [target], **opts)
    trunk = sim_model.joint_qpos_indices(model, sim.TORSO_JOINTS)
    assert np.abs(Qh[0, trunk] - q0[trunk]).sum() < np.abs(Ql[0, trunk] - q0[trunk]).sum()
    margin = np.radians(10)
    Qm, _ = ik.solve_ik(model, [x0 + (0.0, -0.6, 0.0)], range_margin=margin, **opts)
    rng = sim_model.joint_ranges(model, joints)
    qm = sim_model.qpos_to_named(model, Qm[0], joints)
    assert np.all(qm >= rng[:, 0] + margin - 1e-12) and np.all(qm <= rng[:, 1] - margin + 1e-12)
    with pytest.raises(ValueError, match="joint_weights"):
        ik.solve_ik(model, [target], joint_weights=[1.0, 2.0], **opts)
    with pytest.raises(ValueError, match="normal"):
        ik.solve_ik(model, [target], normal=[0.0, 0.0, 0.0], **opts)


def test_solve_ik_stopping_rules(model):
    dofs = sim_model.joint_dof_indices(model, sim.ARM_JOINTS)
    q0 = sim_model.named_to_qpos(model, {"r_elbow": 1.0})
    target = Configuration(model, q0).site_position(sim.RACKET_SITE) + (0.02, 0.0, 0.02)
    kw = {"site": sim.RACKET_SITE, "q_init": q0, "dofs": dofs, "tol": 1e-3,
          "nullspace_gain": 0.0}  # fmt: skip
    # stop on the error alone: the solution is just inside tol; on error and step: closer
    Q_err, err_err = ik.solve_ik(model, [target], converge_on_step=False, **kw)
    Q_both, err_both = ik.solve_ik(model, [target], **kw)
    assert err_err[0] < 1e-3 and err_both[0] < err_err[0]


def test_configuration_velocity_and_a_wrapped_simulation(model):
    q, qd, _ = _state(model, 2)
    cfg = Configuration(model, q)
    d = mujoco.MjData(model)
    d.qpos[:], d.qvel[:] = q, qd
    mujoco.mj_forward(model, d)
    vel6 = np.zeros(6)
    sid = sim_model.site_id(model, sim.RACKET_SITE)
    mujoco.mj_objectVelocity(model, d, mujoco.mjtObj.mjOBJ_SITE, sid, vel6, 0)
    np.testing.assert_allclose(cfg.site_velocity(sim.RACKET_SITE, qd), vel6[3:], atol=1e-10)
    wrapped = Configuration.of_data(model, d)
    assert wrapped.data is d
    np.testing.assert_allclose(wrapped.site_velocity(sim.RACKET_SITE), vel6[3:], atol=1e-10)
    np.testing.assert_allclose(
        wrapped.site_rotation_jacobian(sim.RACKET_SITE) @ qd, vel6[:3], atol=1e-10
    )


def test_names_are_checked_with_the_valid_ones_listed(model):
    with pytest.raises(sim_model.UnknownNameError, match="front_right"):
        render._check_view(model, 64, 48, "nope")
    n_cam = model.ncam
    assert sim_model.object_id(model, "camera", n_cam - 1) == n_cam - 1
    with pytest.raises(ValueError, match="out of range"):
        sim_model.object_id(model, "camera", n_cam)
    # every geom index is valid, named or not
    assert sim_model.object_id(model, "geom", model.ngeom - 1) == model.ngeom - 1


def test_moved_names_stay_reachable_from_the_humanoid_module():
    assert sim.run_trajectory is tracking.run_trajectory
    assert sim.SimResult is results.SimResult and sim.Contact is results.Contact
    assert sim.launch_ball is ball_scene.launch_ball and sim.write_png is render.write_png
    assert {"run_trajectory", "BallLaunch", "render_frames"} <= set(dir(sim))
    with pytest.raises(AttributeError, match="no_such_name"):
        sim.no_such_name  # noqa: B018


def test_teacher_solve_ik_is_a_deprecated_wrapper(model):
    start = sim_model.named_to_qpos(model, {"r_elbow": 1.2, "torso_rot": 0.1})
    target = (0.3, -0.6, 1.1)
    q_new, e_new = teacher._solve_key(model, target, qpos_init=start, normal=(1.0, 0.0, 0.0))
    with pytest.warns(DeprecationWarning, match="sim.ik.solve_ik"):
        q_old, e_old = teacher.solve_ik(model, target, qpos_init=start, normal=(1.0, 0.0, 0.0))
    np.testing.assert_array_equal(q_old, q_new)
    assert e_old == e_new < 0.02
