"""Movement primitives: one copy of the dynamical system of eq. (9) per joint.

- :mod:`.canonical`: the canonical system (phase ``s``, goal tracker ``r``, scaling
  ``v``, ``x``) shared by the joints;
- :mod:`.dmp`: :class:`Primitive`, fitted in one shot from a demonstration, its forcing
  terms ``f(s, v)`` LWPPR regressors localised in the phase;
- :mod:`.trajectory`: :class:`Trajectory`, what a primitive produces;
- :mod:`.derivatives`: smoothing and differentiation of recorded samples.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from dmp_lwppr._compat import lazy_exports

_EXPORTS = {
    "CanonicalSystem": ".canonical",
    "Primitive": ".dmp",
    "PrimitiveState": ".dmp",
    "ForcingTable": ".dmp",
    "reproduction_errors": ".dmp",
    "Trajectory": ".trajectory",
}
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, legacy=(".dmp",))

if TYPE_CHECKING:  # pragma: no cover
    from .canonical import CanonicalSystem
    from .dmp import ForcingTable, Primitive, PrimitiveState, reproduction_errors
    from .trajectory import Trajectory
