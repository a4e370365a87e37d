"""Reading traces (the MCAP files ``aml run --trace`` and ``Shell(trace=...)`` write)."""

from __future__ import annotations

import os
from typing import Any, Union

import numpy as np
import numpy.typing as npt

from . import _aml

FloatArray = npt.NDArray[np.float64]
Record = dict[str, Any]

# The channels a Trace reads into attributes of the same names.
_READ = ("joints", "sensors", "program", "motion", "monitor", "log")


class Channel:
    """A numeric channel: sample times ``t`` (simulated seconds, shape ``(n,)``), one column
    per name in ``names`` (``values``, shape ``(n, len(names))``), and ``velocity`` for
    ``/joints``. ``channel["JZ"]`` is one column."""

    __slots__ = ("topic", "names", "units", "t", "values", "velocity")

    def __init__(
        self,
        topic: str,
        names: list[str],
        units: list[str],
        t: FloatArray,
        values: FloatArray,
        velocity: FloatArray | None = None,
    ) -> None:
        self.topic = topic
        self.names = names
        self.units = units
        self.t = t
        self.values = values
        self.velocity = velocity

    def __getitem__(self, name: str) -> FloatArray:
        upper = name.upper()
        if upper not in self.names:
            raise KeyError(f"{self.topic} has no column {name!r}; it has {', '.join(self.names)}")
        column: FloatArray = self.values[:, self.names.index(upper)]
        return column

    def __len__(self) -> int:
        return len(self.t)

    def __repr__(self) -> str:
        return f"<aml.trace.Channel {self.topic}: {len(self.t)} samples of {', '.join(self.names)}>"


class Trace:
    """A trace read into memory.

    Numeric channels: ``joints`` (``/joints``, AML units: in, deg; with ``velocity``) and
    ``sensors`` (``/sensors``, ozf and in). Events, as lists of dicts with ``t`` in simulated
    seconds: ``program`` (statement starts and ends, calls and returns), ``motion`` (move
    starts, ends and refusals), ``monitor`` (trips) and ``log`` (DISPLAY lines, errors).
    ``trace["/joints"]`` and the other topic names work too. ``cut_short`` is ``None`` for a
    finished file, else why it stops early (a killed run): what comes before is all there.
    """

    def __init__(self, path: str, data: dict[str, Any]) -> None:
        self.path = path
        self.metadata: dict[str, str] = data["metadata"]
        self.attachments: dict[str, bytes] = data["attachments"]
        self.cut_short: str | None = data["cut_short"]
        self.counts: dict[str, int] = data["counts"]
        self.joint_names: list[str] = data["joint_names"]
        self.sensor_names: list[str] = data["sensor_names"]
        self.end_time: float = data["end_ns"] * 1e-9
        joints = len(self.joint_names)
        sensors = len(self.sensor_names)
        self.joints = Channel(
            "/joints",
            self.joint_names,
            data["joint_units"],
            np.frombuffer(data["joints_t"], dtype="<u8") * 1e-9,
            np.frombuffer(data["joints_position"], dtype="<f8").reshape(-1, joints),
            np.frombuffer(data["joints_velocity"], dtype="<f8").reshape(-1, joints),
        )
        self.sensors = Channel(
            "/sensors",
            self.sensor_names,
            data["sensor_units"],
            np.frombuffer(data["sensors_t"], dtype="<u8") * 1e-9,
            np.frombuffer(data["sensors_values"], dtype="<f8").reshape(-1, sensors),
        )
        self.program: list[Record] = data["program"]
        self.motion: list[Record] = data["motion"]
        self.monitor: list[Record] = data["monitor"]
        self.log: list[Record] = data["log"]

    @property
    def sources(self) -> dict[str, str]:
        """The program sources the trace carries, by name."""
        prefix = "program/"
        return {
            name[len(prefix) :]: text.decode("utf-8", "replace")
            for name, text in self.attachments.items()
            if name.startswith(prefix)
        }

    @property
    def encoding(self) -> str:
        """How the trace's messages are encoded: ``"protobuf"`` or ``"json"``."""
        return self.metadata.get("message_encoding", "json")

    @property
    def seed(self) -> int:
        """The sensor-noise seed of the run."""
        return int(self.metadata.get("seed", "0"))

    def joint(self, name: str) -> FloatArray:
        """One joint's positions over time (in or deg)."""
        return self.joints[name]

    def sensor(self, name: str) -> FloatArray:
        """One sensor's readings over time (ozf for forces, in for the LED beam)."""
        return self.sensors[name]

    def __getitem__(self, topic: str) -> Union[Channel, list[Record]]:
        # The channels come from the recorder's own table; those read into attributes are
        # reachable by topic too (``/joints`` is ``self.joints``).
        by_topic: dict[str, Union[Channel, list[Record]]] = {
            topic: getattr(self, topic[1:]) for topic, _schema in _aml.CHANNELS if topic[1:] in _READ
        }
        if topic not in by_topic:
            raise KeyError(f"no channel {topic!r}; the readable ones are {', '.join(by_topic)}")
        return by_topic[topic]

    def __repr__(self) -> str:
        state = f", cut short: {self.cut_short}" if self.cut_short else ""
        return f"<aml.Trace {self.path!r}: {self.end_time:.3f} s, {len(self.joints)} ticks{state}>"


def read_trace(path: Union[str, os.PathLike[str]]) -> Trace:
    """Reads a trace file.

    Raises ``FileNotFoundError`` for a missing file and :class:`aml.TraceError` for one that
    is not a readable aml trace. A file cut off mid-write (a killed run) is read up to where
    it stops, with :attr:`Trace.cut_short` saying so.
    """
    name = os.fspath(path)
    return Trace(name, _aml.read_trace_data(name))


__all__ = ["Channel", "Record", "Trace", "read_trace"]
