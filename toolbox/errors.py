"""Exceptions raised by the toolbox.

Every user mistake raises :class:`ToolboxInputError`, a :class:`ValueError`
subclass whose message names the offending field and the violated condition.
The CLI turns it into one line on stderr and exit code 2.  A run that fails
(:class:`RunError`, e.g. :class:`SimulationError`) is one line and exit code 1.
"""

from __future__ import annotations


class ToolboxInputError(ValueError):
    """Invalid user input: the message names the field and the violated condition."""

    def __init__(self, field: str, problem: str):
        self.field = field
        self.problem = problem
        super().__init__(f"{field}: {problem}")


class RunError(RuntimeError):
    """A run failed for a reason the input did not show: the message says what to change."""


class SimulationError(RunError):
    """The integrator reported failure; no partial result is returned quietly."""
