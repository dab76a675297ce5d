"""The public suite of synthetic demonstrations (tests, benchmarks and demos use it).

Every demonstration is a triple ``(t, Y, names)``: sample times ``t`` (N,) in seconds,
joint positions ``Y`` (N, J) in radians, joint names (J,). All start and end at rest
(zero velocity and acceleration), are deterministic for a given ``seed`` and carry
Gaussian measurement noise of standard deviation ``noise * range`` per joint (set
``noise=0`` for the clean curves).

=================  ======  ========  ======  ==================================================
name               joints  duration  rate    what it exercises
=================  ======  ========  ======  ==================================================
``via_points``     7       1.2 s     500 Hz  minimum-jerk through 2-3 via points per joint
``out_and_back``   6       1.5 s     250 Hz  4 joints end where they start (degenerate ampl.)
``bumps``          4       2.0 s     1 kHz   minimum-jerk ramp plus 3-4 bumps per joint
``uneven``         5       0.8 s     ~300 Hz jittered time stamps, starting at t = 3.2 s
``slow``           3       3.0 s     100 Hz  long and coarsely sampled
``fast``           2       0.5 s     1 kHz   short, large amplitude
``forehand30``     30      1.0 s     1 kHz   30-joint swing: mixed point-to-point/out-and-back
=================  ======  ========  ======  ==================================================

Two more, returned with their noise-free curves ``(t, Y, clean, names)`` to judge a
reproduction against the movement rather than the samples:
:func:`submovement_suite` (7 joints, 2 s at 120 / 250 / 500 / 1000 Hz, each joint stops at
1-3 via points and has one 0.12-0.2 s sub-movement at 15-25 rad/s, 1 mrad noise) and
:func:`smooth_demo` (7 joints of the ``bumps`` kind, 1000 samples over 1 s, noise-free).
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import make_interp_spline

#: Default noise standard deviation, as a fraction of each joint's range of motion.
DEFAULT_NOISE = 1e-3

# name -> (n_joints, duration s, rate Hz, kind, t0)
_SPECS: dict[str, tuple[int, float, float, str, float]] = {
    "via_points": (7, 1.2, 500.0, "via", 0.0),
    "out_and_back": (6, 1.5, 250.0, "out_and_back", 0.0),
    "bumps": (4, 2.0, 1000.0, "bumps", 0.0),
    "uneven": (5, 0.8, 300.0, "via_uneven", 3.2),
    "slow": (3, 3.0, 100.0, "via", 0.0),
    "fast": (2, 0.5, 1000.0, "via_large", 0.0),
    "forehand30": (30, 1.0, 1000.0, "mixed", 0.0),
}

#: Names of the demonstrations of the suite, in a fixed order.
DEMO_NAMES: tuple[str, ...] = tuple(_SPECS)

_REST = ([(1, 0.0), (2, 0.0)], [(1, 0.0), (2, 0.0)])


def minimum_jerk(t: np.ndarray, times: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Minimum-jerk curve through ``values`` at ``times``, at rest at both ends.

    The interpolant minimising ``integral (y''')^2`` is the quintic spline with C^4 joins
    (Flash & Hogan 1985); with ``y' = y'' = 0`` imposed at both ends.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Evaluation times, within ``[times[0], times[-1]]``.
    times, values : ndarray, shape (P,)
        Increasing knot times and the positions to pass through (P >= 2).

    Returns
    -------
    ndarray, shape (N,)
    """
    spline = make_interp_spline(np.asarray(times, float), np.asarray(values, float), k=5,
                                bc_type=_REST)  # fmt: skip
    return spline(t)


def _time_grid(rng: np.random.Generator, duration: float, rate: float, uneven: bool) -> np.ndarray:
    n = int(round(duration * rate)) + 1
    t = np.linspace(0.0, duration, n)
    if uneven:
        jitter = rng.uniform(-0.4, 0.4, n) / rate
        jitter[0] = jitter[-1] = 0.0
        t = t + jitter
    return t


def _via_joint(rng: np.random.Generator, tau: np.ndarray, *, large: bool = False,
               back: bool = False) -> np.ndarray:  # fmt: skip
    y0 = rng.uniform(-1.0, 1.0)
    amp = rng.choice([-1.0, 1.0]) * (rng.uniform(1.0, 2.5) if large else rng.uniform(0.3, 1.5))
    n_via = int(rng.integers(2, 4))
    # via points evenly spread with jitter: close knots would make the quintic overshoot
    gap = 1.0 / (n_via + 1)
    knots = gap * (np.arange(1, n_via + 1) + rng.uniform(-0.25, 0.25, n_via))
    knots = np.concatenate([[0.0], knots, [1.0]])
    if back:
        excursion = rng.choice([-1.0, 1.0]) * rng.uniform(0.4, 1.2)
        inner = excursion * np.sin(np.pi * knots[1:-1]) * rng.uniform(0.7, 1.3, n_via)
        values = np.concatenate([[y0], y0 + inner, [y0]])
    else:
        inner = amp * knots[1:-1] + rng.uniform(-0.35, 0.35, n_via) * abs(amp)
        values = np.concatenate([[y0], y0 + inner, [y0 + amp]])
    return minimum_jerk(tau, knots, values)


def _bumps_joint(rng: np.random.Generator, tau: np.ndarray) -> np.ndarray:
    y0 = rng.uniform(-1.0, 1.0)
    amp = rng.choice([-1.0, 1.0]) * rng.uniform(0.4, 1.2)
    base = y0 + amp * (10 * tau**3 - 15 * tau**4 + 6 * tau**5)
    window = 64.0 * (tau * (1.0 - tau)) ** 3  # zero value, velocity, acceleration at ends
    bumps = np.zeros_like(tau)
    for _ in range(int(rng.integers(3, 5))):
        c = rng.uniform(0.2, 0.8)
        w = rng.uniform(0.05, 0.1)
        bumps += rng.uniform(-0.4, 0.4) * np.exp(-0.5 * ((tau - c) / w) ** 2)
    return base + window * bumps


def make_demo(name: str, *, seed: int = 0, noise: float = DEFAULT_NOISE
              ) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:  # fmt: skip
    """One synthetic demonstration of the suite.

    Parameters
    ----------
    name : str
        One of :data:`DEMO_NAMES`.
    seed : int
        Seed of the shapes, the time jitter and the noise.
    noise : float
        Noise standard deviation as a fraction of each joint's range (0: clean).

    Returns
    -------
    t : ndarray, shape (N,)
        Sample times in seconds.
    Y : ndarray, shape (N, J)
        Joint positions (rad).
    names : tuple of str, length J

    Raises
    ------
    ValueError
        Unknown ``name`` or negative ``noise``.
    """
    if name not in _SPECS:
        raise ValueError(f"name: unknown demonstration {name!r}, expected one of {DEMO_NAMES}")
    if not (np.isfinite(noise) and noise >= 0):
        raise ValueError(f"noise: must be a non-negative number, got {noise!r}")
    n_joints, duration, rate, kind, t0 = _SPECS[name]
    # one stream for shapes and timing, another for noise: noise=0 gives the same curves
    rng = np.random.default_rng([seed, DEMO_NAMES.index(name)])
    noise_rng = np.random.default_rng([seed, DEMO_NAMES.index(name), 1])
    t = _time_grid(rng, duration, rate, uneven=kind == "via_uneven")
    tau = t / duration
    cols = []
    for j in range(n_joints):
        if kind == "bumps":
            cols.append(_bumps_joint(rng, tau))
        elif kind == "out_and_back":
            cols.append(_via_joint(rng, tau, back=j < 4))
        elif kind == "mixed":
            choice = j % 3
            if choice == 2:
                cols.append(_bumps_joint(rng, tau))
            else:
                cols.append(_via_joint(rng, tau, back=choice == 1))
        else:
            cols.append(_via_joint(rng, tau, large=kind == "via_large"))
    Y = np.column_stack(cols)
    if noise > 0:
        rom = Y.max(axis=0) - Y.min(axis=0)
        Y = Y + noise_rng.standard_normal(Y.shape) * (noise * rom)
    names = tuple(f"{name}_j{j}" for j in range(n_joints))
    return t + t0, Y, names


def suite(*, seed: int = 0, noise: float = DEFAULT_NOISE
          ) -> dict[str, tuple[np.ndarray, np.ndarray, tuple[str, ...]]]:  # fmt: skip
    """All demonstrations of the suite, ``{name: (t, Y, names)}`` in :data:`DEMO_NAMES` order."""
    return {name: make_demo(name, seed=seed, noise=noise) for name in DEMO_NAMES}


# --------------------------------------------------------------------------------------
# Sub-movements with fast segments, judged against the noise-free movement

#: Sampling rates (Hz) of :func:`submovement_suite`.
SUBMOVEMENT_RATES: tuple[float, ...] = (120.0, 250.0, 500.0, 1000.0)

#: Absolute noise (rad) of the sub-movement suite and of :func:`smooth_demo`: 1 mrad.
SUBMOVEMENT_NOISE = 1e-3


def _quintic(tau: np.ndarray) -> np.ndarray:
    """Minimum-jerk profile from 0 to 1 over ``tau`` in [0, 1], at rest at both ends."""
    tau = np.clip(tau, 0.0, 1.0)
    return 10 * tau**3 - 15 * tau**4 + 6 * tau**5


def _submovement_joint(rng: np.random.Generator, t: np.ndarray, duration: float) -> np.ndarray:
    """One joint: 2-4 minimum-jerk sub-movements, at rest at each of the 1-3 via points.

    One sub-movement is fast: duration 0.12-0.2 s and peak speed 15-25 rad/s (the peak
    of a minimum-jerk segment of amplitude ``a`` over ``d`` seconds is ``1.875 a / d``);
    the others share the rest of the time, with amplitudes of 0.2-1 rad, and the joint
    rests for 0-4 % of the duration before, between and after them.
    """
    n_seg = int(rng.integers(2, 5))
    fast = int(rng.integers(n_seg))
    rests = rng.uniform(0.0, 0.04, n_seg + 1) * duration
    d_fast = rng.uniform(0.12, 0.2)
    share = rng.uniform(0.5, 1.5, n_seg)
    share[fast] = 0.0
    free = duration - rests.sum() - d_fast
    seg_d = np.where(np.arange(n_seg) == fast, d_fast, free * share / share.sum())
    amps = rng.choice([-1.0, 1.0], n_seg) * rng.uniform(0.2, 1.0, n_seg)
    amps[fast] = rng.choice([-1.0, 1.0]) * rng.uniform(15.0, 25.0) * d_fast / 1.875
    y = np.full_like(t, rng.uniform(-1.0, 1.0))
    start = t[0] + rests[0]
    for k in range(n_seg):
        y += amps[k] * _quintic((t - start) / seg_d[k])
        start += seg_d[k] + rests[k + 1]
    return y


def make_submovement_demo(
    rate: float, *, seed: int = 0, n_joints: int = 7, duration: float = 2.0,
    noise: float = SUBMOVEMENT_NOISE,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[str, ...]]:  # fmt: skip
    """A demonstration of sub-movements with a fast segment per joint.

    Every joint stops at one to three via points; one of its sub-movements peaks at
    15-25 rad/s for about 0.1 s (see :func:`_submovement_joint`).

    Parameters
    ----------
    rate : float
        Sampling rate (Hz).
    seed : int
        Seed of the shapes and the noise.
    n_joints : int
        Number of joints J.
    duration : float
        Duration (s).
    noise : float
        Absolute noise standard deviation (rad); default 1 mrad.

    Returns
    -------
    t : ndarray, shape (N,)
        Sample times (s), ``N = round(duration * rate) + 1``.
    Y, clean : ndarray, shape (N, J)
        Noisy and noise-free positions (rad).
    names : tuple of str, length J
    """
    if not (np.isfinite(noise) and noise >= 0):
        raise ValueError(f"noise: must be a non-negative number, got {noise!r}")
    rng = np.random.default_rng([seed, 100, int(rate)])
    noise_rng = np.random.default_rng([seed, 100, int(rate), 1])
    t = np.linspace(0.0, duration, int(round(duration * rate)) + 1)
    clean = np.column_stack([_submovement_joint(rng, t, duration) for _ in range(n_joints)])
    Y = clean + noise * noise_rng.standard_normal(clean.shape)
    names = tuple(f"sub{int(rate)}_j{j}" for j in range(n_joints))
    return t, Y, clean, names


def submovement_suite(
    *, seed: int = 0, noise: float = SUBMOVEMENT_NOISE
) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, tuple[str, ...]]]:
    """One :func:`make_submovement_demo` per rate of :data:`SUBMOVEMENT_RATES`.

    Returns ``{"sub<rate>": (t, Y, clean, names)}``.
    """
    return {f"sub{int(r)}": make_submovement_demo(r, seed=seed, noise=noise)
            for r in SUBMOVEMENT_RATES}  # fmt: skip


def smooth_demo(
    *, seed: int = 0, noise: float = 0.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[str, ...]]:
    """The smooth 7-joint demonstration: minimum-jerk ramps plus bumps, 1000 samples in 1 s.

    Joints shaped as those of the ``bumps`` demonstration (ramps of 0.4-1.2 rad, 3-4
    bumps each). Noise-free by default (``noise`` is absolute, rad).

    Returns ``t`` (1000,), ``Y`` and noise-free ``clean`` (1000, 7) in rad, and the names.
    """
    rng = np.random.default_rng([seed, 200])
    noise_rng = np.random.default_rng([seed, 200, 1])
    t = np.linspace(0.0, 1.0, 1000)
    clean = np.column_stack([_bumps_joint(rng, t) for _ in range(7)])
    Y = clean + noise * noise_rng.standard_normal(clean.shape)
    return t, Y, clean, tuple(f"smooth_j{j}" for j in range(7))
