r"""Least-squares identification of a rigid-body model (the classical baseline of paper 3.1).

The paper's learned inverse dynamics competes with "the estimated rigid body dynamics
model" ([25], An, Atkeson & Hollerbach): the joint torques of a rigid-body tree are linear
in the inertial parameters of its links, so these can be identified by least squares
from measured ``(q, qd, qdd, tau)``. This module builds that linear regressor with MuJoCo's
kinematics and identifies the parameters.

Parameters (per link ``b``, in the link's body frame, about its frame origin)
    ``phi_b = [m, h_x, h_y, h_z, I_xx, I_xy, I_xz, I_yy, I_yz, I_zz]`` with ``h = m c`` the
    first moment (``c`` the centre of mass) and ``I`` the rotational inertia about the
    origin, ``I = I_c + m (|c|^2 E - c c^T)``. A *link* is a body with joints together
    with the bodies welded to it (for the humanoid: the racket is part of the right
    hand). Per actuated joint ``j`` two more: an effective rotor inertia ``a_j`` and a
    viscous damping ``d_j`` (torque ``a_j qdd_j + d_j qd_j``).

Regressor (Newton-Euler, linear in ``phi``)
    With the link's angular velocity ``w``, angular acceleration ``al`` and the classical
    linear acceleration of its origin minus gravity ``a' = a - g``, all in the link frame,
    the wrench about the origin that moves the link is

        f = m a' + (al^x + w^x w^x) h,
        n = I al + w^x (I w) - a'^x h,

    (``v^x`` the cross-product matrix), i.e. ``[f; n] = Phi_b(w, al, a') phi_b`` with
    ``Phi_b`` 6 x 10. Rotated to the world frame and moved to the common reference
    point ``o`` of the tree (``n_o = n + (p_b - o) x f``), the generalised force of dof
    ``i`` is ``tau_i = sum_b A_bi s_i^T [n_o; f]`` with ``s_i`` MuJoCo's motion axis of
    dof ``i`` about ``o`` (``cdof``, [rot; lin]) and ``A_bi = 1`` if dof ``i`` moves link
    ``b``. So

        tau = Y(q, qd, qdd) phi,      Y = [ Y_links | diag(qdd) | diag(qd) ],

    exactly MuJoCo's ``mj_inverse`` (``M qdd + c + g - qfrc_passive`` without contacts
    and joint limits) at the true parameters (:func:`true_parameters`; tested). ``w, al``
    and ``a'`` come from ``cvel`` / ``cacc`` (``mj_rnePostConstraint``, whose world
    acceleration is ``-g``).

Identification (:func:`identify`)
    ``phi* = argmin_phi sum_k |Y_k phi - tau_k|^2 + mu |phi - phi_0|^2_S`` over samples
    ``k``, columns scaled to unit norm first (``S`` that scaling). The rigid tree hides
    combinations of parameters (the base parameters of a link rotating about a fixed
    axis, links that do not move in the data): ``mu`` (default a tiny ``1e-8`` relative
    to the largest eigenvalue of the scaled normal matrix) pulls exactly those
    unidentifiable directions to the prior ``phi_0`` (default 0: the minimum-norm
    least-squares solution) and leaves the identifiable ones at least squares.

On the simulated robot the measured ``qdd`` (velocity change over a 1 ms implicit step)
satisfies ``(M + h D) qdd = ...``: the identified ``a_j`` absorbs ``h d_j``, which the
"exact" ``mj_inverse`` model does not know.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from dmp_lwppr._validation import as_float_array
from dmp_lwppr.sim.configuration import Configuration
from dmp_lwppr.sim.model import actuated_joints, chain_dofs

__all__ = [
    "PARAMETER_NAMES",
    "RigidBodyRegressor",
    "true_parameters",
    "identify",
    "Identification",
    "IdentifiedFeedforward",
]

#: Names of the ten inertial parameters of a link, in the order of ``phi_b``.
PARAMETER_NAMES = ("m", "hx", "hy", "hz", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz")


def _skew(v: np.ndarray) -> np.ndarray:
    """Cross-product matrices of the rows of ``v`` (..., 3) -> (..., 3, 3)."""
    z = np.zeros(v.shape[:-1])
    x, y, w = v[..., 0], v[..., 1], v[..., 2]
    return np.stack(
        [np.stack([z, -w, y], -1), np.stack([w, z, -x], -1), np.stack([-y, x, z], -1)], -2
    )


def _inertia_map(v: np.ndarray) -> np.ndarray:
    """``L(v)`` (..., 3, 6) with ``I v = L(v) [Ixx, Ixy, Ixz, Iyy, Iyz, Izz]``."""
    z = np.zeros(v.shape[:-1])
    x, y, w = v[..., 0], v[..., 1], v[..., 2]
    return np.stack(
        [
            np.stack([x, y, w, z, z, z], -1),
            np.stack([z, x, z, y, w, z], -1),
            np.stack([z, z, x, z, y, w], -1),
        ],
        -2,
    )


def _moved_links(model: mujoco.MjModel, dofs: set[int]) -> list[int]:
    """Bodies with a joint among ``dofs``, all in one kinematic tree."""
    links = [
        b
        for b in range(1, model.nbody)
        if any(
            model.jnt_dofadr[j] in dofs
            for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b])
        )
    ]
    if not links:
        raise ValueError("model: no body is moved by an actuated joint")
    roots = {int(model.body_rootid[b]) for b in links}
    if len(roots) != 1:
        raise ValueError(f"model: the actuated joints move {len(roots)} trees, expected 1")
    return links


def _welded_members(model: mujoco.MjModel, links: list[int]) -> dict[int, list[int]]:
    """Per link, the bodies welded to it (no joints of their own), itself included."""
    owner = {}
    for b in range(1, model.nbody):
        c = b
        while c > 0 and model.body_jntnum[c] == 0:
            c = int(model.body_parentid[c])
        owner[b] = c
    return {b: [c for c in range(1, model.nbody) if owner[c] == b] for b in links}


class RigidBodyRegressor:
    """The linear regressor ``tau = Y(q, qd, qdd) phi`` of a MuJoCo model's actuated joints.

    Parameters
    ----------
    model : mujoco.MjModel
        Hinge / slide joints driven by ``motor`` actuators
        (:func:`dmp_lwppr.sim.model.actuated_joints`); the non-actuated
        coordinates are held at ``q_full`` (e.g. a free ball, which does not act on
        the actuated joints).
    q_full : array_like, shape (nq,), optional
        Values of the coordinates that are not actuated; default ``model.qpos0``.

    Attributes
    ----------
    links : tuple of int
        Body ids of the links (bodies with joints moved by an actuated dof).
    link_names : tuple of str
    n_params : int
        ``10 * len(links) + 2 * n`` (``n`` actuated joints).
    """

    def __init__(self, model: mujoco.MjModel, q_full: Any | None = None) -> None:
        self.model = model
        self._act = actuated_joints(model)
        q0 = model.qpos0 if q_full is None else as_float_array("q_full", q_full, ndim=1)
        self._cfg = Configuration(model, q0)
        self._data = self._cfg.data
        links = _moved_links(model, set(self._act.dof_ids.tolist()))
        self._root = int(model.body_rootid[links[0]])
        self.links = tuple(links)
        self.link_names = tuple(
            mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}" for b in links
        )
        # ancestry: A[l, k] = 1 if actuated dof k moves link l
        self._anc = np.array(
            [np.isin(self._act.dof_ids, chain_dofs(model, b)) for b in links], dtype=float
        )
        self._members = _welded_members(model, links)
        self.n_links = len(links)
        self.n_params = 10 * self.n_links + 2 * self._act.n

    @property
    def n_joints(self) -> int:
        """Number of actuated joints (rows of ``Y``)."""
        return self._act.n

    def _set(self, q: Any, qd: Any, qdd: Any) -> mujoco.MjData:
        d, a = self._data, self._act
        d.qpos[a.qpos_ids] = q
        d.qvel[:] = 0.0
        d.qacc[:] = 0.0
        d.qvel[a.dof_ids] = qd
        d.qacc[a.dof_ids] = qdd
        m = self.model
        self._cfg.update()
        mujoco.mj_comVel(m, d)
        mujoco.mj_rnePostConstraint(m, d)
        return d

    def _link_wrench_basis(self, d: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """``Phi0`` (L, 6, 10): per link, [n_o; f] in the world frame per unit parameter.

        Also returns ``S`` (n, 6), the motion axes ``cdof`` of the actuated dofs.
        """
        L = np.asarray(self.links)
        o = d.subtree_com[self._root]
        R = d.xmat[L].reshape(-1, 3, 3)  # world <- link
        p = d.xpos[L]
        r = p - o  # link origin relative to the reference point
        w_w = d.cvel[L, :3]
        v_o = d.cvel[L, 3:]
        al_w = d.cacc[L, :3]
        a_o = d.cacc[L, 3:]
        v_p = v_o + np.cross(w_w, r)
        a_p = a_o + np.cross(al_w, r) + np.cross(w_w, v_p)  # classical, includes -g
        Rt = np.transpose(R, (0, 2, 1))
        w = np.einsum("lij,lj->li", Rt, w_w)
        al = np.einsum("lij,lj->li", Rt, al_w)
        a = np.einsum("lij,lj->li", Rt, a_p)
        sw = _skew(w)
        Phi = np.zeros((len(L), 6, 10))
        # force: m a' + (al^x + w^x w^x) h
        Phi[:, 3:, 0] = a
        Phi[:, 3:, 1:4] = _skew(al) + sw @ sw
        # moment: I al + w^x I w - a'^x h
        Phi[:, :3, 1:4] = -_skew(a)
        Phi[:, :3, 4:] = _inertia_map(al) + sw @ _inertia_map(w)
        # to the world frame, moment about o
        Phi[:, :3] = R @ Phi[:, :3]
        Phi[:, 3:] = R @ Phi[:, 3:]
        Phi[:, :3] += np.cross(r[:, None, :], np.transpose(Phi[:, 3:], (0, 2, 1))).transpose(
            0, 2, 1
        )
        return Phi, d.cdof[self._act.dof_ids]

    def matrix(self, q: Any, qd: Any, qdd: Any) -> np.ndarray:
        """``Y`` (n, n_params) at one state: joint positions, velocities, accelerations (n,)."""
        d = self._set(q, qd, qdd)
        Phi, S = self._link_wrench_basis(d)
        n = self._act.n
        Yl = np.einsum("ij,ljk->ilk", S, Phi) * self._anc.T[:, :, None]
        Y = np.zeros((n, self.n_params))
        Y[:, : 10 * self.n_links] = Yl.reshape(n, -1)
        idx = np.arange(n)
        Y[idx, 10 * self.n_links + idx] = qdd
        Y[idx, 10 * self.n_links + n + idx] = qd
        return Y

    def torque(self, phi: np.ndarray, q: Any, qd: Any, qdd: Any) -> np.ndarray:
        """``Y(q, qd, qdd) phi`` (n,) without forming ``Y`` (the feedforward's fast path)."""
        d = self._set(q, qd, qdd)
        Phi, S = self._link_wrench_basis(d)
        nl, n = self.n_links, self._act.n
        W = Phi @ phi[: 10 * nl].reshape(nl, 10, 1)  # (L, 6, 1) wrench per link
        tau = np.einsum("ij,ij->i", S, self._anc.T @ W[:, :, 0])
        return tau + phi[10 * nl : 10 * nl + n] * qdd + phi[10 * nl + n :] * qd

    def matrices(self, Q: Any, QD: Any, QDD: Any) -> np.ndarray:
        """``Y`` of every sample, shape (N, n, n_params), for arrays (N, n)."""
        Q = as_float_array("Q", Q, ndim=2)
        QD = as_float_array("QD", QD, ndim=2)
        QDD = as_float_array("QDD", QDD, ndim=2)
        if not (Q.shape == QD.shape == QDD.shape and Q.shape[1] == self._act.n):
            raise ValueError(
                f"Q, QD, QDD: expected three arrays of shape (N, {self._act.n}), got "
                f"{Q.shape}, {QD.shape}, {QDD.shape}"
            )
        return np.stack([self.matrix(q, v, a) for q, v, a in zip(Q, QD, QDD, strict=True)])


def true_parameters(
    regressor: RigidBodyRegressor, model: mujoco.MjModel | None = None
) -> np.ndarray:
    """The parameters ``phi`` (n_params,) of a MuJoCo model in the regressor's layout.

    Link parameters from ``body_mass``, ``body_ipos``, ``body_iquat``, ``body_inertia``
    (the welded bodies of a link included), joint parameters from ``dof_armature`` and
    ``dof_damping``. ``model`` defaults to the regressor's (a perturbed copy, e.g.
    :func:`dmp_lwppr.sim.control.scaled_inertia_model`, gives its parameters).
    """
    m = regressor.model if model is None else model
    d = Configuration(m).data
    phi = np.zeros(regressor.n_params)
    E = np.eye(3)
    for li, b in enumerate(regressor.links):
        R_l, p_l = d.xmat[b].reshape(3, 3), d.xpos[b]
        mass, h, I_o = 0.0, np.zeros(3), np.zeros((3, 3))
        for c in regressor._members[b]:
            mc = float(m.body_mass[c])
            com = R_l.T @ (d.xipos[c] - p_l)
            Ri = R_l.T @ d.ximat[c].reshape(3, 3)
            Ic = Ri @ np.diag(m.body_inertia[c]) @ Ri.T
            mass += mc
            h += mc * com
            I_o += Ic + mc * (com @ com * E - np.outer(com, com))
        phi[10 * li : 10 * li + 10] = [
            mass, *h, I_o[0, 0], I_o[0, 1], I_o[0, 2], I_o[1, 1], I_o[1, 2], I_o[2, 2]
        ]  # fmt: skip
    act = regressor._act
    k = 10 * regressor.n_links
    phi[k : k + act.n] = m.dof_armature[act.dof_ids]
    phi[k + act.n :] = m.dof_damping[act.dof_ids]
    return phi


@dataclass
class Identification:
    """Result of :func:`identify`.

    Attributes
    ----------
    phi : ndarray, shape (n_params,)
        Identified parameters.
    rank : int
        Numerical rank of the (scaled) regressor: the identifiable combinations.
    n_samples : int
    residual_rms : float
        RMS of ``Y phi - tau`` over the training samples and joints (Nm).
    """

    phi: np.ndarray
    rank: int
    n_samples: int
    residual_rms: float


def _normal_equations(
    regressor: RigidBodyRegressor, Q: np.ndarray, QD: Any, QDD: Any, TAU: np.ndarray, chunk: int
) -> tuple[np.ndarray, np.ndarray, float]:
    """``Y^T Y`` (P, P), ``Y^T tau`` (P,) and ``tau^T tau``, accumulated in blocks."""
    P = regressor.n_params
    G = np.zeros((P, P))
    g = np.zeros(P)
    tt = 0.0
    for i in range(0, len(Q), chunk):
        sl = slice(i, i + chunk)
        Y = regressor.matrices(Q[sl], np.asarray(QD)[sl], np.asarray(QDD)[sl]).reshape(-1, P)
        t = TAU[sl].reshape(-1)
        G += Y.T @ Y
        g += Y.T @ t
        tt += float(t @ t)
    return G, g, tt


def identify(
    regressor: RigidBodyRegressor,
    Q: Any,
    QD: Any,
    QDD: Any,
    TAU: Any,
    *,
    prior: Any | None = None,
    mu: float = 1e-8,
    rank_tol: float = 1e-9,
    chunk: int = 500,
) -> Identification:
    """Least-squares identification ``min |Y phi - tau|^2 + mu |phi - phi_0|^2_S``.

    Parameters
    ----------
    regressor : RigidBodyRegressor
    Q, QD, QDD : array_like, shape (N, n)
        Measured joint positions (rad), velocities (rad/s), accelerations (rad/s^2).
    TAU : array_like, shape (N, n)
        Torques applied at those samples (Nm).
    prior : array_like, shape (n_params,), optional
        ``phi_0`` for the unidentifiable directions; default 0 (minimum norm).
    mu : float, default 1e-8
        Ridge weight, relative to the largest eigenvalue of the column-scaled normal
        matrix ``S Y^T Y S`` (``S`` = 1 / column norms).
    rank_tol : float, default 1e-9
        Eigenvalues below ``rank_tol`` times the largest count as not identifiable (for
        :attr:`Identification.rank`).
    chunk : int, default 500
        Samples per block of the normal equations (memory).

    Returns
    -------
    Identification
    """
    TAU = as_float_array("TAU", TAU, ndim=2)
    Q = as_float_array("Q", Q, ndim=2)
    if TAU.shape != Q.shape:
        raise ValueError(f"TAU: expected shape {Q.shape}, got {TAU.shape}")
    if not (np.isfinite(mu) and mu >= 0):
        raise ValueError(f"mu: must be >= 0, got {mu!r}")
    P = regressor.n_params
    G, g, tt = _normal_equations(regressor, Q, QD, QDD, TAU, chunk)
    s = np.sqrt(np.diag(G))
    s[s == 0] = 1.0
    Gs = G / np.outer(s, s)
    gs = g / s
    phi0 = np.zeros(P) if prior is None else as_float_array("prior", prior, ndim=1) * s
    ev = np.linalg.eigvalsh(Gs)
    lam = mu * ev[-1]
    x = np.linalg.solve(Gs + lam * np.eye(P), gs + lam * phi0)
    phi = x / s
    res2 = tt - 2 * phi @ g + phi @ G @ phi
    n_rows = TAU.size
    return Identification(
        phi=phi,
        rank=int(np.sum(ev > rank_tol * ev[-1])),
        n_samples=len(Q),
        residual_rms=float(np.sqrt(max(res2, 0.0) / n_rows)),
    )


class IdentifiedFeedforward:
    """Feedforward ``tau_ff = Y(q, qd, qdd) phi`` of an identified rigid-body model.

    Parameters
    ----------
    regressor : RigidBodyRegressor
    phi : array_like, shape (n_params,)
    name : str, default "identified_rigid_body"
    """

    def __init__(
        self, regressor: RigidBodyRegressor, phi: Any, *, name: str = "identified_rigid_body"
    ) -> None:
        self.regressor = regressor
        self.phi = as_float_array("phi", phi, ndim=1)
        if self.phi.shape != (regressor.n_params,):
            raise ValueError(f"phi: expected shape ({regressor.n_params},), got {self.phi.shape}")
        self.name = name

    def __call__(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        return self.regressor.torque(self.phi, q, qd, qdd)
