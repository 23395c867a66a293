"""Levels of detail of a model's body meshes: quadric-error simplification, cached on disk.

The R1's visual meshes hold 446,727 triangles; in a browser without a GPU (headless Chromium's
software WebGL) a scene holding them makes every GUI update wait for a 0.2-6.5 s frame.
:func:`lod_meshes` keeps a fraction of each body's triangles (fast-simplification, the
Fast-Quadric-Mesh-Simplification library): :data:`LOD_SCENE` (7%) for the robot,
:data:`LOD_GHOST` for ghosts and fan robots. Simplifying the R1 takes about 1 s, so each
level is written once to a per-user cache folder (:func:`mesh_cache_dir`, never the repository)
under a key that hashes the source geometry, the level and the algorithm; later loads read it.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import tempfile
import weakref
import zipfile
from pathlib import Path

import fast_simplification
import mujoco
import numpy as np

from ambit_lab.viz.meshes import BodyMesh, body_meshes

#: Fraction of triangles kept for the robot [-]: 0.07 (32k of the R1's 447k). A tenth looks the
#: same at the workbench's scale but each software-WebGL frame took 117 ms instead of 100 ms.
LOD_SCENE = 0.07
LOD_GHOST = 0.03  # for translucent ghosts and fan robots [-]
MIN_FACES = 96  # a body never drops below this many triangles (small bodies stay as they are)
CACHE_ENV = "AMBIT_MESH_CACHE"
#: fast-simplification's aggressiveness, gentlest first: 3 keeps thin parts (the default 7 cut
#: 2.3 cm off the R1's knee at a tenth) but may stop short of a small budget; then 5, then 7.
_AGGS = (3.0, 5.0, 7.0)
_REACHED = 1.1  # a pass that ends within 10% of the budget is kept
_ALGORITHM = f"fast-simplification {fast_simplification.__version__}; agg {_AGGS}; v1"

_memory: weakref.WeakKeyDictionary[mujoco.MjModel, dict[tuple[object, ...], dict[int, BodyMesh]]]
_memory = weakref.WeakKeyDictionary()


def mesh_cache_dir() -> Path:
    """The on-disk cache of simplified meshes: ``$AMBIT_MESH_CACHE``, else
    ``$XDG_CACHE_HOME/ambit-lab/meshes`` (default ``~/.cache/ambit-lab/meshes``)."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV]).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "ambit-lab" / "meshes"


def simplify_mesh(mesh: BodyMesh, face_ratio: float, min_faces: int = MIN_FACES) -> BodyMesh:
    """A copy of ``mesh`` with about ``face_ratio`` of its triangles (at least ``min_faces``).

    Args:
        mesh: the body mesh.
        face_ratio: fraction of triangles to keep, in (0, 1]; 1 returns ``mesh`` itself.
        min_faces: a mesh with at most this many triangles is returned unchanged.

    Raises:
        ValueError: ``face_ratio`` outside (0, 1].
    """
    if not 0.0 < face_ratio <= 1.0:
        raise ValueError(f"face_ratio: must be in (0, 1]; got {face_ratio}")
    n = len(mesh.faces)
    target = max(round(face_ratio * n), min_faces)
    if face_ratio == 1.0 or target >= n:
        return mesh
    for agg in _AGGS:
        v, f = fast_simplification.simplify(
            np.array(mesh.vertices, dtype=np.float64),  # writable copies: the binding needs them
            np.array(mesh.faces, dtype=np.int32),
            target_count=target,
            agg=agg,
        )
        if len(f) <= _REACHED * target:
            break
    return _with_geometry(mesh, v, f)


def _with_geometry(mesh: BodyMesh, v: np.ndarray, f: np.ndarray) -> BodyMesh:
    vertices = np.asarray(v, dtype=np.float32)
    faces = np.asarray(f, dtype=np.int32)
    vertices.setflags(write=False)
    faces.setflags(write=False)
    return BodyMesh(
        body_id=mesh.body_id,
        name=mesh.name,
        vertices=vertices,
        faces=faces,
        rgba=mesh.rgba,
        geom_ids=mesh.geom_ids,
    )


def _cache_key(full: dict[int, BodyMesh], face_ratio: float, min_faces: int) -> str:
    h = hashlib.sha256(f"{_ALGORITHM}; ratio {face_ratio!r}; min {min_faces}".encode())
    for body_id, m in full.items():
        h.update(f"|{body_id}:{m.name}:".encode())
        h.update(np.ascontiguousarray(m.vertices).tobytes())
        h.update(np.ascontiguousarray(m.faces).tobytes())
    return h.hexdigest()[:24]


def _read(path: Path, full: dict[int, BodyMesh]) -> dict[int, BodyMesh] | None:
    """The cached level, or None when the file is missing, unreadable or incomplete."""
    try:
        with np.load(path) as z:
            out = {b: _with_geometry(m, z[f"v{b}"], z[f"f{b}"]) for b, m in full.items()}
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None
    if any(len(m.faces) and m.faces.max() >= len(m.vertices) for m in out.values()):
        return None
    return out


def _write(path: Path, meshes: dict[int, BodyMesh]) -> None:
    """Write atomically (a temporary file in the same folder, then a rename)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays: dict[str, np.ndarray] = {}
    for b, m in meshes.items():
        arrays[f"v{b}"], arrays[f"f{b}"] = m.vertices, m.faces
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".npz")
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **arrays)  # type: ignore[arg-type]
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def lod_meshes(
    model: mujoco.MjModel,
    face_ratio: float = LOD_SCENE,
    *,
    group: int | tuple[int, ...] = 1,
    min_faces: int = MIN_FACES,
    cache_dir: Path | None = None,
    use_disk: bool = True,
) -> dict[int, BodyMesh]:
    """The body meshes of ``model`` (:func:`body_meshes`) simplified to ``face_ratio``.

    Cached in memory per model and level, and on disk (``cache_dir``, default
    :func:`mesh_cache_dir`) under a hash of the source geometry: the first call for a robot
    simplifies (about 1 s for the R1), later calls and processes read the file. An unreadable
    cache file is rebuilt. The arrays are read-only.

    Args:
        model: a compiled MuJoCo model.
        face_ratio: fraction of each body's triangles to keep, in (0, 1] (1: the full meshes).
        group: the geom group(s), as for :func:`body_meshes`.
        min_faces: bodies with at most this many triangles stay as they are.
        cache_dir: the disk cache folder.
        use_disk: read and write the disk cache.

    Returns:
        Body id -> simplified :class:`BodyMesh`, the same bodies as :func:`body_meshes`.
    """
    full = body_meshes(model, group)
    if face_ratio == 1.0:
        return full
    groups = (group,) if isinstance(group, int) else tuple(group)
    key_mem = (groups, face_ratio, min_faces)
    per_model = _memory.setdefault(model, {})
    if key_mem in per_model:
        return per_model[key_mem]
    out: dict[int, BodyMesh] | None = None
    path = (cache_dir or mesh_cache_dir()) / f"{_cache_key(full, face_ratio, min_faces)}.npz"
    if use_disk:
        out = _read(path, full)
    if out is None:
        out = {b: simplify_mesh(m, face_ratio, min_faces) for b, m in full.items()}
        if use_disk:
            with contextlib.suppress(OSError):  # a read-only home: simplify again next time
                _write(path, out)
    per_model[key_mem] = out
    return out


def face_count(meshes: dict[int, BodyMesh]) -> int:
    """Total triangles of a set of body meshes."""
    return sum(len(m.faces) for m in meshes.values())


__all__ = [
    "CACHE_ENV",
    "LOD_GHOST",
    "LOD_SCENE",
    "MIN_FACES",
    "face_count",
    "lod_meshes",
    "mesh_cache_dir",
    "simplify_mesh",
]
