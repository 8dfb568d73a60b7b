"""Exception types of vibrocapsule.

Every error a user can cause derives from :class:`VibrocapsuleError`, so the
command line catches one type and prints one line.
"""

from __future__ import annotations


class VibrocapsuleError(Exception):
    """Base class of all errors raised deliberately by vibrocapsule."""


class ParameterError(VibrocapsuleError, ValueError):
    """An invalid physical or excitation parameter (names field, value and range)."""


class DataFileError(VibrocapsuleError, ValueError):
    """A malformed input file: the message names the path and what is wrong."""


class SimulationError(VibrocapsuleError, RuntimeError):
    """A simulation that could not be carried out (raised only on request)."""
