"""The MuJoCo scene: the project's edits of the upstream MJCF are all there."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from ambit_lab.model import TIMESTEP_S, Robot


def test_joints_and_motors(robot: Robot) -> None:
    """Exactly the 24 configured joints plus the free joint, one torque motor each, limits set."""
    m = robot.mj_model
    assert m.njnt == 25 and m.nq == 31 and m.nv == 30 and m.nu == 24
    for j in robot.cfg.joints:
        act = m.actuator(j.name.removesuffix("_joint"))
        assert act.trnid[0] == m.joint(j.name).id
        np.testing.assert_allclose(act.ctrlrange, [-j.tau_max_nm, j.tau_max_nm])
        np.testing.assert_allclose(
            m.jnt_actfrcrange[m.joint(j.name).id], [-j.tau_max_nm, j.tau_max_nm]
        )
        assert act.gainprm[0] == 1.0 and not np.any(act.biasprm)


def test_removed_and_locked_are_gone(robot: Robot) -> None:
    """Dummy bodies are deleted and locked joints no longer exist; nothing floats at z = 20 m."""
    m = robot.mj_model
    names = {m.body(b).name for b in range(m.nbody)}
    assert not names & set(robot.cfg.removed_bodies)
    joint_names = {m.joint(j).name for j in range(m.njnt)}
    assert not joint_names & set(robot.cfg.locked_joints)
    data = robot.mj_data()
    assert np.all(data.xpos[:, 2] < 2.0)


def test_free_joint_has_no_drag(robot: Robot) -> None:
    """The floating base has no armature, damping or dry friction."""
    m = robot.mj_model
    assert not np.any(m.dof_armature[:6]) and not np.any(m.dof_damping[:6])
    assert not np.any(m.dof_frictionloss[:6])


def test_timestep_and_floor(robot: Robot) -> None:
    """2 ms physics and a floor plane."""
    assert robot.mj_model.opt.timestep == TIMESTEP_S == 0.002
    assert robot.mj_model.geom("floor").type == mujoco.mjtGeom.mjGEOM_PLANE


def test_home_key_stands_on_eight_corners(robot: Robot) -> None:
    """At the home key all 8 sole corners touch the floor (within 30 um below z = 0) and only
    the foot spheres make contact with it."""
    m = robot.mj_model
    data = robot.mj_data()
    z = np.array([data.site_xpos[m.site(s).id][2] for s in robot.cfg.sole_corner_frames])
    assert np.all(z < 0.0) and np.all(z > -3e-5)
    floor = m.geom("floor").id
    feet = {m.body(f.body).id for f in robot.cfg.feet}
    contacts = [data.contact[i] for i in range(data.ncon)]
    on_floor = [c for c in contacts if floor in (c.geom1, c.geom2)]
    assert len(on_floor) == 8
    for c in on_floor:
        other = c.geom2 if c.geom1 == floor else c.geom1
        assert m.geom_bodyid[other] in feet
        assert m.geom_type[other] == mujoco.mjtGeom.mjGEOM_SPHERE


def test_home_pelvis_height(robot: Robot) -> None:
    """The home pelvis height is the configured target (R1 0.67 m, G1 0.73 m)."""
    assert robot.qpos_home[2] == pytest.approx(robot.cfg.home_pelvis_height_m, abs=1e-4)
