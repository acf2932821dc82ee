"""Exceptions raised by the simulators, the record format and the cache.

Each subclasses the builtin that best describes it so callers can catch
``ValueError`` or ``RuntimeError`` without importing gelcrawl.
"""


class SettingsError(ValueError):
    """A plant setting is unknown, of the wrong type or out of range."""


class ScheduleError(ValueError):
    """A temperature schedule is malformed (lengths, order, NaN, ...)."""


class InputFileError(ValueError):
    """An input file (JSON written by the workflow or a user) is missing, unreadable or malformed."""


class RecordError(ValueError):
    """A simulation record is missing, incomplete or not in the expected format."""


class ConvergenceError(RuntimeError):
    """A solver failed to converge; the message carries the values involved."""
