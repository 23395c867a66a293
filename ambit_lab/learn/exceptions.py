"""Errors raised by the learning layer. Each message names what is wrong and why."""

from __future__ import annotations


class LearnError(Exception):
    """Base class of every error of :mod:`ambit_lab.learn`."""


class TrainingDataError(LearnError, ValueError):
    """An oracle dataset that cannot become training data (no solvable episode, a shard that
    does not match the manifest, a robot other than the one asked for)."""


class CheckpointError(LearnError):
    """A checkpoint file that is unreadable or not a checkpoint of this project."""


class CheckpointMismatchError(CheckpointError, ValueError):
    """A checkpoint for another robot, other dimensions or another model than asked for.

    Attributes:
        field: the differing field, e.g. ``"robot"`` or ``"dims.condition"``.
        expected: the value asked for.
        found: the checkpoint's value.
    """

    def __init__(self, field: str, expected: object, found: object) -> None:
        self.field = field
        self.expected = expected
        self.found = found
        super().__init__(
            f"checkpoint field {field!r} is {found!r}, expected {expected!r}: "
            "this checkpoint was trained for something else"
        )
