"""The paper's experiments on the humanoid, and synthetic demonstration suites.

- :mod:`.inverse_dynamics`: section 3.1 (Figure 2), on-line learning of the torques;
- :mod:`.inverse_kinematics`: section 3.2 (Figure 3), learning the inverse kinematics
  within the receptive fields of the forward model;
- :mod:`.synthetic`: the demonstration suites of ``benchmarks/primitive.py``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from dmp_lwppr._compat import lazy_exports

_EXPORTS = {
    "LearnedInverseKinematics": ".inverse_kinematics",
}
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

if TYPE_CHECKING:  # pragma: no cover
    from .inverse_kinematics import LearnedInverseKinematics
