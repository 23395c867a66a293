"""MCAP bags as robots record them: the topic layouts, their detection, and two readers.

Layouts (``Layout``):

- ``project``: the project's own topics (``ambit_lab.hardware.importers.TOPICS``);
- ``unitree_hg``: Unitree's ROS 2 interface, ``unitree_hg/msg/LowState`` (``/lowstate``: per
  motor q, dq, tau_est; the IMU) and optionally ``unitree_hg/msg/LowCmd`` (``/lowcmd``: per motor
  q, dq, tau, kp, kd); motor slots map to joints by :mod:`ambit_lab.hardware.unitree_hg`;
- ``joint_state``: a ``sensor_msgs/msg/JointState`` topic (position, velocity, effort, joints by
  name) and optionally a ``sensor_msgs/msg/Imu`` topic.

Messages are decoded with the message definitions stored in the MCAP's schema records
(``mcap_ros2``'s decoder factory), so any recorder's bag of these types reads. Time: LowState and
LowCmd carry no stamp, so their log time is used; JointState and Imu use their header stamp
(log time where the stamp is zero). Every other topic is sampled by its latest message at or
before each state message; state messages before the first message of such a topic are dropped
(and counted). Gains come from the command topic when there is one, else from the robot config
(``kp``, ``kd`` per joint); the log's ``meta`` says which (``gains_source``), with the layout,
the topics used and what was absent.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from ambit_lab.hardware.exceptions import LogImportError
from ambit_lab.hardware.log_schema import EncoderLog, LogHeader
from ambit_lab.hardware.unitree_hg import N_MOTOR_SLOTS, motor_indices

Layout = Literal["project", "unitree_hg", "joint_state"]
LAYOUTS: tuple[Layout, ...] = ("project", "unitree_hg", "joint_state")
LOWSTATE = "unitree_hg/msg/LowState"
LOWCMD = "unitree_hg/msg/LowCmd"
JOINT_STATE = "sensor_msgs/msg/JointState"
IMU = "sensor_msgs/msg/Imu"
#: What each layout needs, for the errors.
NEEDS: dict[Layout, str] = {
    "project": "/joint_states and /joint_command (sensor_msgs/msg/JointState), "
    "/joint_command/kp and /joint_command/kd (std_msgs/msg/Float64MultiArray), /imu "
    "(sensor_msgs/msg/Imu)",
    "unitree_hg": f"a {LOWSTATE} topic (/lowstate); a {LOWCMD} topic (/lowcmd) is optional",
    "joint_state": f"a {JOINT_STATE} topic (any name); a {IMU} topic is optional",
}


@dataclass(frozen=True, kw_only=True)
class McapImport:
    """An imported bag and how it was read.

    Attributes:
        log: the encoder log.
        layout: the layout read.
        gains_source: ``"command"`` (the command topic's kp, kd) or ``"robot_config"``.
        topics: role (``state``, ``command``, ``imu``, ...) -> topic read.
        notes: what was absent and how it was filled, for the user.
    """

    log: EncoderLog
    layout: Layout
    gains_source: str
    topics: dict[str, str]
    notes: tuple[str, ...] = field(default_factory=tuple)


def mcap_file(path: Path) -> Path:
    """The ``.mcap`` file of a path: the file itself, or the one in a bag folder (``ros2 bag``)."""
    if not path.is_dir():
        return path
    files = sorted(path.glob("*.mcap"))
    if len(files) != 1:
        raise LogImportError(
            f"{path}: a bag folder must hold exactly one .mcap file, found "
            f"{[f.name for f in files]}; pass the .mcap file itself"
        )
    return files[0]


def list_channels(path: Path) -> dict[str, str]:
    """Topic -> message type (schema name) of every channel in the file."""
    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        if summary is not None and summary.channels:
            return {
                c.topic: summary.schemas[c.schema_id].name if c.schema_id in summary.schemas else ""
                for c in summary.channels.values()
            }
        f.seek(0)
        return {c.topic: s.name if s else "" for s, c, _ in make_reader(f).iter_messages()}


def _pick(
    channels: dict[str, str], msgtype: str, preferred: str, given: str | None, role: str, where: str
) -> str | None:
    """The topic of one role: the given one, else the only one of its type, else the preferred."""
    if given is not None:
        if channels.get(given) != msgtype:
            raise LogImportError(
                f"{where}: {role} topic {given} is {channels.get(given, 'absent')!r}, expected "
                f"{msgtype}; topics found: {channels}"
            )
        return given
    of_type = sorted(t for t, m in channels.items() if m == msgtype)
    if len(of_type) <= 1:
        return of_type[0] if of_type else None
    if preferred in of_type:
        return preferred
    raise LogImportError(
        f"{where}: several {msgtype} topics {of_type} and none is {preferred}; "
        f"name the {role} topic"
    )


def detect_layout(channels: dict[str, str], project_topics: dict[str, str], where: str) -> Layout:
    """The layout the topics fit: project, else unitree_hg, else joint_state.

    Raises:
        LogImportError: none fits; the message lists the topics found and what each layout needs.
    """
    if all(t in channels for t in project_topics.values()):
        return "project"
    if LOWSTATE in channels.values():
        return "unitree_hg"
    if JOINT_STATE in channels.values():
        return "joint_state"
    raise layout_error(channels, where, "no layout fits the topics")


def layout_error(channels: dict[str, str], where: str, what: str) -> LogImportError:
    needs = "; ".join(f"{name} needs {text}" for name, text in NEEDS.items())
    return LogImportError(f"{where}: {what}. Topics found: {channels or 'none'}. {needs}")


def _stamp_ns(message: Any, decoded: Any) -> int:
    header = getattr(decoded, "header", None)
    if header is not None:
        t = header.stamp.sec * 1_000_000_000 + header.stamp.nanosec
        if t > 0:
            return int(t)
    return int(message.log_time)


def _read_topics(path: Path, topics: list[str]) -> dict[str, tuple[np.ndarray, list[Any]]]:
    """Topic -> (stamps (M,) [ns], decoded messages), decoded with the file's own schemas."""
    got: dict[str, tuple[list[int], list[Any]]] = {t: ([], []) for t in topics}
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        try:
            for _, channel, message, decoded in reader.iter_decoded_messages(topics=topics):
                stamps, msgs = got[channel.topic]
                stamps.append(_stamp_ns(message, decoded))
                msgs.append(decoded)
        except McapError as err:
            raise LogImportError(
                f"{path}: cannot decode {topics} with the bag's own message definitions ({err}); "
                "messages must be CDR with ros2msg schemas, as ros2 bag record -s mcap stores them"
            ) from None
    out = {}
    for t, (stamps, msgs) in got.items():
        order = np.argsort(np.asarray(stamps, dtype=np.int64), kind="stable")
        out[t] = (np.asarray(stamps, dtype=np.int64)[order], [msgs[i] for i in order])
    return out


def _align(
    t_state: np.ndarray, others: dict[str, np.ndarray], where: str
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Keep the state samples at or after every other topic's first message; index of each
    topic's latest message at or before each kept sample.

    Returns:
        keep: indices (N,) of the kept state samples; topic -> message index (N,).
    """
    start = max([t[0] for t in others.values()], default=t_state[0])
    keep = np.flatnonzero(t_state >= start)
    if len(keep) < 2:
        raise LogImportError(
            f"{where}: fewer than 2 state messages at or after the first message of "
            f"{list(others)}; every topic must overlap the state topic"
        )
    idx = {t: np.searchsorted(ts, t_state[keep], side="right") - 1 for t, ts in others.items()}
    return keep, idx


def _config_gains(cfg: Any, n: int) -> tuple[np.ndarray, np.ndarray, str]:
    kp = np.array([j.kp for j in cfg.joints], dtype=float)
    kd = np.array([j.kd for j in cfg.joints], dtype=float)
    detail = f"robot config {cfg.path.name} [joint] kp, kd: {cfg.pd_gain_source}"
    return np.tile(kp, (n, 1)), np.tile(kd, (n, 1)), detail


def _finish(
    head: LogHeader,
    layout: Layout,
    topics: dict[str, str],
    gains_source: str,
    gains_detail: str,
    notes: list[str],
    dropped: int,
    arrays: dict[str, np.ndarray],
    t_ns: np.ndarray,
) -> McapImport:
    if dropped:
        notes.append(f"{dropped} state message(s) before the other topics' first were dropped")
    meta = {
        **head.meta,
        "mcap_layout": layout,
        "mcap_topics": topics,
        "gains_source": gains_source,
        "gains_detail": gains_detail,
        "mcap_notes": notes,
    }
    head = replace(head, meta=meta, source=head.source or f"mcap {layout}")
    log = EncoderLog(header=head, t_s=(t_ns - t_ns[0]) / 1e9, **arrays)
    return McapImport(
        log=log, layout=layout, gains_source=gains_source, topics=topics, notes=tuple(notes)
    )


def _no_command(q: np.ndarray, dq: np.ndarray, notes: list[str]) -> dict[str, np.ndarray]:
    notes.append(
        "no command topic: q_cmd and dq_cmd are the measured q and dq, tau_ff is 0 "
        "(compare against the plan, not against q_cmd)"
    )
    return {"q_cmd_rad": q.copy(), "dq_cmd_radps": dq.copy(), "tau_ff_nm": np.zeros_like(q)}


def read_unitree_hg(
    path: Path,
    head: LogHeader,
    cfg: Any,
    channels: dict[str, str],
    *,
    state_topic: str | None = None,
    command_topic: str | None = None,
) -> McapImport:
    """Read a unitree_hg bag (LowState, optional LowCmd) into the header's joint order.

    Raises:
        LogImportError: no LowState topic, too few motor slots, topics that do not overlap.
    """
    where = str(path)
    state = _pick(channels, LOWSTATE, "/lowstate", state_topic, "state", where)
    if state is None:
        raise layout_error(channels, where, f"layout unitree_hg needs a {LOWSTATE} topic")
    command = _pick(channels, LOWCMD, "/lowcmd", command_topic, "command", where)
    slots = motor_indices(head.robot, head.joint_names)
    msgs = _read_topics(path, [state] + ([command] if command else []))
    t_state, states = msgs[state]
    if len(states) < 2:
        raise LogImportError(f"{where}: {state} has {len(states)} message(s), need at least 2")
    notes: list[str] = []
    if command and not len(msgs[command][0]):
        notes.append(f"{command} has no messages: read as absent")
        command = None
    others = {command: msgs[command][0]} if command else {}
    keep, idx = _align(t_state, others, where)
    states = [states[i] for i in keep]
    n_slots = min(len(m.motor_state) for m in states)
    if n_slots <= max(slots):
        raise LogImportError(
            f"{where}: {state} has {n_slots} motor slots, the {head.robot} layout needs "
            f"{max(slots) + 1} (of {N_MOTOR_SLOTS})"
        )

    def motor_field(messages: list[Any], motors: str, name: str) -> np.ndarray:  # (N, 24)
        return np.array(
            [[getattr(getattr(m, motors)[k], name) for k in slots] for m in messages], dtype=float
        )

    q = motor_field(states, "motor_state", "q")
    dq = motor_field(states, "motor_state", "dq")
    tau = motor_field(states, "motor_state", "tau_est")
    arrays = {"q_rad": q, "dq_radps": dq, "tau_est_nm": tau}
    imu = [m.imu_state for m in states]
    arrays["imu_quat_wxyz"] = np.array([list(m.quaternion) for m in imu], dtype=float)
    arrays["imu_gyro_radps"] = np.array([list(m.gyroscope) for m in imu], dtype=float)
    arrays["imu_acc_mps2"] = np.array([list(m.accelerometer) for m in imu], dtype=float)
    topics = {"state": state, "imu": f"{state} (imu_state)"}
    if command:
        cmds = [msgs[command][1][i] for i in idx[command]]
        topics["command"] = command
        for attr, name in (
            ("q_cmd_rad", "q"),
            ("dq_cmd_radps", "dq"),
            ("tau_ff_nm", "tau"),
            ("kp_nm_per_rad", "kp"),
            ("kd_nms_per_rad", "kd"),
        ):
            arrays[attr] = motor_field(cmds, "motor_cmd", name)
        gains_source, detail = "command", f"{command} motor_cmd[].kp, kd"
    else:
        arrays |= _no_command(q, dq, notes)
        kp, kd, detail = _config_gains(cfg, len(states))
        arrays |= {"kp_nm_per_rad": kp, "kd_nms_per_rad": kd}
        gains_source = "robot_config"
    dropped = len(t_state) - len(keep)
    return _finish(
        head, "unitree_hg", topics, gains_source, detail, notes, dropped, arrays, t_state[keep]
    )


def read_joint_state(
    path: Path,
    head: LogHeader,
    cfg: Any,
    channels: dict[str, str],
    *,
    state_topic: str | None = None,
    imu_topic: str | None = None,
) -> McapImport:
    """Read a JointState bag (optional Imu) into the header's joint order; gains from the config.

    Raises:
        LogImportError: no JointState topic, a joint missing from the messages (named), empty or
            wrongly sized fields, topics that do not overlap.
    """
    where = str(path)
    state = _pick(channels, JOINT_STATE, "/joint_states", state_topic, "state", where)
    if state is None:
        raise layout_error(channels, where, f"layout joint_state needs a {JOINT_STATE} topic")
    imu_t = _pick(channels, IMU, "/imu", imu_topic, "imu", where)
    msgs = _read_topics(path, [state] + ([imu_t] if imu_t else []))
    t_state, states = msgs[state]
    if len(states) < 2:
        raise LogImportError(f"{where}: {state} has {len(states)} message(s), need at least 2")
    notes: list[str] = []
    if imu_t and not len(msgs[imu_t][0]):
        notes.append(f"{imu_t} has no messages: read as absent")
        imu_t = None
    keep, idx = _align(t_state, {imu_t: msgs[imu_t][0]} if imu_t else {}, where)
    names = list(head.joint_names)
    n = len(keep)
    q, dq, tau = (np.zeros((n, len(names))) for _ in range(3))  # (N, 24) each
    empty: set[tuple[str, int]] = set()  # (field, row) left empty by the publisher
    for row, i in enumerate(keep):
        m = states[i]
        have = list(m.name)
        lacking = [j for j in names if j not in have]
        if lacking:
            raise LogImportError(
                f"{where}: {state} message {i} lacks joints {lacking} of {head.robot}; it names "
                f"{have}"
            )
        col = [have.index(j) for j in names]
        for out, fld in ((q, "position"), (dq, "velocity"), (tau, "effort")):
            values = np.asarray(getattr(m, fld), dtype=float)
            if len(values) == 0 and fld != "position":
                empty.add((fld, row))
                continue
            if len(values) != len(have):
                raise LogImportError(
                    f"{where}: {state} message {i} has {len(values)} {fld} values for "
                    f"{len(have)} names; each field must have one value per name (or none, for "
                    "velocity and effort)"
                )
            out[row] = values[col]
    t_s = (t_state[keep] - t_state[keep][0]) / 1e9
    for fld in ("velocity", "effort"):
        rows = sum(1 for f, _ in empty if f == fld)
        if rows and rows < n:
            raise LogImportError(
                f"{where}: {state} leaves {fld} empty in {rows} of {n} messages; it must be "
                "empty in all or in none"
            )
    if any(f == "velocity" for f, _ in empty):
        dq = np.gradient(q, t_s, axis=0)
        notes.append("JointState velocity empty: dq is the finite difference of q")
    if any(f == "effort" for f, _ in empty):
        notes.append("JointState effort empty: tau_est is 0 (not a measurement)")
    arrays = {"q_rad": q, "dq_radps": dq, "tau_est_nm": tau} | _no_command(q, dq, notes)
    kp, kd, detail = _config_gains(cfg, n)
    arrays |= {"kp_nm_per_rad": kp, "kd_nms_per_rad": kd}
    topics = {"state": state}
    if imu_t:
        topics["imu"] = imu_t
        imu = [msgs[imu_t][1][i] for i in idx[imu_t]]
        o = [m.orientation for m in imu]
        w = [m.angular_velocity for m in imu]
        a = [m.linear_acceleration for m in imu]
        arrays["imu_quat_wxyz"] = np.array([[v.w, v.x, v.y, v.z] for v in o], dtype=float)
        arrays["imu_gyro_radps"] = np.array([[v.x, v.y, v.z] for v in w], dtype=float)
        arrays["imu_acc_mps2"] = np.array([[v.x, v.y, v.z] for v in a], dtype=float)
    else:
        notes.append(
            "no IMU topic: imu_quat is the identity, gyro and acc are 0 (not a measurement)"
        )
        arrays["imu_quat_wxyz"] = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
        arrays["imu_gyro_radps"] = np.zeros((n, 3))
        arrays["imu_acc_mps2"] = np.zeros((n, 3))
    dropped = len(t_state) - n
    return _finish(
        head, "joint_state", topics, "robot_config", detail, notes, dropped, arrays, t_state[keep]
    )
