"""The friction field: a base ``mu`` and patches (rects, circles, strips), later ones win.

A patch's shape is a class of :mod:`.shapes` (its test, edge distance, bounds and drawing);
a strip is a band across the whole floor. Patches are pure geometry here; the MuJoCo plant
samples :meth:`Terrain.mu_at` under each wheel every physics step and adds visual-only geoms
so viewers show the patches. Where the ground's surface is, is :mod:`.ground`'s.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

from ..errors import require
from .shapes import SHAPES, Shape


def _interval(value: tuple[float, float] | None, key: str) -> None:
    if value is None:
        return
    require(
        len(value) == 2 and all(math.isfinite(v) for v in value) and value[0] < value[1],
        key,
        "[lo, hi] with lo < hi (m)",
        list(value),
    )


@dataclass(frozen=True)
class Patch:
    """One friction patch.

    Attributes:
        shape: a name of :data:`~.shapes.SHAPES`: ``"rect"`` (needs ``x`` and ``y``),
            ``"circle"`` (``center``, ``radius``) or ``"strip"`` (exactly one of ``x`` or
            ``y``).
        mu: friction coefficient inside the patch (>= 0).
        label: free text shown in recordings, e.g. ``"wet"`` or ``"ice"``.
        x, y: ``[lo, hi]`` extents, m.
        center: circle centre ``[x, y]``, m.
        radius: circle radius, m.
    """

    shape: str = "rect"
    mu: float = 0.5
    label: str = ""
    x: tuple[float, float] | None = None
    y: tuple[float, float] | None = None
    center: tuple[float, float] | None = None
    radius: float | None = None

    def __post_init__(self) -> None:
        require(self.shape in SHAPES, "shape", f"one of {', '.join(SHAPES)}", self.shape)
        require(math.isfinite(self.mu) and self.mu >= 0, "mu", "a number >= 0", self.mu)
        _interval(self.x, "x")
        _interval(self.y, "y")
        self.form  # noqa: B018 (built, and its fields checked, at once)

    @functools.cached_property
    def form(self) -> Shape:
        """The patch's :class:`~.shapes.Shape`, built from its fields."""
        return SHAPES[self.shape].of(self.x, self.y, self.center, self.radius)

    def contains(self, px: float, py: float) -> bool:
        """Whether the floor point ``(px, py)`` (m) lies in the patch (boundary included)."""
        return self.form.contains(px, py)


@dataclass(frozen=True)
class Terrain:
    """Base friction and patches; the last patch containing a point decides its ``mu``.

    Attributes:
        mu: friction coefficient outside every patch (>= 0).
        patches: the patches, in order.
    """

    mu: float = 1.0
    patches: tuple[Patch, ...] = ()

    def __post_init__(self) -> None:
        require(math.isfinite(self.mu) and self.mu >= 0, "mu", "a number >= 0", self.mu)

    def mu_at(self, px: float, py: float) -> float:
        """Friction coefficient at floor point ``(px, py)``, m."""
        for patch in reversed(self.patches):
            if patch.form.contains(px, py):
                return patch.mu
        return self.mu


def patch_clearance(terrain: Terrain, px: float, py: float) -> float:
    """Distance from the floor point ``(px, py)`` to the nearest patch boundary, m.

    Within that distance no patch's :meth:`Patch.contains` can change (patches are closed
    sets), so neither can :meth:`Terrain.mu_at`; ``inf`` without patches.
    """
    return min((p.form.clearance(px, py) for p in terrain.patches), default=math.inf)


CELL_MARGIN = 1e-9
"""Taken off the distance to a grid cell's edge, m: the float mapping of points to cells may
place a cell's edge a few ulps from where the arithmetic puts it."""


class TerrainIndex:
    """A terrain prepared for many look-ups: ``mu`` at a point and the clearance around it.

    Bounded shapes (rects, circles) go into a uniform grid of their bounding boxes (about one
    patch a cell); strips, unbounded along one axis, stay in a list of their own. A look-up
    checks the patches listed in the point's cell and every strip, and gives exactly
    :meth:`Terrain.mu_at`'s answer (the same :meth:`Patch.contains`, the highest index wins).
    The clearance is the distance to the nearest boundary of those patches or to the cell's
    edge (a patch not listed in the cell does not reach into it), whichever is less.

    Args:
        terrain: the friction field.
    """

    def __init__(self, terrain: Terrain) -> None:
        self.terrain = terrain
        self._forms = forms = [p.form for p in terrain.patches]
        self._strips = [i for i, f in enumerate(forms) if f.bounds is None]
        boxed = [i for i, f in enumerate(forms) if f.bounds is not None]
        self._cells: list[list[int]] = []
        self._nx = self._ny = 0
        if not boxed:
            return
        boxes = [b for b in (forms[i].bounds for i in boxed) if b is not None]
        self._x0 = min(b[0] for b in boxes)
        self._y0 = min(b[2] for b in boxes)
        width = max(max(b[1] for b in boxes) - self._x0, 1e-6)
        height = max(max(b[3] for b in boxes) - self._y0, 1e-6)
        side = math.sqrt(width * height / len(boxed))  # about one patch a cell
        self._nx = max(1, min(1024, math.ceil(width / side)))
        self._ny = max(1, min(1024, math.ceil(height / side)))
        self._cw, self._ch = width / self._nx, height / self._ny
        self._cells = [[] for _ in range(self._nx * self._ny)]
        for i, (x_lo, x_hi, y_lo, y_hi) in zip(boxed, boxes, strict=True):
            i0, i1 = self._col(x_lo), self._col(x_hi)
            j0, j1 = self._row(y_lo), self._row(y_hi)
            for j in range(j0, j1 + 1):
                for k in range(i0, i1 + 1):
                    self._cells[j * self._nx + k].append(i)  # ascending: patches in order

    def _col(self, px: float) -> int:
        return min(self._nx - 1, max(0, math.floor((px - self._x0) / self._cw)))

    def _row(self, py: float) -> int:
        return min(self._ny - 1, max(0, math.floor((py - self._y0) / self._ch)))

    def _cell(self, px: float, py: float) -> tuple[list[int], float]:
        """The bounded patches that may contain ``(px, py)``, and a distance none else reaches."""
        if not self._cells:
            return [], math.inf
        k, j = self._col(px), self._row(py)
        x_lo, y_lo = self._x0 + k * self._cw, self._y0 + j * self._ch
        x_hi, y_hi = x_lo + self._cw, y_lo + self._ch
        # Past the grid's outer edges nothing lies: there the cell is open.
        cell = self._cells[j * self._nx + k]
        out = _outside(px, py, self._x0, self._x0 + self._nx * self._cw, self._y0,
                       self._y0 + self._ny * self._ch)  # fmt: skip
        if out > 0.0:  # outside the grid: every patch not listed lies in the grid, farther
            return cell, max(0.0, out - CELL_MARGIN)
        # Inside: an unlisted patch lies beyond the cell's inner edges (nothing lies past
        # the grid's outer ones).
        edge = min(
            px - x_lo if k > 0 else math.inf,
            x_hi - px if k < self._nx - 1 else math.inf,
            py - y_lo if j > 0 else math.inf,
            y_hi - py if j < self._ny - 1 else math.inf,
        )
        return cell, max(0.0, edge - CELL_MARGIN)

    def mu_at(self, px: float, py: float) -> float:
        """:meth:`Terrain.mu_at` at ``(px, py)``, m."""
        forms = self._forms
        best = -1
        for i in self._strips:
            if i > best and forms[i].contains(px, py):
                best = i
        for i in reversed(self._cell(px, py)[0]):
            if i <= best:
                break
            if forms[i].contains(px, py):
                best = i
                break
        return self.terrain.patches[best].mu if best >= 0 else self.terrain.mu

    def mu_and_clearance(self, px: float, py: float) -> tuple[float, float]:
        """``mu`` at ``(px, py)`` and a distance within which it cannot change, m."""
        forms = self._forms
        cell, nearest = self._cell(px, py)
        for i in self._strips:
            nearest = min(nearest, forms[i].clearance(px, py))
        for i in cell:
            nearest = min(nearest, forms[i].clearance(px, py))
        return self.mu_at(px, py), nearest


def _outside(px: float, py: float, x_lo: float, x_hi: float, y_lo: float, y_hi: float) -> float:
    """Distance from ``(px, py)`` to the box, m; 0 inside it."""
    dx = max(x_lo - px, 0.0, px - x_hi)
    dy = max(y_lo - py, 0.0, py - y_hi)
    return math.hypot(dx, dy)
