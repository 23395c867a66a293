"""Export a rollout record to a rerun ``.rrd`` file: body meshes posed per step, hand targets and
errors, CoM, contact forces as arrows, torques as scalars.

The body meshes are logged once (static, decimated) under ``world/robot/<body>``; per step only
each body's transform is logged, on the timeline ``time`` [s].
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import rerun as rr

from ambit_lab.control.record import RolloutRecord
from ambit_lab.control.track import hand_references
from ambit_lab.model import Robot
from ambit_lab.tasks import Task
from ambit_lab.viz.meshes import body_meshes, decimate

FORCE_SCALE_M_PER_N = 0.002  # arrow length per newton [m/N]


def _xyzw(wxyz: np.ndarray) -> list[float]:
    return [float(wxyz[1]), float(wxyz[2]), float(wxyz[3]), float(wxyz[0])]


def export_rollout_rrd(
    record: RolloutRecord,
    robot: Robot,
    path: str | Path,
    *,
    task: Task | None = None,
    decimate_m: float | None = 0.005,
    every: int = 2,
) -> Path:
    """Write ``record`` to ``path`` (.rrd) for the rerun viewer.

    Args:
        record: the rollout.
        robot: its robot (for meshes and forward kinematics).
        path: output file.
        task: the task, to draw the hand targets (optional).
        decimate_m: mesh simplification cell [m] (None: full meshes).
        every: log every n-th control step (2: 50 Hz).
    """
    path = Path(path)
    rec = rr.RecordingStream(application_id="ambit-lab", recording_id=None)
    model = robot.mj_model
    data = mujoco.MjData(model)
    meshes = body_meshes(model)
    rec.log(
        "world/floor",
        rr.Boxes3D(centers=[[0, 0, -0.005]], half_sizes=[[1.0, 1.0, 0.005]], colors=[[60, 70, 80]]),
        static=True,
    )
    for mesh in meshes.values():
        m = decimate(mesh, decimate_m) if decimate_m else mesh
        rec.log(
            f"world/robot/{mesh.name}",
            rr.Mesh3D(
                vertex_positions=m.vertices, triangle_indices=m.faces, albedo_factor=m.rgb_uint8
            ),
            static=True,
        )
    targets = None
    if task is not None:
        targets = hand_references(robot, task, record.t_s, record.q[0]).T_world_hand
    corners = robot.cfg.sole_corner_frames
    tol_names = ("left", "right")
    for k in range(0, len(record), every):
        rec.set_time("time", duration=float(record.t_s[k]))
        data.qpos[:] = robot.qpos_from_q(record.q[k])
        mujoco.mj_kinematics(model, data)
        for body_id, mesh in meshes.items():
            rec.log(
                f"world/robot/{mesh.name}",
                rr.Transform3D(
                    translation=data.xpos[body_id],
                    quaternion=rr.Quaternion(xyzw=_xyzw(data.xquat[body_id])),
                ),
            )
        rec.log(
            "world/com", rr.Points3D([record.p_world_com_m[k]], radii=0.015, colors=[[250, 200, 0]])
        )
        rec.log(
            "world/com_ground",
            rr.Points3D([[*record.p_world_com_m[k, :2], 0.0]], radii=0.01, colors=[[250, 200, 0]]),
        )
        p_corners = np.array([data.site_xpos[model.site(c).id] for c in corners])
        rec.log(
            "world/contact_forces",
            rr.Arrows3D(
                origins=p_corners,
                vectors=record.f_corners_n[k] * FORCE_SCALE_M_PER_N,
                colors=[[40, 200, 90]],
            ),
        )
        if targets is not None:
            rec.log(
                "world/hand_targets",
                rr.Points3D(
                    targets[k, :, :3, 3], radii=0.02, colors=[[230, 60, 60], [60, 60, 230]]
                ),
            )
        for h, side in enumerate(tol_names):
            rec.log(f"errors/{side}_hand_pos_m", rr.Scalars(float(record.err_pos_m[k, h])))
            rec.log(
                f"errors/{side}_hand_rot_deg",
                rr.Scalars(float(np.degrees(record.err_rot_rad[k, h]))),
            )
        rec.log("balance/com_support_margin_m", rr.Scalars(float(record.com_support_margin_m[k])))
        for j, joint in enumerate(robot.cfg.joint_names):
            rec.log(f"torques/{joint}", rr.Scalars(float(record.tau_nm[k, j])))
    rec.save(str(path))
    return path
