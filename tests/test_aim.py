"""The ball machine, the aiming planner and the main job's returns."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

from dmp_lwppr.primitive.dmp import Primitive
from dmp_lwppr.recording.demonstration import Demonstration
from dmp_lwppr.sim import humanoid as sim
from dmp_lwppr.sim import model as sim_model
from dmp_lwppr.tennis import aim, ball, court, machine
from dmp_lwppr.tennis.showcase import demo_path


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return sim.load_humanoid()


@pytest.fixture(scope="module")
def demo() -> Demonstration:
    return Demonstration.load(demo_path())


@pytest.fixture(scope="module")
def prim(demo) -> Primitive:
    return Primitive.fit(demo.t, demo.positions, joint_names=demo.joint_names)


def _contact(demo) -> np.ndarray:
    return np.array([demo.metadata[f"contact_{a}"] for a in "xyz"])


@pytest.fixture(scope="module")
def feed(demo) -> machine.Feed:
    return machine.feed_ball(_contact(demo) + (0.05, 0.2, 0.1), 6.0)


# -- restitution --------------------------------------------------------------------------


def test_restitution_closed_form_and_calibration_recovers_it():
    r = aim.Restitution(e=0.4, alpha=0.7)
    n = np.array([1.0, 0.0, 0.0])
    # a ball thrown at a still face comes back at e times its normal speed
    np.testing.assert_allclose(r.outgoing(np.array([-10.0, 0, 0]), np.zeros(3), n), [4.0, 0, 0])
    # a face moving at v: v_out = (1 + e) v + e |v_in| along n; tangential part kept by alpha
    out = r.outgoing(np.array([-8.0, 2.0, 0.0]), np.array([20.0, 0.0, 3.0]), n)
    np.testing.assert_allclose(out, [20 + 0.4 * 28, 0.7 * 2.0, 3.0 - 0.7 * 3.0])
    rng = np.random.default_rng(0)
    samples = []
    for _ in range(6):
        v_b, v_r = rng.normal(0, 10, 3), rng.normal(0, 10, 3)
        normal = rng.normal(size=3)
        samples.append((v_b, v_r, normal, r.outgoing(v_b, v_r, normal)))
    fit, rms = aim.calibrate_restitution(samples)
    assert fit.e == pytest.approx(0.4) and fit.alpha == pytest.approx(0.7) and rms < 1e-9
    with pytest.raises(ValueError, match="two impacts"):
        aim.calibrate_restitution(samples[:1])


# -- the affine swing ---------------------------------------------------------------------


def test_affine_swing_matches_the_rollout_at_new_goals_and_starts(prim, model):
    swing = aim.AffineSwing(prim, aim.AIM_JOINTS)
    rng = np.random.default_rng(1)
    amp = swing.amplitude
    dg = rng.uniform(-0.1, 0.1, len(swing.sel))
    ds = rng.uniform(-0.1, 0.1, len(swing.sel))
    ok = np.isnan(amp) | (1 + (dg - ds) / amp > 0.5)  # same amplitude sign: affine
    dg, ds = np.where(ok, dg, 0.0), np.where(ok, ds, 0.0)
    goal, start = swing.goal.copy(), swing.start.copy()
    goal[swing.sel] += dg
    start[swing.sel] += ds
    kappa = 1.04
    ref = prim.rollout(goal=goal, start=start, speed=kappa)
    for k in (40, 150, 200):  # compare on the speed-1 samples
        q, qd = swing.state(swing.t[k], dg, ds, kappa)
        np.testing.assert_allclose(q, ref.y[k], atol=1e-9)
        np.testing.assert_allclose(qd, ref.yd[k], atol=1e-6)
    np.testing.assert_allclose(swing.path(dg, ds, step=1), ref.y[:, swing.sel], atol=1e-9)


# -- the ball machine ---------------------------------------------------------------------


def test_machine_ball_bounces_where_asked_and_passes_the_contact_point(demo, feed):
    asked = _contact(demo) + (0.05, 0.2, 0.1)
    np.testing.assert_allclose(feed.requested, asked)
    assert feed.miss < 0.1 and np.linalg.norm(feed.contact_point - asked) == pytest.approx(
        feed.miss
    )
    # it bounces in front of the player, near the distance asked (the searches trade it
    # against the contact point when both cannot be met)
    assert 4.0 < machine._touchdown_x(feed.flight) - asked[0] < 8.0
    assert abs(feed.bounce[0] - machine._touchdown_x(feed.flight)) < 0.15  # it slides
    assert court.NEAR_BASELINE_X < feed.bounce[0] < court.NET_X  # in the player's half
    # the flight starts at the machine and is MuJoCo's (drag, bounce): replaying it from
    # the sample after the bounce reproduces it
    np.testing.assert_allclose(feed.flight.pos[0], machine.MOUTH)
    k = int(np.searchsorted(feed.flight.t, feed.contact_time)) - 200
    again = ball.simulate_flight(feed.flight.pos[k], feed.flight.vel[k], 0.2,
                                 angvel=feed.flight.angvel[k])  # fmt: skip
    np.testing.assert_allclose(again.pos, feed.flight.pos[k : k + 201], atol=1e-9)
    v = feed.flight.state_at(feed.contact_time)[1]
    assert v[0] < -5.0  # coming at the player
    with pytest.raises(ValueError, match="out of the machine's reach"):
        machine.feed_ball(_contact(demo) + (0.0, 0.0, 3.0), 6.0)


# -- the planner and the simulated return ---------------------------------------------------


def test_planned_return_clears_the_net_and_lands_near_the_target(demo, prim, model, feed):
    target = court.to_world((7.0, -1.5))
    t_c = demo.metadata["contact_time"]
    plan = aim.plan_return(prim, feed, target, contact_time=t_c, model=model)
    # the plan: ball on the face, predicted landing near the target, a club swing
    assert plan.face_miss < 0.01
    assert np.linalg.norm(plan.landing - target) < 0.5 and plan.net_margin > 0.1
    assert np.linalg.norm(plan.racket_velocity) >= 20.5
    rng = sim_model.joint_ranges(model, plan.trajectory.joint_names)
    assert np.all(plan.trajectory.y >= rng[:, 0]) and np.all(plan.trajectory.y <= rng[:, 1])
    # the simulation (restitution model only, no rehearsal)
    res = sim.run_trajectory(plan.trajectory, ball=plan.incoming, model=model, follow_ball=2.5)
    assert res.contact is not None and res.contact.geom == sim.STRINGS_GEOM
    assert abs(res.contact.time - plan.contact_time) < 0.005
    assert np.linalg.norm(res.contact.racket_velocity) > 20.0
    assert res.outcome.net_clear and res.outcome.in_court
    assert np.linalg.norm(res.outcome.landing - target) < 3.0
    # the incoming ball is the machine's until the contact
    k = int(round((res.contact.time - 0.01) / model.opt.timestep))
    np.testing.assert_allclose(res.ball_pos[k], plan.incoming.position(res.t[k]), atol=1e-6)


def test_rehearsal_does_not_land_farther_from_the_target(demo, prim, model, feed):
    target = court.to_world((7.0, -1.5))
    t_c = demo.metadata["contact_time"]
    plan0, res0, n0 = aim.plan_and_rehearse(prim, feed, target, contact_time=t_c, model=model,
                                            rehearsals=0)  # fmt: skip
    plan1, res1, n1 = aim.plan_and_rehearse(prim, feed, target, contact_time=t_c, model=model,
                                            rehearsals=1)  # fmt: skip
    assert (n0, n1) == (1, 2)
    err0 = np.linalg.norm(res0.outcome.landing - target)
    err1 = np.linalg.norm(res1.outcome.landing - target)
    assert err1 <= err0


# -- the main job -------------------------------------------------------------------------


def test_showcase_run_writes_the_court_the_flights_and_the_rates(tmp_path):
    from test_viz import read_rrd

    from dmp_lwppr.tennis import showcase

    try:
        summary = showcase.run(tmp_path, n_balls=1, seed=0, rehearsals=0, progress=None)
    except mujoco.FatalError as exc:  # pragma: no cover - no GL on this machine
        pytest.skip(f"no OpenGL context: {exc}")
    saved = json.loads((tmp_path / "summary.json").read_text())
    for key in ("in_court_rate", "net_clear_rate", "landing_error_m", "racket_speed_mps",
                "ball_exit_speed_mps", "hit_rate"):  # fmt: skip
        assert key in saved and saved[key] == summary[key]
    assert saved["balls"][0]["hit"] and saved["target_m"] == list(court.DEFAULT_TARGET)
    table = showcase.format_summary(summary)
    assert "in the opponent's singles court" in table and "mean landing error" in table
    from PIL import Image

    assert Image.open(tmp_path / "filmstrip.png").size == (1920, 960)
    logged = read_rrd(tmp_path / "forehand.rrd")
    root = "/world/return_1"
    assert f"{root}/bodies/world/net_mesh_3" in logged  # the court and the net are drawn
    assert f"{root}/markers/aimed_target" in logged and f"{root}/markers/ball_1" in logged
    assert f"{root}/markers/landing" in logged


# -- goal intervals and the summary figures (pure functions) -----------------------------


def test_goal_intervals_keep_the_whole_movement_inside_the_range():
    from dmp_lwppr.tennis.goals import goal_intervals

    rng = np.random.default_rng(3)
    a = rng.uniform(-0.5, 0.5, size=(40, 4))
    b = rng.uniform(-1.5, 1.5, size=(40, 4))
    b[:, 3] = 0.0  # a joint the goal does not move: unbounded
    lo, hi = np.full(4, -1.0), np.full(4, 1.0)
    iv = goal_intervals(a, b, lo, hi)
    assert np.all(np.isinf(iv[3])) and iv[3, 0] < 0 < iv[3, 1]
    for j in range(3):
        assert iv[j, 0] <= 0.0 <= iv[j, 1]  # a(t) itself is inside
        for dg in np.linspace(iv[j, 0], iv[j, 1], 7):
            q = a[:, j] + b[:, j] * dg
            assert np.all(q >= lo[j] - 1e-12) and np.all(q <= hi[j] + 1e-12)
        # just outside either end, some sample leaves the range
        for dg in (iv[j, 0] - 1e-6, iv[j, 1] + 1e-6):
            q = a[:, j] + b[:, j] * dg
            assert np.any(q < lo[j]) or np.any(q > hi[j])


def test_summary_rates_and_the_shown_ball():
    from dmp_lwppr.tennis.summary import rates, shown_ball

    def rec(off, hit, inside, err):
        return {"contact_offset_m": off, "hit": hit, "net_clear": inside, "in_court": inside,
                "landing_error_m": err, "racket_speed_mps": 20.0 if hit else None,
                "ball_exit_speed_mps": 30.0 if hit else None}  # fmt: skip

    balls = [rec([0.0, 0.1, 0.0], True, True, 1.0), rec([0.0, 0.5, 0.0], True, False, 3.0),
             rec([0.0, 0.9, 0.0], False, False, None), rec([0.3, 0.0, 0.0], True, True, 2.0)]  # fmt: skip
    r = rates(balls)
    assert r["hit_rate"] == 0.75 and r["in_court_rate"] == 0.5
    assert r["landing_error_m"] == pytest.approx(2.0)  # over the three that landed
    assert shown_ball(balls) == 3  # the in-court ball farthest from the demonstrated contact
    assert shown_ball([balls[1], balls[2]]) == 0  # no ball in: the farthest hit
    assert shown_ball([balls[2]]) == 0
    assert rates([balls[2]])["landing_error_m"] is None
