"""The paper's terrain: an axis-aligned :class:`Rectangle` traversed along x."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .._validation import as_float
from ..errors import ValidationError

__all__ = ["Rectangle"]


@dataclass(frozen=True)
class Rectangle:
    """The paper's terrain: an axis-aligned rectangle, traversed along x.

    Traversal runs from the side ``x = x_min`` to the side ``x = x_max``; the "long sides" of the
    paper are the lines ``y = y_min`` and ``y = y_max``.  A zero-height rectangle
    (``y_min == y_max``) is allowed (a corridor of width zero).

    Examples
    --------
    >>> t = Rectangle(0, 300, 0, 100)
    >>> t.width, t.height, t.area
    (300.0, 100.0, 30000.0)
    >>> t.contains([[10, 10], [400, 10]]).tolist()
    [True, False]
    """

    x_min: float
    x_max: float
    y_min: float
    y_max: float

    def __post_init__(self) -> None:
        for name in ("x_min", "x_max", "y_min", "y_max"):
            object.__setattr__(self, name, as_float(getattr(self, name), name))
        if not self.x_max > self.x_min:
            raise ValidationError("x_max", f"must be > x_min = {self.x_min}", self.x_max)
        if not self.y_max >= self.y_min:
            raise ValidationError("y_max", f"must be >= y_min = {self.y_min}", self.y_max)

    @property
    def width(self) -> float:
        """Extent along x (m)."""
        return self.x_max - self.x_min

    @property
    def height(self) -> float:
        """Extent along y (m)."""
        return self.y_max - self.y_min

    @property
    def area(self) -> float:
        """Area (m²)."""
        return self.width * self.height

    @property
    def center(self) -> np.ndarray:
        """Centre point, shape (2,)."""
        return np.array([(self.x_min + self.x_max) / 2, (self.y_min + self.y_max) / 2])

    def contains(self, points: np.ndarray | Sequence[float], *, tol: float = 0.0) -> np.ndarray:
        """Whether each point lies in the closed rectangle (grown by ``tol``): bool (n,)."""
        p = np.asarray(points, dtype=float)
        return ((p[..., 0] >= self.x_min - tol) & (p[..., 0] <= self.x_max + tol)
                & (p[..., 1] >= self.y_min - tol) & (p[..., 1] <= self.y_max + tol))

    def as_tuple(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max)."""
        return (self.x_min, self.x_max, self.y_min, self.y_max)
