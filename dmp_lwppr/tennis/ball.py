"""The tennis ball in flight: quadratic air drag, MuJoCo flights, a fast predictor, outcome.

Drag (applied to the ball body as an external force, ``mjData.xfrc_applied``, every step):

    F = -1/2 rho C_d A |v| v,     a_drag = -k |v| v,   k = rho C_d A / (2 m)

with ``rho = 1.2 kg/m^3``, ``C_d = 0.55``, ``A = pi r^2`` (``r = 33 mm``), ``m = 57 g``:
``k = 0.0198 1/m``; at 30 m/s the drag (0.88 N) is 1.6 times the ball's weight. Spin is
carried (it changes bounces through friction) but there is no Magnus force: the planner
hits flat and does not use spin.

Both simulators step at the model's ``h = 1 ms`` with the state at the start of the step:

- :func:`simulate_flight`: MuJoCo, on the ball-only model :func:`ball_model` (the shipped
  scene without the humanoid: court, net and ball with the same contact parameters, so
  bounces and the net are simulated; the ball's dynamics are the full scene's, whose
  humanoid does not couple to it);
- :func:`predict_flight`: the same integrator without contacts, in numba, for the planner
  (``v += h (g - k |v| v); p += h v``, MuJoCo's update of a free body without damping).

:func:`flight_outcome` reads a sampled path: whether the ball passed over the net (its
centre crossed ``x = NET_X`` higher than the cord plus the radius, and went on) and where
it first came down (centre at ``z = r``) on the far side.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mujoco
import numba
import numpy as np

from dmp_lwppr.sim.model import object_id
from dmp_lwppr.tennis import court

BALL_BODY = "ball"
BALL_MASS = 0.057
BALL_RADIUS = 0.033
AIR_DENSITY = 1.2
DRAG_COEFFICIENT = 0.55
#: ``k = rho C_d pi r^2 / (2 m)`` (1/m): drag deceleration per squared speed.
DRAG_K = AIR_DENSITY * DRAG_COEFFICIENT * np.pi * BALL_RADIUS**2 / (2.0 * BALL_MASS)
GRAVITY = np.array([0.0, 0.0, -9.81])


def drag_force(velocity: np.ndarray, *, k: float = DRAG_K, mass: float = BALL_MASS) -> np.ndarray:
    """Quadratic drag ``-m k |v| v`` (N) on a ball of velocity ``velocity`` (m/s), shape (3,)."""
    v = np.asarray(velocity, dtype=float)
    return -mass * k * np.linalg.norm(v) * v


@functools.lru_cache(maxsize=1)
def ball_model() -> mujoco.MjModel:
    """The shipped scene without the humanoid: court, net, ball (built with ``MjSpec``).

    Cached; do not modify the returned model. qpos 0..6 and qvel 0..5 are the ball's.
    """
    from dmp_lwppr.sim import humanoid as sim

    spec = mujoco.MjSpec.from_file(sim.model_path())
    for cam in list(spec.cameras):
        spec.delete(cam)
    spec.delete(spec.body("pelvis"))
    return spec.compile()


@dataclass
class BallFlight:
    """A sampled ball path: ``t`` (N,) s, ``pos`` and ``vel`` (N, 3) m, m/s."""

    t: np.ndarray
    pos: np.ndarray
    vel: np.ndarray
    angvel: np.ndarray | None = None

    def state_at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Position and velocity at time ``t`` (linear interpolation of the evenly spaced
        samples; clamped outside them)."""
        h = self.t[1] - self.t[0]
        i = int(np.clip((t - self.t[0]) // h, 0, len(self.t) - 2))
        w = (t - self.t[i]) / h
        return (1 - w) * self.pos[i] + w * self.pos[i + 1], (1 - w) * self.vel[i] + w * self.vel[
            i + 1
        ]


def simulate_flight(
    pos: np.ndarray,
    vel: np.ndarray,
    duration: float,
    *,
    angvel: np.ndarray | None = None,
    t0: float = 0.0,
    drag: bool = True,
    model: mujoco.MjModel | None = None,
) -> BallFlight:
    """Fly a ball in MuJoCo (court, net, drag) for ``duration`` seconds.

    Parameters
    ----------
    pos, vel : array_like, shape (3,)
        Initial centre position (m) and velocity (m/s), world frame.
    duration : float
        Simulated time (s); ``round(duration / h)`` steps.
    angvel : array_like, shape (3,), optional
        Initial angular velocity (rad/s, world); default 0.
    t0 : float
        Time stamp of the initial state (s).
    drag : bool
        Apply the quadratic drag (off: gravity only).
    model : mujoco.MjModel, optional
        Default :func:`ball_model`.

    Returns
    -------
    BallFlight
        ``round(duration / h) + 1`` samples, the initial state first.
    """
    m = ball_model() if model is None else model
    d = mujoco.MjData(m)
    j = object_id(m, "joint", BALL_BODY)
    a, b = int(m.jnt_qposadr[j]), int(m.jnt_dofadr[j])
    body = object_id(m, "body", BALL_BODY)
    d.qpos[a : a + 3] = pos
    d.qpos[a + 3 : a + 7] = (1.0, 0.0, 0.0, 0.0)
    d.qvel[b : b + 3] = vel
    d.qvel[b + 3 : b + 6] = 0.0 if angvel is None else angvel
    h = float(m.opt.timestep)
    n = int(round(duration / h)) + 1
    out_p, out_v, out_w = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
    k = DRAG_K if drag else 0.0
    for i in range(n):
        out_p[i] = d.qpos[a : a + 3]
        out_v[i] = d.qvel[b : b + 3]
        out_w[i] = d.qvel[b + 3 : b + 6]
        if i == n - 1:
            break
        d.xfrc_applied[body, :3] = drag_force(out_v[i], k=k)
        mujoco.mj_step(m, d)
    return BallFlight(t=t0 + h * np.arange(n), pos=out_p, vel=out_v, angvel=out_w)


@numba.njit(cache=True)
def _predict(p0, v0, h, k, gz, radius, max_steps, out):  # pragma: no cover - numba
    p = p0.copy()
    v = v0.copy()
    for i in range(max_steps):
        out[i, :3] = p
        out[i, 3:] = v
        if p[2] < radius and v[2] < 0.0 and i > 0:
            return i + 1
        s = np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        v[0] -= h * k * s * v[0]
        v[1] -= h * k * s * v[1]
        v[2] += h * (gz - k * s * v[2])
        p += h * v
    return max_steps


def predict_flight(
    pos: np.ndarray, vel: np.ndarray, *, h: float = 1e-3, max_time: float = 4.0
) -> BallFlight:
    """Flight with drag and gravity, no contacts, until the centre comes down to ``z = r``.

    Same update as MuJoCo on a free ball (semi-implicit Euler, drag from the velocity at
    the start of each step), so before any contact it agrees with :func:`simulate_flight`
    to rounding.

    Returns
    -------
    BallFlight
        Samples every ``h`` from ``t = 0`` to the first below ``z = r`` while descending
        (or ``max_time``).
    """
    n = int(round(max_time / h)) + 1
    out = np.empty((n, 6))
    p0 = np.asarray(pos, dtype=float)
    v0 = np.asarray(vel, dtype=float)
    m = _predict(p0, v0, float(h), DRAG_K, GRAVITY[2], BALL_RADIUS, n, out)
    return BallFlight(t=h * np.arange(m), pos=out[:m, :3].copy(), vel=out[:m, 3:].copy())


@dataclass
class FlightOutcome:
    """Where a ball went after the hit (see :func:`flight_outcome`).

    Attributes
    ----------
    net_clear : bool
        The centre crossed the net plane above the cord plus the radius (and the ball
        did not come back).
    net_margin : float
        Height of the ball's bottom above the cord when crossing (m); ``nan`` if it never
        reached the net.
    landing : ndarray, shape (2,) or None
        World ``(x, y)`` of the first bounce beyond the net (m), or None.
    landing_time : float
        Time stamp of that bounce (s), ``nan`` if none.
    in_court : bool
        Cleared the net and landed in the opponent's singles court.
    """

    net_clear: bool
    net_margin: float
    landing: np.ndarray | None
    landing_time: float
    in_court: bool


def flight_outcome(t: np.ndarray, pos: np.ndarray) -> FlightOutcome:
    """Net clearance and landing point of a sampled path after the hit.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Time stamps (s) from the hit on.
    pos : ndarray, shape (N, 3)
        Ball centre (m, world).
    """
    x = pos[:, 0]
    ahead = np.flatnonzero((x[:-1] < court.NET_X) & (x[1:] >= court.NET_X))
    if ahead.size == 0:
        return FlightOutcome(False, float("nan"), None, float("nan"), False)
    i = int(ahead[0])
    w = (court.NET_X - x[i]) / (x[i + 1] - x[i])
    y_c, z_c = (1 - w) * pos[i, 1:] + w * pos[i + 1, 1:]
    margin = float(z_c - BALL_RADIUS - court.net_height(y_c))
    beyond = pos[i + 1 :]
    went_on = bool(np.all(beyond[:, 0] >= court.NET_X - BALL_RADIUS))
    clear = margin > 0 and went_on
    z = beyond[:, 2]
    down = np.flatnonzero((z[1:] <= BALL_RADIUS) & (z[:-1] > BALL_RADIUS))
    if down.size == 0 or not went_on:
        return FlightOutcome(clear, margin, None, float("nan"), False)
    k = int(down[0])
    w = (z[k] - BALL_RADIUS) / (z[k] - z[k + 1])
    p = (1 - w) * beyond[k] + w * beyond[k + 1]
    tt = t[i + 1 :]
    t_land = float((1 - w) * tt[k] + w * tt[k + 1])
    landing = p[:2].copy()
    return FlightOutcome(
        clear, margin, landing, t_land, bool(clear and court.in_singles_court(landing))
    )


@dataclass
class IncomingBall:
    """A ball already in flight, handed to :func:`dmp_lwppr.sim.humanoid.run_trajectory`.

    ``flight`` is its MuJoCo flight on the ball's own clock (e.g. from the ball machine's
    launch at 0); ``start_index`` is the sample at which the humanoid's simulation starts
    (its time 0), so ``sim time = flight.t - flight.t[start_index]``.

    Attributes
    ----------
    flight : BallFlight
        Sampled every ``timestep``, with ``angvel``.
    start_index : int
        Sample of the flight at simulation time 0.
    timestep : float
        The flight's (and the simulation's) step (s).
    drag : bool
        The simulation applies the air drag (as the flight did).
    """

    flight: BallFlight
    start_index: int
    timestep: float
    drag: bool = True

    @property
    def start_time(self) -> float:
        """Ball-clock time of simulation time 0 (s)."""
        return float(self.flight.t[self.start_index])

    def initial_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and angular velocity at simulation time 0, shape (3,) each."""
        k = self.start_index
        w = np.zeros(3) if self.flight.angvel is None else self.flight.angvel[k]
        return self.flight.pos[k].copy(), self.flight.vel[k].copy(), w.copy()

    def position(self, t: float | np.ndarray) -> np.ndarray:
        """Planned (contact-free) position at simulation time(s) ``t``, shape (3,) or (M, 3)."""
        tt = np.asarray(t, dtype=float) + self.start_time
        out = np.stack([np.interp(tt, self.flight.t, self.flight.pos[:, i]) for i in range(3)], -1)
        return out
