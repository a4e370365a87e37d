"""The exceptions aml raises, all rooted at :class:`AmlError`.

``str(error)`` is the message as ``aml run`` prints it (for program errors, with the source
line and a caret under the place); the attributes carry the same facts for programs.
"""

from __future__ import annotations

from typing import NamedTuple


class AmlError(Exception):
    """Base of every error aml raises."""


class SetupError(AmlError):
    """A robot description, world file or trace that cannot be used to build a shell."""


class ShellClosedError(AmlError):
    """A call on a shell after :meth:`aml.Shell.close`."""


class ShellBusyError(AmlError):
    """AML run on a shell from inside a Python function that shell's program is calling."""


class TraceError(AmlError):
    """A file that is not a readable aml trace (not MCAP, damaged, or a newer format)."""


class NoPathError(AmlError):
    """No path clear of the world (:meth:`aml.FreeSpace.plan`): the start or the goal is not
    clear, or none was found within the planning limit."""


class Problem(NamedTuple):
    """One syntax error of a source: where it is and what it says."""

    file: str
    line: int
    column: int
    message: str


class AmlSyntaxError(AmlError):
    """A program that does not parse or compile; nothing of it ran.

    ``line`` and ``column`` (1-based) are those of the first problem; ``problems`` lists all.
    """

    def __init__(self, text: str, *, file: str, line: int, column: int, message: str, problems: list[Problem]) -> None:
        super().__init__(text)
        self.file = file
        self.line = line
        self.column = column
        self.message = message
        self.problems = problems


class StackEntry(NamedTuple):
    """A subroutine an error passed through, and where it was in it."""

    subr: str
    file: str
    line: int
    column: int


class AmlRuntimeError(AmlError):
    """A program that stopped with an uncaught error.

    ``kind`` is the code AML's ``CATCH`` sees (``'TYPE'``, ``'LIMIT'``, ``'COLLISION'``,
    ``'USER'``, ``'ABORT'``, ...); ``file``, ``line`` and ``column`` say where it happened
    (``line`` is 0 when the place is unknown); ``stack`` lists the calls it unwound, innermost
    first.
    """

    def __init__(
        self,
        text: str,
        *,
        kind: str,
        message: str,
        file: str,
        line: int,
        column: int,
        stack: list[StackEntry],
    ) -> None:
        super().__init__(text)
        self.kind = kind
        self.message = message
        self.file = file
        self.line = line
        self.column = column
        self.stack = stack


class ProtectiveStop(AmlRuntimeError):
    """The arm touched something during an unguarded move and stopped (kind ``'COLLISION'``)."""


class LimitError(AmlRuntimeError):
    """A target outside a joint's travel, refused before the arm moved (kind ``'LIMIT'``)."""


__all__ = [
    "AmlError",
    "AmlRuntimeError",
    "AmlSyntaxError",
    "LimitError",
    "NoPathError",
    "Problem",
    "ProtectiveStop",
    "SetupError",
    "ShellBusyError",
    "ShellClosedError",
    "StackEntry",
    "TraceError",
]
