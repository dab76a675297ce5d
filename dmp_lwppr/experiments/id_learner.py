"""The on-line inverse dynamics learner of section 3.1: ``tau = f(q, qd, qdd)`` with LWPPR.

For n actuated joints the learner's input is the joint state divided by its expected
range, and its output the joint torques (Nm):

    x = [q, qd, qdd]_cols / input_scale_cols        (3 m inputs, m = len(inputs) <= n)
    y = tau_outputs                                 (len(outputs) <= n outputs)

trained with one LWPPR update per sample (paper section 2, equations (2)-(8); the
regressor is :class:`~dmp_lwppr.lwppr.regressor.LWPPR`) and used as the feedforward of
the computed-torque controller (:class:`LearnedFeedforward`, the paper's ``x_lwpr``):
the torques of the joints not in ``outputs`` are predicted as 0. The settings are
:attr:`OnlineInverseDynamics.DEFAULT_REGRESSOR_PARAMS`; their measurements are in
``docs/decisions.md`` ("3.1 Inverse dynamics").
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from dmp_lwppr._validation import positive_array
from dmp_lwppr.lwppr._params import LONG_MEMORY_RULE

__all__ = ["InverseDynamicsModel", "OnlineInverseDynamics", "LearnedFeedforward"]


class InverseDynamicsModel(Protocol):
    """What the closed loop needs of a learner: ``update`` and ``predict`` on one sample."""

    def update(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, tau: np.ndarray) -> None:
        """Train on one sample ``(q, qd, qdd) -> tau``, each shape (n,)."""
        ...

    def predict(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Predicted torques, shape (n,)."""
        ...


class LearnedFeedforward:
    """Feedforward from an :class:`OnlineInverseDynamics` learner (the paper's ``x_lwpr``)."""

    name = "lwppr"

    def __init__(self, learner: InverseDynamicsModel) -> None:
        self.learner = learner

    def __call__(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        return self.learner.predict(q, qd, qdd)


class OnlineInverseDynamics:
    """On-line inverse dynamics model ``tau = f(q, qd, qdd)`` learned with LWPPR.

    Input ``x = [q, qd, qdd] / input_scale`` (3n dimensions, each divided by its expected
    range so that all inputs are of order 1 and one isotropic ``init_D`` fits them all;
    or the subset of joints ``inputs``), output the n joint torques (Nm), or the subset
    ``outputs`` of them (the others are predicted as 0).

    Parameters
    ----------
    n_joints : int
        n, the number of actuated joints.
    input_scale : array_like, shape (3 n,)
        Expected range (e.g. a few standard deviations) of every input, in its units
        (rad, rad/s, rad/s^2); floored by the caller for joints that hardly move.
    outputs : array_like of int, optional
        Indices of the joints whose torque is learned; default all.
    inputs : array_like of int, optional
        Indices of the joints whose ``q, qd, qdd`` are inputs; default all.
    output_scale : array_like, shape (n,), optional
        Expected range of every torque (Nm): the regressor's ``norm_out`` (unless
        ``regressor_params`` sets it).
    regressor_params : dict, optional
        Keyword arguments of :class:`~dmp_lwppr.lwppr.regressor.LWPPR`; default
        :attr:`DEFAULT_REGRESSOR_PARAMS`.

    Attributes
    ----------
    regressor : LWPPR
    n_updates : int
    """

    #: LWPPR settings for high-dimensional inputs normalised by their expected ranges
    #: (inputs of std about 0.5, see
    #: :func:`~dmp_lwppr.experiments.id_experiment.expected_input_scale`): a diagonal
    #: metric (``diag_only``, LWPPR's default), ``init_D = 4`` (an RF's half-width
    #: ``1 / sqrt(4) = 0.5`` normalised units, about one input standard deviation),
    #: ``w_gen = 0.01`` (a new RF only where no RF is activated above 0.01) and a fixed
    #: metric (``update_D = False``). Measured in ``docs/decisions.md``, with the
    #: forgetting factor and metric rule LWPPR's defaults had then (``init_lambda`` 0.999,
    #: ``metric_lambda`` 0.99, LWPR's ``metric_start`` 0.1; LWPPR 5w), which the presets
    #: with metric learning on (3.1, 17a) were also measured with; and plain PLS
    #: directions (``pls_shrink`` 0: LWPPR 5za's default 8 gave the figure-8 hand 3.2
    #: against 1.0 mm after 60 s on seed 1); new RFs copy their neighbour's metric rates
    #: (``fresh_rates`` False, the rule before LWPPR 5zc).
    DEFAULT_REGRESSOR_PARAMS: dict[str, Any] = {
        "init_D": 4.0,
        "w_gen": 0.01,
        "update_D": False,
        **LONG_MEMORY_RULE,
        "pls_shrink": 0.0,
        "fresh_rates": False,
    }

    def __init__(
        self,
        n_joints: int,
        *,
        input_scale: Any,
        outputs: Any | None = None,
        inputs: Any | None = None,
        output_scale: Any | None = None,
        regressor_params: dict[str, Any] | None = None,
    ) -> None:
        from dmp_lwppr.lwppr.regressor import LWPPR

        self.n_joints = int(n_joints)
        scale = positive_array("input_scale", input_scale, ndim=1)
        if scale.shape != (3 * self.n_joints,):
            raise ValueError(
                f"input_scale: expected {3 * self.n_joints} values, got shape {scale.shape}"
            )
        self.input_scale = scale
        n = self.n_joints
        self.outputs = self._indices("outputs", outputs)
        self.inputs = self._indices("inputs", inputs)
        self._cols = np.concatenate([self.inputs, self.inputs + n, self.inputs + 2 * n])
        self._inv_scale = 1.0 / scale[self._cols]
        self.regressor_params = self._regressor_params(regressor_params, output_scale)
        self.regressor = LWPPR(**self.regressor_params)
        self.n_updates = 0
        self._full = np.empty(3 * n)
        self._x = np.empty((1, self._cols.size))
        self._y = np.empty((1, self.outputs.size))
        self._tau = np.zeros(n)

    def _regressor_params(
        self, regressor_params: dict[str, Any] | None, output_scale: Any | None
    ) -> dict[str, Any]:
        """:attr:`DEFAULT_REGRESSOR_PARAMS` updated by the caller's, with the norms."""
        params = dict(self.DEFAULT_REGRESSOR_PARAMS)
        params.update(regressor_params or {})
        # the inputs are already divided by their expected ranges: no data-derived scale
        # (LWPPR would take the magnitude of the first row, 0 or 1e-17 for a held joint)
        params.setdefault("norm_in", np.ones(self._cols.size))
        if output_scale is not None and "norm_out" not in params:
            n = self.n_joints
            out_scale = positive_array("output_scale", output_scale, ndim=1)
            if out_scale.shape != (n,):
                raise ValueError(f"output_scale: expected {n} values, got shape {out_scale.shape}")
            params["norm_out"] = out_scale[self.outputs]
        return params

    def _indices(self, name: str, value: Any) -> np.ndarray:
        if value is None:
            return np.arange(self.n_joints)
        idx = np.unique(np.asarray(value, dtype=int))
        if idx.size == 0 or np.any((idx < 0) | (idx >= self.n_joints)):
            raise ValueError(f"{name}: indices must be in 0..{self.n_joints - 1}, got {value!r}")
        return idx

    @property
    def n_inputs(self) -> int:
        """Dimension of the regressor's input, ``3 len(inputs)``."""
        return int(self._cols.size)

    def _input(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        n = self.n_joints
        full = self._full
        full[:n] = q
        full[n : 2 * n] = qd
        full[2 * n :] = qdd
        np.multiply(full[self._cols], self._inv_scale, out=self._x[0])
        return self._x

    def update(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, tau: np.ndarray) -> None:
        """Train on one sample ``(q, qd, qdd) -> tau``, each shape (n,)."""
        self._y[0] = np.asarray(tau)[self.outputs]
        self.regressor.partial_fit(self._input(q, qd, qdd), self._y)
        self.n_updates += 1

    def predict(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Predicted torques, shape (n,); 0 before the first update."""
        if self.n_updates == 0:
            return np.zeros(self.n_joints)
        tau = self._tau.copy()
        tau[self.outputs] = np.asarray(self.regressor.predict(self._input(q, qd, qdd)))[0]
        return tau

    def predict_batch(self, q: Any, qd: Any, qdd: Any) -> np.ndarray:
        """Vectorised :meth:`predict`: inputs and result shape (N, n)."""
        X = np.hstack([np.atleast_2d(q), np.atleast_2d(qd), np.atleast_2d(qdd)])
        out = np.zeros((X.shape[0], self.n_joints))
        if self.n_updates:
            pred = np.asarray(self.regressor.predict(X[:, self._cols] * self._inv_scale))
            out[:, self.outputs] = pred.reshape(X.shape[0], -1)
        return out

    @property
    def n_receptive_fields(self) -> int:
        """Total number of receptive fields over all outputs."""
        n = getattr(self.regressor, "n_receptive_fields_", 0)
        return int(np.sum(n))
