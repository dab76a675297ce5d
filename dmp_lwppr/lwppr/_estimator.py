"""The read side of :class:`~dmp_lwppr.lwppr.regressor.LWPPR` (scikit-learn style).

:class:`EstimatorBase` gives the parameter protocol (``get_params``, ``set_params``, a
``repr`` of the non-default parameters) and everything that reads the fitted state:
prediction (eq. 8, with the standard deviation of eq. P1), the export of the local
models, the normalisation scales in use, the number of receptive fields, the scaling
of training data into the kernels' normalised units, and the fast streaming path of a
one-output model (``_stream_fast``: float64 rows without conversions).
"""

from __future__ import annotations

from typing import Any, TypeVar

import numpy as np

from dmp_lwppr.lwppr import _inputs
from dmp_lwppr.lwppr import _kernels as kr
from dmp_lwppr.lwppr._model import (
    LocalModels,
    PredictCache,
    RFLists,
    RFSet,
    local_models,
    predict_sets,
)
from dmp_lwppr.lwppr._params import PARAM_NAMES

_E = TypeVar("_E", bound="EstimatorBase")
_F8 = np.dtype(np.float64)


class EstimatorBase:
    """Parameter protocol and fitted-state access; ``LWPPR._init_model`` sets the state."""

    _sets: list[RFSet]
    _P: np.ndarray
    _M0: np.ndarray
    _norm_in: np.ndarray
    _norm_u: np.ndarray
    _norm_out: np.ndarray
    _unit_norms: bool
    _pcache: PredictCache | None
    _n_uncached: int
    _rflists: RFLists | None
    _y1d: bool
    _warned_max_rfs: bool
    _one: bool
    _fast: bool
    _blocked: np.ndarray
    n_features_in_: int
    n_regression_inputs_: int
    n_outputs_: int
    split_: bool
    n_em_iter_: int

    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """Constructor parameters (scikit-learn convention)."""
        return {name: getattr(self, name) for name in PARAM_NAMES}

    def set_params(self: _E, **params: Any) -> _E:
        """Set constructor parameters; takes effect at the next ``fit``."""
        for name, value in params.items():
            if name not in PARAM_NAMES:
                raise ValueError(f"{name}: not a parameter of {type(self).__name__}")
            setattr(self, name, value)
        return self

    def __repr__(self) -> str:
        default = type(self)()
        diff = []
        for name in PARAM_NAMES:
            v = getattr(self, name)
            dv = getattr(default, name)
            same = (v is None and dv is None) or (
                v is not None and dv is not None and np.array_equal(np.asarray(v), np.asarray(dv))
            )
            if not same:
                diff.append(f"{name}={v!r}")
        return f"{type(self).__name__}({', '.join(diff)})"

    @property
    def is_fitted(self) -> bool:
        """Whether the model has seen data."""
        return hasattr(self, "_sets")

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

    def _scaled(
        self, X: np.ndarray, U: np.ndarray | None, y: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        norms = None if self._unit_norms else (self._norm_in, self._norm_u, self._norm_out)
        return _inputs.scaled(X, U, y, norms)

    def _stream_fast(self, X: Any, y: Any) -> bool:
        """``partial_fit`` of a fitted one-output standard model without conversions.

        For the common streaming call, C-contiguous float64 ``X`` (n, d_x) of the trained
        width and ``y`` (n,), finite after scaling: the values ``_inputs.check_xy`` and
        ``_inputs.scaled`` would give (the same divisions, only when a scale is
        not 1), so the same bits, and the kernel loop of ``_model.stream_one`` inlined (one
        2-D row costs a few us: each call and copy counts, ``docs/decisions.md`` 5u).
        Returns False, having changed nothing, for anything else (other types, dtypes,
        shapes or layouts, non-finite values): the caller takes the checked path. The
        samples ``max_rfs`` blocked are added to ``_blocked[0]`` for the caller to report.
        """
        if type(X) is not np.ndarray or type(y) is not np.ndarray:
            return False
        if X.dtype is not _F8 or y.dtype is not _F8 or X.ndim != 2 or y.ndim != 1:
            return False
        n = X.shape[0]
        if n < 1 or X.shape[1] != self.n_features_in_ or y.shape[0] != n:
            return False
        if not (X.flags.c_contiguous and y.flags.c_contiguous):
            return False
        if self._unit_norms:
            Xn = Un = X
        else:
            Xn, Un, y = X / self._norm_in, X / self._norm_u, y / self._norm_out
        if not kr.all_finite(Xn, Un, y.reshape(1, n)):
            return False
        self._pcache = None  # the RFs change: the prediction's compact copy is stale
        self._n_uncached = 0
        rs, blocked, i = self._sets[0], self._blocked, 0
        while True:
            i, K = kr.partial_fit_rows(
                Xn, Un, y, i, rs.K, rs.C, rs.MM, rs.V, rs.S, rs.CC, self._P, self._M0, blocked
            )
            rs.K = int(K)
            if i >= n:
                break
            rs.reserve(rs.K + 1)
        return True

    @property
    def n_receptive_fields_(self) -> int | list[int]:
        """Number of RFs: an int for one output, a list for several."""
        if not hasattr(self, "_sets"):
            raise AttributeError("n_receptive_fields_: the model has seen no data")
        ks = [rs.K for rs in self._sets]
        return ks[0] if len(ks) == 1 else ks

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
        lists = None
        if cache is None and len(self._sets) > 1:
            lists = self._rflists = RFLists.current(getattr(self, "_rflists", None), self._sets)
        out, std, ok = predict_sets(X, U, self._sets, cache, self._P, norms, want_std, lists)
        if not ok:
            _inputs.raise_if_nonfinite(X=X, U=U)
            raise ValueError("X: non-finite value")  # not reached: the kernels check X, U
        return out, std

    # ------------------------------------------------------------------ inspection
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
        intercept = bool(self._P[kr.P_INTERCEPT] > 0.5)
        return local_models(self._sets[output], self._P, norms, intercept)
