"""Encoder logs from CSV and from MCAP (ROS 2 bags), and back.

CSV: the first line is ``# ambit-encoder-log <header JSON>``, then one header row with the
schema's column names (:func:`ambit_lab.hardware.log_schema.column_names`) and one row per
sample; floats are written with 17 significant digits, so a log round-trips bit for bit. A CSV
without the first line imports when the header fields are given (``header=``).

MCAP (ROS 2 profile, CDR-encoded, standard message types), one message per topic per sample:

- ``/joint_states`` (``sensor_msgs/msg/JointState``): measured q, dq, torque estimate (effort);
- ``/joint_command`` (``sensor_msgs/msg/JointState``): commanded q, dq, feed-forward (effort);
- ``/joint_command/kp`` and ``/joint_command/kd`` (``std_msgs/msg/Float64MultiArray``): gains,
  in the name order of the ``/joint_command`` message logged at the same time;
- ``/imu`` (``sensor_msgs/msg/Imu``): orientation, angular velocity, linear acceleration.

The time base is ``/joint_states``' header stamp minus an offset: the ``t0_ns`` of the bag's
``ambit_log`` metadata record, else the first stamp. Other topics are matched to it by the
latest message at or before each sample (log time for the gain arrays, which have no stamp).
Joint names are matched by name, in any order. The ``ambit_log`` metadata record carries the
log header; a bag from a robot without it imports when ``header=`` gives the fields.

Bags as robots record them (Unitree's ``/lowstate`` and ``/lowcmd``, or plain
``sensor_msgs/msg/JointState``) import too: :func:`read_mcap` detects the layout from the topics
(:mod:`ambit_lab.hardware.mcap_layouts`).
"""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from mcap_ros2.writer import Writer as Ros2Writer

from ambit_lab.hardware.exceptions import LogImportError, LogSchemaError
from ambit_lab.hardware.log_schema import EncoderLog, LogHeader
from ambit_lab.hardware.mcap_layouts import (
    JOINT_STATE,
    LAYOUTS,
    LOWSTATE,
    Layout,
    McapImport,
    detect_layout,
    layout_error,
    list_channels,
    mcap_file,
    read_joint_state,
    read_unitree_hg,
)
from ambit_lab.model import ModelError, load_robot_cfg

CSV_MAGIC = "# ambit-encoder-log "
METADATA_NAME = "ambit_log"
TOPICS = {
    "state": "/joint_states",
    "command": "/joint_command",
    "kp": "/joint_command/kp",
    "kd": "/joint_command/kd",
    "imu": "/imu",
}

_HEADER_DEF = """================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
"""
JOINT_STATE_DEF = (
    "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\n"
    "float64[] effort\n" + _HEADER_DEF
)
IMU_DEF = (
    "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\n"
    "float64[9] orientation_covariance\ngeometry_msgs/Vector3 angular_velocity\n"
    "float64[9] angular_velocity_covariance\ngeometry_msgs/Vector3 linear_acceleration\n"
    "float64[9] linear_acceleration_covariance\n" + _HEADER_DEF + "=" * 80 + "\n"
    "MSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n"
    + "=" * 80
    + "\nMSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n"
)
FLOAT64_MULTIARRAY_DEF = (
    "std_msgs/MultiArrayLayout layout\nfloat64[] data\n" + "=" * 80 + "\n"
    "MSG: std_msgs/MultiArrayLayout\nstd_msgs/MultiArrayDimension[] dim\nuint32 data_offset\n"
    + "=" * 80
    + "\nMSG: std_msgs/MultiArrayDimension\nstring label\nuint32 size\nuint32 stride\n"
)


def _header_from(
    found: dict[str, Any] | None, given: dict[str, Any] | None, where: str
) -> LogHeader:
    merged = {**(found or {}), **(given or {})}
    if not merged:
        raise LogImportError(
            f"{where}: no ambit log header in the file; pass the header fields (robot, "
            "joint_names, command_sha256, supported, simulated)"
        )
    try:
        return LogHeader.from_dict(merged, where=f"{where}: header")
    except (LogSchemaError, TypeError) as err:
        raise LogImportError(str(err)) from None


# --- CSV ------------------------------------------------------------------------------------


def write_csv(log: EncoderLog, path: str | Path) -> Path:
    """Write a log as CSV (header line, then the schema's columns, 17 significant digits)."""
    path = Path(path)
    buf = io.StringIO()
    buf.write(CSV_MAGIC + log.header.to_json() + "\n")
    pd.DataFrame(log.to_columns()).to_csv(buf, index=False, float_format="%.17g")
    path.write_text(buf.getvalue())
    return path


def import_csv(path: str | Path, *, header: dict[str, Any] | None = None) -> EncoderLog:
    """Read a CSV log (see the module docstring); ``header`` fields override the file's.

    Raises:
        LogImportError: no header anywhere, or a malformed header.
        LogSchemaError: columns or values off the schema.
    """
    path = Path(path)
    with path.open() as f:
        first = f.readline()
        found = None
        if first.startswith(CSV_MAGIC):
            try:
                found = json.loads(first[len(CSV_MAGIC) :])
            except json.JSONDecodeError as err:
                raise LogImportError(f"{path}: header line is not JSON: {err}") from None
        else:
            f.seek(0)
        frame = pd.read_csv(f)
    return EncoderLog.from_columns(_header_from(found, header, str(path)), frame, where=str(path))


# --- MCAP -----------------------------------------------------------------------------------


def _stamp(t_ns: int) -> dict[str, int]:
    return {"sec": int(t_ns // 1_000_000_000), "nanosec": int(t_ns % 1_000_000_000)}


def write_mcap(log: EncoderLog, path: str | Path, *, t0_ns: int = 0) -> Path:
    """Write a log as a ROS 2 MCAP bag (topics in the module docstring).

    Args:
        log: the log.
        path: the output ``.mcap``.
        t0_ns: stamp of ``t_s = 0`` [ns] (e.g. a UNIX time); stored in the metadata.
    """
    path = Path(path)
    names = list(log.header.joint_names)
    t_ns = np.round(log.t_s * 1e9).astype(np.int64) + t0_ns
    with path.open("wb") as f, Ros2Writer(f) as writer:
        js = writer.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE_DEF)
        imu = writer.register_msgdef("sensor_msgs/msg/Imu", IMU_DEF)
        arr = writer.register_msgdef("std_msgs/msg/Float64MultiArray", FLOAT64_MULTIARRAY_DEF)
        writer.add_metadata(METADATA_NAME, {"header": log.header.to_json(), "t0_ns": str(t0_ns)})
        layout = {"dim": [{"label": "joint", "size": len(names), "stride": len(names)}]}
        zeros9 = [0.0] * 9
        for k, stamp_ns in enumerate(t_ns.tolist()):
            hdr = {"stamp": _stamp(stamp_ns), "frame_id": ""}
            t = int(stamp_ns)
            writer.write_message(
                TOPICS["state"],
                js,
                {
                    "header": hdr,
                    "name": names,
                    "position": log.q_rad[k].tolist(),
                    "velocity": log.dq_radps[k].tolist(),
                    "effort": log.tau_est_nm[k].tolist(),
                },
                log_time=t,
            )
            writer.write_message(
                TOPICS["command"],
                js,
                {
                    "header": hdr,
                    "name": names,
                    "position": log.q_cmd_rad[k].tolist(),
                    "velocity": log.dq_cmd_radps[k].tolist(),
                    "effort": log.tau_ff_nm[k].tolist(),
                },
                log_time=t,
            )
            for key, gains in (("kp", log.kp_nm_per_rad), ("kd", log.kd_nms_per_rad)):
                writer.write_message(
                    TOPICS[key], arr, {"layout": layout, "data": gains[k].tolist()}, log_time=t
                )
            w, x, y, z = log.imu_quat_wxyz[k].tolist()
            gx, gy, gz = log.imu_gyro_radps[k].tolist()
            ax, ay, az = log.imu_acc_mps2[k].tolist()
            writer.write_message(
                TOPICS["imu"],
                imu,
                {
                    "header": {**hdr, "frame_id": "imu"},
                    "orientation": {"x": x, "y": y, "z": z, "w": w},
                    "orientation_covariance": zeros9,
                    "angular_velocity": {"x": gx, "y": gy, "z": gz},
                    "angular_velocity_covariance": zeros9,
                    "linear_acceleration": {"x": ax, "y": ay, "z": az},
                    "linear_acceleration_covariance": zeros9,
                },
                log_time=t,
            )
    return path


def _hold_index(t_ref: np.ndarray, t_msg: np.ndarray, topic: str, where: str) -> np.ndarray:
    """Index of the latest message at or before each reference time."""
    order = np.argsort(t_msg, kind="stable")
    k = np.searchsorted(t_msg[order], t_ref, side="right") - 1
    if np.any(k < 0):
        raise LogImportError(
            f"{where}: topic {topic} starts {(t_msg.min() - t_ref[0]) / 1e9:.3f} s after "
            f"{TOPICS['state']}; every topic must have a message at or before the first sample"
        )
    return order[k]


def _read_project(path: Path, *, header: dict[str, Any] | None = None) -> EncoderLog:
    """Read a bag in the project's layout (see the module docstring); ``header`` fields override
    the bag's.

    Raises:
        LogImportError: a topic missing, a joint missing from a message, no header.
        LogSchemaError: values off the schema.
    """
    path = Path(path)
    where = str(path)
    msgs: dict[str, list[tuple[int, Any]]] = {t: [] for t in TOPICS.values()}
    found: dict[str, Any] | None = None
    t0_ns: int | None = None
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for record in reader.iter_metadata():
            if record.name == METADATA_NAME:
                found = json.loads(record.metadata["header"])
                t0_ns = int(record.metadata.get("t0_ns", "0"))
        f.seek(0)
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, decoded in reader.iter_decoded_messages(
            topics=list(TOPICS.values())
        ):
            stamp = message.log_time
            if hasattr(decoded, "header"):
                stamp = decoded.header.stamp.sec * 1_000_000_000 + decoded.header.stamp.nanosec
            msgs[channel.topic].append((stamp, decoded))
    missing = [t for t, m in msgs.items() if not m]
    if missing:
        raise LogImportError(f"{where}: no messages on {missing}; expected topics {TOPICS}")
    head = _header_from(found, header, where)
    names = list(head.joint_names)
    state = msgs[TOPICS["state"]]
    t_ref = np.array([s for s, _ in state], dtype=np.int64)
    base = int(t_ref[0]) if t0_ns is None else t0_ns

    def joint_matrix(topic: str, fields: tuple[str, ...]) -> list[np.ndarray]:
        entries = msgs[topic]
        k = _hold_index(t_ref, np.array([s for s, _ in entries]), topic, where)
        out = [np.zeros((len(t_ref), len(names))) for _ in fields]
        for row, i in enumerate(k):
            m = entries[i][1]
            try:
                col = [list(m.name).index(n) for n in names]
            except ValueError:
                lacking = sorted(set(names) - set(m.name))
                raise LogImportError(f"{where}: {topic} message lacks joints {lacking}") from None
            for a, fld in zip(out, fields, strict=True):
                a[row] = np.asarray(getattr(m, fld), dtype=float)[col]
        return out

    q, dq, tau = joint_matrix(TOPICS["state"], ("position", "velocity", "effort"))
    qc, dqc, ff = joint_matrix(TOPICS["command"], ("position", "velocity", "effort"))
    cmd_entries = msgs[TOPICS["command"]]
    cmd_k = _hold_index(t_ref, np.array([s for s, _ in cmd_entries]), TOPICS["command"], where)

    def gains(topic: str) -> np.ndarray:
        entries = msgs[topic]
        k = _hold_index(t_ref, np.array([s for s, _ in entries]), topic, where)
        out = np.zeros((len(t_ref), len(names)))
        for row, i in enumerate(k):
            order = list(cmd_entries[cmd_k[row]][1].name)
            out[row] = np.asarray(entries[i][1].data, dtype=float)[[order.index(n) for n in names]]
        return out

    imu_entries = msgs[TOPICS["imu"]]
    ik = _hold_index(t_ref, np.array([s for s, _ in imu_entries]), TOPICS["imu"], where)
    imu = [imu_entries[i][1] for i in ik]
    quat = np.array(
        [[m.orientation.w, m.orientation.x, m.orientation.y, m.orientation.z] for m in imu]
    )
    gyro = np.array(
        [[m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z] for m in imu]
    )
    acc = np.array(
        [[m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z] for m in imu]
    )
    return EncoderLog(
        header=head,
        t_s=(t_ref - base) / 1e9,
        q_rad=q,
        dq_radps=dq,
        tau_est_nm=tau,
        q_cmd_rad=qc,
        dq_cmd_radps=dqc,
        tau_ff_nm=ff,
        kp_nm_per_rad=gains(TOPICS["kp"]),
        kd_nms_per_rad=gains(TOPICS["kd"]),
        imu_quat_wxyz=quat,
        imu_gyro_radps=gyro,
        imu_acc_mps2=acc,
    )


def read_mcap(
    path: str | Path,
    *,
    header: dict[str, Any] | None = None,
    layout: Layout | None = None,
    state_topic: str | None = None,
    command_topic: str | None = None,
    imu_topic: str | None = None,
) -> McapImport:
    """Read an MCAP bag (a ``.mcap`` file or a ``ros2 bag`` folder) in any layout
    (:mod:`ambit_lab.hardware.mcap_layouts`); ``header`` fields override the bag's.

    Args:
        path: the bag.
        header: header fields (robot, joint_names, command_sha256, supported, simulated, ...);
            a robot's bag has no ambit header, so they are needed there.
        layout: ``project``, ``unitree_hg`` or ``joint_state``; ``None`` detects it from the topics.
        state_topic, command_topic, imu_topic: topics to read where the bag has several of a type.

    Raises:
        LogImportError: no layout fits (the message lists the topics found and what each layout
            needs), a topic or joint missing, no header.
        LogSchemaError: values off the schema.
    """
    path = mcap_file(Path(path))
    where = str(path)
    channels = list_channels(path)
    if layout is None:
        layout = detect_layout(channels, TOPICS, where)
    elif layout not in LAYOUTS:
        raise LogImportError(f"layout {layout!r} is not one of {list(LAYOUTS)}")
    if layout == "project":
        missing = [t for t in TOPICS.values() if t not in channels]
        if missing:
            raise layout_error(channels, where, f"layout project lacks {missing}")
        log = _read_project(path, header=header)
        return McapImport(log=log, layout="project", gains_source="command", topics=dict(TOPICS))
    needed = LOWSTATE if layout == "unitree_hg" else JOINT_STATE
    if needed not in channels.values():
        raise layout_error(channels, where, f"layout {layout} needs a {needed} topic")
    found = None
    with path.open("rb") as f:
        for record in make_reader(f).iter_metadata():
            if record.name == METADATA_NAME:
                found = json.loads(record.metadata["header"])
    head = _header_from(found, header, where)
    try:
        cfg = load_robot_cfg(head.robot)
    except ModelError as err:
        raise LogImportError(f"{where}: header robot {head.robot!r}: {err}") from None
    if tuple(head.joint_names) != cfg.joint_names:
        raise LogImportError(
            f"{where}: header joint_names {list(head.joint_names)} are not {cfg.name}'s "
            f"{list(cfg.joint_names)}"
        )
    if layout == "unitree_hg":
        return read_unitree_hg(
            path, head, cfg, channels, state_topic=state_topic, command_topic=command_topic
        )
    return read_joint_state(path, head, cfg, channels, state_topic=state_topic, imu_topic=imu_topic)


def import_mcap(
    path: str | Path,
    *,
    header: dict[str, Any] | None = None,
    layout: Layout | None = None,
    state_topic: str | None = None,
    command_topic: str | None = None,
    imu_topic: str | None = None,
) -> EncoderLog:
    """Read an MCAP bag in any layout; :func:`read_mcap`'s log (same arguments and errors)."""
    return read_mcap(
        path,
        header=header,
        layout=layout,
        state_topic=state_topic,
        command_topic=command_topic,
        imu_topic=imu_topic,
    ).log
