"""Errors raised by the codec layer. Each message names the argument that is wrong and why."""

from __future__ import annotations


class CodecError(Exception):
    """Base class of every error of :mod:`ambit_lab.codec`."""


class CodecInputError(CodecError, ValueError):
    """Arrays with the wrong shape, non-finite entries, or a window too short to encode.

    Attributes:
        field: the offending argument, e.g. ``"z_dev"`` or ``"t0_s"``.
        reason: what is wrong with it.
    """

    def __init__(self, field: str, reason: str) -> None:
        self.field = field
        self.reason = reason
        super().__init__(f"{field}: {reason}" if field else reason)
