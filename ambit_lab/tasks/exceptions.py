"""Errors raised by the task layer. Each message names the field that is wrong and what is right."""

from __future__ import annotations


class TaskError(Exception):
    """Base class of every error of :mod:`ambit_lab.tasks`."""


class TaskValidationError(TaskError, ValueError):
    """A task or hand trajectory whose data is invalid.

    Attributes:
        field: dotted path of the offending field, e.g. ``"left.waypoints[2].quat_wxyz"``.
        reason: what is wrong with it.
    """

    def __init__(self, field: str, reason: str) -> None:
        self.field = field
        self.reason = reason
        super().__init__(f"{field}: {reason}" if field else reason)

    def prefixed(self, prefix: str) -> TaskValidationError:
        """The same error with ``prefix.`` put in front of the field path."""
        return TaskValidationError(f"{prefix}.{self.field}" if self.field else prefix, self.reason)


class UnknownFamilyError(TaskValidationError):
    """A family name that is not one of the five; the message lists the valid ones."""

    def __init__(self, name: object, valid: tuple[str, ...], field: str = "family") -> None:
        super().__init__(field, f"unknown family {name!r}; valid families: {', '.join(valid)}")


class TaskFileError(TaskError, ValueError):
    """A task file that cannot be loaded: the message names the file and the field path."""

    def __init__(self, path: str, field: str, reason: str) -> None:
        self.path = path
        self.field = field
        self.reason = reason
        where = f"{field}: " if field else ""
        super().__init__(f"{path}: {where}{reason}")


class ShardIntegrityError(TaskError):
    """A stored shard whose files are missing, unreadable, or whose content hash does not match."""
