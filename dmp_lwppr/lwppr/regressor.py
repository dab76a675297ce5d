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

Local fit (eqs. 3-5)
    PPLS with hidden ``z_m ~ N(beta_m u_m, psi_z,m)``, ``y ~ N(1^T z, psi_y)`` (eq. 3),
    by EM on the likelihood (eq. 4): eq. 5 with the corrected E-step, whose fixed point
    is weighted ridge least squares, run on the RF's weighted moments (eq. B1),
    discounted in streaming (paper 2.3), to convergence in batch. Or PLS with r
    directions, ``beta = Q^T (Q C Q^T)^-1 Q b`` (eq. PLS1); optional relevance
    determination (eq. A1). Formulas in :mod:`~dmp_lwppr.lwppr._kernels_local`.

Distance metric (eq. 7)
    Gradient descent ``M <- M - alpha dJ/dM`` (``D = M^T M``) on the LOO cost
    ``J(M) = (1/W) sum_i w_i e_i^2 / (1 - w_i h_i)^2 + gamma sum_ij D_ij^2`` (eq. D1),
    ``gamma = penalty / d_x``; streaming steps on one sample's term of its gradient
    (eq. D6; by default with the prequential error of eq. D7, the floor of eq. D8 and the
    cooperative term of eq. D9),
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

import warnings
from typing import Any

import numpy as np

from dmp_lwppr.lwppr import _inputs, _params
from dmp_lwppr.lwppr._estimator import EstimatorBase
from dmp_lwppr.lwppr._files import ModelFiles
from dmp_lwppr.lwppr._io import LWPPR_SCHEMA_VERSION
from dmp_lwppr.lwppr._metric import fit_metrics, metric_cost_and_gradient
from dmp_lwppr.lwppr._model import (
    LocalModels,
    PredictCache,
    RFLists,
    RFSet,
    moments_kernel,
    share_equal,
    share_moments,
    stream_one,
)
from dmp_lwppr.lwppr._params import METRIC_ERRORS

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


class LWPPR(ModelFiles, EstimatorBase):
    """Locally weighted probabilistic projection regression (scikit-learn conventions).

    Parameters are named as in the LWPR library (Klanke & Vijayakumar) where they mean
    the same, in normalised units (inputs divided by ``norm_in`` / ``norm_u``, outputs by
    ``norm_out``). The constructor only stores them; the first ``fit`` / ``partial_fit``
    checks them. Equations in the module docstring.

    Parameters
    ----------
    init_D : float or array_like, shape (d_x,) or (d_x, d_x), default 25.0
        Initial distance metric of new RFs (scalar: ``init_D * I``; vector: diagonal).
    init_alpha : float, default 250.0
        Initial learning rate of the metric (eq. D6).
    w_gen : float, default 0.08
        A sample activating no RF above ``w_gen`` creates one (paper 2.4).
    w_prune : float, default 1.0
        Two RFs both activated above ``w_prune`` by a sample: the less trained is removed
        (1.0 disables pruning).
    init_lambda, final_lambda, tau_lambda : float, default 0.99, 0.99999, 0.9999
        Forgetting factor of the running sums and its annealing (paper 2.3): ``lambda <-
        tau_lambda lambda + (1 - tau_lambda) final_lambda`` at each update of an RF, so
        a young RF remembers about ``1 / (1 - init_lambda)`` weighted samples (which
        forgets the samples it took while its metric was still moving).
    diag_only : bool, default True
        Diagonal metric ``M`` (else full upper triangular).
    update_D : bool, default True
        Learn the metric in ``partial_fit`` (batch ``fit`` keeps ``init_D``).
    meta : bool, default True
        Incremental delta-bar-delta adaptation of the metric's learning rates.
    meta_rate : float, default 100.0
        Meta learning rate.
    penalty : float, default 1e-6
        ``gamma`` of the metric cost (eq. D1): larger means smoother, larger RFs.
    norm_in : float or array_like, shape (d_x,), optional
        Typical scale of each kernel input. Default 1, unless the input's scale in the
        first training call is outside ``[1e-6, 1e6]``: then that scale
        (:func:`~dmp_lwppr.lwppr._params.auto_scale`). The scales used are :attr:`norm_in_`.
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
        Ridge prior: each RF's moment matrix ``sum w ut ut^T`` starts at ``init_S2 I``
        (discounted like the data in streaming, added once in batch), so that a young RF
        has finite slopes; the fixed point is ``beta = (C + init_S2 I)^{-1} b``.
    ard : bool, default False
        Automatic relevance determination of the PPLS slopes (eq. A1): shrinks the slopes
        of inputs that do not explain the output.
    metric_error : {"cooperative", "prequential", "hat"}, default "cooperative"
        The leave-one-out error of the metric's cost in streaming: ``"prequential"`` (eq.
        D7), the RF's prediction error before it saw the sample (as LWPR's ``e_cv``);
        ``"cooperative"`` (eq. D9), D7 plus the derivative of the squared error of the
        RFs' joint prediction (eq. 8), so that an RF does not widen over data its
        neighbours predict better; or ``"hat"``, the fitted residual inflated by its hat
        value (eq. D1, the rule of schema-1 files).
    max_rfs : int, default 10000
        Largest number of RFs per output; reaching it gives one ``RuntimeWarning``.
    metric_lambda : float, default 0.98
        Forgetting factor of the metric's own traces ``W_m, E_m`` (eq. D7), separate
        from the regression's annealed ``lambda`` (``docs/decisions.md`` 5c).
    fit_metric_passes : int, default 0
        Batch ``fit`` only: passes of metric learning on the batch cost (D1,
        :func:`~dmp_lwppr.lwppr._metric.fit_metrics`); 0 keeps ``init_D``.
    n_projections : int, default 1
        0: the PPLS/EM local model (eq. 5). ``r`` in 1..8: partial least squares with r
        directions (eq. PLS1, LWPR's projections), more added by ``add_threshold``
        (``docs/decisions.md`` 5l); ``r >= d_u`` is (ridge) least squares; ``ard`` is
        then unused. A learner that needs full-rank slopes from the first samples sets 0.
    add_threshold : float, default 0.5
        With ``n_projections > 0``, LWPR's rule: an RF takes one more projection when
        its last one brought the (prequential; batch: residual) error below
        ``add_threshold`` times that of one projection fewer, with ``n_data (1 -
        lambda) > 0.5`` since the previous addition. 0 keeps ``n_projections`` fixed.
    metric_floor : float, default 0.5
        Streaming metric step (eq. D8): the gradient of ``M_rr`` is taken as if ``M_rr``
        were at least ``metric_floor`` times the RF's largest ``M`` entry, so that an RF
        grown infinitely wide along input r can shrink back. 0 is the plain gradient
        (the rule of files written before this parameter).
    refused_step_keeps_rate : bool, default True
        With ``meta``: a metric step refused by the safeguard halves its rate for that
        update only, the log-rate being kept (LWPR 1.2.6). False writes the halving into
        the log-rate (the rule of older files; ``docs/decisions.md`` 5k).
    local_model : {"moments", "incremental_pls"}, default "moments"
        ``"moments"``: each RF keeps its discounted moments ``sum w ut ut^T`` and fits
        PPLS / PLS on them (O(d_u^2) per RF update). ``"incremental_pls"``: LWPR's
        incremental PLS, per projection O(d_u) statistics (eqs. IP1-IP4 of
        :mod:`~dmp_lwppr.lwppr._kernels_ipls`), starting with ``max(1, n_projections)``
        projections and adding by ``add_threshold`` up to ``min(d_u, 8)``; the update is
        O(R d_u) per RF for a diagonal metric (``docs/decisions.md`` LWPPR 5t). Batch
        ``fit`` is then one streaming pass over the rows in order (``fit_metric_passes``,
        ``max_iter``, ``tol`` and ``ard`` are unused).
    slope_interval : int, default 1
        Streaming PLS (``local_model="moments"``, ``n_projections > 0``): an RF's slopes
        are recomputed from its (exact, updated) moments at every ``slope_interval``-th
        update of that RF (``n_seen % slope_interval == 0``) and at every update while
        it is not yet trusted (``n_data <= min_data``); in between they are kept. 1
        recomputes them at every update (files without it); ``docs/decisions.md`` 3.1, 16c.
    metric_start : float, default 0.5
        An RF's metric learns once ``n_data (1 - init_lambda) > metric_start`` (and
        ``n_data > min_data``), i.e. once it holds that fraction of its initial memory;
        must be in (0, 1), since ``n_data`` stays below ``1 / (1 - lambda)``. LWPR's rule
        is 0.1 (files without this parameter); ``docs/decisions.md`` LWPPR 5w.
    shared_rfs : bool, default False
        Several outputs: one set of RFs (centres, metrics) for all of them, each metric
        stepped once per sample on the mean of the outputs' costs (eq. D6 with ``dJ/dw =
        mean_o dJ_o/dw``, :func:`~dmp_lwppr.lwppr._kernels_multi._update_shared_rf`);
        with ``update_D`` needs ``w_prune=1``, ``local_model="moments"``,
        ``fit_metric_passes=0``. Without ``update_D`` and pruning the RFs are shared in
        any case. False (files without it): one RF set and metric per output.
    split_ratio : float, default 0.0
        Streaming, ``local_model="moments"``: a sample covered above ``w_gen`` whose most
        activated RF errs by more than its mean and whose mean prequential error exceeds
        ``split_ratio`` times the trained RFs' mean gets a new RF at the sample with that
        RF's metric times 4 along its narrower inputs, when the RF has the data for it (eq. SP1 of
        :mod:`~dmp_lwppr.lwppr._kernels_update`, ``docs/decisions.md`` LWPPR 5x). 0: off
        (the default, and files without it; 2 is the value measured in 5x).
    pls_shrink : float, default 8.0
        ``local_model="moments"`` with ``n_projections > 0``: the first PLS direction
        ``b = sum w ut yt`` with each entry shrunk by its significance, ``b_m t_m^2 /
        (t_m^2 + pls_shrink)``, ``t_m^2 = W b_m^2 / (C_mm syy)`` (eq. PLS2 of
        :mod:`~dmp_lwppr.lwppr._kernels_local`), so that an RF with few samples per input
        does not regress on the noise of inputs unrelated to ``y``. 0: plain PLS (files
        without it); ``docs/decisions.md`` LWPPR 5za.
    fresh_rates : bool, default True
        An RF created from a neighbour's metric (the 2.4 rule copies the most activated
        RF's) starts its own metric learning: rates ``init_alpha``, meta-learning traces
        0, as an RF created from ``init_D``. False (files without it): it also copies the
        neighbour's rates and traces, so that a rate the neighbour learned down stays
        down along a lineage of copies (``docs/decisions.md`` LWPPR 5zc). Inert with
        ``local_model="incremental_pls"``, which keeps LWPR's rule (rates copied).
    alloc_ratio : float, default 1.5
        Streaming, ``local_model="moments"``, ``metric_error="cooperative"``: a sample
        covered above ``w_gen`` whose squared joint prequential error (eq. D9) exceeds
        ``alloc_ratio`` times the trusted RFs' mean ``E_m / W_m``, where the most
        activated RF is over 4 times wider than the trusted RFs' median along a relevant
        input, gets a new RF with that RF's metric narrowed to the median, unless an RF
        centre is near it in that metric (eq. AL1, AL2 of
        :mod:`~dmp_lwppr.lwppr._kernels_alloc`, ``docs/decisions.md`` LWPPR 5z, 5zc). 0:
        off (files without it). Inert with the other metric rules, without ``update_D``,
        with ``shared_rfs`` and with ``"incremental_pls"``.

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

    Examples
    --------
    >>> import numpy as np
    >>> X = np.linspace(-1.0, 1.0, 200)[:, None]
    >>> model = LWPPR().fit(X, np.sin(3.0 * X[:, 0]))
    >>> model.n_receptive_fields_
    5
    >>> bool(abs(model.predict([[0.5]])[0] - np.sin(1.5)) < 0.05)
    True
    """

    def __init__(
        self,
        init_D: float | np.ndarray = 25.0,
        init_alpha: float = 250.0,
        w_gen: float = 0.08,
        w_prune: float = 1.0,
        init_lambda: float = 0.99,
        final_lambda: float = 0.99999,
        tau_lambda: float = 0.9999,
        diag_only: bool = True,
        update_D: bool = True,
        meta: bool = True,
        meta_rate: float = 100.0,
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
        metric_error: str = "cooperative",
        max_rfs: int = 10_000,
        metric_lambda: float = 0.98,
        fit_metric_passes: int = 0,
        n_projections: int = 1,
        add_threshold: float = 0.5,
        metric_floor: float = 0.5,
        refused_step_keeps_rate: bool = True,
        local_model: str = "moments",
        slope_interval: int = 1,
        metric_start: float = 0.5,
        shared_rfs: bool = False,
        split_ratio: float = 0.0,
        pls_shrink: float = 8.0,
        fresh_rates: bool = True,
        alloc_ratio: float = 1.5,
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
        self.local_model = local_model
        self.slope_interval = slope_interval
        self.metric_start = metric_start
        self.shared_rfs = shared_rfs
        self.split_ratio = split_ratio
        self.pls_shrink = pls_shrink
        self.fresh_rates = fresh_rates
        self.alloc_ratio = alloc_ratio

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
        ipls = self.local_model == "incremental_pls"
        self._sets = [RFSet(dx, du, ipls=ipls) for _ in range(n_out)]
        self._one = moments_kernel(self._sets, du)
        self._fast = self._one and not split  # partial_fit's fast path (one output, no U)
        self._blocked = np.zeros(1)
        self._pcache = None
        self._n_uncached = 0
        self.n_features_in_ = dx
        self.n_regression_inputs_ = du
        self.n_outputs_ = n_out
        self.split_ = split
        self.n_em_iter_ = 0
        self._y1d = True
        self._warned_max_rfs = False

    def _warn_blocked(self, blocked: float, stacklevel: int = 4) -> None:
        if blocked > 0 and not self._warned_max_rfs:
            self._warned_max_rfs = True
            warnings.warn(
                f"max_rfs: the model reached max_rfs={int(self.max_rfs)} receptive fields "
                f"and did not create more for {int(blocked)} sample(s); if the inputs are on "
                f"a scale far from norm_in={self._norm_in.tolist()!r}, set norm_in",
                RuntimeWarning,
                stacklevel=stacklevel,
            )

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
        if self.local_model == "incremental_pls":
            if _params.shares_rfs(self):
                share_moments(self._sets)
            return self._partial_fit(Xn, Un, Yt)  # one streaming pass (incremental PLS)
        P, M0 = self._P, self._M0
        for o, rs in enumerate(self._sets):
            data = (Xn, Un, Yt[o])
            self._warn_blocked(rs.allocate(data, P, M0))
            if self.update_D and int(self.fit_metric_passes) > 0:
                fit_metrics(
                    data, rs, int(self.fit_metric_passes), P=P, M0=M0,
                    penalty=float(self.penalty), init_S2=float(self.init_S2),
                    max_rfs=int(self.max_rfs),
                )  # fmt: skip
            it = rs.fit_moments(data, P, (int(self.max_iter), float(self.tol)))
            self.n_em_iter_ = max(self.n_em_iter_, it)
        if self.shared_rfs and len(self._sets) > 1:
            share_equal(self._sets)  # the batch RFs depend on the inputs only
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
        if U is None and getattr(self, "_fast", False) and self._stream_fast(X, y):
            if self._blocked[0] > 0:  # float64 rows, no conversion: _stream_fast
                self._warn_blocked(self._blocked[0], stacklevel=3)
                self._blocked[0] = 0.0
            return self
        first = not hasattr(self, "_sets")
        X, y, U = _inputs.check_xy(self, X, y, U, first=first)
        if first:
            _inputs.raise_if_nonfinite(X=X, y=y, U=U)  # before any state exists
            dx = X.shape[1]
            du = dx if U is None else U.shape[1]
            self._init_model(dx, du, 1 if y.ndim == 1 else y.shape[1], U is not None, (X, U, y))
            self._y1d = y.ndim == 1
            if _params.shares_rfs(self):
                share_moments(self._sets)  # the RFs depend on the inputs only
        return self._partial_fit(*self._scaled(X, U, y))

    def _partial_fit(self, Xn: np.ndarray, Un: np.ndarray, Yt: np.ndarray) -> LWPPR:
        """Streaming training on checked, normalised data (``Yt`` (n_out, n))."""
        self._pcache = None  # the RFs change: the prediction's compact copy is stale
        self._n_uncached = 0
        blocked = self._blocked
        if self._one:  # one output: the kernel on plain arrays, no typed lists
            Y = np.ascontiguousarray(Yt[0])
            stream_one(self._sets[0], (Xn, Un, Y), self._P, self._M0, blocked)
        else:
            lists = RFLists.current(getattr(self, "_rflists", None), self._sets)
            self._rflists = lists.stream(
                self._sets, (Xn, Un, np.ascontiguousarray(Yt)), self._P, self._M0, blocked
            )
        if blocked[0] > 0:
            self._warn_blocked(blocked[0])
            blocked[0] = 0.0
        return self
