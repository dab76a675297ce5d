"""Numba kernels of the movement system (paper eq. 9), all joints as lanes of one state.

Pure functions only: no classes, no Python objects, arrays in and out. The stateful
wrappers live in :mod:`dmp_lwppr.primitive.canonical`, :mod:`dmp_lwppr.primitive.forcing`,
:mod:`dmp_lwppr.primitive.state` and :mod:`dmp_lwppr.primitive.dmp`.

Conventions
-----------
Every right-hand side returns ``tau * d/dt`` of the state (the paper's eq. 9 at
``tau = 1``, ``docs/formulation.md`` section 2); integrators divide by ``tau``. Per-lane arrays
have shape (J,). Constants come as a float64 vector ``c`` laid out as :data:`CONST_NAMES`.

The forcing term of lane ``j`` is the LWPPR prediction in split mode (kernel input ``s``,
regression input ``v``, ``docs/formulation.md`` section 1, paper eqs. 1 and 8)::

    w_jk = exp(-0.5 D_jk (s - c_jk)^2),   kept when w_jk > w_cutoff_j
    f_j(s, v) = sum_k w_jk (b0_jk + beta_jk (v - u_jk)) / sum_k w_jk   (0 when no RF is kept)

with the receptive fields of lane ``j`` padded into a (J, 7, K) table (see
:data:`RF_C` ...), ``nrf[j]`` of them valid, sorted by centre. ``qmax[j] = -2 ln(w_cutoff_j)``
so that the cutoff test ``D d^2 < qmax`` needs no ``exp``, and
``radius[j] = max_k sqrt(qmax[j] / D_jk)``.

Kernel input. The RFs of a lane are Gaussians in ``u = phi_j(s)``, a fixed decreasing
function of the phase: ``phi(s) = s`` (``warp = 0``) or (``warp = 1``, the default of the
primitives) ``phi(s) = (a - ln(s / (1 - s))) b`` with ``a = ln(b_canonical)``,
``b = 1 / (2 a_r)``, the inverse of the phase's equilibrium ``s_eq(p) = b q / (1 + b q)``,
``q = exp(-2 a_r p)``: ``u`` is close to the fraction of the movement time ``p = t / tau``
(``phi(s(0)) = 0``; about ``p - 0.05`` with the default constants, see
:mod:`dmp_lwppr.primitive.forcing`), so RFs evenly spaced in ``u`` are evenly spaced in time.
``f`` stays a function of ``s`` (and ``v``) alone. ``df/ds = df/du phi'(s)`` with
``phi'(s) = -b / (s (1 - s))``.

Receptive-field density. A lane with ``gn > 0`` maps ``u`` once more through an
increasing piecewise-linear function ``W_j`` given by its values on ``gn`` evenly spaced
nodes ``glo + i / ginv`` (row ``GRID``; extrapolated linearly beyond the end nodes): the
RFs are Gaussians of one width in ``W_j(phi_j(s))``, i.e. narrow where ``W_j`` is steep
(where the forcing term changes quickly, see :mod:`dmp_lwppr.primitive.forcing`).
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


#: Rows of the packed receptive-field table ``rf`` (J, 7, K): per RF ``c, D, beta, b0, u``;
#: row ``LANE`` holds the lane's ``nrf, qmax, radius, hint, warp, warp_a, warp_b, gn, glo,
#: ginv`` in its first ten columns (so ``K >= 10``); row ``GRID`` the density map's values.
RF_C, RF_D, RF_BETA, RF_B0, RF_U, LANE, GRID = range(7)
L_NRF, L_QMAX, L_RADIUS, L_HINT, L_WARP, L_WA, L_WB, L_GN, L_GLO, L_GINV = range(10)
#: Number of lane entries.
N_LANE = 10


@njit(cache=True, inline="always")
def forcing(s, v, j, rf):  # pragma: no cover - jit
    """Forcing term of lane ``j`` and its partial derivatives.

    ``rf`` is one packed float array (one array, not a tuple of nine: numba reference
    counts every array a function touches, which cost 50 ns per call with nine). The RFs
    of a lane are sorted by centre and ``radius`` bounds the distance at which any of them
    is above the cutoff, so only the few RFs in ``s -+ radius`` are visited; ``hint``
    (scratch) remembers where that window started (the result does not depend on it).
    Returns ``(f, df/ds, df/dv)``; all zero when no receptive field is above the cutoff
    (and, for the warped input, when ``s`` is outside ``(0, 1)``).
    """
    dus = 1.0
    if rf[j, LANE, L_WARP] != 0.0:
        if not (0.0 < s < 1.0):
            return 0.0, 0.0, 0.0
        wb = rf[j, LANE, L_WB]
        dus = -wb / (s * (1.0 - s))
        s = (rf[j, LANE, L_WA] - math.log(s / (1.0 - s))) * wb
    gn = int(rf[j, LANE, L_GN])
    if gn > 1:
        ginv = rf[j, LANE, L_GINV]
        z = (s - rf[j, LANE, L_GLO]) * ginv
        i = 0
        if z >= gn - 1:
            i = gn - 2
        elif z > 0.0:
            i = int(z)
        w0 = rf[j, GRID, i]
        sl = rf[j, GRID, i + 1] - w0
        s = w0 + sl * (z - i)
        dus *= sl * ginv
    n = int(rf[j, LANE, L_NRF])
    qm = rf[j, LANE, L_QMAX]
    rad = rf[j, LANE, L_RADIUS]
    lo_s = s - rad
    hi_s = s + rad
    lo = min(max(int(rf[j, LANE, L_HINT]), 0), n)
    while lo > 0 and rf[j, RF_C, lo - 1] >= lo_s:
        lo -= 1
    while lo < n and rf[j, RF_C, lo] < lo_s:
        lo += 1
    rf[j, LANE, L_HINT] = lo
    num = 0.0
    den = 0.0
    dnum = 0.0
    dden = 0.0
    slope = 0.0
    for k in range(lo, n):
        ck = rf[j, RF_C, k]
        if ck > hi_s:
            break
        d = s - ck
        dk = rf[j, RF_D, k]
        q = dk * d * d
        if q >= qm:
            continue
        w = math.exp(-0.5 * q)
        bk = rf[j, RF_BETA, k]
        m = rf[j, RF_B0, k] + bk * (v - rf[j, RF_U, k])
        dw = -dk * d * w
        num += w * m
        den += w
        dnum += dw * m
        dden += dw
        slope += w * bk
    if den <= 0.0:
        return 0.0, 0.0, 0.0
    f = num / den
    return f, (dnum - f * dden) / den * dus, slope / den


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


#: Above this ``lam h`` the phase equation is integrated exponentially (see _canon_stages).
STIFF_LIMIT = 1.0


@njit(cache=True, inline="always")
def _s_exp(s, r, gc, inv_a2, c, h):  # pragma: no cover - jit
    """``s`` after ``h`` with its drive frozen at ``r``: exact for constant ``q``."""
    e = gc - r
    q = c[I_B] * e * e * inv_a2
    lam = c[I_AS] * (1.0 + q)
    s_eq = q / (1.0 + q)
    return s_eq + (s - s_eq) * math.exp(-lam * h)


@njit(cache=True, inline="always")
def _canon_stages(s, r, v, x, gc, inv_a2, c, h):  # pragma: no cover - jit
    """One step of ``h`` (phase units, ``dt / tau``) of the canonical system of one lane.

    Classical RK4, except for ``s`` when its equation is stiff: it is linear in ``s``,
    ``ds/dp = -lam s + a_s b q`` with ``lam = a_s (1 + b q)``, ``q = (g_c - r)^2 / A^2``.
    Normally ``lam h <= a_s (1 + b) h`` is small (0.18 with the defaults at 1000 steps per
    tau), but after a goal change that shrinks ``A``, ``q`` can be huge and explicit RK4
    diverges. When ``lam h > STIFF_LIMIT`` the stage values of ``s`` come from the exact
    solution with ``q`` frozen at the RK4 stage values of ``r`` (exponential midpoint rule:
    second order, and ``s`` stays between its value and its equilibrium
    ``b q / (1 + b q)``, inside [0, 1)).

    Returns the stage values ``(s_a, v_a, s_b, v_b, s_c, v_c)`` (times ``h/2, h/2, h``)
    and the new ``(s, r, v, x)``.
    """
    e0 = gc - r
    stiff = c[I_AS] * (1.0 + c[I_B] * e0 * e0 * inv_a2) * h > STIFF_LIMIT
    hh = 0.5 * h
    ds1, dr1, dv1, dx1 = _canon(s, r, v, x, gc, inv_a2, c)
    ra = r + hh * dr1
    va = v + hh * dv1
    xa = x + hh * dx1
    sa = _s_exp(s, 0.5 * (r + ra), gc, inv_a2, c, hh) if stiff else s + hh * ds1
    ds2, dr2, dv2, dx2 = _canon(sa, ra, va, xa, gc, inv_a2, c)
    rb = r + hh * dr2
    vb = v + hh * dv2
    xb = x + hh * dx2
    sb = sa if stiff else s + hh * ds2
    ds3, dr3, dv3, dx3 = _canon(sb, rb, vb, xb, gc, inv_a2, c)
    rc = r + h * dr3
    vc = v + h * dv3
    xc = x + h * dx3
    sc = _s_exp(s, rb, gc, inv_a2, c, h) if stiff else s + h * ds3
    ds4, dr4, dv4, dx4 = _canon(sc, rc, vc, xc, gc, inv_a2, c)
    h6 = h / 6.0
    s1 = sc if stiff else s + h6 * (ds1 + 2.0 * (ds2 + ds3) + ds4)
    r1 = r + h6 * (dr1 + 2.0 * (dr2 + dr3) + dr4)
    v1 = v + h6 * (dv1 + 2.0 * (dv2 + dv3) + dv4)
    x1 = x + h6 * (dx1 + 2.0 * (dx2 + dx3) + dx4)
    return sa, va, sb, vb, sc, vc, s1, r1, v1, x1


@njit(cache=True, inline="always")
def _substep(y, z, s, r, v, x, f1, gj, gcj, iaj, j, c, rf, h):  # pragma: no cover - jit
    """One step of ``h`` (phase units) of lane ``j``; ``f1`` is the forcing term at the start.

    Canonical part by :func:`_canon_stages`; ``z, y`` by classical RK4 using the forcing
    term at the canonical stage values (the canonical system does not depend on them).
    Returns the new ``y, z, s, r, v, x`` and ``f, df/ds, df/dv`` there (the next ``f1``).
    """
    a_z = c[I_AZ]
    b_z = c[I_BZ]
    a_y = c[I_AY]
    hh = 0.5 * h
    sa, va, sb, vb, sc, vc, s, r, v, x = _canon_stages(s, r, v, x, gcj, iaj, c, h)
    fa, _, _ = forcing(sa, va, j, rf)
    fb, _, _ = forcing(sb, vb, j, rf)
    fc, _, _ = forcing(sc, vc, j, rf)
    dz1 = a_z * (b_z * (gj - y) - z)
    dy1 = a_y * (f1 + z)
    za = z + hh * dz1
    ya = y + hh * dy1
    dz2 = a_z * (b_z * (gj - ya) - za)
    dy2 = a_y * (fa + za)
    zb = z + hh * dz2
    yb = y + hh * dy2
    dz3 = a_z * (b_z * (gj - yb) - zb)
    dy3 = a_y * (fb + zb)
    zc = z + h * dz3
    yc = y + h * dy3
    dz4 = a_z * (b_z * (gj - yc) - zc)
    dy4 = a_y * (fc + zc)
    h6 = h / 6.0
    z = z + h6 * (dz1 + 2.0 * (dz2 + dz3) + dz4)
    y = y + h6 * (dy1 + 2.0 * (dy2 + dy3) + dy4)
    f, fs, fv = forcing(s, v, j, rf)
    return y, z, s, r, v, x, f, fs, fv


@njit(cache=True, inline="always")
def _derivs(y, z, s, r, v, x, f, fs, fv, gj, gcj, iaj, c, tau):  # pragma: no cover - jit
    """``yd = a_y (f + z) / tau`` and ``ydd = a_y (f_s tau s' + f_v tau v' + tau z') / tau^2``
    (the exact derivative of eq. 9's second line along the flow)."""
    ds, _, dv, _ = _canon(s, r, v, x, gcj, iaj, c)
    dz = c[I_AZ] * (c[I_BZ] * (gj - y) - z)
    return c[I_AY] * (f + z) / tau, c[I_AY] * (fs * ds + fv * dv + dz) / (tau * tau)


@njit(cache=True)
def outputs(st, tau, lanes, c, rf, out):  # pragma: no cover
    """``out`` (3, J) receives ``yd``, ``ydd`` (see :func:`_derivs`) and ``f`` at ``st``."""
    g, gc, inv_a2 = lanes
    for j in range(st.shape[1]):
        s = st[S, j]
        v = st[V, j]
        f, fs, fv = forcing(s, v, j, rf)
        yd, ydd = _derivs(st[Y, j], st[Z, j], s, st[R, j], v, st[X, j], f, fs, fv, g[j], gc[j],
                          inv_a2[j], c, tau)  # fmt: skip
        out[0, j] = yd
        out[1, j] = ydd
        out[2, j] = f


@njit(cache=True)
def rollout(st, n_steps, substeps, dt, tau, lanes, c, rf):  # pragma: no cover
    """Integrate ``n_steps`` output steps of ``dt`` seconds (``substeps`` steps each).

    ``st`` (6, J) is the initial state (modified in place to the final state). Returns
    ``rec`` of shape (9, n_steps + 1, J): rows ``y, z, s, r, v, x, yd, ydd, f``.
    """
    g, gc, inv_a2 = lanes
    nj = st.shape[1]
    rec = np.empty((9, n_steps + 1, nj))
    h = dt / substeps / tau
    for j in range(nj):
        y = st[Y, j]
        z = st[Z, j]
        s = st[S, j]
        r = st[R, j]
        v = st[V, j]
        x = st[X, j]
        gj = g[j]
        gcj = gc[j]
        iaj = inv_a2[j]
        f, fs, fv = forcing(s, v, j, rf)
        for i in range(n_steps + 1):
            if i > 0:
                for _ in range(substeps):
                    y, z, s, r, v, x, f, fs, fv = _substep(y, z, s, r, v, x, f, gj, gcj, iaj, j,
                                                           c, rf, h)  # fmt: skip
            yd, ydd = _derivs(y, z, s, r, v, x, f, fs, fv, gj, gcj, iaj, c, tau)
            rec[0, i, j] = y
            rec[1, i, j] = z
            rec[2, i, j] = s
            rec[3, i, j] = r
            rec[4, i, j] = v
            rec[5, i, j] = x
            rec[6, i, j] = yd
            rec[7, i, j] = ydd
            rec[8, i, j] = f
        st[Y, j] = y
        st[Z, j] = z
        st[S, j] = s
        st[R, j] = r
        st[V, j] = v
        st[X, j] = x
    return rec


@njit(cache=True)
def step(st, out, substeps, dt, tau, lanes, c, rf):  # pragma: no cover
    """Advance ``st`` (6, J) by ``dt`` seconds in place; ``out`` (3, J) gets yd, ydd, f.

    On entry ``out[2]`` must hold the forcing term at ``st`` (as :func:`outputs` and this
    function leave it; ``f`` depends on ``s, v`` only, so a goal change keeps it valid).
    """
    g, gc, inv_a2 = lanes
    h = dt / substeps / tau
    for j in range(st.shape[1]):
        y = st[Y, j]
        z = st[Z, j]
        s = st[S, j]
        r = st[R, j]
        v = st[V, j]
        x = st[X, j]
        f = out[2, j]
        fs = 0.0
        fv = 0.0
        for _ in range(substeps):
            y, z, s, r, v, x, f, fs, fv = _substep(y, z, s, r, v, x, f, g[j], gc[j], inv_a2[j],
                                                   j, c, rf, h)  # fmt: skip
        yd, ydd = _derivs(y, z, s, r, v, x, f, fs, fv, g[j], gc[j], inv_a2[j], c, tau)
        st[Y, j] = y
        st[Z, j] = z
        st[S, j] = s
        st[R, j] = r
        st[V, j] = v
        st[X, j] = x
        out[0, j] = yd
        out[1, j] = ydd
        out[2, j] = f


@njit(cache=True)
def canonical_on_grid(t, tau, y0, gc, inv_a2, c, max_h):  # pragma: no cover
    """Integrate the canonical system (eq. 9, lines 3-6) on an arbitrary increasing grid.

    Parameters: ``t`` (N,) seconds, ``y0, gc, inv_a2`` (J,). Each interval gets
    ``ceil((dt / tau) / max_h)`` substeps of :func:`_canon_stages` (the scheme of the
    rollouts). Initial state ``s = b / (1 + b)``, ``r = x = y0``, ``v = 0``
    (``docs/formulation.md`` section 2). Returns (4, N, J): ``s, r, v, x``.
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
        rec[0, 0, j] = s
        rec[1, 0, j] = r
        rec[2, 0, j] = v
        rec[3, 0, j] = x
        for i in range(1, n):
            span = (t[i] - t[i - 1]) / tau
            m = max(1, int(math.ceil(span / max_h - 1e-9)))
            h = span / m
            for _ in range(m):
                _, _, _, _, _, _, s, r, v, x = _canon_stages(s, r, v, x, gc[j], inv_a2[j], c, h)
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
