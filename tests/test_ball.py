"""The court, the net and the ball's flight with air drag."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from dmp_lwppr.sim import humanoid as sim
from dmp_lwppr.tennis import ball, court


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return sim.load_humanoid()


def _geom_box(model, name):
    g = model.geom(name)
    return np.asarray(g.pos), np.asarray(g.size)


def test_court_lines_have_itf_dimensions(model):
    # outer edges of the lines, measured from the geoms
    p, s = _geom_box(model, "line_baseline_near")
    near = p[0] - s[0]
    p, s = _geom_box(model, "line_baseline_far")
    far = p[0] + s[0]
    assert far - near == pytest.approx(23.77, abs=1e-9)
    assert (near, far) == pytest.approx((court.NEAR_BASELINE_X, court.FAR_BASELINE_X))
    for side, sign in (("left", 1), ("right", -1)):
        p, s = _geom_box(model, f"line_singles_{side}")
        assert sign * p[1] + s[1] == pytest.approx(8.23 / 2)
        p, s = _geom_box(model, f"line_doubles_{side}")
        assert sign * p[1] + s[1] == pytest.approx(10.97 / 2)
    p, s = _geom_box(model, "line_service_far")
    assert p[0] + s[0] - court.NET_X == pytest.approx(6.40)
    # drawn only: no line can touch the ball
    assert (
        model.geom("line_baseline_far").contype == model.geom("line_baseline_far").conaffinity == 0
    )


def test_net_height_centre_posts_and_collision_spans(model):
    assert court.net_height(0.0) == pytest.approx(0.914)
    assert court.net_height(court.POST_Y) == pytest.approx(1.07)
    assert court.net_height(7.0) == 0.0
    spans = [model.geom(f"net_{i}") for i in range(8)]
    tops = np.array([g.pos[2] + g.size[2] for g in spans])
    ys = np.array([g.pos[1] for g in spans])
    # each span is within 4 cm of the cord over it; the spans cover post to post
    assert np.abs(tops - court.net_height(ys)).max() < 0.04
    assert min(g.pos[1] - g.size[1] for g in spans) == pytest.approx(-court.POST_Y)
    assert max(g.pos[1] + g.size[1] for g in spans) == pytest.approx(court.POST_Y)


def test_in_court_and_target_checks():
    assert court.in_singles_court(court.to_world((11.885, 4.115)))
    assert not court.in_singles_court(court.to_world((11.9, 0.0)))
    assert not court.in_singles_court(court.to_world((5.0, -4.2)))
    assert not court.in_singles_court(court.to_world((-0.1, 0.0)))
    np.testing.assert_allclose(court.to_court(court.to_world((3.0, -1.0))), (3.0, -1.0))
    with pytest.raises(ValueError, match="outside the opponent's singles court"):
        court.check_target((13.0, 0.0))
    with pytest.raises(ValueError, match="two finite numbers"):
        court.check_target((1.0, float("nan")))


def test_drag_constant_and_terminal_velocity():
    # k = rho Cd pi r^2 / (2 m)
    assert ball.DRAG_K == pytest.approx(1.2 * 0.55 * np.pi * 0.033**2 / (2 * 0.057))
    np.testing.assert_allclose(
        ball.drag_force([30.0, 0.0, 0.0]), [-0.057 * ball.DRAG_K * 900, 0, 0]
    )
    # free fall with quadratic drag: v(t) = v_t tanh(g t / v_t), v_t = sqrt(g / k)
    f = ball.predict_flight([0.0, 0.0, 200.0], [0.0, 0.0, 0.0], max_time=3.0)
    v_t = np.sqrt(9.81 / ball.DRAG_K)
    for t in (0.5, 1.0, 2.5):
        k = int(round(t / 1e-3))
        assert -f.vel[k, 2] == pytest.approx(v_t * np.tanh(9.81 * t / v_t), rel=2e-3)


def test_predictor_agrees_with_mujoco_before_any_contact():
    p0, v0 = np.array([0.4, -0.75, 1.0]), np.array([26.0, 1.0, 5.0])
    fast = ball.predict_flight(p0, v0)
    mj = ball.simulate_flight(p0, v0, fast.t[-1])
    n = len(fast.t) - 1  # the last predicted sample is the first below z = r
    np.testing.assert_allclose(mj.pos[:n], fast.pos[:n], atol=1e-9)
    # drag matters: without it the same shot flies more than 5 m farther
    vac = ball.simulate_flight(p0, v0, 2.0, drag=False)
    with_drag = ball.flight_outcome(mj.t, mj.pos).landing
    assert ball.flight_outcome(vac.t, vac.pos).landing is None or (
        ball.flight_outcome(vac.t, vac.pos).landing[0] > with_drag[0] + 5.0
    )


def test_net_stops_a_low_ball_and_a_high_one_lands_in():
    start = [0.4, -0.75, 1.0]
    low = ball.simulate_flight(start, [28.0, 0.0, 1.0], 2.0)
    out = ball.flight_outcome(low.t, low.pos)
    assert not out.net_clear and not out.in_court and out.landing is None
    assert low.pos[:, 0].max() < court.NET_X  # stopped by the net, came back
    high = ball.simulate_flight(start, [20.0, 0.5, 6.0], 2.0)
    out = ball.flight_outcome(high.t, high.pos)
    assert out.net_clear and out.in_court and out.net_margin > 1.0
    # landing point: where the ball centre comes down to z = r, beyond the net
    k = int(np.argmax((high.pos[:, 0] > court.NET_X) & (high.pos[:, 2] <= ball.BALL_RADIUS)))
    assert np.linalg.norm(high.pos[k, :2] - out.landing) < 0.03
    long = ball.simulate_flight(start, [30.0, 0.0, 8.0], 3.0)
    assert not ball.flight_outcome(long.t, long.pos).in_court  # beyond the baseline


def test_flight_outcome_of_a_straight_path():
    t = np.linspace(0.0, 1.0, 101)
    x = 10.0 + 10.0 * t
    z = 2.0 - 2.0 * t  # crosses the net at t = 0.2885 at z = 1.42, lands at t ~ 0.98
    pos = np.stack([x, np.zeros_like(t), z], 1)
    out = ball.flight_outcome(t, pos)
    assert out.net_clear
    assert out.net_margin == pytest.approx(2.0 - 0.2885 * 2.0 - 0.033 - 0.914, abs=1e-6)
    assert out.landing[0] == pytest.approx(10.0 + 10.0 * (2.0 - 0.033) / 2.0, abs=1e-9)
    assert out.landing_time == pytest.approx((2.0 - 0.033) / 2.0, abs=1e-9)


def test_run_trajectory_flies_an_incoming_ball_with_drag_like_the_ball_model(model):
    from dmp_lwppr.primitive.trajectory import Trajectory

    t = np.linspace(0.0, 0.3, 4)
    z = np.zeros((4, 1))
    still = Trajectory(t=t, y=z, yd=z, ydd=z, joint_names=("r_elbow",))
    flight = ball.simulate_flight([20.0, 2.0, 1.0], [-20.0, 0.0, 3.0], 1.0)
    incoming = ball.IncomingBall(flight, start_index=200, timestep=model.opt.timestep)
    res = sim.run_trajectory(still, ball=incoming, model=model, extra_time=0.0)
    n = len(res.t)
    np.testing.assert_allclose(res.ball_pos, flight.pos[200 : 200 + n], atol=1e-9)
    np.testing.assert_allclose(incoming.position(res.t), flight.pos[200 : 200 + n], atol=1e-12)


def test_scene_markers_are_validated(model):
    from dmp_lwppr.viz import SceneReplay

    t = np.array([0.0, 0.1])
    qpos = np.repeat(model.qpos0[None], 2, axis=0)
    sc = SceneReplay(model=model, t=t, qpos=qpos, static_paths={"flight": np.zeros((5, 3))},
                     static_points={"target": [[20.0, 0.0, 0.02]]})  # fmt: skip
    assert sc.static_points["target"].shape == (1, 3)
    with pytest.raises(ValueError, match=r"static_paths\['flight'\]: expected shape \(N, 3\)"):
        SceneReplay(model=model, t=t, qpos=qpos, static_paths={"flight": np.zeros((5, 2))})
    with pytest.raises(ValueError, match="distinct"):
        SceneReplay(model=model, t=t, qpos=qpos, static_paths={"a": np.zeros((2, 3))},
                    static_points={"a": np.zeros((1, 3))})  # fmt: skip
