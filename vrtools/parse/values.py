"""Decoded .vrscene value types: small immutable colours, vectors and transforms with NumPy views,
references, keyframed values and quoted strings that remember their quote style.

Typed lists decode to NumPy arrays (int32, float32, (n, 3) float32); a generic ``List(...)`` is a
Python list of values.

Animated values: :class:`Interpolated` keeps the keys; ``first_key``, ``key_at``, ``keyframes``,
``key_values`` and ``key_times`` read any parameter value the same way whether or not it is
animated, so that no feature writes its own ``isinstance(value, Interpolated)`` branch.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterable, Iterator, Sequence

import numpy as np


_F32_MAX = float(np.finfo(np.float32).max)


def _in_float32(values: Sequence[Any]) -> bool:
    """Whether every value is a Python number that float32 holds without overflow (so NumPy's
    overflow state need not be set: entering ``np.errstate`` costs more than the conversion)."""
    for v in values:
        t = type(v)
        if t is not float and t is not int or not -_F32_MAX <= v <= _F32_MAX:
            return False
    return True


def _floats(values: Sequence[float], n: int, what: str, dtype: Any = np.float32) -> np.ndarray:
    if dtype is np.float32 and type(values) in (tuple, list) and _in_float32(values):
        arr = np.array(values, dtype=np.float32).reshape(-1)
    else:
        with np.errstate(over="ignore"):  # 1e999 in a file is inf, as V-Ray reads it (lint flags it)
            arr = np.array(values, dtype=dtype).reshape(-1)
    if arr.shape != (n,):
        raise ValueError(f"{what} takes {n} numbers, got {arr.size}")
    arr.setflags(write=False)
    return arr


class _Tuple:
    """Base of fixed-size float32 tuples: equality, hashing, indexing and an ``array`` view."""

    __slots__ = ("array",)
    _size = 3
    _fields: tuple[str, ...] = ()

    def __init__(self, *values: float) -> None:
        if len(values) == 1 and not isinstance(values[0], (int, float)):
            values = tuple(values[0])
        object.__setattr__(self, "array", _floats(values, self._size, type(self).__name__))

    def __setattr__(self, key: str, value: object) -> None:
        raise AttributeError(f"{type(self).__name__} is immutable")

    def __iter__(self) -> Iterator[float]:
        return iter(self.array.tolist())

    def __len__(self) -> int:
        return self._size

    def __getitem__(self, i: int) -> float:
        return float(self.array[i])

    def __getattr__(self, name: str) -> float:
        try:
            return float(self.array[type(self)._fields.index(name)])
        except ValueError:
            raise AttributeError(name) from None

    def __eq__(self, other: object) -> bool:
        return type(other) is type(self) and bool(np.array_equal(self.array, other.array))  # type: ignore[attr-defined]

    def __hash__(self) -> int:
        return hash((type(self).__name__, self.array.tobytes()))

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(repr(v) for v in self)})"


class Color(_Tuple):
    """``Color(r, g, b)``."""

    __slots__ = ()
    _fields = ("r", "g", "b")


class AColor(_Tuple):
    """``AColor(r, g, b, a)``: alpha last, as files write it."""

    __slots__ = ()
    _size = 4
    _fields = ("r", "g", "b", "a")


class Vector(_Tuple):
    """``Vector(x, y, z)``."""

    __slots__ = ()
    _fields = ("x", "y", "z")


class Matrix:
    """A 3x3 matrix; ``array[:, i]`` is the i-th ``Vector`` written in the file (a column)."""

    __slots__ = ("array",)

    def __init__(self, value: Any) -> None:
        if isinstance(value, Matrix):
            arr = value.array
        elif isinstance(value, (list, tuple)) and len(value) == 3 and all(isinstance(v, Vector) for v in value):
            arr = np.stack([v.array for v in value], axis=1)
        else:
            arr = np.asarray(value, dtype=np.float32)
        arr = np.array(arr, dtype=np.float32).reshape(3, 3)
        arr.setflags(write=False)
        object.__setattr__(self, "array", arr)

    @classmethod
    def identity(cls) -> "Matrix":
        return cls(np.eye(3))

    @property
    def columns(self) -> tuple[Vector, Vector, Vector]:
        return tuple(Vector(self.array[:, i]) for i in range(3))  # type: ignore[return-value]

    def __setattr__(self, key: str, value: object) -> None:
        raise AttributeError("Matrix is immutable")

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Matrix) and bool(np.array_equal(self.array, other.array))

    def __hash__(self) -> int:
        return hash(("Matrix", self.array.tobytes()))

    def __repr__(self) -> str:
        return f"Matrix({', '.join(repr(c) for c in self.columns)})"


class Transform:
    """``Transform(Matrix(...), Vector(offset))``: float32 3x3 matrix, float64 offset (as TransformHex)."""

    __slots__ = ("matrix", "offset")

    def __init__(self, matrix: Any = None, offset: Any = (0.0, 0.0, 0.0)) -> None:
        m = Matrix.identity() if matrix is None else Matrix(matrix)
        off = np.array(offset.array if isinstance(offset, Vector) else offset, dtype=np.float64).reshape(3)
        off.setflags(write=False)
        object.__setattr__(self, "matrix", m)
        object.__setattr__(self, "offset", off)

    @classmethod
    def from_4x4(cls, m: Any) -> "Transform":
        """From a 4x4 column-vector matrix (last column = translation)."""
        a = np.asarray(m, dtype=np.float64)
        return cls(a[:3, :3], a[:3, 3])

    def to_4x4(self) -> np.ndarray:
        """The 4x4 float64 matrix mapping column vectors: ``p_world = M @ [p, 1]``."""
        out = np.eye(4)
        out[:3, :3] = self.matrix.array
        out[:3, 3] = self.offset
        return out

    def __setattr__(self, key: str, value: object) -> None:
        raise AttributeError("Transform is immutable")

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, Transform) and self.matrix == other.matrix
                and bool(np.array_equal(self.offset, other.offset)))

    def __hash__(self) -> int:
        return hash(("Transform", self.matrix.array.tobytes(), self.offset.tobytes()))

    def __repr__(self) -> str:
        return f"Transform({self.matrix!r}, offset={tuple(self.offset.tolist())!r})"


@dataclass(frozen=True)
class PluginRef:
    """A bare reference to another plugin instance: ``geometry=Mesh_1;``."""

    name: str

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True)
class OutputRef:
    """A reference to one output of a plugin: ``diffuse=Tex1::color;``."""

    plugin: str
    output: str

    def __str__(self) -> str:
        return f"{self.plugin}::{self.output}"


class String(str):
    """A string value that remembers whether the file quoted it with ``"`` or ``'``."""

    quote: str

    def __new__(cls, value: str, quote: str = '"') -> "String":
        obj = super().__new__(cls, value)
        obj.quote = quote
        return obj

    def __repr__(self) -> str:
        return f"String({str.__repr__(self)}, quote={self.quote!r})"


@dataclass(frozen=True)
class Interpolated:
    """``interpolate((t1, v1), (t2, v2), ...)``: keyframes in file order, times as written."""

    keys: tuple[tuple[float, Any], ...]

    @property
    def times(self) -> list[float]:
        return [t for t, _ in self.keys]

    @property
    def values(self) -> list[Any]:
        """The key values in file order (parallel to :attr:`times`)."""
        return [v for _, v in self.keys]

    def at(self, time: float) -> Any:
        """The key value in force at ``time``: stepped, the last key at or before it (the first key
        in file order before them all), never a blend of two keys."""
        chosen = self.keys[0][1]
        for t, v in sorted(self.keys, key=lambda k: k[0]):
            if t <= time:
                chosen = v
        return chosen

    def first(self) -> Any:
        """The first key's value in file order: what a reader without a time takes."""
        return self.keys[0][1]

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Interpolated) or len(other.keys) != len(self.keys):
            return False
        return all(t1 == t2 and values_equal(v1, v2) for (t1, v1), (t2, v2) in zip(self.keys, other.keys))

    __hash__ = None  # type: ignore[assignment]


@dataclass(frozen=True)
class TypedList:
    """An explicit typed list for writing, when the array alone does not say the kind.

    ``kind`` is one of ListInt, ListFloat, ListVector, ListColor, ListString.
    """

    kind: str
    items: Any


def values_equal(a: Any, b: Any) -> bool:
    """Equality that understands NumPy arrays and nested lists of them."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.dtype == b.dtype \
            and a.shape == b.shape and bool(np.array_equal(a, b, equal_nan=a.dtype.kind == "f"))
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(values_equal(x, y) for x, y in zip(a, b))
    return bool(a == b)


# -- animated or not: one way to read a parameter value ----------------------------------------------

def first_key(value: Any) -> Any:
    """An ``interpolate`` value's first key (:meth:`Interpolated.first`); any other value as it is."""
    return value.first() if isinstance(value, Interpolated) else value


def key_at(value: Any, time: float | None) -> Any:
    """An ``interpolate`` value's key in force at ``time`` (:meth:`Interpolated.at`; the first key
    when ``time`` is None); any other value as it is."""
    if not isinstance(value, Interpolated):
        return value
    return value.first() if time is None else value.at(time)


def keyframes(value: Any) -> list[tuple[float | None, Any]]:
    """``(time, value)`` of every key of an ``interpolate`` value, times as floats, in file order;
    ``[(None, value)]`` for a plain value."""
    if isinstance(value, Interpolated):
        return [(float(t), v) for t, v in value.keys]
    return [(None, value)]


def key_values(value: Any) -> list[Any]:
    """Every value a parameter takes: the keys of an ``interpolate`` value, else ``[value]``."""
    return value.values if isinstance(value, Interpolated) else [value]


def key_times(values: Iterable[Any]) -> list[float]:
    """The distinct key times, ascending, of the ``interpolate`` values among ``values`` (empty when
    none is animated)."""
    return sorted({float(t) for v in values if isinstance(v, Interpolated) for t in v.times})
