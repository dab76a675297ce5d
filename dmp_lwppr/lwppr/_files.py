"""Files of an LWPPR model: HDF5 groups and files of kind ``lwppr`` (``docs/formats.md``).

:class:`ModelFiles` gives :class:`~dmp_lwppr.lwppr.regressor.LWPPR` its ``write_group``,
``read_group``, ``save`` and ``load``; the layout is :mod:`dmp_lwppr.lwppr._io`'s, the
atomic write and the checked opening :mod:`dmp_lwppr.recording._h5`'s.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, TypeVar, cast

import h5py

from dmp_lwppr.lwppr import _io
from dmp_lwppr.lwppr._io import LWPPR_SCHEMA_VERSION
from dmp_lwppr.recording import _h5

if TYPE_CHECKING:  # pragma: no cover
    from dmp_lwppr.lwppr.regressor import LWPPR

_M = TypeVar("_M", bound="ModelFiles")


class ModelFiles:
    """Writing and reading a whole model (parameters and training state)."""

    def write_group(self, group: h5py.Group) -> None:
        """Write the whole model (parameters and training state) into an HDF5 group.

        Layout in :mod:`dmp_lwppr.lwppr._io`: a loaded model predicts and keeps training
        exactly as this one.

        Parameters
        ----------
        group : h5py.Group
            An empty group (or file root) open for writing.
        """
        _io.write_group(cast("LWPPR", self), group)

    @classmethod
    def read_group(cls: type[_M], group: h5py.Group) -> _M:
        """Rebuild a model written by :meth:`write_group`.

        Raises
        ------
        FileFormatError
            Naming the file, the field and the value.
        """
        model = cls(**_io.read_params(_h5.require_group(group, "params")))
        if _h5.read_scalar(group, "fitted", bool):
            _io.read_state(cast("LWPPR", model), group)
        return model

    def save(self, path: str | os.PathLike[str]) -> None:
        """Save to an HDF5 file of kind ``lwppr`` (written atomically).

        Parameters
        ----------
        path : str or os.PathLike
        """
        with _h5.atomic_write(path, "lwppr", LWPPR_SCHEMA_VERSION) as f:
            self.write_group(f)

    @classmethod
    def load(cls: type[_M], path: str | os.PathLike[str]) -> _M:
        """Load a model saved by :meth:`save`.

        Raises
        ------
        FileFormatError
            If the file is missing, of another kind, or inconsistent.
        """
        with _h5.open_for_reading(path, "lwppr", (1, LWPPR_SCHEMA_VERSION)) as f:
            return cls.read_group(f)
