"""Canonical system of eq. (9): closed forms, phase properties, integration, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from dmp_lwppr.primitive.canonical import CanonicalSystem, derivatives, initial_state, phase_start


def closed_forms(cs: CanonicalSystem, p: np.ndarray, y0: np.ndarray, gc: np.ndarray):
    """r, x, v of the canonical system in closed form (critical damping), p = t / tau."""
    amp = gc - y0
    lam = cs.a_v / 2.0
    p = p[:, None]
    r = gc - amp * np.exp(-cs.a_r * p)
    x = gc - amp * (1.0 + lam * p) * np.exp(-lam * p)
    v = amp * lam**2 * p * np.exp(-lam * p)
    return r, x, v


def test_defaults_are_critically_damped_and_start_at_equilibrium():
    cs = CanonicalSystem()
    assert cs.a_v == pytest.approx(4.0 * cs.b_v)
    assert cs.s0 == pytest.approx(cs.b / (1.0 + cs.b))
    st0 = initial_state(np.array([0.3, -1.0]), cs.b)
    d = derivatives(st0["s"], st0["r"], st0["v"], st0["x"], gc=np.array([1.0, 2.0]),
                    amplitude=np.array([0.7, 3.0]), tau=1.0, a_s=cs.a_s, a_r=cs.a_r, b=cs.b,
                    a_v=cs.a_v, b_v=cs.b_v)  # fmt: skip
    # s(0) = b / (1 + b) is the equilibrium of its own drive at t = 0: s'(0) = 0
    np.testing.assert_allclose(d[0], 0.0, atol=1e-13)
    np.testing.assert_array_equal(d[3], 0.0)  # x' = v / tau = 0


def test_integration_matches_closed_forms():
    cs = CanonicalSystem()
    tau = 1.7
    t = np.linspace(0.0, 2 * tau, 801)
    y0 = np.array([0.0, 1.0, -2.0])
    gc = np.array([1.0, -3.0, -1.5])
    out = cs.integrate(t, y0=y0, gc=gc, tau=tau)
    r, x, v = closed_forms(cs, t / tau, y0, gc)
    np.testing.assert_allclose(out["r"], r, atol=1e-9)
    np.testing.assert_allclose(out["x"], x, atol=1e-8)
    np.testing.assert_allclose(out["v"], v, atol=1e-7)


def test_phase_matches_independent_ode_solution():
    cs = CanonicalSystem(a_s=7.0, a_r=1.5, b=3.0, b_v=2.0)
    t = np.linspace(0.0, 2.0, 401)

    def rhs(p, s):  # ds/dp = a_s (-(1 + b q) s + b q), q = exp(-2 a_r p)
        q = np.exp(-2.0 * cs.a_r * p)
        return cs.a_s * (-(1.0 + cs.b * q) * s + cs.b * q)

    ref = solve_ivp(rhs, (0.0, 2.0), [cs.s0], t_eval=t, rtol=1e-11, atol=1e-13).y[0]
    out = cs.integrate(t, y0=np.array([0.5]), gc=np.array([-0.25]), tau=1.0)
    np.testing.assert_allclose(out["s"][:, 0], ref, atol=1e-9)


@settings(max_examples=25, deadline=None)
@given(
    y0=st.floats(-3, 3),
    amp=st.floats(0.01, 5).flatmap(lambda a: st.sampled_from([a, -a])),
    tau=st.floats(0.2, 5.0),
)
def test_phase_is_monotone_from_s0_and_independent_of_amplitude(y0, amp, tau):
    cs = CanonicalSystem()
    t = np.linspace(0.0, 3 * tau, 301)
    out = cs.integrate(t, y0=np.array([y0, 0.0]), gc=np.array([y0 + amp, 1.0]), tau=tau)
    s = out["s"]
    assert s[0, 0] == pytest.approx(cs.s0)
    assert np.all(np.diff(s, axis=0) <= 1e-15)
    assert s[-1, 0] < 0.05 * cs.s0
    np.testing.assert_allclose(s[:, 0], s[:, 1], rtol=1e-9, atol=1e-12)
    # v scales with the amplitude: v / A is the same for every lane
    np.testing.assert_allclose(out["v"][:, 0] / amp, out["v"][:, 1], rtol=1e-9, atol=1e-10)


def test_settled_by_tau_with_defaults():
    cs = CanonicalSystem()
    out = cs.integrate(np.linspace(0.0, 1.0, 501), y0=np.zeros(1), gc=np.ones(1), tau=1.0)
    assert out["s"][-1, 0] < 0.2 * cs.s0
    assert 1.0 - out["x"][-1, 0] < 0.02
    assert out["v"][-1, 0] < 0.15 * out["v"][:, 0].max()


def test_time_scaling_is_exact_in_phase():
    cs = CanonicalSystem()
    y0, gc = np.array([0.2]), np.array([1.1])
    a = cs.integrate(np.linspace(0, 1, 101), y0=y0, gc=gc, tau=1.0)
    b = cs.integrate(np.linspace(0, 3, 101), y0=y0, gc=gc, tau=3.0)
    for key in ("s", "r", "v", "x"):
        np.testing.assert_allclose(a[key], b[key], rtol=1e-12, atol=1e-14)


def test_uneven_grid_gives_the_same_values():
    cs = CanonicalSystem()
    rng = np.random.default_rng(3)
    t = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 60)]))
    y0, gc = np.array([0.0]), np.array([2.0])
    out = cs.integrate(t, y0=y0, gc=gc, tau=1.0)
    r, x, v = closed_forms(cs, t, y0, gc)
    np.testing.assert_allclose(out["x"], x, atol=1e-7)
    np.testing.assert_allclose(out["v"], v, atol=1e-6)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"a_s": -1.0}, "a_s"),
        ({"b": 0.0}, "b"),
        ({"b_v": float("nan")}, "b_v"),
        ({"a_v": -2.0}, "a_v"),
    ],
)
def test_bad_constants(kwargs, match):
    with pytest.raises(ValueError, match=match):
        CanonicalSystem(**kwargs)


def test_bad_integration_input():
    cs = CanonicalSystem()
    with pytest.raises(ValueError, match="t: must be strictly increasing"):
        cs.integrate(np.array([0.0, 0.5, 0.5]), y0=np.zeros(1), gc=np.ones(1), tau=1.0)
    with pytest.raises(ValueError, match="gc: equals y0"):
        cs.integrate(np.linspace(0, 1, 5), y0=np.zeros(2), gc=np.array([1.0, 0.0]), tau=1.0)
    with pytest.raises(ValueError, match="gc: expected shape"):
        cs.integrate(np.linspace(0, 1, 5), y0=np.zeros(2), gc=np.ones(3), tau=1.0)
    with pytest.raises(ValueError, match="tau"):
        cs.integrate(np.linspace(0, 1, 5), y0=np.zeros(1), gc=np.ones(1), tau=0.0)
    with pytest.raises(ValueError, match="t: non-finite"):
        cs.integrate(np.array([0.0, np.nan]), y0=np.zeros(1), gc=np.ones(1), tau=1.0)


def test_stiff_phase_steps_stay_bounded_and_accurate():
    # a coarse max_step makes a_s (1 + b) h > 1: the phase is integrated exponentially
    coarse = CanonicalSystem(max_step=0.05)
    fine = CanonicalSystem()
    t = np.linspace(0.0, 1.0, 21)
    a = coarse.integrate(t, y0=np.zeros(1), gc=np.ones(1), tau=1.0)
    b = fine.integrate(t, y0=np.zeros(1), gc=np.ones(1), tau=1.0)
    assert np.all((a["s"] > 0) & (a["s"] < 1))
    assert np.all(np.diff(a["s"], axis=0) <= 0)
    np.testing.assert_allclose(a["s"], b["s"], atol=0.02)


def test_phase_start_formula():
    assert phase_start(4.0) == pytest.approx(0.8)
