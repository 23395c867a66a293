"""Robot models: configs, upstream assets, the MuJoCo scene and the pinocchio model of a robot."""

from ambit_lab.model.assets import fetch_assets, resolve_asset_dir, verify_assets
from ambit_lab.model.config import GROUP_SIZES, RobotCfg, load_robot_cfg, robot_names
from ambit_lab.model.exceptions import (
    AssetIntegrityError,
    AssetsNotFoundError,
    ModelError,
    RobotConfigError,
    UnknownFrameError,
    UnknownRobotError,
)
from ambit_lab.model.indexing import IndexMap
from ambit_lab.model.mujoco_scene import TIMESTEP_S, SceneOptions
from ambit_lab.model.robot import Robot, load_robot, shared_robot

__all__ = [
    "GROUP_SIZES",
    "TIMESTEP_S",
    "AssetIntegrityError",
    "AssetsNotFoundError",
    "IndexMap",
    "ModelError",
    "Robot",
    "RobotCfg",
    "RobotConfigError",
    "SceneOptions",
    "UnknownFrameError",
    "UnknownRobotError",
    "fetch_assets",
    "load_robot",
    "load_robot_cfg",
    "resolve_asset_dir",
    "robot_names",
    "shared_robot",
    "verify_assets",
]
