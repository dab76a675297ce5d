"""Numba kernels of the movement system (paper eq. 9), all joints as lanes of one state.

Pure functions only: no classes, no Python objects, arrays in and out. The stateful
wrappers live in :mod:`dmp_lwppr.canonical` and :mod:`dmp_lwppr.primitive`.

Conventions
-----------
Every right-hand side returns ``tau * d/dt`` of the state (the paper's eq. 9 at
``tau = 1``, FORMULATION.md section 2); integrators divide by ``tau``. Per-lane arrays
have shape (J,). Constants come as a float64 vector ``c`` laid out as :data:`CONST_NAMES`.

The forcing term of lane ``j`` is the LWPPR prediction in split mode (kernel input ``s``,
regression input ``v``, FORMULATION.md section 1, paper eqs. 1 and 8)::

    w_jk = exp(-0.5 D_jk (s - c_jk)^2),   kept when w_jk > w_cutoff_j
    f_j(s, v) = sum_k w_jk (b0_jk + beta_jk (v - u_jk)) / sum_k w_jk   (0 when no RF is kept)

with the receptive fields of lane ``j`` padded into (J, K_max) arrays, ``nrf[j]`` of them
valid. ``qmax[j] = -2 ln(w_cutoff_j)`` so that the cutoff test ``D d^2 < qmax`` needs no
``exp``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Layout of the constant vector ``c`` passed to every kernel.
CONST_NAMES = ("a_z", "b_z", "a_y", "a_s", "a_r", "b", "a_v", "b_v")
I_AZ, I_BZ, I_AY, I_AS, I_AR, I_B, I_AV, I_BV = range(8)

#: Row layout of the (6, J) state array: transformation ``y, z``, canonical ``s, r, v, x``.
STATE_ROWS = ("y", "z", "s", "r", "v", "x")
Y, Z, S, R, V, X = range(6)


@njit(cache=True, inline="always")
def forcing(s, v, j, rf):  # pragma: no cover - jit
    """Forcing term of lane ``j`` and its partial derivatives.

    Returns ``(f, df/ds, df/dv)``; all zero when no receptive field is above the cutoff.
    """
    centers, dmetric, beta, b0, umean, nrf, qmax = rf
    num = 0.0
    den = 0.0
    dnum = 0.0
    dden = 0.0
    slope = 0.0
    qm = qmax[j]
    for k in range(nrf[j]):
        d = s - centers[j, k]
        q = dmetric[j, k] * d * d
        if q >= qm:
            continue
        w = math.exp(-0.5 * q)
        bk = beta[j, k]
        m = b0[j, k] + bk * (v - umean[j, k])
        dw = -dmetric[j, k] * d * w
        num += w * m
        den += w
        dnum += dw * m
        dden += dw
        slope += w * bk
    if den <= 0.0:
        return 0.0, 0.0, 0.0
    f = num / den
    return f, (dnum - f * dden) / den, slope / den


@njit(cache=True, inline="always")
def _canon(s, r, v, x, gc, inv_a2, c):  # pragma: no cover - jit
    """``tau *`` time derivatives of ``s, r, v, x`` (eq. 9, lines 3-6)."""
    e = gc - r
    return (
        c[I_AS] * (-s + (1.0 - s) * c[I_B] * e * e * inv_a2),
        c[I_AR] * e,
        c[I_AV] * (c[I_BV] * (gc - x) - v),
        v,
    )


@njit(cache=True)
def _rhs(st, lanes, c, rf, out):  # pragma: no cover
    """Full right-hand side ``tau * d/dt`` of the (6, J) state into ``out`` (6, J)."""
    g, gc, inv_a2 = lanes
    for j in range(st.shape[1]):
        y = st[Y, j]
        z = st[Z, j]
        s = st[S, j]
        r = st[R, j]
        v = st[V, j]
        x = st[X, j]
        out[S, j], out[R, j], out[V, j], out[X, j] = _canon(s, r, v, x, gc[j], inv_a2[j], c)
        f, _, _ = forcing(s, v, j, rf)
        out[Z, j] = c[I_AZ] * (c[I_BZ] * (g[j] - y) - z)
        out[Y, j] = c[I_AY] * (f + z)


@njit(cache=True)
def _rk4(st, h_over_tau, lanes, c, rf, k1, k2, k3, k4, tmp):  # pragma: no cover
    """One classical Runge-Kutta step of the full system, in place on ``st``."""
    _rhs(st, lanes, c, rf, k1)
    half = 0.5 * h_over_tau
    for i in range(6):
        for j in range(st.shape[1]):
            tmp[i, j] = st[i, j] + half * k1[i, j]
    _rhs(tmp, lanes, c, rf, k2)
    for i in range(6):
        for j in range(st.shape[1]):
            tmp[i, j] = st[i, j] + half * k2[i, j]
    _rhs(tmp, lanes, c, rf, k3)
    for i in range(6):
        for j in range(st.shape[1]):
            tmp[i, j] = st[i, j] + h_over_tau * k3[i, j]
    _rhs(tmp, lanes, c, rf, k4)
    sixth = h_over_tau / 6.0
    for i in range(6):
        for j in range(st.shape[1]):
            st[i, j] += sixth * (k1[i, j] + 2.0 * (k2[i, j] + k3[i, j]) + k4[i, j])


@njit(cache=True)
def outputs(st, tau, lanes, c, rf, out):  # pragma: no cover
    """Velocity, acceleration and forcing term of the current state.

    ``out`` (3, J) receives ``yd = a_y (f + z) / tau``,
    ``ydd = a_y (f_s tau s' + f_v tau v' + tau z') / tau^2`` (exact derivative of eq. 9's
    second line along the flow) and ``f``.
    """
    g, gc, inv_a2 = lanes
    for j in range(st.shape[1]):
        y = st[Y, j]
        z = st[Z, j]
        s = st[S, j]
        r = st[R, j]
        v = st[V, j]
        x = st[X, j]
        ds, _, dv, _ = _canon(s, r, v, x, gc[j], inv_a2[j], c)
        dz = c[I_AZ] * (c[I_BZ] * (g[j] - y) - z)
        f, fs, fv = forcing(s, v, j, rf)
        out[0, j] = c[I_AY] * (f + z) / tau
        out[1, j] = c[I_AY] * (fs * ds + fv * dv + dz) / (tau * tau)
        out[2, j] = f


@njit(cache=True)
def rollout(st, n_steps, substeps, dt, tau, lanes, c, rf):  # pragma: no cover
    """Integrate ``n_steps`` output steps of ``dt`` seconds (``substeps`` RK4 steps each).

    ``st`` (6, J) is the initial state (modified in place to the final state). Returns
    ``rec`` of shape (9, n_steps + 1, J): rows ``y, z, s, r, v, x, yd, ydd, f``.
    """
    nj = st.shape[1]
    rec = np.empty((9, n_steps + 1, nj))
    k1 = np.empty((6, nj))
    k2 = np.empty((6, nj))
    k3 = np.empty((6, nj))
    k4 = np.empty((6, nj))
    tmp = np.empty((6, nj))
    out = np.empty((3, nj))
    h = dt / substeps / tau
    for i in range(n_steps + 1):
        if i > 0:
            for _ in range(substeps):
                _rk4(st, h, lanes, c, rf, k1, k2, k3, k4, tmp)
        outputs(st, tau, lanes, c, rf, out)
        for j in range(nj):
            for r in range(6):
                rec[r, i, j] = st[r, j]
            rec[6, i, j] = out[0, j]
            rec[7, i, j] = out[1, j]
            rec[8, i, j] = out[2, j]
    return rec


@njit(cache=True)
def step(st, out, work, substeps, dt, tau, lanes, c, rf):  # pragma: no cover
    """Advance ``st`` (6, J) by ``dt`` seconds in place; ``out`` (3, J) gets yd, ydd, f.

    ``work`` is scratch space of shape (5, 6, J).
    """
    h = dt / substeps / tau
    for _ in range(substeps):
        _rk4(st, h, lanes, c, rf, work[0], work[1], work[2], work[3], work[4])
    outputs(st, tau, lanes, c, rf, out)


@njit(cache=True)
def canonical_on_grid(t, tau, y0, gc, inv_a2, c, max_h):  # pragma: no cover
    """Integrate the canonical system (eq. 9, lines 3-6) on an arbitrary increasing grid.

    Parameters: ``t`` (N,) seconds, ``y0, gc, inv_a2`` (J,). Each interval gets
    ``ceil((dt / tau) / max_h)`` RK4 substeps. Initial state ``s = b / (1 + b)``,
    ``r = x = y0``, ``v = 0`` (FORMULATION.md section 2). Returns (4, N, J): ``s, r, v, x``.
    """
    n = t.shape[0]
    nj = y0.shape[0]
    rec = np.empty((4, n, nj))
    s0 = c[I_B] / (1.0 + c[I_B])
    for j in range(nj):
        s = s0
        r = y0[j]
        v = 0.0
        x = y0[j]
        g = gc[j]
        ia = inv_a2[j]
        rec[0, 0, j] = s
        rec[1, 0, j] = r
        rec[2, 0, j] = v
        rec[3, 0, j] = x
        for i in range(1, n):
            span = (t[i] - t[i - 1]) / tau
            m = max(1, int(math.ceil(span / max_h - 1e-9)))
            h = span / m
            for _ in range(m):
                s1, r1, v1, x1 = _canon(s, r, v, x, g, ia, c)
                s2, r2, v2, x2 = _canon(
                    s + 0.5 * h * s1,
                    r + 0.5 * h * r1,
                    v + 0.5 * h * v1,
                    x + 0.5 * h * x1,
                    g,
                    ia,
                    c,
                )
                s3, r3, v3, x3 = _canon(
                    s + 0.5 * h * s2,
                    r + 0.5 * h * r2,
                    v + 0.5 * h * v2,
                    x + 0.5 * h * x2,
                    g,
                    ia,
                    c,
                )
                s4, r4, v4, x4 = _canon(s + h * s3, r + h * r3, v + h * v3, x + h * x3, g, ia, c)
                s += h / 6.0 * (s1 + 2.0 * (s2 + s3) + s4)
                r += h / 6.0 * (r1 + 2.0 * (r2 + r3) + r4)
                v += h / 6.0 * (v1 + 2.0 * (v2 + v3) + v4)
                x += h / 6.0 * (x1 + 2.0 * (x2 + x3) + x4)
            rec[0, i, j] = s
            rec[1, i, j] = r
            rec[2, i, j] = v
            rec[3, i, j] = x
    return rec


@njit(cache=True)
def z_along(t_stage, y_stage, n_sub, tau, g, a_z, b_z):  # pragma: no cover
    """Integrate ``tau z' = a_z (b_z (g - y_demo(t)) - z)``, ``z(0) = 0``, along a demo.

    ``y_stage`` (P, J) holds the smoothed demonstration at the RK4 stage times
    ``t_stage`` (P,): for interval ``i`` with ``n_sub[i]`` substeps, the points
    ``t_i + (k / 2) h_i``, ``k = 0 .. 2 n_sub[i]``, consecutive intervals sharing their
    end points. Returns ``z`` (N, J) at the grid points, ``N = len(n_sub) + 1``.
    """
    n = n_sub.shape[0] + 1
    nj = g.shape[0]
    z_out = np.zeros((n, nj))
    for j in range(nj):
        z = 0.0
        p = 0
        for i in range(n - 1):
            for _ in range(n_sub[i]):
                h = (t_stage[p + 2] - t_stage[p]) / tau
                ya = y_stage[p, j]
                ym = y_stage[p + 1, j]
                yb = y_stage[p + 2, j]
                k1 = a_z * (b_z * (g[j] - ya) - z)
                k2 = a_z * (b_z * (g[j] - ym) - (z + 0.5 * h * k1))
                k3 = a_z * (b_z * (g[j] - ym) - (z + 0.5 * h * k2))
                k4 = a_z * (b_z * (g[j] - yb) - (z + h * k3))
                z += h / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)
                p += 2
            z_out[i + 1, j] = z
    return z_out
