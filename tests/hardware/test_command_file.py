"""Command files: canonical serialisation, the seal, ramps, the builder's input checks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ambit_lab.hardware import (
    CommandFile,
    CommandFileError,
    SealError,
    build_command_file,
    load_command_file,
    save_command_file,
    verify_seal,
)
from ambit_lab.model import Robot


def _flip(raw: bytes, at: int) -> bytes:
    """The same bytes with one byte changed (a digit to another digit, else a letter)."""
    old = raw[at : at + 1]
    new = b"7" if old.isdigit() and old != b"7" else (b"8" if old.isdigit() else b"X")
    return raw[:at] + new + raw[at + 1 :]


def test_round_trip_keeps_content_and_seal(arm_bump: CommandFile, tmp_path: Path) -> None:
    """A saved file loads back with the same seal and bit-identical arrays."""
    path = save_command_file(arm_bump, tmp_path / "cmd.json")
    loaded = load_command_file(path)
    assert loaded.sha256 == arm_bump.sha256 == loaded.compute_sha256()
    assert np.array_equal(loaded.q_rad, arm_bump.q_rad)
    assert loaded.header == arm_bump.header
    assert verify_seal(path).ok


@pytest.mark.parametrize("where", ["content", "header", "layout"])
def test_one_byte_tampering_breaks_the_seal(
    arm_bump: CommandFile, tmp_path: Path, where: str
) -> None:
    """Changing one byte of the trajectory, of the header, or adding one byte of whitespace,
    breaks the seal: verify says so and loading refuses the file."""
    raw = arm_bump.to_bytes()
    if where == "content":
        at = raw.index(b'"q_rad":[[') + 12  # a digit inside the first q sample
        tampered = _flip(raw, at)
    elif where == "header":
        at = raw.index(b'"source_episode":"test"') + len('"source_episode":"')
        tampered = raw[:at] + b"b" + raw[at + 1 :]
    else:
        tampered = raw.replace(b'{"format"', b'{ "format"', 1)
    assert tampered != raw and len(tampered) in (len(raw), len(raw) + 1)
    path = tmp_path / "tampered.json"
    path.write_bytes(tampered)
    report = verify_seal(path)
    assert not report.ok
    with pytest.raises(SealError, match="seal broken"):
        load_command_file(path)


def test_tampering_anywhere_breaks_the_seal(arm_bump: CommandFile, tmp_path: Path) -> None:
    """A one-byte change at 40 positions spread over the file is refused every time."""
    raw = arm_bump.to_bytes()
    path = tmp_path / "t.json"
    for at in np.linspace(0, len(raw) - 2, 40).astype(int):
        path.write_bytes(_flip(raw, int(at)))
        assert not verify_seal(path).ok, f"byte {at} changed and the seal still held"


def test_ramps_start_and_end_at_home(r1: Robot, arm_bump: CommandFile) -> None:
    """The file starts and ends at the home pose, and the trajectory phase is the plan."""
    q_home = r1.q_home[r1.index.pin_q]
    assert np.allclose(arm_bump.q_rad[0], q_home, atol=1e-7)
    assert np.allclose(arm_bump.q_rad[-1], q_home, atol=1e-7)
    mask = arm_bump.trajectory_mask()
    assert mask.sum() == 101  # the 1 s plan at 100 Hz
    shoulder = r1.index.joint_names.index("left_shoulder_pitch_joint")
    assert arm_bump.q_rad[mask, shoulder].min() == pytest.approx(q_home[shoulder] - 0.3, abs=1e-3)
    h = arm_bump.header
    assert h.robot == "r1" and h.joint_names == r1.index.joint_names
    assert h.source_kind == "manual" and h.control_period_s == 0.01


def test_builder_names_bad_shapes(r1: Robot) -> None:
    """The builder refuses a trajectory of the wrong width, naming both shapes."""
    with pytest.raises(CommandFileError, match=r"\(N, 31\).*\(5, 7\)"):
        build_command_file(
            r1,
            np.arange(5) * 0.01,
            np.zeros((5, 7)),
            source_episode="x",
            source_strategy="x",
            source_kind="manual",
        )
