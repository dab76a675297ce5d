"""The inverse models of the inverse kinematics experiment (paper section 3.2).

An inverse model maps a Cartesian velocity command ``u`` (3,) m/s at the posture
``theta`` (J,) rad to a joint velocity ``thetadot = G(theta) u`` (J,) rad/s
(:class:`InverseModel`).

:class:`LearnedInverseKinematics`, the paper's "simple trick": two LWPPR models over the
kernel input ``theta``,

- the direct kinematics ``x = f(theta)`` (standard mode, with intercept, eq. 2); its
  local slopes ``beta_k`` (3, J) are local Jacobians, blended as in eq. (8):
  ``J(theta) = sum_k w_k beta_k / sum_k w_k``;
- within each receptive field the inverse mapping ``xdot -> thetadot`` (split mode:
  regression input ``xdot`` (3,), output ``thetadot`` (J,), no intercept). The
  regression of ``thetadot`` on ``xdot = J_k thetadot`` gives

      G_k = Sigma J_k^T (J_k Sigma J_k^T)^-1,     J_k G_k = I,

  ``Sigma`` the local covariance of the observed joint velocities: a right inverse of
  ``J_k`` resolving the redundancy by the data's statistics (the Moore-Penrose inverse
  for isotropic data). Data produced by a wrong ``G`` (``J G != I``) regress to
  ``G (J G)^-1``, a right inverse again: on-line learning is self-correcting. The
  lookup ``G(theta) u = sum_k w_k G_k u / sum_k w_k`` is ``LWPPR.predict(theta, U=u)``
  (eq. 8, the prediction being linear in the regression input).

With ``local_inverse="affine"`` (Figure 3's benchmark) each RF's inverse is affine in the
posture, a first-order expansion of ``G`` over the field,

    G_k(theta) = A_k + sum_j (theta_j - theta_ref,j) B_kj,

learned by the same no-intercept regression on the extended input
``[xdot, (theta - theta_ref) (x) xdot]`` (3 + 3 J,), ``(x)`` the Kronecker product
(``theta_ref`` the preferred posture, else the first posture learned from; its choice only
re-parametrises ``A_k``). A constant ``G_k`` (``"constant"``, the paper's local model)
has the error ``J(theta) G_k - I = O(|dJ/dtheta| |theta - c_k|)`` inside a field, which
closed-loop data cannot remove: every RF that a figure-8 posture activates is refitted to
the postures of its whole path segment.

An optional preferred posture ``theta_p`` (the criterion ``g = 0.5 |theta - theta_p|^2``)
biases the local inverse with the null-space motion of the *learned* Jacobian,

    thetadot = G(theta) u + alpha N(theta) (theta_p - theta),   N = I - J^+ J   (J N = 0),

either added at lookup (``posture_mode="null_space"``) or learned into the local models
(``"learned"``): every target is shifted, ``thetadot' = thetadot + alpha N (theta_p -
theta)`` (still consistent with the measured ``xdot``), the regression input becomes
``[xdot, theta_p - theta]`` and each RF learns, with an intercept,
``thetadot = b0_k + G_k (xdot - xdot_bar_k) + B_k (e - e_bar_k)``, ``e = theta_p - theta``,
a drift that vanishes at ``theta_p``.

:class:`JacobianPseudoInverse` is the reference with the true Jacobian (damped least
squares). The settings and their measurements: ``docs/decisions.md``, "3.2 Inverse
kinematics".
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from dmp_lwppr._validation import as_float_array
from dmp_lwppr.lwppr._params import LONG_MEMORY_RULE

if TYPE_CHECKING:  # pragma: no cover
    from dmp_lwppr.experiments.ik_arm import ArmKinematics
    from dmp_lwppr.lwppr.regressor import LocalModels

__all__ = [
    "DEFAULT_FORWARD_PARAMS",
    "DEFAULT_INVERSE_PARAMS",
    "InverseModel",
    "JacobianPseudoInverse",
    "LearnedInverseKinematics",
    "affine_inverse_params",
]


class InverseModel(Protocol):
    """What :func:`track` needs: a joint-velocity map and (optionally) learning."""

    def joint_velocity(self, theta: np.ndarray, u: np.ndarray) -> np.ndarray: ...

    def update(
        self, theta: np.ndarray, thetad: np.ndarray, xd: np.ndarray, x: np.ndarray
    ) -> None: ...


class JacobianPseudoInverse:
    """Reference RMRC with the true Jacobian (the "perfect model" baseline).

    ``thetadot = J^T (J J^T + damping^2 I)^-1 u + (I - J^+ J) alpha (theta_p - theta)``,
    damped least squares with an optional null-space posture term.

    Parameters
    ----------
    kinematics : ArmKinematics
    damping : float, default 1e-3
        Damping of the pseudo-inverse, m.
    posture : array_like, shape (J,), optional
        Preferred posture, rad.
    posture_gain : float, default 0
        ``alpha``, 1/s.
    """

    def __init__(
        self,
        kinematics: ArmKinematics,
        *,
        damping: float = 1e-3,
        posture: Any = None,
        posture_gain: float = 0.0,
    ) -> None:
        self.kinematics = kinematics
        self.damping = float(damping)
        self.posture = None if posture is None else np.asarray(posture, float)
        self.posture_gain = float(posture_gain)

    def joint_velocity(self, theta: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Joint velocity (J,) rad/s for the Cartesian command ``u`` (3,) m/s at ``theta``."""
        Jm = self.kinematics.jacobian(theta)
        A = Jm @ Jm.T + self.damping**2 * np.eye(3)
        qd = Jm.T @ np.linalg.solve(A, u)
        if self.posture is not None and self.posture_gain:
            e = self.posture_gain * (self.posture - theta)
            qd = qd + e - Jm.T @ np.linalg.solve(A, Jm @ e)
        return qd

    def update(self, theta: Any, thetad: Any, xd: Any, x: Any) -> None:
        """Nothing to learn: the model is exact (same signature as the learner's)."""
        return None


def _blend_local_models(lm: LocalModels, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Weighted mean of the local slopes of one output, eq. (8) applied to ``beta``.

    Parameters
    ----------
    lm : LocalModels
        ``centers (K, d)``, ``D (K, d, d)``, ``beta (K, d_u)``, ``w_cutoff``.
    X : ndarray, shape (n, d)

    Returns
    -------
    slope : ndarray, shape (n, d_u)
        ``sum_k w_k beta_k / sum_k w_k`` (zero where no RF is active).
    active : ndarray of bool, shape (n,)
    """
    n = X.shape[0]
    K = lm.centers.shape[0]
    if K == 0:
        return np.zeros((n, lm.beta.shape[1] if lm.beta.ndim == 2 else 0)), np.zeros(n, bool)
    diff = X[:, None, :] - lm.centers[None]  # (n, K, d)
    q = np.einsum("nki,kij,nkj->nk", diff, lm.D, diff)
    w = np.exp(-0.5 * q)
    w[w <= lm.w_cutoff] = 0.0
    sw = w.sum(axis=1)
    active = sw > 0
    slope = np.zeros((n, lm.beta.shape[1]))
    slope[active] = (w[active] @ lm.beta) / sw[active, None]
    return slope, active


#: The local model and metric learning the IK settings were measured with
#: (``docs/decisions.md``, 3.2): full regression (no PLS projections), the leave-one-out
#: hat error, fixed rates ``init_alpha`` 50, no metric floor, refused steps halve the rate
#: for good, no RF splitting; unit input scales (the inputs are in rad and m/s; no
#: data-derived scale from the first, possibly 4-row, call); the forgetting factors and
#: metric start of LWPPR's defaults before its decision 5w (``init_lambda`` 0.999, LWPR's
#: ``metric_start`` 0.1); new RFs copy their neighbour's rates (before LWPPR 5zc).
_METRIC_RULE: dict[str, Any] = {
    "n_projections": 0,
    "metric_error": "hat",
    "init_alpha": 50.0,
    "meta": False,
    "metric_floor": 0.0,
    "refused_step_keeps_rate": False,
    "split_ratio": 0.0,
    "fresh_rates": False,
    "norm_in": 1.0,
    "norm_u": 1.0,
    **LONG_MEMORY_RULE,
}
#: LWPPR parameters of the inverse model (split mode; kernel on theta in rad, regression
#: on xdot in m/s, output rad/s).
DEFAULT_INVERSE_PARAMS: dict[str, Any] = {"init_D": 100.0, "w_gen": 0.2, **_METRIC_RULE}
#: LWPPR parameters of the forward model (standard mode, x = f(theta), m).
DEFAULT_FORWARD_PARAMS: dict[str, Any] = {"init_D": 100.0, "w_gen": 0.2, **_METRIC_RULE}


def affine_inverse_params(n_joints: int) -> dict[str, Any]:
    """Inverse-model parameters added with ``local_inverse="affine"`` (J = ``n_joints``).

    ``min_data = 8 (d_u + 1)`` with ``d_u = 3 (J + 1)`` regression inputs (200 for the
    7-DoF arm; LWPPR's default is ``2 d_u``): a field predicts once it has seen enough of
    the path for its ``3 J`` posture terms, which a young field, seen along a short
    stretch of path only, would otherwise extrapolate (measured: the arm driven into its
    joint limits, ``docs/decisions.md``, 3.2, decision 26).
    """
    return {"min_data": 8.0 * (3 * (int(n_joints) + 1) + 1)}


class LearnedInverseKinematics:
    """Inverse kinematics learned on line with LWPPR (the paper's "simple trick").

    Two LWPPR models over the kernel input ``theta`` (J,):

    - ``forward``: standard mode, ``x = f(theta)`` (3 outputs, intercept); its local slopes
      are the learned Jacobian (:meth:`learned_jacobian`).
    - ``inverse``: split mode, regression input ``xdot`` (3,), output ``thetadot`` (J,),
      ``intercept=False``: each RF holds a local inverse Jacobian ``G_k``.

    The preferred posture ``theta_p`` (optional) biases the local inverse in one of two
    ways (``posture_mode``):

    - ``"null_space"`` (default): ``thetadot = G(theta) u + alpha N(theta) (theta_p -
      theta)``, ``N = I - J^+ J`` from the learned forward Jacobian: the affine local
      inverse closest to the criterion's gradient that leaves the hand velocity unchanged.
    - ``"learned"``: the bias is learned into the local models (module docstring): the
      targets are shifted by ``alpha N (theta_p - theta)`` and the inverse model gets the
      regression input ``[xdot, theta_p - theta]`` (3 + J,) and an intercept. Works from
      long, well-spread data (the random training of Figure 3a); learning from scratch on
      line it is fragile, because the intercept of a young RF absorbs the mean of the
      exploratory joint velocities over its few samples, a drift that takes the arm away.

    Parameters
    ----------
    n_joints : int
        J.
    posture : array_like, shape (J,), optional
        Preferred posture ``theta_p`` (rad): the kinematic optimisation criterion
        ``g = 0.5 |theta - theta_p|^2``. None: no bias (redundancy resolved by the data).
    posture_gain : float, default 1.0
        ``alpha`` (1/s) of the null-space motion ``alpha N (theta_p - theta)``.
    posture_mode : {"null_space", "learned"}, default "null_space"
        How the posture biases the inverse (see above).
    learn_forward : bool, default True
        Also learn ``x = f(theta)`` (required with ``posture``).
    inverse_params, forward_params : dict, optional
        Extra LWPPR constructor parameters (override the defaults).
    jacobian_damping : float, default 1e-2
        Damping (m) of the learned-Jacobian pseudo-inverse used for ``N``.
    jacobian_refresh : int, default 25
        The forward model's local models are exported for the learned Jacobian again after
        this many new samples (the Jacobian changes slowly; exporting is the costly part).
    posture_warmup : int, default 2000
        The posture shift grows linearly from 0 to ``alpha`` over the learner's first
        ``posture_warmup`` samples, while the learned Jacobian (hence ``N``) is still
        poor and the shift would not yet be a null-space motion.
    local_inverse : {"constant", "affine"}, default "constant"
        The local inverse of each RF: affine in the posture (module docstring; regression
        input ``[xdot, (theta - theta_ref) (x) xdot]``) or a constant ``G_k`` (input
        ``xdot``, the paper's). ``"affine"`` adds :func:`affine_inverse_params` to the
        inverse's defaults. Measured in ``docs/decisions.md`` (3.2, decision 26).
    shared_fields : bool, default False
        Learn the inverse within the receptive fields of the forward model, as the paper
        does: both models get the forward model's kernel parameters (``init_D``,
        ``w_gen``, ``w_prune``, ``w_cutoff``), fixed metrics (``update_D=False``) and the
        same ``min_data`` (the forward model's default ``2 (J + 1)``), so that the
        same stream of postures allocates the same fields in both and an inverse local
        model is used exactly where the forward one is trusted. (False: each model
        allocates and adapts its own fields; measured in ``docs/decisions.md``.)
    """

    def __init__(
        self,
        n_joints: int,
        *,
        posture: Any = None,
        posture_gain: float = 1.0,
        posture_mode: str = "null_space",
        learn_forward: bool = True,
        inverse_params: dict[str, Any] | None = None,
        forward_params: dict[str, Any] | None = None,
        jacobian_damping: float = 1e-2,
        jacobian_refresh: int = 25,
        posture_warmup: int = 2000,
        shared_fields: bool = False,
        local_inverse: str = "constant",
    ) -> None:
        from dmp_lwppr.lwppr.regressor import LWPPR

        if int(n_joints) < 1:
            raise ValueError(f"n_joints: must be >= 1, got {n_joints!r}")
        self.n_joints = int(n_joints)
        if posture is not None:
            p = as_float_array("posture", posture, ndim=1)
            if p.shape != (self.n_joints,):
                raise ValueError(f"posture: expected shape ({self.n_joints},), got {p.shape}")
            if not learn_forward:
                raise ValueError("learn_forward: must be True when a posture is given")
            posture = p
        if posture_mode not in ("null_space", "learned"):
            raise ValueError(
                f"posture_mode: must be 'null_space' or 'learned', got {posture_mode!r}"
            )
        if local_inverse not in ("affine", "constant"):
            raise ValueError(
                f"local_inverse: must be 'affine' or 'constant', got {local_inverse!r}"
            )
        self.local_inverse = local_inverse
        self._theta_ref: np.ndarray | None = None if posture is None else posture.copy()
        self.posture = posture
        self.posture_mode = posture_mode
        self.posture_gain = float(posture_gain)
        self._learned_bias = posture is not None and posture_mode == "learned"
        self.jacobian_damping = float(jacobian_damping)
        self.inverse_params = {
            **DEFAULT_INVERSE_PARAMS,
            **(affine_inverse_params(self.n_joints) if local_inverse == "affine" else {}),
            **(inverse_params or {}),
        }
        self.forward_params = {**DEFAULT_FORWARD_PARAMS, **(forward_params or {})}
        self.shared_fields = bool(shared_fields)
        if self.shared_fields:
            if not learn_forward:
                raise ValueError("shared_fields: needs the forward model (learn_forward=True)")
            fields = {"update_D": False, "min_data": 2.0 * (self.n_joints + 1)}
            self.forward_params.update(fields)
            for key in ("init_D", "w_gen", "w_prune", "w_cutoff"):
                if key in self.forward_params:
                    fields[key] = self.forward_params[key]
            self.inverse_params.update(fields)
        self.inverse = LWPPR(intercept=self._learned_bias, **self.inverse_params)
        self.forward = LWPPR(**self.forward_params) if learn_forward else None
        self.posture_warmup = max(1, int(posture_warmup))
        self.jacobian_refresh = int(jacobian_refresh)
        if self.jacobian_refresh < 1:
            raise ValueError(f"jacobian_refresh: must be >= 1, got {jacobian_refresh!r}")
        self.n_samples = 0
        self._since_export = 0
        self._jac_cache: list[LocalModels] | None = None

    # -- inputs ------------------------------------------------------------------------
    def _regression_input(self, theta: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The inverse model's regression input for postures (n, J) and velocities (n, 3).

        ``u`` (n, 3); with ``local_inverse="affine"`` followed by ``(theta - theta_ref)
        (x) u`` (n, 3 J, row-major: joint j's block is ``(theta_j - theta_ref,j) u``);
        with a learned bias followed by ``theta_p - theta`` (n, J).
        """
        parts = [u]
        if self.local_inverse == "affine":
            if self._theta_ref is None:
                self._theta_ref = np.array(theta[0], dtype=float)
            d = theta - self._theta_ref
            parts.append((d[:, :, None] * u[:, None, :]).reshape(u.shape[0], -1))
        if self._learned_bias:
            parts.append(self.posture - theta)
        return parts[0] if len(parts) == 1 else np.hstack(parts)

    # -- learning ----------------------------------------------------------------------
    def update(self, theta: Any, thetad: Any, xd: Any, x: Any) -> None:
        """Learn from measured samples (streaming; ``partial_fit`` of both models).

        Parameters
        ----------
        theta : array_like, shape (n, J)
            Postures, rad.
        thetad : array_like, shape (n, J)
            Joint velocities realised at those postures, rad/s.
        xd : array_like, shape (n, 3)
            Hand velocities measured at those postures, m/s.
        x : array_like, shape (n, 3)
            Hand positions, m (for the forward model).
        """
        th = as_float_array("theta", theta, ndim=2)
        qd = as_float_array("thetad", thetad, ndim=2)
        v = as_float_array("xd", xd, ndim=2)
        xx = as_float_array("x", x, ndim=2)
        n = th.shape[0]
        for name, a, cols in (
            ("theta", th, self.n_joints),
            ("thetad", qd, self.n_joints),
            ("xd", v, 3),
            ("x", xx, 3),
        ):
            if a.shape != (n, cols):
                raise ValueError(f"{name}: expected shape ({n}, {cols}), got {a.shape}")
        if n == 0:
            return
        if self.forward is not None:
            self.forward.partial_fit(th, xx)
            self._since_export += n
            if self._since_export >= self.jacobian_refresh:
                self._jac_cache = None
        target = qd
        if self._learned_bias:
            # switched in gradually while the forward model (hence N) is still poor
            ramp = np.minimum(1.0, (self.n_samples + np.arange(1, n + 1)) / self.posture_warmup)
            target = qd + (self.posture_gain * ramp)[:, None] * self._null_space_posture(th)
        self.inverse.partial_fit(th, target, U=self._regression_input(th, v))
        self.n_samples += n

    def _null_space_posture(self, theta: np.ndarray) -> np.ndarray:
        """``N(theta) (theta_p - theta)`` with ``N = I - J^+ J`` from the learned Jacobian.

        Zero where the forward model has no trusted RF (no Jacobian known yet).
        """
        Jl, ok = self.learned_jacobian(theta)
        e = self.posture - theta
        out = np.zeros_like(theta)
        lam2 = self.jacobian_damping**2
        for i in np.flatnonzero(ok):
            Ji = Jl[i]
            Je = Ji @ e[i]
            out[i] = e[i] - Ji.T @ np.linalg.solve(Ji @ Ji.T + lam2 * np.eye(3), Je)
        return out

    def learned_jacobian(self, theta: Any) -> tuple[np.ndarray, np.ndarray]:
        """Jacobian of the learned direct kinematics, ``sum_k w_k beta_k / sum_k w_k``.

        Parameters
        ----------
        theta : array_like, shape (n, J)

        Returns
        -------
        jac : ndarray, shape (n, 3, J)
            m/rad (zero rows where unknown).
        known : ndarray of bool, shape (n,)
            Whether every output has an active trusted RF at that posture.
        """
        if self.forward is None:
            raise ValueError("learned_jacobian: this learner has no forward model")
        th = as_float_array("theta", theta, ndim=2)
        if self._jac_cache is None:
            self._jac_cache = [self.forward.local_models(output=i) for i in range(3)]
            self._since_export = 0
        jac = np.zeros((th.shape[0], 3, self.n_joints))
        known = np.ones(th.shape[0], bool)
        for i, lm in enumerate(self._jac_cache):
            jac[:, i, :], act = _blend_local_models(lm, th)
            known &= act
        return jac, known

    # -- control -------------------------------------------------------------------------
    def joint_velocity(self, theta: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``G(theta) u`` (J,) rad/s: the learned local inverses applied to ``u`` (3,) m/s.

        Zero before any receptive field is trusted at ``theta``. With a preferred posture in
        ``"null_space"`` mode, plus ``alpha N(theta) (theta_p - theta)``.
        """
        if self.n_samples == 0:
            return np.zeros(self.n_joints)
        th = np.asarray(theta, float)[None]
        U = self._regression_input(th, np.asarray(u, float)[None])
        qd = np.asarray(self.inverse.predict(th, U=U), float).reshape(self.n_joints)
        if self.posture is not None and not self._learned_bias:
            ramp = min(1.0, self.n_samples / self.posture_warmup)
            qd = qd + self.posture_gain * ramp * self._null_space_posture(th)[0]
        return qd

    def forward_position(self, theta: Any) -> np.ndarray:
        """Learned direct kinematics ``f(theta)``, (n, 3) m, for ``theta`` (n, J)."""
        if self.forward is None:
            raise ValueError("forward_position: this learner has no forward model")
        th = as_float_array("theta", theta, ndim=2)
        return np.asarray(self.forward.predict(th), float).reshape(th.shape[0], 3)

    @property
    def n_receptive_fields(self) -> int:
        """Receptive fields of the inverse model (summed over outputs if separate)."""
        n = getattr(self.inverse, "n_receptive_fields_", 0)
        return int(np.sum(n))
