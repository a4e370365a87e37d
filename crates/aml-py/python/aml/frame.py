"""Frames: a position (inches) and a rotation, as AML's ``<<x, y, z>, <row1, row2, row3>>``."""

from __future__ import annotations

import math
from typing import Any, Union

import numpy as np
import numpy.typing as npt

Vector = tuple[float, float, float]
Rotation = tuple[Vector, Vector, Vector]
# What AML's frame aggregate looks like in Python: ((x, y, z), ((r11, r12, r13), ...)).
FrameValue = tuple[Vector, Rotation]

_IDENTITY: Rotation = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def _vector(values: Any, what: str) -> Vector:
    try:
        items = [float(v) for v in values]
    except (TypeError, ValueError) as error:
        raise TypeError(f"{what} must be three numbers, found {values!r}") from error
    if len(items) != 3:
        raise ValueError(f"{what} must be three numbers, found {len(items)}")
    if not all(math.isfinite(v) for v in items):
        raise ValueError(f"{what} must be finite, found {values!r}")
    return (items[0], items[1], items[2])


class Frame:
    """A frame in the workcell: where its origin is (inches) and how it is turned.

    ``rotation`` is the rotation matrix by rows; its columns are the frame's axes in world
    coordinates. ``numpy.asarray(frame)`` (or ``frame.matrix``) is the 4 x 4 homogeneous
    transform; ``a @ b`` composes frames like AML's ``DOT(a, b)``. A frame can be passed to
    any AML function, where it is the frame aggregate.
    """

    __slots__ = ("position", "rotation")

    position: Vector
    rotation: Rotation

    def __init__(self, position: npt.ArrayLike = (0.0, 0.0, 0.0), rotation: npt.ArrayLike = _IDENTITY) -> None:
        self.position = _vector(position, "a frame's position")
        rows = np.asarray(rotation, dtype=float)
        if rows.shape != (3, 3):
            raise ValueError(f"a frame's rotation must be 3 x 3, found shape {rows.shape}")
        if not np.all(np.isfinite(rows)):
            raise ValueError("a frame's rotation must be finite")
        self.rotation = (_vector(rows[0], "row 1"), _vector(rows[1], "row 2"), _vector(rows[2], "row 3"))

    @classmethod
    def from_matrix(cls, matrix: npt.ArrayLike) -> Frame:
        """The frame of a 4 x 4 homogeneous transform (its last row is ignored)."""
        m = np.asarray(matrix, dtype=float)
        if m.shape != (4, 4):
            raise ValueError(f"a homogeneous transform is 4 x 4, found shape {m.shape}")
        return cls(m[:3, 3], m[:3, :3])

    @classmethod
    def from_value(cls, value: Any) -> Frame:
        """The frame of an AML frame aggregate as ``Shell.eval`` returns it."""
        if isinstance(value, Frame):
            return value
        try:
            position, rotation = value
        except (TypeError, ValueError) as error:
            raise ValueError(f"an AML frame is <position, rotation>, found {value!r}") from error
        return cls(position, rotation)

    @property
    def matrix(self) -> npt.NDArray[np.float64]:
        """The 4 x 4 homogeneous transform."""
        m = np.eye(4)
        m[:3, :3] = self.rotation
        m[:3, 3] = self.position
        return m

    def __array__(self, dtype: Any = None, copy: Any = None) -> npt.NDArray[Any]:
        m = self.matrix
        return m if dtype is None else m.astype(dtype)

    def __aml__(self) -> FrameValue:
        """The AML value of this frame."""
        return (self.position, self.rotation)

    def __matmul__(self, other: Frame) -> Frame:
        if not isinstance(other, Frame):
            return NotImplemented
        return Frame.from_matrix(self.matrix @ other.matrix)

    def inverse(self) -> Frame:
        """The frame that undoes this one (AML's ``INVERSE``)."""
        r = np.asarray(self.rotation).T
        return Frame(-(r @ np.asarray(self.position)), r)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Frame):
            return NotImplemented
        return self.position == other.position and self.rotation == other.rotation

    def __hash__(self) -> int:
        return hash((self.position, self.rotation))

    def isclose(self, other: Frame, *, tol: float = 1e-6) -> bool:
        """Whether two frames agree to ``tol`` in every number."""
        return bool(np.allclose(self.matrix, other.matrix, atol=tol, rtol=0.0))

    def __repr__(self) -> str:
        def fmt(v: Vector) -> str:
            return "(" + ", ".join(f"{x:.6g}" for x in v) + ")"

        rows = ", ".join(fmt(r) for r in self.rotation)
        return f"Frame(position={fmt(self.position)}, rotation=({rows}))"


FrameLike = Union[Frame, FrameValue]

__all__ = ["Frame", "FrameLike", "FrameValue", "Rotation", "Vector"]
