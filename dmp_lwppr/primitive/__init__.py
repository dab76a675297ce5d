"""Movement primitives: one copy of the dynamical system of eq. (9) per joint.

- :mod:`.canonical`: the canonical system (phase ``s``, goal tracker ``r``, scaling
  ``v``, ``x``) shared by the joints;
- :mod:`.dmp`: :class:`Primitive`, fitted in one shot from a demonstration, its forcing
  terms ``f(s, v)`` LWPPR regressors localised in the phase;
- :mod:`.constants`: :class:`PrimitiveConstants`, the one list of the primitive's
  constants (defaults, meaning, validation, file storage, CLI flags);
- :mod:`.forcing`: the receptive-field tables, phase warp and RF density maps;
- :mod:`.learning`: the learning targets of a demonstration;
- :mod:`.state`: :class:`PrimitiveState`, streaming integration;
- :mod:`.storage`: primitive files (HDF5);
- :mod:`.trajectory`: :class:`Trajectory`, what a primitive produces;
- :mod:`.derivatives`: smoothing and differentiation of recorded samples.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from dmp_lwppr._compat import lazy_exports

_EXPORTS = {
    "CanonicalSystem": ".canonical",
    "Primitive": ".dmp",
    "PrimitiveConstants": ".constants",
    "PrimitiveState": ".state",
    "ForcingTable": ".forcing",
    "reproduction_errors": ".learning",
    "Trajectory": ".trajectory",
}
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, legacy=(".dmp",))

if TYPE_CHECKING:  # pragma: no cover
    from .canonical import CanonicalSystem
    from .constants import PrimitiveConstants
    from .dmp import Primitive
    from .forcing import ForcingTable
    from .learning import reproduction_errors
    from .state import PrimitiveState
    from .trajectory import Trajectory
