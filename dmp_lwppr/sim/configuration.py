"""One owner of a MuJoCo model, its data and its kinematics, in the manner of mink.

A :class:`Configuration` holds ``model`` and ``data``; :meth:`Configuration.update` sets
the joint positions and runs the kinematics once (``mj_kinematics``, then ``mj_comPos``
so that Jacobians are valid). Every query then reads the same state:

    x_site = data.site_xpos[site]                       (m, world frame)
    J_site = d x_site / d qvel                          (3 x nv, ``mj_jacSite``)
    J_rot  = d omega_site / d qvel                      (3 x nv, ``mj_jacSite``)
    v_site = J_site qvel                                (m/s)
    M(q)   = the joint-space inertia matrix             (nv x nv, ``mj_fullM``)

:meth:`Configuration.of_data` wraps the data of a running simulation instead (after
``mj_step1`` its kinematics are those of the current state).
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from dmp_lwppr._validation import as_float_array
from dmp_lwppr.sim.model import site_id

__all__ = ["Configuration"]


class Configuration:
    """Model, data and the kinematics at one joint configuration.

    Parameters
    ----------
    model : mujoco.MjModel
    q : array_like, shape (nq,), optional
        Initial joint positions; default ``model.qpos0``.

    Examples
    --------
    >>> import mujoco
    >>> xml = '''<mujoco><worldbody><body><joint name="a" type="hinge" axis="0 0 1"/>
    ...   <geom size=".1"/><site name="tip" pos="1 0 0"/></body></worldbody></mujoco>'''
    >>> cfg = Configuration(mujoco.MjModel.from_xml_string(xml))
    >>> cfg.update([np.pi / 2])
    >>> np.round(cfg.site_position("tip"), 6)
    array([0., 1., 0.])
    >>> np.round(cfg.site_jacobian("tip"), 6)
    array([[-1.],
           [ 0.],
           [ 0.]])
    """

    def __init__(self, model: mujoco.MjModel, q: Any | None = None) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self._jacp = np.zeros((3, model.nv))
        self._inertia_valid = False
        self.update(q)

    @classmethod
    def of_data(cls, model: mujoco.MjModel, data: mujoco.MjData) -> Configuration:
        """Wrap existing ``data`` (e.g. a simulation's) without running the kinematics.

        The queries read ``data`` as it is: the caller keeps its kinematics current
        (``mj_step1``, ``mj_forward``, or :meth:`update`).

        Parameters
        ----------
        model : mujoco.MjModel
        data : mujoco.MjData
            Data of ``model``, shared (not copied).

        Returns
        -------
        Configuration
        """
        cfg = cls.__new__(cls)
        cfg.model, cfg.data = model, data
        cfg._jacp = np.zeros((3, model.nv))
        cfg._inertia_valid = False
        return cfg

    @property
    def q(self) -> np.ndarray:
        """Joint positions, shape (nq,) (a copy)."""
        return self.data.qpos.copy()

    def update(self, q: Any | None = None) -> None:
        """Set the joint positions (default: keep them) and run the kinematics.

        Parameters
        ----------
        q : array_like, shape (nq,), optional
        """
        if q is not None:
            qv = as_float_array("q", q, ndim=1)
            if qv.shape != (self.model.nq,):
                raise ValueError(f"q: expected shape ({self.model.nq},), got {qv.shape}")
            self.data.qpos[:] = qv
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)
        self._inertia_valid = False

    def site_position(self, site: str | int) -> np.ndarray:
        """World position of a site (m), shape (3,) (a copy)."""
        return self.data.site_xpos[site_id(self.model, site)].copy()

    def site_rotation(self, site: str | int) -> np.ndarray:
        """Rotation matrix of a site frame in the world frame, shape (3, 3) (a copy)."""
        return self.data.site_xmat[site_id(self.model, site)].reshape(3, 3).copy()

    def site_jacobian(self, site: str | int, dofs: Any | None = None) -> np.ndarray:
        """Translational Jacobian ``d x_site / d qvel``, shape (3, nv) or (3, len(dofs))."""
        mujoco.mj_jacSite(self.model, self.data, self._jacp, None, site_id(self.model, site))
        jac = self._jacp.copy()
        return jac if dofs is None else jac[:, np.asarray(dofs, dtype=int)]

    def site_rotation_jacobian(self, site: str | int, dofs: Any | None = None) -> np.ndarray:
        """Rotational Jacobian ``d omega_site / d qvel``, shape (3, nv) or (3, len(dofs))."""
        jacr = np.zeros((3, self.model.nv))
        mujoco.mj_jacSite(self.model, self.data, None, jacr, site_id(self.model, site))
        return jacr if dofs is None else jacr[:, np.asarray(dofs, dtype=int)]

    def site_velocity(self, site: str | int, qvel: Any | None = None) -> np.ndarray:
        """Linear velocity of a site ``J_site qvel`` (m/s), shape (3,).

        Parameters
        ----------
        site : str or int
        qvel : array_like, shape (nv,), optional
            Joint velocities; default ``data.qvel``.
        """
        v = self.data.qvel if qvel is None else as_float_array("qvel", qvel, ndim=1)
        return self.site_jacobian(site) @ v

    def inertia_matrix(self) -> np.ndarray:
        """Joint-space inertia matrix ``M(q)`` (with armature), shape (nv, nv)."""
        if not self._inertia_valid:
            mujoco.mj_crb(self.model, self.data)
            self._inertia_valid = True
        full = np.zeros((self.model.nv, self.model.nv))
        mujoco.mj_fullM(self.model, self.data, full)
        return full
