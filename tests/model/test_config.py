"""Robot configs agree with the upstream files they describe, and bad configs are refused."""

from __future__ import annotations

import copy
import re
import tomllib
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest

from ambit_lab.model import (
    GROUP_SIZES,
    Robot,
    RobotConfigError,
    UnknownRobotError,
    load_robot_cfg,
    robot_names,
)
from ambit_lab.model.config import config_dir, parse_robot_cfg


def test_robot_names() -> None:
    """Both robots have configs."""
    assert robot_names() == ["g1", "r1"]


def test_groups_in_fixed_order(robot: Robot) -> None:
    """The 24 joints come in the order left leg, right leg, waist, left arm, right arm."""
    cfg = robot.cfg
    assert [j.group for j in cfg.joints] == [g for g, n in GROUP_SIZES.items() for _ in range(n)]
    for group in ("left_leg", "left_arm"):
        assert all(name.startswith("left_") for name in cfg.group(group))
    for group in ("right_leg", "right_arm"):
        assert all(name.startswith("right_") for name in cfg.group(group))
    assert all(name.startswith("waist_") for name in cfg.group("waist"))


def _upstream_model(robot: Robot) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(robot.asset_dir / robot.cfg.mjcf))


def test_sole_corners_are_sphere_bottoms(robot: Robot) -> None:
    """Each configured sole corner is the bottom of one of the foot's contact spheres."""
    up = _upstream_model(robot)
    for foot in robot.cfg.feet:
        body = up.body(foot.body).id
        spheres = [
            up.geom_pos[g] - [0, 0, up.geom_size[g][0]]
            for g in range(up.ngeom)
            if up.geom_bodyid[g] == body and up.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE
        ]
        assert len(spheres) == 4
        np.testing.assert_allclose(
            sorted(map(tuple, spheres)), sorted(foot.sole_corners_m), atol=1e-12
        )


def test_torque_limits_are_the_joints_actuatorfrcrange(robot: Robot) -> None:
    """Torque limits are the upstream joint actuatorfrcrange (for the R1 also its URDF efforts;
    the R1 MJCF's motor ctrlrange values are the G1's motors and are not used)."""
    up = _upstream_model(robot)
    root = ET.parse(robot.asset_dir / robot.cfg.urdf).getroot()
    effort = {j.get("name"): j.find("limit") for j in root.iter("joint")}
    for j in robot.cfg.joints:
        jid = up.joint(j.name).id
        assert up.jnt_actfrclimited[jid], j.name
        assert j.tau_max_nm == pytest.approx(up.jnt_actfrcrange[jid][1]), j.name
        limit = effort[j.name]
        assert limit is not None
        if robot.name == "r1":  # the G1's URDF efforts differ from its MJCF on the ankles
            assert j.tau_max_nm == pytest.approx(float(limit.get("effort", "nan"))), j.name
        assert j.tau_source and j.gain_source, j.name


def test_r1_limits_and_gains_are_unitrees_published_figures() -> None:
    """The R1: shoulders at 60 N m (not the G1's 25), elbow 33; Unitree's training gains."""
    cfg = {j.name: j for j in load_robot_cfg("r1").joints}
    assert cfg["left_shoulder_pitch_joint"].tau_max_nm == 60.0
    assert cfg["left_elbow_joint"].tau_max_nm == 33.0
    assert cfg["right_ankle_roll_joint"].tau_max_nm == 50.0
    assert (cfg["left_knee_joint"].kp, cfg["left_knee_joint"].kd) == (100.0, 2.0)
    assert (cfg["left_shoulder_pitch_joint"].kp, cfg["left_shoulder_pitch_joint"].kd) == (40.0, 2.0)
    assert (cfg["left_wrist_roll_joint"].kp, cfg["left_wrist_roll_joint"].kd) == (20.0, 1.0)
    assert "r1_constants.py" in cfg["left_elbow_joint"].gain_source


def test_velocity_and_position_limits_match_urdf(robot: Robot) -> None:
    """Velocity limits are the URDF's; MJCF position limits (used by the models) match it."""
    root = ET.parse(robot.asset_dir / robot.cfg.urdf).getroot()
    urdf = {j.get("name"): j.find("limit") for j in root.iter("joint")}
    lo, hi = robot.joint_limits()
    for i, j in enumerate(robot.cfg.joints):
        limit = urdf[j.name]
        assert limit is not None
        assert j.v_max_radps == pytest.approx(float(limit.get("velocity", "nan")))
        assert lo[i] == pytest.approx(float(limit.get("lower", "nan")), abs=1e-5)
        assert hi[i] == pytest.approx(float(limit.get("upper", "nan")), abs=1e-5)


def test_home_within_limits(robot: Robot) -> None:
    """Home angles sit inside the joint limits with room to move (5 cm-rad margin)."""
    lo, hi = robot.joint_limits()
    home = np.array([j.home_rad for j in robot.cfg.joints])
    assert np.all(home > lo + 0.05) and np.all(home < hi - 0.05)


def test_unknown_robot_lists_valid_names() -> None:
    """An unknown robot name raises an error that lists the valid names."""
    with pytest.raises(UnknownRobotError, match=r"unknown robot 'h1'; valid robots: g1, r1"):
        load_robot_cfg("h1")


def _raw(name: str) -> dict:
    return tomllib.loads((config_dir() / f"{name}.toml").read_text())


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d["groups"]["waist"].pop(), "groups.waist: expected 2 joints"),
        (lambda d: d.pop("hands"), "missing field 'hands'"),
        (
            lambda d: d["joint"]["waist_yaw_joint"].update(tau_max_nm=float("nan")),
            "joint.waist_yaw_joint.tau_max_nm: expected a finite number",
        ),
        (
            lambda d: d["joint"]["waist_yaw_joint"].update(kp=-1.0),
            "joint.waist_yaw_joint.kp: expected a positive number",
        ),
        (
            lambda d: d["joint"]["waist_yaw_joint"].update(gain_src="forum_post"),
            "joint.waist_yaw_joint.gain_src: 'forum_post' is not a citation; citations: ",
        ),
        (
            lambda d: d["upstream"]["files"][0].update(sha256="xyz"),
            "upstream.files[0].sha256: expected 64 lowercase hex digits",
        ),
        (lambda d: d["feet"]["left"]["sole_corners_m"].pop(), "feet.left.sole_corners_m"),
        (lambda d: d["hands"]["right"].update(offset_m=[0.1, 0.0]), "hands.right.offset_m"),
    ],
)
def test_bad_config_names_the_field(edit, message: str) -> None:
    """A malformed config is refused with a message naming the offending field."""
    data = copy.deepcopy(_raw("r1"))
    edit(data)
    with pytest.raises(RobotConfigError, match=re.escape(message)):
        parse_robot_cfg(data, config_dir() / "r1.toml")
