"""The MuJoCo layer: the humanoid model, its kinematics, control and simulation.

- :mod:`.model`: names and indices (joints, sites, actuated joints), errors that list
  the valid names;
- :mod:`.configuration`: :class:`Configuration`, the one owner of model, data and
  kinematics (site positions, Jacobians, inertia matrix);
- :mod:`.ik`: :func:`solve_ik`, damped least-squares inverse kinematics;
- :mod:`.control`: :func:`pd_gains` and the feedforward torque models;
- :mod:`.humanoid`: the shipped humanoid, its tennis scene and the tracking of a
  trajectory (:func:`run_trajectory`);
- :mod:`.identification`: least-squares identification of the rigid-body parameters;
- :mod:`.filmstrip`: offscreen rendering of a run into a filmstrip image.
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
    "SimResult": ".humanoid",
    "load_humanoid": ".humanoid",
    "run_trajectory": ".humanoid",
}
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, legacy=(".humanoid",))

if TYPE_CHECKING:  # pragma: no cover
    from .configuration import Configuration
    from .control import PDGains, pd_gains
    from .humanoid import ARM_JOINTS, SimResult, load_humanoid, run_trajectory
    from .ik import solve_ik
    from .model import UnknownNameError
