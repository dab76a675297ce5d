"""Recorded demonstrations and the file plumbing every reader and writer shares.

- :mod:`.demonstration`: :class:`Demonstration`, loaded from CSV, NPZ or HDF5 and saved
  as HDF5;
- :mod:`._h5`: the checked HDF5 reader (no links, no external storage, bounded sizes)
  and the schema-versioned atomic writer;
- :mod:`._files`: output paths, file modes and atomic, all-or-nothing output sets.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from dmp_lwppr._compat import lazy_exports

_EXPORTS = {
    "DEMONSTRATION_SCHEMA_VERSION": ".demonstration",
    "Demonstration": ".demonstration",
    "from_csv": ".demonstration",
    "from_h5": ".demonstration",
    "from_npz": ".demonstration",
    "load_demonstrations": ".demonstration",
    "save_demonstrations": ".demonstration",
    "FileFormatError": "._h5",
}
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, legacy=(".demonstration",))

if TYPE_CHECKING:  # pragma: no cover
    from ._h5 import FileFormatError
    from .demonstration import (
        DEMONSTRATION_SCHEMA_VERSION,
        Demonstration,
        from_csv,
        from_h5,
        from_npz,
        load_demonstrations,
        save_demonstrations,
    )
