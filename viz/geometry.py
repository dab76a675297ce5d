"""MuJoCo geometry as rerun archetypes: pure functions of a model and a ``qpos`` series.

- :func:`forward_kinematics`: world poses of every body and site per frame
  (``mj_kinematics``), :class:`Kinematics`;
- :func:`geom_shape`: a geom's shape in its own frame (``Boxes3D``, ``Capsules3D``,
  ``Ellipsoids3D``, ``Cylinders3D``, ``Mesh3D``; a plane is a thin box of half-thickness
  :data:`PLANE_HALF_THICKNESS` whose top face is the plane, a height field a mesh of its
  top surface, :func:`hfield_mesh`, elevation ``data * size[2]``), coloured by
  :func:`geom_rgba`;
- :func:`mesh_vertex_normals`: area-weighted vertex normals, ``n_v = sum over faces f
  containing v of (p1 - p0) x (p2 - p0)``, normalised;
- :func:`wxyz_to_xyzw`: MuJoCo's quaternion order ``(w, x, y, z)`` to rerun's ``(x, y, z, w)``.

Units: metres.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
import rerun as rr

#: Half-size used for an infinite MuJoCo plane (``size`` 0), in units of the model extent.
INFINITE_PLANE_EXTENT = 2.0
#: Half-thickness of the flat box that stands for a plane, in metres.
PLANE_HALF_THICKNESS = 5e-4

_GEOM_NAMES = {
    int(mujoco.mjtGeom.mjGEOM_PLANE): "plane",
    int(mujoco.mjtGeom.mjGEOM_HFIELD): "hfield",
    int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
    int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule",
    int(mujoco.mjtGeom.mjGEOM_ELLIPSOID): "ellipsoid",
    int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinder",
    int(mujoco.mjtGeom.mjGEOM_BOX): "box",
    int(mujoco.mjtGeom.mjGEOM_MESH): "mesh",
}


@dataclass
class Kinematics:
    """World poses along a ``qpos`` series (output of :func:`forward_kinematics`).

    Attributes
    ----------
    xpos : ndarray, shape (T, nbody, 3)
        Body origins in the world frame, metres.
    xquat : ndarray, shape (T, nbody, 4)
        Body orientations, MuJoCo order ``(w, x, y, z)``.
    site_xpos : ndarray, shape (T, nsite, 3)
        Site positions in the world frame, metres.
    """

    xpos: np.ndarray
    xquat: np.ndarray
    site_xpos: np.ndarray


def forward_kinematics(model: mujoco.MjModel, qpos: np.ndarray) -> Kinematics:
    """World poses of every body and site for each row of ``qpos`` (``mj_kinematics``).

    Parameters
    ----------
    model : mujoco.MjModel
    qpos : ndarray, shape (T, nq)

    Returns
    -------
    Kinematics
        Poses with a leading time axis of length T. Mocap bodies keep the model's
        default mocap pose.
    """
    qpos = np.asarray(qpos, dtype=float)
    data = mujoco.MjData(model)
    n = qpos.shape[0]
    xpos = np.empty((n, model.nbody, 3))
    xquat = np.empty((n, model.nbody, 4))
    site_xpos = np.empty((n, model.nsite, 3))
    for i in range(n):
        data.qpos[:] = qpos[i]
        mujoco.mj_kinematics(model, data)
        xpos[i] = data.xpos
        xquat[i] = data.xquat
        site_xpos[i] = data.site_xpos
    return Kinematics(xpos=xpos, xquat=xquat, site_xpos=site_xpos)


def wxyz_to_xyzw(q: np.ndarray) -> np.ndarray:
    """Reorder quaternions ``(..., 4)`` from MuJoCo ``(w, x, y, z)`` to rerun ``(x, y, z, w)``."""
    q = np.asarray(q, dtype=float)
    return np.concatenate([q[..., 1:4], q[..., :1]], axis=-1)


def mesh_vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals of a triangle mesh.

    Parameters
    ----------
    vertices : ndarray, shape (V, 3)
    faces : ndarray of int, shape (F, 3)

    Returns
    -------
    ndarray, shape (V, 3)
        Sum of the (area-scaled) normals of the faces around each vertex, normalised;
        zero for a vertex used by no face.
    """
    v = np.asarray(vertices, dtype=float)
    f = np.asarray(faces, dtype=np.int64)
    n_face = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    normals = np.zeros_like(v)
    for corner in range(3):
        np.add.at(normals, f[:, corner], n_face)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)


def hfield_mesh(model: mujoco.MjModel, hfield_id: int) -> tuple[np.ndarray, np.ndarray]:
    """Top surface of a MuJoCo height field as a triangle mesh in the geom frame.

    The field's ``nrow x ncol`` grid spans ``x in [-size0, size0]`` (columns) and
    ``y in [-size1, size1]`` (rows); elevation is ``data * size2``.

    Returns
    -------
    vertices : ndarray, shape (nrow * ncol, 3)
    faces : ndarray of uint32, shape (2 (nrow-1)(ncol-1), 3)
    """
    nrow, ncol = int(model.hfield_nrow[hfield_id]), int(model.hfield_ncol[hfield_id])
    sx, sy, sz, _ = model.hfield_size[hfield_id]
    adr = int(model.hfield_adr[hfield_id])
    elev = np.asarray(model.hfield_data[adr : adr + nrow * ncol]).reshape(nrow, ncol) * sz
    xs = np.linspace(-sx, sx, ncol)
    ys = np.linspace(-sy, sy, nrow)
    gx, gy = np.meshgrid(xs, ys)
    vertices = np.stack([gx.ravel(), gy.ravel(), elev.ravel()], axis=1)
    r, c = np.meshgrid(np.arange(nrow - 1), np.arange(ncol - 1), indexing="ij")
    i00 = (r * ncol + c).ravel()
    i01, i10, i11 = i00 + 1, i00 + ncol, i00 + ncol + 1
    faces = np.concatenate([np.stack([i00, i01, i11], 1), np.stack([i00, i11, i10], 1)])
    return vertices, faces.astype(np.uint32)


def _texture_mean_rgb(model: mujoco.MjModel, tex: int) -> np.ndarray:
    adr = int(model.tex_adr[tex])
    nch = int(model.tex_nchannel[tex])
    n = int(model.tex_width[tex]) * int(model.tex_height[tex]) * nch
    pixels = np.asarray(model.tex_data[adr : adr + n], dtype=float).reshape(-1, nch)
    if nch < 3:
        return np.repeat(pixels[:, :1].mean(axis=0), 3) / 255.0
    return pixels[:, :3].mean(axis=0) / 255.0


def geom_rgba(model: mujoco.MjModel, geom_id: int) -> np.ndarray:
    """Colour of a geom as uint8 RGBA.

    The geom's ``rgba``, or, if it has a material, the material's ``rgba`` times the mean
    colour of the material's RGB texture (rerun gets one flat colour per geom).
    """
    mat = int(model.geom_matid[geom_id])
    if mat < 0:
        rgba = np.asarray(model.geom_rgba[geom_id], dtype=float)
    else:
        rgba = np.array(model.mat_rgba[mat], dtype=float)
        texid = np.atleast_1d(model.mat_texid[mat])
        role = int(mujoco.mjtTextureRole.mjTEXROLE_RGB) if texid.shape[0] > 1 else 0
        tex = int(texid[role])
        if tex >= 0:
            rgba[:3] *= _texture_mean_rgb(model, tex)
    return np.clip(np.round(rgba * 255.0), 0, 255).astype(np.uint8)


def geom_type_name(model: mujoco.MjModel, geom_id: int) -> str:
    """MuJoCo geom type as a lower-case word (``box``, ``mesh``, ...; ``sdf`` etc. as is)."""
    gtype = int(model.geom_type[geom_id])
    return _GEOM_NAMES.get(gtype, mujoco.mjtGeom(gtype).name.removeprefix("mjGEOM_").lower())


def geom_shape(model: mujoco.MjModel, geom_id: int) -> Any | None:
    """The rerun archetype drawing one geom, in the geom's own frame.

    Sizes follow MuJoCo's conventions (``geom_size``): box half-sizes; sphere radius;
    capsule / cylinder radius and half-length along local z; ellipsoid semi-axes;
    plane half-extents (0 = infinite, drawn :data:`INFINITE_PLANE_EXTENT` model extents
    wide) drawn as a box of half-thickness :data:`PLANE_HALF_THICKNESS` whose top face is
    the plane; meshes from ``mesh_vert / mesh_face``; height fields as their surface.

    Returns
    -------
    rerun archetype or None
        None for a geom type rerun cannot draw (e.g. ``sdf``).
    """
    gtype = int(model.geom_type[geom_id])
    size = np.asarray(model.geom_size[geom_id], dtype=float)
    color = geom_rgba(model, geom_id)
    fill = rr.components.FillMode.Solid
    T = mujoco.mjtGeom
    if gtype == T.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[size], colors=[color], fill_mode=fill)
    if gtype == T.mjGEOM_SPHERE:
        return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=[color], fill_mode=fill)
    if gtype == T.mjGEOM_ELLIPSOID:
        return rr.Ellipsoids3D(half_sizes=[size], colors=[color], fill_mode=fill)
    if gtype == T.mjGEOM_CAPSULE:
        return rr.Capsules3D(
            lengths=[2.0 * size[1]],
            radii=[size[0]],
            translations=[[0.0, 0.0, -size[1]]],
            colors=[color],
            fill_mode=fill,
        )
    if gtype == T.mjGEOM_CYLINDER:
        return rr.Cylinders3D(
            lengths=[2.0 * size[1]], radii=[size[0]], colors=[color], fill_mode=fill
        )
    if gtype == T.mjGEOM_PLANE:
        default = INFINITE_PLANE_EXTENT * float(model.stat.extent)
        hx = size[0] if size[0] > 0 else default
        hy = size[1] if size[1] > 0 else default
        return rr.Boxes3D(
            half_sizes=[[hx, hy, PLANE_HALF_THICKNESS]],
            centers=[[0.0, 0.0, -PLANE_HALF_THICKNESS]],
            colors=[color],
            fill_mode=fill,
        )
    if gtype == T.mjGEOM_MESH:
        mesh = int(model.geom_dataid[geom_id])
        v0, nv = int(model.mesh_vertadr[mesh]), int(model.mesh_vertnum[mesh])
        f0, nf = int(model.mesh_faceadr[mesh]), int(model.mesh_facenum[mesh])
        vertices = np.asarray(model.mesh_vert[v0 : v0 + nv], dtype=float)
        faces = np.asarray(model.mesh_face[f0 : f0 + nf], dtype=np.uint32)
        return rr.Mesh3D(
            vertex_positions=vertices,
            triangle_indices=faces,
            vertex_normals=mesh_vertex_normals(vertices, faces),
            albedo_factor=color,
        )
    if gtype == T.mjGEOM_HFIELD:
        vertices, faces = hfield_mesh(model, int(model.geom_dataid[geom_id]))
        return rr.Mesh3D(
            vertex_positions=vertices,
            triangle_indices=faces,
            vertex_normals=mesh_vertex_normals(vertices, faces),
            albedo_factor=color,
        )
    return None
