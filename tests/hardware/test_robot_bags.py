"""MCAP bags as robots record them (Unitree's /lowstate and /lowcmd, plain JointState + Imu),
written by an independent writer (the rosbags library, storage mcap, CDR, as ``ros2 bag record``
writes them) and imported with the message definitions stored in the bag."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer as McapWriter
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from typer.testing import CliRunner

from ambit_lab.cli.hardware import app
from ambit_lab.hardware import LogImportError, read_log, read_mcap
from ambit_lab.hardware.unitree_hg import MOTOR_JOINTS, SKIPPED_MOTORS
from ambit_lab.model import load_robot_cfg, resolve_asset_dir

MSG_DIR = Path(__file__).parent / "msgs" / "unitree_hg"
#: Unitree's R1 deploy config: motor slot of each of the R1's 24 joints, in its joint order
#: (unitree_rl_mjlab deploy/robots/r1/config/policy/velocity/v0/params/deploy.yaml).
JOINT_IDS_MAP = [*range(14), *range(15, 20), *range(22, 27)]
N = 25  # samples per bag
DT_NS = 2_000_000  # 500 Hz
T0_NS = 1_765_000_000_000_000_000
SHA = "ab" * 32


@pytest.fixture(scope="module")
def typestore() -> Any:
    """ROS 2 Humble's types plus unitree_hg's, registered from the .msg text."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    types: dict[str, Any] = {}
    for name in ("IMUState", "MotorState", "MotorCmd", "LowState", "LowCmd"):
        types |= get_types_from_msg((MSG_DIR / f"{name}.msg").read_text(), f"unitree_hg/msg/{name}")
    store.register(types)
    return store


def header(robot: str) -> dict[str, Any]:
    return {
        "robot": robot,
        "joint_names": list(load_robot_cfg(robot).joint_names),
        "command_sha256": SHA,
        "supported": True,
        "simulated": False,
    }


def motor_values(rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Per-slot values (N, 35) of each motor field, float32 as the messages carry them."""
    keys = ("q", "dq", "tau_est", "q_cmd", "dq_cmd", "tau", "kp", "kd")
    return {k: rng.uniform(-2.0, 2.0, (N, 35)).astype(np.float32) for k in keys}


def write_unitree_bag(
    store: Any, folder: Path, vals: dict[str, np.ndarray], *, command: bool, cmd_delay: int = 0
) -> Path:
    """A ros2-bag folder with /lowstate (and /lowcmd from sample ``cmd_delay`` on)."""
    ty = store.types
    imu_quat = np.array([0.9, 0.1, -0.3, 0.2], dtype=np.float32)
    imu_quat /= np.linalg.norm(imu_quat)
    with Writer(folder, version=8, storage_plugin=StoragePlugin.MCAP) as w:
        cs = w.add_connection("/lowstate", "unitree_hg/msg/LowState", typestore=store)
        cc = (
            w.add_connection("/lowcmd", "unitree_hg/msg/LowCmd", typestore=store)
            if command
            else None
        )
        for k in range(N):
            t = T0_NS + k * DT_NS
            motors = [
                ty["unitree_hg/msg/MotorState"](
                    mode=1,
                    q=vals["q"][k, m],
                    dq=vals["dq"][k, m],
                    ddq=0.0,
                    tau_est=vals["tau_est"][k, m],
                    temperature=np.array([35, 36], dtype=np.int16),
                    vol=24.5,
                    sensor=np.zeros(2, np.uint32),
                    motorstate=0,
                    reserve=np.zeros(4, np.uint32),
                )
                for m in range(35)
            ]
            imu = ty["unitree_hg/msg/IMUState"](
                quaternion=imu_quat,
                gyroscope=np.array([0.01 * k, -0.02, 0.03], dtype=np.float32),
                accelerometer=np.array([0.1, 0.2, 9.8], dtype=np.float32),
                rpy=np.zeros(3, np.float32),
                temperature=40,
            )
            msg = ty["unitree_hg/msg/LowState"](
                version=np.zeros(2, np.uint32),
                mode_pr=0,
                mode_machine=5,
                tick=k * 2,
                imu_state=imu,
                motor_state=motors,
                wireless_remote=np.zeros(40, np.uint8),
                reserve=np.zeros(4, np.uint32),
                crc=0,
            )
            w.write(cs, t, store.serialize_cdr(msg, "unitree_hg/msg/LowState"))
            if cc is not None and k >= cmd_delay:
                cmds = [
                    ty["unitree_hg/msg/MotorCmd"](
                        mode=1,
                        q=vals["q_cmd"][k, m],
                        dq=vals["dq_cmd"][k, m],
                        tau=vals["tau"][k, m],
                        kp=vals["kp"][k, m],
                        kd=vals["kd"][k, m],
                        reserve=0,
                    )
                    for m in range(35)
                ]
                cmd = ty["unitree_hg/msg/LowCmd"](
                    mode_pr=0,
                    mode_machine=5,
                    motor_cmd=cmds,
                    reserve=np.zeros(4, np.uint32),
                    crc=0,
                )
                w.write(cc, t, store.serialize_cdr(cmd, "unitree_hg/msg/LowCmd"))
    return folder


def stamp(store: Any, t_ns: int) -> Any:
    ty = store.types
    return ty["std_msgs/msg/Header"](
        stamp=ty["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9),
        frame_id="pelvis",
    )


def write_joint_state_bag(
    store: Any,
    folder: Path,
    names: list[str],
    values: np.ndarray,
    *,
    imu: bool = True,
    empty: bool = False,
) -> Path:
    """A ros2-bag folder with /joint_states (``values`` (N, 3, len(names)); ``empty``: velocity
    and effort left empty) and /imu."""
    ty = store.types
    with Writer(folder, version=8, storage_plugin=StoragePlugin.MCAP) as w:
        cj = w.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=store)
        ci = w.add_connection("/imu", "sensor_msgs/msg/Imu", typestore=store) if imu else None
        for k in range(N):
            t = T0_NS + k * DT_NS
            js = ty["sensor_msgs/msg/JointState"](
                header=stamp(store, t),
                name=names,
                position=values[k, 0],
                velocity=np.zeros(0) if empty else values[k, 1],
                effort=np.zeros(0) if empty else values[k, 2],
            )
            w.write(cj, t, store.serialize_cdr(js, "sensor_msgs/msg/JointState"))
            if ci is not None:
                vec = ty["geometry_msgs/msg/Vector3"]
                m = ty["sensor_msgs/msg/Imu"](
                    header=stamp(store, t),
                    orientation=ty["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.6, w=0.8),
                    orientation_covariance=np.zeros(9),
                    angular_velocity=vec(x=0.1 * k, y=0.2, z=0.3),
                    angular_velocity_covariance=np.zeros(9),
                    linear_acceleration=vec(x=0.0, y=0.5, z=9.81),
                    linear_acceleration_covariance=np.zeros(9),
                )
                w.write(ci, t, store.serialize_cdr(m, "sensor_msgs/msg/Imu"))
    return folder


def test_motor_table_is_the_mjcf_actuator_order() -> None:
    """Each robot's motor slot k is the k-th actuator of its upstream MJCF; the slots of joints
    the project does not move are skipped, and those are 14, 20, 21, 27, 28."""
    for robot, table in MOTOR_JOINTS.items():
        cfg = load_robot_cfg(robot)
        root = ET.parse(resolve_asset_dir(cfg) / cfg.mjcf).getroot()
        motors = [m.get("joint") for m in root.iter("motor")]
        assert len(motors) == len(table) == 29
        expected = tuple(j if j in cfg.joint_names else None for j in motors)
        assert table == expected, robot
        assert tuple(k for k, j in enumerate(table) if j is None) == SKIPPED_MOTORS
        assert sorted(j for j in table if j) == sorted(cfg.joint_names)
        skipped = {motors[k] for k in SKIPPED_MOTORS}
        assert skipped == set(cfg.locked_joints or cfg_removed_joints(cfg)), robot


def cfg_removed_joints(cfg: Any) -> tuple[str, ...]:
    """The R1's MJCF dummies (removed bodies) carry the joints of the skipped slots."""
    return tuple(f"{body}_joint" for body in cfg.removed_bodies)


@pytest.mark.parametrize("robot", ["r1", "g1"])
def test_lowstate_lowcmd_bag(robot: str, typestore: Any, tmp_path: Path) -> None:
    """A /lowstate + /lowcmd bag imports per joint in the project's order: q, dq, tau_est from
    the state, q, dq, tau, kp, kd from the command, the IMU from the state; gains from the
    command, said so; /lowcmd starting late drops the earlier state samples."""
    vals = motor_values(np.random.default_rng(1))
    bag = write_unitree_bag(typestore, tmp_path / "bag", vals, command=True, cmd_delay=3)
    res = read_mcap(bag, header=header(robot))
    log = res.log
    assert res.layout == "unitree_hg" and res.gains_source == "command"
    assert log.header.meta["gains_source"] == "command"
    assert log.header.meta["mcap_layout"] == "unitree_hg"
    assert len(log) == N - 3
    np.testing.assert_allclose(log.t_s, np.arange(N - 3) * DT_NS / 1e9, atol=1e-12)
    slots = JOINT_IDS_MAP
    if robot == "g1":  # the G1's waist: yaw at motor 12, roll at 13, the project's order too
        assert load_robot_cfg("g1").joint_names[12:14] == ("waist_yaw_joint", "waist_roll_joint")
    for attr, key in (
        ("q_rad", "q"),
        ("dq_radps", "dq"),
        ("tau_est_nm", "tau_est"),
        ("q_cmd_rad", "q_cmd"),
        ("dq_cmd_radps", "dq_cmd"),
        ("tau_ff_nm", "tau"),
        ("kp_nm_per_rad", "kp"),
        ("kd_nms_per_rad", "kd"),
    ):
        want = vals[key][3:, slots].astype(np.float64)  # (N - 3, 24), the R1 deploy map
        assert np.array_equal(getattr(log, attr), want), attr
    assert np.allclose(log.imu_acc_mps2[0], [0.1, 0.2, 9.8], atol=1e-6)
    assert np.allclose(log.imu_gyro_radps[:, 0], 0.01 * np.arange(3, N), atol=1e-6)
    assert np.allclose(np.linalg.norm(log.imu_quat_wxyz, axis=1), 1.0, atol=1e-6)


@pytest.mark.parametrize("empty_lowcmd", [False, True])
def test_lowstate_only_gains_from_config(
    empty_lowcmd: bool, typestore: Any, tmp_path: Path
) -> None:
    """A /lowstate-only R1 bag (or one whose /lowcmd channel has no messages) imports with the
    config's gains, and says so; with no command, q_cmd is the measured q (noted)."""
    vals = motor_values(np.random.default_rng(2))
    bag = write_unitree_bag(typestore, tmp_path / "bag", vals, command=empty_lowcmd, cmd_delay=N)
    res = read_mcap(bag, header=header("r1"))
    cfg = load_robot_cfg("r1")
    assert res.gains_source == "robot_config" and "command" not in res.topics
    meta = res.log.header.meta
    assert meta["gains_source"] == "robot_config" and "r1.toml" in meta["gains_detail"]
    assert any("no command topic" in n for n in meta["mcap_notes"])
    assert np.array_equal(res.log.kp_nm_per_rad[0], [j.kp for j in cfg.joints])
    assert np.array_equal(res.log.kd_nms_per_rad[-1], [j.kd for j in cfg.joints])
    assert np.array_equal(res.log.q_rad, vals["q"][:, JOINT_IDS_MAP].astype(np.float64))
    assert np.array_equal(res.log.q_cmd_rad, res.log.q_rad)


def test_joint_state_and_imu_bag(typestore: Any, tmp_path: Path) -> None:
    """A JointState + Imu bag (joints in another order, plus one the robot does not have)
    imports by name into the project's order; the IMU from /imu; gains from the config."""
    cfg = load_robot_cfg("r1")
    rng = np.random.default_rng(3)
    names = [*reversed(cfg.joint_names), "head_yaw_joint"]
    values = rng.uniform(-1.0, 1.0, (N, 3, len(names)))
    bag = write_joint_state_bag(typestore, tmp_path / "bag", names, values)
    res = read_mcap(bag, header=header("r1"))
    log = res.log
    assert res.layout == "joint_state" and res.gains_source == "robot_config"
    assert res.topics == {"state": "/joint_states", "imu": "/imu"}
    cols = [names.index(j) for j in cfg.joint_names]
    for i, attr in enumerate(("q_rad", "dq_radps", "tau_est_nm")):
        assert np.array_equal(getattr(log, attr), values[:, i, cols]), attr
    assert np.array_equal(log.kp_nm_per_rad[0], [j.kp for j in cfg.joints])
    assert np.allclose(log.imu_quat_wxyz, [0.8, 0.0, 0.0, 0.6])
    assert np.allclose(log.imu_gyro_radps[:, 0], 0.1 * np.arange(N))
    np.testing.assert_allclose(log.t_s, np.arange(N) * DT_NS / 1e9, atol=1e-12)


def test_unrelated_topics_are_refused(typestore: Any, tmp_path: Path) -> None:
    """A bag with unrelated topics is refused, listing the topics found and what each layout
    needs; an explicit layout the bag does not fit is refused the same way."""
    with Writer(tmp_path / "bag", version=8, storage_plugin=StoragePlugin.MCAP) as w:
        c = w.add_connection("/chatter", "std_msgs/msg/String", typestore=typestore)
        for k in range(3):
            msg = typestore.types["std_msgs/msg/String"](data=f"hello {k}")
            w.write(c, T0_NS + k, typestore.serialize_cdr(msg, "std_msgs/msg/String"))
    with pytest.raises(LogImportError) as err:
        read_mcap(tmp_path / "bag", header=header("r1"))
    text = str(err.value)
    assert "/chatter" in text and "std_msgs/msg/String" in text
    assert "unitree_hg/msg/LowState" in text and "sensor_msgs/msg/JointState" in text
    assert "/joint_command/kp" in text
    with pytest.raises(LogImportError, match="layout unitree_hg needs"):
        read_mcap(tmp_path / "bag", header=header("r1"), layout="unitree_hg")


def test_joint_state_missing_a_joint_is_named(typestore: Any, tmp_path: Path) -> None:
    """A JointState without one of the robot's joints is refused, naming it."""
    names = [j for j in load_robot_cfg("r1").joint_names if j != "left_knee_joint"]
    values = np.zeros((N, 3, len(names)))
    bag = write_joint_state_bag(typestore, tmp_path / "bag", names, values, imu=False)
    with pytest.raises(LogImportError, match=r"lacks joints \['left_knee_joint'\]"):
        read_mcap(bag, header=header("r1"))


def test_cli_prints_layout_and_gains_source(typestore: Any, tmp_path: Path) -> None:
    """``ambit hw import mcap BAG --robot r1 ...`` prints the layout detected and where the
    gains came from, and writes the log."""
    vals = motor_values(np.random.default_rng(4))
    bag = write_unitree_bag(typestore, tmp_path / "bag", vals, command=False)
    out = tmp_path / "log.parquet"
    args = ["import", "mcap", str(bag), "--robot", "r1", "--command-sha256", SHA]
    res = CliRunner().invoke(app, [*args, "--supported", "--real", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "layout unitree_hg" in res.output and "gains from robot_config" in res.output
    assert read_log(out).header.meta["gains_source"] == "robot_config"
    res = CliRunner().invoke(app, [*args, "--layout", "joint_state", "--out", str(out)])
    assert res.exit_code == 2 and "Topics found" in res.output


def test_undecodable_schema_is_refused(typestore: Any, tmp_path: Path) -> None:
    """A LowState channel whose schema is IDL (not ros2msg) is refused, saying what decodes."""
    vals = motor_values(np.random.default_rng(5))
    bag = write_unitree_bag(typestore, tmp_path / "bag", vals, command=False)
    path = tmp_path / "idl.mcap"  # the same CDR payloads under an IDL schema
    with (bag / "bag.mcap").open("rb") as f, path.open("wb") as out:
        w = McapWriter(out)
        w.start(profile="ros2")
        sid = w.register_schema("unitree_hg/msg/LowState", "ros2idl", b"module unitree_hg {};")
        cid = w.register_channel("/lowstate", "cdr", sid)
        for _, _, m in make_reader(f).iter_messages():
            w.add_message(cid, m.log_time, m.data, m.publish_time)
        w.finish()
    with pytest.raises(LogImportError, match="ros2msg schemas"):
        read_mcap(path, header=header("r1"))


def test_joint_state_without_velocity_and_effort(typestore: Any, tmp_path: Path) -> None:
    """A JointState publisher that leaves velocity and effort empty (as many do) imports: dq by
    finite differences of q, tau_est 0, both noted; no IMU topic is noted too."""
    names = list(load_robot_cfg("r1").joint_names)
    t = np.arange(N) * DT_NS / 1e9
    values = np.zeros((N, 3, len(names)))
    values[:, 0] = np.outer(np.sin(3.0 * t), np.linspace(0.1, 1.0, len(names)))
    bag = write_joint_state_bag(typestore, tmp_path / "bag", names, values, imu=False, empty=True)
    res = read_mcap(bag, header=header("r1"))
    notes = " ".join(res.notes)
    assert "dq is the finite difference" in notes and "tau_est is 0" in notes
    assert "no IMU topic" in notes
    assert np.array_equal(res.log.q_rad, values[:, 0])
    assert np.allclose(res.log.dq_radps, np.gradient(values[:, 0], t, axis=0))
    assert not res.log.tau_est_nm.any()
