"""The mismatched simulated robot: the executed model differs from the planning model by the
stated amounts, the planning model never changes, and gravity feed-forward then helps less."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from ambit_lab.hardware import CommandFile, SupportedRobot, SupportedSimCfg, analyze
from ambit_lab.hardware.analysis import feedforward_effect
from ambit_lab.hardware.mismatch import RobotMismatch
from ambit_lab.model import Robot

MISMATCH = RobotMismatch(seed=0)


@pytest.fixture(scope="module")
def reach(make_bump: Callable[..., CommandFile]) -> CommandFile:
    """Both arms raised forward and back (shoulder pitch -0.5 rad, elbows), 1.5 s."""
    return make_bump(
        {
            "left_shoulder_pitch_joint": -0.5,
            "right_shoulder_pitch_joint": -0.5,
            "left_elbow_joint": 0.3,
            "right_elbow_joint": 0.3,
        },
        duration_s=1.5,
    )


def test_draw_is_seeded_and_inside_the_stated_ranges(r1: Robot) -> None:
    """One seed is one robot (the same draw twice); another seed is another robot; every factor
    and offset lies in its documented range."""
    a, b, c = MISMATCH.draw(r1), MISMATCH.draw(r1), RobotMismatch(seed=1).draw(r1)
    assert a.to_dict() == b.to_dict()
    assert a.to_dict() != c.to_dict()
    assert np.all((a.mass_factor >= 0.9) & (a.mass_factor <= 1.1))
    assert np.all(np.abs(a.com_offset_m) <= 0.01)
    assert np.all((a.friction_factor >= 2.0) & (a.friction_factor <= 4.0))
    assert np.all((a.armature_factor >= 1.0) & (a.armature_factor <= 2.0))
    assert np.all((a.torque_constant_factor >= 0.95) & (a.torque_constant_factor <= 1.05))
    assert a.delay_steps in (1, 2)
    assert 0.0 < np.std(a.encoder_offset_rad) < 0.015
    assert "torso_link" in a.bodies and "left_elbow_link" in a.bodies


def test_mismatch_changes_the_executed_model_not_the_planning_model(r1: Robot) -> None:
    """The simulated robot's link masses, CoMs, friction, armature and gears differ from the
    nominal ones by exactly the drawn amounts; the robot's MuJoCo and pinocchio models (the
    planner's, the feed-forward's, the analysis's) are untouched; no mismatch: nothing differs."""
    m0 = r1.mj_model
    mass0, ipos0 = m0.body_mass.copy(), m0.body_ipos.copy()
    fric0, arm0 = m0.dof_frictionloss.copy(), m0.dof_armature.copy()
    pin_mass0 = [float(i.mass) for i in r1.pin_model.inertias]
    sim = SupportedRobot(r1, SupportedSimCfg(mismatch=MISMATCH))
    nominal = SupportedRobot(r1)
    m, d = sim.mj_model, sim.draw
    assert d is not None and nominal.draw is None
    for name, f, dc in zip(d.bodies, d.mass_factor, d.com_offset_m, strict=True):
        b0, b = m0.body(name).id, m.body(name).id
        assert m.body_mass[b] == pytest.approx(mass0[b0] * f, rel=1e-9)
        np.testing.assert_allclose(m.body_ipos[b] - ipos0[b0], dc, atol=1e-12)
        assert m.body_mass[b] != pytest.approx(mass0[b0], rel=1e-4)
    dof = np.asarray(r1.index.mj_dof)
    np.testing.assert_allclose(m.dof_frictionloss[dof], fric0[dof] * d.friction_factor)
    np.testing.assert_allclose(m.dof_armature[dof], arm0[dof] * d.armature_factor)
    act = np.asarray(r1.index.mj_actuator)
    np.testing.assert_allclose(
        m.actuator_gear[act, 0], m0.actuator_gear[act, 0] * d.torque_constant_factor
    )
    # the planning model is untouched
    np.testing.assert_array_equal(r1.mj_model.body_mass, mass0)
    np.testing.assert_array_equal(r1.mj_model.body_ipos, ipos0)
    np.testing.assert_array_equal(r1.mj_model.dof_frictionloss, fric0)
    assert [float(i.mass) for i in r1.pin_model.inertias] == pin_mass0
    # without a mismatch the executed robot has the model's masses and joints
    nm = nominal.mj_model
    np.testing.assert_array_equal(nm.body_mass[1:], mass0[1:])
    np.testing.assert_array_equal(nm.dof_frictionloss[dof], fric0[dof])


def test_feedforward_helps_less_on_the_mismatched_robot(r1: Robot, reach: CommandFile) -> None:
    """Fixed seeds: the gravity feed-forward (the nominal model's) cuts the median arm-joint
    error less on the mismatched robot than on the nominal one (ratio with/without closer to
    1), and the mismatched log's metadata records the mismatch and its draw."""
    ratios, logs = {}, {}
    for name, mm in (("nominal", None), ("mismatch", MISMATCH)):
        a = {}
        for ff in (False, True):
            log = SupportedRobot(r1, SupportedSimCfg(feedforward=ff, mismatch=mm)).run(reach)
            a[ff] = analyze(r1, log, reach)
            logs[name] = log
        ratios[name] = feedforward_effect(a[False], a[True])["median_ratio"]
    assert ratios["nominal"] < ratios["mismatch"] < 1.0
    assert ratios["mismatch"] > 1.5 * ratios["nominal"]
    meta = logs["mismatch"].header.meta["mismatch"]
    assert meta["cfg"]["seed"] == 0 and meta["draw"]["delay_steps"] in (1, 2)
    assert logs["nominal"].header.meta["mismatch"] is None
