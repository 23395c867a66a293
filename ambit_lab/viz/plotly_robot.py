"""A static plotly figure of a robot: body meshes, hand frames, sole corners, support polygon, CoM.

For notebooks and reports. The meshes are converted once per model (:func:`body_meshes`) and,
by default, coarsened by vertex clustering so the figure stays small (R1: ~100k faces instead
of ~450k); a figure then costs one ``mj_forward`` and one matrix product per body.
"""

from __future__ import annotations

import weakref
from typing import TYPE_CHECKING

import mujoco
import numpy as np
import plotly.graph_objects as go

from ambit_lab.viz.meshes import BodyMesh, body_meshes, decimate, posed_vertices

if TYPE_CHECKING:
    from ambit_lab.model import Robot

DECIMATE_M = 0.005  # default vertex-clustering cell for plots [m]
FRAME_LENGTH_M = 0.08  # drawn length of each hand-frame axis [m]
_AXIS_COLOURS = ("rgb(220,40,40)", "rgb(40,170,40)", "rgb(40,80,220)")  # x, y, z
_SUPPORT_COLOUR = "rgb(230,140,20)"
_COM_COLOUR = "rgb(200,0,160)"

_plot_cache: weakref.WeakKeyDictionary[mujoco.MjModel, dict[float | None, dict[int, BodyMesh]]]
_plot_cache = weakref.WeakKeyDictionary()


def plot_meshes(
    model: mujoco.MjModel, decimate_m: float | None = DECIMATE_M
) -> dict[int, BodyMesh]:
    """The visual body meshes a figure draws: :func:`body_meshes`, coarsened to ``decimate_m``
    [m] unless None. Cached per model and cell size."""
    per_model = _plot_cache.setdefault(model, {})
    if decimate_m not in per_model:
        full = body_meshes(model)
        per_model[decimate_m] = (
            full if decimate_m is None else {i: decimate(m, decimate_m) for i, m in full.items()}
        )
    return per_model[decimate_m]


def _rgb(mesh: BodyMesh) -> str:
    r, g, b = mesh.rgb_uint8
    return f"rgb({r},{g},{b})"


def mesh_traces(
    model: mujoco.MjModel, data: mujoco.MjData, decimate_m: float | None = DECIMATE_M
) -> list[go.Mesh3d]:
    """One Mesh3d per body (named after it) at the poses in ``data`` (kinematics must be fresh)."""
    traces = []
    for body_id, mesh in plot_meshes(model, decimate_m).items():
        v = posed_vertices(mesh, data.xpos[body_id], data.xmat[body_id])  # (V, 3)
        f = mesh.faces
        traces.append(
            go.Mesh3d(
                x=v[:, 0],
                y=v[:, 1],
                z=v[:, 2],
                i=f[:, 0],
                j=f[:, 1],
                k=f[:, 2],
                color=_rgb(mesh),
                opacity=float(mesh.rgba[3]),
                name=mesh.name,
                hoverinfo="name",
                showlegend=False,
                flatshading=False,
                lighting={"ambient": 0.45, "diffuse": 0.8, "specular": 0.15, "roughness": 0.7},
                lightposition={"x": 100, "y": 200, "z": 300},
            )
        )
    return traces


def frame_traces(
    model: mujoco.MjModel, data: mujoco.MjData, sites: tuple[str, ...] | list[str], length_m: float
) -> list[go.Scatter3d]:
    """Three coloured axis segments (x red, y green, z blue) per MuJoCo site."""
    traces = []
    for site in sites:
        sid = model.site(site).id
        p = data.site_xpos[sid]
        R = data.site_xmat[sid].reshape(3, 3)
        for axis in range(3):
            tip = p + length_m * R[:, axis]
            traces.append(
                go.Scatter3d(
                    x=[p[0], tip[0]],
                    y=[p[1], tip[1]],
                    z=[p[2], tip[2]],
                    mode="lines",
                    line={"color": _AXIS_COLOURS[axis], "width": 6},
                    name=f"{site} {'xyz'[axis]}",
                    hoverinfo="name",
                    showlegend=False,
                )
            )
    return traces


def support_traces(robot: Robot, data: mujoco.MjData, q: np.ndarray) -> list[go.Scatter3d]:
    """Sole corners (markers), the support polygon on the ground (filled) and the CoM with its
    ground projection."""
    corners = np.array([data.site(s).xpos for s in robot.cfg.sole_corner_frames])  # (8, 3)
    hull = robot.support_polygon(q)  # (K, 2)
    ring = np.vstack([hull, hull[:1]])  # closed (K + 1, 2)
    com = robot.p_world_com(q)  # (3,)
    return [
        go.Scatter3d(
            x=ring[:, 0],
            y=ring[:, 1],
            z=np.zeros(len(ring)),
            mode="lines",
            line={"color": _SUPPORT_COLOUR, "width": 4},
            surfaceaxis=2,
            surfacecolor="rgba(230,140,20,0.35)",
            name="support polygon",
        ),
        go.Scatter3d(
            x=corners[:, 0],
            y=corners[:, 1],
            z=corners[:, 2],
            mode="markers",
            marker={"size": 3, "color": _SUPPORT_COLOUR},
            name="sole corners",
        ),
        go.Scatter3d(
            x=[com[0], com[0]],
            y=[com[1], com[1]],
            z=[com[2], 0.0],
            mode="lines+markers",
            line={"color": _COM_COLOUR, "width": 3, "dash": "dash"},
            marker={"size": [5, 6], "color": _COM_COLOUR, "symbol": ["circle", "x"]},
            name="CoM and ground projection",
        ),
    ]


def robot_figure(
    robot: Robot,
    qpos: np.ndarray | None = None,
    *,
    show_frames: bool = True,
    show_support: bool = True,
    title: str | None = None,
    decimate_m: float | None = DECIMATE_M,
    frame_length_m: float = FRAME_LENGTH_M,
) -> go.Figure:
    """The robot at ``qpos`` as a 3D plotly figure.

    Args:
        robot: the robot (``ambit_lab.model.load_robot``).
        qpos: (nq,) MuJoCo qpos; default: the home posture.
        show_frames: draw the hand frames as x/y/z axes of ``frame_length_m`` [m].
        show_support: draw the sole corners, the support polygon and the CoM projection.
        title: figure title (default: the robot's name).
        decimate_m: vertex-clustering cell for the meshes [m]; None draws them at full
            resolution (R1: ~450k faces, a heavy figure).
        frame_length_m: hand-frame axis length [m].

    Returns:
        A figure with one Mesh3d per body (trace name = body name), then Scatter3d overlays;
        equal axis scales, z up, the camera in front and to the left of the robot.
    """
    qpos = robot.qpos_home if qpos is None else np.asarray(qpos, dtype=np.float64)
    model = robot.mj_model
    data = robot.mj_data(qpos)
    traces: list[go.Mesh3d | go.Scatter3d] = list(mesh_traces(model, data, decimate_m))
    if show_frames:
        traces += frame_traces(model, data, robot.cfg.hand_frames, frame_length_m)
    if show_support:
        traces += support_traces(robot, data, robot.q_from_qpos(qpos))
    axis = {"showbackground": True, "backgroundcolor": "rgb(245,245,245)", "zeroline": False}
    fig = go.Figure(data=traces)
    fig.update_layout(
        title=title if title is not None else robot.name,
        scene={
            "aspectmode": "data",
            "xaxis": {**axis, "title": "x [m]"},
            "yaxis": {**axis, "title": "y [m]"},
            "zaxis": {**axis, "title": "z [m]"},
            "camera": {
                "up": {"x": 0, "y": 0, "z": 1},
                "eye": {"x": 1.3, "y": 0.9, "z": 0.35},
                "center": {"x": 0, "y": 0, "z": -0.05},
            },
        },
        legend={"x": 0.0, "y": 1.0},
        margin={"l": 0, "r": 0, "t": 40, "b": 0},
        height=700,
    )
    return fig
