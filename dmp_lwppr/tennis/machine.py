"""The ball machine on the far baseline: balls that bounce and reach a chosen contact point.

The machine's mouth is at :data:`MOUTH` (1.0 m above the court, 0.53 m behind the far
baseline, on the centre line). :func:`feed_ball` solves the launch velocity
``v0 = s (cos e cos a, cos e sin a, sin e)`` (speed ``s``, elevation ``e``, azimuth
``a``) so that the ball, flown by MuJoCo (:func:`dmp_lwppr.tennis.ball.simulate_flight`: drag,
the court bounce, the net), bounces at a chosen distance in front of the player and
then passes through the chosen contact point (its centre crosses the plane
``x = x_contact`` at ``(y_contact, z_contact)``):

    r(s, e, a) = (x_bounce - x_b, y(x_contact) - y_contact, z(x_contact) - z_contact) = 0,

by nested one-dimensional searches: the elevation for a speed and azimuth is the one
whose drag flight (numba predictor, exact before contact) comes down at ``x_b``; the
speed is found by bisection on the crossing height (bracketed on a 12..32 m/s grid,
MuJoCo flights), then a scan around it; the azimuth by fixed-point corrections of the
lateral miss. The MuJoCo bounce is only piecewise smooth in the launch (the contact's
damping acts from zero penetration, so the step at which the bounce starts changes the
rebound by about ``b v h``, ~0.3 m/s), so the ball passes within ``max_miss`` (default
0.1 m) rather than exactly, and the feed records where it actually crosses. Varying
the contact point and the bounce distance varies the balls' speed, height and side.
:func:`sample_feeds` draws the benchmark's and the showcase's balls.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from dmp_lwppr.tennis import ball

#: Where the balls leave the machine (m, world).
MOUTH = np.array([25.3, 0.0, 1.0])
#: Half-widths of the region of contact points around the demonstrated one (m): depth
#: (x), sideways (y), height (z) -- +-0.2, +-0.5, +-0.3 m.
CONTACT_REGION = (0.2, 0.5, 0.3)
#: Range of bounce distances in front of the contact point (m).
BOUNCE_DISTANCE = (4.5, 7.5)


@dataclass
class Feed:
    """One ball from the machine.

    Attributes
    ----------
    flight : dmp_lwppr.tennis.ball.BallFlight
        Its MuJoCo flight from the launch (ball clock: launch at t = 0).
    launch_velocity : ndarray, shape (3,)
        m/s.
    contact_point : ndarray, shape (3,)
        Where the ball's centre actually crosses the plane ``x = requested[0]`` (m).
    requested : ndarray, shape (3,)
        The point asked for (m).
    contact_time : float
        When the centre crosses ``x = contact_point[0]`` after the bounce (ball clock, s).
    bounce : ndarray, shape (2,)
        Where it bounced (world x, y; m).
    miss : float
        ``|contact_point - requested|`` (m).
    """

    flight: ball.BallFlight
    launch_velocity: np.ndarray
    contact_point: np.ndarray
    requested: np.ndarray
    contact_time: float
    bounce: np.ndarray
    miss: float

    @property
    def speed(self) -> float:
        """Launch speed (m/s)."""
        return float(np.linalg.norm(self.launch_velocity))


def _crossing(flight: ball.BallFlight, x_plane: float) -> tuple[float, np.ndarray, int] | None:
    """Bounce index and the first crossing of ``x = x_plane`` after it: (t, point, bounce)."""
    vz = flight.vel[:, 2]
    up = np.flatnonzero((vz[:-1] < 0) & (vz[1:] >= 0) & (flight.pos[1:, 2] < 0.2))
    if up.size == 0:
        return None
    k = int(up[0]) + 1
    x = flight.pos[k:, 0]
    cross = np.flatnonzero((x[:-1] > x_plane) & (x[1:] <= x_plane))
    if cross.size == 0:
        return None
    i = k + int(cross[0])
    w = (flight.pos[i, 0] - x_plane) / (flight.pos[i, 0] - flight.pos[i + 1, 0])
    point = (1 - w) * flight.pos[i] + w * flight.pos[i + 1]
    return float((1 - w) * flight.t[i] + w * flight.t[i + 1]), point, k


def _touchdown_x(flight: ball.BallFlight) -> float:
    """x where the centre first comes down to ``z = r`` (interpolated: smooth in the launch)."""
    z = flight.pos[:, 2] - ball.BALL_RADIUS
    k = int(np.argmax((z[:-1] > 0) & (z[1:] <= 0)))
    w = z[k] / (z[k] - z[k + 1])
    return float((1 - w) * flight.pos[k, 0] + w * flight.pos[k + 1, 0])


def _velocity(p: np.ndarray | tuple[float, float, float]) -> np.ndarray:
    """Launch velocity (m/s), shape (3,), of ``p = (speed, elevation, azimuth)``."""
    s, e, a = p
    return s * np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def _elevation_for_bounce(speed: float, azimuth: float, x_b: float) -> float:
    """Elevation (rad) whose drag flight (no contact) first comes down at ``x = x_b``."""
    lo, hi = np.radians(-10.0), np.radians(25.0)
    for _ in range(40):  # bisection: a higher launch comes down nearer the player
        mid = 0.5 * (lo + hi)
        f = ball.predict_flight(MOUTH, _velocity((speed, mid, azimuth)))
        lo, hi = (mid, hi) if f.pos[-1, 0] > x_b else (lo, mid)
    return 0.5 * (lo + hi)


def _crossing_height(
    p: np.ndarray, x_b: float, speed: float, azimuth: float, model: mujoco.MjModel | None
) -> tuple[np.ndarray, ball.BallFlight, tuple[float, np.ndarray, int] | None]:
    """Launch (speed, elevation bouncing at ``x_b``, azimuth), its flight and crossing."""
    x = np.array([speed, _elevation_for_bounce(speed, azimuth, x_b), azimuth])
    f = fly_from_machine(_velocity(x), model=model)
    return x, f, _crossing(f, p[0])


def fly_from_machine(
    velocity: np.ndarray, *, after_bounce: float = 1.3, model: mujoco.MjModel | None = None
) -> ball.BallFlight:
    """A ball's flight from :data:`MOUTH`: the numba predictor to 10 ms before it first
    comes down (exact there, no contact yet), MuJoCo from then on (the bounce, the net),
    ``after_bounce`` seconds more; one time axis (launch at 0) sampled every 1 ms."""
    pre = ball.predict_flight(MOUTH, velocity)
    k = max(len(pre.t) - 11, 0)
    post = ball.simulate_flight(pre.pos[k], pre.vel[k], after_bounce, t0=pre.t[k], model=model)
    zeros = np.zeros((k, 3))
    return ball.BallFlight(
        t=np.concatenate([pre.t[:k], post.t]), pos=np.concatenate([pre.pos[:k], post.pos]),
        vel=np.concatenate([pre.vel[:k], post.vel]), angvel=np.concatenate([zeros, post.angvel]),
    )  # fmt: skip


def _bisect_speed(p: np.ndarray, x_b: float, az: float, model: mujoco.MjModel | None) -> float:
    """Launch speed whose crossing height is ``p[2]`` (bracket on a 12..32 m/s grid)."""
    speeds = np.arange(12.0, 33.0, 2.0)
    heights: list[float] = []
    for speed in speeds:
        c = _crossing_height(p, x_b, speed, az, model)[2]
        heights.append(np.nan if c is None else float(c[1][2] - p[2]))
    h = np.array(heights)
    ok = np.isfinite(h[:-1]) & np.isfinite(h[1:]) & (h[:-1] * h[1:] <= 0)
    if not np.any(ok):
        return float(speeds[int(np.nanargmin(np.abs(h)))]) if np.any(np.isfinite(h)) else 20.0
    i = int(np.flatnonzero(ok)[0])
    lo, hi, h_lo = speeds[i], speeds[i + 1], h[i]
    for _ in range(10):
        mid = 0.5 * (lo + hi)
        c = _crossing_height(p, x_b, mid, az, model)[2]
        h_mid = np.inf if c is None else c[1][2] - p[2]
        if np.sign(h_mid) == np.sign(h_lo):
            lo, h_lo = mid, h_mid
        else:
            hi = mid
    # the height jumps where the bounce's first contact step changes (MuJoCo's contact
    # damping acts from zero penetration): bisection ends at such a jump, so scan nearby
    best, best_h = 0.5 * (lo + hi), np.inf
    for speed in np.linspace(lo - 0.3, hi + 0.3, 9):
        c = _crossing_height(p, x_b, speed, az, model)[2]
        if c is not None and abs(c[1][2] - p[2]) < best_h:
            best, best_h = float(speed), abs(c[1][2] - p[2])
    return best


def _solve_launch(
    p: np.ndarray, x_b: float, model: mujoco.MjModel | None
) -> tuple[np.ndarray, ball.BallFlight, tuple[float, np.ndarray, int] | None]:
    """Nested searches (module docstring); the better of two azimuths."""
    az = float(np.arctan2(p[1] - MOUTH[1], p[0] - MOUTH[0]))
    best = None
    for _ in range(2):
        x, f, c = _crossing_height(p, x_b, _bisect_speed(p, x_b, az, model), az, model)
        if c is None:
            break
        err = float(np.linalg.norm(c[1] - p))
        if best is None or err < best[0]:
            best = (err, x, f, c)
        az += (p[1] - c[1][1]) / float(np.hypot(*(MOUTH[:2] - p[:2])))
    return (x, f, c) if best is None else best[1:]


def feed_ball(
    contact_point: np.ndarray,
    bounce_distance: float = 6.0,
    *,
    after: float = 0.8,
    max_miss: float = 0.1,
    model: mujoco.MjModel | None = None,
) -> Feed:
    """Launch a ball that bounces ``bounce_distance`` m before ``contact_point`` and passes it.

    Parameters
    ----------
    contact_point : array_like, shape (3,)
        Where the ball centre must pass (m, world), in front of the player.
    bounce_distance : float
        Bounce point ``x`` = ``contact_point[0] + bounce_distance`` (m).
    after : float
        Seconds of flight kept after the contact time (the ball goes on if missed).
    max_miss : float
        Largest accepted distance (m) between the point asked for and the ball's actual
        crossing of its plane (the bounce makes the path only piecewise smooth in the
        launch: typically a few mm, at worst a few cm).
    model : mujoco.MjModel, optional
        Ball-only model (default :func:`dmp_lwppr.tennis.ball.ball_model`).

    Returns
    -------
    Feed

    Raises
    ------
    ValueError
        If no launch passes within ``max_miss`` of the point (out of the machine's reach).
    """
    p = np.asarray(contact_point, dtype=float)
    x_b = p[0] + float(bounce_distance)
    x, f, c = _solve_launch(p, x_b, model)
    v0 = _velocity(x)
    miss = np.inf if c is None else float(np.linalg.norm(c[1] - p))
    if c is None or miss > max_miss:
        raise ValueError(
            f"contact_point: ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}) m with a bounce "
            f"{bounce_distance:.1f} m before it is out of the machine's reach"
        )
    t_c, point, k = c
    n = int(round((t_c + after) / (f.t[1] - f.t[0]))) + 1
    angvel = None if f.angvel is None else f.angvel[:n]
    flight = ball.BallFlight(t=f.t[:n], pos=f.pos[:n], vel=f.vel[:n], angvel=angvel)
    return Feed(flight, v0, point, p, t_c, f.pos[k, :2].copy(), miss)


def sample_feeds(
    center: np.ndarray, n: int, seed: int, *, model: mujoco.MjModel | None = None
) -> list[Feed]:
    """``n`` balls whose contact points are uniform in :data:`CONTACT_REGION` around
    ``center`` and whose bounce distances are uniform in :data:`BOUNCE_DISTANCE` (drawn
    again, up to 5 times, when the machine cannot serve that point with that bounce).

    The same seed gives the same balls.
    """
    rng = np.random.default_rng(seed)
    half = np.asarray(CONTACT_REGION)
    points = np.asarray(center, dtype=float) + rng.uniform(-1.0, 1.0, size=(n, 3)) * half
    feeds = []
    for p in points:
        for attempt in range(6):  # a bounce distance the machine can serve to this point
            try:
                feeds.append(feed_ball(p, rng.uniform(*BOUNCE_DISTANCE), model=model))
                break
            except ValueError:
                if attempt == 5:
                    raise
    return feeds
