"""dmp_lwppr: one-shot imitation of movement primitives learned with LWPPR.

The public API is re-exported here; the sub-packages mirror the paper and the product:

- :mod:`dmp_lwppr.lwppr`: :class:`LWPPR`, the locally weighted probabilistic projection
  regressor (paper section 2);
- :mod:`dmp_lwppr.primitive`: :class:`Primitive`, one copy of the dynamical system of
  eq. (9) per joint, its :class:`CanonicalSystem` and the :class:`Trajectory` it produces;
- :mod:`dmp_lwppr.recording`: :class:`Demonstration` and the HDF5 file plumbing;
- :mod:`dmp_lwppr.sim`: the MuJoCo humanoid, its kinematics, control and simulation;
- :mod:`dmp_lwppr.tennis`: the forehand showcase (court, ball, teacher, planner);
- :mod:`dmp_lwppr.experiments`: the paper's sections 3.1 and 3.2 on the humanoid;
- :mod:`dmp_lwppr.cli`: the ``dmp-lwppr`` command line; :mod:`dmp_lwppr.viz`: rerun.

The 0.1 module paths (``dmp_lwppr.regressor``, ``dmp_lwppr.trajectory``, ...) still
import, with a :class:`DeprecationWarning` (see :mod:`dmp_lwppr._compat`).

Names are imported lazily, so ``import dmp_lwppr`` stays fast and does not load MuJoCo
or rerun until they are used.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from dmp_lwppr import _compat

__version__ = "0.1.0"

# public name -> module that defines it
_EXPORTS: dict[str, str] = {
    "FileFormatError": ".recording._h5fields",
    "Trajectory": ".primitive.trajectory",
    "LWPPR": ".lwppr.regressor",
    "LocalModels": ".lwppr.regressor",
    "CanonicalSystem": ".primitive.canonical",
    "Primitive": ".primitive.dmp",
    "PrimitiveState": ".primitive.state",
    "PrimitiveConstants": ".primitive.constants",
    "Demonstration": ".recording.demonstration",
    "LearnedInverseKinematics": ".experiments.ik_learner",
}

_compat.install()

__all__ = ["__version__", *_EXPORTS]

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from dmp_lwppr.experiments.ik_learner import LearnedInverseKinematics
    from dmp_lwppr.lwppr.regressor import LWPPR, LocalModels
    from dmp_lwppr.primitive.canonical import CanonicalSystem
    from dmp_lwppr.primitive.constants import PrimitiveConstants
    from dmp_lwppr.primitive.dmp import Primitive
    from dmp_lwppr.primitive.state import PrimitiveState
    from dmp_lwppr.primitive.trajectory import Trajectory
    from dmp_lwppr.recording._h5fields import FileFormatError
    from dmp_lwppr.recording.demonstration import Demonstration


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'dmp_lwppr' has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
