"""Visualisation: body meshes of a MuJoCo model, static plotly figures and live viser scenes."""

from ambit_lab.viz.meshes import BodyMesh, body_meshes, decimate, geom_mesh_local, posed_vertices
from ambit_lab.viz.plotly_robot import plot_meshes, robot_figure
from ambit_lab.viz.viser_robot import ViserRobot

__all__ = [
    "BodyMesh",
    "ViserRobot",
    "body_meshes",
    "decimate",
    "geom_mesh_local",
    "plot_meshes",
    "posed_vertices",
    "robot_figure",
]
