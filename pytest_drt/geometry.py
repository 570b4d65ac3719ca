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
point can only enter the circle of its own cell and a segment only the circles of the cells its
bounding box overlaps. A cell index rounded the wrong way at a border only adds or drops a cell
whose circle lies at least b from the box: the verdicts do not depend on it.
"""

from __future__ import annotations

import math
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
    which cells hold a circle, and every cell's centre."""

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
    held: Any
    """``held[i][j]`` is true when cell (i, j) holds a circle: nested lists of bools (fast to index
    from Python), or a numpy bool array (no conversion for a large grid)."""
    centres: Any
    """``centres[i][j]`` is the (x, y) of cell (i, j)'s centre, as nested lists of floats."""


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
    indices: np.ndarray = np.clip(np.floor((values - low) / size), 0, count - 1).astype(np.intp)
    return indices


# points


def point_is_free(x: float, y: float, layout: Layout, reach2: float) -> bool:
    """True when (x, y) lies in the region (borders included) and does not enter the circle of the
    cell holding it, if that cell holds one. O(1): a point can only enter its own cell's circle."""
    xmin, ymin, xmax, ymax, bx, by, rows, cols, held, centres = layout
    if not (xmin <= x <= xmax and ymin <= y <= ymax):
        return False
    i = cell_index(y, ymin, by, rows)
    j = cell_index(x, xmin, bx, cols)
    if not held[i][j]:
        return True
    cx, cy = centres[i][j]
    dx: float = x - cx
    dy: float = y - cy
    return dx * dx + dy * dy >= reach2


# segments


def first_entered(
    x1: float,
    y1: float,
    x2: float,
    y2: float,
    i_low: int,
    i_high: int,
    j_low: int,
    j_high: int,
    held: Any,
    centres: Any,
    reach2: float,
) -> tuple[int, int, float] | None:
    """(row, col, squared distance) of the first cell of rows ``i_low..i_high`` x cols
    ``j_low..j_high``, in row-major order, that holds a circle the segment from (x1, y1) to (x2, y2)
    enters (comes strictly closer than sqrt(reach2) to its centre); None when it enters none.

    The closest point of the segment to a centre lies at t in [0, 1] along it (its start for a
    segment of length 0). ``held`` and ``centres`` as in :class:`Layout`. Python floats: this is the
    scalar segment-to-centre distance, the one every scalar check runs. A centre farther than the
    reach from the segment's bounding box, on either axis, is passed over before that distance:
    the box holds the closest point, and the :data:`BOX_MARGIN` on the reach keeps the test
    conservative, so the pairs it leaves out are pairs the distance would not find entering.
    """
    sx, sy = x2 - x1, y2 - y1
    length2 = sx * sx + sy * sy
    reach = math.sqrt(reach2) * (1.0 + BOX_MARGIN)
    left, right = (x1 - reach, x2 + reach) if x1 <= x2 else (x2 - reach, x1 + reach)
    low, high = (y1 - reach, y2 + reach) if y1 <= y2 else (y2 - reach, y1 + reach)
    columns = range(j_low, j_high + 1)
    for i in range(i_low, i_high + 1):
        row = held[i]
        centre_row = centres[i]
        for j in columns:
            if row[j]:
                cx, cy = centre_row[j]
                if not (left <= cx <= right and low <= cy <= high):
                    continue
                ox, oy = cx - x1, cy - y1
                if length2 > 0:
                    t = (ox * sx + oy * sy) / length2
                    t = 0.0 if t < 0.0 else 1.0 if t > 1.0 else t
                else:
                    t = 0.0
                gx, gy = ox - t * sx, oy - t * sy
                gap2 = gx * gx + gy * gy
                if gap2 < reach2:
                    return i, j, gap2
    return None


BOX_MARGIN = 1e-9
"""The relative margin on the reach of :func:`first_entered`'s box test: far beyond the rounding of
its few operations (about 1e-15), so no pair the distance finds entering is passed over."""

_ONE_HELD = ((True,),)
"""A one-cell grid holding its circle: what :func:`segment_gap2` scans."""


def segment_gap2(x1: float, y1: float, x2: float, y2: float, cx: float, cy: float) -> float:
    """The squared distance from (cx, cy) to the segment from (x1, y1) to (x2, y2), in Python floats:
    :func:`first_entered` over one cell whose centre is (cx, cy), with no limit on the reach."""
    hit = first_entered(x1, y1, x2, y2, 0, 0, 0, 0, _ONE_HELD, (((cx, cy),),), math.inf)
    return math.inf if hit is None else hit[2]


def segment_enters(x1: float, y1: float, x2: float, y2: float, cx: float, cy: float, reach2: float) -> bool:
    """True when the segment from (x1, y1) to (x2, y2) comes strictly closer than sqrt(reach2) to (cx, cy)."""
    return first_entered(x1, y1, x2, y2, 0, 0, 0, 0, _ONE_HELD, (((cx, cy),),), reach2) is not None


def segment_is_free(
    x1: float, y1: float, x2: float, y2: float, layout: Layout, reach2: float, pad: float = 0.0
) -> bool:
    """True when both ends lie in the region (borders included) and the segment enters no circle.

    Looks only at the cells the segment's bounding box, grown by ``pad`` on every side, overlaps: pass
    the clearance the reach includes beyond r (a circle lies inside its own cell).
    """
    xmin, ymin, xmax, ymax, bx, by, rows, cols, held, centres = layout
    if not (xmin <= x1 <= xmax and ymin <= y1 <= ymax and xmin <= x2 <= xmax and ymin <= y2 <= ymax):
        return False
    i_low = cell_index((y1 if y1 <= y2 else y2) - pad, ymin, by, rows)
    i_high = cell_index((y2 if y1 <= y2 else y1) + pad, ymin, by, rows)
    j_low = cell_index((x1 if x1 <= x2 else x2) - pad, xmin, bx, cols)
    j_high = cell_index((x2 if x1 <= x2 else x1) + pad, xmin, bx, cols)
    return first_entered(x1, y1, x2, y2, i_low, i_high, j_low, j_high, held, centres, reach2) is None


def segment_gaps2(x: Any, y: Any, sx: Any, sy: Any, cx: Any, cy: Any) -> np.ndarray:
    """The squared distance from each centre (cx, cy) to each segment from (x, y) along (sx, sy).

    The arguments broadcast together. With steps taken as ``x2 - x1, y2 - y1``, the same operations
    as :func:`first_entered`'s, elementwise: the same bits as :func:`segment_gap2`.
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
