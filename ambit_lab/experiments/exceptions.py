"""Errors of the experiments layer."""

from __future__ import annotations


class ExperimentError(Exception):
    """Base class of the experiments' errors."""


class MetricInputError(ExperimentError, ValueError):
    """A metric was given input it cannot use; names the argument."""

    def __init__(self, name: str, message: str) -> None:
        super().__init__(f"{name}: {message}")
        self.name = name


class ExperimentInputError(ExperimentError, ValueError):
    """An experiment configuration or its inputs (data, checkpoints) cannot be used."""


class ResumeMismatchError(ExperimentError):
    """An output folder holds a run with another configuration."""
