"""The MuJoCo layer: the humanoid model, its kinematics, control and simulation.

- :mod:`.model`: names and indices (joints, sites, actuated joints), errors that list
  the valid names;
- :mod:`.configuration`: :class:`Configuration`, the one owner of model, data and
  kinematics (site positions, Jacobians, velocities, inertia matrix);
- :mod:`.ik`: :func:`solve_ik`, weighted damped least-squares inverse kinematics;
- :mod:`.control`: :func:`pd_gains`, :func:`inverse_dynamics` and the feedforward
  torque models;
- :mod:`.humanoid`: the shipped humanoid tennis scene, its joint sets and named parts;
- :mod:`.ball_scene`: ballistic ball launches;
- :mod:`.tracking`: the tracking of a trajectory (:func:`run_trajectory`), ball contact;
- :mod:`.render`: offscreen frames and pose strips, PNG files;
- :mod:`.identification`: least-squares identification of the rigid-body parameters;
- :mod:`.filmstrip`: the showcase's labelled filmstrip.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from dmp_lwppr._compat import lazy_exports

_EXPORTS = {
    "Configuration": ".configuration",
    "UnknownNameError": ".model",
    "solve_ik": ".ik",
    "PDGains": ".control",
    "pd_gains": ".control",
    "ARM_JOINTS": ".humanoid",
    "load_humanoid": ".humanoid",
    "BallLaunch": ".ball_scene",
    "launch_ball": ".ball_scene",
    "SimResult": ".results",
    "run_trajectory": ".tracking",
}
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, legacy=(".humanoid",))

if TYPE_CHECKING:  # pragma: no cover
    from .ball_scene import BallLaunch, launch_ball
    from .configuration import Configuration
    from .control import PDGains, pd_gains
    from .humanoid import ARM_JOINTS, load_humanoid
    from .ik import solve_ik
    from .model import UnknownNameError
    from .results import SimResult
    from .tracking import run_trajectory
