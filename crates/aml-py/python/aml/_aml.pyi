"""The native module of aml (pyo3). Use it through the ``aml`` package."""

import os
import types
from collections.abc import Callable, Sequence
from typing import Any, Literal, Protocol, final, overload

from .frame import Frame

__version__: str
__all__ = [
    "AmlObject",
    "CHANNELS",
    "Shell",
    "__version__",
    "_finish_traces",
    "_interrupt_runs",
    "_jitter_offset",
    "_run_sweep_case",
    "plan",
    "read_trace_data",
]

class _Writer(Protocol):
    def write(self, text: str, /) -> Any: ...

# What AML values look like in Python: numbers, strings, nested tuples for aggregates, and
# AmlObject for subroutines and monitors.
_Value = Any
_Path = str | os.PathLike[str]

@final
class AmlObject:
    """An AML value Python has no type for (a subroutine, a monitor)."""

    @property
    def kind(self) -> str: ...

@final
class Shell:
    """An AML shell on a simulated robot and workcell."""

    def __new__(
        cls,
        robot: _Path | None = None,
        world: _Path | None = None,
        seed: int = 0,
        trace: _Path | None = None,
        output: _Writer | None = None,
        live: str | None = None,
        pace: float | None = None,
        trace_encoding: Literal["protobuf", "json"] = "protobuf",
        tf_rate: float = 100.0,
    ) -> Shell: ...
    def run(self, source: str, *, name: str | None = None, timeout: float | None = None) -> None: ...
    def run_file(self, path: _Path, *, timeout: float | None = None) -> None: ...
    def eval(self, expr: str, *, timeout: float | None = None) -> _Value: ...
    def call(self, subr: str | AmlObject, *args: _Value, timeout: float | None = None) -> _Value: ...
    def define(self, name: str, function: Callable[..., _Value]) -> None: ...
    def __getitem__(self, name: str, /) -> _Value: ...
    def __setitem__(self, name: str, value: _Value, /) -> None: ...
    def qposition(self) -> tuple[float, ...]: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def sensor_names(self) -> list[str]: ...
    def sensors(self) -> dict[str, float]: ...
    def frame(self) -> Frame: ...
    @overload
    def teach(self, name: str, *, joints: Literal[False] = ...) -> Frame: ...
    @overload
    def teach(self, name: str, *, joints: Literal[True]) -> tuple[float, ...]: ...
    def jog(self, target: str, step: float = 1.0, *, speed: float = 0.5) -> None: ...
    def objects(self) -> dict[str, Frame]: ...
    @property
    def held(self) -> str | None: ...
    @property
    def time(self) -> float: ...
    @property
    def trace(self) -> str | None: ...
    @property
    def live(self) -> str | None: ...
    @property
    def closed(self) -> bool: ...
    def step(self, seconds: float) -> None: ...
    def reset(self) -> None: ...
    def close(self) -> None: ...
    def __enter__(self) -> Shell: ...
    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: types.TracebackType | None,
    ) -> None: ...

CHANNELS: tuple[tuple[str, str], ...]
"""A trace's channels as (topic, schema name), in the order a trace registers them."""

def read_trace_data(path: _Path) -> dict[str, Any]: ...

_Fact = str | tuple[str, ...] | list[str]
_Operator = tuple[str, Sequence[str], Sequence[_Fact], Sequence[_Fact], Sequence[_Fact]]

def plan(
    domain: str | Sequence[_Operator],
    problem: str | tuple[Sequence[_Fact], Sequence[_Fact]],
    search: str | None = None,
    time_limit: float | None = None,
) -> list[tuple[str, ...]]:
    """A STRIPS plan (steps such as ``('UNSTACK', 'C', 'A')``), as AML's ``PLAN`` makes it."""

def _finish_traces() -> None: ...
def _run_sweep_case(spec: dict[str, Any]) -> dict[str, Any]: ...
def _jitter_offset(key: str, n: int, radius: float) -> tuple[float, float]: ...
def _interrupt_runs(clear: bool = False) -> None: ...
