"""Robot configs: the project's own description of each robot, read from ``robots/<name>.toml``.

A config names the upstream files (with their pinned sha256), the 24 movable joints in the
project's fixed group order, the joints removed or locked, the hand frames, the sole corners,
the home posture and the per-joint limits and gains. Everything here is data; the models built
from it live in :mod:`ambit_lab.model.mujoco_scene` and :mod:`ambit_lab.model.pinocchio_model`.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ambit_lab.model.exceptions import RobotConfigError, UnknownRobotError

#: Joint groups in the project's fixed order, with the number of joints each must have.
GROUP_SIZES: dict[str, int] = {
    "left_leg": 6,
    "right_leg": 6,
    "waist": 2,
    "left_arm": 5,
    "right_arm": 5,
}
SIDES = ("left", "right")

_SHA256 = re.compile(r"^[0-9a-f]{64}$")
_COMMIT = re.compile(r"^[0-9a-f]{40}$")


def config_dir() -> Path:
    """The folder holding the project's robot configs (``robots/`` at the repository root)."""
    return Path(__file__).resolve().parents[2] / "robots"


def robot_names() -> list[str]:
    """Names of every robot that has a config, sorted."""
    return sorted(p.stem for p in config_dir().glob("*.toml"))


@dataclass(frozen=True, kw_only=True)
class SourceCfg:
    """An upstream repository pinned at one commit."""

    repo: str  # "owner/name" on GitHub
    commit: str  # 40 hex digits

    def raw_url(self, upstream_path: str) -> str:
        """URL of one file of the repository at the pinned commit."""
        return f"https://raw.githubusercontent.com/{self.repo}/{self.commit}/{upstream_path}"


@dataclass(frozen=True, kw_only=True)
class AssetFileCfg:
    """One upstream file the project uses, where it lives locally and where it comes from."""

    path: str  # relative to the robot's asset folder, e.g. "meshes/pelvis_link.STL"
    source: str  # key into RobotCfg.sources
    upstream: str  # path inside the upstream repository
    sha256: str


@dataclass(frozen=True, kw_only=True)
class JointCfg:
    """Per-joint data that the upstream files do not settle (limits chosen, gains, home angle)."""

    name: str
    group: str
    tau_max_nm: float  # torque limit [N m]
    v_max_radps: float  # velocity limit [rad/s]
    kp: float  # hardware PD stiffness [N m / rad]
    kd: float  # hardware PD damping [N m s / rad]
    home_rad: float  # home posture angle [rad]
    tau_source: str  # where the torque limit comes from (a citation of ``RobotCfg.citations``)
    gain_source: str  # where kp and kd come from (a citation of ``RobotCfg.citations``)


@dataclass(frozen=True, kw_only=True)
class HandCfg:
    """A hand frame: a parent body of the MJCF and a fixed offset to the palm."""

    side: str
    parent: str  # MJCF body name
    offset_m: tuple[float, float, float]  # palm position in the parent body frame [m]

    @property
    def frame(self) -> str:
        """Name of the hand frame (a MuJoCo site and a pinocchio frame)."""
        return f"{self.side}_hand"


@dataclass(frozen=True, kw_only=True)
class FootCfg:
    """A foot: its body and the four sole corners (bottoms of the contact spheres)."""

    side: str
    body: str  # MJCF body name, e.g. "left_ankle_roll_link"
    sole_corners_m: tuple[tuple[float, float, float], ...]  # (4, 3) in the body frame [m]

    @property
    def corner_frames(self) -> tuple[str, ...]:
        """Names of the four sole-corner frames (MuJoCo sites and pinocchio frames)."""
        return tuple(f"{self.side}_sole_{i}" for i in range(len(self.sole_corners_m)))


@dataclass(frozen=True, kw_only=True)
class RobotCfg:
    """The whole config of one robot."""

    name: str
    description: str
    asset_dir: str  # folder name under an asset root, e.g. "unitree_r1"
    mjcf: str  # MJCF file inside asset_dir
    urdf: str  # URDF file inside asset_dir
    sources: dict[str, SourceCfg]
    assets: tuple[AssetFileCfg, ...]
    joints: tuple[JointCfg, ...]  # the 24 movable joints, in group order
    removed_bodies: tuple[str, ...]  # MJCF bodies deleted with their joints (R1 dummies)
    locked_joints: tuple[str, ...]  # MJCF joints welded at 0
    urdf_only_locked_joints: tuple[str, ...]  # URDF joints the MJCF already welds (R1 head)
    hands: tuple[HandCfg, HandCfg]  # left, right
    feet: tuple[FootCfg, FootCfg]  # left, right
    home_pelvis_height_m: float  # target pelvis height the home leg angles were solved for
    torque_limit_source: str
    velocity_limit_source: str
    pd_gain_source: str
    path: Path

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The 24 movable joint names in the project's order."""
        return tuple(j.name for j in self.joints)

    def group(self, group: str) -> tuple[str, ...]:
        """Joint names of one group ("left_leg", "right_leg", "waist", "left_arm", "right_arm")."""
        if group not in GROUP_SIZES:
            raise KeyError(f"unknown joint group {group!r}; groups: {', '.join(GROUP_SIZES)}")
        return tuple(j.name for j in self.joints if j.group == group)

    @property
    def hand_frames(self) -> tuple[str, str]:
        return (self.hands[0].frame, self.hands[1].frame)

    @property
    def sole_corner_frames(self) -> tuple[str, ...]:
        return self.feet[0].corner_frames + self.feet[1].corner_frames


def _require(table: dict[str, Any], key: str, kind: type | tuple[type, ...], where: str) -> Any:
    if key not in table:
        raise RobotConfigError(f"{where}: missing field {key!r}")
    value = table[key]
    if not isinstance(value, kind):
        raise RobotConfigError(f"{where}.{key}: expected {kind}, got {type(value).__name__}")
    return value


def _finite(value: Any, where: str, *, positive: bool = False) -> float:
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        raise RobotConfigError(f"{where}: expected a finite number, got {value!r}")
    if positive and value <= 0:
        raise RobotConfigError(f"{where}: expected a positive number, got {value!r}")
    return float(value)


def _vec3(value: Any, where: str) -> tuple[float, float, float]:
    if not isinstance(value, list) or len(value) != 3:
        raise RobotConfigError(f"{where}: expected 3 numbers [x, y, z], got {value!r}")
    x, y, z = (_finite(v, f"{where}[{i}]") for i, v in enumerate(value))
    return (x, y, z)


def parse_robot_cfg(data: dict[str, Any], path: Path) -> RobotCfg:
    """Validate a parsed TOML document and build its :class:`RobotCfg`."""
    w = str(path)
    sources = {
        key: SourceCfg(
            repo=_require(s, "repo", str, f"{w}: sources.{key}"),
            commit=_require(s, "commit", str, f"{w}: sources.{key}"),
        )
        for key, s in _require(data, "sources", dict, w).items()
    }
    for key, s in sources.items():
        if not _COMMIT.match(s.commit):
            raise RobotConfigError(f"{w}: sources.{key}.commit: expected 40 hex digits")
    assets = []
    upstream = _require(data, "upstream", dict, w)
    for i, a in enumerate(_require(upstream, "files", list, f"{w}: upstream")):
        where = f"{w}: upstream.files[{i}]"
        asset = AssetFileCfg(
            path=_require(a, "path", str, where),
            source=_require(a, "source", str, where),
            upstream=_require(a, "upstream", str, where),
            sha256=_require(a, "sha256", str, where),
        )
        if asset.source not in sources:
            raise RobotConfigError(
                f"{where}.source: {asset.source!r} is not one of {', '.join(sources)}"
            )
        if not _SHA256.match(asset.sha256):
            raise RobotConfigError(f"{where}.sha256: expected 64 lowercase hex digits")
        assets.append(asset)

    citations = _require(data, "citations", dict, w)

    def cited(p: dict, key: str, where: str) -> str:
        ref = _require(p, key, str, where)
        if ref not in citations:
            raise RobotConfigError(
                f"{where}.{key}: {ref!r} is not a citation; citations: {', '.join(citations)}"
            )
        return str(citations[ref])

    groups = _require(data, "groups", dict, w)
    params = _require(data, "joint", dict, w)
    joints: list[JointCfg] = []
    for group, size in GROUP_SIZES.items():
        names = _require(groups, group, list, f"{w}: groups")
        if len(names) != size:
            raise RobotConfigError(
                f"{w}: groups.{group}: expected {size} joints, got {len(names)} ({names})"
            )
        for name in names:
            p = _require(params, name, dict, f"{w}: joint")
            where = f"{w}: joint.{name}"
            joints.append(
                JointCfg(
                    name=name,
                    group=group,
                    tau_max_nm=_finite(p.get("tau_max_nm"), f"{where}.tau_max_nm", positive=True),
                    v_max_radps=_finite(
                        p.get("v_max_radps"), f"{where}.v_max_radps", positive=True
                    ),
                    kp=_finite(p.get("kp"), f"{where}.kp", positive=True),
                    kd=_finite(p.get("kd"), f"{where}.kd", positive=True),
                    home_rad=_finite(p.get("home_rad"), f"{where}.home_rad"),
                    tau_source=cited(p, "tau_src", where),
                    gain_source=cited(p, "gain_src", where),
                )
            )
    unknown = sorted(set(params) - {j.name for j in joints})
    if unknown:
        raise RobotConfigError(f"{w}: joint: {unknown} are in no group of {list(GROUP_SIZES)}")
    if len({j.name for j in joints}) != len(joints):
        raise RobotConfigError(f"{w}: groups: a joint appears in two groups")

    hands_t = _require(data, "hands", dict, w)
    feet_t = _require(data, "feet", dict, w)
    hands = []
    for side in SIDES:
        h = _require(hands_t, side, dict, f"{w}: hands")
        hands.append(
            HandCfg(
                side=side,
                parent=_require(h, "parent", str, f"{w}: hands.{side}"),
                offset_m=_vec3(h.get("offset_m"), f"{w}: hands.{side}.offset_m"),
            )
        )
    feet = []
    for side in SIDES:
        f = _require(feet_t, side, dict, f"{w}: feet")
        corners = _require(f, "sole_corners_m", list, f"{w}: feet.{side}")
        if len(corners) != 4:
            raise RobotConfigError(f"{w}: feet.{side}.sole_corners_m: expected 4 corners")
        feet.append(
            FootCfg(
                side=side,
                body=_require(f, "body", str, f"{w}: feet.{side}"),
                sole_corners_m=tuple(
                    _vec3(c, f"{w}: feet.{side}.sole_corners_m[{i}]") for i, c in enumerate(corners)
                ),
            )
        )
    limits = _require(data, "sources_of_limits", dict, w)
    return RobotCfg(
        name=_require(data, "name", str, w),
        description=_require(data, "description", str, w),
        asset_dir=_require(data, "asset_dir", str, w),
        mjcf=_require(data, "mjcf", str, w),
        urdf=_require(data, "urdf", str, w),
        sources=sources,
        assets=tuple(assets),
        joints=tuple(joints),
        removed_bodies=tuple(data.get("removed_bodies", [])),
        locked_joints=tuple(data.get("locked_joints", [])),
        urdf_only_locked_joints=tuple(data.get("urdf_only_locked_joints", [])),
        hands=(hands[0], hands[1]),
        feet=(feet[0], feet[1]),
        home_pelvis_height_m=_finite(
            data.get("home_pelvis_height_m"), f"{w}: home_pelvis_height_m", positive=True
        ),
        torque_limit_source=_require(limits, "torque", str, f"{w}: sources_of_limits"),
        velocity_limit_source=_require(limits, "velocity", str, f"{w}: sources_of_limits"),
        pd_gain_source=_require(limits, "pd_gains", str, f"{w}: sources_of_limits"),
        path=path,
    )


def load_robot_cfg(name: str) -> RobotCfg:
    """Load and validate ``robots/<name>.toml``.

    Raises:
        UnknownRobotError: no such config; the message lists the valid names.
        RobotConfigError: the file is malformed; the message names the field.
    """
    path = config_dir() / f"{name}.toml"
    if not path.is_file():
        raise UnknownRobotError(name, robot_names())
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise RobotConfigError(f"{path}: not valid TOML: {err}") from err
    cfg = parse_robot_cfg(data, path)
    if cfg.name != name:
        raise RobotConfigError(f"{path}: name is {cfg.name!r}, expected {name!r} (the file stem)")
    return cfg
