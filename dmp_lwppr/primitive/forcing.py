"""The forcing terms' function approximator: receptive-field tables and their kernel input.

Each joint's forcing term is an LWPPR model in split mode (paper eq. 8,
``docs/formulation.md`` section 2)::

    f_j(s, v) = sum_k w_jk (b0_jk + beta_jk (v - u_jk)) / sum_k w_jk
    w_jk      = exp(-0.5 D_jk (x_j - c_jk)^2)    (kept where > w_cutoff, eq. 1)
    x_j       = W_j(u(s)),   u(s) = (ln b - ln(s / (1 - s))) / (2 a_r)

``u`` (:func:`phase_warp`) inverts the phase's equilibrium, so it is close to ``t / tau``
along a movement; ``W_j`` (:func:`rf_density_map`) is increasing with slope
``floor + (1 - floor) sqrt(|df_target/du| / max)``, which makes the RFs up to
``1 / floor`` times narrower where the forcing term changes quickly.

Hot paths (rollout, step) never call ``predict``: each joint's ``local_models()`` is
copied once into padded (J, K_max) arrays (:class:`ForcingTable`) evaluated inside numba
loops (:mod:`dmp_lwppr.primitive._kernels`). Anything with a ``local_models()`` returning
centres, metrics and local slopes could replace LWPPR.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from dmp_lwppr._validation import positive
from dmp_lwppr.primitive import _kernels as _k
from dmp_lwppr.primitive.constants import DEFAULT_DENSITY_FLOOR

#: Nodes of the RF density map.
DENSITY_NODES = 256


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
            wa = np.full(nj, math.log(positive("warp b", warp[0])))
            wb = np.full(nj, 1.0 / (2.0 * positive("warp a_r", warp[1])))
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
