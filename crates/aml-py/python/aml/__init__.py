"""aml: an AML robot programming shell on a simulated IBM RS-1, from Python.

>>> import aml
>>> with aml.Shell() as shell:                 # the RS-1 in its default workcell
...     shell.run_file("scripts/insert.aml")   # DISPLAY output goes to sys.stdout
...     bolt = shell.objects()["bolt"]         # an aml.Frame, inches

See ``help(aml.Shell)`` for the whole API, :class:`FreeSpace` for collision-free paths,
:func:`read_trace` for traces, :func:`plan` for
STRIPS plans, :func:`sweep` for a program over thousands of randomised worlds, and
:mod:`aml.errors` for the exceptions (all rooted at :class:`AmlError`).
"""

from __future__ import annotations

import atexit

from ._aml import CHANNELS, AmlObject, FreeSpace, Shell, __version__, _finish_traces, plan
from .errors import (
    AmlError,
    AmlRuntimeError,
    AmlSyntaxError,
    LimitError,
    NoPathError,
    Problem,
    ProtectiveStop,
    SetupError,
    ShellBusyError,
    ShellClosedError,
    StackEntry,
    TraceError,
)
from .frame import Frame
from .sweep import SweepResult, SweepSummary, sweep
from .trace import Channel, Trace, read_trace

# Traces of shells never closed are finished when Python exits.
atexit.register(_finish_traces)

__all__ = [
    "CHANNELS",
    "AmlError",
    "AmlObject",
    "AmlRuntimeError",
    "AmlSyntaxError",
    "Channel",
    "Frame",
    "FreeSpace",
    "LimitError",
    "NoPathError",
    "Problem",
    "ProtectiveStop",
    "SetupError",
    "Shell",
    "ShellBusyError",
    "ShellClosedError",
    "StackEntry",
    "SweepResult",
    "SweepSummary",
    "Trace",
    "TraceError",
    "__version__",
    "plan",
    "read_trace",
    "sweep",
]
