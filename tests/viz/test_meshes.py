"""Body meshes of a MuJoCo model: coverage of the visual geoms, frames, primitives, decimation."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from ambit_lab.model import Robot
from ambit_lab.viz import body_meshes, decimate, geom_mesh_local, posed_vertices

PRIMITIVES_XML = """
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1" group="1"/>
    <body name="b" pos="0.1 0.2 0.3" quat="0.9238795 0 0 0.3826834">
      <freejoint/>
      <geom name="box" type="box" size="0.1 0.2 0.3" pos="0 0 0.5" group="1"/>
      <geom name="sphere" type="sphere" size="0.05" pos="0.3 0 0" group="1"/>
      <geom name="capsule" type="capsule" size="0.05 0.2" group="1" rgba="1 0 0 1"/>
      <geom name="cylinder" type="cylinder" size="0.04 0.1" group="1"/>
      <geom name="ellipsoid" type="ellipsoid" size="0.1 0.2 0.3" group="1"/>
      <geom name="collision" type="box" size="1 1 1" group="0"/>
    </body>
  </worldbody>
</mujoco>
"""


def _visual_geoms(model: mujoco.MjModel) -> set[int]:
    return {
        g
        for g in range(model.ngeom)
        if model.geom_group[g] == 1 and model.geom_type[g] != mujoco.mjtGeom.mjGEOM_PLANE
    }


def _world_vertices(robot: Robot, qpos: np.ndarray | None = None) -> np.ndarray:
    data = robot.mj_data(qpos)
    meshes = body_meshes(robot.mj_model)
    return np.concatenate(
        [posed_vertices(m, data.xpos[i], data.xmat[i]) for i, m in meshes.items()]
    )


def test_body_meshes_cover_every_visual_geom(robot: Robot) -> None:
    """Every visual geom lands in exactly one body mesh, its own body's, and the merged vertex
    count is the sum of the mesh geoms' vertex counts."""
    model = robot.mj_model
    meshes = body_meshes(model)
    merged = [g for m in meshes.values() for g in m.geom_ids]
    assert sorted(merged) == sorted(_visual_geoms(model))
    for body_id, mesh in meshes.items():
        assert all(model.geom_bodyid[g] == body_id for g in mesh.geom_ids)
    mesh_geoms = [g for g in merged if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH]
    assert mesh_geoms == merged  # the upstream visuals are all meshes
    n_vert = sum(int(model.mesh_vertnum[model.geom_dataid[g]]) for g in mesh_geoms)
    n_face = sum(int(model.mesh_facenum[model.geom_dataid[g]]) for g in mesh_geoms)
    assert sum(len(m.vertices) for m in meshes.values()) == n_vert
    assert sum(len(m.faces) for m in meshes.values()) == n_face


def test_body_mesh_arrays_are_typed_valid_and_read_only(r1: Robot) -> None:
    """Vertices are (V, 3) float32, faces (F, 3) int32 indexing them, rgba in [0, 1]; the
    arrays are read-only and the conversion is cached per model."""
    meshes = body_meshes(r1.mj_model)
    assert body_meshes(r1.mj_model) is meshes
    for mesh in meshes.values():
        assert mesh.vertices.dtype == np.float32 and mesh.vertices.shape[1] == 3
        assert mesh.faces.dtype == np.int32 and mesh.faces.shape[1] == 3
        assert mesh.faces.min() >= 0 and mesh.faces.max() < len(mesh.vertices)
        assert np.all((mesh.rgba >= 0) & (mesh.rgba <= 1)) and mesh.rgba.shape == (4,)
        assert not mesh.vertices.flags.writeable and not mesh.faces.flags.writeable


def test_home_posture_stands_on_the_floor_at_robot_height(r1: Robot) -> None:
    """At home the posed R1 meshes touch the floor (lowest point within 2 cm of z = 0) and
    span the robot's height (between 1.0 and 1.5 m)."""
    v = _world_vertices(r1)
    assert abs(v[:, 2].min()) < 0.02
    assert 1.0 < np.ptp(v[:, 2]) < 1.5


def test_posed_vertices_match_mujoco_geom_placement(r1: Robot) -> None:
    """Body-frame vertices posed by the body pose equal the mesh vertices posed by MuJoCo's own
    geom pose (geom_xpos, geom_xmat), away from home as well."""
    model = r1.mj_model
    qpos = r1.qpos_home.copy()
    qpos[7:] += np.linspace(-0.3, 0.3, model.nq - 7)
    data = r1.mj_data(qpos)
    for body_id, mesh in body_meshes(model).items():
        world = posed_vertices(mesh, data.xpos[body_id], data.xmat[body_id])
        start = 0
        for g in mesh.geom_ids:
            local = geom_mesh_local(model, g)
            assert local is not None
            v, _ = local
            expected = v @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
            np.testing.assert_allclose(world[start : start + len(v)], expected, atol=1e-5)
            start += len(v)


def test_primitive_geoms_are_tessellated_to_their_size() -> None:
    """Boxes, spheres, capsules, cylinders and ellipsoids become meshes of their MuJoCo size in
    the geom frame; planes and other groups are skipped; the body colour is that of its geom
    with the most faces."""
    model = mujoco.MjModel.from_xml_string(PRIMITIVES_XML)
    extents = {  # half-extents (x, y, z) [m] in the geom frame
        "box": (0.1, 0.2, 0.3),
        "sphere": (0.05, 0.05, 0.05),
        "capsule": (0.05, 0.05, 0.25),
        "cylinder": (0.04, 0.04, 0.1),
        "ellipsoid": (0.1, 0.2, 0.3),
    }
    for name, half in extents.items():
        local = geom_mesh_local(model, model.geom(name).id)
        assert local is not None
        v, f = local
        np.testing.assert_allclose(v.max(axis=0), half, rtol=1e-6, atol=1e-9, err_msg=name)
        np.testing.assert_allclose(v.min(axis=0), -np.array(half), rtol=1e-6, atol=1e-9)
        assert f.max() < len(v)
    assert geom_mesh_local(model, model.geom("floor").id) is None

    meshes = body_meshes(model)
    (mesh,) = meshes.values()
    assert mesh.name == "b"
    assert {model.geom(g).name for g in mesh.geom_ids} == set(extents)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    world = posed_vertices(mesh, data.xpos[mesh.body_id], data.xmat[mesh.body_id])
    box = model.geom("box").id
    assert mesh.geom_ids[0] == box  # the first geom's vertices open the merged mesh
    v_box = geom_mesh_local(model, box)[0]  # type: ignore[index]
    expected = v_box @ data.geom_xmat[box].reshape(3, 3).T + data.geom_xpos[box]
    np.testing.assert_allclose(world[: len(v_box)], expected, atol=1e-6)
    n_faces = {g: len(geom_mesh_local(model, g)[1]) for g in mesh.geom_ids}  # type: ignore[index]
    assert max(n_faces, key=n_faces.__getitem__) == model.geom("capsule").id
    np.testing.assert_allclose(mesh.rgba, [1, 0, 0, 1])  # the capsule's colour
    assert body_meshes(model, group=0)[mesh.body_id].geom_ids == (model.geom("collision").id,)


def test_decimate_coarsens_within_one_cell(r1: Robot) -> None:
    """Vertex clustering keeps a valid mesh with far fewer faces whose bounding box moves by
    less than one cell."""
    cell_m = 0.005
    for mesh in body_meshes(r1.mj_model).values():
        coarse = decimate(mesh, cell_m)
        assert 0 < len(coarse.faces) <= len(mesh.faces)
        assert coarse.faces.max() < len(coarse.vertices)
        assert len(np.unique(coarse.faces)) == len(coarse.vertices)  # no unused vertex
        lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
        assert np.all(coarse.vertices.min(axis=0) >= lo - 1e-6)
        assert np.all(coarse.vertices.max(axis=0) <= hi + 1e-6)
        assert np.all(np.abs(coarse.vertices.min(axis=0) - lo) < cell_m)
    total = sum(len(m.faces) for m in body_meshes(r1.mj_model).values())
    coarse_total = sum(len(decimate(m, cell_m).faces) for m in body_meshes(r1.mj_model).values())
    assert coarse_total < 0.5 * total
    with pytest.raises(ValueError, match="positive"):
        decimate(next(iter(body_meshes(r1.mj_model).values())), 0.0)
