"""Movement primitives: one copy of the paper's eq. (9) per joint, LWPPR as forcing term.

For each joint ``j`` (all joints are lanes of one vectorised state; FORMULATION.md
section 2)::

    tau z' = a_z (b_z (g - y) - z)                     transformation system
    tau y' = a_y (f(s, v) + z)
    tau s' = a_s (-s + (1 - s) b (g_c - r)^2 / A^2)    canonical system, on g_c
    tau r' = a_r (g_c - r)                             (dmp_lwppr.primitive.canonical)
    tau v' = a_v (b_v (g_c - x) - v)
    tau x' = v
    f(s, v) = sum_k w_k(x) beta_k v / sum_k w_k(x)     LWPPR in split mode (eq. 8),
    x = W_j(u(s)),  u(s) = (ln b - ln(s / (1 - s))) / (2 a_r)     RF input, a function of s

with ``A = g_c - y0``, critical damping ``a_z = 4 a_y b_z`` and ``a_v = 4 b_v``,
``s(0) = b / (1 + b)``, ``r = x = y = y0``, ``z = v = 0`` at ``t = 0``. ``tau`` multiplies
every derivative: the speed factor divides ``tau``. Units: ``y, r, x, g`` in joint units
(rad), ``z, f, v`` in joint units per unit of ``tau``, ``s`` dimensionless, ``tau`` in s.

Amplitude policies (FORMULATION.md, "degenerate amplitude"): a ``proportional`` joint has
``g_c = g`` (the movement scales with ``g - y0``); a ``fixed`` joint has
``g_c = y0 + A_ref`` with ``A_ref`` its demonstrated range of motion signed towards its
largest excursion (the shape is kept and only shifted). Automatic: proportional when
``|g - y0| > amplitude_threshold * range``. A new goal on the other side of the start
from the demonstrated goal for a proportional joint is handled as ``opposite_goal`` says:
``"fixed"`` (default: that joint runs with the demonstrated amplitude, shape unflipped),
``"mirror"`` (scale by the negative ratio: the shape is mirrored, on request only) or
``"raise"`` (``ValueError``).

Learning (paper section 3.3, FORMULATION.md section 2): the demonstration is smoothed
(:mod:`dmp_lwppr.primitive.derivatives`; ``ends="rest"``: zero velocity and acceleration at both
ends), ``y0, g`` are the smoothed first and last samples, the canonical system is
integrated over the learning grid (:func:`learning_grid`: the demonstration's own time
stamps, or 1000-5000 evenly spaced times of its spline) and ``z`` along the smoothed
``y``; the target ``f_target = tau ydot / a_y - z`` is fitted as a function of
``(s, v)`` by one :class:`dmp_lwppr.lwppr.regressor.LWPPR` per joint (kernel input
``X = W_j(u(s))``, regression input ``U = v``, ``intercept=False``, batch ``fit``). The
system starts at rest (``v = z = 0``, so ``y' = 0`` at ``t = 0``): a demonstration that
does not start at rest cannot be reproduced at its beginning (fit it with
``ends="free"`` to keep its smoothed start velocity in ``f_target``).

RF input (FORMULATION.md, "kernel input of the forcing term"). ``u(s)`` (:func:`phase_warp`)
inverts the phase's equilibrium, so ``u`` is within 0.05 of ``t / tau`` along a movement
(0 / 0.09 / 0.47 / 0.95 at ``t / tau`` = 0 / 0.1 / 0.5 / 1 with the default constants):
RFs of one width in ``u`` have one width in time, where on ``s`` they were wide at both
ends (``s`` moves slowly there). ``W_j`` (:func:`rf_density_map`) makes them narrower
where ``f_target`` changes quickly: its slope is
``floor + (1 - floor) sqrt(|df_target/du| / max)`` (``floor = rf_density = 0.25``), so
the RFs are up to 4 times narrower in the fast segments of a movement than where it is
slow, and the slow parts keep wide RFs that average the demonstration's noise.

Defaults (measured; reproduction = worst joint's RMS error / range of motion over the
synthetic suite at the demonstration's own goal and duration, ``benchmarks/primitive.py``):

- transformation ``a_y = 1``, ``b_z = 6.25`` (``a_z = 25``; measured with the forcing
  term of schema 1, RFs on ``s``): 0.40 % on seed 0, against
  0.45 % for ``b_z = 3``, 0.71 % for ``b_z = 12``, 0.45 % for ``a_y = 0.5``, 0.75 % for
  ``a_y = 2``;
- canonical constants: see :class:`dmp_lwppr.primitive.canonical.CanonicalSystem`;
- forcing term (``python benchmarks/primitive.py --sweep-rf``; sub-movement suite of
  :func:`dmp_lwppr.experiments.synthetic.submovement_suite`, worst joint against the noise-free
  movement, seeds 0/1/2; smooth 7-joint demonstration RMSE; the suite above): LWPPR
  ``init_D = 20000`` in units of ``W`` (0 .. 1 over the demonstration), ``rf_density =
  0.25``, ``init_S2 = 1e-6``: 0.22 / 0.26 / 0.25 %, 0.85 / 0.81 / 0.82 mrad, 0.21 / 0.21
  / 0.18 %, 57 RFs per joint. ``init_D = 40000``: 0.12-0.13 %, 0.41-0.43 mrad, 81 RFs,
  but the narrower RFs follow the noise: accelerations 12 % rougher than the noise-free
  demonstration's (RMS ``ydd`` ratio on ``via_points``, 7.5 % at 20000), fit time +40 %.
  Without the density map (one width in ``u``) the same accuracy takes ``init_D =
  100000`` and 119 RFs (0.26-0.29 %), and the fast segments of ``sub500`` are 3.1 % off
  against 0.64 % (``tests/test_primitive.py::test_fast_segments_are_resolved``); on ``s``
  with the previous defaults the sub-movement suite was 2.0-3.9 % off. Floors: 0.1 gives
  0.23 % (same RFs, rougher), 0.5 gives 0.45 %. ``init_S2 = 1e-6``: LWPPR's ridge prior
  is in normalised units, ``v / max |v|`` is below 0.07 in the last tenth of a movement,
  and ``init_S2 = 1e-3`` shrank the slopes there: 0.61 % instead of 0.24 %.
  ``w_gen = 0.05``: ``w_gen = 0.1`` gives the same error with 15 % more RFs.
  ``w_cutoff = 1e-5`` (LWPPR's 1e-3 makes ``f`` jump by up to 1.5e-4 of the peak
  velocity where an RF crosses the cutoff; 1e-5 brings that to 3e-5, so ``ydd``
  integrates back to ``yd`` within 6e-5 instead of 6e-3, for about 30 % more RF
  evaluations);
- ``time_scale = 2`` s: beyond it the smoothing bandwidth and the RF widths are absolute
  (a 6 s sub-movement demonstration is reproduced at 0.09 % of range, against 0.69 %
  with widths relative to its duration; ``docs/decisions.md``, decision 17);
- ``amplitude_threshold = 0.2``: a joint whose ``|g - y0|`` is below 20 % of its range
  (an out-and-back joint) would have its whole excursion rescaled by more than five times
  the relative goal change under the proportional policy, so it gets ``fixed``.

Hot paths (rollout, step) never call ``predict``: each joint's
``local_models()`` is copied once into padded (J, K_max) arrays (:class:`ForcingTable`)
evaluated inside numba loops (:mod:`dmp_lwppr.primitive._kernels`). Anything with a
``local_models()`` returning centres, metrics and local slopes could replace LWPPR.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from dmp_lwppr._validation import MAX_TIME_S, check_substeps, joint_name_problem
from dmp_lwppr.primitive import _kernels as _k
from dmp_lwppr.primitive.canonical import (
    DEFAULT_A_R,
    DEFAULT_A_S,
    DEFAULT_B,
    DEFAULT_B_V,
    DEFAULT_MAX_STEP,
    CanonicalSystem,
)
from dmp_lwppr.primitive.derivatives import DEFAULT_BANDWIDTH, ENDS, check_samples, smooth
from dmp_lwppr.primitive.trajectory import Trajectory
from dmp_lwppr.recording import _files, _h5

PRIMITIVE_SCHEMA_VERSION = 2
POLICIES = ("proportional", "fixed")
OPPOSITE_GOAL = ("fixed", "mirror", "raise")
#: Kernel input of the forcing terms' receptive fields: ``"time"`` (default),
#: :func:`phase_warp` of ``s``, close to the fraction of the movement time, so that RFs of
#: one width resolve the same time span anywhere in the movement; ``"s"``, the phase itself
#: (schema-1 files), whose RFs are wide in time where ``s`` moves slowly (both ends).
PHASE_INPUTS = ("time", "s")

#: Default transformation constants (per unit of tau); a_z = 4 a_y b_z unless given.
DEFAULT_A_Y = 1.0
DEFAULT_B_Z = 6.25
DEFAULT_AMPLITUDE_THRESHOLD = 0.2
#: Duration (s) beyond which the smoothing bandwidth and the RF widths stop growing with the
#: demonstration: a fast sub-movement lasts about 0.1 s however long the recording.
DEFAULT_TIME_SCALE = 2.0

#: Default LWPPR parameters for the forcing terms (split mode, kernel on s, slope on v).
DEFAULT_REGRESSOR_PARAMS: dict[str, Any] = {
    "init_D": 20000.0, "w_gen": 0.05, "w_cutoff": 1e-5, "init_S2": 1e-6,
}  # fmt: skip

#: A proportional joint whose new ``|g - y0|`` is below this fraction of its demonstrated
#: amplitude is treated like an opposite goal (its canonical system would be degenerate).
_AT_START = 1e-9

_FIT_PARAMS = (
    "a_z", "b_z", "a_y", "a_s", "a_r", "b", "a_v", "b_v", "max_step",
    "amplitude_threshold", "policies", "opposite_goal", "bandwidth", "ends", "phase_input",
    "rf_density", "time_scale", "regressor",
)  # fmt: skip


def _regressor_class() -> type:
    from dmp_lwppr.lwppr.regressor import LWPPR

    return LWPPR


# --------------------------------------------------------------------------------------
# The function-approximator interface: padded receptive-field tables


def phase_warp(s: Any, b: float, a_r: float) -> np.ndarray:
    """The kernel input of the forcing terms: ``u = (ln b - ln(s / (1 - s))) / (2 a_r)``.

    The inverse of the phase's equilibrium ``s_eq(p) = b q / (1 + b q)``, ``q =
    exp(-2 a_r p)`` (``p = t / tau``): a decreasing function of ``s`` alone, 0 at
    ``s(0) = b / (1 + b)``, close to ``p`` along a movement (see :data:`PHASE_INPUTS`).
    ``s`` (any shape) in ``(0, 1)``; ``u`` is ``+inf`` at ``s = 0``.
    """
    s = np.asarray(s, dtype=float)
    with np.errstate(divide="ignore"):
        return (math.log(b) - np.log(s) + np.log1p(-s)) / (2.0 * a_r)


def apply_density_map(u: Any, lo: Any, step: Any, values: np.ndarray) -> np.ndarray:
    """``W(u)``: linear interpolation of ``values`` at nodes ``lo + i step``, extrapolated
    linearly beyond the first and last node (``+-inf`` stay infinite).

    One map: ``lo, step`` floats, ``values`` (G,), ``u`` any shape. Several: ``lo, step``
    (J,), ``values`` (J, G), ``u`` (..., J), column ``j`` through map ``j``.
    """
    u = np.asarray(u, dtype=float)
    values = np.asarray(values, dtype=float)
    g = values.shape[-1]
    with np.errstate(invalid="ignore"):
        z = (u - np.asarray(lo)) / np.asarray(step)
        i = np.clip(np.floor(np.nan_to_num(z, posinf=g, neginf=-1)), 0, g - 2).astype(np.int64)
        if values.ndim == 1:
            v0, v1 = values[i], values[i + 1]
        else:
            flat = values.ravel()
            base = np.arange(values.shape[0]) * g
            v0, v1 = flat[base + i], flat[base + i + 1]
        out = v0 + (v1 - v0) * (z - i)
    return np.where(np.isinf(u), u, out)


#: Nodes of the RF density map, and the fraction of the largest density it never falls below.
DENSITY_NODES = 256
DEFAULT_DENSITY_FLOOR = 0.25


def rf_density_map(u: np.ndarray, f: np.ndarray, *, floor: float = DEFAULT_DENSITY_FLOOR
                   ) -> tuple[Any, Any, np.ndarray]:  # fmt: skip
    """An increasing map ``W`` whose slope is the wanted RF density along ``u``.

    The forcing term needs narrow RFs where it changes quickly and can use wide ones (which
    average the noise of the demonstration) elsewhere. With ``f`` (N,) the learning target
    along the (increasing) phase input ``u`` (N,), on ``DENSITY_NODES`` evenly spaced nodes
    (``u, f`` (N, J): one map per column, returned as ``lo, step`` (J,), values (J, G))::

        a(u)   = |df/du|, smoothed by a Gaussian of 4 nodes, / its maximum
        rho(u) = floor + (1 - floor) sqrt(a(u))
        W(u)   = integral_{u_0}^{u} rho / integral rho         (0 .. 1 over the demo)

    so RFs of one width in ``W`` are ``1 / floor`` times narrower (in ``u``) where ``f``
    changes fastest than where it is flat. Returns ``(lo, step, values)`` of the nodes.
    """
    from scipy.ndimage import gaussian_filter1d

    one = np.ndim(u) == 1
    u = np.asarray(u, dtype=float).reshape(u.shape[0], -1)
    f = np.asarray(f, dtype=float).reshape(u.shape)
    grid = np.linspace(u[0], u[-1], DENSITY_NODES)  # (G, J)
    step = grid[1] - grid[0]
    fg = np.column_stack([np.interp(grid[:, j], u[:, j], f[:, j]) for j in range(u.shape[1])])
    a = gaussian_filter1d(np.abs(np.gradient(fg, axis=0)) / step, 4.0, axis=0, mode="nearest")
    top = a.max(axis=0)
    a = np.where(top > 0, a / np.where(top > 0, top, 1.0), 1.0)
    rho = floor + (1.0 - floor) * np.sqrt(a)
    w = np.zeros_like(rho)
    w[1:] = np.cumsum(0.5 * (rho[1:] + rho[:-1]) * step, axis=0)
    w = (w / w[-1]).T
    if one:
        return float(grid[0, 0]), float(step[0]), w[0]
    return grid[0], step, w


@dataclass(frozen=True)
class ForcingTable:
    """Receptive fields of all joints, padded into (J, K_max) arrays for the kernels.

    Built from each regressor's ``local_models()`` (raw units): lane ``j`` evaluates
    ``f_j(s, v) = sum_k w_jk (b0_jk + beta_jk (v - u_jk)) / sum_k w_jk`` over its first
    ``nrf[j]`` RFs with ``w_jk = exp(-0.5 D_jk (x_j(s) - c_jk)^2) > w_cutoff_j`` (paper
    eqs. 1, 8). The kernel input is ``x_j = W_j(phi_j(s))``: ``phi_j(s)`` is ``s`` itself
    (``warp[j] = 0``) or ``(warp_a[j] - ln(s / (1 - s))) warp_b[j]`` (``warp[j] = 1``;
    :func:`phase_warp`), and ``W_j`` the identity (``density_n[j] = 0``) or the
    piecewise-linear map with values ``density[j, :density_n[j]]`` at the nodes
    ``density_lo[j] + i density_step[j]``, extrapolated linearly (:func:`rf_density_map`).

    Attributes
    ----------
    centers, dmetric, beta, b0, umean : ndarray, shape (J, K_max)
        Sorted by centre within each lane.
    nrf : ndarray of int64, shape (J,)
    qmax : ndarray, shape (J,)
        ``-2 ln(w_cutoff)`` (``inf`` for a zero cutoff).
    radius : ndarray, shape (J,)
        ``max_k sqrt(qmax / D_k)``: no RF of the lane is active farther from its centre.
    warp, warp_a, warp_b : ndarray, shape (J,)
        Phase warp of each lane (see above).
    density : ndarray, shape (J, G)
    density_n : ndarray of int64, shape (J,)
    density_lo, density_step : ndarray, shape (J,)
        RF density map of each lane (see above).
    """

    centers: np.ndarray
    dmetric: np.ndarray
    beta: np.ndarray
    b0: np.ndarray
    umean: np.ndarray
    nrf: np.ndarray
    qmax: np.ndarray
    radius: np.ndarray
    warp: np.ndarray
    warp_a: np.ndarray
    warp_b: np.ndarray
    density: np.ndarray
    density_n: np.ndarray
    density_lo: np.ndarray
    density_step: np.ndarray

    @classmethod
    def from_regressors(
        cls,
        regressors: Sequence[Any],
        warp: tuple[float, float] | None = None,
        density: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    ) -> ForcingTable:
        """Collect ``local_models(0)`` of one regressor per joint (1-D kernel and slope input).

        ``warp = (b, a_r)`` makes every lane's phase input :func:`phase_warp` of ``s``
        (``None``: ``s`` itself); ``density = (lo (J,), step (J,), values (J, G))`` maps it
        through each lane's RF density map (``None``: no map). The regressors were fitted
        on the resulting kernel input.
        """
        models = [reg.local_models(0) for reg in regressors]
        nj = len(models)
        kmax = max([1] + [int(np.asarray(m.centers).shape[0]) for m in models])
        arrays = {n: np.zeros((nj, kmax)) for n in ("centers", "dmetric", "beta", "b0", "umean")}
        arrays["dmetric"][:] = 1.0
        nrf = np.zeros(nj, dtype=np.int64)
        qmax = np.empty(nj)
        radius = np.zeros(nj)
        for j, m in enumerate(models):
            c = np.asarray(m.centers, dtype=float)
            k = c.shape[0]
            if k and (c.shape[1] != 1 or np.asarray(m.beta).shape[1] != 1):
                raise ValueError(
                    f"regressors[{j}]: forcing terms need 1-D kernel and regression inputs, "
                    f"got centers {c.shape} and beta {np.asarray(m.beta).shape}"
                )
            nrf[j] = k
            cut = float(m.w_cutoff)
            qmax[j] = -2.0 * math.log(cut) if cut > 0 else math.inf
            if k:
                order = np.argsort(c[:, 0], kind="stable")
                dm = np.asarray(m.D, dtype=float).reshape(k, -1)[order, 0]
                arrays["centers"][j, :k] = c[order, 0]
                arrays["dmetric"][j, :k] = dm
                arrays["beta"][j, :k] = np.asarray(m.beta, dtype=float)[order, 0]
                arrays["b0"][j, :k] = np.asarray(m.b0, dtype=float)[order]
                arrays["umean"][j, :k] = np.asarray(m.u_mean, dtype=float)[order, 0]
                with np.errstate(divide="ignore"):
                    radius[j] = float(np.max(np.sqrt(qmax[j] / dm)))
        if warp is None:
            kind, wa, wb = np.zeros(nj), np.zeros(nj), np.ones(nj)
        else:
            kind = np.ones(nj)
            wa = np.full(nj, math.log(_positive("warp b", warp[0])))
            wb = np.full(nj, 1.0 / (2.0 * _positive("warp a_r", warp[1])))
        if density is None:
            dens, dn, dlo, dstep = (
                np.zeros((nj, 0)),
                np.zeros(nj, np.int64),
                np.zeros(nj),
                np.ones(nj),
            )
        else:
            dlo, dstep, dens = (np.asarray(a, dtype=float) for a in density)
            if dens.ndim != 2 or dens.shape[0] != nj or dlo.shape != (nj,) or dstep.shape != (nj,):
                raise ValueError(f"density: expected lo, step (J,) and values (J, G), J = {nj}")
            if not np.all(np.isfinite(dens)) or np.any(np.diff(dens, axis=1) <= 0):
                raise ValueError("density: the map values must be finite and increasing")
            if not np.all(dstep > 0):
                raise ValueError("density: the node spacing must be positive")
            dn = np.full(nj, dens.shape[1], np.int64)
        return cls(nrf=nrf, qmax=qmax, radius=radius, warp=kind, warp_a=wa, warp_b=wb,
                   density=dens, density_n=dn, density_lo=dlo, density_step=dstep,
                   **arrays)  # fmt: skip

    def packed(self) -> np.ndarray:
        """The table in the kernels' layout: one float array (J, 7, max(K_max, 10, G)).

        Rows ``centers, dmetric, beta, b0, umean``, a lane row ``nrf, qmax, radius,
        hint, warp, warp_a, warp_b, gn, glo, ginv`` and the density map's values (see
        :mod:`dmp_lwppr.primitive._kernels`); ``hint`` is the kernels' scratch.
        """
        nj, kmax = self.centers.shape
        tab = np.zeros((nj, 7, max(kmax, _k.N_LANE, self.density.shape[1])))
        for row, arr in zip((_k.RF_C, _k.RF_D, _k.RF_BETA, _k.RF_B0, _k.RF_U),
                            (self.centers, self.dmetric, self.beta, self.b0, self.umean),
                            strict=True):  # fmt: skip
            tab[:, row, :kmax] = arr
        tab[:, _k.LANE, _k.L_NRF] = self.nrf
        tab[:, _k.LANE, _k.L_QMAX] = self.qmax
        tab[:, _k.LANE, _k.L_RADIUS] = self.radius
        tab[:, _k.LANE, _k.L_WARP] = self.warp
        tab[:, _k.LANE, _k.L_WA] = self.warp_a
        tab[:, _k.LANE, _k.L_WB] = self.warp_b
        tab[:, _k.LANE, _k.L_GN] = self.density_n
        tab[:, _k.LANE, _k.L_GLO] = self.density_lo
        tab[:, _k.LANE, _k.L_GINV] = 1.0 / self.density_step
        tab[:, _k.GRID, : self.density.shape[1]] = self.density
        return tab

    def kernel_input(self, s: np.ndarray) -> np.ndarray:
        """The RFs' input ``phi_j(s)`` for phases ``s`` (N, J) (``+inf`` outside (0, 1))."""
        s = np.asarray(s, dtype=float)
        warped = self.warp != 0
        u = s
        if np.any(warped):
            with np.errstate(divide="ignore", invalid="ignore"):
                u = (self.warp_a - np.log(s) + np.log1p(-s)) * self.warp_b
            u = np.where(warped, np.where((s > 0) & (s < 1), u, np.inf), s)
        if not np.any(self.density_n):
            return u
        mapped = apply_density_map(u, self.density_lo, self.density_step, self.density)
        return np.where(self.density_n > 0, mapped, u)

    def evaluate(self, s: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Forcing terms ``f`` (N, J) at phases ``s`` and scalings ``v`` (N, J) (numpy)."""
        x = self.kernel_input(s)[..., None]
        v = np.asarray(v, dtype=float)[..., None]
        k = np.arange(self.centers.shape[1])
        valid = k[None, :] < self.nrf[:, None]
        with np.errstate(invalid="ignore"):
            q = self.dmetric * (x - self.centers) ** 2
        keep = valid & (q < self.qmax[:, None])
        w = np.where(keep, np.exp(-0.5 * np.where(keep, q, 0.0)), 0.0)
        m = self.b0 + self.beta * (v - self.umean)
        den = w.sum(axis=-1)
        num = (w * m).sum(axis=-1)
        return np.divide(num, den, out=np.zeros_like(num), where=den > 0)


# --------------------------------------------------------------------------------------
# Parameters


def _positive(name: str, value: Any) -> float:
    try:
        val = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be a positive number, got {value!r}") from None
    if not (math.isfinite(val) and val > 0):
        raise ValueError(f"{name}: must be a positive finite number, got {value!r}")
    return val


def _resolve_params(params: Mapping[str, Any]) -> dict[str, Any]:
    unknown = sorted(set(params) - set(_FIT_PARAMS))
    if unknown:
        raise ValueError(f"params: unknown parameter(s) {unknown}, expected some of {_FIT_PARAMS}")
    p: dict[str, Any] = {
        "a_y": DEFAULT_A_Y, "b_z": DEFAULT_B_Z, "a_z": None, "a_s": DEFAULT_A_S,
        "a_r": DEFAULT_A_R, "b": DEFAULT_B, "b_v": DEFAULT_B_V, "a_v": None,
        "max_step": DEFAULT_MAX_STEP, "amplitude_threshold": DEFAULT_AMPLITUDE_THRESHOLD,
        "opposite_goal": "fixed", "bandwidth": DEFAULT_BANDWIDTH, "ends": "rest",
        "phase_input": "time", "rf_density": DEFAULT_DENSITY_FLOOR,
        "time_scale": DEFAULT_TIME_SCALE,
    }  # fmt: skip
    if params.get("phase_input") == "s" and "rf_density" not in params:
        p["rf_density"] = None  # the density maps are defined on the time-like input
    if params.get("bandwidth") == "gcv" and "ends" not in params:
        p["ends"] = "free"  # scipy's GCV smoothing spline has natural ends
    p.update({k: v for k, v in params.items() if k not in ("policies", "regressor")})
    for name in ("a_y", "b_z", "a_s", "a_r", "b", "b_v", "max_step"):
        p[name] = _positive(name, p[name])
    p["a_z"] = 4.0 * p["a_y"] * p["b_z"] if p["a_z"] is None else _positive("a_z", p["a_z"])
    p["a_v"] = 4.0 * p["b_v"] if p["a_v"] is None else _positive("a_v", p["a_v"])
    thr = p["amplitude_threshold"]
    if not (isinstance(thr, (int, float)) and math.isfinite(thr) and thr >= 0):
        raise ValueError(f"amplitude_threshold: must be a non-negative number, got {thr!r}")
    p["amplitude_threshold"] = float(thr)
    if p["opposite_goal"] not in OPPOSITE_GOAL:
        raise ValueError(
            f"opposite_goal: expected one of {OPPOSITE_GOAL}, got {p['opposite_goal']!r}"
        )
    bw = p["bandwidth"]
    if not (bw == "gcv" or (isinstance(bw, (int, float)) and math.isfinite(bw) and bw >= 0)):
        raise ValueError(f"bandwidth: expected a non-negative number or 'gcv', got {bw!r}")
    if p["ends"] not in ENDS:
        raise ValueError(f"ends: expected one of {ENDS}, got {p['ends']!r}")
    if bw == "gcv" and p["ends"] != "free":
        raise ValueError("bandwidth: 'gcv' is only available with ends='free'")
    if p["phase_input"] not in PHASE_INPUTS:
        raise ValueError(f"phase_input: expected one of {PHASE_INPUTS}, got {p['phase_input']!r}")
    dens = p["rf_density"]
    if dens is not None and not (
        isinstance(dens, (int, float)) and not isinstance(dens, bool) and 0 < dens <= 1
    ):
        raise ValueError(f"rf_density: expected None or a floor in (0, 1], got {dens!r}")
    ts = p["time_scale"]
    if ts is not None:
        p["time_scale"] = _positive("time_scale", ts)
    if dens is not None and p["phase_input"] != "time":
        raise ValueError("rf_density: needs phase_input='time' (use rf_density=None)")
    reg = dict(DEFAULT_REGRESSOR_PARAMS)
    user_reg = params.get("regressor")
    if user_reg is not None:
        if not isinstance(user_reg, Mapping):
            raise ValueError(f"regressor: expected a dict of LWPPR parameters, got {user_reg!r}")
        reg.update(user_reg)
    reg["intercept"] = False
    p["regressor"] = reg
    return p


def _joint_scales(v: np.ndarray, f: np.ndarray) -> dict[str, float]:
    """LWPPR normalisation of one joint: ``norm_u`` = max |v|, ``norm_out`` = max |f_target|.

    The regressor works in normalised units (LWPR's ``norm_in`` / ``norm_out``), and its
    ridge prior ``init_S2`` is in those units. Without per-joint scales, a joint whose ``v``
    is small (a small amplitude ``A``: ``v`` is proportional to it) has ``sum w v^2`` below
    the prior and its slopes shrink towards 0: on the shipped forehand this made
    ``r_ankle_flex`` (A = -0.011 rad) miss its demonstration by 34% of its range. Scales of
    0 (a joint that does not move) fall back to 1. User-given values win.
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


# --------------------------------------------------------------------------------------
# Learning targets (pure function of the demonstration and the constants)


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


# --------------------------------------------------------------------------------------
# The primitive


class Primitive:
    """A learned multi-joint movement primitive (paper eq. 9 per joint).

    Build one with :meth:`fit` (from one demonstration) or :meth:`load`.

    Attributes
    ----------
    joint_names : tuple of str, length J
    n_joints : int
    y0, goal : ndarray, shape (J,)
        Demonstrated start and goal (smoothed first and last samples).
    canonical_goal, amplitude : ndarray, shape (J,)
        ``g_c`` and ``A = g_c - y0`` of the demonstration.
    range_of_motion : ndarray, shape (J,)
    tau : float
        Demonstration duration (s): the time constant at speed 1.
    policies : tuple of str
        ``"proportional"`` or ``"fixed"`` per joint.
    regressors : list of LWPPR
        One forcing term per joint.
    demo_t : ndarray, shape (N,)
        The demonstration's time grid (s).
    params : dict
        All constants (``a_z, b_z, a_y, a_s, a_r, b, a_v, b_v, max_step,
        amplitude_threshold, opposite_goal, bandwidth, ends, phase_input, rf_density,
        regressor``).
    density : tuple of ndarray or None
        The RF density maps ``(lo (J,), step (J,), values (J, G))`` (see
        :func:`rf_density_map`), or None.
    """

    def __init__(
        self,
        *,
        joint_names: Sequence[str],
        y0: np.ndarray,
        goal: np.ndarray,
        canonical_goal: np.ndarray,
        range_of_motion: np.ndarray,
        policies: Sequence[str],
        demo_t: np.ndarray,
        params: Mapping[str, Any],
        regressors: Sequence[Any],
        density: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    ) -> None:
        self.joint_names = tuple(joint_names)
        self.y0 = np.array(y0, dtype=float)
        self.goal = np.array(goal, dtype=float)
        self.canonical_goal = np.array(canonical_goal, dtype=float)
        self.amplitude = self.canonical_goal - self.y0
        self.range_of_motion = np.array(range_of_motion, dtype=float)
        self.policies = tuple(policies)
        self.demo_t = np.array(demo_t, dtype=float)
        self.tau = float(self.demo_t[-1] - self.demo_t[0])
        self.params = dict(params)
        self.regressors = list(regressors)
        self.canonical = _canonical(self.params)
        self._c = self.canonical.constants(a_z=self.params["a_z"], b_z=self.params["b_z"],
                                           a_y=self.params["a_y"])  # fmt: skip
        self.density = density
        self._table = ForcingTable.from_regressors(self.regressors, warp=_warp(self.params),
                                                   density=density)  # fmt: skip
        self._rf = self._table.packed()
        self._proportional = np.array([p == "proportional" for p in self.policies])

    @property
    def n_joints(self) -> int:
        """Number of joints J."""
        return len(self.joint_names)

    @property
    def forcing_table(self) -> ForcingTable:
        """The padded receptive-field arrays the integrators use."""
        return self._table

    def __repr__(self) -> str:
        nrf = self._table.nrf.tolist()
        return (f"Primitive({self.n_joints} joints, tau={self.tau:.3f} s, "
                f"receptive fields per joint={nrf})")  # fmt: skip

    # ---- learning -----------------------------------------------------------------

    @classmethod
    def fit(
        cls, t: Any, Y: Any, joint_names: Sequence[str] | None = None, **params: Any
    ) -> Primitive:
        """Learn a primitive from one demonstration.

        Parameters
        ----------
        t : array_like, shape (N,)
            Strictly increasing sample times in seconds (uneven spacing allowed), N >= 5.
        Y : array_like, shape (N, J) or (N,)
            Joint positions.
        joint_names : sequence of str, optional
            Unique names (default ``joint0 ...``).
        **params
            ``a_y, b_z, a_z`` (transformation; ``a_z`` defaults to ``4 a_y b_z``),
            ``a_s, a_r, b, b_v, a_v`` (canonical; ``a_v`` defaults to ``4 b_v``),
            ``max_step`` (largest RK4 substep / tau), ``amplitude_threshold`` (fraction of
            the range below which ``|g - y0|`` makes a joint ``fixed``), ``policies``
            (one policy, ``{name: policy}`` or a sequence), ``opposite_goal``
            (``"fixed" | "mirror" | "raise"``), ``bandwidth`` (smoothing, fraction of the
            duration, or ``"gcv"``), ``ends`` (``"rest"``: the demonstration starts and
            ends at rest, its smoothed velocity and acceleration are zero there;
            ``"free"``: natural spline ends, the default with ``bandwidth="gcv"``),
            ``phase_input`` (kernel input of the RFs, ``"time"`` or ``"s"``, see
            :data:`PHASE_INPUTS`), ``rf_density`` (floor of the RF density
            maps in (0, 1], default 0.25, or None for RFs of one width; needs
            ``phase_input="time"``, and defaults to None with ``"s"``), ``time_scale``
            (s, default 2: a longer demonstration gets the bandwidth and RF widths of
            ``time_scale`` seconds in absolute time; None: always relative to the
            duration), ``regressor`` (dict of LWPPR parameters).

        Returns
        -------
        Primitive

        Raises
        ------
        ValueError
            NaN, too few samples, time not increasing, shape mismatch, bad parameter; the
            message names the argument.
        """
        t, Y = check_samples(t, Y)
        names = _joint_names(joint_names, Y.shape[1])
        p = _resolve_params(params)
        tg = _targets(t, Y, p, params.get("policies"), names)
        lwppr = _regressor_class()
        regressors = []
        for j in range(Y.shape[1]):
            v, f = tg["v"][:, j : j + 1], tg["f_target"][:, j]
            reg = lwppr(**{**_joint_scales(v, f), **_scaled(p, tg["_tau"])[1]})
            reg.fit(tg["kernel_input"][:, j : j + 1], f, U=v)
            regressors.append(reg)
        return cls(
            joint_names=names, y0=tg["_y0"], goal=tg["_g"], canonical_goal=tg["_gc"],
            range_of_motion=tg["_rom"], policies=tg["_policies"], demo_t=t, params=p,
            regressors=regressors, density=tg["_density"],
        )  # fmt: skip

    def learning_targets(self, t: Any, Y: Any) -> dict[str, np.ndarray]:
        """The learning data of a demonstration, computed exactly as :meth:`fit` does.

        Uses this primitive's constants and policies; ``y0, g`` come from the given
        demonstration. Returns a dict with ``t`` (N,) and ``s, r, v, x, z, f_target``
        (N, J) (plus the smoothed ``y, yd`` and the RFs' kernel input ``u``, a fixed
        function of ``s``: see ``phase_input``). The regressor of joint ``j`` has kernel
        input ``u[:, j]``, regression input ``v[:, j]`` and output ``f_target[:, j]``.
        """
        t, Y = check_samples(t, Y)
        if Y.shape[1] != self.n_joints:
            raise ValueError(f"Y: has {Y.shape[1]} joints, the primitive has {self.n_joints}")
        tg = _targets(t, Y, self.params, dict(zip(self.joint_names, self.policies, strict=True)),
                      self.joint_names, density=self.density)  # fmt: skip
        return {k: v for k, v in tg.items() if not k.startswith("_")}

    # ---- goals and starts ---------------------------------------------------------

    def _vector(self, name: str, value: Any, default: np.ndarray) -> np.ndarray:
        if value is None:
            return default.copy()
        if isinstance(value, Mapping):
            out = default.copy()
            for key, val in value.items():
                if key not in self.joint_names:
                    raise ValueError(f"{name}: unknown joint name {key!r} "
                                     f"(joints: {', '.join(self.joint_names)})")  # fmt: skip
                try:
                    fval = float(val)
                except (TypeError, ValueError):
                    raise ValueError(f"{name}[{key!r}]: not a number: {val!r}") from None
                if not math.isfinite(fval):
                    raise ValueError(f"{name}[{key!r}]: non-finite value {fval!r}")
                out[self.joint_names.index(key)] = fval
            return out
        n = self.n_joints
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
                f"{name}: non-finite value {float(arr[j])!r} for joint {self.joint_names[j]!r}"
            )
        return arr

    def _lanes(
        self, goal: np.ndarray, start: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
        """Canonical goals and ``1/A^2`` for a goal and start (policies, opposite_goal)."""
        demo_amp = self.goal - self.y0
        new_amp = goal - start
        prop = self._proportional.copy()
        switched: list[str] = []
        # a goal (numerically) at the start counts as opposite: 1/A^2 would overflow
        at_start = np.abs(new_amp) <= _AT_START * np.abs(demo_amp)
        opposite = prop & ((new_amp * demo_amp <= 0) | at_start)
        rule = self.params["opposite_goal"]
        for j in np.flatnonzero(opposite):
            name = self.joint_names[j]
            if rule == "raise" or (rule == "mirror" and at_start[j]):
                raise ValueError(
                    f"goal: joint {name!r} is proportional and its new goal {goal[j]!r} is "
                    f"{'at' if at_start[j] else 'on the other side of'} its start "
                    f"{start[j]!r} (demonstrated goal - start = {demo_amp[j]!r}); "
                    f"opposite_goal={rule!r}"
                )
            if rule == "fixed":
                prop[j] = False
                switched.append(name)
        # fixed joints (and proportional ones switched by opposite_goal="fixed") keep the
        # demonstrated amplitude A = g_c - y0
        gc = np.where(prop, goal, start + self.amplitude)
        amp = gc - start
        return goal.astype(float), gc, 1.0 / (amp * amp), switched

    # ---- generation ---------------------------------------------------------------

    def rollout(
        self,
        goal: Any = None,
        start: Any = None,
        speed: float = 1.0,
        duration: float | None = None,
        dt: float | None = None,
    ) -> Trajectory:
        """Integrate the movement system from ``start`` towards ``goal``.

        Parameters
        ----------
        goal, start : array_like (J,) or dict {joint name: value}, optional
            Defaults: the demonstrated goal and start (joints missing from a dict keep it).
        speed : float
            Speed factor (> 1 faster): ``tau = self.tau / speed``.
        duration : float, optional
            Seconds to generate; default ``self.tau / speed``.
        dt : float, optional
            Output step (s); default the demonstration's mean step / ``speed``. Each step is
            integrated with ``ceil(dt / (max_step tau))`` fourth-order Runge-Kutta substeps
            (classical for ``y, z, r, v, x``; Lawson's integrating-factor form for ``s``).

        Returns
        -------
        Trajectory
            ``t = 0, dt, ...`` up to ``duration``; ``y, yd, ydd`` and states
            ``s, r, v, x, z, f``, all (M, J). ``metadata["opposite_goal_fixed"]`` lists the
            joints run with fixed amplitude because of an opposite goal.
        """
        speed = _positive("speed", speed)
        tau = _time_constant(self.tau, speed)
        duration = tau if duration is None else _positive("duration", duration)
        mean_step = self.tau / (self.demo_t.shape[0] - 1)
        dt = mean_step / speed if dt is None else _positive("dt", dt)
        if not dt > 0:
            raise ValueError(f"speed: {speed!r} makes the default step {dt!r} s vanish")
        if duration > MAX_TIME_S:
            raise ValueError(f"duration: {duration!r} s is beyond {MAX_TIME_S:g} s (292 years)")
        ratio = duration / dt
        if not math.isfinite(ratio):
            raise ValueError(
                f"duration: {duration!r} s in steps of {dt!r} s is not a number of steps"
            )
        steps_f = math.floor(ratio + 1e-9)
        sub_f = dt / tau / self.params["max_step"] - 1e-9
        detail = f"duration {duration:g} s, dt {dt:g} s, tau {tau:g} s, max_step {self.params['max_step']:g}"
        _files.check_bytes(  # t, y, yd, ydd and six states, float64
            "rollout", f"{steps_f + 1:.4g} samples x {self.n_joints} joint(s) ({detail})",
            8.0 * (steps_f + 1) * (1 + 9 * self.n_joints),
        )  # fmt: skip
        check_substeps("rollout", max(steps_f, 1.0), sub_f, detail)
        n_steps = int(steps_f)
        start_v = self._vector("start", start, self.y0)
        goal_v = self._vector("goal", goal, self.goal)
        g, gc, inv_a2, switched = self._lanes(goal_v, start_v)
        st = _initial_state(start_v, self.params["b"])
        substeps = max(1, math.ceil(sub_f))
        rec = _k.rollout(st, n_steps, substeps, dt, tau, (g, gc, inv_a2), self._c, self._rf)
        _check_finite("rollout", rec, self.joint_names, dt)
        states = {name: rec[i] for i, name in enumerate(_k.STATE_ROWS) if name != "y"}
        states["f"] = rec[8]
        return Trajectory(
            t=np.arange(n_steps + 1) * dt, y=rec[0], yd=rec[6], ydd=rec[7],
            joint_names=self.joint_names, states=states, goal=g, start=start_v, speed=speed,
            tau=tau, metadata={"opposite_goal_fixed": ",".join(switched), "substeps": substeps},
        )  # fmt: skip

    def start(self, goal: Any = None, start: Any = None, speed: float = 1.0) -> PrimitiveState:
        """A streaming integrator at ``t = 0``; see :class:`PrimitiveState`."""
        return PrimitiveState(self, goal=goal, start=start, speed=speed)

    # ---- files --------------------------------------------------------------------

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the primitive to an HDF5 file of kind ``primitive`` (schema 2), atomically.

        Layout: root attrs ``tau``, ``n_demo_samples``; ``/demo_t`` (N,);
        ``/joint_names``; group ``/constants`` (attrs: every scalar constant,
        ``opposite_goal``, ``bandwidth``, ``ends``, ``phase_input``; schema 1 had neither
        of the last two and means ``"free"``, ``"s"``); group ``/joints`` with datasets ``start, goal,
        canonical_goal, amplitude, range_of_motion`` (J,) and ``policy`` (strings);
        group ``/regressor_params`` (attrs); ``/regressors/<j>`` each an embedded LWPPR
        (``write_group``).
        """
        with _h5.atomic_write(path, "primitive", PRIMITIVE_SCHEMA_VERSION) as f:
            f.attrs["tau"] = self.tau
            f.attrs["n_demo_samples"] = np.int64(self.demo_t.shape[0])
            f.create_dataset("demo_t", data=self.demo_t)
            _h5.write_strings(f, "joint_names", self.joint_names)
            cg = f.create_group("constants")
            for name in ("a_z", "b_z", "a_y", "a_s", "a_r", "b", "a_v", "b_v", "max_step",
                         "amplitude_threshold"):  # fmt: skip
                cg.attrs[name] = float(self.params[name])
            cg.attrs["opposite_goal"] = str(self.params["opposite_goal"])
            cg.attrs["ends"] = str(self.params["ends"])
            cg.attrs["phase_input"] = str(self.params["phase_input"])
            dens = self.params["rf_density"]
            cg.attrs["rf_density"] = "none" if dens is None else float(dens)
            ts = self.params["time_scale"]
            cg.attrs["time_scale"] = "none" if ts is None else float(ts)
            cg.attrs["bandwidth"] = (
                "gcv" if self.params["bandwidth"] == "gcv" else float(self.params["bandwidth"])
            )
            jg = f.create_group("joints")
            jg.create_dataset("start", data=self.y0)
            jg.create_dataset("goal", data=self.goal)
            jg.create_dataset("canonical_goal", data=self.canonical_goal)
            jg.create_dataset("amplitude", data=self.amplitude)
            jg.create_dataset("range_of_motion", data=self.range_of_motion)
            _h5.write_strings(jg, "policy", self.policies)
            if self.density is not None:
                jg.create_dataset("density_lo", data=self.density[0])
                jg.create_dataset("density_step", data=self.density[1])
                jg.create_dataset("density", data=self.density[2])
            rp = f.create_group("regressor_params")
            for k, v in self.params["regressor"].items():
                if v is not None:  # None means the LWPPR default
                    rp.attrs[k] = v
            rg = f.create_group("regressors")
            for j, reg in enumerate(self.regressors):
                reg.write_group(rg.create_group(str(j)))

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Primitive:
        """Read a primitive written by :meth:`save`.

        Raises
        ------
        dmp_lwppr.FileFormatError
            If the file is missing, of another kind or version, or inconsistent; the message
            names the file and the field.
        """
        lwppr = _regressor_class()
        with _h5.open_for_reading(path, "primitive", (1, PRIMITIVE_SCHEMA_VERSION)) as f:
            label = os.fspath(path)
            names = _h5.read_strings(f, "joint_names")
            nj = len(names)
            demo_t = _h5.read_array(f, "demo_t", ndim=1)
            n_demo = _h5.read_scalar(f, "n_demo_samples", int)
            if demo_t.shape[0] != n_demo or n_demo < 2 or np.any(np.diff(demo_t) <= 0):
                raise _h5.FileFormatError(
                    f"{label}: dataset '/demo_t' must be {n_demo} increasing times, got shape "
                    f"{demo_t.shape}"
                )
            cg = _h5.require_group(f, "constants")
            p: dict[str, Any] = {}
            for name in ("a_z", "b_z", "a_y", "a_s", "a_r", "b", "a_v", "b_v", "max_step"):
                p[name] = _h5.read_scalar(cg, name, float)
                if p[name] <= 0:
                    raise _h5.FileFormatError(
                        f"{label}: attribute '/constants@{name}' is {p[name]!r}, expected > 0"
                    )
            p["amplitude_threshold"] = _h5.read_scalar(cg, "amplitude_threshold", float)
            p["opposite_goal"] = _h5.read_scalar(cg, "opposite_goal", str)
            if p["opposite_goal"] not in OPPOSITE_GOAL:
                raise _h5.FileFormatError(
                    f"{label}: attribute '/constants@opposite_goal' is {p['opposite_goal']!r}, "
                    f"expected one of {OPPOSITE_GOAL}"
                )
            for name, choices, old in (("ends", ENDS, "free"), ("phase_input", PHASE_INPUTS, "s")):
                p[name] = _h5.read_scalar(cg, name, str) if name in cg.attrs else old
                if p[name] not in choices:
                    raise _h5.FileFormatError(
                        f"{label}: attribute '/constants@{name}' is {p[name]!r}, "
                        f"expected one of {choices}"
                    )
            ts = cg.attrs.get("time_scale", "none")
            p["time_scale"] = (
                None if ts in ("none", b"none") else _h5.read_scalar(cg, "time_scale", float)
            )
            dens = cg.attrs.get("rf_density", "none")
            p["rf_density"] = (
                None if dens in ("none", b"none") else _h5.read_scalar(cg, "rf_density", float)
            )
            bw = cg.attrs.get("bandwidth")
            p["bandwidth"] = (
                "gcv" if bw in ("gcv", b"gcv") else _h5.read_scalar(cg, "bandwidth", float)
            )
            jg = _h5.require_group(f, "joints")
            arrays = {n: _h5.read_array(jg, n, shape=(nj,))
                      for n in ("start", "goal", "canonical_goal", "range_of_motion")}  # fmt: skip
            policies = _h5.read_strings(jg, "policy", length=nj)
            for j, pol in enumerate(policies):
                if pol not in POLICIES:
                    raise _h5.FileFormatError(
                        f"{label}: dataset '/joints/policy' has {pol!r} for joint {names[j]!r}, "
                        f"expected one of {POLICIES}"
                    )
            if np.any(arrays["canonical_goal"] == arrays["start"]):
                raise _h5.FileFormatError(
                    f"{label}: dataset '/joints/canonical_goal' equals the start"
                )
            density = None
            if p["rf_density"] is not None:
                values = _h5.read_array(jg, "density", ndim=2)
                if values.shape[0] != nj or values.shape[1] < 2:
                    raise _h5.FileFormatError(
                        f"{label}: dataset '/joints/density' must be ({nj}, G >= 2), got "
                        f"{values.shape}"
                    )
                density = (_h5.read_array(jg, "density_lo", shape=(nj,)),
                           _h5.read_array(jg, "density_step", shape=(nj,)), values)  # fmt: skip
                if np.any(np.diff(values, axis=1) <= 0) or not np.all(density[1] > 0):
                    raise _h5.FileFormatError(
                        f"{label}: dataset '/joints/density' must increase along each row "
                        "and '/joints/density_step' be positive"
                    )
            rp = _h5.require_group(f, "regressor_params")
            p["regressor"] = {
                k: (
                    v.decode() if isinstance(v, bytes) else (v.item() if hasattr(v, "item") else v)
                )
                for k, v in rp.attrs.items()
            }
            rg = _h5.require_group(f, "regressors")
            regressors = [lwppr.read_group(_h5.require_group(rg, str(j))) for j in range(nj)]
        return cls(
            joint_names=names, y0=arrays["start"], goal=arrays["goal"],
            canonical_goal=arrays["canonical_goal"], range_of_motion=arrays["range_of_motion"],
            policies=policies, demo_t=demo_t, params=p, regressors=regressors, density=density,
        )  # fmt: skip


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


#: Shortest time constant ``tau / speed`` (s) a rollout accepts.
MIN_TAU = 1e-9


def _time_constant(tau: float, speed: float) -> float:
    """``tau / speed``, refused when it underflows (a speed like 1e308)."""
    out = tau / speed
    if not (math.isfinite(out) and out >= MIN_TAU):
        raise ValueError(
            f"speed: {speed!r} makes tau = {tau:g} s / speed = {out!r} s, below {MIN_TAU:g} s"
        )
    return out


def _check_finite(what: str, rec: np.ndarray, names: Sequence[str], dt: float) -> None:
    """Refuse a rollout record (rows, M, J) holding NaN or infinity, naming where."""
    bad = ~np.isfinite(rec)
    if bad.any():
        _, i, j = (int(v) for v in np.argwhere(bad)[0])
        raise ValueError(
            f"{what}: joint {names[j]!r} becomes non-finite at t = {i * dt:.6g} s (a goal, "
            "start or constant too large for float64)"
        )


def _initial_state(start: np.ndarray, b: float) -> np.ndarray:
    """(6, J) state: ``y = r = x = start``, ``z = v = 0``, ``s = b / (1 + b)``."""
    st = np.empty((6, start.shape[0]))
    st[_k.Y] = start
    st[_k.Z] = 0.0
    st[_k.S] = b / (1.0 + b)
    st[_k.R] = start
    st[_k.V] = 0.0
    st[_k.X] = start
    return st


class PrimitiveState:
    """Streaming integration of a :class:`Primitive`: all joints advance together.

    Create with :meth:`Primitive.start`. :meth:`step` advances by ``dt`` seconds (the
    substeps of :meth:`Primitive.rollout`, at most ``max_step * tau``); :meth:`set_goal`
    changes the goal at any time with continuous position and velocity (the states are
    untouched; only ``g``, the canonical goal and ``A = g_c - y0`` change). Note that a
    proportional joint's phase follows ``(g_c - r) / A``: a new goal that shrinks ``A``
    moves ``s`` back towards ``s(0)`` (quickly when ``A`` shrinks a lot), i.e. the rest of
    the movement replays the demonstration's shape from an earlier phase.

    Attributes
    ----------
    t : float
        Time since the start (s).
    y, yd, ydd : ndarray, shape (J,)
        Current position, velocity, acceleration (copies).
    """

    def __init__(self, primitive: Primitive, *, goal: Any = None, start: Any = None,
                 speed: float = 1.0) -> None:  # fmt: skip
        self.primitive = primitive
        self.speed = _positive("speed", speed)
        self.tau = _time_constant(primitive.tau, self.speed)
        self.start_position = primitive._vector("start", start, primitive.y0)
        goal_v = primitive._vector("goal", goal, primitive.goal)
        self._st = _initial_state(self.start_position, primitive.params["b"])
        self._out = np.empty((3, primitive.n_joints))
        self._max_h = primitive.params["max_step"] * self.tau
        self.t = 0.0
        self.set_goal(goal_v)

    def set_goal(self, goal: Any) -> None:
        """Change the goal (array (J,) or {joint name: value}); y and yd stay continuous."""
        p = self.primitive
        current = getattr(self, "goal", p.goal)
        goal_v = p._vector("goal", goal, current)
        g, gc, inv_a2, switched = p._lanes(goal_v, self.start_position)
        self.goal = g
        self.switched = switched
        self._lanes = (g, gc, inv_a2)
        _k.outputs(self._st, self.tau, self._lanes, p._c, p._rf, self._out)

    def perturb(self, *, y: Any = None, yd: Any = None) -> None:
        """Overwrite the current position and/or velocity: a perturbation from outside.

        A collision, a hand holding the arm, or a robot whose measured state lags its plan
        moves the movement system's state away from where it was going. The canonical
        system (``s, r, v, x``) is untouched, so the phase runs on; the transformation
        system of eq. (9) pulls ``y`` back, and it still converges to ``g``.

        Parameters
        ----------
        y : array_like, shape (J,), or dict of str to float, optional
            New positions (rad or m); a dict sets only the named joints.
        yd : array_like, shape (J,), or dict of str to float, optional
            New velocities (per s), set through ``z``: from ``tau y' = a_y (f + z)``,
            ``z = tau yd / a_y - f``.

        Raises
        ------
        ValueError
            For a wrong shape, a non-finite value or an unknown joint name.
        """
        p = self.primitive
        if y is not None:
            self._st[_k.Y] = p._vector("y", y, self._st[_k.Y].copy())
        if yd is not None:
            new_yd = p._vector("yd", yd, self._out[0].copy())
            self._st[_k.Z] = self.tau * new_yd / p.params["a_y"] - self._out[2]
        _k.outputs(self._st, self.tau, self._lanes, p._c, p._rf, self._out)

    def step(self, dt: float) -> np.ndarray:
        """Advance all joints by ``dt`` seconds; returns the new positions (J,)."""
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"dt: must be a positive finite number, got {dt!r}")
        sub_f = dt / self._max_h - 1e-9
        check_substeps("step", 1.0, sub_f, f"dt {dt:g} s, largest substep {self._max_h:g} s")
        substeps = max(1, math.ceil(sub_f))
        p = self.primitive
        _k.step(self._st, self._out, substeps, dt, self.tau, self._lanes, p._c, p._rf)
        if not (np.all(np.isfinite(self._st)) and np.all(np.isfinite(self._out))):
            raise ValueError(
                f"step: the state became non-finite at t = {self.t + dt:.6g} s (a goal, "
                "start or constant too large for float64)"
            )
        self.t += dt
        return self._st[_k.Y].copy()

    @property
    def y(self) -> np.ndarray:
        """Positions (J,)."""
        return self._st[_k.Y].copy()

    @property
    def yd(self) -> np.ndarray:
        """Velocities (J,) per s."""
        return self._out[0].copy()

    @property
    def ydd(self) -> np.ndarray:
        """Accelerations (J,) per s^2."""
        return self._out[1].copy()

    @property
    def f(self) -> np.ndarray:
        """Forcing terms (J,)."""
        return self._out[2].copy()

    @property
    def states(self) -> dict[str, np.ndarray]:
        """Copies of ``y, z, s, r, v, x`` (J,) each."""
        return {name: self._st[i].copy() for i, name in enumerate(_k.STATE_ROWS)}
