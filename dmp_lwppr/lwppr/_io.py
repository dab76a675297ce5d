"""HDF5 layout of an LWPPR model (file kind ``lwppr``; schema in ``docs/formats.md``).

A group holds the parameters (attributes of ``params/``; arrays as datasets under it;
``<name>_is_none`` for None), ``fitted``, and for a fitted model its dimensions, the
normalisation in use (``state_norm_in``, ``state_norm_u``, ``state_norm_out``) and per
output a group ``output_<o>`` with attribute ``K`` and the first K rows of ``C, MM, V, S,
CC`` (:class:`~dmp_lwppr.lwppr._model.RFSet`; with ``local_model="incremental_pls"``
``CC`` has shape (K, 0, 0) and the projections ``PL`` (K, NPL, max(d_u, 8)) follow), so a
loaded model predicts and keeps training exactly as the saved one. Files without the
parameter ``local_model`` load with ``"moments"``. Schema-1 files (no metric traces, no ``V_BLO`` row,
no state norms) load with the parameter values they were trained with.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import h5py
import numpy as np

from dmp_lwppr.lwppr import _kernels as kr
from dmp_lwppr.lwppr import _params
from dmp_lwppr.lwppr._model import RFSet, share_equal
from dmp_lwppr.recording import _h5

if TYPE_CHECKING:  # pragma: no cover
    from dmp_lwppr.lwppr.regressor import LWPPR

#: 2: parameters ``metric_error`` and ``max_rfs``, and the effective normalisation
#: (``state_norm_in``, ``state_norm_u``, ``state_norm_out``) of a fitted model. Files of
#: version 1 load with ``metric_error="hat"`` (their training rule).
LWPPR_SCHEMA_VERSION = 2


def write_group(model: LWPPR, group: h5py.Group) -> None:
    """Write ``model`` (parameters and training state) into an empty HDF5 group."""
    pg = group.create_group("params")
    for name in _params.PARAM_NAMES:
        v = getattr(model, name)
        if v is None:
            pg.attrs[name + "_is_none"] = True
        elif name in _params.ARRAY_PARAMS:
            pg.create_dataset(name, data=np.asarray(v, dtype=float))
        elif name in _params.BOOL_PARAMS:
            pg.attrs[name] = bool(v)
        elif name in _params.INT_PARAMS:
            pg.attrs[name] = np.int64(v)
        elif name in _params.STR_PARAMS:
            pg.attrs[name] = str(v)
        else:
            pg.attrs[name] = float(v)
    group.attrs["fitted"] = model.is_fitted
    if not model.is_fitted:
        return
    group.attrs["n_features_in"] = np.int64(model.n_features_in_)
    group.attrs["n_regression_inputs"] = np.int64(model.n_regression_inputs_)
    group.attrs["n_outputs"] = np.int64(model.n_outputs_)
    group.attrs["split"] = bool(model.split_)
    group.attrs["y1d"] = bool(model._y1d)
    group.attrs["n_em_iter"] = np.int64(model.n_em_iter_)
    group.create_dataset("state_norm_in", data=model._norm_in)
    group.create_dataset("state_norm_u", data=model._norm_u)
    group.create_dataset("state_norm_out", data=model._norm_out)
    for o, rs in enumerate(model._sets):
        g = group.create_group(f"output_{o}")
        g.attrs["K"] = np.int64(rs.K)
        for name in RFSet.ARRAYS:
            if name == "PL" and rs.PL.shape[1] == 0:
                continue  # the moments model has no projection statistics
            g.create_dataset(name, data=getattr(rs, name)[: rs.K])


def read_params(pg: h5py.Group) -> dict[str, Any]:
    """The constructor parameters stored in group ``params`` (schema 1 or 2)."""
    params: dict[str, Any] = {}
    for name in _params.PARAM_NAMES:
        if name in _params.SCHEMA1_VALUES and name not in pg.attrs:
            params[name] = _params.SCHEMA1_VALUES[name]  # a schema-1 file
        elif name + "_is_none" in pg.attrs:
            params[name] = None
        elif name in _params.ARRAY_PARAMS:
            a = _h5.read_array(pg, name)
            params[name] = float(a) if a.ndim == 0 else a
        elif name in _params.BOOL_PARAMS:
            params[name] = _h5.read_scalar(pg, name, bool)
        elif name in _params.INT_PARAMS:
            params[name] = _h5.read_scalar(pg, name, int)
        elif name in _params.STR_PARAMS:
            params[name] = _h5.read_scalar(pg, name, str)
        else:
            params[name] = _h5.read_scalar(pg, name, float)
    return params


def _read_norms(group: h5py.Group, dims: tuple[int, int, int]) -> list[np.ndarray]:
    """``state_norm_in`` (d_x,), ``state_norm_u`` (d_u,), ``state_norm_out`` (n_out,)."""
    label = _h5.file_label(group)
    norms = []
    for name, n in zip(("state_norm_in", "state_norm_u", "state_norm_out"), dims, strict=True):
        a = _h5.read_array(group, name, shape=(n,))
        if not (np.all(np.isfinite(a)) and np.all(a > 0)):
            raise _h5.FileFormatError(
                f"{label}: {group.name}/{name} must be positive and finite, got {a!r}"
            )
        norms.append(np.asarray(a, dtype=float))
    return norms


def _read_padded(g: h5py.Group, name: str, shape: tuple[int, ...], old: int) -> np.ndarray:
    """Dataset ``name`` of ``shape``, or of a schema-1 file (axis 1 of length ``old``, the
    missing rows or columns filled with zeros)."""
    a = _h5.read_array(g, name)
    old_shape = shape[:1] + (old,) + shape[2:]
    if a.shape == old_shape:
        pad = np.zeros(shape[:1] + (shape[1] - old,) + shape[2:])
        return np.concatenate([a, pad], axis=1)
    if a.shape != shape:
        raise _h5.FileFormatError(
            f"{_h5.file_label(g)}: dataset {g.name}/{name} has shape {a.shape}, expected {shape}"
        )
    return a


def _read_rfset(g: h5py.Group, rs: RFSet, dx: int, du: int) -> None:
    """Fill ``rs`` from group ``output_<o>``."""
    K = _h5.read_scalar(g, "K", int)
    if K < 0:
        raise _h5.FileFormatError(
            f"{_h5.file_label(g)}: attribute {g.name}@K is {K}, expected >= 0"
        )
    C = _h5.read_array(g, "C", shape=(K, 2, dx))
    MM = _h5.read_array(g, "MM", shape=(K, 4, dx, dx))
    V = _read_padded(g, "V", (K, kr.NV, du), kr.NV_SCHEMA1)  # schema 1: no V_BLO
    S = _read_padded(g, "S", (K, kr.NS), kr.NS_SCHEMA1)  # schema 1: no metric traces
    CC = _h5.read_array(g, "CC", shape=(K,) + rs.CC.shape[1:])
    rs.reserve(max(K, 1))
    rs.C[:K], rs.MM[:K], rs.V[:K], rs.S[:K], rs.CC[:K] = C, MM, V, S, CC
    if rs.PL.shape[1] > 0:  # local_model="incremental_pls": its projections
        rs.PL[:K] = _h5.read_array(g, "PL", shape=(K,) + rs.PL.shape[1:])
    rs.K = K


def read_state(model: LWPPR, group: h5py.Group) -> None:
    """Restore the training state of a fitted model written by :func:`write_group`."""
    label = _h5.file_label(group)
    dx = _h5.read_scalar(group, "n_features_in", int)
    du = _h5.read_scalar(group, "n_regression_inputs", int)
    n_out = _h5.read_scalar(group, "n_outputs", int)
    if dx < 1 or du < 1 or n_out < 1:
        raise _h5.FileFormatError(
            f"{label}: {group.name} has dimensions d_x={dx}, d_u={du}, n_out={n_out}"
        )
    try:
        model._init_model(dx, du, n_out, _h5.read_scalar(group, "split", bool))
    except ValueError as exc:
        raise _h5.FileFormatError(f"{label}: {group.name}/params: {exc}") from None
    model._y1d = _h5.read_scalar(group, "y1d", bool)
    model.n_em_iter_ = _h5.read_scalar(group, "n_em_iter", int)
    if "metric_error" in group["params"].attrs:  # schema 2 (schema 1 used the given norms)
        model._set_norms(*_read_norms(group, (dx, du, n_out)))
    for o, rs in enumerate(model._sets):
        _read_rfset(_h5.require_group(group, f"output_{o}"), rs, dx, du)
    if model.shared_rfs and n_out > 1:  # one RF set, written once per output
        try:
            share_equal(model._sets)
        except ValueError as exc:
            raise _h5.FileFormatError(f"{label}: {group.name}: {exc}") from None
    model._pcache = None
    model._n_uncached = 0
