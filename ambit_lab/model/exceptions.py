"""Errors of the robot-model layer. Each message names what is wrong and what would be right."""

from __future__ import annotations


class ModelError(Exception):
    """Base class of every error of :mod:`ambit_lab.model`."""


class UnknownRobotError(ModelError, KeyError):
    """A robot name that has no config in ``robots/``."""

    def __init__(self, name: str, valid: list[str]) -> None:
        self.name = name
        self.valid = valid
        super().__init__(f"unknown robot {name!r}; valid robots: {', '.join(valid)}")

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


class RobotConfigError(ModelError, ValueError):
    """A robot config file that is malformed: the message names the file and the field."""


class AssetsNotFoundError(ModelError, FileNotFoundError):
    """The upstream robot files were found in none of the places the resolver looks."""


class AssetIntegrityError(ModelError):
    """A downloaded or cached upstream file whose sha256 differs from the pinned one."""


class UnknownFrameError(ModelError, KeyError):
    """A frame name the model does not have; the message lists the frames it has."""

    def __init__(self, name: str, valid: list[str]) -> None:
        super().__init__(f"unknown frame {name!r}; the model has: {', '.join(valid)}")

    def __str__(self) -> str:
        return str(self.args[0])
