"""Errors raised by the oracle layer."""

from __future__ import annotations


class OracleError(Exception):
    """Base class of every error of :mod:`ambit_lab.oracle`."""


class OracleInputError(OracleError, ValueError):
    """Arrays with the wrong shape or non-finite entries, or too few points for a statistic.

    Attributes:
        field: the offending argument, e.g. ``"T_world_pelvis"``.
        reason: what is wrong with it.
    """

    def __init__(self, field: str, reason: str) -> None:
        self.field = field
        self.reason = reason
        super().__init__(f"{field}: {reason}" if field else reason)
