"""Levels of detail of the body meshes: triangle budget, shape kept, the disk cache."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from ambit_lab.model import Robot
from ambit_lab.viz import mesh_lod
from ambit_lab.viz.mesh_lod import LOD_GHOST, LOD_SCENE, face_count, lod_meshes, simplify_mesh
from ambit_lab.viz.meshes import body_meshes


def test_a_tenth_keeps_the_shape(r1: Robot, tmp_path: Path) -> None:
    """A tenth of the R1's 446,727 triangles (the scene level, 7%, and the ghost level are
    fewer still); every body keeps its mesh and its bounding box to 5 mm, and 99% of
    the simplified vertices lie within 6 mm of a full mesh vertex (the silhouette is kept)."""
    full = body_meshes(r1.mj_model)
    scene = lod_meshes(r1.mj_model, 0.1, cache_dir=tmp_path)
    ghost = lod_meshes(r1.mj_model, LOD_GHOST, cache_dir=tmp_path)
    n_full = face_count(full)
    assert n_full > 400_000
    assert 0.08 * n_full < face_count(scene) < 0.12 * n_full
    n_scene = face_count(lod_meshes(r1.mj_model, LOD_SCENE, cache_dir=tmp_path))
    assert 0.05 * n_full < n_scene < 0.08 * n_full
    assert face_count(ghost) < 0.05 * n_full
    assert list(scene) == list(full) == list(ghost)
    for b, m in scene.items():
        assert m.faces.dtype == np.int32 and m.vertices.dtype == np.float32
        assert m.faces.max() < len(m.vertices) and not m.vertices.flags.writeable
        d, _ = cKDTree(full[b].vertices).query(m.vertices)
        assert np.percentile(d, 99) < 0.006 and d.max() < 0.015, (m.name, d.max())
        v = full[b].vertices
        assert np.abs(m.vertices.min(0) - v.min(0)).max() < 0.005, m.name
        assert np.abs(m.vertices.max(0) - v.max(0)).max() < 0.005, m.name
        np.testing.assert_array_equal(m.rgba, full[b].rgba)


def test_disk_cache_is_written_once_and_read_back(
    r1: Robot, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The first call writes one file under the cache folder; with the memory cache dropped the
    same arrays come back from that file without simplifying again; a corrupt file is rebuilt,
    not trusted."""
    first = lod_meshes(r1.mj_model, 0.2, cache_dir=tmp_path)
    files = list(tmp_path.glob("*.npz"))
    assert len(files) == 1
    assert lod_meshes(r1.mj_model, 0.2, cache_dir=tmp_path) is first  # memory cache

    def no_simplify(*_: object, **__: object) -> None:
        raise AssertionError("simplified again instead of reading the cache")

    mesh_lod._memory.pop(r1.mj_model, None)
    with monkeypatch.context() as m:
        m.setattr(mesh_lod, "simplify_mesh", no_simplify)
        back = lod_meshes(r1.mj_model, 0.2, cache_dir=tmp_path)
    for b in first:
        np.testing.assert_array_equal(back[b].faces, first[b].faces)
        np.testing.assert_array_equal(back[b].vertices, first[b].vertices)
    files[0].write_bytes(b"not a zip file")
    mesh_lod._memory.pop(r1.mj_model, None)
    rebuilt = lod_meshes(r1.mj_model, 0.2, cache_dir=tmp_path)
    assert face_count(rebuilt) == face_count(first)
    assert files[0].stat().st_size > 1000  # rewritten


def test_small_meshes_and_full_ratio_are_unchanged(r1: Robot) -> None:
    """A ratio of 1 returns the full meshes themselves; a body at or below the minimum triangle
    count is returned as it is; a ratio outside (0, 1] is refused."""
    full = body_meshes(r1.mj_model)
    assert lod_meshes(r1.mj_model, 1.0) is full
    small = min(full.values(), key=lambda m: len(m.faces))
    assert simplify_mesh(small, 0.5, min_faces=len(small.faces)) is small
    with pytest.raises(ValueError, match="face_ratio"):
        simplify_mesh(small, 0.0)
