"""The simulated arm of the inverse kinematics experiment (paper section 3.2).

:class:`ArmKinematics` is a chain of ``J`` hinge joints of a MuJoCo model and an end
effector (a site or a body origin); the other joints stay at ``qpos0``. It gives the
direct kinematics and, for the reference controller and the tests only, its Jacobian:

    x = f(theta)                       (3,), m, world frame (``Configuration.update``)
    J(theta) = d x / d theta           (3, J), m/rad (``mj_jacSite`` / ``mj_jacBody``)

:func:`humanoid_right_arm` is the paper's set-up: the humanoid's 7-DoF right arm, the
hand site ``r_grip``, its start posture and a figure-8 in front of the body;
:func:`joint_box` bounds an excitation amplitude by the joint ranges.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from dmp_lwppr._validation import as_float_array
from dmp_lwppr.experiments.tasks import Figure8Task

if TYPE_CHECKING:  # pragma: no cover
    import mujoco

    from dmp_lwppr.sim.configuration import Configuration

# MuJoCo is imported when an arm is built: importing the experiment's names stays light.

__all__ = [
    "HAND_SITE",
    "START_POSTURE_DEG",
    "ArmKinematics",
    "humanoid_right_arm",
    "joint_box",
]

#: End effector: the grip site in the right palm (``r_hand`` body, 0.085 m below the wrist
#: joints), so that all seven joints move it.
HAND_SITE = "r_grip"
#: Posture at the start of every figure-8 (deg, order of ``sim.ARM_JOINTS``): upper
#: arm forward and slightly out, elbow bent; the hand is in front of the right shoulder.
START_POSTURE_DEG = (45.0, 15.0, 10.0, 80.0, 0.0, 0.0, 0.0)


def _hinge_joints(
    model: mujoco.MjModel, names: Sequence[str]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """qpos and dof addresses and ranges (rad; ``+-pi`` if unlimited) of hinge joints."""
    import mujoco

    from dmp_lwppr.sim.model import object_id

    qadr, dadr, lo, hi = [], [], [], []
    for n in names:
        jid = object_id(model, "joint", n, what="joint_names")
        if model.jnt_type[jid] != mujoco.mjtJoint.mjJNT_HINGE:
            raise ValueError(f"joint_names: joint {n!r} is not a hinge joint")
        qadr.append(int(model.jnt_qposadr[jid]))
        dadr.append(int(model.jnt_dofadr[jid]))
        limited = bool(model.jnt_limited[jid])
        lo.append(float(model.jnt_range[jid, 0]) if limited else -np.pi)
        hi.append(float(model.jnt_range[jid, 1]) if limited else np.pi)
    return np.array(qadr), np.array(dadr), np.array(lo), np.array(hi)


class ArmKinematics:
    """Kinematics of a chain of hinge joints of a MuJoCo model, and its end effector.

    Other joints stay at the model's ``qpos0``. Positions come from
    :meth:`Configuration.update <dmp_lwppr.sim.configuration.Configuration.update>`;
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

    Raises
    ------
    UnknownNameError
        For a joint, site or body name that is not in the model (listing the valid ones).
    ValueError
        For a joint that is not a hinge, no joint, or not exactly one end effector.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        joint_names: Sequence[str],
        *,
        site: str | None = None,
        body: str | None = None,
    ) -> None:
        from dmp_lwppr.sim.configuration import Configuration
        from dmp_lwppr.sim.model import object_id

        names = tuple(str(n) for n in joint_names)
        if not names:
            raise ValueError("joint_names: must not be empty")
        self._qadr, self._dadr, self.lower, self.upper = _hinge_joints(model, names)
        if (site is None) == (body is None):
            raise ValueError("site, body: give exactly one end effector")
        if site is not None:
            self._oid = object_id(model, "site", site)
            self.end_effector: str = site
        else:
            assert body is not None
            self._oid = object_id(model, "body", body)
            self.end_effector = body
        self._is_site = site is not None
        self.joint_names = names
        self.config: Configuration = Configuration(model)
        self._q = np.array(model.qpos0, dtype=float)
        self._jacp = np.zeros((3, model.nv))

    @property
    def model(self) -> mujoco.MjModel:
        """The MuJoCo model."""
        return self.config.model

    @property
    def data(self) -> mujoco.MjData:
        """The MuJoCo data at the last posture set."""
        return self.config.data

    @property
    def n_joints(self) -> int:
        """Number of controlled joints J."""
        return len(self.joint_names)

    @property
    def qpos_indices(self) -> np.ndarray:
        """Indices (J,) of the controlled joints in ``qpos``."""
        return self._qadr.copy()

    def _set(self, theta: np.ndarray) -> None:
        self._q[self._qadr] = theta
        self.config.update(self._q)

    def _pos(self) -> np.ndarray:
        src = self.data.site_xpos if self._is_site else self.data.xpos
        return np.array(src[self._oid])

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
        if self._is_site:
            return self.config.site_jacobian(self._oid, self._dadr)
        import mujoco

        mujoco.mj_jacBody(self.model, self.data, self._jacp, None, self._oid)
        return self._jacp[:, self._dadr]

    def clip(self, theta: np.ndarray) -> np.ndarray:
        """Clip joint angles to the joint ranges (rad)."""
        return np.clip(theta, self.lower, self.upper)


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
    from dmp_lwppr.sim.humanoid import ARM_JOINTS, load_humanoid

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
