"""Errors of the hardware layer. Each message names what is wrong and what would be right."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any


class HardwareError(Exception):
    """Base class of every error of :mod:`ambit_lab.hardware`."""


class CommandFileError(HardwareError, ValueError):
    """A command file that is malformed (missing field, wrong shape, non-finite value)."""


class SealError(HardwareError):
    """A command file whose seal does not match its content (edited after sealing)."""


class GateRefusedError(HardwareError):
    """A command file that failed the pre-execution gate; ``failures`` lists every reason."""

    def __init__(self, message: str, failures: Sequence[Any]) -> None:  # GateFailure items
        super().__init__(message)
        self.failures = list(failures)


class LogSchemaError(HardwareError, ValueError):
    """An encoder log that does not follow the schema of :mod:`ambit_lab.hardware.log_schema`."""


class LogImportError(HardwareError, ValueError):
    """A CSV or MCAP file that cannot be turned into an encoder log (the message says why)."""
