"""One returned ball from the machine's launch to its landing, as a single time series.

A return is simulated in three pieces on two clocks: the machine's flight (ball clock,
launch at 0; :mod:`dmp_lwppr.tennis.machine`), the humanoid's simulation from the swing's start
(:func:`dmp_lwppr.sim.humanoid.run_trajectory`, its time 0 at sample ``start_index`` of that
flight) and the hit ball's flight after it (``result.flight``, ball-only model). This
module joins them on the ball clock for the rerun recording and the filmstrip:

- before the swing the humanoid holds its first simulated posture and the ball follows
  the machine's flight;
- during the swing, the simulated configuration;
- after it, the last posture and the continued flight, up to just after the landing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from dmp_lwppr.sim import humanoid as sim
from dmp_lwppr.sim.model import object_id


@dataclass
class Story:
    """A return on the ball clock.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Seconds from the machine's launch, every ``step`` of the simulation.
    qpos : ndarray, shape (N, nq)
        Humanoid and ball configuration.
    ball : ndarray, shape (N, 3)
        Ball centre (m).
    swing_start : float
        Ball-clock time of the simulation's time 0 (s).
    contact_time : float or None
        Ball-clock time of the first racket contact (s).
    contact_point : ndarray, shape (3,) or None
    landing : ndarray, shape (2,) or None
        World (x, y) of the first bounce beyond the net (m).
    """

    t: np.ndarray
    qpos: np.ndarray
    ball: np.ndarray
    swing_start: float
    contact_time: float | None
    contact_point: np.ndarray | None
    landing: np.ndarray | None


def story(
    feed: Any, plan: Any, result: Any, model: mujoco.MjModel, *, step: int = 10,
    after_landing: float = 0.1,
) -> Story:  # fmt: skip
    """Join a return's three pieces (module docstring), every ``step`` samples of 1 ms.

    Parameters
    ----------
    feed : dmp_lwppr.tennis.machine.Feed
    plan : dmp_lwppr.tennis.aim.AimPlan
        Its ``incoming.start_index`` places the simulation on the ball clock.
    result : dmp_lwppr.sim.humanoid.SimResult
        With ``flight`` (``follow_ball`` > 0) to show the landing.
    step : int
        Keep every ``step``-th sample (1 ms each).
    after_landing : float
        Seconds kept after the landing (s).
    """
    bq = int(model.jnt_qposadr[object_id(model, "joint", sim.BALL_BODY)])
    k0 = plan.incoming.start_index
    t0 = float(feed.flight.t[k0])
    pre_t = feed.flight.t[:k0]
    pre_q = np.repeat(result.qpos[:1], k0, axis=0)
    pre_q[:, bq : bq + 3] = feed.flight.pos[:k0]
    parts_t, parts_q = [pre_t, result.t + t0], [pre_q, result.qpos]
    out = result.outcome
    if result.flight is not None:
        end = result.flight.t[-1]
        if out is not None and out.landing is not None:
            end = min(end, out.landing_time + after_landing)
        keep = result.flight.t <= end
        post_q = np.repeat(result.qpos[-1:], int(keep.sum()), axis=0)
        post_q[:, bq : bq + 3] = result.flight.pos[keep]
        parts_t.append(result.flight.t[keep] + t0)
        parts_q.append(post_q)
    t = np.concatenate(parts_t)[::step]
    qpos = np.concatenate(parts_q)[::step]
    c = result.contact
    return Story(
        t=t, qpos=qpos, ball=qpos[:, bq : bq + 3].copy(), swing_start=t0,
        contact_time=None if c is None else float(c.time + t0),
        contact_point=None if c is None else np.asarray(c.point, dtype=float),
        landing=None if out is None or out.landing is None else np.asarray(out.landing),
    )  # fmt: skip
