"""Project exceptions. Errors a user can cause carry one line: which file, which field, what
was expected."""

from __future__ import annotations

from pathlib import Path


class CardiocalError(Exception):
    """Base class of every error cardiocal raises on purpose."""


class InputError(CardiocalError):
    """Bad input data or configuration.

    The message is a single line ``<file>: <field>: <what is wrong>`` so that a user sees at once
    which file and which field to fix.
    """

    def __init__(self, path: str | Path | None, field: str | None, problem: str):
        self.path = None if path is None else Path(path)
        self.field = field
        self.problem = " ".join(str(problem).split())
        parts = [str(p) for p in (self.path, field) if p is not None]
        super().__init__(": ".join(parts + [self.problem]))

    def __reduce__(self):
        """Rebuilt from its three parts, so that it crosses a process pool (a worker's bad input
        reaches the user as its one line, not as a broken pool)."""
        return type(self), (self.path, self.field, self.problem)


class ConvergenceError(CardiocalError):
    """A solver did not converge; the message names the step and the cause, and ``element`` the
    element whose inversion stopped an FE solve, where one did."""

    def __init__(self, message: str, element: int | None = None):
        super().__init__(message)
        self.element = element
