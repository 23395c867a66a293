"""Encoder logs: the schema, and round trips through parquet, CSV and MCAP (ROS 2)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from ambit_lab.hardware import (
    CommandFile,
    EncoderLog,
    LogImportError,
    LogSchemaError,
    SupportedRobot,
    column_names,
    import_csv,
    import_mcap,
    read_log,
    write_csv,
    write_log,
    write_mcap,
)
from ambit_lab.model import Robot


@pytest.fixture(scope="module")
def short_log(r1: Robot, arm_bump: CommandFile) -> EncoderLog:
    """The first 0.4 s of a simulated log of the arm lift (200 samples)."""
    log = SupportedRobot(r1).run(arm_bump)
    cols = {k: v[:200] for k, v in log.to_columns().items()}
    return EncoderLog.from_columns(log.header, cols)


def test_schema_columns(short_log: EncoderLog) -> None:
    """A log has t_s, 8 quantities x 24 joints and 10 IMU columns, all float64."""
    cols = short_log.to_columns()
    assert list(cols) == column_names(short_log.header.joint_names)
    assert len(cols) == 1 + 8 * 24 + 10
    assert short_log.header.simulated and short_log.header.supported


def test_parquet_round_trip(short_log: EncoderLog, tmp_path: Path) -> None:
    """A log written as parquet reads back bit for bit, header included."""
    assert read_log(write_log(short_log, tmp_path / "log.parquet")).equals(short_log)


def test_csv_round_trip(short_log: EncoderLog, tmp_path: Path) -> None:
    """A log written as CSV imports back bit for bit, header included."""
    assert import_csv(write_csv(short_log, tmp_path / "log.csv")).equals(short_log)


def test_mcap_round_trip(short_log: EncoderLog, tmp_path: Path) -> None:
    """A log written as a ROS 2 MCAP bag (JointState, Imu, Float64MultiArray; stamps offset
    by a UNIX time) imports back bit for bit, header included."""
    path = write_mcap(short_log, tmp_path / "log.mcap", t0_ns=1_700_000_000_000_000_000)
    assert import_mcap(path).equals(short_log)


def test_csv_without_header_needs_the_fields(short_log: EncoderLog, tmp_path: Path) -> None:
    """A CSV with no ambit header line is refused until the header fields are given."""
    path = tmp_path / "bare.csv"
    pd.DataFrame(short_log.to_columns()).to_csv(path, index=False, float_format="%.17g")
    with pytest.raises(LogImportError, match="command_sha256"):
        import_csv(path)
    log = import_csv(path, header=short_log.header.to_dict())
    assert log.equals(short_log)


def test_missing_column_is_named(short_log: EncoderLog, tmp_path: Path) -> None:
    """A CSV lacking a column is refused with the column's name."""
    cols = short_log.to_columns()
    del cols["q_rad.left_knee_joint"]
    with pytest.raises(LogSchemaError, match=r"q_rad\.left_knee_joint"):
        EncoderLog.from_columns(short_log.header, cols)


def test_non_increasing_time_is_refused(short_log: EncoderLog) -> None:
    """Times must increase: a repeated stamp is refused, naming the sample."""
    cols = short_log.to_columns()
    cols["t_s"] = cols["t_s"].copy()
    cols["t_s"][5] = cols["t_s"][4]
    with pytest.raises(LogSchemaError, match=r"t_s\[5\]"):
        EncoderLog.from_columns(short_log.header, cols)
