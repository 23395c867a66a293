"""The plotly robot figure: meshes at the posed vertices, overlays, layout and speed."""

from __future__ import annotations

import time

import numpy as np
import plotly.graph_objects as go

from ambit_lab.model import Robot
from ambit_lab.viz import body_meshes, plot_meshes, posed_vertices, robot_figure


def _mesh_traces(fig: go.Figure) -> list[go.Mesh3d]:
    return [t for t in fig.data if isinstance(t, go.Mesh3d)]


def test_full_resolution_traces_are_the_posed_body_meshes(r1: Robot) -> None:
    """With decimation off, there is one Mesh3d per body whose vertices and faces are exactly
    the body mesh posed at qpos."""
    qpos = r1.qpos_home.copy()
    qpos[7:] += 0.2
    fig = robot_figure(r1, qpos, decimate_m=None)
    data = r1.mj_data(qpos)
    meshes = body_meshes(r1.mj_model)
    traces = _mesh_traces(fig)
    assert [t.name for t in traces] == [m.name for m in meshes.values()]
    for trace, (body_id, mesh) in zip(traces, meshes.items(), strict=True):
        v = posed_vertices(mesh, data.xpos[body_id], data.xmat[body_id])
        np.testing.assert_allclose(np.column_stack([trace.x, trace.y, trace.z]), v)
        np.testing.assert_array_equal(np.column_stack([trace.i, trace.j, trace.k]), mesh.faces)


def test_default_traces_are_the_posed_decimated_meshes(r1: Robot) -> None:
    """By default the figure draws the coarsened plot meshes, posed at home, with far fewer
    faces than the full meshes."""
    fig = robot_figure(r1)
    data = r1.mj_data()
    meshes = plot_meshes(r1.mj_model)
    for trace, (body_id, mesh) in zip(_mesh_traces(fig), meshes.items(), strict=True):
        v = posed_vertices(mesh, data.xpos[body_id], data.xmat[body_id])
        np.testing.assert_allclose(np.column_stack([trace.x, trace.y, trace.z]), v)
    n_faces = sum(len(t.i) for t in _mesh_traces(fig))
    assert n_faces < 0.5 * sum(len(m.faces) for m in body_meshes(r1.mj_model).values())


def test_overlays_show_frames_support_polygon_and_com(r1: Robot) -> None:
    """Hand frames add three axes per hand starting at the hand site; the support polygon is a
    closed ring on the ground equal to the robot's; the CoM marker drops to z = 0; both
    overlays can be turned off."""
    fig = robot_figure(r1, title="home")
    assert fig.layout.title.text == "home"
    assert fig.layout.scene.aspectmode == "data"
    data = r1.mj_data()
    by_name = {t.name: t for t in fig.data if isinstance(t, go.Scatter3d)}
    for hand in r1.cfg.hand_frames:
        for axis in "xyz":
            t = by_name[f"{hand} {axis}"]
            np.testing.assert_allclose([t.x[0], t.y[0], t.z[0]], data.site(hand).xpos)
    ring = by_name["support polygon"]
    hull = r1.support_polygon(r1.q_home)
    np.testing.assert_allclose(np.column_stack([ring.x, ring.y])[:-1], hull)
    assert ring.x[0] == ring.x[-1] and ring.y[0] == ring.y[-1]
    np.testing.assert_array_equal(ring.z, 0.0)
    com = by_name["CoM and ground projection"]
    np.testing.assert_allclose([com.x[0], com.y[0], com.z[0]], r1.p_world_com(r1.q_home))
    assert com.z[1] == 0.0
    assert len(by_name["sole corners"].x) == 8

    bare = robot_figure(r1, show_frames=False, show_support=False)
    assert all(isinstance(t, go.Mesh3d) for t in bare.data)


def test_figure_builds_in_under_a_second(r1: Robot) -> None:
    """Once the meshes are converted, an R1 figure builds in well under a second."""
    robot_figure(r1)  # converts and caches the meshes
    t0 = time.perf_counter()
    robot_figure(r1)
    assert time.perf_counter() - t0 < 1.0
