"""Primitive files: HDF5 of kind ``primitive``, schema 2 (schema 1 is read too).

Layout (``docs/formats.md``): root attrs ``tau``, ``n_demo_samples``; ``/demo_t`` (N,);
``/joint_names``; group ``/constants`` with one attribute per constant of
:data:`dmp_lwppr.primitive.constants.CONSTANTS` (``"none"`` for None; schema 1 lacks
``ends``, ``phase_input``, ``rf_density``, read as ``"free"``, ``"s"``, None); group
``/joints`` with datasets ``start, goal, canonical_goal, amplitude, range_of_motion``
(J,), ``policy`` (strings) and, with RF density maps, ``density_lo, density_step`` (J,)
and ``density`` (J, G); group ``/regressor_params`` (attrs); ``/regressors/<j>`` each an
embedded LWPPR (``write_group``).
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

import numpy as np

from dmp_lwppr.primitive.constants import POLICIES, read_constants, write_constants
from dmp_lwppr.recording import _h5

if TYPE_CHECKING:  # pragma: no cover
    from dmp_lwppr.primitive.dmp import Primitive

PRIMITIVE_SCHEMA_VERSION = 2
_JOINT_ARRAYS = ("start", "goal", "canonical_goal", "range_of_motion")


def save_primitive(prim: Primitive, path: str | os.PathLike[str]) -> None:
    """Write ``prim`` to ``path`` atomically (see the module docstring for the layout)."""
    with _h5.atomic_write(path, "primitive", PRIMITIVE_SCHEMA_VERSION) as f:
        f.attrs["tau"] = prim.tau
        f.attrs["n_demo_samples"] = np.int64(prim.demo_t.shape[0])
        f.create_dataset("demo_t", data=prim.demo_t)
        _h5.write_strings(f, "joint_names", prim.joint_names)
        write_constants(f.create_group("constants"), prim.params)
        jg = f.create_group("joints")
        jg.create_dataset("start", data=prim.y0)
        jg.create_dataset("goal", data=prim.goal)
        jg.create_dataset("canonical_goal", data=prim.canonical_goal)
        jg.create_dataset("amplitude", data=prim.amplitude)
        jg.create_dataset("range_of_motion", data=prim.range_of_motion)
        _h5.write_strings(jg, "policy", prim.policies)
        if prim.density is not None:
            jg.create_dataset("density_lo", data=prim.density[0])
            jg.create_dataset("density_step", data=prim.density[1])
            jg.create_dataset("density", data=prim.density[2])
        rp = f.create_group("regressor_params")
        for k, v in prim.params["regressor"].items():
            if v is not None:  # None means the LWPPR default
                rp.attrs[k] = v
        rg = f.create_group("regressors")
        for j, reg in enumerate(prim.regressors):
            reg.write_group(rg.create_group(str(j)))


def read_primitive(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The keyword arguments of :class:`~dmp_lwppr.primitive.dmp.Primitive` stored in
    ``path``.

    Raises
    ------
    dmp_lwppr.FileFormatError
        If the file is missing, of another kind or version, or inconsistent; the message
        names the file and the field.
    """
    from dmp_lwppr.lwppr.regressor import LWPPR

    with _h5.open_for_reading(path, "primitive", (1, PRIMITIVE_SCHEMA_VERSION)) as f:
        label = os.fspath(path)
        names = _h5.read_strings(f, "joint_names")
        nj = len(names)
        demo_t = _read_demo_t(f, label)
        params = read_constants(_h5.require_group(f, "constants"), label)
        jg = _h5.require_group(f, "joints")
        arrays = {n: _h5.read_array(jg, n, shape=(nj,)) for n in _JOINT_ARRAYS}
        policies = _read_policies(jg, label, names)
        if np.any(arrays["canonical_goal"] == arrays["start"]):
            raise _h5.FileFormatError(
                f"{label}: dataset '/joints/canonical_goal' equals the start"
            )
        density = None if params["rf_density"] is None else _read_density(jg, label, nj)
        rp = _h5.require_group(f, "regressor_params")
        params["regressor"] = {k: _attr_value(v) for k, v in rp.attrs.items()}
        rg = _h5.require_group(f, "regressors")
        regressors = [LWPPR.read_group(_h5.require_group(rg, str(j))) for j in range(nj)]
    return {
        "joint_names": names, "y0": arrays["start"], "goal": arrays["goal"],
        "canonical_goal": arrays["canonical_goal"],
        "range_of_motion": arrays["range_of_motion"], "policies": policies,
        "demo_t": demo_t, "params": params, "regressors": regressors, "density": density,
    }  # fmt: skip


def _attr_value(v: Any) -> Any:
    """An HDF5 attribute as a plain Python value (str for bytes, scalars unwrapped)."""
    if isinstance(v, bytes):
        return v.decode()
    return v.item() if hasattr(v, "item") else v


def _read_demo_t(f: Any, label: str) -> np.ndarray:
    demo_t = _h5.read_array(f, "demo_t", ndim=1)
    n_demo = _h5.read_scalar(f, "n_demo_samples", int)
    if demo_t.shape[0] != n_demo or n_demo < 2 or np.any(np.diff(demo_t) <= 0):
        raise _h5.FileFormatError(
            f"{label}: dataset '/demo_t' must be {n_demo} increasing times, got shape "
            f"{demo_t.shape}"
        )
    return demo_t


def _read_policies(jg: Any, label: str, names: list[str]) -> list[str]:
    policies = _h5.read_strings(jg, "policy", length=len(names))
    for j, pol in enumerate(policies):
        if pol not in POLICIES:
            raise _h5.FileFormatError(
                f"{label}: dataset '/joints/policy' has {pol!r} for joint {names[j]!r}, "
                f"expected one of {POLICIES}"
            )
    return policies


def _read_density(jg: Any, label: str, nj: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    values = _h5.read_array(jg, "density", ndim=2)
    if values.shape[0] != nj or values.shape[1] < 2:
        raise _h5.FileFormatError(
            f"{label}: dataset '/joints/density' must be ({nj}, G >= 2), got {values.shape}"
        )
    lo = _h5.read_array(jg, "density_lo", shape=(nj,))
    step = _h5.read_array(jg, "density_step", shape=(nj,))
    if np.any(np.diff(values, axis=1) <= 0) or not np.all(step > 0):
        raise _h5.FileFormatError(
            f"{label}: dataset '/joints/density' must increase along each row "
            "and '/joints/density_step' be positive"
        )
    return lo, step, values
