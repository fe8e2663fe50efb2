"""Patch shapes: a class a shape, each with its own test, edge distance, bounds and drawing.

A :class:`~wmr_mj.plants.terrain.Patch` names its shape and carries its extents;
:data:`SHAPES` maps the name to the class, and the patch builds its :class:`Shape` from its
fields once (``Patch.form``, which checks them). Everything that depends on the shape asks the
form: the friction field (:meth:`Shape.contains`, :meth:`Shape.clearance`), its grid index
(:attr:`Shape.bounds`), the drawings of the model and the recordings (:meth:`Shape.footprint`)
and an ensemble's perturbation (:meth:`Shape.moved`).

A strip is a band across the whole floor: given ``x = [lo, hi]`` it covers every ``y`` for
``lo <= x <= hi``; given ``y = [lo, hi]`` it covers every ``x``.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

from ..errors import require

Interval = tuple[float, float]
Extent = tuple[float, float, float, float]
"""``(x_lo, x_hi, y_lo, y_hi)``, m."""


@dataclass(frozen=True)
class Box:
    """An axis-aligned rectangle to draw, m."""

    x_lo: float
    x_hi: float
    y_lo: float
    y_hi: float


@dataclass(frozen=True)
class Disc:
    """A disc to draw: centre and radius, m."""

    cx: float
    cy: float
    radius: float


class Shape(ABC):
    """A patch's footprint on the floor (a closed set).

    Attributes:
        name: the shape's name in a scenario (``terrain.patches[i].shape``).
        bounds: ``(x_lo, x_hi, y_lo, y_hi)`` of a bounded shape, m; None for one open along
            an axis.
    """

    name: ClassVar[str]
    bounds: Extent | None

    @classmethod
    @abstractmethod
    def of(
        cls,
        x: Interval | None,
        y: Interval | None,
        center: tuple[float, float] | None,
        radius: float | None,
    ) -> Shape:
        """The shape of a patch's fields (m); ParamError names a missing or bad one."""

    @abstractmethod
    def contains(self, px: float, py: float) -> bool:
        """Whether the floor point ``(px, py)`` (m) lies in the shape (boundary included)."""

    @abstractmethod
    def clearance(self, px: float, py: float) -> float:
        """Distance from ``(px, py)`` to the shape's boundary, m."""

    @abstractmethod
    def footprint(self, far: Extent) -> Box | Disc:
        """What to draw; an open direction reaches to ``far``'s extent along it."""

    @abstractmethod
    def moved(self, dx: float, dy: float) -> dict[str, Any]:
        """The patch fields of this shape shifted by ``(dx, dy)`` m (a strip only across)."""


def _shifted(interval: Interval, d: float) -> Interval:
    return (interval[0] + d, interval[1] + d)


class Rect(Shape):
    """``x = [lo, hi]`` by ``y = [lo, hi]``."""

    name = "rect"

    def __init__(self, x: Interval, y: Interval) -> None:
        self.x, self.y = x, y
        self.bounds = (*x, *y)

    @classmethod
    def of(
        cls,
        x: Interval | None,
        y: Interval | None,
        center: tuple[float, float] | None,
        radius: float | None,
    ) -> Shape:
        """A rect needs ``x`` and ``y``."""
        require(x is not None, "x", "[xmin, xmax] for a rect (m)", None)
        require(y is not None, "y", "[ymin, ymax] for a rect (m)", None)
        return cls(x, y)  # type: ignore[arg-type]

    def contains(self, px: float, py: float) -> bool:
        """Within both extents."""
        return self.x[0] <= px <= self.x[1] and self.y[0] <= py <= self.y[1]

    def clearance(self, px: float, py: float) -> float:
        """To the nearest edge inside, to the box outside."""
        gx = min(px - self.x[0], self.x[1] - px)  # signed: inside (+), outside (-)
        gy = min(py - self.y[0], self.y[1] - py)
        if gx >= 0 and gy >= 0:
            return min(gx, gy)
        return math.hypot(min(gx, 0.0), min(gy, 0.0))

    def footprint(self, far: Extent) -> Box | Disc:
        """The rect itself."""
        return Box(*self.x, *self.y)

    def moved(self, dx: float, dy: float) -> dict[str, Any]:
        """Both extents shifted."""
        return {"x": _shifted(self.x, dx), "y": _shifted(self.y, dy)}


class Circle(Shape):
    """``center`` and ``radius``."""

    name = "circle"

    def __init__(self, center: tuple[float, float], radius: float) -> None:
        self.cx, self.cy = center
        self.radius = radius
        self._r2 = radius**2
        rad = float(radius)
        self.bounds = (self.cx - rad, self.cx + rad, self.cy - rad, self.cy + rad)

    @classmethod
    def of(
        cls,
        x: Interval | None,
        y: Interval | None,
        center: tuple[float, float] | None,
        radius: float | None,
    ) -> Shape:
        """A circle needs ``center`` and ``radius > 0``."""
        require(
            center is not None and len(center) == 2,
            "center",
            "[x, y] for a circle (m)",
            center,
        )
        require(
            radius is not None and radius > 0,
            "radius",
            "a number > 0 for a circle (m)",
            radius,
        )
        return cls(center, radius)  # type: ignore[arg-type]

    def contains(self, px: float, py: float) -> bool:
        """Within the radius of the centre."""
        return (px - self.cx) ** 2 + (py - self.cy) ** 2 <= self._r2

    def clearance(self, px: float, py: float) -> float:
        """``| |p - c| - radius |``."""
        return abs(math.hypot(px - self.cx, py - self.cy) - self.radius)

    def footprint(self, far: Extent) -> Box | Disc:
        """The disc."""
        return Disc(float(self.cx), float(self.cy), float(self.radius))

    def moved(self, dx: float, dy: float) -> dict[str, Any]:
        """The centre shifted."""
        return {"center": (self.cx + dx, self.cy + dy)}


class Strip(Shape):
    """A band: ``x = [lo, hi]`` across every ``y``, or ``y = [lo, hi]`` across every ``x``."""

    name = "strip"

    def __init__(self, x: Interval | None, y: Interval | None) -> None:
        self.x, self.y = x, y
        self._along_x = x is not None
        self._band: Interval = x if x is not None else y  # type: ignore[assignment]
        self.bounds = None

    @classmethod
    def of(
        cls,
        x: Interval | None,
        y: Interval | None,
        center: tuple[float, float] | None,
        radius: float | None,
    ) -> Shape:
        """A strip needs exactly one of ``x`` or ``y``."""
        require(
            (x is None) != (y is None),
            "x",
            "exactly one of x = [lo, hi] or y = [lo, hi] for a strip",
            (x, y),
        )
        return cls(x, y)

    def contains(self, px: float, py: float) -> bool:
        """Within the band."""
        p = px if self._along_x else py
        return self._band[0] <= p <= self._band[1]

    def clearance(self, px: float, py: float) -> float:
        """To the band's nearer edge."""
        p = px if self._along_x else py
        gap = min(p - self._band[0], self._band[1] - p)  # signed: inside (+), outside (-)
        return gap if gap >= 0 else -gap

    def footprint(self, far: Extent) -> Box | Disc:
        """The band, reaching to ``far`` along its open direction."""
        x_lo, x_hi = self.x if self.x is not None else far[:2]
        y_lo, y_hi = self.y if self.y is not None else far[2:]
        return Box(x_lo, x_hi, y_lo, y_hi)

    def moved(self, dx: float, dy: float) -> dict[str, Any]:
        """The band shifted across."""
        if self.x is not None:
            return {"x": _shifted(self.x, dx)}
        return {"y": _shifted(self.y, dy)}  # type: ignore[arg-type]


SHAPES: dict[str, type[Shape]] = {cls.name: cls for cls in (Rect, Circle, Strip)}
"""The shapes by name."""
