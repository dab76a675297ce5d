"""The shipped MuJoCo humanoid tennis scene: the model, its joint sets and named parts.

The model is ``data/humanoid.xml`` (shipped as ``dmp_lwppr.data``): a 70 kg, 1.75 m
humanoid with a welded pelvis and 32 hinge joints (ctrl = joint torque in N m), a racket
in the right hand (site ``racket_center`` at the string-bed centre, geom
``racket_strings`` colliding with the ball), a free tennis ball ``ball`` (57 g, r = 33 mm)
and an ITF court with a net (:mod:`dmp_lwppr.tennis.court`). World frame: z up, the
player faces +x, its right is -y.

The simulation of the scene lives beside this module and its names stay reachable here
(``from dmp_lwppr.sim import humanoid as sim; sim.run_trajectory``):
:mod:`dmp_lwppr.sim.tracking` (:func:`run_trajectory`, :class:`SimResult`,
:class:`Contact`), :mod:`dmp_lwppr.sim.ball_scene` (:class:`BallLaunch`,
:func:`launch_ball`, :func:`ballistic_state`) and :mod:`dmp_lwppr.sim.render`
(:func:`render_frames`, :func:`pose_strip`, :func:`write_png`).
"""

from __future__ import annotations

import importlib
import importlib.resources
import warnings
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from dmp_lwppr.sim import control
from dmp_lwppr.sim.configuration import Configuration

if TYPE_CHECKING:  # pragma: no cover
    from dmp_lwppr.sim.ball_scene import BallLaunch, ballistic_state, launch_ball
    from dmp_lwppr.sim.render import pose_strip, render_frames, write_png
    from dmp_lwppr.sim.results import Contact, SimResult
    from dmp_lwppr.sim.tracking import desired_on_grid, run_trajectory

__all__ = [
    "MODEL_FILE", "ARM_JOINTS", "TORSO_JOINTS", "RACKET_SITE", "STRINGS_GEOM", "BALL_BODY",
    "BALL_RADIUS", "GRAVITY", "PARKED_BALL", "model_path", "load_humanoid",
    "arm_joint_names", "site_position", "inverse_dynamics", "pd_gains",
    "BallLaunch", "ballistic_state", "launch_ball", "Contact", "SimResult",
    "desired_on_grid", "run_trajectory", "pose_strip", "render_frames", "write_png",
]  # fmt: skip

MODEL_FILE = "humanoid.xml"

#: The right arm, proximal to distal (3 shoulder, elbow, forearm rotation, 2 wrist).
ARM_JOINTS: tuple[str, ...] = (
    "r_shoulder_flex",
    "r_shoulder_abd",
    "r_shoulder_rot",
    "r_elbow",
    "r_forearm_rot",
    "r_wrist_flex",
    "r_wrist_dev",
)
#: The trunk joints (lumbar flexion, lateral bend, axial rotation).
TORSO_JOINTS: tuple[str, ...] = ("torso_flex", "torso_bend", "torso_rot")

RACKET_SITE = "racket_center"
STRINGS_GEOM = "racket_strings"
BALL_BODY = "ball"
BALL_RADIUS = 0.033
GRAVITY = np.array([0.0, 0.0, -9.81])
#: Where a ball that takes no part is parked (m, world frame): far beside the player.
PARKED_BALL = (0.0, 50.0, 1.0)

#: Names defined in the simulation modules beside this one, reachable from here.
_MOVED = {
    "BallLaunch": "dmp_lwppr.sim.ball_scene",
    "ballistic_state": "dmp_lwppr.sim.ball_scene",
    "launch_ball": "dmp_lwppr.sim.ball_scene",
    "Contact": "dmp_lwppr.sim.results",
    "SimResult": "dmp_lwppr.sim.results",
    "desired_on_grid": "dmp_lwppr.sim.tracking",
    "run_trajectory": "dmp_lwppr.sim.tracking",
    "pose_strip": "dmp_lwppr.sim.render",
    "render_frames": "dmp_lwppr.sim.render",
    "write_png": "dmp_lwppr.sim.render",
}


def __getattr__(name: str) -> Any:
    """The names of :data:`_MOVED`, imported on first use (their modules import this one)."""
    source = _MOVED.get(name)
    if source is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(source), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_MOVED))


def model_path() -> str:
    """Absolute path of the shipped MJCF file ``humanoid.xml``."""
    return str(importlib.resources.files("dmp_lwppr.data").joinpath(MODEL_FILE))


def load_humanoid() -> mujoco.MjModel:
    """Load the humanoid tennis scene from the shipped ``data/humanoid.xml``.

    Returns
    -------
    mujoco.MjModel
        Timestep 1 ms; 32 actuated hinge joints (qpos 0..31, one motor each, ctrl = torque
        in N m, in the order of :func:`joint_names`) followed by the ball's free joint
        (qpos 32..38, qvel 32..37).
    """
    return mujoco.MjModel.from_xml_path(model_path())


# ----------------------------------------------------------------------------------------
# joint vectors
# ----------------------------------------------------------------------------------------


def arm_joint_names() -> tuple[str, ...]:
    """The seven right-arm joints, shoulder to wrist (see :data:`ARM_JOINTS`)."""
    return ARM_JOINTS


def site_position(
    model: mujoco.MjModel,
    qpos: np.ndarray,
    site: str = RACKET_SITE,
    *,
    data: mujoco.MjData | None = None,
) -> np.ndarray:
    """World position of a site (forward kinematics), in m.

    Parameters
    ----------
    qpos : ndarray, shape (nq,) or (M, nq)
    site : str
        Site name (default the racket's string-bed centre).
    data : mujoco.MjData, optional
        Scratch data to reuse (its qpos is overwritten).

    Returns
    -------
    ndarray, shape (3,) or (M, 3)
    """
    cfg = Configuration(model) if data is None else Configuration.of_data(model, data)
    q = np.atleast_2d(np.asarray(qpos, dtype=float))
    out = np.empty((q.shape[0], 3))
    for i, row in enumerate(q):
        cfg.update(row)
        out[i] = cfg.site_position(site)
    return out[0] if np.ndim(qpos) == 1 else out


def inverse_dynamics(model: mujoco.MjModel, q: Any, qd: Any, qdd: Any) -> np.ndarray:
    """Joint torques that produce given accelerations, contacts and joint limits excluded.

    :func:`dmp_lwppr.sim.control.inverse_dynamics` on an
    :func:`~dmp_lwppr.sim.control.unconstrained` copy of ``model``:
    ``tau = M(q) qdd + c(q, qd) - qfrc_passive(q, qd)`` (rigid-body dynamics incl.
    armature, gravity, Coriolis, joint damping).

    Parameters
    ----------
    q, qd, qdd : ndarray, shape (T, nq) / (T, nv) / (T, nv)
        Positions (rad, and the ball's free joint), velocities, accelerations.

    Returns
    -------
    ndarray, shape (T, nv)
        Generalised forces (N m for hinges).
    """
    q, qd, qdd = np.atleast_2d(q), np.atleast_2d(qd), np.atleast_2d(qdd)
    return control.inverse_dynamics(control.unconstrained(model), q, qd, qdd)


def pd_gains(
    model: mujoco.MjModel, qpos: np.ndarray, *, omega: float = 60.0, zeta: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """Deprecated: use :func:`dmp_lwppr.sim.control.pd_gains` (Hz, returns ``PDGains``).

    Per-dof gains over all ``nv`` dofs, ``Kp = M_ii w^2``, ``Kd = 2 zeta M_ii w``, with
    ``omega`` = ``w`` in rad/s (``frequency_hz = omega / (2 pi)`` in the new function,
    whose gains are those of the actuated joints).

    Returns
    -------
    kp, kd : ndarray, shape (nv,)
        N m / rad and N m s / rad.
    """
    warnings.warn(
        "dmp_lwppr.sim.humanoid.pd_gains(model, qpos, omega=w) is deprecated: use "
        "dmp_lwppr.sim.control.pd_gains(model, qpos, frequency_hz=w / (2 pi))",
        DeprecationWarning,
        stacklevel=2,
    )
    diag = np.diag(Configuration(model, qpos).inertia_matrix()).copy()
    return diag * omega**2, 2.0 * zeta * diag * omega
