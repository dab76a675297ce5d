"""dmp_lwppr: one-shot imitation of movement primitives learned with LWPPR.

The public API is re-exported here from private-by-convention modules, one per concept:

- :mod:`dmp_lwppr.regressor`: :class:`LWPPR`, the locally weighted probabilistic
  projection regressor (paper section 2);
- :mod:`dmp_lwppr.canonical`: the canonical system of equation (9) (``s, r, v, x``);
- :mod:`dmp_lwppr.primitive`: :class:`Primitive`, one copy of equation (9) per joint;
- :mod:`dmp_lwppr.trajectory`: :class:`Trajectory`, what a primitive produces;
- :mod:`dmp_lwppr.recording`: :class:`Demonstration` and its files;
- :mod:`dmp_lwppr.sim`: the MuJoCo humanoid and its tennis scene;
- :mod:`dmp_lwppr.cli`: the ``dmp-lwppr`` command line.

Names are imported lazily, so ``import dmp_lwppr`` stays fast and does not load MuJoCo
or rerun until they are used.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

# public name -> module that defines it
_EXPORTS: dict[str, str] = {
    "FileFormatError": "._h5",
    "Trajectory": ".trajectory",
    "LWPPR": ".regressor",
    "LocalModels": ".regressor",
    "CanonicalSystem": ".canonical",
    "Primitive": ".primitive",
    "PrimitiveState": ".primitive",
    "Demonstration": ".recording",
    "LearnedInverseKinematics": ".inverse_kinematics",
}

__all__ = ["__version__", *_EXPORTS]

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from ._h5 import FileFormatError
    from .canonical import CanonicalSystem
    from .inverse_kinematics import LearnedInverseKinematics
    from .primitive import Primitive, PrimitiveState
    from .recording import Demonstration
    from .regressor import LWPPR, LocalModels
    from .trajectory import Trajectory


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'dmp_lwppr' has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
