"""Unitree's ``unitree_hg`` motor layout: which motor slot of LowState / LowCmd drives which joint.

Unitree's humanoids publish ``unitree_hg/msg/LowState`` (``/lowstate``) and take
``unitree_hg/msg/LowCmd`` (``/lowcmd``), each with 35 motor slots; the body uses slots 0..28 in
the G1's 29-DoF order. The R1 runs on that layout: Unitree's R1 deploy config
(unitree_rl_mjlab ``deploy/robots/r1/config/policy/velocity/v0/params/deploy.yaml``,
``joint_ids_map: [0..13, 15..19, 22..26]``, joint order of its ``r1.xml``) maps its 24 joints onto
the 29 slots and leaves 14, 20, 21, 27 and 28 (waist pitch, wrist pitch and yaw) unused. The G1's
slots follow its MJCF's actuator order (unitree_mujoco ``unitree_robots/g1/g1_29dof.xml``); this
project locks the same five joints on the G1 (``robots/g1.toml`` ``locked_joints``), so the same
slots are skipped. Both tables equal the actuator order of the robot's upstream MJCF (tested).

=====  =========================  =========================
motor  R1                         G1
=====  =========================  =========================
0-5    left leg: hip pitch, hip roll, hip yaw, knee, ankle pitch, ankle roll
6-11   right leg, the same order
12     waist_roll_joint           waist_yaw_joint
13     waist_yaw_joint            waist_roll_joint
14     (none: skipped)            waist_pitch_joint (locked: skipped)
15-19  left shoulder pitch, roll, yaw, elbow, wrist roll
20-21  (none: skipped)            left wrist pitch, yaw (locked: skipped)
22-26  right shoulder pitch, roll, yaw, elbow, wrist roll
27-28  (none: skipped)            right wrist pitch, yaw (locked: skipped)
=====  =========================  =========================
"""

from __future__ import annotations

from ambit_lab.hardware.exceptions import LogImportError

#: Motor slots that no movable joint of the 24-joint robots uses.
SKIPPED_MOTORS: tuple[int, ...] = (14, 20, 21, 27, 28)
#: Motor slots in LowState / LowCmd (``motor_state[35]``, ``motor_cmd[35]``).
N_MOTOR_SLOTS = 35

_LEGS = tuple(
    f"{side}_{j}_joint"
    for side in ("left", "right")
    for j in ("hip_pitch", "hip_roll", "hip_yaw", "knee", "ankle_pitch", "ankle_roll")
)


def _arm(side: str) -> tuple[str, ...]:
    return tuple(
        f"{side}_{j}_joint"
        for j in ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_roll")
    )


#: Robot -> joint name of each motor slot 0..28 (``None``: the slot is skipped).
MOTOR_JOINTS: dict[str, tuple[str | None, ...]] = {
    "r1": (
        *_LEGS,
        *("waist_roll_joint", "waist_yaw_joint", None),
        *_arm("left"),
        *(None, None),
        *_arm("right"),
        *(None, None),
    ),
    "g1": (
        *_LEGS,
        *("waist_yaw_joint", "waist_roll_joint", None),
        *_arm("left"),
        *(None, None),
        *_arm("right"),
        *(None, None),
    ),
}


def motor_indices(robot: str, joint_names: tuple[str, ...] | list[str]) -> list[int]:
    """Motor slot of each joint, in the order of ``joint_names``.

    Raises:
        LogImportError: a robot without a unitree_hg table, or a joint it does not map.
    """
    if robot not in MOTOR_JOINTS:
        raise LogImportError(
            f"robot {robot!r} has no unitree_hg motor table; robots with one: "
            f"{', '.join(MOTOR_JOINTS)}"
        )
    slots = {name: k for k, name in enumerate(MOTOR_JOINTS[robot]) if name is not None}
    unmapped = [j for j in joint_names if j not in slots]
    if unmapped:
        raise LogImportError(
            f"robot {robot!r}: joints {unmapped} have no unitree_hg motor slot; mapped joints: "
            f"{sorted(slots)}"
        )
    return [slots[j] for j in joint_names]
