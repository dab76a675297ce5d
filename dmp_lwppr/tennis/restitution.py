"""The string-bed impact model of the aiming planner, and its calibration on MuJoCo.

With the string-bed normal ``n``, the racket-centre velocity ``v_r`` and the ball
velocity ``v_b`` before the impact, ``u = v_b - v_r``, ``u_n = (u . n) n``,
``u_t = u - u_n``:

    v_out = v_r - e u_n + alpha u_t,

``e`` the apparent coefficient of restitution along the normal (racket recoil included)
and ``alpha`` the tangential retention, fitted by linear least squares to simulated
impacts (:func:`calibrate_restitution`, samples from :func:`impact_sample`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Restitution:
    """Impact model ``v_out = v_r - e u_n + alpha u_t`` (module docstring).

    Attributes
    ----------
    e : float
        Apparent normal coefficient of restitution.
    alpha : float
        Fraction of the tangential relative velocity kept.
    delay : float
        The racket's normal and velocity are taken this long (s) after the ball first
        touches the face (the impact lasts a few ms while the racket turns).
    """

    e: float
    alpha: float
    delay: float = 0.0

    def outgoing(self, v_ball: np.ndarray, v_racket: np.ndarray, normal: np.ndarray) -> np.ndarray:
        """Ball velocity after the impact (m/s), shape (3,)."""
        n = normal / np.linalg.norm(normal)
        u = v_ball - v_racket
        un = np.dot(u, n) * n
        return v_racket - self.e * un + self.alpha * (u - un)


#: Calibrated on the MuJoCo impacts of 20 planned returns (seed 1, held out from the
#: benchmark's seed 0): ``python benchmarks/forehand.py --balls 20 --seed 1 --calibrate
#: --rehearsals 0`` -> e 0.468, alpha 0.791, delay 0 (velocity RMS 0.91 m/s).
RESTITUTION = Restitution(e=0.468, alpha=0.791, delay=0.0)


def calibrate_restitution(
    samples: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]],
    delay: float = 0.0,
) -> tuple[Restitution, float]:
    """Least-squares ``e`` and ``alpha`` from simulated impacts.

    Parameters
    ----------
    samples : sequence of (v_ball, v_racket, normal, v_out), each shape (3,)
        Ball velocity before the impact, racket-centre velocity and string-bed normal
        (``delay`` after the first touch), and the simulated ball velocity after it.
    delay : float
        Recorded in the result.

    Returns
    -------
    Restitution, float
        The model minimising ``sum || v_out - v_r + e u_n - alpha u_t ||^2`` (linear in
        e, alpha), and the RMS of its velocity error (m/s).
    """
    rows, rhs = [], []
    for v_b, v_r, normal, v_out in samples:
        n = normal / np.linalg.norm(normal)
        u = v_b - v_r
        un = np.dot(u, n) * n
        rows.append(np.column_stack([-un, u - un]))
        rhs.append(v_out - v_r)
    if len(rows) < 2:
        raise ValueError("samples: need at least two impacts to calibrate")
    a, b = np.concatenate(rows), np.concatenate(rhs)
    coef, *_ = np.linalg.lstsq(a, b, rcond=None)
    rms = float(np.sqrt(np.mean((a @ coef - b) ** 2)))
    return Restitution(e=float(coef[0]), alpha=float(coef[1]), delay=float(delay)), rms


def impact_sample(
    plan: Any, result: Any, delay: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """One calibration sample of a simulated return (None without a contact): the ball
    velocity before the impact and after it (simulated), and the planned racket velocity
    and normal ``delay`` after the simulated first touch (the plan's kinematics)."""
    c = result.contact
    if c is None or c.ball_velocity_before is None:
        return None
    x, n = plan.solution, len(plan.problem.swing.sel)
    kappa = float(x[2 * n + 1])
    phase = plan.phase + (c.time - plan.contact_time + delay) * kappa
    _, normal, v_r = plan.problem.racket(phase, x[:n], x[n : 2 * n], kappa)
    return c.ball_velocity_before, v_r, normal, c.ball_velocity_after
