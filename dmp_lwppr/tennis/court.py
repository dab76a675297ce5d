"""The ITF tennis court of the humanoid scene: dimensions, the net, lines in or out.

World frame (``data/humanoid.xml``): z up, the player (pelvis at the origin) faces +x, its
left is +y. The court lies along x, centred on ``y = 0``:

- the player's baseline at ``x = NEAR_BASELINE_X = 1.0`` (the player stands 1 m behind
  it), the net at ``x = NET_X = 1.0 + 23.77 / 2 = 12.885``, the far (opponent's)
  baseline at ``x = FAR_BASELINE_X = 24.77``;
- singles sidelines at ``y = +-4.115`` (8.23 m), doubles at ``y = +-5.485`` (10.97 m);
  service lines 6.40 m either side of the net;
- the net cord is 0.914 m high at the centre and 1.07 m at the posts, 0.914 m outside the
  doubles sidelines (``y = +-6.399``), modelled as the parabola
  ``h(y) = 1.07 - (1.07 - 0.914) (1 - (y / 6.399)^2)``.

*Court coordinates* (used for landing targets, ``--target X,Y``): ``X`` metres beyond the
net towards the opponent's baseline (0..11.885 in the court), ``Y`` metres to the
player's left; :func:`to_world` / :func:`to_court` convert. A ball is *in* when its
centre lands with ``0 < X <= 11.885`` and ``|Y| <= 4.115`` (the lines are part of the
court and are measured to their outer edges).
"""

from __future__ import annotations

import numpy as np

#: Court length and widths (m), ITF rules of tennis.
LENGTH = 23.77
SINGLES_WIDTH = 8.23
DOUBLES_WIDTH = 10.97
#: Distance of the service lines from the net (m).
SERVICE_LINE = 6.40
#: Net cord height at the centre and at the posts (m).
NET_HEIGHT_CENTRE = 0.914
NET_HEIGHT_POST = 1.07
#: Posts stand 0.914 m outside the doubles sidelines.
POST_Y = DOUBLES_WIDTH / 2 + 0.914
#: Where the player's baseline, the net and the far baseline are (world x, m).
NEAR_BASELINE_X = 1.0
NET_X = NEAR_BASELINE_X + LENGTH / 2
FAR_BASELINE_X = NEAR_BASELINE_X + LENGTH
#: Default landing target, in court coordinates (m): 8 m beyond the net, on the centre
#: line (3.9 m inside the baseline).
DEFAULT_TARGET = (8.0, 0.0)


def net_height(y: float | np.ndarray) -> float | np.ndarray:
    """Height of the net cord (m) at lateral position ``y`` (m, world), shape of ``y``.

    ``h(y) = 1.07 - 0.156 (1 - (y / 6.399)^2)`` inside the posts; beyond them there is no
    net (``0``).
    """
    y = np.asarray(y, dtype=float)
    h = NET_HEIGHT_POST - (NET_HEIGHT_POST - NET_HEIGHT_CENTRE) * (1.0 - (y / POST_Y) ** 2)
    out = np.where(np.abs(y) <= POST_Y, h, 0.0)
    return float(out) if out.ndim == 0 else out


def to_world(xy: np.ndarray | tuple[float, float]) -> np.ndarray:
    """Court coordinates ``(X, Y)`` (m beyond the net, m to the left) -> world ``(x, y)``."""
    xy = np.asarray(xy, dtype=float)
    return np.stack([xy[..., 0] + NET_X, xy[..., 1]], axis=-1)


def to_court(xy: np.ndarray | tuple[float, float]) -> np.ndarray:
    """World ``(x, y)`` (m) -> court coordinates ``(X, Y)`` (see :func:`to_world`)."""
    xy = np.asarray(xy, dtype=float)
    return np.stack([xy[..., 0] - NET_X, xy[..., 1]], axis=-1)


def in_singles_court(xy_world: np.ndarray | tuple[float, float]) -> bool | np.ndarray:
    """Whether a landing point (world ``x, y``, m) is in the opponent's singles court.

    ``NET_X < x <= FAR_BASELINE_X`` and ``|y| <= SINGLES_WIDTH / 2`` (lines are in).
    """
    p = np.asarray(xy_world, dtype=float)
    inside = (p[..., 0] > NET_X) & (p[..., 0] <= FAR_BASELINE_X)
    inside &= np.abs(p[..., 1]) <= SINGLES_WIDTH / 2
    return bool(inside) if inside.ndim == 0 else inside


def parse_target(text: str) -> np.ndarray:
    """A landing target given as ``"X,Y"`` (m, court coordinates), checked by :func:`check_target`.

    Raises
    ------
    ValueError
        ``target: ...`` naming the text, if it is not two numbers inside the opponent's
        singles court.
    """
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"target: expected X,Y in metres, got {text!r}") from None
    return check_target((x, y))


def check_target(xy_court: np.ndarray | tuple[float, float]) -> np.ndarray:
    """Validate a landing target in court coordinates; returns it as a float array (2,).

    Raises
    ------
    ValueError
        Naming the value, if it is not two finite numbers inside the opponent's singles
        court (``0 < X <= 11.885``, ``|Y| <= 4.115``).
    """
    t = np.asarray(xy_court, dtype=float).reshape(-1)
    if t.shape != (2,) or not np.all(np.isfinite(t)):
        raise ValueError(f"target: expected two finite numbers X,Y (m), got {xy_court!r}")
    if not in_singles_court(to_world(t)):
        raise ValueError(
            f"target: ({t[0]:g}, {t[1]:g}) m is outside the opponent's singles court "
            f"(0 < X <= {LENGTH / 2:g} beyond the net, |Y| <= {SINGLES_WIDTH / 2:g})"
        )
    return t
