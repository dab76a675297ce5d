"""Tests of the inverse kinematics experiment (paper section 3.2, Figure 3).

The modules ``dmp_lwppr.experiments.ik_*``, re-exported by
``dmp_lwppr.experiments.inverse_kinematics``.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from dmp_lwppr.experiments import inverse_kinematics
from dmp_lwppr.experiments.ik_arm import ArmKinematics, humanoid_right_arm, joint_box
from dmp_lwppr.experiments.ik_experiments import figure3_experiment
from dmp_lwppr.experiments.ik_learner import JacobianPseudoInverse, LearnedInverseKinematics
from dmp_lwppr.experiments.ik_tracking import rmrc_command, track
from dmp_lwppr.experiments.ik_training import (
    Exploration,
    sinusoidal_joint_motion,
    train_on_motion,
    velocity_samples,
)
from dmp_lwppr.experiments.tasks import Figure8Task
from dmp_lwppr.sim.model import UnknownNameError

# A 4-DoF arm (base yaw, then three pitch joints): redundant by one for the 3-D tip.
ARM_XML = """
<mujoco>
  <compiler angle="radian"/>
  <worldbody>
    <body name="b0">
      <joint name="j0" type="hinge" axis="0 0 1" range="-2 2"/>
      <geom type="capsule" fromto="0 0 0 0 0 0.1" size="0.02"/>
      <body name="b1" pos="0 0 0.1">
        <joint name="j1" type="hinge" axis="0 1 0" range="-2 2"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02"/>
        <body name="b2" pos="0.3 0 0">
          <joint name="j2" type="hinge" axis="0 1 0" range="-2.5 2.5"/>
          <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.02"/>
          <body name="b3" pos="0.25 0 0">
            <joint name="j3" type="hinge" axis="0 1 0" range="-2 2"/>
            <geom type="capsule" fromto="0 0 0 0.15 0 0" size="0.02"/>
            <site name="tip" pos="0.15 0 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""
JOINTS = ["j0", "j1", "j2", "j3"]
THETA0 = np.array([0.2, -0.3, 1.0, 0.6])


@pytest.fixture(scope="module")
def arm() -> ArmKinematics:
    return ArmKinematics(mujoco.MjModel.from_xml_string(ARM_XML), JOINTS, site="tip")


def small_figure8(arm: ArmKinematics, period: float = 4.0) -> Figure8Task:
    return Figure8Task(
        center=tuple(arm.position(THETA0)), width=0.08, height=0.12, frequency=1.0 / period
    )


# ---------------------------------------------------------------------------------------
# figure-8 geometry
# ---------------------------------------------------------------------------------------


def test_figure8_geometry():
    # the test pattern as this module uses it (Figure8Task is shared with inverse_dynamics)
    kin, th0, path = humanoid_right_arm()
    c = kin.position(th0)
    t = np.linspace(0.0, path.period, 20001)
    x, xd, _ = path.evaluate(t)
    assert path.period == pytest.approx(5.0)
    # crosses itself at the hand's start position at t = 0 and T/2, closed after a period
    np.testing.assert_allclose(x[0], c, atol=1e-12)
    np.testing.assert_allclose(x[10000], c, atol=1e-12)
    np.testing.assert_allclose(x[-1], x[0], atol=1e-12)
    # in the frontal plane (y-z) of the body, which faces +x: x stays constant
    np.testing.assert_allclose(x[:, 0], c[0], atol=1e-12)
    assert np.ptp(x[:, 1]) == pytest.approx(0.2, rel=1e-6)  # width, sideways
    assert np.ptp(x[:, 2]) == pytest.approx(0.3, rel=1e-6)  # height
    # an upright "8": at the top and the bottom it is back at the centre line
    for i in (np.argmax(x[:, 2]), np.argmin(x[:, 2])):
        assert abs(x[i, 1] - c[1]) < 1e-6
    # velocity is the derivative of position
    dt = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(x, dt, axis=0)[1:-1], xd[1:-1], atol=1e-6)


# ---------------------------------------------------------------------------------------
# pure pieces
# ---------------------------------------------------------------------------------------


def test_rmrc_command_closed_form():
    u = rmrc_command([1.0, 2.0, 3.0], [0.1, 0.0, -0.1], [1.0, 1.0, 4.0], gain=5.0)
    np.testing.assert_allclose(u, [0.1, 5.0, -5.1])


def test_rmrc_command_saturates_the_error():
    u = rmrc_command([0.3, 0.4, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0], gain=10.0,
                     max_error=0.05)  # fmt: skip
    np.testing.assert_allclose(u, [0.3, 0.4, 1.0])  # |e| = 0.5 m scaled to 0.05 m
    small = rmrc_command([0.01, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], gain=10.0,
                         max_error=0.05)  # fmt: skip
    np.testing.assert_allclose(small, [0.1, 0.0, 0.0])


def test_exploration_signal():
    t = np.arange(0.0, 60.0, 0.01)
    e = Exploration(speed=0.3, seed=4).signal(t, 3)
    assert np.all(np.abs(e).max(axis=0) <= 0.3) and np.all(np.abs(e).max(axis=0) > 0.2)
    assert np.all(np.std(e, axis=0) > 0.05)
    # a segment of the same signal is the same signal
    np.testing.assert_allclose(Exploration(speed=0.3, seed=4).signal(t[3000:], 3), e[3000:])
    d = Exploration(speed=0.3, decay=10.0, floor=0.1, seed=4).signal(t, 3)
    np.testing.assert_allclose(d[:100], e[:100] * np.exp(-t[:100, None] / 10.0))
    np.testing.assert_allclose(d[-100:], 0.1 * e[-100:])


def test_sinusoidal_motion_bounded_and_differentiated():
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 30.0, 1e-3)
    c = np.array([0.1, -0.5, 1.0])
    a = np.array([0.3, 0.0, 0.8])
    th, thd = sinusoidal_joint_motion(t, center=c, amplitude=a, rng=rng)
    assert np.all(np.abs(th - c) <= a + 1e-12)
    assert np.ptp(th[:, 0]) > 0.3  # it does move over most of its range
    np.testing.assert_allclose(th[:, 1], c[1])
    np.testing.assert_allclose(np.gradient(th, 1e-3, axis=0)[1:-1], thd[1:-1], atol=1e-5)
    with pytest.raises(ValueError, match="amplitude"):
        sinusoidal_joint_motion(t, center=c, amplitude=-a, rng=rng)


def test_velocity_samples_exact_on_linear_map():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(3, 5))
    th = np.cumsum(rng.normal(size=(50, 5)), axis=0)
    tm, qd, xd, xm = velocity_samples(th, th @ A.T, 0.01)
    np.testing.assert_allclose(xd, qd @ A.T, atol=1e-9)
    np.testing.assert_allclose(xm, tm @ A.T, atol=1e-12)
    with pytest.raises(ValueError, match="dt"):
        velocity_samples(th, th @ A.T, 0.0)


def test_joint_box_respects_limits():
    a = joint_box([0.0, 0.9, -0.95], 0.5, [-1, -1, -1], [1, 1, 1], margin=0.0)
    np.testing.assert_allclose(a, [0.5, 0.1, 0.05])


# ---------------------------------------------------------------------------------------
# the arm and the closed loop with a perfect model
# ---------------------------------------------------------------------------------------


def test_arm_jacobian_matches_finite_differences(arm):
    eps = 1e-6
    Jn = np.stack(
        [
            (arm.position(THETA0 + eps * e) - arm.position(THETA0 - eps * e)) / (2 * eps)
            for e in np.eye(4)
        ],
        axis=1,
    )
    np.testing.assert_allclose(arm.jacobian(THETA0), Jn, atol=1e-8)
    # closed form of the pitch chain: distance from the j0 axis
    l1, l2, l3 = 0.3, 0.25, 0.15
    q1, q2, q3 = THETA0[1:]
    reach = l1 * np.cos(q1) + l2 * np.cos(q1 + q2) + l3 * np.cos(q1 + q2 + q3)
    height = 0.1 - (l1 * np.sin(q1) + l2 * np.sin(q1 + q2) + l3 * np.sin(q1 + q2 + q3))
    np.testing.assert_allclose(
        arm.position(THETA0),
        [reach * np.cos(THETA0[0]), reach * np.sin(THETA0[0]), height],
        atol=1e-12,
    )
    batch = arm.position(np.stack([THETA0, THETA0 + 0.1]))
    np.testing.assert_allclose(batch[0], arm.position(THETA0))


def test_arm_rejects_bad_arguments():
    m = mujoco.MjModel.from_xml_string(ARM_XML)
    with pytest.raises(ValueError, match="nope"):
        ArmKinematics(m, ["j0", "nope"], site="tip")
    with pytest.raises(ValueError, match="site"):
        ArmKinematics(m, JOINTS, site="hand")
    with pytest.raises(ValueError, match="exactly one"):
        ArmKinematics(m, JOINTS)
    # the errors list the valid names
    with pytest.raises(UnknownNameError, match=r"joint_names: 'nope' .*valid: j0, j1, j2, j3"):
        ArmKinematics(m, ["j0", "nope"], site="tip")
    with pytest.raises(UnknownNameError, match=r"'hand' is not a site .*valid: tip"):
        ArmKinematics(m, JOINTS, site="hand")
    with pytest.raises(UnknownNameError, match=r"valid: world, b0, b1, b2, b3"):
        ArmKinematics(m, JOINTS, body="b9")
    hinge_free = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><body><joint name="s" type="slide"/><geom size=".1"/>'
        '<site name="p"/></body></worldbody></mujoco>'
    )
    with pytest.raises(ValueError, match="'s' is not a hinge"):
        ArmKinematics(hinge_free, ["s"], site="p")


def test_arm_with_a_body_end_effector():
    # the frame origin of b3 (the last joint's axis point), 0.15 m short of the tip site
    m = mujoco.MjModel.from_xml_string(ARM_XML)
    body = ArmKinematics(m, JOINTS, body="b3")
    assert body.end_effector == "b3"
    short = ArmKinematics(m, JOINTS[:3], site="tip")  # j3 at 0: tip is b3 + 0.15 m along
    q3 = THETA0.copy()
    q3[3] = 0.0
    p_tip, p_b3 = short.position(q3[:3]), body.position(q3)
    assert np.linalg.norm(p_tip - p_b3) == pytest.approx(0.15, abs=1e-12)
    eps = 1e-6
    Jn = np.stack(
        [
            (body.position(THETA0 + eps * e) - body.position(THETA0 - eps * e)) / (2 * eps)
            for e in np.eye(4)
        ],
        axis=1,
    )
    np.testing.assert_allclose(body.jacobian(THETA0), Jn, atol=1e-8)
    np.testing.assert_allclose(body.jacobian(THETA0)[:, 3], 0.0, atol=1e-12)  # j3 at b3


def test_inverse_kinematics_reexports_the_split_modules():
    import dmp_lwppr
    import dmp_lwppr.experiments
    from dmp_lwppr.experiments import (
        ik_arm,
        ik_experiments,
        ik_learner,
        ik_posture,
        ik_tracking,
        ik_training,
    )

    homes = (ik_arm, ik_experiments, ik_learner, ik_posture, ik_tracking, ik_training)
    for name in inverse_kinematics.__all__:
        owners = [m for m in homes if name in m.__all__]
        assert len(owners) == 1, name
        assert getattr(inverse_kinematics, name) is getattr(owners[0], name)
    assert set(inverse_kinematics.__all__) < {n for m in homes for n in m.__all__}
    for name in ("HAND_SITE", "START_POSTURE_DEG", "DEFAULT_INVERSE_PARAMS"):
        assert hasattr(inverse_kinematics, name)
    assert dmp_lwppr.LearnedInverseKinematics is ik_learner.LearnedInverseKinematics
    assert dmp_lwppr.experiments.LearnedInverseKinematics is ik_learner.LearnedInverseKinematics


def test_tracking_with_true_jacobian_is_accurate(arm):
    path = small_figure8(arm)
    run = track(arm, JacobianPseudoInverse(arm), path, theta0=THETA0, duration=8.0, dt=0.01)
    assert run.rms() < 1e-3
    assert run.error.max() < 2e-3
    # the hand really drew the 8 (the error is not small because nothing moved)
    assert np.ptp(run.x @ path.vertical) == pytest.approx(path.height, rel=0.02)


def test_humanoid_right_arm_setup():
    kin, th0, path = humanoid_right_arm()
    assert kin.n_joints == 7 and kin.end_effector == "r_grip"
    np.testing.assert_allclose(path.evaluate(0.0)[0][0], kin.position(th0))
    assert kin.position(th0)[0] > 0.3  # in front of the body (it faces +x)
    s = np.linalg.svd(kin.jacobian(th0), compute_uv=False)
    assert s.min() > 0.1  # far from a singularity
    assert np.all(th0 > kin.lower) and np.all(th0 < kin.upper)


# ---------------------------------------------------------------------------------------
# learning (LWPPR)
# ---------------------------------------------------------------------------------------


def _linear_map_learner(sigma: np.ndarray, seed: int = 0):
    """Learn the inverse of x = A theta from joint velocities with covariance diag(sigma^2)."""
    rng = np.random.default_rng(seed)
    A = np.array(
        [[0.3, -0.2, 0.1, 0.4, 0.0], [0.1, 0.5, -0.3, 0.0, 0.2], [-0.2, 0.1, 0.4, 0.1, -0.3]]
    )
    n = 6000
    theta = rng.uniform(-0.2, 0.2, (n, 5))
    thetad = rng.normal(size=(n, 5)) * sigma
    # fields as wide as the data (the property is per field; with the humanoid's narrower
    # default fields each would see too few of the 6000 samples)
    learner = LearnedInverseKinematics(5, learn_forward=False, inverse_params={"init_D": 25.0})
    for i in range(0, n, 500):
        s = slice(i, i + 500)
        learner.update(theta[s], thetad[s], thetad[s] @ A.T, theta[s] @ A.T)
    probes = rng.uniform(-0.15, 0.15, (5, 5))
    G = np.stack(
        [np.stack([learner.joint_velocity(p, e) for e in np.eye(3)], axis=1) for p in probes]
    )
    return A, G


def test_learned_inverse_is_pseudo_inverse_for_isotropic_data():
    A, G = _linear_map_learner(np.full(5, 0.5))
    P = np.linalg.pinv(A)
    for Gk in G:
        # a right inverse (the hand moves as commanded) ...
        np.testing.assert_allclose(A @ Gk, np.eye(3), atol=0.03)
        # ... and the minimum-norm one: same directions as the Moore-Penrose inverse
        cos = np.sum(Gk * P, axis=0) / (np.linalg.norm(Gk, axis=0) * np.linalg.norm(P, axis=0))
        assert np.all(cos > 0.995), cos
        np.testing.assert_allclose(Gk, P, atol=0.05 * np.abs(P).max())


def test_learned_inverse_follows_the_data_statistics():
    # anisotropic joint-velocity data: the regression gives the covariance-weighted
    # right inverse S A^T (A S A^T)^-1, not the Moore-Penrose one
    sigma = np.array([1.0, 0.2, 0.6, 1.0, 0.3])
    A, G = _linear_map_learner(sigma, seed=1)
    S = np.diag(sigma**2)
    Gw = S @ A.T @ np.linalg.inv(A @ S @ A.T)
    P = np.linalg.pinv(A)
    for Gk in G:
        np.testing.assert_allclose(A @ Gk, np.eye(3), atol=0.03)
        assert np.linalg.norm(Gk - Gw) < 0.1 * np.linalg.norm(Gw)
        assert np.linalg.norm(Gk - P) > 3 * np.linalg.norm(Gk - Gw)


def test_learned_inverse_of_the_arm_near_a_posture(arm):
    # isotropic joint velocities in a small neighbourhood of THETA0, measured through the
    # arm (finite differences of mj_kinematics): G(THETA0) is the pseudo-inverse of the
    # arm's Jacobian there (the closed-form one of test_arm_jacobian_...)
    rng = np.random.default_rng(2)
    n, dt = 4000, 0.01
    theta = THETA0 + rng.uniform(-0.03, 0.03, (n, 4))
    thetad = rng.normal(size=(n, 4)) * 0.5
    th2 = np.stack([theta, theta + dt * thetad], axis=1)  # pairs of samples dt apart
    x2 = arm.position(th2.reshape(-1, 4)).reshape(n, 2, 3)
    tm, qd, xd, xm = (np.concatenate(a) for a in zip(
        *(velocity_samples(th2[i], x2[i], dt) for i in range(n)), strict=True))  # fmt: skip
    learner = LearnedInverseKinematics(4, learn_forward=False)
    learner.update(tm, qd, xd, xm)
    G = np.stack([learner.joint_velocity(THETA0, e) for e in np.eye(3)], axis=1)
    P = np.linalg.pinv(arm.jacobian(THETA0))
    cos = np.sum(G * P, axis=0) / (np.linalg.norm(G, axis=0) * np.linalg.norm(P, axis=0))
    assert np.all(cos > 0.999), cos
    np.testing.assert_allclose(arm.jacobian(THETA0) @ G, np.eye(3), atol=0.02)


def test_update_rejects_bad_shapes():
    learner = LearnedInverseKinematics(4, learn_forward=False)
    with pytest.raises(ValueError, match="xd"):
        learner.update(np.zeros((3, 4)), np.zeros((3, 4)), np.zeros((3, 2)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="posture"):
        LearnedInverseKinematics(4, posture=np.zeros(3))
    with pytest.raises(ValueError, match="posture_mode"):
        LearnedInverseKinematics(4, posture=np.zeros(4), posture_mode="magic")


def _random_motion(arm, minutes, seed=0, dt=0.02):
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, minutes * 60.0, dt)
    amp = joint_box(THETA0, 0.5, arm.lower, arm.upper)
    return sinusoidal_joint_motion(t, center=THETA0, amplitude=amp, rng=rng)[0]


def test_tracking_error_decreases_with_training(arm):
    path = small_figure8(arm)
    motion = _random_motion(arm, 2.0)
    learner = LearnedInverseKinematics(4, learn_forward=False)
    errors = []
    for chunk in (slice(0, 50), slice(50, 500), slice(500, None)):  # 1 s, 10 s, 2 min
        train_on_motion(arm, learner, motion[chunk], dt=0.02)
        errors.append(track(arm, learner, path, theta0=THETA0, duration=8.0).rms())
    assert errors[0] > 1.5 * errors[1], errors
    assert errors[0] > 3 * errors[2], errors
    assert errors[2] < 0.005  # 5 mm on an 8 cm x 12 cm figure-8


def test_learning_from_scratch_while_tracking(arm):
    path = small_figure8(arm)
    # an untrained learner does not move the arm at all
    idle = track(
        arm, LearnedInverseKinematics(4, learn_forward=False), path, theta0=THETA0, duration=8.0
    )
    np.testing.assert_allclose(idle.theta, np.broadcast_to(THETA0, idle.theta.shape))
    learner = LearnedInverseKinematics(4, posture=THETA0)
    run = track(
        arm,
        learner,
        path,
        theta0=THETA0,
        duration=60.0,
        learn=True,
        update_every=4,
        exploration=Exploration(speed=0.3, seed=1),
    )
    assert learner.n_samples == 6000
    test = track(arm, learner, path, theta0=run.theta[-1], t0=run.t[-1], duration=8.0)
    assert test.rms() < 0.005
    assert idle.rms() > 10 * test.rms()


@pytest.mark.parametrize("mode", ["null_space", "learned"])
def test_preferred_posture_biases_the_inverse(arm, mode):
    path = small_figure8(arm)
    Jm = arm.jacobian(THETA0)
    n = np.linalg.svd(Jm)[2][-1]  # the arm's one redundant direction at THETA0
    posture = THETA0 + 0.4 * n
    motion = _random_motion(arm, 2.0)
    runs = {}
    for label, p in (("biased", posture), ("unbiased", None)):
        learner = LearnedInverseKinematics(4, posture=p, posture_mode=mode)
        train_on_motion(arm, learner, motion, dt=0.02)
        runs[label] = track(arm, learner, path, theta0=THETA0, duration=12.0)
    # the same criterion with the true Jacobian (pseudo-inverse + null-space term)
    runs["reference"] = track(
        arm,
        JacobianPseudoInverse(arm, posture=posture, posture_gain=1.0),
        path,
        theta0=THETA0,
        duration=12.0,
    )
    last = runs["biased"].t >= 8.0  # the last cycle
    dist = {k: np.linalg.norm(r.theta[last] - posture, axis=1).mean() for k, r in runs.items()}
    assert np.linalg.norm(THETA0 - posture) == pytest.approx(0.4)
    # the biased arm moves towards the preferred posture, as far as the ideal does ...
    assert dist["biased"] < 0.5 * dist["unbiased"], dist
    assert dist["biased"] < dist["reference"] + 0.05, dist
    # ... the unbiased one stays where the data put it (it started 0.4 rad away)
    assert dist["unbiased"] > 0.3, dist
    # ... while the hand still draws the 8
    assert runs["biased"].rms() < 0.01
    assert runs["biased"].rms(t_from=4.0) < 0.006


def test_figure3_protocol_on_the_small_arm(arm):
    path = small_figure8(arm)
    res = figure3_experiment(arm, path, theta0=THETA0, random_minutes=1.0, extra_seconds=8.0,
                             scratch_minutes=1.0, test_every=30.0, test_cycles=1,
                             learner_params={"posture": THETA0})  # fmt: skip
    s = res.summary()
    assert len(s["rms_from_scratch_by_minute_m"]) == 1
    assert [t for t, _ in s["rms_from_scratch_curve_m"]] == pytest.approx([30.0, 60.0])
    assert s["rms_from_scratch_curve_m"][-1][1] == s["rms_from_scratch_by_minute_m"][0]
    # (b)'s test continues where its learning ended, on the path's clock
    np.testing.assert_allclose(res.after_figure8.theta[0], res.figure8_learning.theta[-1])
    assert res.after_figure8.t[0] == pytest.approx(8.0)
    # the learning run of (c) is the minutes joined, without repeated samples
    assert res.from_scratch.t.size == 6001
    assert np.all(np.diff(res.from_scratch.t) > 0)
    for key in ("rms_after_random_m", "rms_after_figure8_m"):
        assert 0 < s[key] < 0.01
        # the in-plane and out-of-plane parts add up (Pythagoras) to the error
        i, o = s[key.replace("_m", "_in_plane_m")], s[key.replace("_m", "_out_of_plane_m")]
        assert i**2 + o**2 == pytest.approx(s[key] ** 2, rel=1e-9)
    # the split along the figure's normal, computed by hand
    n = np.cross(path.horizontal, path.vertical)
    e = res.after_random.x - res.after_random.x_des
    assert s["rms_after_random_out_of_plane_m"] == pytest.approx(np.sqrt(np.mean((e @ n) ** 2)))
    with pytest.raises(ValueError, match="normal"):
        res.after_random.plane_rms([1.0, 1.0, 0.0])
    assert s["rms_from_scratch_by_minute_m"][0] < 0.01
    assert s["rfs"] > 0 and s["rfs_from_scratch"] > 0
    with pytest.raises(ValueError, match="test_every"):
        figure3_experiment(arm, path, theta0=THETA0, random_minutes=0.1, extra_seconds=1.0,
                           scratch_minutes=0.1, test_every=25.0)  # fmt: skip


def test_shared_fields_learn_the_inverse_in_the_forward_models_fields(arm):
    """With shared_fields, the inverse's RFs are the forward model's (same centres, metric)."""
    rng = np.random.default_rng(5)
    t = np.arange(0.0, 40.0, 0.02)
    amp = joint_box(THETA0, 0.3, arm.lower, arm.upper)
    theta, _ = sinusoidal_joint_motion(t, center=THETA0, amplitude=amp, rng=rng)
    shared = LearnedInverseKinematics(arm.n_joints, shared_fields=True)
    train_on_motion(arm, shared, theta, dt=0.02)
    assert shared.forward is not None
    fwd, inv = shared.forward.local_models(0), shared.inverse.local_models(arm.n_joints - 1)
    assert fwd.centers.shape[0] > 3
    np.testing.assert_array_equal(inv.centers, fwd.centers)
    np.testing.assert_array_equal(inv.D, fwd.D)
    np.testing.assert_array_equal(inv.n_data, fwd.n_data)
    # separate fields (the default) adapt their own metrics: the fields differ
    own = LearnedInverseKinematics(arm.n_joints)
    train_on_motion(arm, own, theta, dt=0.02)
    assert own.forward is not None
    a, b = own.forward.local_models(0), own.inverse.local_models(0)
    assert a.centers.shape != b.centers.shape or not np.array_equal(a.D, b.D)
    # the shared model is a local inverse as good as the one with its own fields
    # (0.28 vs 0.26 here: 0.3 rad of motion is far from linear within an RF)
    J = arm.jacobian(THETA0)

    def inverse_error(m):
        G = np.column_stack([m.joint_velocity(THETA0, e) for e in np.eye(3)])
        return np.abs(J @ G - np.eye(3)).max()

    assert inverse_error(shared) < min(0.35, inverse_error(own) + 0.05)
    with pytest.raises(ValueError, match="shared_fields"):
        LearnedInverseKinematics(3, shared_fields=True, learn_forward=False)


def test_affine_local_inverse_regression_input():
    """``[u, (theta - theta_ref) (x) u]``: joint j's block is ``(theta_j - ref_j) u``."""
    ref = np.array([0.1, -0.2, 0.3])
    learner = LearnedInverseKinematics(3, posture=ref, local_inverse="affine")
    th = np.array([[0.5, 0.0, -0.1], [0.1, -0.2, 0.3]])
    u = np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])
    U = learner._regression_input(th, u)
    d = th[0] - ref
    np.testing.assert_allclose(U[0], np.concatenate([u[0], d[0] * u[0], d[1] * u[0], d[2] * u[0]]))
    np.testing.assert_allclose(U[1], np.concatenate([u[1], np.zeros(9)]))  # at the reference
    const = LearnedInverseKinematics(3, posture=ref)  # the default
    np.testing.assert_array_equal(const._regression_input(th, u), u)
    learned = LearnedInverseKinematics(
        3, posture=ref, posture_mode="learned", local_inverse="affine"
    )
    np.testing.assert_allclose(learned._regression_input(th, u)[:, 12:], ref - th)
    with pytest.raises(ValueError, match="local_inverse"):
        LearnedInverseKinematics(3, local_inverse="quadratic")


def test_affine_local_inverse_follows_a_varying_jacobian():
    """A Jacobian that varies within the field: the affine local inverse stays a right
    inverse, J(theta) G(theta) = I + O(|theta|^2), where the constant one errs by O(|theta|).

    x = A theta + 0.5 [theta^T Q_i theta]_i, J(theta) = A + [theta^T Q_i]_i; one wide
    field (``init_D`` 1, no metric learning) sees isotropic joint velocities over
    |theta_j| <= 0.2 rad.
    """
    rng = np.random.default_rng(3)
    A = np.array(
        [[0.3, -0.2, 0.1, 0.4, 0.0], [0.1, 0.5, -0.3, 0.0, 0.2], [-0.2, 0.1, 0.4, 0.1, -0.3]]
    )
    Q = rng.normal(size=(3, 5, 5)) * 0.2
    Q = 0.5 * (Q + Q.transpose(0, 2, 1))

    def jac(th):
        return A + np.einsum("j,ijk->ik", th, Q)

    n = 8000
    theta = rng.uniform(-0.2, 0.2, (n, 5))
    thetad = rng.normal(size=(n, 5)) * 0.5
    xd = np.einsum("nij,nj->ni", np.stack([jac(t) for t in theta]), thetad)
    x = theta @ A.T + 0.5 * np.einsum("nj,ijk,nk->ni", theta, Q, theta)
    params = {"init_D": 1.0, "update_D": False}
    errors = {}
    for kind in ("affine", "constant"):
        learner = LearnedInverseKinematics(
            5, learn_forward=False, inverse_params=params, local_inverse=kind
        )
        for i in range(0, n, 1000):
            s = slice(i, i + 1000)
            learner.update(theta[s], thetad[s], xd[s], x[s])
        probes = rng.uniform(-0.15, 0.15, (20, 5))
        errors[kind] = max(
            np.abs(
                jac(p) @ np.column_stack([learner.joint_velocity(p, e) for e in np.eye(3)])
                - np.eye(3)
            ).max()
            for p in probes
        )
    assert errors["constant"] > 0.05, errors
    assert errors["affine"] < 0.25 * errors["constant"], errors


def test_figure8_minute_with_the_affine_local_inverse(arm):
    """Figure 3b on the small arm: on-line learning on the figure-8 lowers the in-plane
    error of the affine local inverse (5x or more here) and ends well below the constant
    one's (0.16 vs 0.44 mm here)."""
    path = small_figure8(arm)
    runs = {}
    for kind in ("affine", "constant"):
        res = figure3_experiment(arm, path, theta0=THETA0, random_minutes=1.0,
                                 extra_seconds=20.0, scratch_minutes=0.5, test_every=30.0,
                                 test_cycles=1,
                                 learner_params={"posture": THETA0, "local_inverse": kind})  # fmt: skip
        runs[kind] = res.summary()
    a = runs["affine"]
    assert a["rms_after_figure8_in_plane_m"] < 0.2 * a["rms_after_random_in_plane_m"], a
    assert a["rms_after_figure8_m"] < 0.6 * runs["constant"]["rms_after_figure8_m"], runs
