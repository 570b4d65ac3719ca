"""The path oracle: one verdict per planner answer, checked in a documented order.

``error`` (the planner raised), ``unsolvable`` (None or empty, and no path exists for the robot:
the right answer) or ``no_path`` (None or empty where one exists), ``invalid`` (not a finite
k x 2 array of numbers, k >= 2), ``endpoints`` (first or last point further than the tolerance
from start or goal), ``bounds`` (a point outside the region), ``collision`` (a segment passes
closer than r + robot_radius to an obstacle's centre, beyond the touching tolerance: exact
segment-to-point distance, :mod:`pytest_drt.geometry`'s), ``budget`` (length > budget),
``suboptimal`` (with ``ratio=k``: length > k x the layout's shortest path for the robot),
otherwise ``ok``. The first that applies is the verdict.
"""

from __future__ import annotations

import functools
import itertools
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from numbers import Real
from typing import Any, Literal

import numpy as np

from .geometry import cell_indices, depth, first_entered, segment_gap2, segment_gaps2, segments_enter
from .kinds import KIND, SCORED_KINDS, VERDICT_KINDS
from .scenario import Scenario, Workspace

__all__ = ["SCORED_KINDS", "VERDICT_KINDS", "Verdict", "examine", "judge", "path_length"]


@dataclass(slots=True)
class Verdict:
    """What the oracle says of one planner answer (read-only by convention: see
    :class:`~pytest_drt.records.TrialRecord`)."""

    kind: str
    length: float | None = None
    """Polyline length, whenever the answer was a well-formed path."""
    detail: str = ""
    """One line saying why, for messages."""
    traceback: str | None = None
    """The planner's traceback for ``error``."""
    segment: int | None = None
    """For ``collision``: the index of the first segment that enters an obstacle (from point
    ``segment`` to point ``segment + 1``)."""
    cell: tuple[int, int] | None = None
    """For ``collision``: the (row, col) of the obstacle that segment enters."""
    point: int | None = None
    """For ``bounds``: the index of the first point outside the region."""
    depth: float | None = None
    """For ``collision``: how far inside the reach (r + robot_radius) that segment went, the reach
    minus the closest distance from the centre to the segment (the reach for a segment through the
    centre, near 0 for a grazing one)."""
    optimum: float | None = None
    """The length of the layout's shortest path for the robot, when the verdict needed it
    (``ratio``, ``quality="ratio"``, a planner that found no path); None otherwise."""
    colliding: int | None = None
    """For ``collision``: how many of the path's segments enter a circle (the first
    :data:`COLLISIONS_COUNTED` counted)."""
    deepest: tuple[int, tuple[int, int], float] | None = None
    """For ``collision``: (segment, cell, depth) of the counted segment that goes deepest (the
    first colliding segment, which the detail names, may only graze its circle)."""
    origin: str | None = None
    """For ``error``: where the planner raised, ``ValueError at /src/planner.py:120`` (the
    exception's type, the innermost frame's file and line: :func:`error_origin`). Shrinking keeps
    it, as Hypothesis tells failures apart, so a minimal layout raises the error that was found."""

    @property
    def failed(self) -> bool:
        return KIND[self.kind].failing

    @property
    def quality(self) -> float:
        """Q = 1/length for ``ok`` and ``budget``; 0 for every other verdict."""
        if self.kind not in SCORED_KINDS or self.length is None:
            return 0.0
        return math.inf if self.length == 0 else 1.0 / self.length


def as_points(path: Any) -> tuple[np.ndarray | None, str]:
    """The planner's answer as a float array (k, 2), or None and the reason it is not one.

    Sequences and iterables of points are read point by point; an array, or an object that only
    converts to one (it has ``__array__`` but cannot be iterated), as a whole.
    """
    points = _quick_points(path)
    return finite_points(points) if points is not None else _numpy_finite_points(path)


def _numpy_finite_points(path: Any) -> tuple[np.ndarray | None, str]:
    """:func:`as_points` for an answer :func:`_quick_points` does not read: numpy's reading, then
    the finiteness check."""
    points, reason = _numpy_points(path)
    return (None, reason) if points is None else finite_points(points)


def finite_points(points: np.ndarray) -> tuple[np.ndarray | None, str]:
    """``points`` (k, 2) when every coordinate is finite, else None and the first point that is not."""
    if not _all_finite(points):
        row = int(np.nonzero(~np.isfinite(points).all(axis=1))[0][0])
        return None, f"point {row} is not finite: {points[row].tolist()}"
    return points, ""


def _numpy_points(path: Any) -> tuple[np.ndarray | None, str]:
    """:func:`as_points` without the finiteness check, as numpy reads ``path``."""
    owned = isinstance(path, np.ndarray)
    if not owned and type(path) not in (list, tuple) and not _array_only(path):  # a subclass is read point by point
        try:
            path = list(path)
        except Exception as exc:  # not iterable, or iterating it failed
            return None, f"expected a sequence of (x, y) points, got {type(path).__name__} ({exc})"
    try:
        points = np.asarray(path)
        owned = owned or points is path  # the planner's own array: copied, it may change it later
        if points.dtype == object:
            flat = points.ravel()
            odd = next((k for k, v in enumerate(flat) if not isinstance(v, Real) or isinstance(v, bool)), None)
            if odd is not None:
                return None, _not_a_number(flat[odd], int(np.unravel_index(odd, points.shape)[0]), points.ndim)
        elif points.dtype.kind not in "iuf":
            return None, f"points must hold numbers, got dtype {points.dtype}"
        if points.ndim != 2 or points.shape[1] != 2:
            transposed = points.ndim == 2 and points.shape[0] == 2 and points.shape[1] > 2
            hint = " (transposed? a row of x and a row of y: return its .T)" if transposed else ""
            return None, f"expected k x 2 coordinates, got shape {points.shape}{hint}"
        if points.shape[0] < 2:
            return None, f"a path needs at least 2 points, got {points.shape[0]}"
        if owned or points.dtype != np.float64:
            points = points.astype(float)
    except Exception as exc:  # ragged nesting, overflowing numbers, odd objects
        return None, f"not an array of points ({type(exc).__name__}: {exc})"
    return points, ""


def _not_a_number(value: Any, point: int, ndim: int) -> str:
    """Why a path holding ``value`` at point ``point`` is no array of numbers, naming its type."""
    try:
        shown = repr(value)
    except Exception:  # a repr that raises: the type says enough
        shown = "?"
    shown = shown if len(shown) <= 60 else shown[:57] + "..."
    kind = type(value).__name__
    if ndim == 1:  # the points themselves are no (x, y) pairs
        return f"points must be (x, y) pairs of numbers: point {point} is {shown} ({kind})"
    return f"points must hold numbers: point {point} holds {shown} ({kind})"


_POINT_TYPES = {tuple, list}


def _flat_points(path: list[Any] | tuple[Any, ...]) -> np.ndarray | None:
    """A list or tuple of at least 2 points, each a tuple or list of two coordinates that numpy
    reads as integers or floats, as a float array (k, 2); None for anything else (numpy reads that
    as a whole, and says what is wrong with it).

    numpy reads the two axes (the points transposed by ``zip``, which also finds a point of
    another length) with the dtype it gives the nested list (the same elements), for about two
    thirds of the cost of the nested reading: a long path of tuples reads in less.
    """
    if len(path) < 2 or not set(map(type, path)) <= _POINT_TYPES:
        return None
    try:
        xs, ys = zip(*path, strict=True)
        axes = np.array((xs, ys))
    except Exception:  # a point of another length, a coordinate that is a sequence: numpy's reading says so
        return None
    if axes.ndim != 2 or axes.dtype.kind not in "iuf":
        return None
    return np.ascontiguousarray(axes.T, dtype=float)


_NUMBERS = (float, int)
"""Coordinate types a short path of plain Python points is read from directly (bool is not one)."""


def _plain_points(path: Any) -> list[Sequence[float]] | None:
    """A short list or tuple of (x, y) tuples or lists of finite Python floats or ints, as a list of
    (x, y) in floats (a point of two floats as it came: it is read at once, never kept); None for
    anything else (numpy reads that, and says what is wrong with it)."""
    if type(path) not in (list, tuple) or not 2 <= len(path) <= SMALL_PATH:
        return None
    listed: list[Sequence[float]] = []
    isfinite = math.isfinite
    for point in path:
        if type(point) not in (tuple, list) or len(point) != 2:
            return None
        x, y = point
        if type(x) is not float or type(y) is not float:
            if type(x) not in _NUMBERS or type(y) not in _NUMBERS:
                return None
            try:
                x, y = float(x), float(y)
            except OverflowError:  # an int beyond float's range: numpy's reading says so
                return None
            point = (x, y)
        if not (isfinite(x) and isfinite(y)):
            return None
        listed.append(point)
    return listed


def _all_finite(points: np.ndarray) -> bool:
    """True when every coordinate is finite (a short path checked in Python floats: cheaper)."""
    if len(points) <= SMALL_PATH:
        return all(map(math.isfinite, itertools.chain.from_iterable(points.tolist())))
    if math.isfinite(np.add.reduce(points.ravel())):  # an infinity or a NaN makes the sum one
        return True
    return bool(np.isfinite(points).all())  # a sum past float's range: each in turn


def _array_only(path: Any) -> bool:
    """True for an object numpy converts (it has ``__array__``) that cannot be iterated."""
    try:
        if not hasattr(path, "__array__"):
            return False
    except Exception:  # a __getattr__ that raises
        return False
    try:
        iter(path)
    except TypeError:
        return True
    except Exception:  # iter() itself failed: not merely "not iterable"
        return False
    return False


def is_empty(path: Any) -> bool:
    """True for None and for answers of length 0 (an empty list or array: no path found).

    An object that only converts to an array (see :func:`as_points`) has no length: :func:`examine`
    converts it first.
    """
    if path is None:
        return True
    try:
        return len(path) == 0
    except Exception:  # no length: judged as a path
        return False


def path_length(points: np.ndarray, steps: np.ndarray | None = None) -> float:
    """Length of the polyline through ``points`` (k, 2) (``steps``: its segments, when the caller has them)."""
    if steps is None:
        steps = points[1:] - points[:-1]  # np.diff's numbers, without its wrapper
    return float(np.add.reduce(np.hypot(steps[:, 0], steps[:, 1])))


SEGMENT_CHUNK = 2**16
"""Segments checked together by :func:`first_collision`, whatever the path's length."""
PAIR_CHUNK = 2**18
"""(segment, cell) pairs checked together by :func:`first_collision`: its memory is O(this)."""
DIRECT_PAIRS = 2**10
"""A path with at most this many (segment, obstacle) pairs is checked all at once (the usual case:
tens of segments, tens of obstacles), with the same floating-point operations per pair."""


def first_collision(
    points: np.ndarray, scenario: Scenario, steps: np.ndarray | None = None, *, within: bool = False
) -> tuple[int, tuple[int, int]] | None:
    """(segment index, obstacle cell) of the first segment passing strictly closer than r to a centre.

    The first segment in path order, and for it the first obstacle in row-major order. Exact
    segment-to-point distance, in bounded memory: segments go by chunks of :data:`SEGMENT_CHUNK`,
    (segment, cell) pairs by :data:`PAIR_CHUNK`.

    A circle lies inside its own cell, r + b from its border, so a segment only reaches the
    circles of the cells its bounding box overlaps (a cell index rounded the wrong way at a border
    only misses a cell whose centre is r + b away). Each segment is checked against the obstacles
    of a block of cells from its bounding box's lowest cell, as many rows and columns as the box
    spans rounded up to a power of two (at least 2, at most the grid's): 2 x 2 cells for most
    segments of a long path, the whole grid for a segment across it. Each (segment, obstacle) pair
    is computed with the same floating-point operations whichever block it is reached from.
    ``steps``: the segments, ``points[1:] - points[:-1]``, when the caller has them; ``within``:
    the caller has checked that every point lies in the region (to the tolerance), which lets a
    long path of short segments take :func:`_own_cells_first_collision`.
    """
    matrix = scenario.matrix
    count = np.count_nonzero(matrix)
    if not count:
        return None
    points = np.asarray(points, dtype=float)
    if len(points) <= SEGMENT_CHUNK + 1 and (len(points) - 1) * count > DIRECT_PAIRS:
        found = _own_cells_first_collision(points, scenario, steps) if within else False
        if found is not False:
            return found
        found = _quad_first_collision(points, scenario, steps)
        if found is not False:
            return found
    obstacles = scenario.workspace.centres[matrix]  # (n, 2), row-major
    if (len(points) - 1) * count <= DIRECT_PAIRS:  # a short path: every pair at once
        x, y = points[:-1, 0, None], points[:-1, 1, None]
        sx, sy = points[1:, 0, None] - x, points[1:, 1, None] - y
        hits = segments_enter(
            x,
            y,
            sx,
            sy,
            obstacles[None, :, 0],
            obstacles[None, :, 1],
            scenario.workspace.oracle_reach2,
        )
        struck = hits.any(axis=1)
        if not struck.any():
            return None
        segment = int(np.argmax(struck))
        i, j = np.argwhere(matrix)[int(np.argmax(hits[segment]))]
        return segment, (int(i), int(j))
    rows, cols = scenario.grid
    xmin, ymin = scenario.bounds[:2]
    bx, by = scenario.workspace.cell_size
    pad = scenario.robot_radius  # a disc robot reaches circles up to its radius beyond the box
    r2 = scenario.workspace.oracle_reach2
    # the grid, flat, with empty rows and columns past its last: any block from any cell fits in it
    width = 2 * cols - 1
    padded = np.zeros((2 * rows - 1, width, 3))
    padded[:rows, :cols, :2] = scenario.workspace.centres
    padded[:rows, :cols, 2] = matrix
    centre_x, centre_y = padded[..., 0].ravel(), padded[..., 1].ravel()
    held = padded[..., 2].ravel() > 0
    for first in range(0, len(points) - 1, SEGMENT_CHUNK):
        chunk = points[first : first + SEGMENT_CHUNK + 1]
        x, y = chunk[:-1, 0], chunk[:-1, 1]
        sx, sy = chunk[1:, 0] - x, chunk[1:, 1] - y
        col_low = cell_indices(np.minimum(x, chunk[1:, 0]) - pad, xmin, bx, cols)
        col_high = cell_indices(np.maximum(x, chunk[1:, 0]) + pad, xmin, bx, cols)
        row_low = cell_indices(np.minimum(y, chunk[1:, 1]) - pad, ymin, by, rows)
        row_high = cell_indices(np.maximum(y, chunk[1:, 1]) + pad, ymin, by, rows)
        lowest = row_low * width + col_low
        keys = _block_power(row_low, row_high) * 64 + _block_power(col_low, col_high)  # one per block shape
        hit: int | None = None
        for key in np.flatnonzero(np.bincount(keys)):
            members = np.flatnonzero(keys == key)
            if hit is not None:
                members = members[members < hit]  # only an earlier segment can come first
            block_rows, block_cols = min(2 ** int(key // 64), rows), min(2 ** int(key % 64), cols)
            block = (np.arange(block_rows)[:, None] * width + np.arange(block_cols)).ravel()  # row-major
            step = max(1, PAIR_CHUNK // len(block))
            for part in range(0, len(members), step):
                segments = members[part : part + step]
                candidates = lowest[segments, None] + block
                which, cell = np.nonzero(held[candidates])  # segment-major
                cells = candidates[which, cell]
                pairs = segments[which]
                hits = segments_enter(x[pairs], y[pairs], sx[pairs], sy[pairs], centre_x[cells], centre_y[cells], r2)
                if hits.any():
                    hit = int(pairs[np.argmax(hits)])
                    break
        if hit is not None:
            return first + hit, _first_obstacle(points, scenario, first + hit)
    return None


COLLISIONS_COUNTED = 50
""":func:`collisions` counts at most this many colliding segments (the first, in path order)."""


def collisions(
    points: np.ndarray, scenario: Scenario, limit: int = COLLISIONS_COUNTED
) -> tuple[int, tuple[int, tuple[int, int], float] | None]:
    """How many segments of ``points`` (k, 2) enter a circle (grown by the robot's radius), the
    first ``limit`` counted, and the deepest of those: (segment, cell, depth), None without one. The
    verdict names the first colliding segment, which may only graze its circle while a later one
    crosses another: a report for the failure says both. Each colliding segment is found by
    :func:`first_collision` on the rest of the path, its depth against every obstacle."""
    points = np.asarray(points, dtype=float)
    reach = scenario.radius + scenario.robot_radius
    if len(points) > SMALL_PATH and (at_once := _own_cells_collisions(points, scenario, limit, reach)) is not None:
        return at_once
    obstacles = scenario.workspace.centres[scenario.matrix]
    cells = np.argwhere(scenario.matrix)
    count, deepest, first = 0, None, 0
    while count < limit and len(points) - first >= 2:
        found = first_collision(points[first:], scenario)
        if found is None:
            break
        segment = first + found[0]
        (x1, y1), (x2, y2) = points[segment : segment + 2].tolist()
        gaps = segment_gaps2(x1, y1, x2 - x1, y2 - y1, obstacles[:, 0], obstacles[:, 1])
        nearest = int(np.argmin(gaps))
        entered = depth(reach, float(gaps[nearest]))
        if deepest is None or entered > deepest[2]:
            deepest = segment, (int(cells[nearest][0]), int(cells[nearest][1])), entered
        count += 1
        first = segment + 1
    return count, deepest


def _own_cells_collisions(
    points: np.ndarray, scenario: Scenario, limit: int, reach: float
) -> tuple[int, tuple[int, tuple[int, int], float] | None] | None:
    """:func:`collisions` in one pass for a path in the region whose segments are all shorter than
    :func:`_own_cells_reach`'s bound (a grid planner's long path): each segment can only enter
    the circles of its two ends' cells, so every (segment, end cell) pair is measured at once. None
    when the path does not qualify."""
    workspace = scenario.workspace
    limit2 = _own_cells_reach(workspace)
    steps = points[1:] - points[:-1]
    if not limit2 or not _in_region(points, workspace):
        return None
    if np.maximum.reduce(steps[:, 0] * steps[:, 0] + steps[:, 1] * steps[:, 1]) >= limit2:
        return None
    rows, cols = scenario.grid
    xmin, ymin = workspace.bounds[:2]
    bx, by = workspace.cell_size
    col = cell_indices(points[:, 0], xmin, bx, cols)
    row = cell_indices(points[:, 1], ymin, by, rows)
    held = scenario.matrix[row, col]
    segments = np.concatenate((np.flatnonzero(held[:-1]), np.flatnonzero(held[1:])))  # from a cell, into one
    ends = np.concatenate((np.flatnonzero(held[:-1]), np.flatnonzero(held[1:]) + 1))
    if not len(segments):
        return 0, None
    centres = workspace.centres[row[ends], col[ends]]
    x, y = points[segments, 0], points[segments, 1]
    gaps = segment_gaps2(x, y, steps[segments, 0], steps[segments, 1], centres[:, 0], centres[:, 1])
    entered = gaps < workspace.oracle_reach2
    if not entered.any():
        return 0, None
    colliding = np.unique(segments[entered])[:limit]
    counted = np.flatnonzero(entered & (segments <= colliding[-1]))
    flat = row[ends[counted]] * cols + col[ends[counted]]
    best = int(counted[np.lexsort((flat, segments[counted], gaps[counted]))[0]])  # as the loop: earliest, row-major
    cell = (int(row[ends[best]]), int(col[ends[best]]))
    return len(colliding), (int(segments[best]), cell, depth(reach, float(gaps[best])))


def _quad_first_collision(
    points: np.ndarray, scenario: Scenario, steps: np.ndarray | None = None
) -> tuple[int, tuple[int, int]] | None | Literal[False]:
    """:func:`first_collision` for a path whose every segment's box (grown by the robot's radius)
    spans at most 2 x 2 cells, the usual long path (a grid planner's): each segment against the
    obstacles of the 2 x 2 block from its box's lowest cell, in a few array operations on (pairs, 2)
    arrays. False when a segment spans more. ``steps``: the segments, ``points[1:] - points[:-1]``,
    when the caller has them.

    The grid is read flat with an empty row past its last, so a block from the last column takes
    the first cell of the next row: a circle the segment cannot reach, or one it enters, a
    collision all the same (the first segment that hits is the reference's).

    The box's lowest cell is the lower of its ends' cells (:func:`cell_indices` is monotone, and
    truncating toward zero then clipping at 0 is its floor then clip), so the cells are computed
    once per point: the same indices the generic scan finds. Each (segment, obstacle) pair takes
    :func:`segment_gaps2`'s floating-point operations (a zero-length segment's t is 0)."""
    workspace = scenario.workspace
    pad = scenario.robot_radius
    cols = scenario.grid[1]
    low_corner, sizes, counts, offsets, centres = _quad_grid(workspace)
    largest = np.maximum.reduce
    if pad == 0:
        low = _cells_of(points, low_corner, sizes, counts)
        if largest(np.abs(low[1:] - low[:-1]), axis=None) > 1:
            return False
        first = np.minimum(low[:-1], low[1:])  # (segments, 2): the box's lowest (col, row)
    else:
        low = _cells_of(points, low_corner, sizes, counts, -pad)
        high = _cells_of(points, low_corner, sizes, counts, pad)
        first = np.minimum(low[:-1], low[1:])
        if largest(np.maximum(high[:-1], high[1:]) - first, axis=None) > 1:
            return False
    held = np.zeros(len(centres), dtype=bool)
    cells = scenario.matrix.size
    held[:cells] = scenario.matrix.ravel()
    candidates = (first[:, 0] + first[:, 1] * cols)[:, None] + offsets  # flat cells, row-major in each block
    pair = held[candidates].ravel().nonzero()[0]  # segment-major
    if not len(pair):
        return None
    which = pair >> 2
    if steps is None:
        steps = points[1:] - points[:-1]
    start = _as_items(points)[which]  # a point as one complex item: a quick gather
    step = _as_items(steps)[which]
    length2 = step.real * step.real
    length2 += step.imag * step.imag
    hits = _pairs_enter(centres[candidates.ravel()[pair]] - start, step, length2, workspace.oracle_reach2)
    earliest = int(hits.argmax())
    if not hits[earliest]:
        return None
    segment = int(which[earliest])
    return segment, _first_obstacle(points, scenario, segment)


def _pairs_enter(away: np.ndarray, step: np.ndarray, length2: np.ndarray, reach2: float) -> np.ndarray:
    """True where a segment comes strictly closer than sqrt(reach2) to a centre, per (segment,
    centre) pair: ``away`` the centre minus the segment's start and ``step`` the segment, both as
    x + iy, ``length2`` the segment's squared length. :func:`segment_gaps2`'s floating-point
    operations, on the parts (a zero-length segment's t is 0)."""
    away_x, away_y, step_x, step_y = away.real, away.imag, step.real, step.imag
    dot = away_x * step_x
    dot += away_y * step_y
    if np.count_nonzero(length2) == len(length2):
        t = dot / length2
    else:  # a repeated point: its t is 0
        t = np.divide(dot, length2, out=np.zeros(len(dot)), where=length2 > 0)
    np.minimum(np.maximum(t, 0.0, out=t), 1.0, out=t)
    gap_x = away_x - t * step_x
    gap_y = away_y - t * step_y
    gap_x *= gap_x
    gap_y *= gap_y
    gap_x += gap_y
    hits: np.ndarray = gap_x < reach2
    return hits


def _first_obstacle(points: np.ndarray, scenario: Scenario, segment: int) -> tuple[int, int]:
    """The first obstacle cell, in row-major order, that segment ``segment`` of ``points`` enters."""
    workspace = scenario.workspace
    obstacles = workspace.centres[scenario.matrix]
    (x1, y1), (x2, y2) = points[segment], points[segment + 1]
    inside = segments_enter(x1, y1, x2 - x1, y2 - y1, obstacles[:, 0], obstacles[:, 1], workspace.oracle_reach2)
    i, j = np.argwhere(scenario.matrix)[np.argmax(inside)]
    return int(i), int(j)


def _own_cells_first_collision(
    points: np.ndarray, scenario: Scenario, steps: np.ndarray | None = None
) -> tuple[int, tuple[int, int]] | None | Literal[False]:
    """:func:`first_collision` for a path in the region whose segments are all shorter than
    :func:`_own_cells_reach`'s bound: each segment against the circles of its two ends' cells
    only, about two thirds of :func:`_quad_first_collision`'s work. False when a segment is
    longer, or the robot's reach leaves its cell.

    A circle (grown by the robot's radius) lies in its own cell; a segment whose ends both lie
    outside a cell and that comes within the reach of its centre crosses the cell's inscribed
    square through the disc, a chord at least 2 min(h, sqrt(2) h - reach) long (h the square's half
    side; the shortest cuts a corner across the diagonal). A shorter segment can only enter the
    circles of the cells its ends lie in. The bound keeps a margin for a point within a rounding
    (or the tolerance) of a border counted in the next cell. The pairs: :func:`_pairs_enter`."""
    workspace = scenario.workspace
    limit2 = _own_cells_reach(workspace)
    if not limit2:
        return False
    if steps is None:
        steps = points[1:] - points[:-1]
    squares = steps * steps
    length2 = squares[:, 0] + squares[:, 1]
    if np.maximum.reduce(length2) >= limit2:
        return False
    low, inverse_x, inverse_y, centres = _own_cells_grid(workspace)
    rows, cols = scenario.grid
    items = _as_items(points)
    offsets = (items - low).view(np.float64)  # x - xmin, y - ymin, in turn
    if inverse_x == inverse_y and rows == cols:  # square cells and grid: each step once on both axes
        cells = (offsets * inverse_x).astype(np.intp)  # toward zero: a point within the tolerance below is in cell 0
        np.minimum(cells, cols - 1, out=cells)  # a point on the upper border: the last cell's
        col, row = cells[0::2], cells[1::2] * cols
    else:
        col = (offsets[0::2] * inverse_x).astype(np.intp)
        row = (offsets[1::2] * inverse_y).astype(np.intp)
        np.minimum(col, cols - 1, out=col)
        np.minimum(row, rows - 1, out=row)
        row *= cols
    row += col  # each point's cell, flat
    occupied = scenario.matrix.ravel()[row].nonzero()[0]  # the points in an occupied cell
    if not len(occupied):
        return None
    segment = np.concatenate((occupied, occupied - 1))  # from it, into it: -1 and k - 1 clip to a real one
    near = centres[row[occupied]]
    away = np.concatenate((near, near))
    away -= items[:-1].take(segment, mode="clip")
    step = _as_items(steps).take(segment, mode="clip")
    hits = _pairs_enter(away, step, length2.take(segment, mode="clip"), workspace.oracle_reach2)
    if not hits.any():
        return None
    first = min(max(int(np.minimum.reduce(segment[hits])), 0), len(points) - 2)  # clipped as the pairs were
    return first, _first_obstacle(points, scenario, first)


OWN_CELLS_MARGIN = 1e-3
"""The share of the chord bound :func:`_own_cells_first_collision` keeps in hand, and the least
gap (as a share of the half side) between the reach and its cell's border it needs."""


@functools.lru_cache(maxsize=16)
def _own_cells_reach(workspace: Workspace) -> float:
    """The squared length a segment must stay under for :func:`_own_cells_first_collision`, or 0
    when the robot's reach comes too near its cell's border."""
    half = min(workspace.cell_size) / 2
    reach = math.sqrt(workspace.oracle_reach2)
    if reach >= half * (1 - OWN_CELLS_MARGIN):
        return 0.0
    chord = 2 * min(half, math.sqrt(2) * half - reach)
    limit = chord * (1 - OWN_CELLS_MARGIN) - 4 * workspace.tolerance
    return max(limit, 0.0) ** 2


@functools.lru_cache(maxsize=16)
def _own_cells_grid(workspace: Workspace) -> tuple[complex, float, float, np.ndarray]:
    """What :func:`_own_cells_first_collision` reads of a workspace: the low corner (as x + iy),
    the cells' inverse sizes, and the centres, flat in row-major order, as x + iy."""
    bx, by = workspace.cell_size
    centres = np.ascontiguousarray(workspace.centres).reshape(-1, 2).view(np.complex128).ravel()
    return complex(*workspace.bounds[:2]), 1.0 / bx, 1.0 / by, centres


def _as_items(points: np.ndarray) -> np.ndarray:
    """``points`` (k, 2) as k complex numbers, the same memory: a gather of rows in one step."""
    return np.ascontiguousarray(points).view(np.complex128).ravel()


def _cells_of(points: np.ndarray, low: complex, sizes: Any, counts: Any, shift: float = 0.0) -> np.ndarray:
    """The (col, row) of each of ``points`` (k, 2) moved by ``shift`` on both axes, ``low`` the
    region's low corner (as x + iy): the clipped floor of :func:`cell_indices`, as a clip at the
    last cell, a cast (toward zero) and a clip at 0. ``sizes`` and ``counts`` (the last col, row):
    arrays, or floats for square cells and grids, which go as one flat array."""
    items = _as_items(points)
    if shift:
        items = items + complex(shift, shift)
    offsets = (items - low).view(np.float64)  # a complex sum or difference is per part
    quotients = offsets / sizes if isinstance(sizes, float) else offsets.reshape(-1, 2) / sizes
    np.minimum(quotients, counts, out=quotients)
    cells: np.ndarray = np.maximum(quotients.astype(np.intp), 0).reshape(-1, 2)
    return cells


@functools.lru_cache(maxsize=16)
def _quad_grid(workspace: Workspace) -> tuple[Any, ...]:
    """What :func:`_quad_first_collision` reads of a workspace: the (x, y) low corner (as x + iy),
    the cell size and the last (col, row) (floats for square cells and grids), the 2 x 2 block's
    offsets in the flat grid and the centres, flat, as x + iy, with an empty row past the last."""
    rows, cols = workspace.grid
    (bx, by) = workspace.cell_size
    square = bx == by and rows == cols
    centres = np.zeros(rows * cols + cols + 1, dtype=np.complex128)
    centres[: rows * cols] = np.ascontiguousarray(workspace.centres).reshape(-1, 2).view(np.complex128).ravel()
    return (
        complex(*workspace.bounds[:2]),
        float(bx) if square else np.array([bx, by], dtype=float),
        float(cols - 1) if square else np.array([cols - 1, rows - 1], dtype=float),
        np.array([0, 1, cols, cols + 1]),
        centres,
    )


def _block_power(low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """The least p >= 1 with 2**p cells from ``low`` reaching ``high`` (cell indices, high >= low)."""
    power: np.ndarray = np.maximum(np.frexp(high - low)[1], 1)  # the bit length of high - low
    return power


def judge(
    path: Any,
    scenario: Scenario,
    budget: float,
    *,
    traceback: str | None = None,
    ratio: float | None = None,
    optimum: bool = False,
) -> Verdict:
    """The verdict on ``path`` (the planner's answer) for ``scenario`` under ``budget`` (and
    ``ratio``, a bound relative to the layout's shortest path for the robot; with ``optimum`` the
    verdict carries that length even when no ratio needs it).

    Pass ``traceback`` when the planner raised instead of answering.
    """
    return examine(path, scenario, budget, traceback=traceback, ratio=ratio, optimum=optimum)[0]


def examine(
    path: Any,
    scenario: Scenario,
    budget: float,
    *,
    traceback: str | None = None,
    ratio: float | None = None,
    optimum: bool = False,
) -> tuple[Verdict, np.ndarray | None]:
    """Like :func:`judge`, also returning the path as a float array (k, 2) when it is well formed."""
    if traceback is not None:
        last = traceback.strip().splitlines()[-1] if traceback.strip() else "exception"
        origin = error_origin(traceback)
        return Verdict("error", detail=f"the planner raised {last}", traceback=traceback, origin=origin), None
    if type(path) not in (list, tuple) and not isinstance(path, np.ndarray) and _array_only(path):
        try:
            path = np.asarray(path)  # once: is_empty and as_points read the array
        except Exception:
            pass  # as_points says why
    if is_empty(path):
        return no_path(scenario), None
    listed = _plain_points(path)
    if listed is not None:  # the usual short answer: read without numpy's checks, the same floats
        points = np.array(listed)
        verdict = _judge_points(points, scenario, budget, listed)
    elif (read := _quick_points(path)) is not None and _in_region(read, scenario.workspace):
        points = read  # a grid planner's usual answer: no bounds scan, finiteness check or error state
        verdict = _judge_points(points, scenario, budget, within=True)
    else:
        with np.errstate(all="ignore"):  # coordinates near float's limits overflow to inf: no warning
            read, reason = finite_points(read) if read is not None else _numpy_finite_points(path)
            if read is None:
                return Verdict("invalid", detail=reason), None
            points = read
            verdict = _judge_points(points, scenario, budget)
    if verdict.kind in SCORED_KINDS and (ratio is not None or optimum):
        verdict = against_optimum(verdict, scenario, budget, ratio)
    return verdict, points


_FRAME = re.compile(r'^  File "(.*)", line (\d+)')


def error_origin(traceback: str) -> str | None:
    """``Type at file:line`` of a formatted traceback: the last exception's type (its first line
    that is not indented, after the innermost frame) and that frame's file and line; None when the
    text names no frame."""
    lines = traceback.splitlines()
    frames = [index for index, line in enumerate(lines) if _FRAME.match(line)]
    if not frames:
        return None
    found = _FRAME.match(lines[frames[-1]])
    assert found is not None
    raised = next((line for line in lines[frames[-1] + 1 :] if line and not line[0].isspace()), "")
    name = raised.split(":", 1)[0].strip() or "an exception"
    return f"{name} at {found.group(1)}:{found.group(2)}"


def _quick_points(path: Any) -> np.ndarray | None:
    """The answer as a float array (k, 2) of the oracle's own when numpy reads it in one step: a
    copy of a float array longer than :data:`SMALL_PATH` (the planner may change its own later), or
    a list or tuple of (x, y) tuples or lists (:func:`_flat_points`); None for anything else. Its
    coordinates may still be infinite or NaN."""
    if type(path) in (list, tuple):
        return _flat_points(path)
    return path.copy() if _long_float_array(path) else None


def _long_float_array(path: Any) -> bool:
    """True for a float array (k, 2) longer than :data:`SMALL_PATH`."""
    return (
        type(path) is np.ndarray
        and path.dtype == np.float64
        and path.ndim == 2
        and path.shape[1] == 2
        and len(path) > SMALL_PATH
    )


def _in_region(points: np.ndarray, workspace: Workspace) -> bool:
    """True when every point of ``points`` (k, 2) lies in the region to the tolerance (so it is
    finite: a NaN fails every comparison), on a region whose coordinates cannot overflow the
    oracle's arithmetic. A region with the same bounds on both axes takes two reductions."""
    limits = _region_limits(workspace)
    return limits is not None and _within(points, *limits)


def _within(points: np.ndarray, low_x: float, low_y: float, high_x: float, high_y: float) -> bool:
    """True when every point of ``points`` (k, 2) lies in [low_x, high_x] x [low_y, high_y] (False
    for a NaN): the extremes of each axis, or of all the coordinates when both axes' limits agree."""
    lowest, highest = np.minimum.reduce, np.maximum.reduce  # the ufuncs: no Python wrapper on the way
    if low_x == low_y and high_x == high_y:
        flat = points.ravel()
        return bool(low_x <= lowest(flat) and highest(flat) <= high_x)
    xs, ys = points[:, 0], points[:, 1]
    return bool(low_x <= lowest(xs) and highest(xs) <= high_x and low_y <= lowest(ys) and highest(ys) <= high_y)


REGION_SCALE = 1e100
"""Regions whose coordinates stay below this (in absolute value) are judged without numpy's error
state set: squares and sums of their differences cannot overflow."""


@functools.lru_cache(maxsize=16)
def _region_limits(workspace: Workspace) -> tuple[float, float, float, float] | None:
    """The region grown by the tolerance, as (xmin, ymin, xmax, ymax), or None past :data:`REGION_SCALE`."""
    xmin, ymin, xmax, ymax = workspace.bounds
    if max(map(abs, workspace.bounds)) >= REGION_SCALE:
        return None
    tolerance = workspace.tolerance
    return xmin - tolerance, ymin - tolerance, xmax + tolerance, ymax + tolerance


def no_path(scenario: Scenario) -> Verdict:
    """The verdict on a planner that found no path: ``unsolvable`` when none exists for the robot
    (the right answer), else ``no_path``, naming the shortest path's length."""
    best = scenario.shortest_path()
    if best is None:
        robot = f"a robot of radius {scenario.robot_radius:g}" if scenario.robot_radius else "a point robot"
        return Verdict("unsolvable", detail=f"no path exists for {robot}: the planner rightly found none")
    return Verdict(
        "no_path",
        detail=f"the planner found no path, but one of length {best.length:.4f} exists",
        optimum=best.length,
    )


def length_verdict(length: float, budget: float, ratio: float | None, optimum: float | None) -> Verdict:
    """A collision-free path of ``length`` against ``budget`` and, with ``ratio``, ``ratio`` x the
    layout's ``optimum``: ``budget``, ``suboptimal`` or ``ok``, in that order."""
    if length > budget:
        return Verdict("budget", length, f"path length {length:.4f} > budget {_g(budget)}", optimum=optimum)
    if ratio is not None and optimum is not None:
        bound = ratio * optimum
        if length > bound * (1 + RATIO_TOLERANCE):
            detail = f"path length {length:.4f} > {ratio:g} x optimum {optimum:.4f} = {bound:.4f}"
            return Verdict("suboptimal", length, detail, optimum=optimum)
        detail = f"path length {length:.4f} <= budget {_g(budget)} and <= {ratio:g} x optimum {optimum:.4f}"
        return Verdict("ok", length, detail, optimum=optimum)
    return Verdict("ok", length, f"path length {length:.4f} <= budget {_g(budget)}", optimum=optimum)


@functools.lru_cache(maxsize=64)
def _g(value: float) -> str:
    """``f"{value:g}"``, kept: a campaign formats its one budget once per scenario."""
    return f"{value:g}"


RATIO_TOLERANCE = 3e-5
"""A path within this relative amount above ``ratio`` x optimum is not ``suboptimal``: the optimum
is exact up to floating point, and ``scenario.shortest_path().points`` draws each arc as a
polygon about a circle a hair larger, at most :data:`~pytest_drt.optimal.ARC_STEP` (1 degree) a
side, so it is longer by at most tan(step / 2) / (step / 2) - 1 = 2.54e-5 of its arcs' length
(about 1e-6 of the whole on the default grid, where arcs are short; up to 2.5e-5 where arcs make
most of the path, a 2 x 2 grid of circles of radius 22.5). With ``ratio=1`` the optimum's own
polyline passes on every grid."""


def against_optimum(verdict: Verdict, scenario: Scenario, budget: float, ratio: float | None) -> Verdict:
    """A ``budget`` or ``ok`` verdict judged again with the layout's shortest path for the robot."""
    best = scenario.shortest_path()
    length = verdict.length
    assert length is not None
    return length_verdict(length, budget, ratio, None if best is None else best.length)


SMALL_PATH = 64
"""Paths of at most this many points are judged with Python floats (a numpy call costs more than
the arithmetic of a few segments); longer ones with numpy, in bounded memory. Both compute each
(segment, obstacle) distance with the same floating-point operations; the length of a short path
is ``math.fsum`` of the segments' ``math.hypot`` (correctly rounded)."""


def _small_first_collision(
    points: list[Sequence[float]], scenario: Scenario
) -> tuple[int, tuple[int, int], float] | None:
    """:func:`first_collision` for a short path given as Python floats, with the squared distance
    from the centre to the segment: each segment in turn, :func:`~pytest_drt.geometry.first_entered`."""
    layout = scenario.layout
    r2 = scenario.workspace.oracle_reach2
    x2, y2 = points[0]
    for segment in range(len(points) - 1):
        x1, y1 = x2, y2
        x2, y2 = points[segment + 1]
        hit = first_entered(x1, y1, x2, y2, layout, r2)
        if hit is not None:
            return segment, (hit[0], hit[1]), hit[2]
    return None


def _looks_like_cells(points: np.ndarray) -> bool:
    """True for at least 3 points of whole numbers, each a step of at most 1 on each axis from the
    last: a grid path's (row, col) cells, not a path of points that happen to be whole."""
    if len(points) < 3 or np.mod(points, 1.0).any():
        return False
    with np.errstate(over="ignore"):  # coordinates near float's limits: their steps are no grid's
        return bool((np.abs(points[1:] - points[:-1]) <= 1).all())


CELLS_HINT = (
    "every coordinate is a whole number: grid cells (row, col)? scenario.occupancy(resolution).path(cells) "
    "turns cells into points"
)
"""Said after an ``endpoints`` verdict on a path that looks like grid cells (:func:`_looks_like_cells`)."""


def _judge_points(
    points: np.ndarray,
    scenario: Scenario,
    budget: float,
    listed: list[Sequence[float]] | None = None,
    *,
    within: bool = False,
) -> Verdict:
    """Endpoints, bounds, collision, budget, in that order, for a well-formed path (k, 2)
    (``listed``: the same points as lists of floats, when the caller has them; ``within``: the
    caller found every point in the region, :func:`_in_region`)."""
    if listed is None and len(points) <= SMALL_PATH:
        listed = points.tolist()
    if listed is not None:
        try:
            length = math.fsum(map(math.dist, listed, listed[1:]))  # the bits of hypot(x2 - x1, y2 - y1)
        except OverflowError:  # finite steps whose sum passes float's range (a path far outside)
            length = math.inf
        steps = None
    else:
        steps = points[1:] - points[:-1]
        length = path_length(points, steps)
    known = None if length == math.inf else length  # a path far outside the region has no length in floats
    rows: Any = points if listed is None else listed  # the same numbers; Python floats read faster
    tolerance = scenario.workspace.tolerance
    first, last = (listed[0], listed[-1]) if listed is not None else (points[0].tolist(), points[-1].tolist())
    start, goal = scenario.start, scenario.goal
    if math.dist(first, start) > tolerance or math.dist(last, goal) > tolerance:
        for end, name, point in ((start, "start", first), (goal, "goal", last)):
            miss = math.dist(point, end)
            if miss > tolerance:
                where = "first" if name == "start" else "last"
                detail = f"the {where} point {_fmt(point)} is {miss:.6g} from the {name} {_fmt(end)}"
                if _looks_like_cells(points):  # a usual slip: a grid planner's cells returned as they are
                    detail += f" ({CELLS_HINT})"
                return Verdict("endpoints", known, detail)
    row = None if within else _first_outside(points, listed, scenario.bounds, tolerance)
    if row is not None:
        return Verdict(
            "bounds", known, f"point {row} {_fmt(rows[row])} lies outside the region {scenario.bounds}", point=row
        )
    hit: tuple[int, tuple[int, int], float] | None = None
    if listed is None:
        found = first_collision(points, scenario, steps, within=True)
        if found is not None:
            segment, cell = found
            (x1, y1), (x2, y2) = points[segment : segment + 2].tolist()
            xs, ys = scenario.workspace.centre_axes
            cx, cy = xs[cell[1]], ys[cell[0]]
            hit = segment, cell, segment_gap2(x1, y1, x2, y2, cx, cy)  # the bits the scalar check finds
    else:
        hit = _small_first_collision(listed, scenario)
    if hit is not None:
        segment, cell, gap2 = hit
        centre = scenario.workspace.centre(*cell)
        robot = scenario.robot_radius
        radius = f"radius {scenario.radius:.4g}" + (f" + robot radius {robot:g}" if robot else "")
        deep = depth(scenario.radius + robot, gap2)
        count, deepest = collisions(points, scenario)
        return Verdict(
            "collision",
            length,
            f"segment {segment} {_fmt(rows[segment])} -> {_fmt(rows[segment + 1])} enters the obstacle"
            f" of cell {cell} (centre {_fmt(centre)}, {radius}) by {deep:.3g}",
            segment=segment,
            cell=cell,
            depth=deep,
            colliding=count,
            deepest=deepest,
        )
    return length_verdict(length, budget, None, None)


def _first_outside(
    points: np.ndarray, listed: list[Sequence[float]] | None, bounds: tuple[float, ...], tolerance: float
) -> int | None:
    """The index of the first point outside the region (by more than ``tolerance``), or None."""
    xmin, ymin, xmax, ymax = bounds
    low_x, low_y, high_x, high_y = xmin - tolerance, ymin - tolerance, xmax + tolerance, ymax + tolerance
    if listed is not None:
        for row, (x, y) in enumerate(listed):
            if not (low_x <= x <= high_x and low_y <= y <= high_y):
                return row
        return None
    if _within(points, low_x, low_y, high_x, high_y):
        return None
    xs, ys = points[:, 0], points[:, 1]
    outside = (xs < low_x) | (xs > high_x) | (ys < low_y) | (ys > high_y)
    return int(np.argmax(outside))


def _fmt(point: Any) -> str:
    return f"({float(point[0]):.4g}, {float(point[1]):.4g})"
