"""rerun visualisation of dmp_lwppr: demonstrations, primitives, rollouts, MuJoCo scenes.

- :func:`write_recording`: write an ``.rrd`` file from objects in memory;
- :func:`view_file` (:mod:`.view`): the same from a demonstration / primitive / rollout
  HDF5 file, optionally opened in the viewer;
- :class:`SceneReplay` (:mod:`.replay`): a MuJoCo model moving along a ``qpos`` series,
  drawn by :mod:`.scene` (geometry in :mod:`.geometry`) in the 3-D view.

Entity paths: joints under ``/joints/<name>/...``, canonical states under
``/canonical/...``, receptive fields under ``/lwppr/...``, the scene under ``/world/...``
(see :mod:`dmp_lwppr.viz.series` and :mod:`dmp_lwppr.viz.scene`), all on the time line
``time`` in seconds. Open a recording with ``rerun FILE.rrd``.
"""

from .recording import TIMELINE, write_recording
from .scene import SceneReplay
from .view import rerun_executable, view_file

__all__ = ["SceneReplay", "TIMELINE", "rerun_executable", "view_file", "write_recording"]
