"""Import a demonstration from a NumPy ``.npz`` archive, without unpickling anything.

Only the arrays of :data:`NPZ_ARRAYS` are read. Before any member is decompressed,
:func:`_check_npz_headers` reads the zip directory and each ``.npy`` header: the size an
array declares (shape times item size) must fit the limit and the member's declared
uncompressed size, so a zip bomb is refused by what it declares.
"""

from __future__ import annotations

import os
import zipfile
from collections.abc import Sequence

import numpy as np

from . import _files
from ._h5fields import FileFormatError
from ._import import _as_demo, _check_float_array, _require_file
from .demonstration import Demonstration

__all__ = ["NPZ_ARRAYS", "from_npz"]


#: Arrays :func:`from_npz` reads; other members of the archive are never decompressed.
NPZ_ARRAYS = ("t", "positions", "joint_names", "units", "velocities")


def from_npz(
    path: str | os.PathLike[str], *, units: str | Sequence[str] = "rad", name: str = "demo"
) -> Demonstration:
    """Import a demonstration from a NumPy ``.npz`` archive.

    Parameters
    ----------
    path : str or os.PathLike
        Archive with arrays ``t`` (N,) in seconds and ``positions`` (N, J); optional
        ``joint_names`` (J,) of strings (default ``q0, q1, ...``), ``velocities`` (N, J)
        and ``units`` (J,) of strings (overrides ``units``). Object arrays are refused
        (nothing is unpickled).
    units : str or sequence of str, default "rad", keyword-only
        Unit of the joints when the archive has no ``units`` array.
    name : str, default "demo", keyword-only
        Name of the demonstration.

    Returns
    -------
    Demonstration

    Raises
    ------
    FileFormatError
        If the archive is unreadable, lacks an array, or holds invalid values.
    """
    label = _require_file(path)
    _check_npz_headers(label)
    try:
        with np.load(label, allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in NPZ_ARRAYS if k in npz.files}
            members = list(npz.files)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError, RuntimeError) as exc:
        raise FileFormatError(f"{label}: not a readable .npz archive: {exc}") from None
    except Exception as exc:  # zlib.error and other decompression failures
        if type(exc).__module__ in ("zlib", "zipfile"):
            raise FileFormatError(f"{label}: not a readable .npz archive: {exc}") from None
        raise
    for key in ("t", "positions"):
        if key not in arrays:
            raise FileFormatError(
                f"{label}: array {key!r} is missing (it holds: {', '.join(sorted(members))})"
            )
        _check_float_array(label, key, arrays[key])
    pos = arrays["positions"]
    n_joints = 1 if pos.ndim == 1 else (pos.shape[1] if pos.ndim == 2 else -1)
    if "joint_names" in arrays:
        jn = arrays["joint_names"]
        if jn.dtype.kind not in "US" or jn.ndim != 1:
            raise FileFormatError(
                f"{label}: array 'joint_names' must be 1-D strings, got {jn.dtype} {jn.shape}"
            )
        joint_names = [v.decode() if isinstance(v, bytes) else str(v) for v in jn.tolist()]
    else:
        joint_names = [f"q{i}" for i in range(max(n_joints, 0))]
    if "units" in arrays:
        un = arrays["units"]
        if un.dtype.kind not in "US" or un.ndim > 1:
            raise FileFormatError(f"{label}: array 'units' must be strings, got {un.dtype}")
        units = str(un) if un.ndim == 0 else [str(u) for u in un.tolist()]
    vel = arrays.get("velocities")
    if vel is not None:
        _check_float_array(label, "velocities", vel)
    return _as_demo(
        label,
        t=arrays["t"],
        positions=pos,
        joint_names=joint_names,
        units=units,
        velocities=vel,
        source=os.path.basename(label),
        metadata={"imported_from": "npz"},
        name=name,
    )


def _check_npz_headers(label: str) -> None:
    """Refuse an archive whose arrays declare more than the limit, before decompressing.

    Reads only the zip directory and each ``.npy`` header (shape and type): the array
    (shape times item size) must fit the limit and the member's declared size.
    """
    try:
        with zipfile.ZipFile(label) as zf:
            infos = {i.filename: i for i in zf.infolist()}
            total = 0.0
            for key in NPZ_ARRAYS:
                info = infos.get(key + ".npy")
                if info is None:
                    continue
                _files.check_bytes(label, f"array {key!r}", float(info.file_size),
                                   what="declares (uncompressed)")  # fmt: skip
                with zf.open(info) as fp:
                    version = np.lib.format.read_magic(fp)
                    read_header = (
                        np.lib.format.read_array_header_1_0
                        if version == (1, 0)
                        else np.lib.format.read_array_header_2_0
                    )
                    shape, _, dtype = read_header(fp)
                nbytes = float(np.prod([float(d) for d in shape])) * dtype.itemsize
                _files.check_bytes(label, f"array {key!r} of shape {shape}", nbytes,
                                   what="declares")  # fmt: skip
                if nbytes > info.file_size:
                    raise FileFormatError(
                        f"{label}: array {key!r} declares shape {shape} of {dtype} "
                        f"({nbytes:.4g} bytes) but the archive holds {info.file_size} bytes"
                    )
                total += nbytes
            _files.check_bytes(label, "its arrays", total, what="declare")
    except FileFormatError:
        raise
    except ValueError as exc:  # LimitError, a bad header
        msg = str(exc)
        raise FileFormatError(msg if msg.startswith(label) else f"{label}: {msg}") from None
    except (OSError, EOFError, zipfile.BadZipFile, KeyError, RuntimeError) as exc:
        raise FileFormatError(f"{label}: not a readable .npz archive: {exc}") from None
    except Exception as exc:  # zlib.error and other decompression failures
        if type(exc).__module__ in ("zlib", "zipfile"):
            raise FileFormatError(f"{label}: not a readable .npz archive: {exc}") from None
        raise
