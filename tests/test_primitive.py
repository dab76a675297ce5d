"""Movement primitives (eq. 9 per joint): every property of docs/formulation.md section 3."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from scipy.integrate import cumulative_trapezoid, solve_ivp
from scipy.interpolate import make_interp_spline

from dmp_lwppr import FileFormatError, Primitive
from dmp_lwppr.experiments import synthetic
from dmp_lwppr.primitive.derivatives import smooth
from dmp_lwppr.primitive.dmp import ForcingTable

HYP = settings(
    max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


def _rms_over_range(prim: Primitive, t: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """Per-joint RMS error / range of a rollout at the demo's own goal and duration."""
    tr = prim.rollout()
    if tr.t.shape[0] == t.shape[0] and np.allclose(tr.t, t - t[0], atol=1e-9):
        y = tr.y
    else:  # uneven demo: a fine rollout interpolated at the demo's times
        tr = prim.rollout(dt=prim.tau / 2000)
        y = make_interp_spline(tr.t, tr.y, k=3)(np.clip(t - t[0], 0, tr.t[-1]))
    return np.sqrt(np.mean((y - Y) ** 2, axis=0)) / np.ptp(Y, axis=0)


@pytest.fixture(scope="module")
def suite():
    return synthetic.suite(seed=0)


@pytest.fixture(scope="module")
def fitted(suite):
    return {name: Primitive.fit(t, Y, names) for name, (t, Y, names) in suite.items()}


@pytest.fixture(scope="module")
def via(fitted):
    return fitted["via_points"]


# ---- reproduction ----------------------------------------------------------------------


@pytest.mark.parametrize("name", synthetic.DEMO_NAMES)
def test_reproduces_every_suite_demo_within_one_percent(fitted, suite, name):
    t, Y, _ = suite[name]
    err = _rms_over_range(fitted[name], t, Y)
    assert err.max() <= 0.01, f"{name}: worst joint RMS/range {err.max():.4f}"


def test_fast_segments_are_resolved():
    # sub-movements with one 0.12-0.2 s segment at 15-25 rad/s per joint, 1 mrad noise,
    # judged against the noise-free movement over the samples where a joint is fast
    t, Y, clean, names = synthetic.make_submovement_demo(500.0, seed=0)
    fast = np.abs(np.gradient(clean, t, axis=0)) > 5.0

    def fast_part_error(**kw):
        tr = Primitive.fit(t, Y, names, **kw).rollout()
        e = (tr.y - clean) / np.ptp(clean, axis=0)
        return max(np.sqrt(np.mean(e[fast[:, j], j] ** 2)) for j in range(Y.shape[1]))

    assert fast_part_error() <= 0.01
    # RFs of one hand-set width along the movement, as many as the density map makes:
    # 3 % off; the leave-out width (the default) narrows them until the segments are
    # resolved even without the map
    assert fast_part_error(rf_density=None, rf_width="fixed") > 0.02
    assert fast_part_error(rf_density=None) <= 0.01


def test_a_long_recording_keeps_its_fast_segments_and_its_start():
    # 6 s with the same 0.12-0.2 s fast segments: beyond time_scale = 2 s the bandwidth
    # and the RF widths stay those of 2 s in absolute time
    t, Y, clean, names = synthetic.make_submovement_demo(250.0, seed=0, duration=6.0)
    rng = np.ptp(clean, axis=0)

    def errors(**kw):
        prim = Primitive.fit(t, Y, names, **kw)
        tr = prim.rollout()
        worst = (np.sqrt(np.mean((tr.y - clean) ** 2, axis=0)) / rng).max()
        return worst, (np.abs(tr.y[0] - clean[0]) / rng).max()

    worst, start = errors()
    assert worst <= 0.003 and start <= 0.001
    worst, start = errors(time_scale=None)  # relative to the duration: 3 times wider
    assert worst > 0.004 and start > 0.002  # measured 0.60 % and 0.32 %


def test_reproduction_does_not_depend_on_the_joint_scale(suite):
    # The system is linear in y - y0, so a demonstration scaled by 1e-3 must be reproduced
    # with the same relative error. A regressor prior in absolute units breaks this: small
    # joints (an ankle moving 0.04 rad) were reproduced 34% off before per-joint scales.
    t, Y, names = suite["via_points"]
    y0 = Y[0]
    big = _rms_over_range(Primitive.fit(t, Y, names), t, Y)
    Ys = y0 + 1e-3 * (Y - y0)
    small = _rms_over_range(Primitive.fit(t, Ys, names), t, Ys)
    np.testing.assert_allclose(small, big, rtol=1e-4)


def test_reproduces_the_shipped_forehand_within_one_percent():
    from dmp_lwppr import Demonstration
    from dmp_lwppr.tennis.showcase import demo_path

    demo = Demonstration.load(demo_path())
    moving = np.ptp(demo.positions, axis=0) > 1e-6
    prim = Primitive.fit(demo.t, demo.positions[:, moving],
                         [n for n, m in zip(demo.joint_names, moving, strict=True) if m])  # fmt: skip
    err = _rms_over_range(prim, demo.t, demo.positions[:, moving])
    assert err.max() <= 0.01, f"worst joint RMS/range {err.max():.4f}"


def test_beginning_and_end_are_reproduced_too(fitted, suite):
    # v = 0 at the start and v -> 0 at the end make f = beta v weak there, and s is
    # compressed near s(0) and near 0: the first and last tenth are the hardest parts
    for name, (t, Y, _) in suite.items():
        prim = fitted[name]
        tr = prim.rollout(dt=prim.tau / 2000)
        y = make_interp_spline(tr.t, tr.y, k=3)(np.clip(t - t[0], 0, tr.t[-1]))
        m = t.shape[0]
        for part in (slice(0, m // 10), slice(m - m // 10, m)):
            err = np.sqrt(np.mean((y[part] - Y[part]) ** 2, axis=0)) / np.ptp(Y, axis=0)
            assert err.max() <= 0.015, f"{name} {part}: {err.max():.4f}"


def test_default_policies_follow_the_amplitude(fitted, suite):
    prim = fitted["out_and_back"]
    # the 4 out-and-back joints end where they start: fixed amplitude, the others scale
    assert prim.policies[:4] == ("fixed",) * 4
    assert prim.policies[4:] == ("proportional",) * 2
    np.testing.assert_allclose(np.abs(prim.amplitude[:4]), prim.range_of_motion[:4])


# ---- spatial invariance and translation ------------------------------------------------


@HYP
@given(
    scale=st.lists(st.floats(0.1, 3.0), min_size=7, max_size=7),
    shift=st.floats(-2.0, 2.0),
)
def test_new_goal_scales_proportional_joints(via, scale, shift):
    prop = np.array([p == "proportional" for p in via.policies])
    assert prop.sum() >= 5
    base = via.rollout()
    start = via.y0 + shift
    goal = start + np.asarray(scale) * (via.goal - via.y0)
    new = via.rollout(goal=goal, start=start)
    k = (goal - start) / (via.goal - via.y0)
    expect = k * (base.y - via.y0)
    got = new.y - start
    err = np.abs(got - expect)[:, prop].max(axis=0)
    size = np.abs(expect[:, prop]).max(axis=0)
    assert np.all(err <= 1e-9 * size)


@HYP
@given(shift=st.lists(st.floats(-3.0, 3.0), min_size=6, max_size=6))
def test_translation_shifts_the_trajectory(fitted, shift):
    prim = fitted["out_and_back"]  # fixed and proportional joints
    shift = np.asarray(shift)
    base = prim.rollout()
    moved = prim.rollout(goal=prim.goal + shift, start=prim.y0 + shift)
    np.testing.assert_allclose(
        moved.y - shift, base.y, rtol=0, atol=1e-9 * (1 + np.abs(shift).max())
    )
    np.testing.assert_allclose(moved.yd, base.yd, rtol=0, atol=1e-8)


def test_fixed_joint_keeps_its_shape_for_a_new_goal(fitted):
    prim = fitted["out_and_back"]
    j = 0
    assert prim.policies[j] == "fixed"
    base = prim.rollout(duration=3 * prim.tau)
    goal = prim.goal.copy()
    goal[j] += 0.3
    new = prim.rollout(goal=goal, duration=3 * prim.tau)
    np.testing.assert_allclose(new.states["v"][:, j], base.states["v"][:, j], atol=1e-12)
    np.testing.assert_allclose(new.states["f"][:, j], base.states["f"][:, j], atol=1e-12)
    assert abs(new.y[-1, j] - goal[j]) < 1e-3 * prim.range_of_motion[j]


# ---- temporal invariance ---------------------------------------------------------------


@HYP
@given(speed=st.floats(0.5, 3.0))
def test_speed_is_time_compression(via, speed):
    rng = np.ptp(via.rollout().y, axis=0)
    dt = via.tau / 600
    slow = via.rollout(dt=dt / 4, duration=via.tau)  # fine reference at speed 1
    fast = via.rollout(speed=speed, dt=dt)
    assert fast.tau == pytest.approx(via.tau / speed)
    ref = make_interp_spline(slow.t, slow.y, k=5)(fast.t * speed)
    assert np.all(np.abs(fast.y - ref).max(axis=0) <= 0.005 * rng)
    # velocities scale with the speed
    ref_yd = make_interp_spline(slow.t, slow.yd, k=5)(fast.t * speed)
    assert np.all(
        np.abs(fast.yd - speed * ref_yd).max(axis=0) <= 0.005 * speed * np.abs(ref_yd).max(axis=0)
    )


def test_speed_two_with_the_same_step_matches_every_other_sample(via):
    dt = via.tau / 400
    slow = via.rollout(dt=dt)
    fast = via.rollout(speed=2.0, dt=dt)
    assert len(fast) == len(slow.y[::2])
    rng = np.ptp(slow.y, axis=0)
    assert np.all(np.abs(fast.y - slow.y[::2][: len(fast)]).max(axis=0) <= 0.005 * rng)


def test_default_duration_and_step_follow_the_speed(via):
    tr = via.rollout(speed=2.0)
    n = via.demo_t.shape[0]
    assert tr.t.shape[0] == n
    assert tr.t[-1] == pytest.approx(via.tau / 2.0)


# ---- convergence and phase ------------------------------------------------------------


@HYP
@given(
    goal=st.lists(st.floats(-3, 3), min_size=7, max_size=7),
    start=st.lists(st.floats(-3, 3), min_size=7, max_size=7),
)
def test_converges_to_any_goal_from_any_start(via, goal, start):
    goal, start = np.asarray(goal), np.asarray(start)
    tr = via.rollout(goal=goal, start=start, duration=4 * via.tau)
    scale = np.maximum(np.abs(goal - start), via.range_of_motion)
    assert np.all(np.abs(tr.y[-1] - goal) <= 1e-3 * scale)
    f = tr.states["f"]
    assert np.all(np.abs(f[-1]) <= 1e-3 * np.abs(f).max(axis=0) + 1e-12)
    s = tr.states["s"]
    b = via.params["b"]
    np.testing.assert_allclose(s[0], b / (1 + b))
    assert np.all(np.diff(s, axis=0) <= 1e-15)


# ---- streaming and goal changes -------------------------------------------------------


def test_streaming_equals_rollout(via):
    dt = via.tau / 300
    tr = via.rollout(dt=dt)
    state = via.start()
    np.testing.assert_array_equal(state.y, tr.y[0])
    np.testing.assert_array_equal(state.yd, tr.yd[0])
    for i in range(1, len(tr)):
        y = state.step(dt)
        np.testing.assert_array_equal(y, tr.y[i])
    np.testing.assert_array_equal(state.yd, tr.yd[-1])
    np.testing.assert_array_equal(state.ydd, tr.ydd[-1])
    assert state.t == pytest.approx(tr.t[-1])


@HYP
@given(
    frac=st.floats(0.05, 0.9),
    scale=st.lists(st.floats(0.5, 2.0), min_size=7, max_size=7),
)
@example(  # failed the end-point bound on |ydd| (joint 2: the shrunk amplitude is stiff)
    frac=0.8984375, scale=[1.0, 1.0, 0.5, 1.0, 1.0, 1.0, 1.0]
)
@example(  # failed the former ratio property (joint 5: 9.93e-9 > 7.49e-9); found by search
    frac=0.2744241598256377,
    scale=[1.5712504368025833, 1.9463385036388325, 1.6441490843696562, 1.5641210538807677,
           1.5848100691515352, 1.7078391602464187, 0.9068204733798844],
)  # fmt: skip
def test_goal_change_mid_movement_is_continuous(via, frac, scale):
    dt = via.tau / 500
    states = [via.start() for _ in range(5)]  # 0: main; 1, 2: one step h; 3, 4: probes
    for _ in range(int(frac * 500)):
        for state in states:
            state.step(dt)
    assert not np.any(np.isnan(states[0].ydd))
    y_before, yd_before = states[0].y, states[0].yd
    new_goal = via.y0 + np.asarray(scale) * (via.goal - via.y0)
    for state in states:
        state.set_goal(new_goal)
    # the states are untouched: position and velocity are continuous at the switch
    np.testing.assert_array_equal(states[0].y, y_before)
    np.testing.assert_array_equal(states[0].yd, yd_before)
    # and right after it, y is C^1: over a step h, Taylor's theorem with the Lagrange
    # remainder bounds y(h) - y - h yd by h^2/2 max|ydd| and yd(h) - yd by h max|ydd|.
    # (A ratio test like "100x smaller step, 20x smaller change" is wrong: the goal change
    # makes ydd jump, and when h yd and h^2 ydd / 2 have opposite signs the change over
    # the longer step cancels, e.g. joint 3 at frac 0.49, scale 1.375.) M bounds |ydd|
    # over the step: its largest value sampled at 50 points of the step by a probe, times
    # 1.5 (ydd is smooth within the step; its end values alone are not enough: after a
    # shrinking goal the phase is stiff and ydd peaks inside the step, joint 2 at frac
    # 0.90, scale 0.5). atol: f, hence yd = a_y (f + z) / tau, jumps by ~w_cutoff where an
    # RF crosses the cutoff of eq. 8, a change ~h * that jump.
    ydd_after = np.abs(states[0].ydd)
    peak = via.rollout()
    peak_yd, peak_ydd = np.abs(peak.yd).max(axis=0), np.abs(peak.ydd).max(axis=0)
    for h, st_, probe in ((dt / 20, states[1], states[3]), (dt / 2000, states[2], states[4])):
        st_.step(h)
        sup = ydd_after.copy()
        for _ in range(50):
            probe.step(h / 50)
            sup = np.maximum(sup, np.abs(probe.ydd))
        M = 1.5 * sup + 1e-3 * peak_ydd
        jump = 1e-4 * peak_yd
        assert np.all(np.abs(st_.y - y_before - h * yd_before) <= h * h / 2 * M + h * jump)
        assert np.all(np.abs(st_.yd - yd_before) <= h * M + jump)
    for _ in range(4 * 500):
        states[0].step(dt)
    scale = np.maximum(via.range_of_motion, np.abs(new_goal - via.y0))
    assert np.all(np.abs(states[0].y - new_goal) <= 2e-3 * scale)


@pytest.mark.parametrize("shrink", [0.03, 1e-4])
def test_goal_change_that_shrinks_the_amplitude_stays_stable(via, shrink):
    # (g_c - r)^2 / A^2 becomes huge: the phase equation is stiff (explicit RK4 diverged)
    dt = via.tau / 500
    state = via.start()
    for _ in range(250):
        state.step(dt)
    goal = via.y0 + shrink * (via.goal - via.y0)
    state.set_goal(goal)
    for _ in range(2500):
        state.step(dt)
        assert np.all(np.isfinite(state.y)) and np.all(np.isfinite(state.yd))
        assert np.all((state.states["s"] >= 0) & (state.states["s"] <= 1))
    np.testing.assert_allclose(state.y, goal, atol=2e-3 * via.range_of_motion.max())


def test_perturbation_sets_the_state_and_is_recovered_from(via):
    state = via.start()
    for _ in range(100):
        state.step(via.tau / 500)
    y, yd = state.y + 0.1, state.yd - 0.5
    state.perturb(y=y, yd=yd)
    np.testing.assert_allclose(state.y, y, rtol=0, atol=1e-12)
    np.testing.assert_allclose(state.yd, yd, rtol=0, atol=1e-9)
    first = via.joint_names[0]
    state.perturb(y={first: 0.5})
    assert state.y[0] == 0.5 and np.allclose(state.y[1:], y[1:])
    while state.t < 3 * via.tau:
        state.step(via.tau / 200)
    np.testing.assert_allclose(state.y, via.goal, atol=1e-3 * np.abs(via.amplitude).max())
    with pytest.raises(ValueError, match="nope"):
        state.perturb(y={"nope": 1.0})


def test_set_goal_accepts_a_partial_dict(via):
    state = via.start()
    name = via.joint_names[2]
    state.set_goal({name: via.goal[2] + 0.5})
    assert state.goal[2] == pytest.approx(via.goal[2] + 0.5)
    np.testing.assert_array_equal(np.delete(state.goal, 2), np.delete(via.goal, 2))


def test_step_reports_consistent_derivatives(via):
    dt = via.tau / 2000
    tr = via.rollout(dt=dt)
    # yd is the derivative of y (central differences) and ydd integrates to yd
    yd_num = (tr.y[2:] - tr.y[:-2]) / (2 * dt)
    assert np.abs(yd_num - tr.yd[1:-1]).max() <= 1e-4 * np.abs(tr.yd).max()
    yd_int = tr.yd[0] + cumulative_trapezoid(tr.ydd, tr.t, axis=0, initial=0.0)
    assert np.all(np.abs(yd_int - tr.yd).max(axis=0) <= 1e-3 * np.abs(tr.yd).max(axis=0))


# ---- opposite goals ------------------------------------------------------------------


def _opposite_goal(prim: Primitive, j: int) -> np.ndarray:
    goal = prim.goal.copy()
    goal[j] = prim.y0[j] - 0.5 * (prim.goal[j] - prim.y0[j])
    return goal


def test_opposite_goal_default_keeps_the_shape_unflipped(via):
    j = 0
    assert via.policies[j] == "proportional"
    goal = _opposite_goal(via, j)
    base = via.rollout()
    tr = via.rollout(goal=goal, duration=4 * via.tau)
    assert tr.metadata["opposite_goal_fixed"] == via.joint_names[j]
    # same forcing term as the demonstration: the shape is not mirrored
    np.testing.assert_allclose(tr.states["f"][: len(base), j], base.states["f"][:, j], atol=1e-12)
    assert abs(tr.y[-1, j] - goal[j]) < 1e-3 * via.range_of_motion[j]


def test_opposite_goal_mirror_and_raise(suite):
    t, Y, names = suite["via_points"]
    mirror = Primitive.fit(t, Y, names, opposite_goal="mirror")
    j = 0
    goal = _opposite_goal(mirror, j)
    base = mirror.rollout()
    tr = mirror.rollout(goal=goal)
    np.testing.assert_allclose(tr.y[:, j] - mirror.y0[j], -0.5 * (base.y[:, j] - mirror.y0[j]),
                               rtol=0, atol=1e-9)  # fmt: skip
    raising = Primitive.fit(t, Y, names, opposite_goal="raise")
    with pytest.raises(ValueError, match=f"joint '{names[j]}' is proportional"):
        raising.rollout(goal=goal)
    with pytest.raises(ValueError, match="opposite_goal"):
        raising.start().set_goal(goal)


def test_policies_can_be_overridden(suite):
    t, Y, names = suite["via_points"]
    prim = Primitive.fit(t, Y, names, policies={names[1]: "fixed"})
    assert prim.policies[1] == "fixed"
    all_fixed = Primitive.fit(t, Y, names, policies="fixed")
    assert set(all_fixed.policies) == {"fixed"}
    err = _rms_over_range(all_fixed, t, Y)
    assert err.max() <= 0.01
    with pytest.raises(ValueError, match="policies: unknown joint name 'nope'"):
        Primitive.fit(t, Y, names, policies={"nope": "fixed"})
    with pytest.raises(ValueError, match=r"policies\['.*'\]: expected one of"):
        Primitive.fit(t, Y, names, policies={names[0]: "scaled"})


# ---- learning targets ----------------------------------------------------------------


def test_learning_targets_follow_the_formulation(via, suite):
    t, Y, _ = suite["via_points"]
    tg = via.learning_targets(t, Y)
    assert set(tg) >= {"t", "s", "r", "v", "x", "z", "f_target", "u"}
    p = via.params
    tau = t[-1] - t[0]
    sm = smooth(t, Y, bandwidth=p["bandwidth"], ends=p["ends"])
    np.testing.assert_allclose(via.y0, sm.y[0])
    np.testing.assert_allclose(via.goal, sm.y[-1])
    # 601 samples: the learning data are on 1000 evenly spaced times over the same span
    tl = tg["t"]
    np.testing.assert_allclose(tl, np.linspace(t[0], t[-1], 1000), rtol=0, atol=1e-12)
    # z integrated independently along the smoothed demonstration
    j = 3
    sol = solve_ivp(lambda tt, z: p["a_z"] * (p["b_z"] * (via.goal[j] - sm.spline(tt)[j]) - z) / tau,
                    (t[0], t[-1]), [0.0], t_eval=tl, rtol=1e-10, atol=1e-12)  # fmt: skip
    np.testing.assert_allclose(tg["z"][:, j], sol.y[0], atol=1e-7 * np.abs(sol.y[0]).max())
    yd = sm.spline(tl, 1)
    np.testing.assert_allclose(tg["f_target"], tau * yd / p["a_y"] - tg["z"], rtol=1e-12)
    # the kernel input: the inverse of the phase's equilibrium, a function of s alone
    s_eq = (
        p["b"] * np.exp(-2 * p["a_r"] * tg["u"]) / (1 + p["b"] * np.exp(-2 * p["a_r"] * tg["u"]))
    )
    np.testing.assert_allclose(s_eq, tg["s"], rtol=1e-12)
    # canonical states on the learning grid: closed form of v (critical damping)
    lam = p["a_v"] / 2
    ph = (tl - t[0]) / tau
    v = via.amplitude * lam**2 * ph[:, None] * np.exp(-lam * ph[:, None])
    np.testing.assert_allclose(tg["v"], v, atol=1e-7 * np.abs(v).max())
    # the regressors were fitted on exactly these data
    params = via.regressors[j].get_params()
    assert params["norm_u"] == np.abs(tg["v"][:, j]).max()
    assert params["norm_out"] == np.abs(tg["f_target"][:, j]).max()
    refit = type(via.regressors[j])(**params)
    refit.fit(tg["kernel_input"][:, j : j + 1], tg["f_target"][:, j], U=tg["v"][:, j : j + 1])
    q = np.linspace(0.05, 0.9, 7)[:, None]
    np.testing.assert_array_equal(refit.predict(q, U=q), via.regressors[j].predict(q, U=q))


def test_forcing_table_matches_regressor_predictions(via, suite):
    t, Y, _ = suite["via_points"]
    tg = via.learning_targets(t, Y)
    table = via.forcing_table
    f = table.evaluate(tg["s"], tg["v"])
    for j, reg in enumerate(via.regressors):
        pred = reg.predict(tg["kernel_input"][:, j : j + 1], U=tg["v"][:, j : j + 1])
        np.testing.assert_allclose(f[:, j], pred, rtol=1e-10, atol=1e-12)
    # and the integrator's f is the same function
    tr = via.rollout()
    f_kernel = table.evaluate(tr.states["s"], tr.states["v"])
    np.testing.assert_allclose(tr.states["f"], f_kernel, rtol=1e-12, atol=1e-12)


def test_kernel_input_is_the_density_map_of_the_phase_warp(via, suite):
    from dmp_lwppr.primitive.dmp import apply_density_map, phase_warp, rf_density_map

    t, Y, _ = suite["via_points"]
    tg = via.learning_targets(t, Y)
    p = via.params
    np.testing.assert_allclose(tg["u"], phase_warp(tg["s"], p["b"], p["a_r"]), rtol=1e-12)
    lo, step, values = via.density
    for j in range(via.n_joints):
        m_lo, m_step, m_values = rf_density_map(tg["u"][:, j], tg["f_target"][:, j],
                                                floor=p["rf_density"])  # fmt: skip
        assert (m_lo, m_step) == (lo[j], step[j])
        np.testing.assert_array_equal(m_values, values[j])
        x = apply_density_map(tg["u"][:, j], lo[j], step[j], values[j])
        np.testing.assert_array_equal(tg["kernel_input"][:, j], x)
    np.testing.assert_allclose(via.forcing_table.kernel_input(tg["s"]), tg["kernel_input"],
                               rtol=1e-12, atol=1e-12)  # fmt: skip


def test_density_map_is_steep_where_the_target_changes_quickly():
    from dmp_lwppr.primitive.dmp import apply_density_map, rf_density_map

    u = np.linspace(0.0, 1.0, 2001)
    f = np.tanh((u - 0.6) / 0.01) + 0.1 * u  # a fast change at 0.6 on a slow ramp
    lo, step, w = rf_density_map(u, f, floor=0.25)
    assert (lo, w[0], w[-1]) == (0.0, 0.0, 1.0)
    slope = np.diff(w) / step
    assert np.all(slope > 0)
    # densest at the fast change, up to 1 / floor = 4 times denser than on the ramp
    mid = lo + step * (np.arange(slope.size) + 0.5)
    assert abs(mid[np.argmax(slope)] - 0.6) <= step
    assert 3.0 < slope.max() / slope.min() <= 4.0
    # linear inside, linear extrapolation outside, infinities kept
    q = np.array([-0.1, 0.3, 1.2, np.inf])
    x = apply_density_map(q, lo, step, w)
    np.testing.assert_allclose(x[1], np.interp(0.3, lo + step * np.arange(w.size), w))
    np.testing.assert_allclose(x[0], -0.1 * (w[1] - w[0]) / step)
    np.testing.assert_allclose(x[2], 1.0 + 0.2 * (w[-1] - w[-2]) / step)
    assert x[3] == np.inf


def test_forcing_table_is_the_regressor_interface(via):
    table = ForcingTable.from_regressors(via.regressors)
    assert table.centers.shape[0] == via.n_joints
    assert np.all(table.nrf == [r.local_models(0).centers.shape[0] for r in via.regressors])


# ---- files -----------------------------------------------------------------------------


def test_save_load_rolls_out_bit_identically(fitted, tmp_path):
    prim = fitted["out_and_back"]
    path = tmp_path / "p.h5"
    prim.save(path)
    back = Primitive.load(path)
    assert back.joint_names == prim.joint_names
    assert back.policies == prim.policies
    assert back.tau == prim.tau
    goal = prim.goal + 0.1
    for kw in ({}, {"goal": goal, "speed": 1.7}):
        a, b = prim.rollout(**kw), back.rollout(**kw)
        np.testing.assert_array_equal(a.y, b.y)
        np.testing.assert_array_equal(a.ydd, b.ydd)
        for key in a.states:
            np.testing.assert_array_equal(a.states[key], b.states[key])


def test_load_rejects_bad_files(fitted, tmp_path):
    import h5py

    from dmp_lwppr.recording import _h5

    with pytest.raises(FileFormatError, match="no such file"):
        Primitive.load(tmp_path / "missing.h5")
    with _h5.atomic_write(tmp_path / "r.h5", "rollout", 1) as f:
        f.create_dataset("t", data=np.zeros(2))
    with pytest.raises(FileFormatError, match="expected a 'primitive'"):
        Primitive.load(tmp_path / "r.h5")
    path = tmp_path / "p.h5"
    fitted["fast"].save(path)
    with h5py.File(path, "a") as f:
        del f["joints/goal"]
    with pytest.raises(FileFormatError, match="joints/goal"):
        Primitive.load(path)
    fitted["fast"].save(path)
    with h5py.File(path, "a") as f:
        f["constants"].attrs["phase_input"] = "phi"
    with pytest.raises(FileFormatError, match=r"constants@phase_input' is 'phi'"):
        Primitive.load(path)
    fitted["fast"].save(path)
    with h5py.File(path, "a") as f:
        f["joints/density"][0, 5] = f["joints/density"][0, 4]
    with pytest.raises(FileFormatError, match="'/joints/density' must increase"):
        Primitive.load(path)


def test_every_constant_round_trips_through_a_file(suite, tmp_path):
    # one list (primitive.constants.CONSTANTS) drives fit, save and load: a value off its
    # default for each constant comes back from the file, and the rollout with it
    import h5py

    from dmp_lwppr.primitive.constants import CONSTANTS

    t, Y, names = suite["fast"]
    kw = {"a_z": 20.0, "b_z": 5.0, "a_y": 1.5, "a_s": 15.0, "a_r": 2.0, "b": 6.0, "a_v": 10.0,
          "b_v": 2.5, "max_step": 0.003, "amplitude_threshold": 0.3, "opposite_goal": "mirror",
          "bandwidth": 0.004, "ends": "free", "phase_input": "time", "rf_density": 0.3,
          "time_scale": None, "rf_width": "fixed"}  # fmt: skip
    assert set(kw) == {c.name for c in CONSTANTS}
    assert all(kw[c.name] != c.default for c in CONSTANTS if c.name != "phase_input")
    prim = Primitive.fit(t, Y, names, **kw)
    path = tmp_path / "p.h5"
    prim.save(path)
    with h5py.File(path, "r") as f:
        assert set(f["constants"].attrs) == set(kw)
    back = Primitive.load(path)
    assert {k: back.params[k] for k in kw} == kw
    np.testing.assert_array_equal(back.rollout().y, prim.rollout().y)
    with h5py.File(path, "a") as f:
        f["constants"].attrs["rf_density"] = 1.5
    with pytest.raises(FileFormatError, match=r"constants@rf_density' is 1.5, expected in"):
        Primitive.load(path)


def test_schema_1_files_load_with_the_phase_as_kernel_input(suite, tmp_path):
    # schema 1 had RFs on s itself and natural spline ends: such a file must roll out as
    # the primitive fitted with those options
    import h5py

    t, Y, names = suite["fast"]
    old = Primitive.fit(t, Y, names, phase_input="s", ends="free", rf_density=None)
    path = tmp_path / "v1.h5"
    old.save(path)
    with h5py.File(path, "a") as f:
        f.attrs["schema_version"] = np.int64(1)
        del f["constants"].attrs["ends"]
        del f["constants"].attrs["phase_input"]
        del f["constants"].attrs["rf_density"]
    back = Primitive.load(path)
    assert (back.params["phase_input"], back.params["ends"]) == ("s", "free")
    assert back.params["rf_density"] is None and back.density is None
    np.testing.assert_array_equal(back.rollout().y, old.rollout().y)


# ---- bad input ------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (
            lambda t, Y: (t, np.where(np.arange(Y.size).reshape(Y.shape) == 7, np.nan, Y)),
            "Y: non-finite",
        ),
        (lambda t, Y: (t[:4], Y[:4]), "at least 5 samples"),
        (lambda t, Y: (t[::-1], Y), "strictly increasing"),
        (lambda t, Y: (np.concatenate([t[:3], t[2:3], t[4:]]), Y), "strictly increasing"),
        (lambda t, Y: (t, Y[:-1]), "shape mismatch"),
        (lambda t, Y: (t[:, None], Y), "t: expected 1 dimension"),
    ],
)
def test_fit_rejects_bad_demonstrations(suite, make, match):
    t, Y, _ = suite["fast"]
    with pytest.raises(ValueError, match=match):
        Primitive.fit(*make(t, Y))


def test_fit_rejects_bad_names_and_params(suite):
    t, Y, names = suite["fast"]
    with pytest.raises(ValueError, match="joint_names: 1 names for 2 joints"):
        Primitive.fit(t, Y, ["a"])
    with pytest.raises(ValueError, match="duplicated"):
        Primitive.fit(t, Y, ["a", "a"])
    with pytest.raises(ValueError, match="unknown parameter"):
        Primitive.fit(t, Y, names, a_q=1.0)
    with pytest.raises(ValueError, match="a_s"):
        Primitive.fit(t, Y, names, a_s=-1.0)
    with pytest.raises(ValueError, match="opposite_goal"):
        Primitive.fit(t, Y, names, opposite_goal="flip")
    with pytest.raises(ValueError, match=r"ends: expected one of \('rest', 'free'\)"):
        Primitive.fit(t, Y, names, ends="clamped")
    with pytest.raises(ValueError, match="phase_input: expected one of"):
        Primitive.fit(t, Y, names, phase_input="p")
    for bad in (0.0, 1.5, "dense", True):
        with pytest.raises(ValueError, match="rf_density: expected None or a floor"):
            Primitive.fit(t, Y, names, rf_density=bad)
    with pytest.raises(ValueError, match="rf_density: needs phase_input='time'"):
        Primitive.fit(t, Y, names, phase_input="s", rf_density=0.25)
    with pytest.raises(ValueError, match="'gcv' is only available with ends='free'"):
        Primitive.fit(t, Y, names, bandwidth="gcv", ends="rest")
    assert Primitive.fit(t, Y, names, bandwidth="gcv").params["ends"] == "free"
    assert Primitive.fit(t, Y, names, phase_input="s").density is None


def test_rollout_rejects_bad_goals(fitted):
    prim = fitted["fast"]
    with pytest.raises(ValueError, match="goal: unknown joint name 'elbow'"):
        prim.rollout(goal={"elbow": 1.0})
    with pytest.raises(ValueError, match=r"goal: expected shape \(2,\)"):
        prim.rollout(goal=np.zeros(3))
    with pytest.raises(ValueError, match="start: non-finite"):
        prim.rollout(start=np.array([0.0, np.nan]))
    with pytest.raises(ValueError, match="speed"):
        prim.rollout(speed=0.0)
    with pytest.raises(ValueError, match="dt"):
        prim.rollout(dt=-1.0)
    with pytest.raises(ValueError, match="dt"):
        prim.start().step(float("nan"))


def test_learning_targets_reject_another_joint_count(via, suite):
    t, Y, _ = suite["fast"]
    with pytest.raises(ValueError, match="Y: has 2 joints, the primitive has 7"):
        via.learning_targets(t, Y)


def test_short_demo_is_learned_from_its_spline():
    # 5 samples at rest at both ends: the learning data are the spline through them on
    # LEARN_MIN evenly spaced times, so the forcing term is trained and the rollout passes
    # through the samples
    t = np.linspace(0.0, 1.0, 5)
    y = 3 * t**2 - 2 * t**3
    prim = Primitive.fit(t, y)
    assert prim.forcing_table.nrf[0] > 10
    tr = prim.rollout(duration=3.0, dt=0.25)
    np.testing.assert_allclose(tr.y[:5, 0], y, atol=2e-3)
    assert abs(tr.y[-1, 0] - prim.goal[0]) < 1e-3


def test_goal_dict_changes_only_named_joints(fitted):
    prim = fitted["fast"]
    name = prim.joint_names[1]
    a = prim.rollout(goal={name: prim.goal[1] + 0.2})
    b = prim.rollout()
    np.testing.assert_array_equal(a.y[:, 0], b.y[:, 0])
    assert a.goal[1] == pytest.approx(prim.goal[1] + 0.2)


# ---- derivative estimation and the suite ------------------------------------------------


def test_smoothing_recovers_derivatives_of_uneven_noisy_samples():
    # a curve that is not at rest at its ends: natural ends
    rng = np.random.default_rng(0)
    t = np.sort(np.concatenate([[0.0, 2.0], rng.uniform(0, 2, 400)]))
    y = np.sin(2 * t) + 0.3 * t**2
    sm = smooth(t, y + 1e-4 * rng.standard_normal(t.shape), ends="free")
    yd = 2 * np.cos(2 * t) + 0.6 * t
    inner = (t > 0.1) & (t < 1.9)
    assert np.abs(sm.yd[inner, 0] - yd[inner]).max() < 0.02 * np.abs(yd).max()
    assert np.abs(sm.y[:, 0] - y).max() < 1e-3


def test_generic_spline_solver_equals_scipys_cubic_smoothing_spline():
    from scipy.interpolate import make_smoothing_spline

    from dmp_lwppr.primitive.derivatives import smoothing_lambda, smoothing_spline

    rng = np.random.default_rng(1)
    t = np.sort(np.concatenate([[0.0, 1.5], rng.uniform(0, 1.5, 300)]))
    y = np.sin(3 * t) + 1e-3 * rng.standard_normal(t.shape)
    lam = smoothing_lambda(t, 0.01, order=2)
    ref = make_smoothing_spline(t, y, lam=lam)
    ours = smoothing_spline(t, y[:, None], lam, order=2, ends="free")
    np.testing.assert_allclose(ours(t)[:, 0], ref(t), rtol=0, atol=1e-9)
    np.testing.assert_allclose(ours(t, 1)[:, 0], ref(t, 1), rtol=0, atol=1e-7)


def test_rest_ends_have_zero_velocity_and_acceleration():
    t, Y, _, _ = synthetic.make_submovement_demo(250.0, seed=2)
    rest = smooth(t, Y)
    scale = np.abs(rest.yd).max()
    for arr, lim in ((rest.yd, 1e-9 * scale), (rest.ydd, 1e-6 * scale / (t[-1] - t[0]))):
        assert np.abs(arr[[0, -1]]).max() <= lim
    # natural ends let the noise and the motion nearby set a velocity at the ends
    free = smooth(t, Y, ends="free")
    assert np.abs(free.yd[[0, -1]]).max() > 1e-3 * scale


def test_start_and_goal_estimates_are_at_the_noise_level():
    # y0 and g of the primitive are the rest-ended spline's end values: over 56 joints of
    # the sub-movement suite (fast segments may start right at t = 0) their RMS error
    # against the noise-free start and end is below the 1 mrad noise of the samples
    noise = synthetic.SUBMOVEMENT_NOISE
    err, err_free = [], []
    for seed in (0, 1):
        for t, Y, clean, _ in synthetic.submovement_suite(seed=seed).values():
            for kw, out in (({}, err), ({"ends": "free", "bandwidth": 0.01}, err_free)):
                sm = smooth(t, Y, **kw)
                out.append(np.concatenate([sm.y[0] - clean[0], sm.y[-1] - clean[-1]]))
    assert np.sqrt(np.mean(np.square(err))) <= 0.7 * noise
    # (the raw first and last samples are off by the noise, 1 mrad RMS; the previous
    # default, natural ends and a 1 % bandwidth, by 23 mrad: the spline pulled the ends)
    assert np.sqrt(np.mean(np.square(err_free))) > 10 * noise
    t, Y, clean, names = synthetic.make_submovement_demo(500.0, seed=0)
    prim = Primitive.fit(t, Y, names)
    np.testing.assert_array_equal(prim.rollout().y[0], prim.y0)
    np.testing.assert_array_equal(prim.y0, smooth(t, Y).y[0])


def test_many_samples_are_smoothed_without_breaking_the_cholesky_factorisation():
    # A knot at every sample made the penalised system's condition number grow like
    # (bandwidth * N)^4: 2e5 samples at a bandwidth of 5 % (as 1e6 at 1 %) raised
    # "leading minor not positive definite". The knots are capped per bandwidth.
    n = 200_000
    t = np.linspace(0.0, 1.0, n)
    clean = synthetic.minimum_jerk(t, np.array([0.0, 0.5, 1.0]), np.array([0.0, 1.0, 0.5]))
    y = clean + 1e-3 * np.random.default_rng(0).standard_normal(n)
    sm = smooth(t, y, bandwidth=0.05)
    assert np.all(np.isfinite(sm.yd))
    assert np.abs(sm.y[:, 0] - clean).max() < 0.02  # the bias of a 5 % bandwidth
    sm = smooth(t, y)
    assert np.abs(sm.y[:, 0] - clean).max() < 1e-3


def test_a_demonstration_of_a_million_samples_is_fitted():
    n = 1_000_000
    t = np.linspace(0.0, 2.0, n)
    clean = synthetic.minimum_jerk(t, np.array([0.0, 0.8, 2.0]), np.array([0.3, 1.0, -0.2]))
    y = clean + 1e-3 * np.random.default_rng(0).standard_normal(n)
    prim = Primitive.fit(t, y)
    tr = prim.rollout(dt=1e-3)
    err = np.interp(t[::1000], tr.t, tr.y[:, 0]) - clean[::1000]
    assert np.sqrt(np.mean(err**2)) < 0.01 * np.ptp(clean)


def test_suite_is_deterministic_and_at_rest():
    assert len(synthetic.DEMO_NAMES) >= 6
    for name in synthetic.DEMO_NAMES:
        t, Y, names = synthetic.make_demo(name, seed=3)
        t2, Y2, _ = synthetic.make_demo(name, seed=3)
        np.testing.assert_array_equal(Y, Y2)
        assert Y.shape == (t.shape[0], len(names)) and len(names) <= 30
        duration = t[-1] - t[0]
        assert 0.5 - 1e-9 <= duration <= 3.0 + 1e-9
        assert 100 <= (t.shape[0] - 1) / duration <= 1000 + 1e-6
        _, clean, _ = synthetic.make_demo(name, seed=3, noise=0.0)
        yd = np.gradient(clean, t, axis=0)
        assert np.abs(yd[0]).max() < 0.05 * np.abs(yd).max()
        assert not np.array_equal(synthetic.make_demo(name, seed=4)[1], Y)
    _, back, _ = synthetic.make_demo("out_and_back", noise=0.0)
    np.testing.assert_allclose(back[-1, :4], back[0, :4], atol=1e-12)


def test_submovement_suite_has_the_issues_fast_segments_and_rests():
    for name, (t, Y, clean, names) in synthetic.submovement_suite(seed=5).items():
        rate = (t.shape[0] - 1) / (t[-1] - t[0])
        assert name == f"sub{round(rate)}" and len(names) == 7
        np.testing.assert_array_equal(synthetic.submovement_suite(seed=5)[name][1], Y)
        speed = np.abs(np.gradient(clean, t, axis=0))
        # one segment per joint peaks at 15-25 rad/s (1.875 a / d, sampled)
        assert np.all(speed.max(axis=0) <= 25.0) and np.all(speed.max(axis=0) >= 14.0)
        assert np.abs(speed[[0, -1]]).max() < 1e-6  # at rest at both ends
        assert 0.5e-3 < np.std(Y - clean) < 1.5e-3  # 1 mrad of noise
    t, Y, clean, names = synthetic.smooth_demo(seed=1)
    assert Y.shape == (1000, 7) and (t[0], t[-1]) == (0.0, 1.0)
    np.testing.assert_array_equal(Y, clean)


@pytest.mark.parametrize("n", [16, 151, 1500])
def test_a_joint_that_does_not_move_stays_where_it_is(n):
    # the spline of a constant column is that constant to rounding (1e-11): a range and an
    # amplitude at that level made the canonical goal equal the start (a NaN phase input)
    t = np.linspace(0.0, 0.3 * n / 151, n)
    Y = np.column_stack([np.full(n, 0.4), synthetic.minimum_jerk(t / t[-1], np.array([0.0, 1.0]),
                                                                 np.array([0.1, -0.5]))])  # fmt: skip
    np.testing.assert_allclose(smooth(t, Y).y[:, 0], 0.4, rtol=0, atol=1e-10)
    prim = Primitive.fit(t, Y)
    assert prim.range_of_motion[0] == 0.0 and prim.goal[0] == prim.y0[0]
    assert prim.policies[0] == "fixed"
    tr = prim.rollout(duration=2 * prim.tau)
    np.testing.assert_allclose(tr.y[:, 0], prim.y0[0], rtol=0, atol=1e-9)
    assert np.all(np.isfinite(tr.y))


@pytest.mark.parametrize("bad", ["a/b", "a,b", "a=b", " a", "a\n", ""])
def test_fit_refuses_joint_names_the_readers_refuse(bad):
    """Issue 15 item 14: ``Primitive.fit`` accepted names with '/' that every reader of
    the project refuses (a primitive that could be fitted but not saved or read)."""
    t = np.linspace(0.0, 1.0, 50)
    Y = np.column_stack([t**2 * (3 - 2 * t), 0.5 * t**2 * (3 - 2 * t)])
    with pytest.raises(ValueError, match="joint_names: entry 1"):
        Primitive.fit(t, Y, joint_names=["ok", bad])
