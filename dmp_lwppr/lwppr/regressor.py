r"""LWPPR: locally weighted probabilistic projection regression (paper section 2).

An incremental regressor made of K receptive fields (RFs), each a local linear model
fitted by probabilistic partial least squares (PPLS, EM) inside a Gaussian region of
validity whose metric is learned by gradient descent on a leave-one-out (LOO) cost.
``docs/formulation.md`` section 1 is the binding specification; equation numbers
are the paper's (Schaal et al., section 2).

Inputs
------
``x`` (d_x,) is the *kernel input*, ``u`` (d_u,) the *regression input* (split mode; in
standard mode ``u = x``). All computations run in normalised units ``x / norm_in``,
``u / norm_u``, ``y / norm_out``; :meth:`LWPPR.local_models` converts back. A scale the
user does not give is 1, unless the first training call shows a column of scale (std,
or magnitude for one row) outside ``[1e-6, 1e6]``: then that scale (``norm_in_``, saved
with the model), so that the defaults work on inputs around 1e8 or 1e-8. At most
``max_rfs`` RFs per output are created (a ``RuntimeWarning`` says when the bound bites).

Activation (eq. 1)
    ``w_k = exp(-0.5 (x - c_k)^T D_k (x - c_k))``, ``D_k = M_k^T M_k``, ``M_k`` upper
    triangular (diagonal when ``diag_only``).

Local model
    ``intercept=True``:  ``yhat_k(u) = b0_k + beta_k^T (u - ubar_k)`` with ``ubar_k``,
    ``b0_k`` the weighted means of ``u`` and ``y`` (the LWR form, eq. 2);
    ``intercept=False``: ``yhat_k(u) = beta_k^T u`` (split mode of the movement system).
    Below, ``ut = u - ubar`` and ``yt = y - b0`` (or ``u``, ``y`` without intercept).

PPLS (eq. 5, with FORMULATION's corrected E-step)
    ``S = psi_y + sum_m psi_z,m``, ``res = yt - beta^T ut``;
    E: ``<z_m> = beta_m ut_m + (psi_z,m / S) res``,
    ``<z_m^2> = psi_z,m - psi_z,m^2 / S + <z_m>^2``,
    ``1^T<z> = beta^T ut + (sum psi_z / S) res``,
    ``1^T<zz^T>1 = sum psi_z - (sum psi_z)^2 / S + (1^T<z>)^2``;
    M: ``beta_m = sum w <z_m> ut_m / sum w ut_m^2``,
    ``psi_y = [sum w yt^2 - 2 sum w 1^T<z> yt + sum w 1^T<zz^T>1] / W``,
    ``psi_z,m = [sum w <z_m^2> - 2 beta_m sum w <z_m> ut_m + beta_m^2 sum w ut_m^2] / W``,
    with ``W = sum w``. Each iteration is O(d_u) given the sums.

Streaming (paper 2.3, 2.4; :meth:`LWPPR.partial_fit`)
    Per sample and per RF with ``w > w_cutoff``: the RF's discounted weighted moments
    (``W``, means ``ubar, b0``, ``C = sum w ut ut^T``, ``b = sum w ut yt``, ``syy``; each
    ``Q <- lambda Q + w q``, exact for the discounted data set) are updated, then one EM
    iteration: the E-step with the current parameters over all the RF's (discounted)
    data, whose sums are exact functions of the moments (eq. B1), and the M-step from
    those sums. (Accumulating only the current sample's E-step terms, O(d) instead of
    O(d^2), was tried first: those sums keep terms computed with long-outdated
    parameters, and with lambda near 1 the slopes stayed 0.02 (2-D) to 2 (20-D) away
    from least squares after 6000 samples of one global linear model; the moment form is
    within 1.5e-3 in all cases.)
    Then the LOO traces (D2) and, once the RF is trained (``n_data (1 - lambda) > 0.1``
    as in LWPR), one metric step (D6, with D7 by default); finally
    ``lambda <- tau_lambda lambda + (1 - tau_lambda) final_lambda``. If no RF has
    ``w > w_gen`` a new RF is created at ``x`` (metric copied from the most activated RF
    when one exists, as LWPR does, else ``init_D``); if the two most activated RFs both
    exceed ``w_prune``, the less trained one (smaller ``n_data``; on a tie the larger RF)
    is removed.

Batch (:meth:`LWPPR.fit`), eq. (B1)
    Allocation by the same rule in one pass over the data, then per RF the weighted
    moments ``W, sum w u, sum w y, C = sum w ut ut^T, b = sum w ut yt, syy = sum w yt^2``.
    The E-step sums are exact functions of them: with ``g = b - C beta``,
    ``RR = syy - 2 beta^T b + beta^T C beta``, ``r_m = psi_z,m / S``, ``rs = sum psi_z / S``:
    ``sum w <z_m> ut_m = beta_m C_mm + r_m g_m``,
    ``sum w <z_m^2> = W (psi_z,m - r_m psi_z,m) + beta_m^2 C_mm + 2 beta_m r_m g_m + r_m^2 RR``,
    ``sum w 1^T<z> yt = beta^T b + rs (syy - beta^T b)``,
    ``sum w 1^T<zz^T>1 = W (sum psi_z - rs sum psi_z) + beta^T C beta
    + 2 rs (beta^T b - beta^T C beta) + rs^2 RR``.
    EM iterates on these until ``beta`` converges; its fixed point is weighted least
    squares (the paper's remark after eq. 5), ridge with ``init_S2`` / ARD (A1). The
    metric stays at ``init_D`` unless ``fit_metric_passes > 0``: then, before the
    moments, each pass takes per RF one relative step on the batch cost D1 (local model
    refitted by weighted ridge least squares at each trial metric)
    ``M_rl <- M_rl - eta (dJ/dM_rl) M_rr M_ll / J`` (clipped to a tenth of
    ``sqrt(M_rr M_ll)``), kept if J falls (``eta *= 1.5``), else refused (``eta /= 2``);
    rows no RF covers above ``w_gen`` get new RFs between passes.

Projections (``n_projections = r``, default 1; eq. PLS1)
    Instead of EM, the slopes are partial least squares with r directions on the RF's
    moments: with ``Q`` (r, d_u) an orthonormal basis of ``span{b, C b, ..., C^(r-1) b}``
    (PLS1 is least squares on this Krylov space, Helland 1988),
    ``beta = Q^T (Q C Q^T)^-1 Q b``, O(r d_u^2) per update; the hat values use
    ``SS_m = C_mm``.

Relevance determination (A1, option ``ard``)
    Prior ``beta_m ~ N(0, tau_m^2)`` on the RF's regression with noise variance
    ``S = psi_y + sum psi_z`` (identifiable, unlike its split into ``psi``'s): a ridge
    ``Lambda_m = S / tau_m^2``. In PPLS form the slope update becomes ``beta_m = sum w
    <z_m> ut_m / (sum w ut_m^2 + Lambda_m psi_z,m / S)``, whose EM fixed point is
    ``(C + diag(Lambda)) beta = b``; ``tau_m^2 = beta_m^2 + S / (C_mm + Lambda_m)`` is
    re-estimated at every M-step (sparse Bayesian learning, diagonal posterior). Inputs
    that do not explain the output get ``Lambda_m -> inf`` and slope 0. The hat values
    below then use ``SS_m + Lambda_m`` (the ridge hat), so pruned inputs have no
    leverage.

Distance metric: cost and gradient (paper 2.2, eq. 7; after RFWR and LWPR)
    Cost of one RF over the data it weights (D1, D3)::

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
    discounted by ``metric_lambda`` (0.99) instead of the regression's annealed lambda::

        dJ1/dw = (epre^2 - E_m / W_m) / W_m,
        d2J1/dw2 = (2 E_m / W_m^2 - 2 epre^2 / W_m) / W_m   (meta),               (D7)

    the penalty term uses ``w / W_m`` and the transient factor ``(E2_m / E_m)^4``.

    Metric floor (``metric_floor = f``, D8). With ``D = M^T M``, ``dw/dM_rl = -w a_r
    dx_l`` vanishes with row r of M, so an entry that reached ``M_rr ~ 0`` (an RF
    infinitely wide along input r) stays there whatever the error says; ``dw/dD_rr =
    -w dx_r^2 / 2`` does not vanish. The step therefore uses ``a_r`` computed with
    ``max(M_rr, f max|M|)`` in place of ``M_rr``, and rows of M are kept with ``M_rr
    >= 0`` (the sign of a row does not change D)::

        a_r = (M dx)_r + max(0, f max|M| - M_rr) dx_r.                           (D8)
    (With the regression's lambda the traces keep errors of metrics and fits long
    outdated, and the comparison ``epre^2 - E / W`` is biased towards growing the RF.)

Prediction (eq. 8) and predictive variance (P1)
    ``yhat = sum_k w_k yhat_k / sum_k w_k`` over RFs with ``w_k > w_cutoff`` and
    ``n_data > min_data``; ``var = sum_k w_k (sigma_k^2 (1 + h_k(u)) + (yhat_k -
    yhat)^2) / sum_k w_k`` with ``sigma_k^2 = E_k / W_k`` the RF's weighted LOO mean
    squared error and ``h_k(u)`` its hat value at the query: noise plus parameter
    uncertainty plus the between-RF spread. A query no RF covers predicts 0 with
    standard deviation ``inf``.
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass
from typing import Any

import h5py
import numpy as np

from dmp_lwppr.lwppr import _kernels as kr
from dmp_lwppr.recording import _h5

#: 2 (issue 12): parameters ``metric_error`` and ``max_rfs``, and the effective
#: normalisation (``state_norm_in``, ``state_norm_u``, ``state_norm_out``) of a fitted model.
#: Files of version 1 load with ``metric_error="hat"`` (their training rule).
LWPPR_SCHEMA_VERSION = 2

_PARAM_NAMES = (
    "init_D",
    "init_alpha",
    "w_gen",
    "w_prune",
    "init_lambda",
    "final_lambda",
    "tau_lambda",
    "diag_only",
    "update_D",
    "meta",
    "meta_rate",
    "penalty",
    "norm_in",
    "norm_u",
    "norm_out",
    "intercept",
    "w_cutoff",
    "min_data",
    "max_iter",
    "tol",
    "init_S2",
    "ard",
    "metric_error",
    "max_rfs",
    "metric_lambda",
    "fit_metric_passes",
    "n_projections",
    "add_threshold",
    "metric_floor",
    "refused_step_keeps_rate",
)
_ARRAY_PARAMS = ("init_D", "norm_in", "norm_u", "norm_out")
_BOOL_PARAMS = ("diag_only", "update_D", "meta", "intercept", "ard", "refused_step_keeps_rate")
_INT_PARAMS = ("max_iter", "max_rfs", "fit_metric_passes", "n_projections")
_STR_PARAMS = ("metric_error",)
#: The values a schema-1 file (which has no such attribute) was trained with.
_SCHEMA1_VALUES = {
    "metric_error": "hat",
    "max_rfs": 10_000,
    "metric_lambda": 0.995,
    "fit_metric_passes": 0,
    "n_projections": 0,
    "add_threshold": 0.0,
    "metric_floor": 0.0,
    "refused_step_keeps_rate": False,
}
METRIC_ERRORS = ("prequential", "hat")
#: A scale estimated from data replaces the unit default only outside this range, so that
#: data in natural units keep ``norm = 1`` (and the meaning of ``init_D``).
_AUTO_NORM_RANGE = (1e-6, 1e6)

#: Initial PPLS noise variances (normalised units): a small output noise and unit
#: projection noises, so that the first E-steps attribute the residual to ``z``.
_INIT_PSI_Y = 1e-2
_INIT_PSI_Z = 1.0
#: LWPR's safeguard on one metric step (normalised units).
_MAX_STEP = 0.1


@dataclass(frozen=True)
class LocalModels:
    """The trusted receptive fields of one output, in raw (unnormalised) units.

    The prediction is ``sum_k w_k (b0_k + beta_k^T (u - u_mean_k)) / sum_k w_k`` over the
    RFs with ``w_k = exp(-0.5 (x - c_k)^T D_k (x - c_k)) > w_cutoff``.

    Attributes
    ----------
    centers : ndarray, shape (K, d_x)
    D : ndarray, shape (K, d_x, d_x)
        Distance metrics in raw kernel-input units (1 / unit^2).
    beta : ndarray, shape (K, d_u)
        Slopes, output units per regression-input unit.
    b0 : ndarray, shape (K,)
        Local intercepts (0 without intercept), output units.
    u_mean : ndarray, shape (K, d_u)
        Centres of the local linear models (0 without intercept).
    n_data : ndarray, shape (K,)
        Effective (discounted) number of samples each RF was trained on.
    w_cutoff : float
        Activation threshold of the prediction.
    """

    centers: np.ndarray
    D: np.ndarray
    beta: np.ndarray
    b0: np.ndarray
    u_mean: np.ndarray
    n_data: np.ndarray
    w_cutoff: float

    def predict(self, X: np.ndarray, U: np.ndarray | None = None) -> np.ndarray:
        """Evaluate the exported models (reference implementation in NumPy).

        Parameters
        ----------
        X : ndarray, shape (n, d_x)
        U : ndarray, shape (n, d_u), optional
            Defaults to ``X``.

        Returns
        -------
        ndarray, shape (n,)
            0 where no RF is active.
        """
        X = np.atleast_2d(np.asarray(X, float))
        U = X if U is None else np.atleast_2d(np.asarray(U, float))
        d = X[:, None, :] - self.centers[None, :, :]
        q = np.einsum("nki,kij,nkj->nk", d, self.D, d)
        w = np.exp(-0.5 * q)
        w = np.where(w > self.w_cutoff, w, 0.0)
        yk = self.b0[None, :] + np.einsum("km,nkm->nk", self.beta, U[:, None, :] - self.u_mean)
        sw = w.sum(axis=1)
        return np.where(sw > 0, (w * yk).sum(axis=1) / np.where(sw > 0, sw, 1.0), 0.0)


class _RFSet:
    """Receptive fields of one output: contiguous arrays grown by doubling."""

    __slots__ = ("C", "MM", "V", "S", "CC", "K")
    ARRAYS = ("C", "MM", "V", "S", "CC")

    def __init__(self, dx: int, du: int, cap: int = 8) -> None:
        self.C = np.zeros((cap, 2, dx))
        self.MM = np.zeros((cap, 4, dx, dx))
        self.V = np.zeros((cap, kr.NV, du))
        self.S = np.zeros((cap, kr.NS))
        self.CC = np.zeros((cap, du, du))
        self.K = 0

    def reserve(self, cap: int) -> None:
        old = self.C.shape[0]
        if cap <= old:
            return
        new = max(cap, 2 * old)
        for name in self.ARRAYS:
            a = getattr(self, name)
            b = np.zeros((new,) + a.shape[1:])
            b[: self.K] = a[: self.K]
            setattr(self, name, b)


class _PredictCache:
    """The trusted RFs of all outputs in the compact form of the prediction kernel.

    Built by :meth:`LWPPR._prediction_cache` from the RF sets and dropped by every change
    of them (``fit``, ``partial_fit``, loading), so a prediction only reads it. Arrays as
    documented at :func:`dmp_lwppr.lwppr._kernels.gather_trusted`: ``offs`` (n_out + 1,)
    row offsets of the outputs, ``lead`` (n_out,) the output whose activations each output
    shares (:func:`~dmp_lwppr.lwppr._kernels.share_kernels`).
    """

    __slots__ = ("offs", "lead", "KX", "MT", "KU", "KS")

    def __init__(self, sets: list[_RFSet], P: np.ndarray, dx: int, du: int) -> None:
        nk = sum(rs.K for rs in sets)
        full = P[kr.P_DIAG_ONLY] <= 0.5
        self.KX = np.empty((nk, 2, dx))
        self.MT = np.empty((nk if full else 0, dx, dx))
        self.KU = np.empty((nk, 3, du))
        self.KS = np.empty((nk, 3))
        offs = np.zeros(len(sets) + 1, dtype=np.int64)
        for o, rs in enumerate(sets):
            c = kr.gather_trusted(
                rs.K, rs.C, rs.MM, rs.V, rs.S, P, int(offs[o]), self.KX, self.MT, self.KU, self.KS
            )
            offs[o + 1] = offs[o] + c
        self.offs = offs
        self.lead = np.empty(len(sets), dtype=np.int64)
        kr.share_kernels(
            self.KX.reshape(nk, 2 * dx).view(np.int64),
            self.MT.reshape(self.MT.shape[0], dx * dx).view(np.int64),
            offs,
            self.lead,
        )


def _raise_if_nonfinite(X: np.ndarray, y: np.ndarray, U: np.ndarray | None) -> None:
    """Raise a ``ValueError`` naming the first non-finite value of X, y or U."""
    for name, a in (("X", X), ("y", y), ("U", U)):
        if a is not None and not np.isfinite(a).all():
            bad = tuple(np.argwhere(~np.isfinite(a))[0].tolist())
            raise ValueError(f"{name}: non-finite value {a[bad]!r} at index {bad}")


def _check_positive(name: str, value: float, *, allow_zero: bool = False) -> float:
    v = float(value)
    if not np.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise ValueError(
            f"{name}: must be a {'non-negative' if allow_zero else 'positive'} "
            f"finite number, got {value!r}"
        )
    return v


class LWPPR:
    """Locally weighted probabilistic projection regression (scikit-learn conventions).

    Parameters are named as in the LWPR library (Klanke & Vijayakumar) where they mean
    the same; all of them are in normalised units (inputs divided by ``norm_in`` /
    ``norm_u``, outputs by ``norm_out``). The constructor only stores them; they are
    checked at the first ``fit`` / ``partial_fit``. See the module docstring for the
    equations.

    Parameters
    ----------
    init_D : float or array_like, shape (d_x,) or (d_x, d_x), default 25.0
        Initial distance metric of new RFs (scalar: ``init_D * I``; vector: diagonal).
    init_alpha : float, default 250.0
        Initial learning rate of the metric (eq. D6).
    w_gen : float, default 0.1
        A sample activating no RF above ``w_gen`` creates one (paper 2.4).
    w_prune : float, default 1.0
        Two RFs both activated above ``w_prune`` by a sample: the less trained is removed
        (1.0 disables pruning).
    init_lambda, final_lambda, tau_lambda : float, default 0.999, 0.99999, 0.9999
        Forgetting factor of the running sums and its annealing (paper 2.3).
    diag_only : bool, default True
        Diagonal metric ``M`` (else full upper triangular).
    update_D : bool, default True
        Learn the metric in ``partial_fit`` (batch ``fit`` keeps ``init_D``).
    meta : bool, default True
        Incremental delta-bar-delta adaptation of the metric's learning rates.
    meta_rate : float, default 250.0
        Meta learning rate.
    penalty : float, default 1e-6
        ``gamma`` of the metric cost (eq. D1): larger means smoother, larger RFs.
    norm_in : float or array_like, shape (d_x,), optional
        Typical scale of each kernel input. Default: 1, except for an input whose scale
        in the first training call (its standard deviation; its magnitude rounded up to
        a power of ten if that call has one row) is outside ``[1e-6, 1e6]``: then that scale (so that inputs around
        1e8 or 1e-8 work with the default ``init_D``). The scales used are
        :attr:`norm_in_`.
    norm_u : float or array_like, shape (d_u,), optional
        Typical scale of each regression input (default ``norm_in`` in standard mode,
        in split mode 1 with the same exception as ``norm_in``).
    norm_out : float or array_like, shape (n_out,), optional
        Typical scale of each output (default 1 with the same exception).
    intercept : bool, default True
        Local models ``b0 + beta^T (u - ubar)`` (True) or ``beta^T u`` (False).
    w_cutoff : float, default 1e-3
        Activation below which an RF neither learns from nor predicts a sample.
    min_data : float, optional
        An RF predicts once its ``n_data`` exceeds this (default ``2 (d_u + intercept)``).
    max_iter : int, default 1000
        Maximum EM iterations per RF in batch ``fit``.
    tol : float, default 1e-6
        EM stops when ``max |d beta| <= tol (1 + max |beta|)``.
    init_S2 : float, default 1e-3
        Each RF's moment matrix ``sum w ut ut^T`` starts at ``init_S2 I`` (normalised
        units; discounted like the data in streaming, added once in batch): a ridge
        prior that keeps the first updates of a new RF (few, nearly collinear samples)
        from producing huge slopes. The EM fixed point is then ridge regression,
        ``beta = (C + init_S2 I)^{-1} b``; 0 gives plain least squares.
    ard : bool, default False
        Automatic relevance determination of the local slopes (Bayesian backfitting
        prior ``beta_m ~ N(0, psi_z,m / alpha_m)``, alpha learned in the M-step):
        shrinks the slopes of inputs that do not explain the output, which keeps
        high-dimensional local models from over-fitting.
    metric_error : {"prequential", "hat"}, default "prequential"
        The leave-one-out error of the metric's cost in streaming (eq. D7): the RF's
        prediction error before it saw the sample (as LWPR's ``e_cv``), or ``"hat"``, the
        fitted residual inflated by its hat value (eq. D1, the rule of schema-1 files).
    max_rfs : int, default 10000
        Largest number of RFs per output. A sample that would create one more does not,
        and a ``RuntimeWarning`` says so (once per model); the usual cause is inputs on
        a scale far from ``norm_in``.
    metric_lambda : float, default 0.99
        Forgetting factor of the metric's own traces ``W_m, E_m`` (eq. D7, prequential
        mode), separate from the regression's annealed ``lambda``: the gradient then
        compares the sample's error with the RF's *recent* mean error, not with errors of
        long-outdated metrics and fits (measured in ``docs/decisions.md``).
    fit_metric_passes : int, default 0
        Batch ``fit`` only: passes of metric learning on the batch cost (D1) after the
        allocation, each one accepted-or-halved relative step per RF (see
        :meth:`_fit_metrics`); 0 keeps ``init_D`` (the movement primitive's use).
    n_projections : int, default 1
        0: the PPLS/EM local model (eq. 5). ``r`` in 1..8: partial least squares with r
        directions computed from the RF's moments (eq. PLS1, LWPR's projections), more
        added as needed by ``add_threshold``: the slopes of inputs that do not explain
        the output are not fitted to noise (20-D benchmark, defaults: nMSE 0.177 ->
        0.053 with r = 1; ``docs/decisions.md`` 5l). ``r >= d_u`` is (ridge) least
        squares, exact at every update; ``ard`` is then unused. A learner that needs
        the full-rank regression from the first samples (the inverse kinematics'
        pseudo-inverse) sets 0.
    add_threshold : float, default 0.5
        With ``n_projections > 0``, LWPR's rule: an RF takes one more projection when
        its last one brought the (prequential; batch: residual) error below
        ``add_threshold`` times that of one projection fewer, with ``n_data (1 -
        lambda) > 0.5`` since the previous addition. 0 keeps ``n_projections`` fixed.
    metric_floor : float, default 0.5
        Streaming metric step (eq. D8): the gradient of a diagonal entry ``M_rr`` is
        taken as if ``M_rr`` were at least ``metric_floor`` times the RF's largest
        ``M`` entry. With ``D = M^T M`` the gradient in ``M_rr`` vanishes as ``M_rr ->
        0`` (an RF that grew infinitely wide along input r cannot shrink back); that of
        ``D_rr`` does not. 0 is the plain gradient (the rule of files written before
        this parameter).
    refused_step_keeps_rate : bool, default True
        With ``meta``: a metric step refused by the safeguard (it would grow the RF by
        more than a tenth of max ``M``) halves its rate for that update only, the
        log-rate being kept (LWPR 1.2.6). False writes the halving into the log-rate
        (the rule of files written before this parameter), which can freeze an RF's
        metric for good (``docs/decisions.md`` 5k).

    Attributes
    ----------
    n_receptive_fields_ : int or list of int
        Number of RFs (one int for one output, a list for several).
    n_features_in_ : int
        ``d_x``.
    n_regression_inputs_ : int
        ``d_u``.
    n_outputs_ : int
    split_ : bool
        Whether the model was trained with a separate regression input ``U``.
    n_em_iter_ : int
        EM iterations the last batch ``fit`` needed (largest over RFs).
    norm_in_, norm_u_, norm_out_ : ndarray
        The normalisation scales in use (given, or estimated at the first training call).
    """

    def __init__(
        self,
        init_D: float | np.ndarray = 25.0,
        init_alpha: float = 250.0,
        w_gen: float = 0.1,
        w_prune: float = 1.0,
        init_lambda: float = 0.999,
        final_lambda: float = 0.99999,
        tau_lambda: float = 0.9999,
        diag_only: bool = True,
        update_D: bool = True,
        meta: bool = True,
        meta_rate: float = 250.0,
        penalty: float = 1e-6,
        norm_in: float | np.ndarray | None = None,
        norm_u: float | np.ndarray | None = None,
        norm_out: float | np.ndarray | None = None,
        intercept: bool = True,
        w_cutoff: float = 1e-3,
        min_data: float | None = None,
        max_iter: int = 1000,
        tol: float = 1e-6,
        init_S2: float = 1e-3,
        ard: bool = False,
        metric_error: str = "prequential",
        max_rfs: int = 10_000,
        metric_lambda: float = 0.99,
        fit_metric_passes: int = 0,
        n_projections: int = 1,
        add_threshold: float = 0.5,
        metric_floor: float = 0.5,
        refused_step_keeps_rate: bool = True,
    ) -> None:
        self.init_D = init_D
        self.init_alpha = init_alpha
        self.w_gen = w_gen
        self.w_prune = w_prune
        self.init_lambda = init_lambda
        self.final_lambda = final_lambda
        self.tau_lambda = tau_lambda
        self.diag_only = diag_only
        self.update_D = update_D
        self.meta = meta
        self.meta_rate = meta_rate
        self.penalty = penalty
        self.norm_in = norm_in
        self.norm_u = norm_u
        self.norm_out = norm_out
        self.intercept = intercept
        self.w_cutoff = w_cutoff
        self.min_data = min_data
        self.max_iter = max_iter
        self.tol = tol
        self.init_S2 = init_S2
        self.ard = ard
        self.metric_error = metric_error
        self.max_rfs = max_rfs
        self.metric_lambda = metric_lambda
        self.fit_metric_passes = fit_metric_passes
        self.n_projections = n_projections
        self.add_threshold = add_threshold
        self.metric_floor = metric_floor
        self.refused_step_keeps_rate = refused_step_keeps_rate

    # ------------------------------------------------------------------ parameters
    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """Constructor parameters (scikit-learn convention)."""
        return {name: getattr(self, name) for name in _PARAM_NAMES}

    def set_params(self, **params: Any) -> LWPPR:
        """Set constructor parameters; takes effect at the next ``fit``."""
        for name, value in params.items():
            if name not in _PARAM_NAMES:
                raise ValueError(f"{name}: not a parameter of LWPPR")
            setattr(self, name, value)
        return self

    def __repr__(self) -> str:
        default = LWPPR()
        diff = []
        for name in _PARAM_NAMES:
            v = getattr(self, name)
            dv = getattr(default, name)
            same = (v is None and dv is None) or (
                v is not None and dv is not None and np.array_equal(np.asarray(v), np.asarray(dv))
            )
            if not same:
                diff.append(f"{name}={v!r}")
        return f"LWPPR({', '.join(diff)})"

    @property
    def is_fitted(self) -> bool:
        """Whether the model has seen data."""
        return hasattr(self, "_sets")

    # ------------------------------------------------------------------ setup
    def _init_model(
        self,
        dx: int,
        du: int,
        n_out: int,
        split: bool,
        data: tuple[np.ndarray, np.ndarray | None, np.ndarray] | None = None,
    ) -> None:
        """Validate the parameters and allocate empty RF sets.

        ``data = (X, U, y)`` of the first training call sets the default scales
        (:meth:`_auto_scale`); without it (loading a file) they are 1.
        """
        if self.metric_error not in METRIC_ERRORS:
            raise ValueError(
                f"metric_error: expected one of {METRIC_ERRORS}, got {self.metric_error!r}"
            )
        if not isinstance(self.max_rfs, (int, np.integer)) or int(self.max_rfs) < 1:
            raise ValueError(f"max_rfs: must be an integer >= 1, got {self.max_rfs!r}")
        for name in ("init_alpha", "meta_rate"):
            _check_positive(name, getattr(self, name))
        _check_positive("penalty", self.penalty, allow_zero=True)
        for name in ("w_gen", "w_prune", "w_cutoff"):
            v = float(getattr(self, name))
            if not (0.0 <= v <= 1.0):
                raise ValueError(f"{name}: must be in [0, 1], got {getattr(self, name)!r}")
        if not float(self.w_cutoff) < float(self.w_gen):
            raise ValueError(
                f"w_cutoff: must be below w_gen={self.w_gen!r}, got {self.w_cutoff!r}"
            )
        for name in ("init_lambda", "final_lambda", "tau_lambda"):
            v = float(getattr(self, name))
            if not (0.0 < v <= 1.0):
                raise ValueError(f"{name}: must be in (0, 1], got {getattr(self, name)!r}")
        if int(self.max_iter) < 1:
            raise ValueError(f"max_iter: must be >= 1, got {self.max_iter!r}")
        _check_positive("tol", self.tol, allow_zero=True)
        M0 = self._metric_factor(dx)
        X0, U0, y0 = data if data is not None else (None, None, None)
        norm_in = self._norm("norm_in", self.norm_in, dx, _auto_scale(X0, dx))
        norm_u_default = _auto_scale(U0, du) if split else norm_in.copy()
        norm_u = self._norm("norm_u", self.norm_u, du, norm_u_default)
        y2 = None if y0 is None else (y0.reshape(-1, 1) if y0.ndim == 1 else y0)
        norm_out = self._norm("norm_out", self.norm_out, n_out, _auto_scale(y2, n_out))
        min_data = (
            2.0 * (du + bool(self.intercept)) if self.min_data is None else float(self.min_data)
        )
        if not np.isfinite(min_data) or min_data < 0:
            raise ValueError(f"min_data: must be a non-negative number, got {self.min_data!r}")
        P = np.zeros(kr.NP)
        P[kr.P_W_GEN] = self.w_gen
        P[kr.P_W_PRUNE] = self.w_prune
        P[kr.P_PRUNE] = float(float(self.w_prune) < 1.0)
        P[kr.P_W_CUTOFF] = self.w_cutoff
        P[kr.P_INIT_LAMBDA] = self.init_lambda
        P[kr.P_FINAL_LAMBDA] = self.final_lambda
        P[kr.P_TAU_LAMBDA] = self.tau_lambda
        P[kr.P_DIAG_ONLY] = float(bool(self.diag_only))
        P[kr.P_UPDATE_D] = float(bool(self.update_D))
        P[kr.P_META] = float(bool(self.meta))
        P[kr.P_META_RATE] = self.meta_rate
        P[kr.P_PENALTY] = self.penalty
        P[kr.P_INTERCEPT] = float(bool(self.intercept))
        P[kr.P_INIT_PSI_Y] = _INIT_PSI_Y
        P[kr.P_INIT_PSI_Z] = _INIT_PSI_Z
        P[kr.P_INIT_ALPHA] = self.init_alpha
        P[kr.P_MIN_DATA] = min_data
        P[kr.P_MAX_STEP] = _MAX_STEP
        P[kr.P_INIT_S2] = _check_positive("init_S2", self.init_S2, allow_zero=True)
        P[kr.P_ARD] = float(bool(self.ard))
        P[kr.P_PREQ] = float(self.metric_error == "prequential")
        P[kr.P_MAX_RFS] = float(int(self.max_rfs))
        if not isinstance(self.fit_metric_passes, (int, np.integer)) or self.fit_metric_passes < 0:
            raise ValueError(
                f"fit_metric_passes: must be an integer >= 0, got {self.fit_metric_passes!r}"
            )
        if not isinstance(self.n_projections, (int, np.integer)) or not (
            0 <= self.n_projections <= kr.MAX_PROJ
        ):
            raise ValueError(
                f"n_projections: must be an integer in [0, {kr.MAX_PROJ}], "
                f"got {self.n_projections!r}"
            )
        ml = float(self.metric_lambda)
        if not (0.0 < ml <= 1.0):
            raise ValueError(f"metric_lambda: must be in (0, 1], got {self.metric_lambda!r}")
        P[kr.P_METRIC_LAMBDA] = ml
        P[kr.P_NPROJ] = float(int(self.n_projections))
        P[kr.P_ADD] = _check_positive("add_threshold", self.add_threshold, allow_zero=True)
        mf = _check_positive("metric_floor", self.metric_floor, allow_zero=True)
        if mf > 1.0:
            raise ValueError(f"metric_floor: must be in [0, 1], got {self.metric_floor!r}")
        P[kr.P_METRIC_FLOOR] = mf
        P[kr.P_KEEP_RATE] = float(bool(self.refused_step_keeps_rate))
        # the metric starts learning once n_data (1 - lambda) > 0.1, as in LWPR
        lam0 = float(self.init_lambda)
        P[kr.P_N_METRIC] = min(max(0.1 / (1.0 - lam0), min_data) if lam0 < 1 else 100.0, 1e3)
        self._P = P
        self._M0 = M0
        self._set_norms(norm_in, norm_u, norm_out)
        self._sets = [_RFSet(dx, du) for _ in range(n_out)]
        self._pcache: _PredictCache | None = None
        self._n_uncached = 0
        self.n_features_in_ = dx
        self.n_regression_inputs_ = du
        self.n_outputs_ = n_out
        self.split_ = split
        self.n_em_iter_ = 0
        self._y1d = True
        self._warned_max_rfs = False

    @property
    def norm_in_(self) -> np.ndarray:
        """Kernel-input scales in use, shape (d_x,)."""
        if not hasattr(self, "_sets"):
            raise AttributeError("norm_in_: the model has seen no data")
        return self._norm_in.copy()

    @property
    def norm_u_(self) -> np.ndarray:
        """Regression-input scales in use, shape (d_u,)."""
        if not hasattr(self, "_sets"):
            raise AttributeError("norm_u_: the model has seen no data")
        return self._norm_u.copy()

    @property
    def norm_out_(self) -> np.ndarray:
        """Output scales in use, shape (n_out,)."""
        if not hasattr(self, "_sets"):
            raise AttributeError("norm_out_: the model has seen no data")
        return self._norm_out.copy()

    def _set_norms(self, norm_in: np.ndarray, norm_u: np.ndarray, norm_out: np.ndarray) -> None:
        self._norm_in, self._norm_u, self._norm_out = norm_in, norm_u, norm_out
        self._unit_norms = bool(
            np.all(norm_in == 1.0) and np.all(norm_u == 1.0) and np.all(norm_out == 1.0)
        )

    def _warn_blocked(self, blocked: float) -> None:
        if blocked > 0 and not self._warned_max_rfs:
            self._warned_max_rfs = True
            warnings.warn(
                f"max_rfs: the model reached max_rfs={int(self.max_rfs)} receptive fields "
                f"and did not create more for {int(blocked)} sample(s); if the inputs are on "
                f"a scale far from norm_in={self._norm_in.tolist()!r}, set norm_in",
                RuntimeWarning,
                stacklevel=3,
            )

    def _metric_factor(self, dx: int) -> np.ndarray:
        """``M0`` with ``M0^T M0 = init_D`` (Cholesky, upper triangular)."""
        D = np.asarray(self.init_D, dtype=float)
        if D.ndim == 0:
            D = float(D) * np.eye(dx)
        elif D.ndim == 1 and D.shape == (dx,):
            D = np.diag(D)
        elif D.shape != (dx, dx):
            raise ValueError(
                f"init_D: expected a scalar, shape ({dx},) or ({dx}, {dx}), got shape {D.shape}"
            )
        if not np.all(np.isfinite(D)) or not np.allclose(D, D.T):
            raise ValueError(f"init_D: must be finite and symmetric, got {self.init_D!r}")
        if self.diag_only and np.any(D != np.diag(np.diag(D))):
            raise ValueError("init_D: must be diagonal when diag_only=True")
        try:
            L = np.linalg.cholesky(D)
        except np.linalg.LinAlgError:
            raise ValueError(f"init_D: must be positive definite, got {self.init_D!r}") from None
        return np.ascontiguousarray(L.T)

    @staticmethod
    def _norm(name: str, value: Any, n: int, default: np.ndarray) -> np.ndarray:
        if value is None:
            return default
        a = np.asarray(value, dtype=float)
        if a.ndim == 0:
            a = np.full(n, float(a))
        if a.shape != (n,) or not np.all(np.isfinite(a)) or np.any(a <= 0):
            raise ValueError(f"{name}: expected {n} positive finite scale(s), got {value!r}")
        return a.copy()

    # ------------------------------------------------------------------ input checks
    def _check_xy(
        self, X: Any, y: Any, U: Any, *, first: bool
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Validate the shapes of (X, y, U) (finiteness is checked after scaling)."""
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[0] < 1 or X.shape[1] < 1:
            raise ValueError(f"X: expected shape (n_samples, n_features), got shape {X.shape}")
        n = X.shape[0]
        y = np.asarray(y, dtype=np.float64)
        if y.ndim not in (1, 2) or y.shape[0] != n or (y.ndim == 2 and y.shape[1] < 1):
            raise ValueError(f"y: expected shape ({n},) or ({n}, n_outputs), got shape {y.shape}")
        if U is not None:
            U = np.asarray(U, dtype=np.float64)
            if U.ndim != 2 or U.shape[0] != n or U.shape[1] < 1:
                raise ValueError(
                    f"U: expected shape ({n}, n_regression_inputs), got shape {U.shape}"
                )
        if not first:
            if X.shape[1] != self.n_features_in_:
                raise ValueError(
                    f"X: has {X.shape[1]} features, the model was trained with "
                    f"{self.n_features_in_}"
                )
            nout = 1 if y.ndim == 1 else y.shape[1]
            if nout != self.n_outputs_:
                raise ValueError(
                    f"y: has {nout} output(s), the model was trained with {self.n_outputs_}"
                )
            self._check_u(U, X)
        return X, y, U

    @staticmethod
    def _check_finite(
        Xn: np.ndarray, Un: np.ndarray, Yt: np.ndarray, X: np.ndarray, y: Any, U: Any
    ) -> None:
        """One cheap pass over the scaled arrays; the message is built only on failure."""
        if kr.all_finite(Xn, Un, Yt):
            return
        _raise_if_nonfinite(X, y, U)
        raise ValueError("X: values overflow after scaling by norm_in/norm_u/norm_out")

    def _check_u(self, U: np.ndarray | None, X: np.ndarray) -> None:
        if self.split_ and U is None:
            raise ValueError("U: the model is in split mode (trained with U); U is required")
        if not self.split_ and U is not None:
            raise ValueError("U: the model was trained without U (standard mode); pass U=None")
        if U is not None and U.shape[1] != self.n_regression_inputs_:
            raise ValueError(
                f"U: has {U.shape[1]} columns, the model was trained with "
                f"{self.n_regression_inputs_}"
            )

    def _scaled(
        self, X: np.ndarray, U: np.ndarray | None, y: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        if self._unit_norms:
            Xn = np.ascontiguousarray(X)
            Un = Xn if U is None else np.ascontiguousarray(U)
            Yt = None
            if y is not None:
                Yt = y.reshape(1, -1) if y.ndim == 1 else np.ascontiguousarray(y.T)
            return Xn, Un, Yt
        Xn = np.ascontiguousarray(X / self._norm_in)
        Un = np.ascontiguousarray((X if U is None else U) / self._norm_u)
        Yt = None
        if y is not None:
            Y2 = y.reshape(-1, 1) if y.ndim == 1 else y
            Yt = np.ascontiguousarray((Y2 / self._norm_out).T)
        return Xn, Un, Yt

    # ------------------------------------------------------------------ training
    def fit(self, X: Any, y: Any, U: Any = None) -> LWPPR:
        """Batch training on a whole data set (discards any previous state).

        RFs are allocated in one pass over the rows (paper 2.4 rule, metric ``init_D``),
        then each RF's PPLS is run to convergence on its weighted moments (eq. B1).

        Parameters
        ----------
        X : array_like, shape (n, d_x)
            Kernel inputs.
        y : array_like, shape (n,) or (n, n_out)
            Targets.
        U : array_like, shape (n, d_u), optional
            Regression inputs (split mode); ``None`` means ``U = X``.

        Returns
        -------
        LWPPR
            ``self``.
        """
        X, y, U = self._check_xy(X, y, U, first=True)
        _raise_if_nonfinite(X, y, U)
        n, dx = X.shape
        du = dx if U is None else U.shape[1]
        n_out = 1 if y.ndim == 1 else y.shape[1]
        self._init_model(dx, du, n_out, U is not None, (X, U, y))
        self._y1d = y.ndim == 1
        Xn, Un, Yt = self._scaled(X, U, y)
        self._check_finite(Xn, Un, Yt, X, y, U)
        P, M0 = self._P, self._M0
        for o, rs in enumerate(self._sets):
            Y = Yt[o]
            rs.reserve(min(n, int(self.max_rfs)))
            blocked = np.zeros(1)
            rs.K = kr.allocate_batch(Xn, Un, Y, 0, rs.C, rs.MM, rs.V, rs.S, rs.CC, P, M0, blocked)
            self._warn_blocked(blocked[0])
            if self.update_D and int(self.fit_metric_passes) > 0:
                self._fit_metrics(Xn, Un, Y, rs, int(self.fit_metric_passes))
            K = rs.K
            Wsum = np.zeros(K)
            Usum = np.zeros((K, du))
            Ysum = np.zeros(K)
            Cuu = np.zeros((K, du, du))
            Cuy = np.zeros((K, du))
            Cyy = np.zeros(K)
            Nd = np.zeros(K)
            Wmat = np.empty((K, n)) if K * n <= 20_000_000 else np.empty((0, 0))
            kr.batch_moments(
                Xn, Un, Y, K, rs.C, rs.MM, P, Wsum, Usum, Ysum, Cuu, Cuy, Cyy, Nd, Wmat
            )
            it = kr.em_moments(
                K,
                rs.V,
                rs.S,
                rs.CC,
                P,
                Wsum,
                Usum,
                Ysum,
                Cuu,
                Cuy,
                Cyy,
                Nd,
                int(self.max_iter),
                float(self.tol),
            )
            self.n_em_iter_ = max(self.n_em_iter_, int(it))
            kr.loo_traces(Xn, Un, Y, K, rs.C, rs.MM, rs.V, rs.S, P, Wmat)
            rs.S[:K, kr.S_LAM] = float(self.final_lambda)
        return self

    def _fit_metrics(
        self, Xn: np.ndarray, Un: np.ndarray, Y: np.ndarray, rs: _RFSet, passes: int
    ) -> None:
        """Batch metric learning (eq. 7): ``passes`` accepted-or-halved steps per RF.

        Each RF's local model is refitted by weighted (ridge ``init_S2``) least squares,
        the EM fixed point, at every trial metric; the step on ``M`` is relative,
        ``M_rl <- M_rl - eta J^-1 dJ/dM_rl M_rr M_ll`` clipped to a tenth of the entry's
        scale (``log M`` steps on the diagonal, scale-free in inputs and outputs), taken if
        it lowers J (D1, :func:`metric_cost_and_gradient`) and ``eta`` grows by 1.5, else
        refused and ``eta`` halves. After each pass rows that no RF covers above
        ``w_gen`` get new RFs (paper 2.4), which join the following passes.
        """
        P = self._P
        dx = Xn.shape[1]
        gam = float(self.penalty) / dx
        diag = bool(self.diag_only)
        qcut = -2.0 * np.log(max(float(self.w_cutoff), 1e-300))
        min_n = float(P[kr.P_MIN_DATA]) + 1.0
        s2 = float(self.init_S2)
        du = Un.shape[1]
        mask = np.eye(dx) if diag else np.triu(np.ones((dx, dx)))

        def cost(M: np.ndarray, c: np.ndarray) -> tuple[float, np.ndarray]:
            a = (Xn - c) @ M.T
            q = np.einsum("ij,ij->i", a, a)
            sel = q < qcut
            if sel.sum() < min_n:
                return np.inf, np.zeros_like(M)
            Xs, Us, ys = Xn[sel], Un[sel], Y[sel]
            w = np.exp(-0.5 * q[sel])
            W = w.sum()
            if self.intercept:
                um = w @ Us / W
                b0 = float(w @ ys / W)
                ut = Us - um
            else:
                um, b0, ut = None, 0.0, Us
            A = (ut * w[:, None]).T @ ut + s2 * np.eye(du)
            beta = np.linalg.solve(A, (ut * w[:, None]).T @ (ys - b0))
            return metric_cost_and_gradient(
                M, c, Xs, Us, ys, beta=beta, u_mean=um, b0=b0, penalty=gam, diag_only=diag
            )

        eta = np.full(rs.C.shape[0], 0.5)
        for _ in range(passes):
            for k in range(rs.K):
                M = rs.MM[k, kr.MM_M]
                c = rs.C[k, 0]
                J, G = cost(M, c)
                if not np.isfinite(J) or J <= 0:
                    continue
                dg = np.abs(np.diag(M))
                scale = np.sqrt(np.outer(dg, dg)) * mask
                rel = np.clip(eta[k] * G * np.outer(dg, dg) / J, -0.1 * scale, 0.1 * scale)
                Mn = M - rel
                Jn, _ = cost(Mn, c)
                if Jn < J:
                    rs.MM[k, kr.MM_M] = Mn
                    rs.C[k, 1] = np.diag(Mn)
                    eta[k] *= 1.5
                else:
                    eta[k] *= 0.5
            # rows no RF covers above w_gen get new RFs (metric init_D)
            K0 = rs.K
            rs.reserve(min(rs.K + Xn.shape[0], int(self.max_rfs)))
            blocked = np.zeros(1)
            rs.K = kr.allocate_batch(
                Xn, Un, Y, rs.K, rs.C, rs.MM, rs.V, rs.S, rs.CC, P, self._M0, blocked
            )
            if rs.K > K0 and eta.shape[0] < rs.C.shape[0]:
                eta = np.r_[eta, np.full(rs.C.shape[0] - eta.shape[0], 0.5)]

    def partial_fit(self, X: Any, y: Any, U: Any = None) -> LWPPR:
        """Streaming training: the paper's incremental algorithm, row by row.

        Calling it once with many rows is exactly the same as calling it once per row.

        Parameters
        ----------
        X : array_like, shape (n, d_x)
        y : array_like, shape (n,) or (n, n_out)
        U : array_like, shape (n, d_u), optional
            Regression inputs (split mode); must be given iff the model was started with
            one.

        Returns
        -------
        LWPPR
            ``self``.
        """
        first = not hasattr(self, "_sets")
        X, y, U = self._check_xy(X, y, U, first=first)
        if first:
            _raise_if_nonfinite(X, y, U)  # before any state exists
            dx = X.shape[1]
            du = dx if U is None else U.shape[1]
            self._init_model(dx, du, 1 if y.ndim == 1 else y.shape[1], U is not None, (X, U, y))
            self._y1d = y.ndim == 1
        Xn, Un, Yt = self._scaled(X, U, y)
        self._check_finite(Xn, Un, Yt, X, y, U)
        P, M0 = self._P, self._M0
        n = Xn.shape[0]
        self._pcache = None  # the RFs change: the prediction's compact copy is stale
        self._n_uncached = 0
        blocked = np.zeros(1)
        for o, rs in enumerate(self._sets):
            Y = Yt[o]
            i = 0
            while True:
                i, rs.K = kr.partial_fit_rows(
                    Xn, Un, Y, i, rs.K, rs.C, rs.MM, rs.V, rs.S, rs.CC, P, M0, blocked
                )
                if i >= n:
                    break
                rs.reserve(rs.K + 1)
        if blocked[0] > 0:
            self._warn_blocked(blocked[0])
        return self

    # ------------------------------------------------------------------ prediction
    def predict(
        self, X: Any, U: Any = None, return_std: bool = False
    ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """Predict (eq. 8), optionally with the predictive standard deviation (eq. P1).

        Parameters
        ----------
        X : array_like, shape (n, d_x)
        U : array_like, shape (n, d_u), optional
            Required in split mode.
        return_std : bool, default False

        Returns
        -------
        y : ndarray, shape (n,) or (n, n_out)
            Shape follows the training targets. 0 where no RF is active.
        std : ndarray, same shape, only if ``return_std``
            ``inf`` where no RF is active.
        """
        if not hasattr(self, "_sets"):
            raise ValueError("X: cannot predict, the model has seen no data (call fit first)")
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != self.n_features_in_:
            raise ValueError(
                f"X: expected shape (n_samples, {self.n_features_in_}), got shape {X.shape}"
            )
        if U is not None:
            U = np.asarray(U, dtype=np.float64)
            if U.ndim != 2 or U.shape[0] != X.shape[0]:
                raise ValueError(
                    f"U: expected shape ({X.shape[0]}, {self.n_regression_inputs_}), "
                    f"got shape {U.shape}"
                )
        self._check_u(U, X)
        X = np.ascontiguousarray(X)
        U = X if U is None else np.ascontiguousarray(U)
        want_std = bool(return_std)
        n = X.shape[0]
        out = np.empty((n, self.n_outputs_))
        std = np.empty((n, self.n_outputs_) if want_std else (0, 0))
        cache = self._pcache
        if cache is None and self._n_uncached == 0:
            # first prediction since the model changed (on-line use alternates updates
            # and predictions): straight from the RF arrays, no compact copy
            self._n_uncached = 1
            ok = True
            for o, rs in enumerate(self._sets):
                ok = ok and kr.predict_direct(
                    X,
                    U,
                    self._norm_in,
                    self._norm_u,
                    o,
                    float(self._norm_out[o]),
                    rs.K,
                    rs.C,
                    rs.MM,
                    rs.V,
                    rs.S,
                    self._P,
                    out,
                    std,
                    want_std,
                )
        else:
            if cache is None:
                cache = self._pcache = self._prediction_cache()
            ok = kr.predict_compact(
                X,
                U,
                self._norm_in,
                self._norm_u,
                self._norm_out,
                cache.offs,
                cache.lead,
                cache.KX,
                cache.MT,
                cache.KU,
                cache.KS,
                self._P,
                out,
                std,
                want_std,
            )
        if not ok:
            for name, a in (("X", X), ("U", U)):
                if not np.isfinite(a).all():
                    bad = tuple(np.argwhere(~np.isfinite(a))[0].tolist())
                    raise ValueError(f"{name}: non-finite value {a[bad]!r} at index {bad}")
            raise ValueError("X: non-finite value")  # not reached: the kernels check X, U
        if self._y1d:
            return (out[:, 0], std[:, 0]) if want_std else out[:, 0]
        return (out, std) if want_std else out

    def _prediction_cache(self) -> _PredictCache:
        """The compact copy of the trusted RFs that :meth:`predict` evaluates."""
        return _PredictCache(self._sets, self._P, self.n_features_in_, self.n_regression_inputs_)

    # ------------------------------------------------------------------ inspection
    @property
    def n_receptive_fields_(self) -> int | list[int]:
        """Number of RFs: an int for one output, a list for several."""
        if not hasattr(self, "_sets"):
            raise AttributeError("n_receptive_fields_: the model has seen no data")
        ks = [rs.K for rs in self._sets]
        return ks[0] if len(ks) == 1 else ks

    def local_models(self, output: int = 0) -> LocalModels:
        """The trusted RFs of one output in raw units (see :class:`LocalModels`).

        Parameters
        ----------
        output : int, default 0

        Returns
        -------
        LocalModels
        """
        if not hasattr(self, "_sets"):
            raise ValueError("output: the model has seen no data")
        if not (isinstance(output, (int, np.integer)) and 0 <= output < self.n_outputs_):
            raise ValueError(
                f"output: expected an integer in [0, {self.n_outputs_}), got {output!r}"
            )
        rs = self._sets[output]
        K = rs.K
        keep = np.flatnonzero(rs.S[:K, kr.S_NDATA] > self._P[kr.P_MIN_DATA])
        ni, nu, no = self._norm_in, self._norm_u, self._norm_out[output]
        M = rs.MM[keep, kr.MM_M]
        Dn = np.einsum("kri,krj->kij", M, M)
        D = Dn / ni[None, :, None] / ni[None, None, :]
        beta = rs.V[keep, kr.V_BETA] * no / nu[None, :]
        if self.intercept:
            b0 = rs.S[keep, kr.S_B0] * no
            um = rs.V[keep, kr.V_UMEAN] * nu[None, :]
        else:
            b0 = np.zeros(len(keep))
            um = np.zeros((len(keep), self.n_regression_inputs_))
        return LocalModels(
            centers=rs.C[keep, 0] * ni[None, :],
            D=D,
            beta=beta,
            b0=b0,
            u_mean=um,
            n_data=rs.S[keep, kr.S_NDATA].copy(),
            w_cutoff=float(self.w_cutoff),
        )

    # ------------------------------------------------------------------ files
    def write_group(self, group: h5py.Group) -> None:
        """Write the whole model (parameters and training state) into an HDF5 group.

        Parameters are attributes (arrays: datasets under ``params/``), the state of each
        output is group ``output_<o>`` with datasets ``C, MM, V, S, CC`` (first K rows), so a
        loaded model predicts and keeps training exactly as this one.

        Parameters
        ----------
        group : h5py.Group
            An empty group (or file root) open for writing.
        """
        pg = group.create_group("params")
        for name in _PARAM_NAMES:
            v = getattr(self, name)
            if v is None:
                pg.attrs[name + "_is_none"] = True
            elif name in _ARRAY_PARAMS:
                pg.create_dataset(name, data=np.asarray(v, dtype=float))
            elif name in _BOOL_PARAMS:
                pg.attrs[name] = bool(v)
            elif name in _INT_PARAMS:
                pg.attrs[name] = np.int64(v)
            elif name in _STR_PARAMS:
                pg.attrs[name] = str(v)
            else:
                pg.attrs[name] = float(v)
        group.attrs["fitted"] = hasattr(self, "_sets")
        if not hasattr(self, "_sets"):
            return
        group.attrs["n_features_in"] = np.int64(self.n_features_in_)
        group.attrs["n_regression_inputs"] = np.int64(self.n_regression_inputs_)
        group.attrs["n_outputs"] = np.int64(self.n_outputs_)
        group.attrs["split"] = bool(self.split_)
        group.attrs["y1d"] = bool(self._y1d)
        group.attrs["n_em_iter"] = np.int64(self.n_em_iter_)
        group.create_dataset("state_norm_in", data=self._norm_in)
        group.create_dataset("state_norm_u", data=self._norm_u)
        group.create_dataset("state_norm_out", data=self._norm_out)
        for o, rs in enumerate(self._sets):
            g = group.create_group(f"output_{o}")
            g.attrs["K"] = np.int64(rs.K)
            for name in _RFSet.ARRAYS:
                g.create_dataset(name, data=getattr(rs, name)[: rs.K])

    @classmethod
    def read_group(cls, group: h5py.Group) -> LWPPR:
        """Rebuild a model written by :meth:`write_group`.

        Raises
        ------
        FileFormatError
            Naming the file, the field and the value.
        """
        label = _h5.file_label(group)
        pg = _h5.require_group(group, "params")
        params: dict[str, Any] = {}
        for name in _PARAM_NAMES:
            if name in _SCHEMA1_VALUES and name not in pg.attrs:
                params[name] = _SCHEMA1_VALUES[name]  # a schema-1 file
            elif name + "_is_none" in pg.attrs:
                params[name] = None
            elif name in _ARRAY_PARAMS:
                a = _h5.read_array(pg, name)
                params[name] = float(a) if a.ndim == 0 else a
            elif name in _BOOL_PARAMS:
                params[name] = _h5.read_scalar(pg, name, bool)
            elif name in _INT_PARAMS:
                params[name] = _h5.read_scalar(pg, name, int)
            elif name in _STR_PARAMS:
                params[name] = _h5.read_scalar(pg, name, str)
            else:
                params[name] = _h5.read_scalar(pg, name, float)
        model = cls(**params)
        if not _h5.read_scalar(group, "fitted", bool):
            return model
        dx = _h5.read_scalar(group, "n_features_in", int)
        du = _h5.read_scalar(group, "n_regression_inputs", int)
        n_out = _h5.read_scalar(group, "n_outputs", int)
        if dx < 1 or du < 1 or n_out < 1:
            raise _h5.FileFormatError(
                f"{label}: {group.name} has dimensions d_x={dx}, d_u={du}, n_out={n_out}"
            )
        try:
            model._init_model(dx, du, n_out, _h5.read_scalar(group, "split", bool))
        except ValueError as exc:
            raise _h5.FileFormatError(f"{label}: {group.name}/params: {exc}") from None
        model._y1d = _h5.read_scalar(group, "y1d", bool)
        model.n_em_iter_ = _h5.read_scalar(group, "n_em_iter", int)
        if "metric_error" in pg.attrs:  # schema 2 (schema-1 models used the given norms)
            norms = []
            for name, n in (
                ("state_norm_in", dx),
                ("state_norm_u", du),
                ("state_norm_out", n_out),
            ):
                a = _h5.read_array(group, name, shape=(n,))
                if not (np.all(np.isfinite(a)) and np.all(a > 0)):
                    raise _h5.FileFormatError(
                        f"{label}: {group.name}/{name} must be positive and finite, got {a!r}"
                    )
                norms.append(np.asarray(a, dtype=float))
            model._set_norms(*norms)
        for o, rs in enumerate(model._sets):
            g = _h5.require_group(group, f"output_{o}")
            K = _h5.read_scalar(g, "K", int)
            if K < 0:
                raise _h5.FileFormatError(f"{label}: attribute {g.name}@K is {K}, expected >= 0")
            C = _h5.read_array(g, "C", shape=(K, 2, dx))
            MM = _h5.read_array(g, "MM", shape=(K, 4, dx, dx))
            V = _h5.read_array(g, "V")
            if V.shape == (K, kr.NV_SCHEMA1, du):  # schema 1: no V_BLO
                V = np.concatenate([V, np.zeros((K, kr.NV - kr.NV_SCHEMA1, du))], axis=1)
            elif V.shape != (K, kr.NV, du):
                raise _h5.FileFormatError(
                    f"{label}: dataset {g.name}/V has shape {V.shape}, expected "
                    f"({K}, {kr.NV}, {du})"
                )
            S = _h5.read_array(g, "S")
            if S.shape == (K, kr.NS_SCHEMA1):  # schema 1: no metric traces (hat rule)
                S = np.concatenate([S, np.zeros((K, kr.NS - kr.NS_SCHEMA1))], axis=1)
            elif S.shape != (K, kr.NS):
                raise _h5.FileFormatError(
                    f"{label}: dataset {g.name}/S has shape {S.shape}, expected ({K}, {kr.NS})"
                )
            CC = _h5.read_array(g, "CC", shape=(K, du, du))
            rs.reserve(max(K, 1))
            rs.C[:K], rs.MM[:K], rs.V[:K], rs.S[:K], rs.CC[:K] = C, MM, V, S, CC
            rs.K = K
        model._pcache = None
        model._n_uncached = 0
        return model

    def save(self, path: str | os.PathLike[str]) -> None:
        """Save to an HDF5 file of kind ``lwppr`` (written atomically).

        Parameters
        ----------
        path : str or os.PathLike
        """
        with _h5.atomic_write(path, "lwppr", LWPPR_SCHEMA_VERSION) as f:
            self.write_group(f)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> LWPPR:
        """Load a model saved by :meth:`save`.

        Raises
        ------
        FileFormatError
            If the file is missing, of another kind, or inconsistent.
        """
        with _h5.open_for_reading(path, "lwppr", (1, LWPPR_SCHEMA_VERSION)) as f:
            return cls.read_group(f)


# ---------------------------------------------------------------------- pure functions
def _auto_scale(A: np.ndarray | None, n: int) -> np.ndarray:
    """Default normalisation of the n columns of ``A`` (rows, n) (or ones if ``A`` is None).

    A column's scale is its standard deviation (its largest magnitude rounded up to a
    power of ten when ``A`` has one row or the column is constant); a scale above
    ``_AUTO_NORM_RANGE`` replaces the default 1, and so does one below it when every
    column's scale is below it (inputs around 1e8 made one RF per sample, inputs around
    1e-8 one RF in all; a held column beside ordinary ones keeps 1).
    """
    out = np.ones(n)
    if A is None:
        return out
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[1] != n or A.shape[0] < 1 or not np.all(np.isfinite(A)):
        return out
    sd = A.std(axis=0) if A.shape[0] > 1 else np.zeros(n)
    mag = np.abs(A).max(axis=0)
    # one row (streaming): its magnitude rounded up to a power of ten, which does not
    # depend on where in its range the first sample fell
    with np.errstate(divide="ignore"):
        mag = np.where(mag > 0, 10.0 ** np.ceil(np.log10(np.where(mag > 0, mag, 1.0))), 0.0)
    sc = np.where(sd > 0, sd, mag)
    lo, hi = _AUTO_NORM_RANGE
    # A large scale is evidence of the column's units on its own. A tiny one is not when
    # other columns are of ordinary size: a joint held still (a velocity of 1e-17 in the
    # first row) would get a scale of 1e-17 and every later sample a receptive field of
    # its own. Tiny scales are taken only when the whole input lives at that size.
    far = (sc > hi) | ((sc > 0) & (sc < lo) & (sc.max() < lo))
    out[far] = sc[far]
    return out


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
    :func:`dmp_lwppr.lwppr._kernels.update_rf` follows.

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
