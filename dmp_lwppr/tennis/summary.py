"""The figures of the showcase's ``summary.json`` and the table ``dmp-lwppr demo`` prints.

Time-scaling error of a rollout at speed ``k`` against the one at speed 1 (docs/formulation.md,
temporal invariance ``y_{tau'}(t) = y_tau(t tau / tau')``), per joint over its range:

    e = max_j max_t |y_k(t) - y_1(k t)| / ptp(y_1,j),

per ball the landing error ``|landing - target|`` (m, world x, y) and the rates over the
balls (hit, over the net, in the opponent's singles court).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from dmp_lwppr.tennis import court

__all__ = ["ball_record", "format_summary", "rates", "shown_ball", "time_scaling_error",
           "worst_joint"]  # fmt: skip


def _resampled(traj: Any, t: np.ndarray) -> np.ndarray:
    """Positions of ``traj`` (M, J) linearly interpolated at times ``t`` (N,) -> (N, J)."""
    return np.stack([np.interp(t, traj.t, traj.y[:, j]) for j in range(traj.n_joints)], axis=1)


def time_scaling_error(base: Any, scaled: Any) -> float:
    """Worst joint of ``max_t |y_scaled(t) - y_base(t * speed)| / range`` (dimensionless)."""
    k = scaled.speed / base.speed
    t = scaled.t[scaled.t * k <= base.t[-1]]
    yb = _resampled(base, t * k)
    ys = _resampled(scaled, t)
    rng = np.maximum(np.ptp(base.y, axis=0), 1e-9)
    return float(np.max(np.abs(ys - yb) / rng))


def worst_joint(errors: np.ndarray) -> int:
    """Index of the moving joint (finite error) with the largest reproduction error."""
    return int(np.argmax(np.where(np.isfinite(errors), errors, -1.0)))


def ball_record(feed: Any, result: Any, contact: np.ndarray, target: np.ndarray) -> dict[str, Any]:
    """The summary's entry for one ball."""
    c, out = result.contact, result.outcome
    landed = c is not None and out.landing is not None
    return {
        "contact_offset_m": [round(float(v), 4) for v in feed.contact_point - contact],
        "incoming_speed_mps": float(np.linalg.norm(feed.flight.state_at(feed.contact_time)[1])),
        "hit": c is not None,
        "racket_speed_mps": float(np.linalg.norm(c.racket_velocity)) if c else None,
        "ball_exit_speed_mps": float(np.linalg.norm(c.ball_velocity_after)) if c else None,
        "net_clear": bool(c is not None and out.net_clear),
        "in_court": bool(c is not None and out.in_court),
        "landing_m": [round(float(v), 3) for v in court.to_court(out.landing)] if landed else None,
        "landing_error_m": float(np.linalg.norm(out.landing - target)) if landed else None,
        "tracking_rms_rad": float(result.tracking_rms),
    }


def rates(balls: list[dict[str, Any]]) -> dict[str, float | None]:
    """Rates and means over the balls (landing error: over those that landed beyond the
    net; None when no ball did)."""

    def mean(key: str) -> float | None:
        values = [b[key] for b in balls if b[key] is not None]
        return float(np.mean(values)) if values else None

    return {
        "hit_rate": float(np.mean([b["hit"] for b in balls])),
        "net_clear_rate": float(np.mean([b["net_clear"] for b in balls])),
        "in_court_rate": float(np.mean([b["in_court"] for b in balls])),
        "landing_error_m": mean("landing_error_m"),
        "racket_speed_mps": mean("racket_speed_mps"),
        "ball_exit_speed_mps": mean("ball_exit_speed_mps"),
    }


def shown_ball(balls: list[dict[str, Any]]) -> int:
    """The return to show: the in-court ball whose contact is farthest from the
    demonstrated one (else the farthest hit, else the first)."""
    far = np.argsort([-np.linalg.norm(b["contact_offset_m"]) for b in balls])
    for key in ("in_court", "hit"):
        for i in far:
            if balls[int(i)][key]:
                return int(i)
    return 0


def _target_text(target: list[float]) -> str:
    return f"{target[0]:g},{target[1]:g} m"


def _num(value: float | None, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def format_summary(summary: dict[str, Any]) -> str:
    """The short table ``dmp-lwppr demo`` prints.

    Parameters
    ----------
    summary : dict
        As returned by :func:`run`.

    Returns
    -------
    str
    """
    r = summary["reproduction"]
    t = summary["timings_s"]
    lines = [
        "figure                                   value",
        "---------------------------------------  ----------------",
        f"reproduction, worst joint RMS / range    {r['worst_rms_over_range']:.3%} ({r['worst_joint']})",
        f"reproduction, mean joint RMS / range     {r['mean_rms_over_range']:.3%}",
        f"speed x0.5 vs time-stretched original    {summary['time_scaling_error_over_range']['x0.5']:.1e} of range",
        f"speed x2 vs time-compressed original     {summary['time_scaling_error_over_range']['x2']:.1e} of range",
        f"tracking RMS in MuJoCo (reproduction)    {summary['tracking_rms_rad']:.4f} rad",
        f"balls from the machine hit               {sum(b['hit'] for b in summary['balls'])}/{len(summary['balls'])} ({summary['hit_rate']:.0%})",
        f"over the net                             {summary['net_clear_rate']:.0%}",
        f"in the opponent's singles court          {summary['in_court_rate']:.0%}",
        f"{'mean landing error, target ' + _target_text(summary['target_m']):<41}{_num(summary['landing_error_m'], '.2f')} m",
        f"racket speed at contact                  {_num(summary['racket_speed_mps'], '.1f')} m/s",
        f"ball speed off the racket                {_num(summary['ball_exit_speed_mps'], '.1f')} m/s",
        f"simulation real-time factor              {summary['realtime_factor']:.1f}",
        f"fit time                                 {t['fit_s'] * 1e3:.0f} ms",
        f"total time                               {t['total_s']:.1f} s",
    ]
    return "\n".join(lines)
