"""The encoder-log schema and its native format (parquet).

A log is one row per control cycle. Columns (every value float64; ``J`` runs over the 24 joint
names of the header, in the robot config's order; the full description is in
``docs/hardware.md``):

==========================  ===========  ==================================================
column                      unit         meaning
==========================  ===========  ==================================================
``t_s``                     s            time since the first command sample, on a 1 ns grid
``q_rad.J``                 rad          measured joint position (encoder)
``dq_radps.J``              rad/s        measured joint velocity
``tau_est_nm.J``            N m          estimated joint torque (motor current)
``q_cmd_rad.J``             rad          commanded position
``dq_cmd_radps.J``          rad/s        commanded velocity
``tau_ff_nm.J``             N m          commanded feed-forward torque
``kp_nm_per_rad.J``         N m/rad      commanded stiffness
``kd_nms_per_rad.J``        N m s/rad    commanded damping
``imu_quat_{w,x,y,z}``      -            pelvis IMU orientation, world from IMU (unit quaternion)
``imu_gyro_{x,y,z}_radps``  rad/s        angular rate, IMU frame
``imu_acc_{x,y,z}_mps2``    m/s^2        specific force (accelerometer), IMU frame
==========================  ===========  ==================================================

The header (:class:`LogHeader`) is stored as JSON under the parquet schema metadata key
``ambit.log_header``: robot, joint names, the sha256 of the command file that was executed,
whether the robot was supported, whether the log is simulated, and free-form ``meta``.
"""

from __future__ import annotations

import datetime as dt
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from ambit_lab.hardware.exceptions import LogSchemaError

SCHEMA = "ambit-encoder-log/1"
HEADER_KEY = b"ambit.log_header"
#: Per-joint quantities: (column prefix, EncoderLog attribute).
JOINT_FIELDS: tuple[tuple[str, str], ...] = (
    ("q_rad", "q_rad"),
    ("dq_radps", "dq_radps"),
    ("tau_est_nm", "tau_est_nm"),
    ("q_cmd_rad", "q_cmd_rad"),
    ("dq_cmd_radps", "dq_cmd_radps"),
    ("tau_ff_nm", "tau_ff_nm"),
    ("kp_nm_per_rad", "kp_nm_per_rad"),
    ("kd_nms_per_rad", "kd_nms_per_rad"),
)
IMU_QUAT = ("imu_quat_w", "imu_quat_x", "imu_quat_y", "imu_quat_z")
IMU_GYRO = ("imu_gyro_x_radps", "imu_gyro_y_radps", "imu_gyro_z_radps")
IMU_ACC = ("imu_acc_x_mps2", "imu_acc_y_mps2", "imu_acc_z_mps2")
HEADER_FIELDS = (
    "schema",
    "robot",
    "joint_names",
    "command_sha256",
    "supported",
    "simulated",
    "created_utc",
    "source",
    "meta",
)


def column_names(joint_names: tuple[str, ...] | list[str]) -> list[str]:
    """Every column of a log with these joints, in the schema's order."""
    cols = ["t_s"]
    for prefix, _ in JOINT_FIELDS:
        cols += [f"{prefix}.{j}" for j in joint_names]
    return cols + list(IMU_QUAT + IMU_GYRO + IMU_ACC)


def snap_time_s(t_s: np.ndarray) -> np.ndarray:
    """Times [s] moved onto the 1 ns grid (``round(t * 1e9) / 1e9``), as every format stores."""
    return np.round(np.asarray(t_s, dtype=float) * 1e9) / 1e9


@dataclass(frozen=True, kw_only=True)
class LogHeader:
    """What a log is and which command file it executed.

    Attributes:
        robot: robot name.
        joint_names: the 24 joint names, the order of every joint column.
        command_sha256: the seal of the executed command file.
        supported: the robot hung from a support (the base did not carry its weight).
        simulated: the log comes from a simulation, not from a robot.
        created_utc: ISO 8601 time the log was written.
        source: what produced it (e.g. "ambit_lab.hardware.supported_sim", "robot R1-0042").
        meta: anything else, JSON-ready (simulation settings, operator notes).
        schema: the schema version.
    """

    robot: str
    joint_names: tuple[str, ...]
    command_sha256: str
    supported: bool
    simulated: bool
    created_utc: str = field(
        default_factory=lambda: dt.datetime.now(dt.UTC).isoformat(timespec="seconds")
    )
    source: str = ""
    meta: dict[str, Any] = field(default_factory=dict)
    schema: str = SCHEMA

    def __post_init__(self) -> None:
        # meta as JSON would give it back (tuples become lists), so headers compare equal
        # after a round trip through any format
        object.__setattr__(self, "meta", json.loads(json.dumps(self.meta)))
        object.__setattr__(self, "joint_names", tuple(self.joint_names))

    def to_dict(self) -> dict[str, Any]:
        d = {k: getattr(self, k) for k in HEADER_FIELDS}
        d["joint_names"] = list(self.joint_names)
        return d

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, d: dict[str, Any], where: str = "log header") -> LogHeader:
        required = ("robot", "joint_names", "command_sha256", "supported", "simulated")
        missing = [k for k in required if k not in d]
        extra = sorted(set(d) - set(HEADER_FIELDS))
        if missing or extra:
            raise LogSchemaError(
                f"{where}: missing {missing}, unexpected {extra}; fields are {list(HEADER_FIELDS)}"
            )
        if d.get("schema", SCHEMA) != SCHEMA:
            raise LogSchemaError(f"{where}: schema {d['schema']!r}, expected {SCHEMA!r}")
        for k in ("supported", "simulated"):
            if not isinstance(d[k], bool):
                raise LogSchemaError(f"{where}: {k} must be true or false, got {d[k]!r}")
        return cls(**{**d, "joint_names": tuple(d["joint_names"])})


@dataclass(frozen=True, kw_only=True, eq=False)
class EncoderLog:
    """An encoder log in memory: arrays (N, 24) in the header's joint order unless noted.

    Attributes:
        header: the header.
        t_s: times (N,) [s] since the first command sample, on a 1 ns grid.
        q_rad, dq_radps, tau_est_nm: measured position [rad], velocity [rad/s], torque [N m].
        q_cmd_rad, dq_cmd_radps, tau_ff_nm: commanded position, velocity, feed-forward torque.
        kp_nm_per_rad, kd_nms_per_rad: commanded gains [N m/rad], [N m s/rad].
        imu_quat_wxyz: IMU orientation (N, 4), world from IMU, (w, x, y, z).
        imu_gyro_radps: angular rate (N, 3) [rad/s], IMU frame.
        imu_acc_mps2: specific force (N, 3) [m/s^2], IMU frame.
    """

    header: LogHeader
    t_s: np.ndarray
    q_rad: np.ndarray
    dq_radps: np.ndarray
    tau_est_nm: np.ndarray
    q_cmd_rad: np.ndarray
    dq_cmd_radps: np.ndarray
    tau_ff_nm: np.ndarray
    kp_nm_per_rad: np.ndarray
    kd_nms_per_rad: np.ndarray
    imu_quat_wxyz: np.ndarray
    imu_gyro_radps: np.ndarray
    imu_acc_mps2: np.ndarray

    def __post_init__(self) -> None:
        for name in self.__dataclass_fields__:
            if name != "header":
                object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=float))
        object.__setattr__(self, "t_s", snap_time_s(self.t_s))
        validate(self)

    def __repr__(self) -> str:
        h = self.header
        kind = "simulated" if h.simulated else "robot"
        return (
            f"EncoderLog({h.robot!r}, {kind}, supported={h.supported}, N={len(self.t_s)}, "
            f"{self.t_s[-1] - self.t_s[0]:.2f} s, command={h.command_sha256[:12]}...)"
        )

    def __len__(self) -> int:
        return len(self.t_s)

    def to_columns(self) -> dict[str, np.ndarray]:
        """Every column (name -> (N,) array), in the schema's order."""
        cols: dict[str, np.ndarray] = {"t_s": self.t_s}
        for prefix, attr in JOINT_FIELDS:
            arr = getattr(self, attr)
            for j, name in enumerate(self.header.joint_names):
                cols[f"{prefix}.{name}"] = arr[:, j]
        for names, arr in (
            (IMU_QUAT, self.imu_quat_wxyz),
            (IMU_GYRO, self.imu_gyro_radps),
            (IMU_ACC, self.imu_acc_mps2),
        ):
            for i, name in enumerate(names):
                cols[name] = arr[:, i]
        return cols

    @classmethod
    def from_columns(cls, header: LogHeader, cols: Any, where: str = "log") -> EncoderLog:
        """Build a log from a mapping of column name -> (N,) values (a dict or a DataFrame).

        Raises:
            LogSchemaError: a column is missing or unexpected (the message lists both), or a
                value breaks the schema.
        """
        expected = column_names(header.joint_names)
        have = list(cols.keys())
        missing = [c for c in expected if c not in have]
        extra = [c for c in have if c not in expected]
        if missing or extra:
            raise LogSchemaError(
                f"{where}: {len(missing)} missing column(s) {missing[:6]}"
                f"{'...' if len(missing) > 6 else ''}, {len(extra)} unexpected {extra[:6]}; "
                "see docs/hardware.md for the schema"
            )

        def stack(names: list[str] | tuple[str, ...]) -> np.ndarray:
            return np.stack([np.asarray(cols[c], dtype=float) for c in names], axis=1)

        arrays = {
            attr: stack([f"{prefix}.{j}" for j in header.joint_names])
            for prefix, attr in JOINT_FIELDS
        }
        return cls(
            header=header,
            t_s=snap_time_s(np.asarray(cols["t_s"], dtype=float)),
            imu_quat_wxyz=stack(IMU_QUAT),
            imu_gyro_radps=stack(IMU_GYRO),
            imu_acc_mps2=stack(IMU_ACC),
            **arrays,
        )

    def equals(self, other: EncoderLog) -> bool:
        """Same header and bit-identical columns."""
        a, b = self.to_columns(), other.to_columns()
        return self.header == other.header and all(np.array_equal(a[k], b[k]) for k in a)


def validate(log: EncoderLog) -> None:
    """Check a log against the schema.

    Raises:
        LogSchemaError: naming the field and what it should be.
    """
    h = log.header
    n_j = len(h.joint_names)
    t = np.asarray(log.t_s)
    if t.ndim != 1 or len(t) < 2:
        raise LogSchemaError(f"log: t_s must be (N,) with N >= 2, got shape {t.shape}")
    n = len(t)
    if np.any(np.diff(t) <= 0):
        k = int(np.argmax(np.diff(t) <= 0))
        raise LogSchemaError(f"log: t_s must increase; t_s[{k + 1}] = {t[k + 1]} <= {t[k]}")
    shapes = {attr: (n, n_j) for _, attr in JOINT_FIELDS}
    shapes |= {"imu_quat_wxyz": (n, 4), "imu_gyro_radps": (n, 3), "imu_acc_mps2": (n, 3)}
    for attr, shape in shapes.items():
        arr = getattr(log, attr)
        if np.shape(arr) != shape:
            raise LogSchemaError(f"log: {attr} has shape {np.shape(arr)}, expected {shape}")
        if not np.all(np.isfinite(arr)):
            raise LogSchemaError(f"log: {attr} has non-finite entries")
    norm = np.linalg.norm(log.imu_quat_wxyz, axis=1)
    if np.max(np.abs(norm - 1.0)) > 1e-3:
        raise LogSchemaError(
            f"log: imu_quat_wxyz must be unit quaternions; norms range {norm.min():.4g} to "
            f"{norm.max():.4g}"
        )
    if len(h.command_sha256) != 64:
        raise LogSchemaError("log header: command_sha256 must be 64 hex digits")


def write_log(log: EncoderLog, path: str | Path) -> Path:
    """Write a log as parquet (zstd), header in the schema metadata; atomic."""
    path = Path(path)
    table = pa.table(log.to_columns())
    table = table.replace_schema_metadata({HEADER_KEY: log.header.to_json().encode()})
    tmp = path.with_name(path.name + ".tmp")
    pq.write_table(table, tmp, compression="zstd")
    tmp.replace(path)
    return path


def read_log(path: str | Path) -> EncoderLog:
    """Read a parquet log written by :func:`write_log` (or any parquet in the schema).

    Raises:
        LogSchemaError: no header, or columns or values off the schema.
    """
    table = pq.read_table(path)
    meta = table.schema.metadata or {}
    if HEADER_KEY not in meta:
        raise LogSchemaError(
            f"{path}: no {HEADER_KEY.decode()!r} entry in the parquet metadata; "
            "write logs with ambit_lab.hardware.write_log or import them (ambit hw import)"
        )
    header = LogHeader.from_dict(json.loads(meta[HEADER_KEY]), where=f"{path}: header")
    cols = {name: table.column(name).to_numpy() for name in table.column_names}
    return EncoderLog.from_columns(header, cols, where=str(path))
