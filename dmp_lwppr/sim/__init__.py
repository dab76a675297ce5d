"""The MuJoCo layer: the humanoid model, its kinematics, control and simulation.

- :mod:`.humanoid`: loading the shipped humanoid, joint sets, PD and inverse-dynamics
  tracking of a trajectory (:func:`run_trajectory`);
- :mod:`.identification`: least-squares identification of the rigid-body parameters;
- :mod:`.filmstrip`: offscreen rendering of a run into a filmstrip image.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from dmp_lwppr._compat import lazy_exports

_EXPORTS = {
    "ARM_JOINTS": ".humanoid",
    "SimResult": ".humanoid",
    "load_humanoid": ".humanoid",
    "run_trajectory": ".humanoid",
}
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, legacy=(".humanoid",))

if TYPE_CHECKING:  # pragma: no cover
    from .humanoid import ARM_JOINTS, SimResult, load_humanoid, run_trajectory
