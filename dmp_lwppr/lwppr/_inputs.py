"""Input checks and scaling of :class:`~dmp_lwppr.lwppr.regressor.LWPPR`.

Shapes: ``X`` (n, d_x) kernel inputs, ``y`` (n,) or (n, n_out) targets, ``U`` (n, d_u)
regression inputs (split mode) or None (``U = X``). Every error names the argument. The
kernels read ``X / norm_in``, ``U / norm_u`` and the targets transposed, ``(y /
norm_out)^T`` (n_out, n), as C-contiguous float64 arrays.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from dmp_lwppr.lwppr import _kernels as kr

if TYPE_CHECKING:  # pragma: no cover
    from dmp_lwppr.lwppr._estimator import EstimatorBase


def raise_if_nonfinite(**arrays: np.ndarray | None) -> None:
    """Raise a ``ValueError`` naming the first non-finite value of the given arrays."""
    for name, a in arrays.items():
        if a is not None and not np.isfinite(a).all():
            bad = tuple(np.argwhere(~np.isfinite(a))[0].tolist())
            raise ValueError(f"{name}: non-finite value {a[bad]!r} at index {bad}")


def check_u(est: EstimatorBase, U: np.ndarray | None) -> None:
    """``U`` given iff the model is in split mode, with the trained number of columns."""
    if est.split_ and U is None:
        raise ValueError("U: the model is in split mode (trained with U); U is required")
    if not est.split_ and U is not None:
        raise ValueError("U: the model was trained without U (standard mode); pass U=None")
    if U is not None and U.shape[1] != est.n_regression_inputs_:
        raise ValueError(
            f"U: has {U.shape[1]} columns, the model was trained with {est.n_regression_inputs_}"
        )


def check_xy(
    est: EstimatorBase, X: Any, y: Any, U: Any, *, first: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Training data as float64 arrays of valid shapes (finiteness is checked after scaling).

    With ``first`` False the shapes must also match the fitted model.
    """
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
            raise ValueError(f"U: expected shape ({n}, n_regression_inputs), got shape {U.shape}")
    if not first:
        if X.shape[1] != est.n_features_in_:
            raise ValueError(
                f"X: has {X.shape[1]} features, the model was trained with {est.n_features_in_}"
            )
        nout = 1 if y.ndim == 1 else y.shape[1]
        if nout != est.n_outputs_:
            raise ValueError(
                f"y: has {nout} output(s), the model was trained with {est.n_outputs_}"
            )
        check_u(est, U)
    return X, y, U


def check_query(est: EstimatorBase, X: Any, U: Any) -> tuple[np.ndarray, np.ndarray]:
    """Prediction inputs as C-contiguous float64 ``(X (n, d_x), U (n, d_u))`` (U = X if None)."""
    X = np.asarray(X, dtype=np.float64)
    if X.ndim != 2 or X.shape[1] != est.n_features_in_:
        raise ValueError(
            f"X: expected shape (n_samples, {est.n_features_in_}), got shape {X.shape}"
        )
    if U is not None:
        U = np.asarray(U, dtype=np.float64)
        if U.ndim != 2 or U.shape[0] != X.shape[0]:
            raise ValueError(
                f"U: expected shape ({X.shape[0]}, {est.n_regression_inputs_}), "
                f"got shape {U.shape}"
            )
    check_u(est, U)
    X = np.ascontiguousarray(X)
    return X, (X if U is None else np.ascontiguousarray(U))


def scaled(
    X: np.ndarray,
    U: np.ndarray | None,
    y: np.ndarray,
    norms: tuple[np.ndarray, np.ndarray, np.ndarray] | None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(X / norm_in, U / norm_u, (y / norm_out)^T)``, contiguous; ``norms`` None: units.

    Then checks that every scaled value is finite (one cheap pass); the message, built only
    on failure, names the first non-finite raw value.
    """
    if norms is None:
        Xn = np.ascontiguousarray(X)
        Un = Xn if U is None else np.ascontiguousarray(U)
        # contiguous also for a strided 1-D y (a column of a larger array): the kernels
        # then see one layout and compile once (docs/decisions.md, Tests and CI)
        Yt = np.ascontiguousarray(y.reshape(1, -1) if y.ndim == 1 else y.T)
    else:
        norm_in, norm_u, norm_out = norms
        Xn = np.ascontiguousarray(X / norm_in)
        Un = np.ascontiguousarray((X if U is None else U) / norm_u)
        Y2 = y.reshape(-1, 1) if y.ndim == 1 else y
        Yt = np.ascontiguousarray((Y2 / norm_out).T)
    if not kr.all_finite(Xn, Un, Yt):
        raise_if_nonfinite(X=X, y=y, U=U)
        raise ValueError("X: values overflow after scaling by norm_in/norm_u/norm_out")
    return Xn, Un, Yt
