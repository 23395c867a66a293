"""Triangle meshes of a MuJoCo model, merged per body and expressed in the body frame.

Built once per model (:func:`body_meshes`); a frame then only needs the body poses
(``data.xpos``, ``data.xmat`` or ``data.xquat``) to place them (:func:`posed_vertices`).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import mujoco
import numpy as np
import trimesh

_DEFAULT_RGBA = np.array([0.5, 0.5, 0.5, 1.0])  # MuJoCo's default geom rgba
_SPHERE_SUBDIVISIONS = 2  # icosphere: 162 vertices
_ROUND_SECTIONS = 24  # segments around capsules and cylinders

_cache: weakref.WeakKeyDictionary[mujoco.MjModel, dict[tuple[int, ...], dict[int, BodyMesh]]]
_cache = weakref.WeakKeyDictionary()


@dataclass(frozen=True, kw_only=True)
class BodyMesh:
    """The visual geoms of one body, merged into one triangle mesh in the body frame.

    Attributes:
        body_id: MuJoCo body id.
        name: MuJoCo body name (``body_<id>`` when unnamed).
        vertices: (V, 3) float32 vertex positions in the body frame [m], read-only.
        faces: (F, 3) int32 vertex indices, counter-clockwise seen from outside, read-only.
        rgba: (4,) float32 colour in [0, 1]: that of the body's geom with the most faces.
        geom_ids: the MuJoCo geoms merged into this mesh.
    """

    body_id: int
    name: str
    vertices: np.ndarray
    faces: np.ndarray
    rgba: np.ndarray
    geom_ids: tuple[int, ...]

    def __repr__(self) -> str:
        return (
            f"BodyMesh({self.name!r}, id={self.body_id}, V={len(self.vertices)}, "
            f"F={len(self.faces)}, geoms={len(self.geom_ids)})"
        )

    @property
    def rgb_uint8(self) -> tuple[int, int, int]:
        """Colour as 0-255 integers (viser's convention)."""
        r, g, b = (round(255 * float(c)) for c in self.rgba[:3])
        return r, g, b


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def geom_rgba(model: mujoco.MjModel, geom_id: int) -> np.ndarray:
    """Colour (4,) of a geom as MuJoCo draws it: the material's when the geom keeps the default."""
    rgba = model.geom_rgba[geom_id]
    matid = int(model.geom_matid[geom_id])
    if matid >= 0 and np.allclose(rgba, _DEFAULT_RGBA):
        return model.mat_rgba[matid].astype(np.float32)
    return rgba.astype(np.float32)


def geom_mesh_local(model: mujoco.MjModel, geom_id: int) -> tuple[np.ndarray, np.ndarray] | None:
    """Vertices (V, 3) and faces (F, 3) of one geom in its own frame, or None if not drawable.

    Mesh geoms read ``mesh_vert`` / ``mesh_face`` (already scaled and centred by the compiler);
    boxes, spheres, ellipsoids, capsules and cylinders are tessellated with trimesh; planes,
    height fields and SDFs return None.
    """
    gtype = int(model.geom_type[geom_id])
    size = model.geom_size[geom_id]
    G = mujoco.mjtGeom
    if gtype == G.mjGEOM_MESH:
        mesh_id = int(model.geom_dataid[geom_id])
        v0, nv = int(model.mesh_vertadr[mesh_id]), int(model.mesh_vertnum[mesh_id])
        f0, nf = int(model.mesh_faceadr[mesh_id]), int(model.mesh_facenum[mesh_id])
        return model.mesh_vert[v0 : v0 + nv], model.mesh_face[f0 : f0 + nf]
    if gtype == G.mjGEOM_BOX:
        prim = trimesh.creation.box(extents=2.0 * size[:3])
    elif gtype == G.mjGEOM_SPHERE:
        prim = trimesh.creation.icosphere(subdivisions=_SPHERE_SUBDIVISIONS, radius=size[0])
    elif gtype == G.mjGEOM_ELLIPSOID:
        prim = trimesh.creation.icosphere(subdivisions=_SPHERE_SUBDIVISIONS, radius=1.0)
        prim.apply_scale(size[:3])
    elif gtype == G.mjGEOM_CAPSULE:  # size = (radius, half-length of the cylinder part)
        prim = trimesh.creation.capsule(
            height=2.0 * size[1], radius=size[0], count=[_ROUND_SECTIONS, _ROUND_SECTIONS]
        )
    elif gtype == G.mjGEOM_CYLINDER:  # size = (radius, half-length)
        prim = trimesh.creation.cylinder(
            radius=size[0], height=2.0 * size[1], sections=_ROUND_SECTIONS
        )
    else:
        return None
    return np.asarray(prim.vertices), np.asarray(prim.faces)


def _merge_body(model: mujoco.MjModel, body_id: int, geom_ids: list[int]) -> BodyMesh | None:
    verts: list[np.ndarray] = []
    faces: list[np.ndarray] = []
    kept: list[int] = []
    best_rgba, best_nf, offset = _DEFAULT_RGBA.astype(np.float32), -1, 0
    for g in geom_ids:
        local = geom_mesh_local(model, g)
        if local is None:
            continue
        v, f = local
        R = np.empty(9)
        mujoco.mju_quat2Mat(R, model.geom_quat[g])
        verts.append(v @ R.reshape(3, 3).T + model.geom_pos[g])  # geom frame -> body frame
        faces.append(f.astype(np.int64) + offset)
        offset += len(v)
        kept.append(g)
        if len(f) > best_nf:
            best_nf, best_rgba = len(f), geom_rgba(model, g)
    if not kept:
        return None
    name = model.body(body_id).name or f"body_{body_id}"
    return BodyMesh(
        body_id=body_id,
        name=name,
        vertices=_readonly(np.concatenate(verts).astype(np.float32)),
        faces=_readonly(np.concatenate(faces).astype(np.int32)),
        rgba=_readonly(best_rgba.copy()),
        geom_ids=tuple(kept),
    )


def body_meshes(model: mujoco.MjModel, group: int | tuple[int, ...] = 1) -> dict[int, BodyMesh]:
    """One merged mesh per body from the geoms of the given group(s), planes skipped.

    The result is cached per model and group (the model must not change geometry afterwards);
    the arrays are read-only.

    Args:
        model: a compiled MuJoCo model.
        group: the geom group(s) to convert (1: the upstream visual meshes; 0: collision).

    Returns:
        Body id -> :class:`BodyMesh`, in body id order; bodies without such geoms are absent.
    """
    groups = (group,) if isinstance(group, int) else tuple(group)
    per_model = _cache.setdefault(model, {})
    if groups in per_model:
        return per_model[groups]
    selected = np.flatnonzero(np.isin(model.geom_group, groups))
    by_body: dict[int, list[int]] = {}
    for g in selected:
        if int(model.geom_type[g]) != mujoco.mjtGeom.mjGEOM_PLANE:
            by_body.setdefault(int(model.geom_bodyid[g]), []).append(int(g))
    out: dict[int, BodyMesh] = {}
    for body_id in sorted(by_body):
        mesh = _merge_body(model, body_id, by_body[body_id])
        if mesh is not None:
            out[body_id] = mesh
    per_model[groups] = out
    return out


def posed_vertices(body_mesh: BodyMesh, xpos: np.ndarray, xmat: np.ndarray) -> np.ndarray:
    """World vertices (V, 3) float64 [m] of a body mesh at a body pose.

    Args:
        body_mesh: the mesh, in the body frame.
        xpos: (3,) body origin in the world [m] (``data.xpos[body_id]``).
        xmat: (9,) or (3, 3) row-major rotation world <- body (``data.xmat[body_id]``).
    """
    R = np.asarray(xmat, dtype=np.float64).reshape(3, 3)
    return body_mesh.vertices @ R.T + np.asarray(xpos, dtype=np.float64)


def decimate(body_mesh: BodyMesh, cell_m: float) -> BodyMesh:
    """A coarser copy of a mesh by vertex clustering on a grid of ``cell_m`` [m].

    Vertices in one grid cell merge into their mean; faces that collapse are dropped. Cheap
    (a few ms for a 20k-face body), good enough for a static plot; not watertight-preserving.
    """
    if cell_m <= 0.0:
        raise ValueError(f"cell_m must be positive, got {cell_m}")
    v = body_mesh.vertices.astype(np.float64)
    cells = np.floor(v / cell_m).astype(np.int64)  # (V, 3)
    cells -= cells.min(axis=0)
    n = cells.max(axis=0) + 1
    key = (cells[:, 0] * n[1] + cells[:, 1]) * n[2] + cells[:, 2]  # one integer per cell
    _, cluster, counts = np.unique(key, return_inverse=True, return_counts=True)
    new_v = np.zeros((len(counts), 3))
    np.add.at(new_v, cluster, v)
    new_v /= counts[:, None]
    f = cluster[body_mesh.faces]  # (F, 3)
    keep = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])
    used, f = np.unique(f[keep], return_inverse=True)  # drop vertices no face uses
    return BodyMesh(
        body_id=body_mesh.body_id,
        name=body_mesh.name,
        vertices=_readonly(new_v[used].astype(np.float32)),
        faces=_readonly(f.reshape(-1, 3).astype(np.int32)),
        rgba=body_mesh.rgba,
        geom_ids=body_mesh.geom_ids,
    )
