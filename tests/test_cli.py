"""The installed ``ambit`` command, run as a user would run it (a real subprocess)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

AMBIT = shutil.which("ambit") or str(Path(sys.executable).parent / "ambit")


def run(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [AMBIT, *args],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "COLUMNS": "200", **(env or {})},
    )


def test_robots_list_json() -> None:
    """`ambit robots list --json` names both robots and where their files were found."""
    out = run("robots", "list", "--json")
    assert out.returncode == 0, out.stderr
    rows = {r["name"]: r for r in json.loads(out.stdout)}
    assert set(rows) == {"r1", "g1"}
    assert all(r["assets"] for r in rows.values())


def test_robots_info_json() -> None:
    """`ambit robots info r1 --json`: 24 joints in order with limits, mass, pelvis height,
    hand frames and sole corners."""
    out = run("robots", "info", "r1", "--json")
    assert out.returncode == 0, out.stderr
    info = json.loads(out.stdout)
    assert info["n_joints"] == 24 and len(info["joints"]) == 24
    assert info["joints"][0]["name"] == "left_hip_pitch_joint"
    assert info["joints"][12]["group"] == "waist"
    assert info["mass_kg"] == pytest.approx(28.93, abs=0.01)
    assert info["pelvis_height_home_m"] == pytest.approx(0.67, abs=1e-3)
    assert set(info["hands"]) == {"left_hand", "right_hand"}
    assert len(info["feet"]["left"]["sole_corners_m"]) == 4


def test_robots_info_table() -> None:
    """The human-readable info lists every joint."""
    out = run("robots", "info", "g1")
    assert out.returncode == 0, out.stderr
    assert "right_wrist_roll_joint" in out.stdout and "35.112 kg" in out.stdout


@pytest.mark.parametrize("name", ["r1", "g1"])
def test_robots_check_json(name: str) -> None:
    """`ambit robots check NAME --json` passes and prints the figures the issue asks for."""
    out = run("robots", "check", name, "--json")
    assert out.returncode == 0, out.stderr
    rep = json.loads(out.stdout)
    for key in (
        "n_joints",
        "fk_max_err_m",
        "mass_mjcf_kg",
        "mass_pin_kg",
        "rnea_vs_mj_inverse_max_rel_err",
        "arm_jacobian_rank",
        "arms_waist_min_sv_median",
        "pelvis_nullspace_dim",
    ):
        assert key in rep
    assert rep["ok"] and rep["n_joints"] == 24 and rep["fk_max_err_m"] < 1e-6


def test_unknown_robot_exit_code_and_message() -> None:
    """An unknown robot exits 2 and the message lists the valid names."""
    out = run("robots", "info", "atlas")
    assert out.returncode == 2
    assert "unknown robot 'atlas'" in out.stderr and "g1, r1" in out.stderr


def test_fetch_from_mirror_into_user_cache(tmp_path: Path) -> None:
    """`ambit robots fetch g1 --from URL` fills the user cache from a local HTTP mirror."""
    from ambit_lab.model.assets import shared_root

    server = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "http.server",
            "0",
            "--bind",
            "127.0.0.1",
            "--directory",
            str(shared_root()),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        assert server.stdout is not None
        line = server.stdout.readline()  # "Serving HTTP on 127.0.0.1 port NNNN ..."
        port = line.split(" port ")[1].split()[0]
        out = run(
            "robots",
            "fetch",
            "g1",
            "--from",
            f"http://127.0.0.1:{port}",
            env={"XDG_CACHE_HOME": str(tmp_path)},
        )
        assert out.returncode == 0, out.stderr
        assert (tmp_path / "ambit-lab" / "robots" / "unitree_g1" / "g1_29dof.xml").is_file()
        assert "sha256 verified" in out.stdout
    finally:
        server.terminate()
        server.wait(timeout=10)
