"""Errors raised by the planner layer. Each message names the field that is wrong and why."""

from __future__ import annotations


class PlannerError(Exception):
    """Base class of every error of :mod:`ambit_lab.planner`."""


class ConstraintError(PlannerError, ValueError):
    """A constraint whose data is invalid or cannot be read.

    Attributes:
        field: the offending field, e.g. ``"size_m"`` or ``"constraints[2].lo_rad"``.
        reason: what is wrong with it.
    """

    def __init__(self, field: str, reason: str) -> None:
        self.field = field
        self.reason = reason
        super().__init__(f"{field}: {reason}" if field else reason)

    def prefixed(self, prefix: str) -> ConstraintError:
        """The same error with ``prefix.`` put in front of the field path."""
        err = type(self).__new__(type(self))
        err.__dict__.update(self.__dict__)
        err.field = f"{prefix}.{self.field}" if self.field else prefix
        err.args = (f"{err.field}: {self.reason}",)
        return err


class UnknownConstraintError(ConstraintError):
    """A ``"type"`` that names no constraint; the message lists the valid ones."""

    def __init__(self, name: object, valid: tuple[str, ...], field: str = "type") -> None:
        self.name = name
        self.valid = valid
        super().__init__(
            field, f"unknown constraint type {name!r}; valid types: {', '.join(valid)}"
        )
