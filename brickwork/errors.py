"""One small exception family.

``DesignError``  - the input is wrong; the CLI exits with code 2 and writes nothing.
``GeometryError`` - a unit could not be built or failed its own checks; exit code 3.
``OutputError``  - the output folder cannot be read or written; exit code 2.
``CheckError``   - a built folder failed ``brickwork check`` (build with verify); exit code 1.
``LimitError``   - a build would take, or took, longer than allowed; exit code 2.
"""

from __future__ import annotations


class BrickworkError(Exception):
    """Base class of every error brickwork raises on purpose."""

    exit_code = 1


class DesignError(BrickworkError, ValueError):
    """A design key has a value brickwork cannot accept.

    Parameters
    ----------
    key : str
        Dotted name of the offending key, e.g. ``"grid.rows"`` or ``"form.bottom"``.
    message : str
        What is wrong and what would be accepted.
    """

    exit_code = 2

    def __init__(self, key: str, message: str):
        self.key = key
        self.message = message
        super().__init__(f"{key}: {message}" if key else message)

    def __reduce__(self):  # picklable, so worker processes can report it
        return (type(self), (self.key, self.message))


class GeometryError(BrickworkError, RuntimeError):
    """A unit failed to build or failed a check; names the unit."""

    exit_code = 3

    def __init__(self, unit_id: str | None, message: str):
        self.unit_id = unit_id
        self.message = message
        super().__init__(f"unit {unit_id}: {message}" if unit_id else message)

    def __reduce__(self):  # picklable, so worker processes can report it
        return (type(self), (self.unit_id, self.message))


class OutputError(BrickworkError, OSError):
    """The output folder cannot be read or written."""

    exit_code = 2


class CheckError(BrickworkError):
    """The units were built but the folder failed its check; nothing was swapped into place."""

    exit_code = 1


class LimitError(DesignError):
    """A build exceeds a limit (time); raise it with the flag the message names."""
