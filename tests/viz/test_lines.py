"""Cheap line drawing: polyline simplification within its tolerance, frames as segments, the
robot's hand frames drawn as one line node that follows the hands."""

from __future__ import annotations

import mujoco
import numpy as np
import viser

from ambit_lab.model import Robot
from ambit_lab.viz import ViserRobot
from ambit_lab.viz.lines import (
    AXIS_RGB,
    axes_segments,
    polyline_segments,
    simplify_polyline,
    simplify_polylines,
)


def _distance_to_polyline(q: np.ndarray, p: np.ndarray) -> np.ndarray:
    a, b = p[:-1], p[1:]  # (S, 3)
    ab = b - a
    t = np.clip(np.einsum("qsk,sk->qs", q[:, None] - a, ab) / (ab * ab).sum(1), 0, 1)
    closest = a + t[..., None] * ab  # (Q, S, 3)
    return np.linalg.norm(q[:, None] - closest, axis=2).min(axis=1)


def test_simplified_polyline_stays_within_tolerance() -> None:
    """A smooth 3-D curve of 200 samples keeps its ends and a small share of its points, and
    every sample lies within the tolerance of the simplified polyline; a straight line keeps
    only its ends."""
    t = np.linspace(0.0, 1.0, 200)
    p = np.column_stack([0.1 * np.sin(3 * t), 0.05 * t, 0.02 * np.cos(5 * t)])
    keep = simplify_polyline(p, 5e-4)
    assert keep[0] == 0 and keep[-1] == len(p) - 1
    assert len(keep) < 0.25 * len(p)
    assert _distance_to_polyline(p, p[keep]).max() <= 5e-4 + 1e-12
    line = np.column_stack([t, 2 * t, -t])
    np.testing.assert_array_equal(simplify_polyline(line, 1e-6), [0, len(t) - 1])
    assert polyline_segments(p[keep]).shape == (len(keep) - 1, 2, 3)


def _rdp_recursive(p: np.ndarray, tol: float, i: int, j: int, keep: np.ndarray) -> None:
    """Textbook Ramer-Douglas-Peucker on p[i..j] (split at the first farthest point)."""
    if j <= i + 1:
        return
    ab = p[j] - p[i]
    q = p[i + 1 : j] - p[i]
    L2 = float(ab @ ab)
    t = np.zeros(len(q)) if L2 < 1e-18 else np.clip(q @ ab / L2, 0.0, 1.0)
    d = np.linalg.norm(q - t[:, None] * ab, axis=1)
    k = int(np.argmax(d))
    if d[k] > tol:
        keep[i + 1 + k] = True
        _rdp_recursive(p, tol, i, i + 1 + k, keep)
        _rdp_recursive(p, tol, i + 1 + k, j, keep)


def test_batched_simplification_keeps_the_recursive_points() -> None:
    """All curves at once keep exactly the points the recursive algorithm keeps, curve by curve:
    smooth curves, noisy ones, a curve that stops moving halfway (zero-length chords) and a
    straight line."""
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 1.0, 83)[None, :, None]
    smooth = 0.04 * np.sin(rng.uniform(1, 6, (6, 1, 3)) * t + rng.uniform(0, 3, (6, 1, 3)))
    noisy = np.cumsum(rng.normal(0.0, 1e-3, (6, 83, 3)), axis=1)
    stops = smooth[:2].copy()
    stops[:, 40:] = stops[:, 40:41]
    line = np.broadcast_to(t * np.array([1.0, 2.0, -1.0]), (1, 83, 3))
    curves = np.concatenate([smooth, noisy, stops, line])  # (15, 83, 3)
    got = simplify_polylines(curves, 5e-4)
    for k, p in enumerate(curves):
        ref = np.zeros(len(p), dtype=bool)
        ref[[0, -1]] = True
        _rdp_recursive(p, 5e-4, 0, len(p) - 1, ref)
        np.testing.assert_array_equal(got[k], ref, err_msg=f"curve {k}")
    assert got[-1].sum() == 2  # the straight line keeps its ends only
    assert got[:6].sum(axis=1).min() > 2 and got[:6].sum(axis=1).max() < 83 // 2


def test_axes_segments_point_along_the_frame_columns() -> None:
    """Each frame gives three segments from its origin along its rotation's columns, coloured
    x red, y green, z blue."""
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # yaw 90 deg
    segs, rgb = axes_segments(np.array([[1.0, 2.0, 3.0]]), R[None], 0.1)
    assert segs.shape == (3, 2, 3) and rgb.shape == (3, 2, 3)
    np.testing.assert_allclose(segs[:, 0], [[1, 2, 3]] * 3)
    np.testing.assert_allclose(segs[:, 1] - segs[:, 0], 0.1 * R.T, atol=1e-12)
    np.testing.assert_array_equal(rgb[:, 0], AXIS_RGB)


def test_robot_hand_frames_as_lines_follow_the_hands(server: viser.ViserServer, r1: Robot) -> None:
    """With frame_style="lines" the hand frames are one line node whose segments start at the
    hand sites, and update() moves them with the hands."""
    model, data = r1.mj_model, r1.mj_data()
    robot = ViserRobot(server, model, data, frames=r1.cfg.hand_frames, frame_style="lines")
    assert robot.frame_nodes == [] and robot.frame_lines is not None
    sites = [data.site(s).xpos.copy() for s in r1.cfg.hand_frames]
    np.testing.assert_allclose(robot.frame_lines.points[::3, 0], sites, atol=1e-6)
    data.qpos[model.joint("left_shoulder_pitch_joint").qposadr[0]] += 0.5
    mujoco.mj_kinematics(model, data)
    robot.update(data)
    moved = robot.frame_lines.points[0, 0]
    np.testing.assert_allclose(moved, data.site(r1.cfg.hand_frames[0]).xpos, atol=1e-6)
    assert np.linalg.norm(moved - sites[0]) > 0.05
    robot.remove()
    assert robot.frame_lines.node is None
