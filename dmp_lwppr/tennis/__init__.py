"""The tennis showcase: court, ball flight, ball machine, teacher, planner and rally.

- :mod:`.court`, :mod:`.ball`, :mod:`.machine`, :mod:`.restitution`: the scene and the
  ball's flight, bounce and racket impact;
- :mod:`.teacher`: the scripted forehand that records the demonstration;
- :mod:`.planner`, :mod:`.goals`, :mod:`.affine`, :mod:`.aim`: re-using the learned
  forehand for a new ball and an aimed landing spot;
- :mod:`.rally`, :mod:`.showcase`, :mod:`.summary`: the ``dmp-lwppr demo`` job and its
  figures.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from dmp_lwppr._compat import lazy_exports

_EXPORTS = {
    "plan_forehand": ".planner",
    "demo_path": ".showcase",
}
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, legacy=(".planner",))

if TYPE_CHECKING:  # pragma: no cover
    from .planner import plan_forehand
    from .showcase import demo_path
