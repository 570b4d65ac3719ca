"""The geometry kernel: the cells of the grid, the circles at their centres, points and segments against them.

The cell a coordinate falls in, a point against its cell's circle, a segment against circles, and the
reach that decides entering are written here once; :mod:`pytest_drt.scenario`, the oracle and the
OMPL adapter call them. Pure functions over plain numbers:

* the **scalar** ones take and return Python floats and ints: short paths are judged with them, and
  the planner-side checks (:meth:`Scenario.is_free <pytest_drt.Scenario.is_free>`,
  :meth:`Scenario.segment_is_free <pytest_drt.Scenario.segment_is_free>`, the OMPL adapter) run
  them thousands of times per solve, where a numpy call would cost more than the arithmetic;
* the **vectorised** ones take numpy arrays that broadcast together, for long paths. They compute
  each value with the same floating-point operations in the same order as the scalar ones, so both
  give the same bits (the cell index excepted: see :func:`cell_indices`).

**Entering.** A point or a segment *enters* a circle when its closest distance to the centre is
strictly smaller than the circle's reach: its squared distance is below ``reach2``
(:func:`reach2` for the planner-side checks, :func:`oracle_reach2` for the oracle). Touching is not
entering. :data:`TOUCHING` is the one tolerance, and those two functions the one place reading it.

**Boxes.** A circle of radius r = B/2 - b lies inside its own cell, b from the cell's border, so a
point can only enter the circle of its own cell, and a segment only a circle whose centre lies in its
bounding box grown by the reach on every side (the box holds the segment's closest point to any
centre). A cell index rounded the wrong way at a border only adds or drops a cell whose circle
lies at least b from the point: the verdicts do not depend on it.
"""

from __future__ import annotations

import math
from math import ceil, floor, sqrt
from typing import Any, NamedTuple

import numpy as np

TOUCHING = 1e-9
"""The touching tolerance, a fraction of r: a point or segment that comes at most ``TOUCHING * r``
inside a circle only touches it (rounding puts a path drawn along a tangent, or along the
polygons of ``scenario.geometry``, that far inside). Entering is coming closer than
r (1 - TOUCHING) (plus the robot's radius, or a planner's clearance) to the centre. Read by
:func:`reach2` only: the oracle, :meth:`Scenario.is_free <pytest_drt.Scenario.is_free>`,
:meth:`Scenario.segment_is_free <pytest_drt.Scenario.segment_is_free>`, the occupancy grid and the
OMPL adapter share it."""


def reach2(radius: float, clearance: float = 0.0) -> float:
    """The squared distance from a centre below which a point or segment enters, keeping ``clearance``
    (the robot's radius for the oracle; a planner's own clearance for the planner-side checks):
    (r (1 - TOUCHING) + clearance)^2."""
    reach = radius - TOUCHING * radius + clearance
    return reach * reach


def blocking_reach2(radius: float, inflate: float = 0.0) -> float:
    """(r + inflate)^2 exactly, without the touching tolerance: the occupancy grid blocks every cell
    that comes within it of a centre, so that a grid planner's path stays out of the circles."""
    reach = radius + inflate
    return reach * reach


def oracle_reach2(radius: float, robot_radius: float = 0.0) -> float:
    """The oracle's squared reach for a disc robot of ``robot_radius``: :func:`reach2`."""
    return reach2(radius, robot_radius)


def depth(radius: float, gap2: float) -> float:
    """How far inside a circle of ``radius`` (the reach: r plus the robot's radius) a segment whose
    squared closest distance is ``gap2`` went: the radius minus that distance (the radius for a
    segment through the centre, near 0 for a grazing one)."""
    return radius - math.sqrt(gap2)


class Layout(NamedTuple):
    """A grid and its circles as the scalar checks read them: origin, extent, cell size and counts,
    which cells hold a circle, and the centres' coordinates."""

    xmin: float
    ymin: float
    xmax: float
    ymax: float
    bx: float
    """A cell's width."""
    by: float
    """A cell's height."""
    rows: int
    cols: int
    held: bytes
    """``held[i * cols + j]`` is 1 when cell (i, j) holds a circle, else 0: the obstacle matrix's
    bytes, row-major (a copy of the matrix, quick to make and to index from Python)."""
    xs: list[float]
    """The x of the centres of each column's cells."""
    ys: list[float]
    """The y of the centres of each row's cells: cell (i, j)'s centre is (xs[j], ys[i])."""


# cells


def cell_index(value: float, low: float, size: float, count: int) -> int:
    """The index of the cell holding ``value`` among ``count`` cells of ``size`` from ``low``, clamped to
    0 .. count - 1 (values beyond the first or last border go to the first or last cell).

    ``(value - low) // size``, the floor of the exact quotient: a value on a shared border belongs to
    the higher cell.
    """
    index = int((value - low) // size)
    return 0 if index < 0 else count - 1 if index >= count else index


def cell_indices(values: np.ndarray, low: float, size: float, count: int) -> np.ndarray:
    """:func:`cell_index` of each of ``values``, as an intp array.

    ``floor((values - low) / size)``: the quotient is rounded before the floor, so for a value within
    a rounding of a border the index can be the higher cell's where :func:`cell_index` says the
    lower (never further apart: one). Either is safe for the box scans (module docstring); numpy's
    ``floor_divide``, which agrees with ``//``, costs three times as much on the oracle's long paths.
    """
    quotients = np.floor((values - low) / size)
    indices: np.ndarray = np.minimum(np.maximum(quotients, 0), count - 1).astype(np.intp)  # np.clip's, for less
    return indices


# points


def point_is_free(x: float, y: float, layout: Layout, reach2: float) -> bool:
    """True when (x, y) lies in the region (borders included) and does not enter the circle of the
    cell holding it, if that cell holds one. O(1): a point can only enter its own cell's circle."""
    xmin, ymin, xmax, ymax, bx, by, rows, cols, held, xs, ys = layout
    if not (xmin <= x <= xmax and ymin <= y <= ymax):
        return False
    i = cell_index(y, ymin, by, rows)
    j = cell_index(x, xmin, bx, cols)
    if not held[i * cols + j]:
        return True
    dx: float = x - xs[j]
    dy: float = y - ys[i]
    return dx * dx + dy * dy >= reach2


# segments


def first_entered(
    x1: float, y1: float, x2: float, y2: float, layout: Layout, reach2: float
) -> tuple[int, int, float] | None:
    """(row, col, squared distance) of the first circle of ``layout``, in row-major order, that the
    segment from (x1, y1) to (x2, y2) enters (comes strictly closer than sqrt(reach2) to its
    centre; ``reach2`` finite); None when it enters none.

    Only the cells whose centres lie in the segment's bounding box grown by the reach are looked
    at, their rows and columns found by index arithmetic widened by :data:`BOX_MARGIN`: the box
    holds the closest point, so a cell left out is one the distance would not find entering.
    Python floats: this is the scalar segment check every scalar caller runs, and each distance
    is :func:`segment_gap2`'s.
    """
    _, _, _, _, bx, by, rows, cols, held, xs, ys = layout
    reach = sqrt(reach2)
    left, right = (x1 - reach, x2 + reach) if x1 <= x2 else (x2 - reach, x1 + reach)
    low, high = (y1 - reach, y2 + reach) if y1 <= y2 else (y2 - reach, y1 + reach)
    x0, y0 = xs[0], ys[0]  # the first column's and row's centres: the n-th is n cells on, rounded
    j_low, j_high = ceil((left - x0) / bx - BOX_MARGIN), floor((right - x0) / bx + BOX_MARGIN)
    i_low, i_high = ceil((low - y0) / by - BOX_MARGIN), floor((high - y0) / by + BOX_MARGIN)
    if j_low < 0:
        j_low = 0
    if j_high >= cols:
        j_high = cols - 1
    if i_low < 0:
        i_low = 0
    if i_high >= rows:
        i_high = rows - 1
    if j_low > j_high or i_low > i_high:
        return None
    sx, sy = x2 - x1, y2 - y1
    length2 = sx * sx + sy * sy
    for i in range(i_low, i_high + 1):
        first = i * cols
        cy = ys[i]
        for j in range(j_low, j_high + 1):
            if held[first + j]:
                gap2 = closest_gap2(x1, y1, sx, sy, length2, xs[j], cy)
                if gap2 < reach2:
                    return i, j, gap2
    return None


BOX_MARGIN = 1e-6
"""How far, in cells, :func:`first_entered` widens the rows and columns its box holds: far beyond
the rounding that places a centre in it or out (about 1e-16 of the coordinates, in cells), so no
circle the distance finds entering is left out, up to coordinates of 1e9 cells."""


def closest_gap2(x1: float, y1: float, sx: float, sy: float, length2: float, cx: float, cy: float) -> float:
    """The squared distance from (cx, cy) to the segment from (x1, y1) along (sx, sy), whose squared
    length is ``length2``: its closest point lies at t in [0, 1] along it (its start for a segment
    of length 0). The one scalar distance: :func:`segment_gaps2` does these operations elementwise."""
    ox, oy = cx - x1, cy - y1
    if length2 > 0:
        t = (ox * sx + oy * sy) / length2
        t = 0.0 if t < 0.0 else 1.0 if t > 1.0 else t
    else:
        t = 0.0
    gx, gy = ox - t * sx, oy - t * sy
    return gx * gx + gy * gy


def segment_gap2(x1: float, y1: float, x2: float, y2: float, cx: float, cy: float) -> float:
    """The squared distance from (cx, cy) to the segment from (x1, y1) to (x2, y2), in Python floats."""
    sx, sy = x2 - x1, y2 - y1
    return closest_gap2(x1, y1, sx, sy, sx * sx + sy * sy, cx, cy)


def segment_enters(x1: float, y1: float, x2: float, y2: float, cx: float, cy: float, reach2: float) -> bool:
    """True when the segment from (x1, y1) to (x2, y2) comes strictly closer than sqrt(reach2) to (cx, cy)."""
    return segment_gap2(x1, y1, x2, y2, cx, cy) < reach2


def segment_is_free(x1: float, y1: float, x2: float, y2: float, layout: Layout, reach2: float) -> bool:
    """True when both ends lie in the region (borders included) and the segment enters no circle
    (``reach2``: r plus any clearance, squared; the box it looks in grows with it)."""
    xmin, ymin, xmax, ymax = layout[:4]
    if not (xmin <= x1 <= xmax and ymin <= y1 <= ymax and xmin <= x2 <= xmax and ymin <= y2 <= ymax):
        return False
    return first_entered(x1, y1, x2, y2, layout, reach2) is None


def segment_gaps2(x: Any, y: Any, sx: Any, sy: Any, cx: Any, cy: Any) -> np.ndarray:
    """The squared distance from each centre (cx, cy) to each segment from (x, y) along (sx, sy).

    The arguments broadcast together. With steps taken as ``x2 - x1, y2 - y1``, the operations of
    :func:`closest_gap2`, elementwise: the same bits as :func:`segment_gap2`.
    """
    length2 = sx * sx + sy * sy
    ox, oy = cx - x, cy - y
    dot = ox * sx + oy * sy
    t = np.divide(dot, length2, out=np.zeros(np.shape(dot)), where=np.asarray(length2 > 0))  # 0 for a point
    t = np.minimum(np.maximum(t, 0.0), 1.0)  # np.clip's values, for less
    gx, gy = ox - t * sx, oy - t * sy
    return np.asarray(gx * gx + gy * gy)


def segments_enter(x: Any, y: Any, sx: Any, sy: Any, cx: Any, cy: Any, reach2: float) -> np.ndarray:
    """True where the segment from (x, y) along (sx, sy) comes strictly closer than sqrt(reach2) to (cx, cy).

    :func:`segment_gaps2` below ``reach2``: the arguments broadcast together.
    """
    return np.asarray(segment_gaps2(x, y, sx, sy, cx, cy) < reach2)
