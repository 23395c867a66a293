"""MuJoCo and pinocchio are the same robot: the figures of `ambit robots check`."""

from __future__ import annotations

import pytest

from ambit_lab.model import Robot
from ambit_lab.model.checks import consistency_report


@pytest.fixture(scope="module")
def reports(r1: Robot, g1: Robot) -> dict[str, dict]:
    return {"r1": consistency_report(r1), "g1": consistency_report(g1)}


@pytest.mark.parametrize("name", ["r1", "g1"])
def test_consistency_figures(reports: dict[str, dict], name: str) -> None:
    """24 joints with the same names; FK below 1e-6 m over 200 random configurations; equal
    masses; inverse dynamics agreeing to round-off; rank-5 arm Jacobians at all 2000 samples;
    a six-dimensional pelvis null space."""
    rep = reports[name]
    assert rep["n_joints"] == rep["n_joints_mujoco"] == rep["n_joints_pinocchio"] == 24
    assert rep["joint_names_match"]
    assert rep["fk_samples"] == 200 and rep["fk_max_err_m"] < 1e-6
    assert rep["fk_max_rot_err"] < 1e-9
    assert rep["mass_pin_kg"] == pytest.approx(rep["mass_mjcf_kg"], abs=1e-9)
    assert rep["rnea_vs_mj_inverse_max_rel_err"] < 1e-9
    assert rep["jacobian_samples"] == 2000 and rep["arm_jacobian_rank"] == 5
    assert rep["arms_waist_full_rank_frac"] == 1.0
    assert rep["pelvis_nullspace_dim"] == 6
    assert rep["ok"]


def test_masses_match_the_paper(reports: dict[str, dict]) -> None:
    """Masses are the paper's 28.9 kg (R1) and 35.1 kg (G1); the R1's URDF is ~0.1 kg lighter."""
    assert reports["r1"]["mass_mjcf_kg"] == pytest.approx(28.93, abs=0.01)
    assert reports["g1"]["mass_mjcf_kg"] == pytest.approx(35.11, abs=0.01)
    gap = reports["r1"]["mass_mjcf_kg"] - reports["r1"]["mass_urdf_kg"]
    assert 0.05 < gap < 0.15


def test_arms_waist_near_singular_like_the_paper(reports: dict[str, dict]) -> None:
    """The 12 x 12 arms + waist system is full rank but often near singular: the R1's median
    smallest singular value is of the order of the paper's 5e-3."""
    assert 1e-3 < reports["r1"]["arms_waist_min_sv_median"] < 2e-2
    assert reports["r1"]["arms_waist_min_sv_p05"] < reports["r1"]["arms_waist_min_sv_median"]


def test_home_posture_figures(reports: dict[str, dict]) -> None:
    """At home the soles are flat, the CoM is well inside the support polygon and the hands are
    in front of the pelvis."""
    for rep in reports.values():
        assert rep["sole_height_spread_home_m"] < 1e-5
        assert rep["com_margin_home_m"] > 0.05
        assert rep["hand_forward_of_pelvis_home_m"] > 0.15
