"""Errors arcpath raises on purpose, each with the exit code the CLI uses."""

from __future__ import annotations

__all__ = [
    "EXIT_BUG",
    "EXIT_INPUT",
    "EXIT_NO_PATH",
    "EXIT_OK",
    "EXIT_RUN_NOT_CLEAN",
    "ArcpathError",
    "InputFileError",
    "NoPathError",
    "PathCheckError",
    "RouteError",
    "SceneError",
    "UnsupportedError",
]

EXIT_OK = 0
EXIT_BUG = 1
EXIT_INPUT = 2
EXIT_NO_PATH = 3
EXIT_RUN_NOT_CLEAN = 4


class ArcpathError(Exception):
    """Base class: ``str(err)`` is the one-line message shown to users."""

    exit_code: int = EXIT_BUG


class InputFileError(ArcpathError):
    """An input file (or a value from one) is unusable: base of the errors that
    name the file and the field.

    ``source`` names the file, ``field`` the offending field (``""`` for the
    file as a whole) and ``detail`` what is wrong; the message is
    ``"source: field: detail"``.
    """

    exit_code = EXIT_INPUT

    def __init__(self, source: str, field: str, message: str) -> None:
        self.source = source
        self.field = field
        self.detail = message
        where = f"{source}: {field}" if field else source
        super().__init__(f"{where}: {message}")


class SceneError(InputFileError):
    """A scene file or scene value is unusable.

    The message names the file, the field and the offending value, e.g.
    ``scenes/x.toml: obstacles[3].circle.radius: must be > 0, got -5``.
    """


class RouteError(ArcpathError):
    """A route point is unknown, malformed, outside the floor or too close to an obstacle."""

    exit_code = EXIT_INPUT


class UnsupportedError(ArcpathError):
    """A valid request the planner does not support yet."""

    exit_code = EXIT_INPUT


class NoPathError(ArcpathError):
    """No collision-free path exists between the requested points."""

    exit_code = EXIT_NO_PATH

    def __init__(self, message: str = "no collision-free path") -> None:
        super().__init__(message)


class PathCheckError(ArcpathError):
    """The planner produced a path the independent checker rejects: a bug."""

    exit_code = EXIT_BUG
