"""The project's one exception family.

Every error a user can cause (a bad vehicle file, a malformed scenario card, an assembly error, an input
the firmware cannot serve) is a subclass of :class:`ProjectError`, so a command-line tool catches one class
at the top and prints the message, and an FMU turns it into an error status with a log message.
"""


class ProjectError(Exception):
    """Base class of every error this project raises on purpose."""


class InputError(ProjectError, ValueError):
    """A value, file or field given by the user is unusable; the message names it."""
