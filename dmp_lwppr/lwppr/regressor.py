r"""LWPPR: locally weighted probabilistic projection regression (paper section 2).

:class:`LWPPR` is an incremental regressor made of K receptive fields (RFs), each a local
linear model fitted by probabilistic partial least squares (PPLS, EM) or partial least
squares (PLS) inside a Gaussian region of validity whose metric is learned by gradient
descent on a leave-one-out (LOO) cost. ``docs/formulation.md`` section 1 is the binding
specification; equation numbers are the paper's (Schaal et al., section 2). ``x``
(d_x,) is the kernel input, ``u`` (d_u,) the regression input (split mode; in standard
mode ``u = x``); all computations run in normalised units ``x / norm_in``, ``u /
norm_u``, ``y / norm_out`` (:mod:`~dmp_lwppr.lwppr._params` gives the default scales).

Activation (eq. 1)
    ``w_k = exp(-0.5 (x - c_k)^T D_k (x - c_k))``, ``D_k = M_k^T M_k``, ``M_k`` upper
    triangular (diagonal when ``diag_only``).

Local model (eq. 2)
    ``intercept=True``:  ``yhat_k(u) = b0_k + beta_k^T (u - ubar_k)`` with ``ubar_k``,
    ``b0_k`` the weighted means of ``u`` and ``y``; ``intercept=False``: ``yhat_k(u) =
    beta_k^T u`` (split mode of the movement system).

Local fit (eqs. 3-6)
    PPLS with hidden ``z_m ~ N(beta_m u_m, psi_z,m)``, ``y ~ N(1^T z, psi_y)``, by EM
    (eq. 5 with the corrected E-step; its fixed point is weighted ridge least squares),
    run on the RF's weighted moments (eq. B1), streaming with discounted moments (paper
    2.3) or to convergence in batch; or PLS with r directions, ``beta = Q^T (Q C Q^T)^-1
    Q b`` (eq. PLS1); optional relevance determination (eq. A1). Formulas in
    :mod:`~dmp_lwppr.lwppr._kernels_local`.

Distance metric (eq. 7)
    ``J(M) = (1/W) sum_i w_i e_i^2 / (1 - w_i h_i)^2 + gamma sum_ij D_ij^2`` (eq. D1),
    ``gamma = penalty / d_x``; streaming steps on one sample's term of its gradient
    (eq. D6; by default with the prequential error of eq. D7 and the floor of eq. D8),
    batch passes on J itself: :mod:`~dmp_lwppr.lwppr._metric`.

Allocation and pruning (paper 2.4)
    A sample that activates no RF above ``w_gen`` creates one at ``x``; of two RFs both
    above ``w_prune`` the less trained is removed; at most ``max_rfs`` RFs per output.

Prediction (eq. 8)
    ``yhat = sum_k w_k yhat_k / sum_k w_k`` over the trusted RFs (``n_data > min_data``)
    with ``w_k > w_cutoff``; the predictive variance is eq. P1
    (:mod:`~dmp_lwppr.lwppr._kernels_predict`).
"""

from __future__ import annotations

import os
import warnings
from typing import Any

import h5py
import numpy as np

from dmp_lwppr.lwppr import _inputs, _io, _params
from dmp_lwppr.lwppr import _kernels as kr
from dmp_lwppr.lwppr._io import LWPPR_SCHEMA_VERSION
from dmp_lwppr.lwppr._metric import fit_metrics, metric_cost_and_gradient
from dmp_lwppr.lwppr._model import LocalModels, PredictCache, RFSet, local_models, predict_sets
from dmp_lwppr.lwppr._params import METRIC_ERRORS
from dmp_lwppr.recording import _h5

__all__ = [
    "LWPPR",
    "LWPPR_SCHEMA_VERSION",
    "METRIC_ERRORS",
    "LocalModels",
    "metric_cost_and_gradient",
]

#: The names of the 0.1 module, kept importable from here.
_RFSet = RFSet
_PredictCache = PredictCache
_PARAM_NAMES = _params.PARAM_NAMES
_auto_scale = _params.auto_scale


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
        :func:`~dmp_lwppr.lwppr._metric.fit_metrics`); 0 keeps ``init_D`` (the movement primitive's use).
    n_projections : int, default 1
        0: the PPLS/EM local model (eq. 5). ``r`` in 1..8: partial least squares with r
        directions computed from the RF's moments (eq. PLS1, LWPR's projections), more
        added as needed by ``add_threshold``: the slopes of inputs that do not explain
        the output are not fitted to noise (``docs/decisions.md`` 5l). ``r >= d_u`` is (ridge) least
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
        return {name: getattr(self, name) for name in _params.PARAM_NAMES}

    def set_params(self, **params: Any) -> LWPPR:
        """Set constructor parameters; takes effect at the next ``fit``."""
        for name, value in params.items():
            if name not in _params.PARAM_NAMES:
                raise ValueError(f"{name}: not a parameter of LWPPR")
            setattr(self, name, value)
        return self

    def __repr__(self) -> str:
        default = LWPPR()
        diff = []
        for name in _params.PARAM_NAMES:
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

    # ------------------------------------------------------------------ state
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
        (:func:`~dmp_lwppr.lwppr._params.auto_scale`); without it (loading a file) they
        are 1.
        """
        _params.check_scalars(self)
        self._M0 = _params.metric_factor(self.init_D, dx, bool(self.diag_only))
        norms = _params.scales(self, (dx, du, n_out), split, data)
        self._P = _params.kernel_params(self, _params.min_data(self, du))
        self._set_norms(*norms)
        self._sets = [RFSet(dx, du) for _ in range(n_out)]
        self._pcache: PredictCache | None = None
        self._n_uncached = 0
        self.n_features_in_ = dx
        self.n_regression_inputs_ = du
        self.n_outputs_ = n_out
        self.split_ = split
        self.n_em_iter_ = 0
        self._y1d = True
        self._warned_max_rfs = False

    def _fitted_attr(self, name: str) -> np.ndarray:
        if not hasattr(self, "_sets"):
            raise AttributeError(f"{name}_: the model has seen no data")
        return np.array(getattr(self, "_" + name), copy=True)

    @property
    def norm_in_(self) -> np.ndarray:
        """Kernel-input scales in use, shape (d_x,)."""
        return self._fitted_attr("norm_in")

    @property
    def norm_u_(self) -> np.ndarray:
        """Regression-input scales in use, shape (d_u,)."""
        return self._fitted_attr("norm_u")

    @property
    def norm_out_(self) -> np.ndarray:
        """Output scales in use, shape (n_out,)."""
        return self._fitted_attr("norm_out")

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
                stacklevel=4,
            )

    def _scaled(
        self, X: np.ndarray, U: np.ndarray | None, y: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        norms = None if self._unit_norms else (self._norm_in, self._norm_u, self._norm_out)
        return _inputs.scaled(X, U, y, norms)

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
        X, y, U = _inputs.check_xy(self, X, y, U, first=True)
        _inputs.raise_if_nonfinite(X=X, y=y, U=U)
        dx = X.shape[1]
        du = dx if U is None else U.shape[1]
        self._init_model(dx, du, 1 if y.ndim == 1 else y.shape[1], U is not None, (X, U, y))
        self._y1d = y.ndim == 1
        return self._fit(*self._scaled(X, U, y))

    def _fit(self, Xn: np.ndarray, Un: np.ndarray, Yt: np.ndarray) -> LWPPR:
        """Batch training on checked, normalised data (``Yt`` (n_out, n))."""
        P, M0 = self._P, self._M0
        n, du = Un.shape
        for o, rs in enumerate(self._sets):
            Y = Yt[o]
            rs.reserve(min(n, int(self.max_rfs)))
            blocked = np.zeros(1)
            rs.K = kr.allocate_batch(Xn, Un, Y, 0, rs.C, rs.MM, rs.V, rs.S, rs.CC, P, M0, blocked)
            self._warn_blocked(blocked[0])
            if self.update_D and int(self.fit_metric_passes) > 0:
                fit_metrics(
                    (Xn, Un, Y), rs, int(self.fit_metric_passes), P=P, M0=M0,
                    penalty=float(self.penalty), init_S2=float(self.init_S2),
                    max_rfs=int(self.max_rfs),
                )  # fmt: skip
            K = rs.K
            sums = (np.zeros(K), np.zeros((K, du)), np.zeros(K), np.zeros((K, du, du)))
            sums += (np.zeros((K, du)), np.zeros(K), np.zeros(K))  # Cuy, Cyy, Nd
            Wmat = np.empty((K, n)) if K * n <= 20_000_000 else np.empty((0, 0))
            kr.batch_moments(Xn, Un, Y, K, rs.C, rs.MM, P, *sums, Wmat)
            it = kr.em_moments(K, rs.V, rs.S, rs.CC, P, *sums, int(self.max_iter), float(self.tol))
            self.n_em_iter_ = max(self.n_em_iter_, int(it))
            kr.loo_traces(Xn, Un, Y, K, rs.C, rs.MM, rs.V, rs.S, P, Wmat)
            rs.S[:K, kr.S_LAM] = float(self.final_lambda)
        return self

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
        X, y, U = _inputs.check_xy(self, X, y, U, first=first)
        if first:
            _inputs.raise_if_nonfinite(X=X, y=y, U=U)  # before any state exists
            dx = X.shape[1]
            du = dx if U is None else U.shape[1]
            self._init_model(dx, du, 1 if y.ndim == 1 else y.shape[1], U is not None, (X, U, y))
            self._y1d = y.ndim == 1
        return self._partial_fit(*self._scaled(X, U, y))

    def _partial_fit(self, Xn: np.ndarray, Un: np.ndarray, Yt: np.ndarray) -> LWPPR:
        """Streaming training on checked, normalised data (``Yt`` (n_out, n))."""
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
        X, U = _inputs.check_query(self, X, U)
        out, std = self._predict(X, U, bool(return_std))
        if self._y1d:
            return (out[:, 0], std[:, 0]) if return_std else out[:, 0]
        return (out, std) if return_std else out

    def _predict(self, X: np.ndarray, U: np.ndarray, want_std: bool) -> tuple[np.ndarray, ...]:
        """``(y (n, n_out), std (n, n_out) or (0, 0))`` for checked raw inputs."""
        cache = self._pcache
        if cache is None and self._n_uncached == 0:
            # first prediction since the model changed (on-line use alternates updates
            # and predictions): straight from the RF arrays, no compact copy
            self._n_uncached = 1
        elif cache is None:
            cache = self._pcache = PredictCache(
                self._sets, self._P, self.n_features_in_, self.n_regression_inputs_
            )
        norms = (self._norm_in, self._norm_u, self._norm_out)
        out, std, ok = predict_sets(X, U, self._sets, cache, self._P, norms, want_std)
        if not ok:
            _inputs.raise_if_nonfinite(X=X, U=U)
            raise ValueError("X: non-finite value")  # not reached: the kernels check X, U
        return out, std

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
        norms = (self._norm_in, self._norm_u, self._norm_out[output])
        return local_models(self._sets[output], self._P, norms, bool(self.intercept))

    # ------------------------------------------------------------------ files
    def write_group(self, group: h5py.Group) -> None:
        """Write the whole model (parameters and training state) into an HDF5 group.

        Layout in :mod:`dmp_lwppr.lwppr._io`: a loaded model predicts and keeps training
        exactly as this one.

        Parameters
        ----------
        group : h5py.Group
            An empty group (or file root) open for writing.
        """
        _io.write_group(self, group)

    @classmethod
    def read_group(cls, group: h5py.Group) -> LWPPR:
        """Rebuild a model written by :meth:`write_group`.

        Raises
        ------
        FileFormatError
            Naming the file, the field and the value.
        """
        model = cls(**_io.read_params(_h5.require_group(group, "params")))
        if _h5.read_scalar(group, "fitted", bool):
            _io.read_state(model, group)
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
