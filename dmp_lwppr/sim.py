"""The MuJoCo humanoid tennis scene: model loading, joint vectors, tracking, ball, rendering.

The model is ``data/humanoid.xml`` (shipped as ``dmp_lwppr.data``): a 70 kg, 1.75 m
humanoid with a welded pelvis and 32 hinge joints, a racket in the right hand (site
``racket_center`` at the string-bed centre), a free tennis ball ``ball`` and a court.
"""

from __future__ import annotations

import importlib.resources

import mujoco

MODEL_FILE = "humanoid.xml"


def model_path() -> str:
    """Absolute path of the shipped MJCF file ``humanoid.xml``."""
    return str(importlib.resources.files("dmp_lwppr.data").joinpath(MODEL_FILE))


def load_humanoid() -> mujoco.MjModel:
    """Load the humanoid tennis scene from the shipped ``data/humanoid.xml``.

    Returns
    -------
    mujoco.MjModel
        Timestep 1 ms; 32 actuated hinge joints (ctrl = joint torque in N m) followed by
        the ball's free joint (qpos 7, qvel 6).
    """
    return mujoco.MjModel.from_xml_path(model_path())
