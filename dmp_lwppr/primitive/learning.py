"""Learning data of a primitive: the demonstration turned into the forcing terms' targets.

Paper section 3.3, ``docs/formulation.md`` section 2. The demonstration is smoothed
(:mod:`dmp_lwppr.primitive.derivatives`), ``y0, g`` are the smoothed first and last
samples, the canonical system is integrated over the learning grid
(:func:`learning_grid`) and ``z`` along the smoothed ``y``; the target of each joint is::

    f_target = tau ydot / a_y - z          (from tau y' = a_y (f + z), eq. 9)

fitted as a function of ``(s, v)``: kernel input ``x = W_j(u(s))``, regression input
``v``. Amplitudes: a ``proportional`` joint has ``g_c = g``; a ``fixed`` one
``g_c = y0 + A_ref``, ``A_ref`` its range of motion signed towards its largest excursion;
automatic: proportional when ``|g - y0| > amplitude_threshold * range``.

Also here: the goals and starts given per joint (:func:`joint_vector`) and the
reproduction check of a fitted primitive on its demonstration
(:func:`reproduction_errors`, RMS error per joint and relative to its range).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from dmp_lwppr._validation import check_substeps, joint_name_problem
from dmp_lwppr.primitive import _kernels as _k
from dmp_lwppr.primitive.canonical import CanonicalSystem
from dmp_lwppr.primitive.constants import DEFAULT_TIME_SCALE, POLICIES
from dmp_lwppr.primitive.derivatives import smooth
from dmp_lwppr.primitive.forcing import apply_density_map, phase_warp, rf_density_map

if TYPE_CHECKING:  # pragma: no cover
    from dmp_lwppr.primitive.dmp import Primitive


def _joint_scales(v: np.ndarray, f: np.ndarray) -> dict[str, float]:
    """LWPPR normalisation of one joint: ``norm_u`` = max |v|, ``norm_out`` = max |f_target|.

    The regressor works in normalised units (LWPR's ``norm_in`` / ``norm_out``), and its
    ridge prior ``init_S2`` is in those units: without per-joint scales the slopes of a
    joint with a small ``v`` (a small amplitude) shrink towards 0 (``docs/decisions.md``,
    decision 7). Scales of 0 (a joint that does not move) fall back to 1. User-given
    values win.
    """
    su, sf = float(np.max(np.abs(v))), float(np.max(np.abs(f)))
    return {"norm_u": su if su > 0 else 1.0, "norm_out": sf if sf > 0 else 1.0}


def _scaled(p: Mapping[str, Any], duration: float) -> tuple[Any, dict[str, Any]]:
    """Smoothing bandwidth and regressor parameters for a demonstration of ``duration`` s.

    Up to ``time_scale`` seconds both are relative to the duration; beyond, they are those
    of ``time_scale`` seconds in absolute time: ``bandwidth * time_scale / duration`` and
    ``init_D * (duration / time_scale)^2`` (the RFs' input spans ``0 .. 1`` over the
    demonstration, so the same RF width in seconds needs that metric).
    """
    ts, bw, reg = p["time_scale"], p["bandwidth"], dict(p["regressor"])
    if ts is None or duration <= ts:
        return bw, reg
    if bw != "gcv":
        bw = bw * ts / duration
    init_d = reg.get("init_D")
    if isinstance(init_d, (int, float)) and not isinstance(init_d, bool):
        reg["init_D"] = float(init_d) * (duration / ts) ** 2
    return bw, reg


def _warp(p: Mapping[str, Any]) -> tuple[float, float] | None:
    """``(b, a_r)`` of the forcing terms' :func:`phase_warp`, or None for ``phase_input="s"``."""
    return (p["b"], p["a_r"]) if p["phase_input"] == "time" else None


def _kernel_input(s: np.ndarray, p: Mapping[str, Any]) -> np.ndarray:
    """The RFs' input for phases ``s``: :func:`phase_warp` of ``s``, or ``s`` itself."""
    return phase_warp(s, p["b"], p["a_r"]) if p["phase_input"] == "time" else s


def _canonical(p: Mapping[str, Any]) -> CanonicalSystem:
    return CanonicalSystem(a_s=p["a_s"], a_r=p["a_r"], b=p["b"], b_v=p["b_v"], a_v=p["a_v"],
                           max_step=p["max_step"])  # fmt: skip


def _joint_names(joint_names: Sequence[str] | None, n: int) -> tuple[str, ...]:
    if joint_names is None:
        return tuple(f"joint{j}" for j in range(n))
    if isinstance(joint_names, str):
        raise ValueError(
            f"joint_names: expected a sequence of {n} names, got the string {joint_names!r}"
        )
    names = tuple(joint_names)
    if len(names) != n:
        raise ValueError(f"joint_names: {len(names)} names for {n} joints (shape mismatch)")
    for i, name in enumerate(names):
        problem = joint_name_problem(name)
        if problem:
            raise ValueError(f"joint_names: entry {i} is {name!r}; {problem}")
    dup = sorted({n_ for n_ in names if names.count(n_) > 1})
    if dup:
        raise ValueError(f"joint_names: duplicated name(s) {dup}")
    return names


def _policies(spec: Any, names: tuple[str, ...], auto: np.ndarray) -> tuple[str, ...]:
    """Per-joint policy from ``spec`` (None, a policy, {name: policy} or a sequence)."""
    out = ["proportional" if a else "fixed" for a in auto]
    if spec is None:
        return tuple(out)
    if isinstance(spec, str):
        spec = dict.fromkeys(names, spec)
    elif not isinstance(spec, Mapping):
        seq = list(spec)
        if len(seq) != len(names):
            raise ValueError(f"policies: {len(seq)} policies for {len(names)} joints")
        spec = dict(zip(names, seq, strict=True))
    for name, pol in spec.items():
        if name not in names:
            raise ValueError(f"policies: unknown joint name {name!r} (joints: {', '.join(names)})")
        if pol not in POLICIES:
            raise ValueError(f"policies[{name!r}]: expected one of {POLICIES}, got {pol!r}")
        out[names.index(name)] = pol
    return tuple(out)


def _stage_times(t: np.ndarray, tau: float, max_h: float) -> tuple[np.ndarray, np.ndarray]:
    """RK4 stage times of the grid ``t`` (same substep rule as the canonical kernel)."""
    dt = np.diff(t)
    sub = dt / tau / max_h - 1e-9
    check_substeps("fit", 1.0, float(np.sum(np.maximum(1.0, np.ceil(sub)))),
                   f"the learning targets with max_step {max_h:g}")  # fmt: skip
    n_sub = np.maximum(1, np.ceil(sub)).astype(np.int64)
    per = 2 * n_sub
    idx = np.repeat(np.arange(dt.shape[0]), per)
    starts = np.cumsum(per) - per
    k = np.arange(idx.shape[0]) - np.repeat(starts, per)
    times = t[idx] + (k / np.repeat(per, per)) * dt[idx]
    return np.append(times, t[-1]), n_sub


#: The learning data are the smoothed demonstration on its own time stamps when it has
#: between LEARN_MIN and LEARN_MAX of them, otherwise on that many evenly spaced times
#: (the spline is evaluated there): a sparsely sampled demonstration (120 Hz) leaves too
#: few rows per receptive field, and beyond 5000 rows (a bandwidth of 0.2 % holds 10 of
#: them) more rows only cost fitting time (see docs/decisions.md).
LEARN_MIN = 1000
LEARN_MAX = 5000


def learning_grid(t: np.ndarray, time_scale: float | None = DEFAULT_TIME_SCALE) -> np.ndarray:
    """Times (s) of the learning data for a demonstration sampled at ``t`` (N,).

    With ``n_min = LEARN_MIN * max(1, duration / time_scale)`` (capped at ``LEARN_MAX``;
    ``LEARN_MIN`` for ``time_scale=None``): ``t`` itself if ``n_min <= N <= LEARN_MAX``,
    else ``clip(N, n_min, LEARN_MAX)`` evenly spaced times from ``t[0]`` to ``t[-1]``.
    """
    n = t.shape[0]
    duration = float(t[-1] - t[0])
    n_min = LEARN_MIN
    if time_scale is not None and duration > time_scale:
        n_min = min(LEARN_MAX, math.ceil(LEARN_MIN * duration / time_scale))
    if n_min <= n <= LEARN_MAX:
        return t
    return np.linspace(t[0], t[-1], min(max(n, n_min), LEARN_MAX))


def _targets(t: np.ndarray, Y: np.ndarray, p: Mapping[str, Any], policy_spec: Any,
             names: tuple[str, ...], density: Any = None) -> dict[str, Any]:  # fmt: skip
    sm = smooth(t, Y, bandwidth=_scaled(p, float(t[-1] - t[0]))[0], ends=p["ends"])
    y0 = sm.y[0].copy()
    g = sm.y[-1].copy()
    rom = np.ptp(sm.y, axis=0)
    # ranges and amplitudes at the rounding level of the spline (1e-11 relative) count as 0
    tiny = 1e-9 * np.maximum(1.0, np.abs(sm.y).max(axis=0))
    rom = np.where(rom > tiny, rom, 0.0)
    g = np.where(np.abs(g - y0) > tiny, g, y0)
    t_demo, t = t, learning_grid(t, p["time_scale"])
    if t is t_demo:
        y_l, yd_l = sm.y, sm.yd
    else:
        y_l, yd_l = sm.spline(t), sm.spline(t, 1)
    auto = np.abs(g - y0) > p["amplitude_threshold"] * rom
    auto &= g != y0
    policies = _policies(policy_spec, names, auto)
    # fixed amplitude: the range of motion, signed towards the largest excursion
    ext = sm.y[np.argmax(np.abs(sm.y - y0), axis=0), np.arange(y0.shape[0])]
    sign = np.where(ext >= y0, 1.0, -1.0)
    a_ref = sign * np.where(rom > 0, rom, 1.0)
    prop = np.array([pol == "proportional" for pol in policies])
    bad = prop & (g == y0)
    if np.any(bad):
        raise ValueError(
            f"policies: joint(s) {[names[j] for j in np.flatnonzero(bad)]} cannot be "
            "proportional: their demonstrated goal equals their start"
        )
    gc = np.where(prop, g, y0 + a_ref)
    amp = gc - y0
    tau = float(t[-1] - t[0])
    trel = t - t[0]
    cs = _canonical(p)
    canon = cs.integrate(trel, y0=y0, gc=gc, tau=tau)
    t_stage, n_sub = _stage_times(trel, tau, p["max_step"])
    y_stage = sm.spline(t_stage + t[0])
    z = _k.z_along(t_stage, np.ascontiguousarray(y_stage), n_sub, tau, g, p["a_z"], p["b_z"])
    f_target = tau * yd_l / p["a_y"] - z
    u = _kernel_input(canon["s"], p)
    if density is None and p["rf_density"] is not None:
        density = rf_density_map(u, f_target, floor=p["rf_density"])
    x = u if density is None else apply_density_map(u, *density)
    return {
        "t": t, "y": y_l, "yd": yd_l, "z": z, "f_target": f_target, "u": u,
        "kernel_input": x, **canon, "_y0": y0, "_g": g, "_gc": gc, "_amp": amp, "_rom": rom,
        "_policies": policies, "_tau": tau, "_density": density,
    }  # fmt: skip


def joint_vector(
    joint_names: Sequence[str], name: str, value: Any, default: np.ndarray
) -> np.ndarray:
    """``value`` as a (J,) array: None gives ``default``, a dict ``{joint name: value}``
    overrides those joints of ``default``; ``ValueError`` naming ``name`` otherwise."""
    if value is None:
        return default.copy()
    if isinstance(value, Mapping):
        out = default.copy()
        for key, val in value.items():
            if key not in joint_names:
                raise ValueError(f"{name}: unknown joint name {key!r} "
                                 f"(joints: {', '.join(joint_names)})")  # fmt: skip
            try:
                fval = float(val)
            except (TypeError, ValueError):
                raise ValueError(f"{name}[{key!r}]: not a number: {val!r}") from None
            if not math.isfinite(fval):
                raise ValueError(f"{name}[{key!r}]: non-finite value {fval!r}")
            out[joint_names.index(key)] = fval
        return out
    n = len(joint_names)
    try:
        arr = None if isinstance(value, str) else np.array(value, dtype=float)
    except (TypeError, ValueError):
        arr = None
    if arr is not None and arr.ndim == 0 and n == 1:
        arr = arr.reshape(1)
    if arr is None or arr.shape != (n,):
        got = f"shape {arr.shape}" if arr is not None else repr(value)
        raise ValueError(
            f"{name}: expected shape ({n},) or a dict {{joint name: value}}, got {got}"
        )
    if not np.all(np.isfinite(arr)):
        j = int(np.flatnonzero(~np.isfinite(arr))[0])
        raise ValueError(
            f"{name}: non-finite value {float(arr[j])!r} for joint {joint_names[j]!r}"
        )
    return arr


def reproduction_errors(
    primitive: Primitive, t: Any, positions: Any
) -> tuple[np.ndarray, np.ndarray]:
    """RMS reproduction error of a primitive on its demonstration, per joint.

    The primitive is rolled out on its own goal and duration with the demonstration's
    median time step; the rollout is linearly interpolated onto the demonstration's time
    stamps (taken relative to their first) and compared with the recorded positions.

    Parameters
    ----------
    primitive : Primitive
        A primitive fitted to the demonstration.
    t : array_like, shape (N,)
        The demonstration's time stamps in seconds.
    positions : array_like, shape (N, J)
        The demonstrated positions (joint units).

    Returns
    -------
    rms : ndarray, shape (J,)
        Root-mean-square error, joint units.
    rel : ndarray, shape (J,)
        ``rms`` divided by each joint's range of motion ``max - min`` (NaN for a joint
        that does not move).
    """
    t = np.asarray(t, dtype=float)
    positions = np.asarray(positions, dtype=float)
    rel_t = t - t[0]
    dt = float(np.median(np.diff(t)))
    traj = primitive.rollout(duration=float(rel_t[-1]), dt=dt)
    y = np.column_stack(
        [np.interp(rel_t, traj.t - traj.t[0], traj.y[:, j]) for j in range(positions.shape[1])]
    )
    rms = np.sqrt(np.mean((y - positions) ** 2, axis=0))
    span = np.ptp(positions, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        rel = np.where(span > 0, rms / np.where(span > 0, span, 1.0), np.nan)
    return rms, rel
