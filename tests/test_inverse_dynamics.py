"""Tests of the on-line inverse dynamics task (paper section 3.1) on a small arm model."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from dmp_lwppr.experiments import inverse_dynamics as idn

ARM_XML = """
<mujoco model="test_arm">
  <compiler angle="radian"/>
  <option timestep="0.001" gravity="0 0 -9.81"/>
  <worldbody>
    <body name="base" pos="0 0 1">
      <body name="upper">
        <joint name="shoulder_yaw" axis="0 0 1" range="-2 2" damping="0.1"/>
        <joint name="shoulder_pitch" axis="0 1 0" range="-2 2" damping="0.1"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.04" mass="2"/>
        <body name="fore" pos="0.3 0 0">
          <joint name="elbow" axis="0 1 0" range="-2.5 2.5" damping="0.1"/>
          <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.03" mass="1"/>
          <body name="hand" pos="0.25 0 0">
            <joint name="wrist" axis="0 1 0" range="-1.5 1.5" damping="0.05"/>
            <geom type="box" pos="0.05 0 0" size="0.05 0.02 0.02" mass="0.3"/>
            <site name="hand_site" pos="0.1 0 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="shoulder_yaw" gear="2"/>
    <motor joint="shoulder_pitch" gear="2"/>
    <motor joint="elbow" gear="1"/>
    <motor joint="wrist" gear="1"/>
  </actuator>
</mujoco>
"""
Q_HOME = np.array([0.0, 0.5, -1.2, 0.3])


@pytest.fixture(scope="module")
def arm() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(ARM_XML)


def _task(**kw) -> idn.Figure8Task:
    base = dict(center=(0.45, 0.0, 0.85), width=0.08, height=0.16, frequency=1.0)
    base.update(kw)
    return idn.Figure8Task(**base)


@pytest.fixture(scope="module")
def test_traj(arm) -> idn.DesiredTrajectory:
    return idn.DesiredTrajectory.from_task(
        arm, _task(), site="hand_site", duration=2.0, q_home=Q_HOME, dt=0.002
    )


# ------------------------------------------------------------------ figure-8 geometry


def test_figure8_is_closed_with_stated_size():
    task = _task(width=0.1, height=0.2, frequency=2.0)
    t = np.linspace(0.0, task.period, 20001)
    p = task.position(t)
    np.testing.assert_allclose(p[0], p[-1], atol=1e-12)  # closed after one period
    np.testing.assert_allclose(p[0], task.center, atol=1e-12)
    rel = p - np.asarray(task.center)
    assert np.ptp(rel[:, 1]) == pytest.approx(0.1, rel=1e-6)  # width along horizontal (y)
    assert np.ptp(rel[:, 2]) == pytest.approx(0.2, rel=1e-6)  # height along vertical (z)
    np.testing.assert_allclose(rel[:, 0], 0.0, atol=1e-15)  # planar
    # an "8": the curve passes through its centre twice per period (t = 0 and T/2)
    d = np.linalg.norm(rel, axis=1)
    assert d[10000] < 1e-12
    # upper loop in the first half period, lower loop in the second
    assert np.all(rel[1:10000, 2] > 0) and np.all(rel[10001:-1, 2] < 0)


def test_figure8_derivatives_match_finite_differences():
    task = _task(drift=0.05, speed_drift=0.3, seed=3)
    t = np.linspace(0.0, 7.0, 70001)
    p, pd, pdd = task.evaluate(t)
    h = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(p, h, axis=0)[1:-1], pd[1:-1], atol=1e-5)
    np.testing.assert_allclose(np.gradient(pd, h, axis=0)[1:-1], pdd[1:-1], atol=1e-4)


def test_figure8_drift_is_bounded_reproducible_and_off_in_test_pattern():
    task = _task(drift=0.05, speed_drift=0.2, seed=7)
    t = np.linspace(0.0, 200.0, 20001)
    c = task.center_at(t)[0] - np.asarray(task.center)
    assert np.all(np.abs(c) <= 0.05 + 1e-12)
    assert np.abs(c).max() > 0.02  # it does drift
    np.testing.assert_array_equal(
        task.position(t), _task(drift=0.05, speed_drift=0.2, seed=7).position(t)
    )
    assert not np.allclose(
        task.position(t), _task(drift=0.05, speed_drift=0.2, seed=8).position(t)
    )
    fixed = task.without_drift()
    np.testing.assert_allclose(fixed.position(t), _task().position(t), atol=1e-15)


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(width=0.0), "width"),
        (dict(frequency=-1.0), "frequency"),
        (dict(center=(0.0, 1.0)), "center"),
        (dict(speed_drift=1.5), "speed_drift"),
        (dict(horizontal=(0.0, 0.0, 0.0)), "horizontal"),
    ],
)
def test_figure8_rejects_bad_parameters(kw, match):
    with pytest.raises(ValueError, match=match):
        _task(**kw)


# ------------------------------------------------------------------ IK and desired trajectory


def test_desired_trajectory_reaches_the_figure8_and_is_consistent(arm, test_traj):
    tr = test_traj
    assert tr.ik_error.max() < 1e-8
    data = mujoco.MjData(arm)
    act = idn.actuated_joints(arm)
    err = []
    for k in range(0, len(tr.t), 7):
        data.qpos[:] = tr.q_full0
        data.qpos[act.qpos_ids] = tr.q[k]
        mujoco.mj_kinematics(arm, data)
        err.append(np.linalg.norm(data.site_xpos[tr.site] - tr.x[k]))
    assert max(err) < 1e-5  # spline between IK knots stays on the curve to 10 um
    dt = tr.dt
    np.testing.assert_allclose(np.gradient(tr.q, dt, axis=0)[2:-2], tr.qd[2:-2], atol=2e-3)
    np.testing.assert_allclose(np.gradient(tr.qd, dt, axis=0)[2:-2], tr.qdd[2:-2], atol=5e-2)
    # the arm really moves: the IK joints span a range
    assert np.ptp(tr.q, axis=0).max() > 0.1


def test_desired_trajectory_names_the_unknown_joint_or_site(arm):
    from dmp_lwppr.sim.model import UnknownNameError

    kw = dict(duration=0.1, q_home=Q_HOME, dt=0.002)
    with pytest.raises(UnknownNameError, match=r"ik_joints: 'knee' .*valid: .*elbow"):
        idn.DesiredTrajectory.from_task(arm, _task(), site="hand_site", ik_joints=["knee"], **kw)
    with pytest.raises(UnknownNameError, match=r"'palm' .*valid: hand_site"):
        idn.DesiredTrajectory.from_task(arm, _task(), site="palm", **kw)
    with pytest.raises(ValueError, match=r"q_home: expected shape \(4,\)"):
        idn.DesiredTrajectory.from_task(
            arm, _task(), site="hand_site", duration=0.1, q_home=np.zeros(3)
        )
    with pytest.raises(UnknownNameError, match=r"HUMANOID_HOME_DEG: 'r_shoulder_flex'"):
        idn.humanoid_home(arm)


def test_joint_task_trajectory_is_the_forward_kinematics(arm):
    task = _wb_task(drift=0.05, seed=1)
    tr = idn.DesiredTrajectory.from_joint_task(
        arm, task, site="hand_site", duration=1.0, q_full=Q_HOME, dt=0.002
    )
    q, qd, qdd = task.evaluate(tr.t)
    np.testing.assert_array_equal(tr.q, q)
    np.testing.assert_array_equal(tr.qdd, qdd)
    data = mujoco.MjData(arm)
    act = idn.actuated_joints(arm)
    for k in (0, 137, len(tr.t) - 1):
        data.qpos[act.qpos_ids] = q[k]
        mujoco.mj_kinematics(arm, data)
        np.testing.assert_allclose(tr.x[k], data.site_xpos[tr.site], atol=1e-12)
    np.testing.assert_allclose(tr.xd, np.gradient(tr.x, 0.002, axis=0))
    assert np.ptp(tr.x, axis=0).max() > 0.05  # the hand really moves
    np.testing.assert_array_equal(tr.q_full0[act.qpos_ids], q[0])


def test_inverse_dynamics_module_reexports_the_split_modules():
    from dmp_lwppr.experiments import id_curve, id_experiment, id_learner, id_loop, id_presets

    for name in idn.__all__:
        assert getattr(idn, name) is not None, name
    assert idn.run_tracking is id_loop.run_tracking
    assert idn.TrackingResult is id_loop.TrackingResult
    assert idn.learning_curve is id_curve.learning_curve
    assert idn.OnlineInverseDynamics is id_learner.OnlineInverseDynamics
    assert idn.Experiment is id_experiment.Experiment
    assert idn.humanoid_experiment is id_presets.humanoid_experiment
    assert not hasattr(idn, "_HINGE")


def test_actuated_joints_reads_gears(arm):
    act = idn.actuated_joints(arm)
    assert act.names == ("shoulder_yaw", "shoulder_pitch", "elbow", "wrist")
    np.testing.assert_array_equal(act.gear, [2.0, 2.0, 1.0, 1.0])


def test_actuated_joints_rejects_model_without_actuators():
    m = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><joint/><geom size='.1'/></body></worldbody></mujoco>"
    )
    with pytest.raises(ValueError, match="no actuators"):
        idn.actuated_joints(m)


# ------------------------------------------------------------------ models and controllers


def test_wrong_model_gravity_torque_scales_by_factor(arm):
    """Static posture: mj_inverse is the gravity torque, linear in the masses."""
    wrong = idn.scaled_inertia_model(arm, 1.2)
    assert wrong is not arm
    true_ff = idn.MjInverseFeedforward(arm)
    wrong_ff = idn.MjInverseFeedforward(wrong, name="rigid_body_wrong")
    zero = np.zeros(4)
    for q in (Q_HOME, np.array([0.3, -0.4, 0.9, -0.5])):
        g_true = true_ff(q, zero, zero)
        g_wrong = wrong_ff(q, zero, zero)
        big = np.abs(g_true) > 1e-3
        assert big.sum() >= 3  # pitch, elbow, wrist carry weight; yaw does not
        np.testing.assert_allclose(g_wrong[big] / g_true[big], 1.2, rtol=1e-9)
    # inertial torque: the rigid-body part of M scales by 1.2, armature (0 here) does not
    qdd = np.array([1.0, -2.0, 3.0, 1.0])
    np.testing.assert_allclose(
        wrong_ff(Q_HOME, zero, qdd) - wrong_ff(Q_HOME, zero, zero),
        1.2 * (true_ff(Q_HOME, zero, qdd) - true_ff(Q_HOME, zero, zero)),
        rtol=1e-9,
        atol=1e-12,
    )
    np.testing.assert_allclose(arm.body_mass, mujoco.MjModel.from_xml_string(ARM_XML).body_mass)


def test_humanoid_wrong_model_gravity_scales():
    sim = pytest.importorskip("dmp_lwppr.sim.humanoid")
    m = sim.load_humanoid()
    q = m.qpos0.copy()
    act = idn.actuated_joints(m)
    q[act.qpos_ids] = np.random.default_rng(0).uniform(-0.3, 0.3, act.n)
    zero = np.zeros(act.n)
    g_true = idn.MjInverseFeedforward(m, q)(q[act.qpos_ids], zero, zero)
    g_wrong = idn.MjInverseFeedforward(idn.scaled_inertia_model(m), q)(q[act.qpos_ids], zero, zero)
    big = np.abs(g_true) > 0.5
    assert big.sum() >= 8
    np.testing.assert_allclose(g_wrong[big] / g_true[big], 1.2, rtol=1e-6)


def test_exact_model_tracks_far_better_than_pd_only(arm, test_traj):
    gains = idn.pd_gains(arm, test_traj.q_full0, frequency_hz=2.0)
    n = idn.actuated_joints(arm).n
    runs = {
        ff.name: idn.run_tracking(arm, test_traj, controller=ff, gains=gains)
        for ff in (
            idn.NoFeedforward(n),
            idn.MjInverseFeedforward(arm, test_traj.q_full0),
            idn.MjInverseFeedforward(
                idn.scaled_inertia_model(arm), test_traj.q_full0, name="rigid_body_wrong"
            ),
        )
    }
    rms = {k: r.rms(t_from=0.5) for k, r in runs.items()}
    assert rms["exact_model"] < 0.05 * rms["pd_only"]
    assert rms["exact_model"] < rms["rigid_body_wrong"] < rms["pd_only"]
    # the exact feedforward supplies nearly all of the torque: PD share is small
    r = runs["exact_model"]
    assert np.linalg.norm(r.tau - r.tau_ff) < 0.1 * np.linalg.norm(r.tau)
    # the measured sample is consistent with the true inverse dynamics
    # (mj_inverse at the measured state and acceleration gives the applied torque,
    # up to the implicit-damping term of the integrator)
    exact = idn.MjInverseFeedforward(arm, test_traj.q_full0)
    for k in (100, 500, 900):
        np.testing.assert_allclose(exact(r.q[k], r.qd[k], r.qdd[k]), r.tau[k], atol=2e-3)


def test_run_tracking_rejects_mismatched_grid(arm):
    tr = idn.DesiredTrajectory.from_task(
        arm, _task(), site="hand_site", duration=0.1, q_home=Q_HOME, dt=0.0015
    )
    gains = idn.pd_gains(arm)
    with pytest.raises(ValueError, match="multiple"):
        idn.run_tracking(arm, tr, controller=idn.NoFeedforward(4), gains=gains)


# ------------------------------------------------------------------ on-line learning


@pytest.fixture(scope="module")
def arm_experiment(arm) -> idn.Experiment:
    return idn.make_experiment(
        arm,
        _task(),
        site="hand_site",
        q_home=Q_HOME,
        drift=0.04,
        speed_drift=0.2,
        train_seconds=4.0,
        test_seconds=2.0,
        gain_hz=2.0,
        scale_probe_seconds=2.0,
    )


def test_learning_reduces_torque_error_on_held_out_samples(arm, arm_experiment):
    """Train on line on the drifting figure-8; test on the fixed one, never trained on."""
    ex = arm_experiment
    held_out = idn.run_tracking(
        arm, ex.test, controller=ex.baselines()["exact_model"], gains=ex.gains
    )
    # 4 s of data on a 4-joint arm: wider RFs than the humanoid's defaults (init_D 4)
    learner = ex.make_learner(init_D=0.3, w_gen=0.2)
    assert learner.regressor_params["update_D"] is False  # from the defaults
    np.testing.assert_array_equal(learner.regressor_params["norm_out"], ex.output_scale)

    def torque_rms() -> float:
        pred = learner.predict_batch(held_out.q, held_out.qd, held_out.qdd)
        return float(np.sqrt(np.mean((pred - held_out.tau) ** 2)))

    before = torque_rms()
    np.testing.assert_allclose(before, np.sqrt(np.mean(held_out.tau**2)))  # predicts 0
    curve = idn.learning_curve(
        arm,
        train=ex.train,
        test=ex.test,
        gains=ex.gains,
        learner=learner,
        checkpoints=(1.0, 4.0),
    )
    after = torque_rms()
    assert learner.n_updates == round(4.0 / ex.train.dt)
    assert after < 0.1 * before
    # the calls are timed in wall and CPU time; a thread's CPU time cannot exceed its wall
    for wall, cpu in ((curve.update_seconds, curve.update_cpu_seconds),
                      (curve.lookup_seconds, curve.lookup_cpu_seconds)):  # fmt: skip
        assert 0.0 < cpu <= wall * 1.05 + 1e-3
    # the four torques are learned with one shared copy of the RFs' moments
    sets = learner.regressor._sets
    assert len(sets) == 4 and all(rs.CC is sets[0].CC for rs in sets)
    # single-sample predict agrees with the batch path
    k = 123
    np.testing.assert_allclose(
        learner.predict(held_out.q[k], held_out.qd[k], held_out.qdd[k]),
        learner.predict_batch(
            held_out.q[k : k + 1], held_out.qd[k : k + 1], held_out.qdd[k : k + 1]
        )[0],
        rtol=1e-12,
    )
    # and the learned feedforward tracks better than the low-gain PD alone
    pd = idn.run_tracking(arm, ex.test, controller=idn.NoFeedforward(4), gains=ex.gains)
    assert curve.rms[4.0] < 0.2 * pd.rms(0.5)


def test_learner_outputs_subset_predicts_zero_elsewhere(arm_experiment):
    ex = arm_experiment
    learner = ex.make_learner(outputs=[1, 2])
    q, qd, qdd = ex.test.q[0], ex.test.qd[0], ex.test.qdd[0]
    learner.update(q, qd, qdd, np.array([5.0, 1.0, 2.0, 7.0]))
    learner.update(q + 0.01, qd, qdd, np.array([5.0, 1.0, 2.0, 7.0]))
    out = learner.predict(q, qd, qdd)
    assert out[0] == 0.0 and out[3] == 0.0


def test_learner_rejects_bad_scale_and_outputs():
    with pytest.raises(ValueError, match="input_scale"):
        idn.OnlineInverseDynamics(2, input_scale=np.ones(5))
    with pytest.raises(ValueError, match="input_scale"):
        idn.OnlineInverseDynamics(2, input_scale=np.r_[np.ones(5), 0.0])
    with pytest.raises(ValueError, match="outputs"):
        idn.OnlineInverseDynamics(2, input_scale=np.ones(6), outputs=[2])


def test_learning_curve_rejects_bad_checkpoints(arm, arm_experiment):
    ex = arm_experiment
    kw = dict(train=ex.train, test=ex.test, gains=ex.gains, learner=ex.make_learner())
    with pytest.raises(ValueError, match="checkpoints"):
        idn.learning_curve(arm, checkpoints=(2.0, 1.0), **kw)
    with pytest.raises(ValueError, match="checkpoints"):
        idn.learning_curve(arm, checkpoints=(10.0,), **kw)  # beyond the 4 s of training


def test_humanoid_experiment_learns_all_torques():
    sim = pytest.importorskip("dmp_lwppr.sim.humanoid")
    ex = idn.humanoid_experiment(train_seconds=1.0, test_seconds=1.0, scale_probe_seconds=0.5)
    names = [ex.joints.names[i] for i in ex.hand_chain()]
    assert names == [*sim.TORSO_JOINTS, *sim.ARM_JOINTS]
    chain = ex.make_learner(**idn.CHAIN_LEARNER)
    assert chain.n_inputs == 30 and chain.outputs.size == 10
    full = ex.make_learner(**idn.HUMANOID_LEARNER)
    # the paper's full input and output: 96 inputs, the torques of all 32 joints
    assert full.n_inputs == 96 and full.outputs.size == 32
    # metric learning on, in one RF set for the 32 outputs (docs/decisions.md 17a)
    for preset in (idn.HUMANOID_LEARNER, idn.WHOLE_BODY_LEARNER):
        assert preset["update_D"] is True and preset["shared_rfs"] is True
    assert full.regressor_params["update_D"] is True
    res = ex.baselines()["exact_model"]
    run = idn.run_tracking(ex.model, ex.train, controller=res, gains=ex.gains)
    for k in np.tile(np.arange(len(run.t)), 12):  # RFs past the metric's start (1000)
        full.update(run.q[k], run.qd[k], run.qdd[k], run.tau[k])
    sets = full.regressor._sets
    assert all(rs.MM is sets[0].MM for rs in sets)
    K = sets[0].K
    M0 = np.sqrt(full.regressor_params["init_D"])
    moved = np.abs(np.einsum("kii->ki", sets[0].MM[:K, 0]) - M0).max()
    assert moved > 1e-3  # the metric of the shared RFs learned
    D = ex.make_learner(init_D={"chain": 4.0, "other": 1e-4}).regressor_params["init_D"]
    D = D.reshape(3, 32)
    on_chain = np.isin(np.arange(32), ex.hand_chain())
    assert np.all(D[:, on_chain] == 4.0) and np.all(D[:, ~on_chain] == 1e-4)
    with pytest.raises(ValueError, match="init_D"):
        ex.make_learner(init_D={"chain": 1.0})
    # the default kernel comes from the task: the joints the IK moves get a = 4, the
    # joints that only follow (torso, neck, left arm, legs) nearly nothing
    r = ex.task_excitation()
    Dt = full.regressor_params["init_D"]
    np.testing.assert_allclose(Dt, 4.0 * r)
    moved = np.isin(np.arange(32), [ex.joints.names.index(n) for n in sim.ARM_JOINTS])
    assert np.all(r.reshape(3, 32)[:, ~moved] < 1e-3)
    for name in ("r_shoulder_flex", "r_shoulder_abd", "r_elbow"):
        assert np.all(r.reshape(3, 32)[:, ex.joints.names.index(name)] > 0.5)
    X = np.hstack([ex.train.q, ex.train.qd, ex.train.qdd])
    np.testing.assert_allclose(r, np.clip((2 * X.std(axis=0) / ex.input_scale) ** 2, 1e-4, 1))
    # the IK reaches the test figure-8 and the hand starts on it
    assert ex.test.ik_error.max() < 1e-8
    run = idn.run_tracking(
        ex.model, ex.test, controller=ex.baselines()["exact_model"], gains=ex.gains, seconds=0.2
    )
    assert np.linalg.norm(run.x[0] - run.x_des[0]) < 1e-4


# ------------------------------------------------------------------ rigid-body identification


def _random_states(m, n, seed):
    """Random in-range joint states (rad, rad/s, rad/s^2) of the actuated joints."""
    act = idn.actuated_joints(m)
    rng = np.random.default_rng(seed)
    lo, hi = m.jnt_range[act.joint_ids].T
    Q = rng.uniform(lo + 0.05, hi - 0.05, (n, act.n))
    return Q, rng.normal(0, 2.0, (n, act.n)), rng.normal(0, 10.0, (n, act.n))


def _mj_inverse(m, q_full, q, qd, qdd):
    act = idn.actuated_joints(m)
    d = mujoco.MjData(m)
    d.qpos[:] = q_full
    d.qpos[act.qpos_ids], d.qvel[act.dof_ids], d.qacc[act.dof_ids] = q, qd, qdd
    mujoco.mj_inverse(m, d)
    return d.qfrc_inverse[act.dof_ids].copy()


@pytest.mark.parametrize("which", ["arm", "humanoid"])
def test_rigid_body_regressor_reproduces_mj_inverse(arm, which):
    """Y(q, qd, qdd) phi_true is MuJoCo's inverse dynamics (independent computation)."""
    rb = pytest.importorskip("dmp_lwppr.sim.identification")
    if which == "arm":
        m = arm
    else:
        m = pytest.importorskip("dmp_lwppr.sim.humanoid").load_humanoid()
    reg = rb.RigidBodyRegressor(m)
    phi = rb.true_parameters(reg)
    assert reg.n_params == 10 * reg.n_links + 2 * reg.n_joints
    if which == "humanoid":  # the racket is welded to the hand: one link
        assert "racket" not in reg.link_names and "r_hand" in reg.link_names
        k = reg.link_names.index("r_hand")
        assert phi[10 * k] == pytest.approx(m.body_mass[m.body("r_hand").id] + 0.296, abs=1e-9)
    for q, qd, qdd in zip(*_random_states(m, 3, 1), strict=True):
        ref = _mj_inverse(m, m.qpos0, q, qd, qdd)
        np.testing.assert_allclose(
            reg.matrix(q, qd, qdd) @ phi, ref, atol=1e-9 * (1 + abs(ref).max())
        )
        np.testing.assert_allclose(
            reg.torque(phi, q, qd, qdd), ref, atol=1e-9 * (1 + abs(ref).max())
        )
    # the parameters of a perturbed copy: masses and first moments scale by the factor
    wrong = rb.true_parameters(reg, idn.scaled_inertia_model(m, 1.2)).reshape(-1)
    L = 10 * reg.n_links
    np.testing.assert_allclose(wrong[:L], 1.2 * phi[:L], rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(wrong[L:], phi[L:])


def test_identification_recovers_the_torques_of_unseen_states(arm):
    """Noise-free data of the true model: the identified model predicts new states exactly."""
    rb = pytest.importorskip("dmp_lwppr.sim.identification")
    reg = rb.RigidBodyRegressor(arm)
    Q, QD, QDD = _random_states(arm, 200, 2)
    TAU = np.array([_mj_inverse(arm, arm.qpos0, *s) for s in zip(Q, QD, QDD, strict=True)])
    ident = rb.identify(reg, Q, QD, QDD, TAU)
    # the base parameters are fewer than the parameters (a tree has hidden combinations)
    assert 0 < ident.rank < reg.n_params
    assert ident.residual_rms < 1e-5
    for q, qd, qdd in zip(*_random_states(arm, 5, 3), strict=True):
        ref = _mj_inverse(arm, arm.qpos0, q, qd, qdd)
        np.testing.assert_allclose(reg.torque(ident.phi, q, qd, qdd), ref, atol=1e-4)
    # with too few samples for the base parameters it does not generalise
    few = rb.identify(reg, Q[:2], QD[:2], QDD[:2], TAU[:2])
    q, qd, qdd = (a[0] for a in _random_states(arm, 1, 4))
    ref = _mj_inverse(arm, arm.qpos0, q, qd, qdd)
    assert np.abs(reg.torque(few.phi, q, qd, qdd) - ref).max() > 1e-2
    with pytest.raises(ValueError, match="TAU"):
        rb.identify(reg, Q, QD, QDD, TAU[:, :2])


def test_identified_model_from_the_training_run_tracks_like_the_exact_one(arm, arm_experiment):
    ex = arm_experiment
    train = idn.run_tracking(arm, ex.train, controller=idn.NoFeedforward(4), gains=ex.gains)
    ff = ex.baselines(training=[train])["identified_rigid_body"]
    assert ff.identification.n_samples == len(train.t[::5])
    rms = {
        name: idn.run_tracking(arm, ex.test, controller=c, gains=ex.gains).rms(0.5)
        for name, c in ex.baselines(training=[train]).items()
    }
    assert rms["identified_rigid_body"] < 1.2 * rms["exact_model"]
    assert rms["identified_rigid_body"] < 0.3 * rms["rigid_body_wrong"]


# ------------------------------------------------------------------ the whole-body task


def _wb_task(**kw):
    base = dict(
        q_home=(0.1, 0.5, -0.2, 0.0), squat=(0.3, 0.6, 0.0, 0.0), twist=(0.0, 0.0, 0.4, 0.0)
    )
    return idn.WholeBodyTask(**{**base, "frequency": 1.0, **kw})


def test_whole_body_task_derivatives_and_drift():
    task = _wb_task(drift=0.05, amp_drift=0.2, speed_drift=0.25, seed=3)
    t = np.linspace(0.0, 12.0, 6001)
    q, qd, qdd = task.evaluate(t)
    np.testing.assert_allclose(np.gradient(q, t, axis=0)[1:-1], qd[1:-1], atol=2e-4)
    np.testing.assert_allclose(np.gradient(qd, t, axis=0)[1:-1], qdd[1:-1], atol=3e-3)
    # the test pattern: squat s = (1 - cos phi) / 2 and twist sin phi, exactly periodic
    test = task.without_drift()
    q0, _, _ = test.evaluate(np.array([0.0, 0.25, 0.5, 1.0]))
    np.testing.assert_allclose(q0[0], (0.1, 0.5, -0.2, 0.0))
    np.testing.assert_allclose(q0[1], (0.25, 0.8, 0.2, 0.0))  # half squat, full twist
    np.testing.assert_allclose(q0[2], (0.4, 1.1, -0.2, 0.0), atol=1e-12)  # bottom
    np.testing.assert_allclose(q0[3], q0[0], atol=1e-12)
    # drift moves the training pattern away from the test one, reproducibly, but a joint
    # the movement holds stays held
    assert np.abs(q[:, :3] - test.evaluate(t)[0][:, :3]).max() > 0.03
    np.testing.assert_array_equal(q[:, 3], 0.0)
    np.testing.assert_array_equal(task.evaluate(t)[0], q)
    with pytest.raises(ValueError, match="twist"):
        idn.WholeBodyTask(q_home=(0.0,), squat=(0.1,), twist=())
    with pytest.raises(ValueError, match="amp_drift"):
        _wb_task(amp_drift=1.5)


def test_whole_body_experiment_moves_legs_and_trunk():
    pytest.importorskip("dmp_lwppr.sim.humanoid")
    ex = idn.whole_body_experiment(train_seconds=1.0, test_seconds=1.5, scale_probe_seconds=0.5)
    assert ex.metric == "joint"
    names = ex.joints.names
    span = np.ptp(ex.test.q, axis=0)
    for name in ("r_knee", "l_hip_flex", "torso_rot", "torso_flex"):
        assert span[names.index(name)] > 0.3
    runs = {
        k: idn.run_tracking(ex.model, ex.test, controller=ff, gains=ex.gains)
        for k, ff in ex.baselines().items()
    }
    score = {k: ex.score(r) for k, r in runs.items()}
    assert score["exact_model"] < 0.05 * score["pd_only"]
    assert score["exact_model"] < score["rigid_body_wrong"] < score["pd_only"]
    # the leg torques matter: the exact feedforward's hip torques are tens of Nm
    hip = names.index("r_hip_flex")
    assert np.abs(runs["exact_model"].tau_ff[:, hip]).max() > 20.0
    r = runs["exact_model"]
    assert score["exact_model"] == pytest.approx(
        np.sqrt(np.mean(np.sum((r.q - r.q_des)[r.t >= 0.5] ** 2, axis=1)))
    )


def test_learning_curve_scores_the_joint_metric(arm, arm_experiment):
    ex = arm_experiment
    learner = ex.make_learner(init_D=0.3, w_gen=0.2)
    curve = idn.learning_curve(
        arm, train=ex.train, test=ex.test, gains=ex.gains, learner=learner,
        checkpoints=(1.0,), metric="joint",
    )  # fmt: skip
    res = curve.tests[1.0]
    assert curve.rms[1.0] == res.joint_rms(0.5) != res.rms(0.5)
    err = (res.q - res.q_des)[res.t >= 0.5]
    assert curve.rms[1.0] == pytest.approx(np.sqrt(np.mean(np.sum(err**2, axis=1))))
    with pytest.raises(ValueError, match="metric"):
        idn.learning_curve(
            arm, train=ex.train, test=ex.test, gains=ex.gains, learner=learner,
            checkpoints=(1.0,), metric="hand",
        )  # fmt: skip
    with pytest.raises(ValueError, match="metric"):
        res.score("hand")
