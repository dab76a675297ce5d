"""Time series of a primitive in rerun: joints, canonical states, LWPPR receptive fields.

Every series lives on one shared time line ``time`` (a duration, seconds) and is sent with
one ``send_columns`` call per entity. Entity layout (``<joint>`` and ``<label>`` escaped
with ``rr.escape_entity_path_part``):

- ``/joints/<joint>/<label>``: position (rad or m) of the demonstration (label
  ``demonstration``), the reproduction (``reproduction``) and every other rollout;
- ``/joints/<joint>/velocity/<label>``: the matching velocities (per s). A demonstration
  without velocities gets ``np.gradient`` of its positions (second-order central
  differences), for display only;
- ``/canonical/s``: phase of the reproduction (the same for every joint, eq. 9);
- ``/canonical/r/<joint>``, ``/canonical/v/<joint>``, ``/canonical/x/<joint>``: the
  reproduction's goal tracker, scaling variable and its integral;
- ``/canonical/f/<joint>/<label>``: forcing term ``f(s, v)`` of each rollout, and
  ``/canonical/f/<joint>/target`` the learning target ``f_target`` on the learning
  time grid (from ``Primitive.learning_targets``);
- ``/lwppr/<joint>/centers``, ``/widths``, ``/slopes``: bar charts over the receptive
  fields (ordered by centre) of centre ``c_k`` (in the RFs' input, a fixed function of
  ``s``: ``Primitive.forcing_table.kernel_input``), width ``1 / sqrt(D_k)`` and
  slope ``beta_k`` (f per unit of ``v``);
- ``/lwppr/<joint>/fields``: each field's activation curve ``w_k(s)`` (eq. 1) over
  ``c_k +- 4`` widths, drawn as a 2-D line strip with ``s`` to the right and ``w`` upwards
  (stored as ``(s, -w)`` because rerun's 2-D views point ``y`` down);
- ``/lwppr/<joint>/activation``: ``w_k(s(t))`` along the reproduction, one scalar per
  field per time step (a multi-series plot), names ``rf<k>``.

Scalars are stored as float64 (exact); time stamps as integer nanoseconds (rounded).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import rerun as rr

#: Labels that would collide with the layout above.
RESERVED_LABELS = ("velocity", "target")

DEMO_COLOR = (220, 220, 220)
TARGET_COLOR = (150, 150, 150)
REPRO_COLOR = (31, 119, 180)
PALETTE = (
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (188, 189, 34),
    (23, 190, 207),
)

#: Number of samples of each drawn activation curve, over ``c_k +- CURVE_HALF_WIDTH``
#: widths.
CURVE_SAMPLES = 61
CURVE_HALF_WIDTH = 4.0


@dataclass
class JointSeries:
    """One labelled set of joint trajectories on a common time grid.

    Attributes
    ----------
    label : str
    t : ndarray, shape (M,)
        Seconds.
    y, yd : ndarray, shape (M, J)
        Positions and velocities.
    joint_names : tuple of str, length J
    color : tuple of int
        RGB of the series' line.
    """

    label: str
    t: np.ndarray
    y: np.ndarray
    yd: np.ndarray
    joint_names: tuple[str, ...]
    color: tuple[int, int, int]


def part(name: str) -> str:
    """Escape one entity-path part (a joint name or a label)."""
    return rr.escape_entity_path_part(str(name))


def check_label(label: str, *, argument: str) -> str:
    """Return ``label`` as a string, rejecting empty and reserved labels.

    Raises
    ------
    ValueError
        Naming ``argument`` and the label.
    """
    label = str(label)
    if not label:
        raise ValueError(f"{argument}: labels must be non-empty strings")
    if label in RESERVED_LABELS:
        raise ValueError(f"{argument}: label {label!r} is reserved (reserved: {RESERVED_LABELS})")
    return label


def to_ns(t: np.ndarray) -> np.ndarray:
    """Seconds (M,) to ``timedelta64[ns]``, rounded to the nearest nanosecond."""
    return np.round(np.asarray(t, dtype=float) * 1e9).astype(np.int64).astype("timedelta64[ns]")


def time_column(timeline: str, t: np.ndarray) -> rr.TimeColumn:
    """A rerun duration column for time stamps ``t`` (M,) in seconds (nearest ns)."""
    return rr.TimeColumn(timeline, duration=to_ns(t))


def rf_activations(x: np.ndarray, centers: np.ndarray, D: np.ndarray) -> np.ndarray:
    """Receptive-field activations ``w_k(x) = exp(-0.5 (x - c_k)^T D_k (x - c_k))`` (eq. 1).

    Parameters
    ----------
    x : ndarray, shape (M, d_x)
        Kernel inputs (for a primitive: the phase ``s``, d_x = 1).
    centers : ndarray, shape (K, d_x)
    D : ndarray, shape (K, d_x, d_x)
        Distance metrics (symmetric positive definite).

    Returns
    -------
    ndarray, shape (M, K)
    """
    x = np.asarray(x, dtype=float)
    diff = x[:, None, :] - np.asarray(centers, dtype=float)[None, :, :]
    quad = np.einsum("mki,kij,mkj->mk", diff, np.asarray(D, dtype=float), diff)
    return np.exp(-0.5 * quad)


def log_series(
    rec: rr.RecordingStream,
    path: str,
    time_col: rr.TimeColumn,
    values: np.ndarray,
    *,
    name: str,
    color: tuple[int, int, int],
    width: float = 1.5,
) -> None:
    """One scalar series: values (M,) as a column, its line style once (static)."""
    rec.send_columns(path, indexes=[time_col], columns=rr.Scalars.columns(scalars=values))
    rec.log(path, rr.SeriesLines(colors=[color], names=[name], widths=[width]), static=True)


def log_joints(
    rec: rr.RecordingStream, series: list[JointSeries], *, timeline: str = "time"
) -> None:
    """Positions and velocities of every labelled series under ``/joints``."""
    for s in series:
        time_col = time_column(timeline, s.t)
        lab = part(s.label)
        for j, joint in enumerate(s.joint_names):
            root = f"/joints/{part(joint)}"
            log_series(rec, f"{root}/{lab}", time_col, s.y[:, j], name=s.label, color=s.color)
            log_series(
                rec, f"{root}/velocity/{lab}", time_col, s.yd[:, j], name=s.label, color=s.color
            )


def log_canonical(
    rec: rr.RecordingStream,
    trajectory,
    *,
    label: str,
    color: tuple[int, int, int],
    full: bool,
    timeline: str = "time",
) -> None:
    """Canonical states of a :class:`~dmp_lwppr.Trajectory` under ``/canonical``.

    With ``full`` (the reproduction) ``s, r, v, x`` are logged; the forcing term ``f`` of
    any trajectory goes to ``/canonical/f/<joint>/<label>``.
    """
    states = trajectory.states
    time_col = time_column(timeline, trajectory.t)
    if full and "s" in states:
        log_series(rec, "/canonical/s", time_col, states["s"][:, 0], name="s", color=color)
    for j, joint in enumerate(trajectory.joint_names):
        jp = part(joint)
        if full:
            for key in ("r", "v", "x"):
                if key in states:
                    log_series(
                        rec,
                        f"/canonical/{key}/{jp}",
                        time_col,
                        states[key][:, j],
                        name=f"{key} {joint}",
                        color=PALETTE[j % len(PALETTE)],
                    )
        if "f" in states:
            log_series(
                rec,
                f"/canonical/f/{jp}/{part(label)}",
                time_col,
                states["f"][:, j],
                name=label,
                color=color,
            )


def log_targets(
    rec: rr.RecordingStream,
    t: np.ndarray,
    f_target: np.ndarray,
    joint_names: tuple[str, ...],
    *,
    timeline: str = "time",
) -> None:
    """Learning targets ``f_target`` (N, J) on the demonstration grid ``t`` (N,)."""
    time_col = time_column(timeline, t)
    for j, joint in enumerate(joint_names):
        log_series(
            rec,
            f"/canonical/f/{part(joint)}/target",
            time_col,
            f_target[:, j],
            name="target",
            color=TARGET_COLOR,
            width=3.0,
        )


def sorted_fields(
    local_models, *, joint: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Centres, distance metrics, widths and slopes of a 1-D split-mode LWPPR, by centre.

    Parameters
    ----------
    local_models : LocalModels
        From ``LWPPR.local_models()``: ``centers (K, 1)``, ``D (K, 1, 1)``,
        ``beta (K, 1)``.
    joint : str
        For error messages.

    Returns
    -------
    centers : ndarray, shape (K,)
    D : ndarray, shape (K,)
    widths : ndarray, shape (K,)
        ``1 / sqrt(D_k)``, the standard deviation of the Gaussian ``w_k`` in ``s``.
    slopes : ndarray, shape (K,)

    Raises
    ------
    ValueError
        If the kernel or regression input is not one-dimensional.
    """
    centers = np.asarray(local_models.centers, dtype=float)
    D = np.asarray(local_models.D, dtype=float)
    beta = np.asarray(local_models.beta, dtype=float)
    k = centers.shape[0]
    if centers.shape != (k, 1) or D.shape != (k, 1, 1) or beta.shape != (k, 1):
        raise ValueError(
            f"regressor of joint {joint!r}: expected a 1-D kernel on s and a 1-D regression "
            f"input v (centers (K, 1), D (K, 1, 1), beta (K, 1)), got centers {centers.shape}, "
            f"D {D.shape}, beta {beta.shape}"
        )
    order = np.argsort(centers[:, 0], kind="stable")
    c, d, b = centers[order, 0], D[order, 0, 0], beta[order, 0]
    return c, d, 1.0 / np.sqrt(d), b


def log_lwppr(
    rec: rr.RecordingStream,
    joint: str,
    local_models,
    *,
    t: np.ndarray | None,
    s: np.ndarray | None,
    timeline: str = "time",
) -> int:
    """Receptive fields of one joint's LWPPR under ``/lwppr/<joint>``.

    Parameters
    ----------
    joint : str
    local_models : LocalModels
        The regressor's exported fields (see :func:`sorted_fields`).
    t, s : ndarray, shape (M,), optional
        Time and phase of the reproduction; activations over time are logged when given.

    Returns
    -------
    int
        Number of receptive fields logged.
    """
    centers, D, widths, slopes = sorted_fields(local_models, joint=joint)
    k = centers.shape[0]
    if k == 0:
        return 0
    root = f"/lwppr/{part(joint)}"
    rec.log(f"{root}/centers", rr.BarChart(centers, color=REPRO_COLOR), static=True)
    rec.log(f"{root}/widths", rr.BarChart(widths, color=PALETTE[1]), static=True)
    rec.log(f"{root}/slopes", rr.BarChart(slopes, color=PALETTE[0]), static=True)
    # each curve on its own grid, c_k +- CURVE_HALF_WIDTH widths, so narrow fields are smooth
    u = np.linspace(-CURVE_HALF_WIDTH, CURVE_HALF_WIDTH, CURVE_SAMPLES)
    x = centers[:, None] + widths[:, None] * u[None, :]  # (K, CURVE_SAMPLES)
    w_curve = np.exp(-0.5 * D[:, None] * (x - centers[:, None]) ** 2)
    strips = np.stack([x, -w_curve], axis=-1)
    colors = [PALETTE[i % len(PALETTE)] for i in range(k)]
    names = [f"rf{i}" for i in range(k)]
    span = float(np.max(x) - np.min(x))
    rec.log(
        f"{root}/fields",
        rr.LineStrips2D(
            strips, colors=colors, labels=names, show_labels=k <= 12, radii=[0.002 * span]
        ),
        static=True,
    )
    if t is not None and s is not None:
        w = rf_activations(np.asarray(s, dtype=float)[:, None], centers[:, None], D[:, None, None])
        rec.send_columns(
            f"{root}/activation",
            indexes=[time_column(timeline, t)],
            columns=rr.Scalars.columns(scalars=w.ravel()).partition(np.full(len(t), k)),
        )
        rec.log(f"{root}/activation", rr.SeriesLines(colors=colors, names=names), static=True)
    return k
