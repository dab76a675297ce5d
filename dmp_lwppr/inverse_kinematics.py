"""On-line learning of inverse kinematics with LWPPR (paper section 3.2, Figure 3).

Resolved motion rate control (RMRC) of an arm whose kinematics is *learned*, after
D'Souza, Vijayakumar & Schaal (2001), "Learning inverse kinematics":

- LWPPR learns the direct kinematics ``x = f(theta)`` (standard mode: kernel and regression
  on ``theta``, with intercept); its local slopes are local Jacobians.
- A second LWPPR, in split mode, learns *within each receptive field* the inverse mapping
  from Cartesian to joint velocities: kernel input ``theta`` (J,), regression input
  ``xdot`` (3,), output ``thetadot`` (J,), no intercept.
  Each local model is then a local inverse Jacobian ``G_k`` (J, 3) estimated from data:
  the regression of ``thetadot`` on ``xdot = J_k thetadot`` is
  ``G_k = Sigma J_k^T (J_k Sigma J_k^T)^-1`` with ``Sigma`` the local covariance of the
  observed joint velocities, a right inverse of ``J_k`` (``J_k G_k = I``) that resolves the
  redundancy by the data's own statistics. For isotropic data it is the Moore-Penrose
  pseudo-inverse. Because the data are physically realised movements, no ill-conditioned
  matrix is ever inverted (no singularity problem). Learning on line while tracking is
  self-correcting: data produced by a wrong ``G`` (``J G != I``) regress to
  ``G (J G)^-1``, a right inverse again.
- Control law (RMRC with feedback)::

      thetadot = G(theta) (xdot_des + K (x_des - x)),   G(theta) u = sum_k w_k G_k u / sum_k w_k

  which is exactly ``LWPPR.predict(theta, U=u)`` in split mode (eq. 8 of the paper, the
  prediction being linear in the regression input).
- Optional kinematic optimisation criterion: a preferred posture ``theta_p``, i.e. the
  cost ``g = 0.5 |theta - theta_p|^2``, biases the local inverse towards
  ``thetadot = G u + alpha N (theta_p - theta)``, ``N = I - J^+ J`` with ``J`` the
  *learned* forward Jacobian (``J N = 0``: the hand is not disturbed). Two ways
  (:class:`LearnedInverseKinematics`, ``posture_mode``):

  - ``"null_space"`` (default): the term is added at lookup, from the forward model.
  - ``"learned"``: the bias is learned into the local models, as in [26]: every training
    target is shifted, ``thetadot' = thetadot + alpha N(theta) (theta_p - theta)``; the
    shifted sample still maps to the measured ``xdot`` (``J N = 0``), so it is as
    physically consistent as the original. The posture error ``e = theta_p - theta`` is
    appended to the regression input and the inverse model gets an intercept: each RF
    learns ``thetadot = b0_k + G_k (xdot - xdot_bar_k) + B_k (e - e_bar_k)`` with
    ``b0_k - G_k xdot_bar_k - B_k e_bar_k + B_k e ~ alpha N_k e``, a null-space drift
    towards ``theta_p`` that vanishes there. (An intercept alone holds a drift constant
    over each RF, which overshoots ``theta_p``: measured, the arm ran 1.3 rad past it.)
    **Decision:** not the default, because learning from scratch on line, the intercept of
    a young RF absorbs the mean of the exploratory joint velocity over its few samples, a
    drift that drove the humanoid's arm into its joint limits within 10 s (hand error
    0.2 m), where the null-space mode had 15-30 mm in the first minute.

Measured (``benchmarks/inverse_kinematics.py``, humanoid right arm, 0.2 m x 0.3 m
figure-8, 5 s period, K = 10 /s, control 100 Hz, on-line learning 25 Hz, random training
data 10 min at 50 Hz; the true-Jacobian reference tracks to 0.24 mm RMS), posture-biased
learner, seeds 0 / 1 / 2: (a) 2.7 / 2.5 / 2.6 mm, (b) 2.9 / 2.4 / 2.7 mm, (c) after 3 min
from scratch 4.3 / 5.7 / 3.9 mm (about 12 mm while still learning and exploring). Without
the posture criterion (c) is erratic: up to 0.17 m after the first minute, 3-6 mm after
the third, and its closed loop amplifies rounding differences (a different test schedule
changes its result). The residual error is mostly out of the figure's plane: the local
inverse's column for the plane normal is poorly determined from
figure-8 data (little hand velocity along it, and the variation of ``J`` inside an RF acts
as noise in the regressor), hence the exploration in (c). For the same reason the minute
of on-line learning on the figure-8 (b) does not improve on (a) here, unlike the paper's
Figure 3b; from wider random data it even degrades the model (measured, half range
0.8 rad: (a) 3.5 mm, (b) 7.2 mm; 6.1 mm with 0.15 rad/s exploration during (b)), since the
figure-8 data overwrite the out-of-plane part of the local inverses they cannot determine.
**Decision:** ``init_D = 25`` (rad^-2) for both models: ``init_D = 10`` gave (a) 3.7,
(c) 4.5 mm; 50 costs twice the time for (a) 2.4 mm. Exploration in (c) is constant
(0.3 rad/s peak per joint): decaying it (30 s time constant, 30 % floor) left the
out-of-plane direction poorly learned (tests 7-16 mm after 1-3 min).

Everything is kinematic: the arm is a MuJoCo model whose joint angles are integrated with
the commanded joint velocities (explicit Euler, clipped to the joint ranges and a speed
limit); the hand position is read from ``mj_kinematics``. The learner only sees measured
``theta`` and ``x`` (velocities by finite differences), never the model's Jacobian.

Units: joint angles in rad, joint velocities in rad/s, positions in m, velocities in m/s,
time in s, gains in 1/s.

Layout: pure functions (excitation signals, the RMRC command, sample construction) first
(the figure-8 is :class:`dmp_lwppr.inverse_dynamics.Figure8Task`, shared with the inverse
dynamics experiment); then :class:`ArmKinematics` (the simulated arm), the inverse models
(:class:`LearnedInverseKinematics`, :class:`JacobianPseudoInverse` as the reference with a
perfect model), the closed loop :func:`track`, and the Figure 3 protocol
:func:`figure3_experiment`.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from ._validation import as_float_array
from .inverse_dynamics import Figure8Task

__all__ = [
    "ArmKinematics",
    "Exploration",
    "Figure3Result",
    "InverseModel",
    "JacobianPseudoInverse",
    "LearnedInverseKinematics",
    "TrackingRun",
    "figure3_experiment",
    "posture_experiment",
    "humanoid_right_arm",
    "joint_box",
    "learn_from_scratch",
    "rmrc_command",
    "sinusoidal_joint_motion",
    "train_on_motion",
    "track",
    "velocity_samples",
]


# --------------------------------------------------------------------------------------
# Pure functions
# --------------------------------------------------------------------------------------


def rmrc_command(
    x_des: Any, xd_des: Any, x: Any, *, gain: float, max_error: float = np.inf
) -> np.ndarray:
    """Cartesian velocity command of resolved motion rate control with feedback.

    ``u = xdot_des + K sat(x_des - x)``, ``sat(e) = e min(1, e_max / |e|)``; the joint
    velocity is then ``G(theta) u``. The saturation bounds the feedback velocity to
    ``K e_max`` while the arm is far from the path (an untrained model).

    Parameters
    ----------
    x_des, xd_des, x : array_like, shape (..., 3)
        Desired position (m), desired velocity (m/s), measured position (m).
    gain : float
        Position feedback gain ``K``, 1/s (>= 0).
    max_error : float, default inf
        ``e_max``, m.

    Returns
    -------
    ndarray, shape (..., 3)
        Commanded Cartesian velocity, m/s.
    """
    e = np.asarray(x_des, float) - np.asarray(x, float)
    if np.isfinite(max_error):
        n = np.linalg.norm(e, axis=-1, keepdims=True)
        e = e * np.minimum(1.0, max_error / np.maximum(n, 1e-300))
    return np.asarray(xd_des, float) + gain * e


def sinusoidal_joint_motion(
    t: Any,
    *,
    center: Any,
    amplitude: Any,
    rng: np.random.Generator,
    n_sines: int = 3,
    min_period: float = 1.5,
    max_period: float = 6.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Pseudo-random sinusoidal joint movement (the paper's training data for Figure 3a).

    ``theta_j(t) = c_j + sum_i a_ji sin(2 pi t / P_ji + phi_ji)`` with random periods
    ``P_ji`` (log-uniform in ``[min_period, max_period]``), phases ``phi_ji`` and positive
    weights with ``sum_i a_ji = amplitude_j``, so ``|theta_j - c_j| <= amplitude_j``.

    Parameters
    ----------
    t : array_like, shape (M,)
        Time, s.
    center, amplitude : array_like, shape (J,)
        Centre and half range of each joint, rad (``amplitude >= 0``).
    rng : numpy.random.Generator
    n_sines : int, default 3
        Sinusoids per joint.
    min_period, max_period : float
        Period range, s.

    Returns
    -------
    theta, thetad : ndarray, shape (M, J)
        Angles (rad) and their exact derivatives (rad/s).
    """
    tt = as_float_array("t", t, ndim=1)
    c = as_float_array("center", center, ndim=1)
    a = as_float_array("amplitude", amplitude, ndim=1)
    if a.shape != c.shape:
        raise ValueError(f"amplitude: shape {a.shape} does not match center {c.shape}")
    if np.any(a < 0):
        raise ValueError(f"amplitude: must be >= 0, got {a.tolist()}")
    if n_sines < 1:
        raise ValueError(f"n_sines: must be >= 1, got {n_sines}")
    if not 0 < min_period <= max_period:
        raise ValueError(
            f"min_period, max_period: need 0 < min <= max, got {min_period}, {max_period}"
        )
    J = c.size
    periods = np.exp(rng.uniform(np.log(min_period), np.log(max_period), (J, n_sines)))
    phases = rng.uniform(0, 2 * np.pi, (J, n_sines))
    weights = rng.uniform(0.5, 1.0, (J, n_sines))
    weights *= (a / weights.sum(axis=1))[:, None]
    om = 2 * np.pi / periods  # (J, S)
    arg = tt[:, None, None] * om[None] + phases[None]  # (M, J, S)
    theta = c + np.sum(weights * np.sin(arg), axis=2)
    thetad = np.sum(weights * om * np.cos(arg), axis=2)
    return theta, thetad


def velocity_samples(
    theta: Any, x: Any, dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Training samples from a sampled movement, as a learning system measures them.

    Over each interval ``[k, k+1]``: joint velocity ``(theta_{k+1} - theta_k) / dt`` and
    hand velocity ``(x_{k+1} - x_k) / dt``, attributed to the midpoint posture
    ``(theta_k + theta_{k+1}) / 2`` (second-order consistent:
    ``xdot = J(theta_mid) thetadot + O(dt^2)``).

    Parameters
    ----------
    theta : array_like, shape (M, J)
        Joint angles, rad.
    x : array_like, shape (M, 3)
        Hand positions, m.
    dt : float
        Sample interval, s.

    Returns
    -------
    theta_mid : ndarray, shape (M-1, J)
    thetad : ndarray, shape (M-1, J)
    xd : ndarray, shape (M-1, 3)
    x_mid : ndarray, shape (M-1, 3)
        Midpoint hand position.
    """
    th = as_float_array("theta", theta, ndim=2, min_rows=2)
    xx = as_float_array("x", x, ndim=2, min_rows=2)
    if xx.shape[0] != th.shape[0]:
        raise ValueError(f"x: {xx.shape[0]} rows, theta has {th.shape[0]}")
    if not dt > 0:
        raise ValueError(f"dt: must be > 0, got {dt!r}")
    return (
        0.5 * (th[1:] + th[:-1]),
        np.diff(th, axis=0) / dt,
        np.diff(xx, axis=0) / dt,
        0.5 * (xx[1:] + xx[:-1]),
    )


def joint_box(
    center: Any, half_range: Any, lower: Any, upper: Any, *, margin: float = 0.05
) -> np.ndarray:
    """Largest per-joint amplitude ``<= half_range`` keeping ``center +- a`` inside limits.

    Parameters
    ----------
    center, half_range, lower, upper : array_like, shape (J,)
        rad. ``half_range`` may be a scalar.
    margin : float
        Distance kept from the limits, rad.

    Returns
    -------
    ndarray, shape (J,)
        Amplitudes, rad (>= 0).
    """
    c = np.asarray(center, float)
    h = np.broadcast_to(np.asarray(half_range, float), c.shape)
    room = np.minimum(c - np.asarray(lower, float), np.asarray(upper, float) - c) - margin
    return np.clip(np.minimum(h, room), 0.0, None)


# --------------------------------------------------------------------------------------
# The simulated arm
# --------------------------------------------------------------------------------------


class ArmKinematics:
    """Kinematics of a chain of hinge joints of a MuJoCo model, and its end effector.

    Other joints stay at the model's ``qpos0``. Positions come from ``mj_kinematics``;
    :meth:`jacobian` (``mj_jacSite`` / ``mj_jacBody``) is provided for the reference
    controller and the tests only: the learner never uses it.

    Parameters
    ----------
    model : mujoco.MjModel
    joint_names : sequence of str, length J
        Hinge joints, in the order of ``theta``.
    site : str, optional
        End-effector site (its origin).
    body : str, optional
        End-effector body (its frame origin), if no ``site``.
    """

    def __init__(
        self,
        model: Any,
        joint_names: Sequence[str],
        *,
        site: str | None = None,
        body: str | None = None,
    ) -> None:
        import mujoco

        self._mj = mujoco
        self.model = model
        self.data = mujoco.MjData(model)
        names = tuple(str(n) for n in joint_names)
        if not names:
            raise ValueError("joint_names: must not be empty")
        qadr, dadr, lo, hi = [], [], [], []
        for n in names:
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)
            if jid < 0:
                raise ValueError(f"joint_names: no joint {n!r} in the model")
            if model.jnt_type[jid] != mujoco.mjtJoint.mjJNT_HINGE:
                raise ValueError(f"joint_names: joint {n!r} is not a hinge joint")
            qadr.append(int(model.jnt_qposadr[jid]))
            dadr.append(int(model.jnt_dofadr[jid]))
            if model.jnt_limited[jid]:
                lo.append(float(model.jnt_range[jid, 0]))
                hi.append(float(model.jnt_range[jid, 1]))
            else:
                lo.append(-np.pi)
                hi.append(np.pi)
        if (site is None) == (body is None):
            raise ValueError("site, body: give exactly one end effector")
        if site is not None:
            oid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
            if oid < 0:
                raise ValueError(f"site: no site {site!r} in the model")
        else:
            oid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
            if oid < 0:
                raise ValueError(f"body: no body {body!r} in the model")
        self.joint_names = names
        self.end_effector = site if site is not None else body
        self._is_site = site is not None
        self._oid = oid
        self._qadr = np.array(qadr)
        self._dadr = np.array(dadr)
        self.lower = np.array(lo)
        self.upper = np.array(hi)
        self.data.qpos[:] = model.qpos0

    @property
    def n_joints(self) -> int:
        """Number of controlled joints J."""
        return len(self.joint_names)

    @property
    def qpos_indices(self) -> np.ndarray:
        """Indices (J,) of the controlled joints in ``qpos``."""
        return self._qadr.copy()

    def _set(self, theta: np.ndarray) -> None:
        self.data.qpos[self._qadr] = theta
        self._mj.mj_kinematics(self.model, self.data)

    def _pos(self) -> np.ndarray:
        src = self.data.site_xpos if self._is_site else self.data.xpos
        return src[self._oid].copy()

    def position(self, theta: Any) -> np.ndarray:
        """End-effector position.

        Parameters
        ----------
        theta : array_like, shape (J,) or (M, J)
            Joint angles, rad.

        Returns
        -------
        ndarray, shape (3,) or (M, 3)
            Position in the world frame, m.
        """
        th = as_float_array("theta", theta, ndim=(1, 2))
        if th.shape[-1] != self.n_joints:
            raise ValueError(f"theta: expected {self.n_joints} columns, got shape {th.shape}")
        if th.ndim == 1:
            self._set(th)
            return self._pos()
        out = np.empty((th.shape[0], 3))
        for i, row in enumerate(th):
            self._set(row)
            out[i] = self._pos()
        return out

    def jacobian(self, theta: Any) -> np.ndarray:
        """Positional Jacobian ``d x / d theta`` from MuJoCo (reference only).

        Parameters
        ----------
        theta : array_like, shape (J,)

        Returns
        -------
        ndarray, shape (3, J)
            m/rad.
        """
        th = as_float_array("theta", theta, ndim=1)
        if th.shape != (self.n_joints,):
            raise ValueError(f"theta: expected shape ({self.n_joints},), got {th.shape}")
        self._set(th)
        self._mj.mj_comPos(self.model, self.data)
        jacp = np.zeros((3, self.model.nv))
        if self._is_site:
            self._mj.mj_jacSite(self.model, self.data, jacp, None, self._oid)
        else:
            self._mj.mj_jacBody(self.model, self.data, jacp, None, self._oid)
        return jacp[:, self._dadr]

    def clip(self, theta: np.ndarray) -> np.ndarray:
        """Clip joint angles to the joint ranges (rad)."""
        return np.clip(theta, self.lower, self.upper)


#: End effector: the grip site in the right palm (``r_hand`` body, 0.085 m below the wrist
#: joints), so that all seven joints move it.
HAND_SITE = "r_grip"
#: Posture at the start of every figure-8 (deg, order of ``sim.ARM_JOINTS``): upper
#: arm forward and slightly out, elbow bent; the hand is in front of the right shoulder.
START_POSTURE_DEG = (45.0, 15.0, 10.0, 80.0, 0.0, 0.0, 0.0)


def humanoid_right_arm(
    *, width: float = 0.2, height: float = 0.3, period: float = 5.0
) -> tuple[ArmKinematics, np.ndarray, Figure8Task]:
    """The humanoid's right arm, its start posture and a figure-8 in front of the body.

    The figure-8 lies in the frontal (y-z) plane of the body (which faces +x) and crosses
    itself at the hand position of the start posture.

    Parameters
    ----------
    width, height : float
        Figure-8 extents along y and z, m.
    period : float
        Figure-8 period, s.

    Returns
    -------
    kinematics : ArmKinematics
        Joints ``sim.ARM_JOINTS`` (shoulder flexion, abduction, rotation, elbow, forearm
        rotation, wrist flexion, deviation: 7 DoF, redundant for the 3-D hand position),
        end effector site :data:`HAND_SITE`.
    theta0 : ndarray, shape (7,)
        Start posture, rad.
    path : Figure8Task
        No drift, ``frequency = 1 / period``.
    """
    from .sim import ARM_JOINTS, load_humanoid

    kin = ArmKinematics(load_humanoid(), ARM_JOINTS, site=HAND_SITE)
    theta0 = np.radians(START_POSTURE_DEG)
    path = Figure8Task(
        center=tuple(kin.position(theta0)),
        width=width,
        height=height,
        frequency=1.0 / period,
        horizontal=(0.0, 1.0, 0.0),
        vertical=(0.0, 0.0, 1.0),
    )
    return kin, theta0, path


# --------------------------------------------------------------------------------------
# Inverse models
# --------------------------------------------------------------------------------------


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


def _blend_local_models(lm: Any, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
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


#: LWPPR parameters of the inverse model (split mode; kernel on theta in rad, regression
#: on xdot in m/s, output rad/s).
DEFAULT_INVERSE_PARAMS: dict[str, Any] = {"init_D": 100.0, "w_gen": 0.2}
#: LWPPR parameters of the forward model (standard mode, x = f(theta), m).
DEFAULT_FORWARD_PARAMS: dict[str, Any] = {"init_D": 100.0, "w_gen": 0.2}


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
    ) -> None:
        from .regressor import LWPPR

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
        self.posture = posture
        self.posture_mode = posture_mode
        self.posture_gain = float(posture_gain)
        self._learned_bias = posture is not None and posture_mode == "learned"
        self.jacobian_damping = float(jacobian_damping)
        self.inverse_params = {**DEFAULT_INVERSE_PARAMS, **(inverse_params or {})}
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
        self._jac_cache: list[Any] | None = None

    # -- inputs ------------------------------------------------------------------------
    def _regression_input(self, theta: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``u`` (n, 3), or ``[u, theta_p - theta]`` (n, 3 + J) with a learned bias."""
        if not self._learned_bias:
            return u
        return np.hstack([u, self.posture - theta])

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


# --------------------------------------------------------------------------------------
# Closed loop
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Exploration:
    """Pseudo-random sinusoidal joint-velocity excitation added to the command.

    ``thetadot_e(t) = s(t) sum_i a_i cos(2 pi t / P_i + phi_i)`` per joint, with
    ``sum_i a_i = speed`` and ``s(t) = max(floor, exp(-t / decay))``: learning from scratch
    needs some movement before there is any model to move with.

    Parameters
    ----------
    speed : float
        Peak excitation per joint, rad/s.
    decay : float
        Time constant of the decay, s (inf: constant).
    floor : float
        Lowest scale (0..1).
    seed : int
    """

    speed: float = 0.3
    decay: float = float("inf")
    floor: float = 0.0
    seed: int = 0

    def signal(self, t: np.ndarray, n_joints: int) -> np.ndarray:
        """Excitation (M, J) rad/s at times ``t`` (M,) s (the same at a time whatever ``t``).

        Three sinusoids per joint, periods log-uniform in [1.5, 6] s, as
        :func:`sinusoidal_joint_motion`; ``|thetadot_e| <= speed``.
        """
        rng = np.random.default_rng(self.seed)
        tt = np.asarray(t, dtype=float)
        periods = np.exp(rng.uniform(np.log(1.5), np.log(6.0), (n_joints, 3)))
        phases = rng.uniform(0, 2 * np.pi, (n_joints, 3))
        weights = rng.uniform(0.5, 1.0, (n_joints, 3))
        weights *= self.speed / weights.sum(axis=1, keepdims=True)
        arg = tt[:, None, None] * (2 * np.pi / periods)[None] + phases[None]
        scale = np.maximum(self.floor, np.exp(-tt / self.decay))
        return np.sum(weights * np.cos(arg), axis=2) * scale[:, None]


@dataclass
class TrackingRun:
    """A closed-loop run: what the arm did.

    Attributes
    ----------
    t : ndarray, shape (M,)
        s.
    x, x_des : ndarray, shape (M, 3)
        Measured and desired hand positions, m.
    theta : ndarray, shape (M, J)
        rad.
    thetad : ndarray, shape (M, J)
        Commanded (applied) joint velocities, rad/s.
    seconds : float
        Wall-clock time of the run.
    """

    t: np.ndarray
    x: np.ndarray
    x_des: np.ndarray
    theta: np.ndarray
    thetad: np.ndarray
    seconds: float = 0.0

    @property
    def error(self) -> np.ndarray:
        """Tracking error ``|x - x_des|`` (M,), m."""
        return np.linalg.norm(self.x - self.x_des, axis=1)

    def rms(self, t_from: float = -np.inf, t_to: float = np.inf) -> float:
        """RMS tracking error (m) over ``t_from <= t < t_to``."""
        m = (self.t >= t_from) & (self.t < t_to)
        if not np.any(m):
            raise ValueError(f"t_from, t_to: no samples in [{t_from}, {t_to})")
        return float(np.sqrt(np.mean(self.error[m] ** 2)))

    def plane_rms(self, normal: Any, t_from: float = -np.inf) -> tuple[float, float]:
        """In-plane and out-of-plane RMS errors (m) for a plane of unit normal ``normal``.

        With ``e = x - x_des`` and ``n`` the normal: ``e_out = n^T e`` and ``e_in = e - n
        e_out``; returns ``(sqrt(mean |e_in|^2), sqrt(mean e_out^2))`` over ``t >= t_from``
        (their squares add up to :meth:`rms` squared).
        """
        n = as_float_array("normal", normal, ndim=1)
        if n.shape != (3,) or not np.isclose(np.linalg.norm(n), 1.0):
            raise ValueError(f"normal: expected a unit 3-vector, got {n.tolist()}")
        m = self.t >= t_from
        e = (self.x - self.x_des)[m]
        out = e @ n
        inp = e - out[:, None] * n
        return float(np.sqrt(np.mean(np.sum(inp**2, axis=1)))), float(np.sqrt(np.mean(out**2)))

    def rms_by_window(self, window: float) -> list[float]:
        """RMS error (m) of each consecutive window of ``window`` s (last one if complete)."""
        n = int(np.floor((self.t[-1] - self.t[0] + 1e-9) / window))
        return [
            self.rms(self.t[0] + i * window, self.t[0] + (i + 1) * window)
            for i in range(max(n, 1))
        ]


def _concatenate(runs: Sequence[TrackingRun]) -> TrackingRun:
    """Join consecutive runs (each starting where the previous ended)."""
    parts = {
        n: [getattr(r, n)[:-1] for r in runs[:-1]] + [getattr(runs[-1], n)]
        for n in ("t", "x", "x_des", "theta", "thetad")
    }
    return TrackingRun(
        **{n: np.concatenate(v) for n, v in parts.items()},
        seconds=float(sum(r.seconds for r in runs)),
    )


def track(
    kinematics: ArmKinematics,
    model: InverseModel,
    path: Figure8Task,
    *,
    theta0: Any,
    duration: float,
    dt: float = 0.01,
    gain: float = 10.0,
    learn: bool = False,
    update_every: int = 1,
    exploration: Exploration | None = None,
    max_speed: float = 2.0,
    max_error: float = 0.05,
    t0: float = 0.0,
) -> TrackingRun:
    """Track ``path`` with RMRC, optionally learning on line from the realised movement.

    Each control step (``dt``): measure ``x_k = f(theta_k)``; command
    ``u_k = xdot_des + K (x_des - x_k)``; ``thetadot_k = G(theta_k) u_k`` (+ exploration),
    clipped to ``+-max_speed``; ``theta_{k+1} = clip(theta_k + dt thetadot_k)``. When
    learning, the samples of :func:`velocity_samples` are passed to ``model.update`` every
    ``update_every`` steps (the paper: lookup at 480 Hz, learning at about 70 Hz).

    Parameters
    ----------
    kinematics : ArmKinematics
    model : InverseModel
    path : Figure8Task
        Or any object whose ``evaluate(t)`` gives the desired positions (M, 3) m and
        velocities (M, 3) m/s (and more, ignored) at times ``t`` (M,).
    theta0 : array_like, shape (J,)
        Initial posture, rad.
    duration : float
        s.
    dt : float, default 0.01
        Control (and sampling) interval, s.
    gain : float, default 10
        Feedback gain ``K``, 1/s.
    learn : bool, default False
    update_every : int, default 1
    exploration : Exploration, optional
    max_speed : float, default 2
        Joint speed limit, rad/s.
    max_error : float, default 0.05
        Saturation of the position error in the feedback (:func:`rmrc_command`), m.
    t0 : float, default 0
        Time of the first step on the path (and on the exploration signal), s.

    Returns
    -------
    TrackingRun
    """
    th = as_float_array("theta0", theta0, ndim=1)
    J = kinematics.n_joints
    if th.shape != (J,):
        raise ValueError(f"theta0: expected shape ({J},), got {th.shape}")
    if not (duration > 0 and dt > 0):
        raise ValueError(f"duration, dt: must be > 0, got {duration!r}, {dt!r}")
    if update_every < 1:
        raise ValueError(f"update_every: must be >= 1, got {update_every!r}")
    n = int(round(duration / dt))
    t = t0 + dt * np.arange(n + 1)
    x_des, xd_des = path.evaluate(t)[:2]
    expl = exploration.signal(t, J) if exploration is not None else None
    theta = np.empty((n + 1, J))
    x = np.empty((n + 1, 3))
    qd_log = np.zeros((n + 1, J))
    theta[0] = kinematics.clip(th)
    x[0] = kinematics.position(theta[0])
    last = 0
    start = time.perf_counter()
    for k in range(n):
        u = rmrc_command(x_des[k], xd_des[k], x[k], gain=gain, max_error=max_error)
        qd = model.joint_velocity(theta[k], u)
        if expl is not None:
            qd = qd + expl[k]
        qd = np.clip(qd, -max_speed, max_speed)
        theta[k + 1] = kinematics.clip(theta[k] + dt * qd)
        x[k + 1] = kinematics.position(theta[k + 1])
        qd_log[k] = qd
        if learn and (k + 1 - last >= update_every or k == n - 1):
            tm, qdm, xdm, xm = velocity_samples(theta[last : k + 2], x[last : k + 2], dt)
            model.update(tm, qdm, xdm, xm)
            last = k + 1
    qd_log[n] = qd_log[n - 1] if n > 0 else 0.0
    return TrackingRun(
        t=t, x=x, x_des=x_des, theta=theta, thetad=qd_log, seconds=time.perf_counter() - start
    )


def train_on_motion(
    kinematics: ArmKinematics,
    model: InverseModel,
    theta: Any,
    *,
    dt: float,
    batch: int = 1000,
) -> None:
    """Train ``model`` on a sampled joint movement (e.g. :func:`sinusoidal_joint_motion`).

    The hand is measured with the arm's kinematics, velocities by finite differences
    (:func:`velocity_samples`), and samples are streamed to ``model.update`` in chunks of
    ``batch`` in time order (the same as on-line learning, only faster).

    Parameters
    ----------
    kinematics : ArmKinematics
    model : InverseModel
    theta : array_like, shape (M, J)
        Joint angles sampled every ``dt`` s, rad (clipped to the joint ranges).
    dt : float
        s.
    batch : int
        Samples per ``update`` call.
    """
    th = kinematics.clip(as_float_array("theta", theta, ndim=2, min_rows=2))
    x = kinematics.position(th)
    tm, qd, xd, xm = velocity_samples(th, x, dt)
    for i in range(0, tm.shape[0], batch):
        model.update(tm[i : i + batch], qd[i : i + batch], xd[i : i + batch], xm[i : i + batch])


# --------------------------------------------------------------------------------------
# Figure 3 protocol
# --------------------------------------------------------------------------------------


@dataclass
class Figure3Result:
    """The three cases of Figure 3.

    Attributes
    ----------
    after_random, after_figure8 : TrackingRun
        Test runs (learning off) after the random training (a, from ``theta0``) and after
        one more period of on-line learning on the figure-8 (b, continuing from where the
        learning run ended).
    figure8_learning : TrackingRun
        The on-line learning run of (b).
    from_scratch : TrackingRun
        (c): on-line learning from an untrained system while doing the figure-8 (with
        exploration), all minutes joined.
    scratch_tests : list of TrackingRun
        (c): a figure-8 test (learning and exploration off) after every ``test_every`` s
        of learning, continuing from where the learning had left the arm.
    scratch_test_times : list of float
        Learning time (s) before each of ``scratch_tests``.
    rfs : dict
        Receptive fields of the inverse models.
    timings : dict
        Wall-clock seconds of each phase.
    settings : dict
    plane_normal : ndarray, shape (3,)
        Unit normal of the figure-8's plane (for :meth:`TrackingRun.plane_rms`).
    """

    after_random: TrackingRun
    after_figure8: TrackingRun
    figure8_learning: TrackingRun
    from_scratch: TrackingRun
    scratch_tests: list[TrackingRun]
    scratch_test_times: list[float]
    rfs: dict[str, int]
    timings: dict[str, float]
    settings: dict[str, Any]
    plane_normal: np.ndarray | None = None

    def summary(self) -> dict[str, Any]:
        """Scalar figures (m) of the experiment.

        ``*_in_plane_m`` / ``*_out_of_plane_m``: the same errors split into the
        components in the figure-8's plane and along its normal.
        """
        planes: dict[str, Any] = {}
        if self.plane_normal is not None:
            for key, run in (("after_random", self.after_random),
                             ("after_figure8", self.after_figure8)):  # fmt: skip
                i, o = run.plane_rms(self.plane_normal)
                planes[f"rms_{key}_in_plane_m"] = i
                planes[f"rms_{key}_out_of_plane_m"] = o
            planes["rms_from_scratch_by_minute_in_plane_m"] = [
                r.plane_rms(self.plane_normal)[0]
                for r, t in zip(self.scratch_tests, self.scratch_test_times, strict=True)
                if abs(t / 60.0 - round(t / 60.0)) < 1e-6
            ]
        return {
            **planes,
            "rms_after_random_m": self.after_random.rms(),
            "rms_after_figure8_m": self.after_figure8.rms(),
            "rms_from_scratch_by_minute_m": [
                r.rms()
                for r, t in zip(self.scratch_tests, self.scratch_test_times, strict=True)
                if abs(t / 60.0 - round(t / 60.0)) < 1e-6
            ],
            "rms_from_scratch_curve_m": [
                [t, r.rms()]
                for r, t in zip(self.scratch_tests, self.scratch_test_times, strict=True)
            ],
            "rms_from_scratch_during_learning_by_minute_m": self.from_scratch.rms_by_window(60.0),
            "rfs": self.rfs["after_figure8"],
            "rfs_from_scratch": self.rfs["from_scratch"],
        }


def figure3_experiment(
    kinematics: ArmKinematics,
    path: Figure8Task,
    *,
    theta0: Any,
    random_minutes: float = 10.0,
    random_half_range: Any = 0.4,
    extra_seconds: float = 60.0,
    scratch_minutes: float = 3.0,
    test_cycles: int = 2,
    test_every: float = 60.0,
    dt: float = 0.01,
    random_dt: float = 0.02,
    gain: float = 10.0,
    update_every: int = 4,
    exploration: Exploration | None = None,
    figure8_exploration: Exploration | None = None,
    learner_params: dict[str, Any] | None = None,
    seed: int = 0,
) -> Figure3Result:
    """Run the protocol of Figure 3 on an arm.

    (a) ``random_minutes`` of pseudo-random sinusoidal movement around ``theta0``
    (:func:`sinusoidal_joint_motion`, amplitude ``random_half_range`` within the joint
    ranges, sampled every ``random_dt``), then a figure-8 test (``test_cycles`` periods,
    learning off). (b) ``extra_seconds`` of on-line learning while tracking the figure-8,
    then the test again, continuing from there. (c) a fresh learner learns from scratch
    while tracking the figure-8 for ``scratch_minutes`` (with ``exploration``: an
    untrained model does not move the arm), with a test after every minute.

    Parameters
    ----------
    kinematics : ArmKinematics
    path : Figure8Task
    theta0 : array_like, shape (J,)
        Start posture of (a), (b)'s learning and (c) (the hand is then at ``path(0)`` if
        ``path.center`` was taken from it), rad.
    random_minutes, random_half_range, random_dt : float
        Duration (min), per-joint half range (rad) and sample interval (s) of (a)'s data.
    extra_seconds : float
        Duration of (b)'s on-line learning, s.
    scratch_minutes : float
        Duration of (c), min.
    test_cycles : int
        Figure-8 periods per test.
    test_every : float, default 60
        Interval of (c)'s tests, s (must divide 60).
    dt, gain : float
        Control interval (s) and feedback gain (1/s) of :func:`track`.
    update_every : int, default 4
        On-line learning every ``update_every`` control steps (25 Hz at ``dt = 0.01``;
        the paper looked up at 480 Hz and learned at about 70 Hz).
    exploration : Exploration, optional
        For (c); default ``Exploration(speed=0.3, seed=seed + 1)`` (constant).
    figure8_exploration : Exploration, optional
        For (b)'s on-line learning; default none.
    learner_params : dict, optional
        Keyword arguments of :class:`LearnedInverseKinematics` (e.g. ``posture``).
    seed : int

    Returns
    -------
    Figure3Result
    """
    th0 = as_float_array("theta0", theta0, ndim=1)
    if not test_every > 0 or abs(60.0 / test_every - round(60.0 / test_every)) > 1e-9:
        raise ValueError(f"test_every: must divide 60 s, got {test_every!r}")
    rng = np.random.default_rng(seed)
    J = kinematics.n_joints
    lp = dict(learner_params or {})
    timings: dict[str, float] = {}
    rfs: dict[str, int] = {}
    test_T = test_cycles * path.period
    common = {"dt": dt, "gain": gain}

    learner = LearnedInverseKinematics(J, **lp)
    t_rand = np.arange(0.0, random_minutes * 60.0 + random_dt / 2, random_dt)
    amp = joint_box(th0, random_half_range, kinematics.lower, kinematics.upper)
    theta_rand, _ = sinusoidal_joint_motion(t_rand, center=th0, amplitude=amp, rng=rng)
    t1 = time.perf_counter()
    train_on_motion(kinematics, learner, theta_rand, dt=random_dt)
    timings["random_training"] = time.perf_counter() - t1
    rfs["after_random"] = learner.n_receptive_fields

    after_random = track(kinematics, learner, path, theta0=th0, duration=test_T, **common)
    timings["test_a"] = after_random.seconds
    fig8_learning = track(
        kinematics,
        learner,
        path,
        theta0=th0,
        duration=extra_seconds,
        learn=True,
        update_every=update_every,
        exploration=figure8_exploration,
        **common,
    )
    timings["figure8_learning"] = fig8_learning.seconds
    # the test continues from where the learning left the arm (hand on the path)
    after_fig8 = track(
        kinematics,
        learner,
        path,
        theta0=fig8_learning.theta[-1],
        t0=fig8_learning.t[-1],
        duration=test_T,
        **common,
    )
    timings["test_b"] = after_fig8.seconds
    rfs["after_figure8"] = learner.n_receptive_fields

    scratch = LearnedInverseKinematics(J, **lp)
    expl = exploration if exploration is not None else Exploration(speed=0.3, seed=seed + 1)
    segments, scratch_tests, test_times = learn_from_scratch(
        kinematics,
        scratch,
        path,
        theta0=th0,
        minutes=scratch_minutes,
        test_every=test_every,
        test_seconds=test_T,
        update_every=update_every,
        exploration=expl,
        **common,
    )
    from_scratch = _concatenate(segments)
    timings["from_scratch"] = from_scratch.seconds
    rfs["from_scratch"] = scratch.n_receptive_fields
    settings = {
        "dt": dt,
        "random_dt": random_dt,
        "gain": gain,
        "random_minutes": random_minutes,
        "extra_seconds": extra_seconds,
        "scratch_minutes": scratch_minutes,
        "test_cycles": test_cycles,
        "test_every": test_every,
        "update_every": update_every,
        "seed": seed,
        "random_samples": int(t_rand.size - 1),
    }
    return Figure3Result(
        after_random=after_random,
        after_figure8=after_fig8,
        figure8_learning=fig8_learning,
        from_scratch=from_scratch,
        scratch_tests=scratch_tests,
        scratch_test_times=test_times,
        rfs=rfs,
        timings=timings,
        settings=settings,
        plane_normal=_plane_normal(path),
    )


def _plane_normal(path: Any) -> np.ndarray | None:
    """Unit normal of a :class:`Figure8Task`'s plane (None for other paths)."""
    if not isinstance(path, Figure8Task):
        return None
    n = np.cross(np.asarray(path.horizontal, float), np.asarray(path.vertical, float))
    return n / np.linalg.norm(n)


def learn_from_scratch(
    kinematics: ArmKinematics,
    learner: InverseModel,
    path: Figure8Task,
    *,
    theta0: Any,
    minutes: float,
    test_every: float = 60.0,
    test_seconds: float,
    update_every: int = 4,
    exploration: Exploration | None = None,
    dt: float = 0.01,
    gain: float = 10.0,
) -> tuple[list[TrackingRun], list[TrackingRun], list[float]]:
    """Case (c) of Figure 3: learn on line while tracking ``path``, with periodic tests.

    Learning runs in segments of ``test_every`` s (with ``exploration``), each followed by
    a ``test_seconds`` test (learning and exploration off) from where the learning left
    the arm; learning then resumes from the end of its own segment.

    Returns
    -------
    segments : list of TrackingRun
        The learning segments, in order.
    tests : list of TrackingRun
    test_times : list of float
        Learning time (s) before each test.
    """
    segments: list[TrackingRun] = []
    tests: list[TrackingRun] = []
    test_times: list[float] = []
    theta_k, t_k = as_float_array("theta0", theta0, ndim=1), 0.0
    total = 60.0 * minutes
    common = {"dt": dt, "gain": gain}
    while t_k < total - 1e-9:
        seg = track(
            kinematics,
            learner,
            path,
            theta0=theta_k,
            t0=t_k,
            duration=min(test_every, total - t_k),
            learn=True,
            update_every=update_every,
            exploration=exploration,
            **common,
        )
        segments.append(seg)
        theta_k, t_k = seg.theta[-1], float(seg.t[-1])
        test_times.append(t_k)
        tests.append(
            track(
                kinematics, learner, path, theta0=theta_k, t0=t_k, duration=test_seconds, **common
            )  # fmt: skip
        )
    return segments, tests, test_times


def posture_experiment(
    kinematics: ArmKinematics,
    path: Figure8Task,
    *,
    theta0: Any,
    posture: Any = None,
    posture_gain: float = 1.0,
    random_minutes: float = 10.0,
    random_half_range: Any = 0.4,
    random_dt: float = 0.02,
    test_cycles: int = 2,
    dt: float = 0.01,
    gain: float = 10.0,
    learner_params: dict[str, Any] | None = None,
    seed: int = 0,
) -> dict[str, Any]:
    """Effect of the preferred-posture criterion: a biased and an unbiased learner.

    Both learn from the same pseudo-random sinusoidal movement (as in case (a) of
    :func:`figure3_experiment`); then each tracks the figure-8 from ``theta0`` with
    learning off.

    Parameters
    ----------
    posture : array_like, shape (J,), optional
        Preferred posture (rad). Default: ``theta0 + N (0.3 d)``, ``d`` the unit vector
        of joints 2, 3 and 5 (rotating the elbow outwards), ``N`` the null-space projector
        of the true Jacobian at ``theta0``: a posture with the hand at the same place.
    posture_gain : float
        ``alpha`` (1/s) of :class:`LearnedInverseKinematics`.
    (others as in :func:`figure3_experiment`)

    Returns
    -------
    dict
        ``rms_m`` (biased learner), ``rms_unbiased_m``, ``posture`` (J,),
        ``posture_distance_biased_rad`` / ``_unbiased_rad`` / ``_reference_rad`` (mean
        ``|theta - posture|`` over the test; the reference is the same criterion with the
        true Jacobian, :class:`JacobianPseudoInverse`), ``runs`` (the three
        :class:`TrackingRun`).
    """
    th0 = as_float_array("theta0", theta0, ndim=1)
    J = kinematics.n_joints
    if posture is None:
        d = np.zeros(J)
        d[[i for i in (1, 2, 4) if i < J]] = [-1.0, 1.0, 1.0][: min(3, J - 1)]
        Jm = kinematics.jacobian(th0)
        d = d - np.linalg.pinv(Jm) @ (Jm @ d)
        posture = th0 + 0.3 * d / np.linalg.norm(d)
    posture = as_float_array("posture", posture, ndim=1)
    rng = np.random.default_rng(seed)
    t_rand = np.arange(0.0, random_minutes * 60.0 + random_dt / 2, random_dt)
    amp = joint_box(th0, random_half_range, kinematics.lower, kinematics.upper)
    theta_rand, _ = sinusoidal_joint_motion(t_rand, center=th0, amplitude=amp, rng=rng)
    out: dict[str, Any] = {"posture": posture, "runs": {}}
    for label, p in (("biased", posture), ("unbiased", None)):
        learner = LearnedInverseKinematics(
            J, posture=p, posture_gain=posture_gain, **dict(learner_params or {})
        )
        train_on_motion(kinematics, learner, theta_rand, dt=random_dt)
        run = track(
            kinematics,
            learner,
            path,
            theta0=th0,
            duration=test_cycles * path.period,
            dt=dt,
            gain=gain,
        )
        out["runs"][label] = run
        out[f"posture_distance_{label}_rad"] = float(
            np.mean(np.linalg.norm(run.theta - posture, axis=1))
        )
    ref = track(
        kinematics,
        JacobianPseudoInverse(kinematics, posture=posture, posture_gain=posture_gain),
        path,
        theta0=th0,
        duration=test_cycles * path.period,
        dt=dt,
        gain=gain,
    )
    out["runs"]["reference"] = ref
    out["posture_distance_reference_rad"] = float(
        np.mean(np.linalg.norm(ref.theta - posture, axis=1))
    )
    out["rms_m"] = out["runs"]["biased"].rms()
    out["rms_unbiased_m"] = out["runs"]["unbiased"].rms()
    return out
