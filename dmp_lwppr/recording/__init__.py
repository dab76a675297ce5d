"""Recorded demonstrations and the file plumbing every reader and writer shares.

- :mod:`.demonstration`: :class:`Demonstration` (validated by :mod:`._checks`);
- :mod:`.store`: the ``demonstration`` HDF5 layout, :func:`save_demonstrations` and
  :func:`load_demonstrations`;
- :mod:`.csv_import`, :mod:`.npz_import`, :mod:`.h5_import`: :func:`from_csv`,
  :func:`from_npz`, :func:`from_h5` (shared input checks in :mod:`._import`);
- :mod:`._h5`: the HDF5 header, the atomic writer and the checked openers, built on
  :mod:`._h5scan` (no links, no external storage, bounded sizes) and :mod:`._h5fields`
  (typed field readers, :class:`FileFormatError`);
- :mod:`._files`: sets of outputs committed together (:class:`~._files.OutputSet`),
  re-exporting :mod:`._limits` (the resource limit, input checks) and :mod:`._atomic`
  (output paths and modes, the one atomic single-file write ``atomic_path``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from dmp_lwppr._compat import lazy_exports

_EXPORTS = {
    "DEMONSTRATION_SCHEMA_VERSION": ".store",
    "Demonstration": ".demonstration",
    "from_csv": ".csv_import",
    "from_h5": ".h5_import",
    "from_npz": ".npz_import",
    "load_demonstrations": ".store",
    "save_demonstrations": ".store",
    "FileFormatError": "._h5fields",
}
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, legacy=(".demonstration",))

if TYPE_CHECKING:  # pragma: no cover
    from ._h5fields import FileFormatError
    from .csv_import import from_csv
    from .demonstration import Demonstration
    from .h5_import import from_h5
    from .npz_import import from_npz
    from .store import DEMONSTRATION_SCHEMA_VERSION, load_demonstrations, save_demonstrations
