r"""Distance-metric learning of LWPPR (paper section 2.2, eq. 7; after RFWR and LWPR).

The cost of one receptive field, its gradient in the metric factor ``M`` (``D = M^T M``),
the incremental rule the streaming kernel follows
(:func:`dmp_lwppr.lwppr._kernels_metric._update_metric`), and the batch passes of
``LWPPR.fit`` (:func:`fit_metrics`). Normalised units; ``ut = u - ubar``, ``yt = y - b0``
(``u``, ``y`` without intercept).

Cost of one RF over the data it weights (D1)::

    J(M) = J1 + gamma sum_ij D_ij^2,
    J1   = (1/W) sum_i w_i e_i^2 / (1 - w_i h_i)^2,                       (D1)
    h_i  = [1/W] + sum_m ut_im^2 / SS_m,   SS_m = sum_j w_j ut_jm^2,

``e_i = yt_i - beta^T ut_i`` the residual of the fitted local model, ``e_i / (1 -
w_i h_i)`` its leave-one-out value, ``h_i`` the hat value of the local least-squares
fit in the diagonal (per-projection, O(d)) approximation of eq. 7 (exact when the
weighted inputs are uncorrelated); the bracketed ``1/W`` is the intercept's share
(only with ``intercept=True``). ``beta``, ``ubar``, ``b0`` are held fixed when
differentiating: at the weighted least-squares solution ``sum w e^2`` is stationary
in them, so their dependence on ``w`` is second order (envelope argument). ``W`` and
``SS`` depend on ``w``. With ``q_i = 1 / (1 - w_i h_i)`` and the traces (D2)::

    E = sum_i w_i e_i^2 q_i^2,  E3 = sum_i w_i^2 e_i^2 q_i^3,
    R_m = sum_i w_i^2 e_i^2 q_i^3 ut_im^2,                                 (D2)

the derivative w.r.t. one sample's weight is::

    dJ1/dw_k = -E / W^2 + e_k^2 q_k^3 (1 + w_k h_k) / W
               - (2/W) ([E3 / W^2] + sum_m ut_km^2 R_m / SS_m^2).          (D3)

With ``a = M (x - c)``: ``dw/dM_rl = -w a_r (x_l - c_l)`` (D4) for ``r <= l``, and
``d(sum D_ij^2)/dM = 4 M D`` (D5). The batch gradient is ``dJ/dM = sum_k dJ1/dw_k
dw_k/dM + 4 gamma M D`` (:func:`metric_cost_and_gradient`). The incremental rule keeps
``W, E, E3, R, SS`` as discounted running sums and steps on the current sample's term::

    M <- M - alpha * [dJ1/dw dw/dM + (w/W) 4 gamma M D].                    (D6)

With ``meta`` the learning rates follow incremental delta-bar-delta as in LWPR:
``log alpha <- log alpha - meta_rate g h``, ``h <- h max(0, 1 - alpha H) - alpha g``,
``H = dJ1/dw d2w/dM^2 + (w/W) gamma d2(sum D^2)/dM^2`` (``d2w/dM_rl^2 = w dx_l^2
(a_r^2 - 1)``, ``d2(sum D^2)/dM_rl^2 = 4 (D_ll + sum_j M_rj^2 + M_rl^2)``; LWPR's
clamps: the log-rate change within +-0.1, log-rates within +-10). As in LWPR, steps
are scaled by the transient factor ``min(1, (sum w e^2 / E)^4)`` (small while the
LOO error is far above the fit error), the penalty is ``gamma = penalty / d_x``, and a
step that would grow the RF (decrease an ``M`` entry) by more than a tenth of the
largest ``M`` entry is not taken, the entry's rate being halved instead (with
``meta`` only for that update: the log-rate is kept, as in LWPR, where ``alpha =
exp(b)`` at the next step; ``refused_step_keeps_rate=False``: for good).

Prequential error (``metric_error="prequential"``, the default; D7). The LOO residual
of D1 is replaced by the RF's error on the sample *before* updating on it, ``epre = yt
- beta_old^T ut_old`` (LWPR's ``e_cv``), and the mean error it is compared with by the
metric's own traces ``W_m = sum w``, ``E_m = sum w epre^2``, ``E2_m = sum w e^2``,
discounted by ``metric_lambda`` (default 0.98) instead of the regression's annealed lambda::

    dJ1/dw = (epre^2 - E_m / W_m) / W_m,
    d2J1/dw2 = (2 (e^2 h' - epre^2 / W_m) + E_m / W_m^2) / W_m   (meta),       (D7)

the penalty term uses ``w / W_m`` and the transient factor ``(E2_m / E_m)^4``. The
curvature (it only enters the meta-learning trace) is LWPR's ``ddJ1dwdw`` without its
projection-space ``H`` terms: ``e`` the fitted residual, ``h'`` its hat value without
the intercept's share; its ``e^2 h'`` term is the change of the sample's leave-one-out
factor. (Before decision 5s of docs/decisions.md: the derivative of ``dJ1/dw`` alone,
``(2 E_m / W_m^2 - 2 epre^2 / W_m) / W_m``.)

Metric floor (``metric_floor = f``, D8). With ``D = M^T M``, ``dw/dM_rl = -w a_r
dx_l`` vanishes with row r of M, so an entry that reached ``M_rr ~ 0`` (an RF
infinitely wide along input r) stays there whatever the error says; ``dw/dD_rr =
-w dx_r^2 / 2`` does not vanish. The step therefore uses ``a_r`` computed with
``max(M_rr, f max|M|)`` in place of ``M_rr``, and rows of M are kept with ``M_rr
>= 0`` (the sign of a row does not change D)::

    a_r = (M dx)_r + max(0, f max|M| - M_rr) dx_r.                           (D8)

Cooperative term (``metric_error="cooperative"``, the default; D9). D7 alone rewards an
RF for widening over data it predicts only a little worse than its own mean error
(dilution: an RF on a sharp ridge lowers ``E_m / W_m`` by taking in the flat regions
around it). D9 adds the derivative in ``w_k`` of the squared error of the RFs' joint
prediction (eq. 8) ``yhat = sum_j w_j yhat_j / sum_j w_j`` before the sample, with
``ebar = y - yhat`` over the trusted RFs above ``w_cutoff`` and ``sw = sum_j w_j``::

    dJ1/dw = (epre^2 - E_m / W_m) / W_m + g 2 ebar (epre - ebar) / W_m,
    d2J1/dw2 = D7's + g 2 (epre - ebar)^2 / (sw W_m)   (Gauss-Newton, meta),  (D9)

``g = COOPERATIVE_GAIN = 2``: an RF whose error on a sample exceeds that of the RFs
together shrinks away from it, one that predicts it better widens towards it (with
``sw = 0``, no trusted RF, D9 is D7).
(With the regression's lambda the traces keep errors of metrics and fits long
outdated, and the comparison ``epre^2 - E / W`` is biased towards growing the RF.)

Prediction (eq. 8) and predictive variance (P1)
``yhat = sum_k w_k yhat_k / sum_k w_k`` over RFs with ``w_k > w_cutoff`` and

Batch passes (``fit_metric_passes > 0``, :func:`fit_metrics`): per RF one relative step
on J (the local model refitted by weighted ridge least squares at each trial metric),
``M_rl <- M_rl - eta (dJ/dM_rl) M_rr M_ll / J`` clipped to a tenth of ``sqrt(M_rr
M_ll)``, kept if J falls (``eta *= 1.5``), else refused (``eta /= 2``); rows no RF covers
above ``w_gen`` get new RFs between passes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dmp_lwppr.lwppr import _kernels as kr
from dmp_lwppr.lwppr._model import RFSet


def metric_cost_and_gradient(
    M: np.ndarray,
    c: np.ndarray,
    X: np.ndarray,
    U: np.ndarray,
    y: np.ndarray,
    *,
    beta: np.ndarray,
    u_mean: np.ndarray | None = None,
    b0: float = 0.0,
    penalty: float = 0.0,
    diag_only: bool = True,
) -> tuple[float, np.ndarray]:
    """Batch distance-metric cost J(M) of one RF (eq. D1) and its gradient (D3-D5).

    The local model (``beta``, ``u_mean``, ``b0``) is held fixed; ``W`` and ``SS`` are
    recomputed from the weights ``w_i(M)``. This is the cost whose per-sample gradient
    :func:`dmp_lwppr.lwppr._kernels_update.update_rf` follows.

    Parameters
    ----------
    M : ndarray, shape (d_x, d_x)
        Upper-triangular metric factor (normalised units).
    c : ndarray, shape (d_x,)
        Centre.
    X : ndarray, shape (n, d_x)
        Kernel inputs.
    U : ndarray, shape (n, d_u)
        Regression inputs.
    y : ndarray, shape (n,)
        Targets.
    beta : ndarray, shape (d_u,)
    u_mean : ndarray, shape (d_u,), optional
        Centre of the local model; ``None`` means no intercept (``b0`` ignored).
    b0 : float
    penalty : float
        ``gamma`` (the model uses ``gamma = penalty / d_x``).
    diag_only : bool
        Gradient only on the diagonal of ``M`` (else on its upper triangle).

    Returns
    -------
    J : float
    dJ_dM : ndarray, shape (d_x, d_x)
        Zero below the diagonal (and off it when ``diag_only``).
    """
    M = np.asarray(M, float)
    dxv = np.asarray(X, float) - np.asarray(c, float)
    a = dxv @ M.T  # (n, d_x): a_i = M dx_i
    w = np.exp(-0.5 * np.sum(a * a, axis=1))
    intercept = u_mean is not None
    ut = U - (u_mean if intercept else 0.0)
    e = y - (b0 if intercept else 0.0) - ut @ beta
    W = w.sum()
    SS = (w[:, None] * ut * ut).sum(axis=0)
    h = ut * ut @ (1.0 / SS) + (1.0 / W if intercept else 0.0)
    q = 1.0 / (1.0 - w * h)
    E = np.sum(w * e * e * q * q)
    D = M.T @ M
    J = E / W + penalty * np.sum(D * D)
    E3 = np.sum(w * w * e * e * q**3)
    R = (w * w * e * e * q**3) @ (ut * ut)
    dJdw = -E / W**2 + e * e * q**3 * (1.0 + w * h) / W
    corr = ut * ut @ (R / SS**2) + (E3 / W**2 if intercept else 0.0)
    dJdw = dJdw - 2.0 * corr / W
    # dw_i/dM_rl = -w_i a_ir dx_il
    G = -np.einsum("i,ir,il->rl", dJdw * w, a, dxv) + 4.0 * penalty * (M @ D)
    mask = np.eye(M.shape[0]) if diag_only else np.triu(np.ones_like(M))
    return float(J), G * mask


@dataclass(frozen=True)
class _Refit:
    """Settings of :func:`_refit_cost` (normalised units; ``penalty`` is ``gamma``)."""

    qcut: float
    min_n: float
    init_S2: float
    intercept: bool
    penalty: float
    diag_only: bool


def _refit_cost(
    M: np.ndarray, c: np.ndarray, data: tuple[np.ndarray, np.ndarray, np.ndarray], s: _Refit
) -> tuple[float, np.ndarray]:
    """J(M) and dJ/dM of one RF with its local model refitted at ``M`` (ridge ``init_S2``).

    ``data = (Xn (n, d_x), Un (n, d_u), Y (n,))``; rows with ``w <= w_cutoff`` (``q >=
    s.qcut``) are left out, and fewer than ``s.min_n`` rows give ``J = inf``.
    """
    Xn, Un, Y = data
    a = (Xn - c) @ M.T
    q = np.einsum("ij,ij->i", a, a)
    sel = q < s.qcut
    if sel.sum() < s.min_n:
        return np.inf, np.zeros_like(M)
    Xs, Us, ys = Xn[sel], Un[sel], Y[sel]
    w = np.exp(-0.5 * q[sel])
    W = w.sum()
    if s.intercept:
        um = w @ Us / W
        b0 = float(w @ ys / W)
        ut = Us - um
    else:
        um, b0, ut = None, 0.0, Us
    A = (ut * w[:, None]).T @ ut + s.init_S2 * np.eye(Un.shape[1])
    beta = np.linalg.solve(A, (ut * w[:, None]).T @ (ys - b0))
    return metric_cost_and_gradient(
        M, c, Xs, Us, ys, beta=beta, u_mean=um, b0=b0, penalty=s.penalty, diag_only=s.diag_only
    )


def fit_metrics(
    data: tuple[np.ndarray, np.ndarray, np.ndarray],
    rs: RFSet,
    passes: int,
    *,
    P: np.ndarray,
    M0: np.ndarray,
    penalty: float,
    init_S2: float,
    max_rfs: int,
) -> None:
    """Batch metric learning (eq. 7): ``passes`` accepted-or-halved steps per RF of ``rs``.

    ``data = (Xn (n, d_x), Un (n, d_u), Y (n,))`` in normalised units; ``P`` the kernels'
    parameters (``diag_only``, ``w_cutoff``, ``intercept``, ``min_data``), ``M0`` the metric
    of new RFs. The relative step on ``M`` (``log M`` on the diagonal, scale-free in inputs
    and outputs) is taken if it lowers J (D1, :func:`metric_cost_and_gradient`), then
    ``eta`` grows by 1.5, else refused and ``eta`` halves. After each pass rows that no RF
    covers above ``w_gen`` get new RFs (paper 2.4), which join the following passes.
    """
    Xn, Un, Y = data
    dx = Xn.shape[1]
    diag = bool(P[kr.P_DIAG_ONLY] > 0.5)
    settings = _Refit(
        qcut=-2.0 * np.log(max(float(P[kr.P_W_CUTOFF]), 1e-300)),
        min_n=float(P[kr.P_MIN_DATA]) + 1.0,
        init_S2=float(init_S2),
        intercept=bool(P[kr.P_INTERCEPT] > 0.5),
        penalty=float(penalty) / dx,
        diag_only=diag,
    )
    mask = np.eye(dx) if diag else np.triu(np.ones((dx, dx)))
    eta = np.full(rs.C.shape[0], 0.5)
    for _ in range(passes):
        for k in range(rs.K):
            M = rs.MM[k, kr.MM_M]
            c = rs.C[k, 0]
            J, G = _refit_cost(M, c, data, settings)
            if not np.isfinite(J) or J <= 0:
                continue
            dg = np.abs(np.diag(M))
            scale = np.sqrt(np.outer(dg, dg)) * mask
            rel = np.clip(eta[k] * G * np.outer(dg, dg) / J, -0.1 * scale, 0.1 * scale)
            Mn = M - rel
            Jn, _ = _refit_cost(Mn, c, data, settings)
            if Jn < J:
                rs.MM[k, kr.MM_M] = Mn
                rs.C[k, 1] = np.diag(Mn)
                eta[k] *= 1.5
            else:
                eta[k] *= 0.5
        # rows no RF covers above w_gen get new RFs (metric init_D)
        K0 = rs.K
        rs.reserve(min(rs.K + Xn.shape[0], int(max_rfs)))
        blocked = np.zeros(1)
        rs.K = kr.allocate_batch(Xn, Un, Y, rs.K, rs.C, rs.MM, rs.V, rs.S, rs.CC, P, M0, blocked)
        if rs.K > K0 and eta.shape[0] < rs.C.shape[0]:
            eta = np.r_[eta, np.full(rs.C.shape[0] - eta.shape[0], 0.5)]
