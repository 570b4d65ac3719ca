"""The exact shortest collision-free path of a disc robot among a scenario's circles.

:func:`shortest_path` answers for a robot of radius ``robot_radius`` whose centre stays in the
closed region and keeps at least R = r + ``robot_radius`` from every obstacle's centre (touching
allowed): the centre moves among the *inflated* circles of radius R.

**Method.** The tangent (bitangent) visibility graph of the inflated circles. Its nodes are the
start, the goal and tangent points on the circles; its edges are

* free tangent segments: from the start and the goal to the two tangent points of each circle,
  and between each pair of circles their two outer and (when the circles do not overlap) two
  inner bitangents. A segment is blocked when it passes closer than R - ``TOLERANCE`` x r to a
  centre (exact segment-to-point distance). Three vectorised steps decide, each only dropping
  segments that are blocked: the *shadows* (a segment leaving a circle in a direction in which a
  neighbour two cells away or nearer blocks every tangent ray, a table of direction bins per
  circle, :meth:`_Solver._shadows`), a *quick rejection* while many remain (the circle of the cell
  under points one cell apart along each segment), then the *exact pass*: every circle whose cell
  overlaps the segment's bounding box grown by R (no other circle can reach the segment);
* arcs between consecutive tangent points around one circle, of length R x angle, when no part
  of the arc is covered by another inflated circle or lies outside the region.

Dijkstra's algorithm (:func:`scipy.sparse.csgraph.dijkstra`) on this graph gives the geodesic: a
shortest path among convex obstacles is straight except where it wraps an obstacle's boundary,
so it is made of tangent segments and arcs, and every path of the graph is collision-free. When
the straight segment from start to goal is free, it is the answer without a graph.

**Edge cases.**

* *Overlapping inflated circles* (``robot_radius`` > b makes neighbours overlap): each circle's
  boundary is cut into free intervals, the complement of the open arcs inside another inflated
  circle; only consecutive tangent points within one free interval are joined by an arc, so no
  arc runs through another circle. Two overlapping circles have no inner bitangents. Circles that
  merely touch (within the tolerance) have a single inner bitangent, of length 0, through the
  point where they touch: a path may squeeze through it.
* *The region's edges.* The region is convex, so a segment whose ends lie in it stays in it:
  tangent points outside the region (by more than the tolerance) are dropped with their segments
  (this only prunes: such a point could only be left along an arc outside the region), and the
  arcs of a circle that crosses an edge are cut there like the arcs inside another circle. The
  free space is bounded by the region's straight edges and the circles' arcs; where an edge
  meets a circle, or at a corner of the region, the free space's angle is below 180 degrees, and
  a shortest path never bends at such a point (cutting the corner is shorter and stays free). So
  a shortest path bends only around circles, never at the boundary, and needs no node on it (nor
  a segment along an edge: any straight piece of it is a tangent segment); a circle crossing an
  edge can still close a corridor, which the cut arcs express: the goal is then unreachable and
  the answer is None.
* *Enclosed or blocked ends.* A start or goal outside the closed region, or strictly closer than
  R - tolerance to a centre, has no path (None); an end walled off by circles (and the region's
  edges) has no path in the graph (None). An end on an inflated circle (within the tolerance)
  has both of its tangent points at itself.

**The points.** :attr:`ShortestPath.points` is a polyline that itself keeps out of every inflated
circle: every point of the geodesic on a circle is drawn ``DRAW_MARGIN`` x R further out (less at
the ends of a very short segment, none where that would come closer than R to another circle),
and each arc as the tangent lines of that slightly larger circle at angles at most ``ARC_STEP``
apart (polygon vertices on a circle of radius R' / cos(step / 2)), so each chord touches the
circle or passes outside it. The tangency angles include every multiple of 90 degrees an arc passes, so the
drawn arc stays in the arc's bounding box, that is in the region (points are finally clipped to
the region, which moves them by rounding only). Its length is a little above :attr:`length`:
by at most tan(ARC_STEP / 2) / (ARC_STEP / 2) - 1 = 2.54e-5 of the arcs' length, plus the margin.

Results are cached per layout (workspace, obstacle cells, robot radius) by an LRU cache of
``CACHE_SIZE`` entries. Time and memory grow with the number of pairs of circles (four candidate
bitangents each): ``benchmarks/optimal.py`` measures a few milliseconds per layout on 9 x 9 at
density 0.5, some 30 on 20 x 20, about 0.4 s on 40 x 40.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from numbers import Real
from typing import TYPE_CHECKING

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from .settings import Point

if TYPE_CHECKING:
    from .scenario import Cell, Scenario, Workspace

__all__ = ["ARC_STEP", "DRAW_MARGIN", "TOLERANCE", "ShortestPath", "shortest_path"]

TOLERANCE = 1e-9
"""The touching tolerance, a fraction of r: a segment blocks on a circle only when it passes
closer than R - TOLERANCE x r to its centre; circles overlap only when their centres lie closer
than 2 R - TOLERANCE x r; an end within the tolerance of an inflated circle lies on it."""

DRAW_MARGIN = 2e-9
"""How much further out than R the drawn points of the geodesic lie on a circle, a fraction of R:
above the tolerance, so a segment that grazes a third circle within the tolerance keeps out of it
once drawn, and far above rounding, so even an exact test (no touching tolerance) passes the drawn
polyline. Where the margin would bring the polyline closer than R to another circle (one that
touches the path: inflated neighbours touch when robot_radius = b), the path is drawn on the
circles instead, touching them within rounding."""

ARC_STEP = math.radians(1.0)
"""The largest angle between two tangency points of a drawn arc."""

CACHE_SIZE = 1024
"""How many layouts' answers :func:`shortest_path` keeps."""

_ANGLE_SLACK = 1e-12
"""Radians by which a covered arc is shrunk at each end before tangent points are tested against
it: absorbs the rounding of angles computed by different formulas."""

_TAU = 2 * math.pi

_NEIGHBOURS = 2
"""How many cells across the shadows of a circle's neighbours reach (see :meth:`_Solver._shadows`)."""

_QUICK_CELLS = 6
_QUICK_FLOOR = 30000
"""The exact segment test looks at every cell a segment's grown box overlaps; a quick rejection
runs first while that is more than _QUICK_CELLS per segment plus _QUICK_FLOOR cells."""

_DIRECT_PAIRS = 1 << 15
"""A drawn polyline with at most this many (segment, circle) pairs is checked all at once."""

_BINS = 256
"""Direction bins of the shadow tables."""

_SHADOW_SLACK = 1e-9
"""Radians by which a shadow is shrunk at each end before its bins are marked: above the rounding
of the directions that look it up."""


@dataclass(frozen=True)
class ShortestPath:
    """The shortest collision-free path of a disc robot from the start to the goal."""

    length: float
    """The exact geodesic length: tangent segments plus arcs along the inflated circles."""
    points: tuple[Point, ...]
    """A polyline from start to goal that keeps out of every inflated circle (arcs drawn as
    chords outside them); its length is at least :attr:`length` and exceeds it by at most 2.54e-5
    of the arcs' length."""


def shortest_path(scenario: Scenario, robot_radius: float = 0.0) -> ShortestPath | None:
    """The exact shortest path from ``scenario.start`` to ``scenario.goal`` for a disc robot of
    radius ``robot_radius`` (the robot's centre stays in the closed region and at least r +
    ``robot_radius`` from every obstacle's centre), or None when there is none.

    Cached per layout: the same workspace, obstacle cells and radius give the same object.
    Raises ValueError for a ``robot_radius`` that is not a finite number >= 0.
    """
    if isinstance(robot_radius, bool) or not isinstance(robot_radius, Real) or not 0 <= robot_radius < math.inf:
        raise ValueError(f"robot_radius={robot_radius!r} is not allowed: it must be a finite number >= 0")
    return _solve(scenario.workspace, scenario.cells, float(robot_radius))


@functools.lru_cache(maxsize=CACHE_SIZE)
def _solve(workspace: Workspace, cells: tuple[Cell, ...], robot_radius: float) -> ShortestPath | None:
    return _Solver(workspace, cells, robot_radius).solve()


@functools.cache
def _sample_order(most: int) -> np.ndarray:
    """Array (most + 1, most): row m lists the samples 0..m-1 of a segment in the order the first
    pass looks at them, then -1: inwards from both ends alternately, the two nearest the ends
    (usually over the segment's own circles) last."""
    order = np.full((most + 1, most), -1, dtype=np.intp)
    for m in range(1, most + 1):
        inner = list(range(1, m - 1))
        sequence = [inner[k // 2] if k % 2 == 0 else inner[-1 - k // 2] for k in range(len(inner))]
        sequence += [0, m - 1] if m > 1 else [0]
        order[m, :m] = sequence
    order.flags.writeable = False
    return order


class _Solver:
    """One layout's visibility graph, built and searched once."""

    def __init__(self, workspace: Workspace, cells: tuple[Cell, ...], robot_radius: float) -> None:
        self.bounds = workspace.bounds
        self.rows, self.cols = workspace.grid
        self.bx, self.by = workspace.cell_size
        self.tol = TOLERANCE * workspace.radius
        self.reach = workspace.radius + robot_radius
        blocked = self.reach - self.tol
        self.reach2 = blocked * blocked
        self.start = workspace.start
        self.goal = workspace.goal
        self.index = np.full(self.rows * self.cols, -1, dtype=np.intp)
        """The circle of each cell, row-major (-1: none)."""
        if cells:
            rows, cols = np.array(cells, dtype=np.intp).T
            centres = workspace.centres[rows, cols]
            self.index[rows * self.cols + cols] = np.arange(len(cells))
        else:
            rows = cols = np.zeros(0, dtype=np.intp)
            centres = np.zeros((0, 2))
        self.cell_rows, self.cell_cols = rows, cols
        self.cx = np.ascontiguousarray(centres[:, 0])
        self.cy = np.ascontiguousarray(centres[:, 1])

    @functools.cached_property
    def _pairs(self) -> tuple[np.ndarray, ...]:
        """Every pair of circles i < j: (i, j, dx, dy, distance) from i's centre to j's."""
        first, second = np.triu_indices(len(self.cx), 1)
        dx, dy = self.cx[second] - self.cx[first], self.cy[second] - self.cy[first]
        return first, second, dx, dy, np.sqrt(dx * dx + dy * dy)

    def solve(self) -> ShortestPath | None:
        for x, y in (self.start, self.goal):
            xmin, ymin, xmax, ymax = self.bounds
            if not (xmin <= x <= xmax and ymin <= y <= ymax):
                return None
            dx, dy = self.cx - x, self.cy - y
            if (dx * dx + dy * dy < self.reach2).any():
                return None
        (x0, y0), (x1, y1) = self.start, self.goal
        ox, oy, sx, sy = self.cx - x0, self.cy - y0, x1 - x0, y1 - y0
        t = np.clip((ox * sx + oy * sy) / max(sx * sx + sy * sy, 1e-300), 0.0, 1.0)
        gx, gy = ox - t * sx, oy - t * sy
        if not (gx * gx + gy * gy < self.reach2).any():
            return ShortestPath(math.dist(self.start, self.goal), (self.start, self.goal))
        return self._search()

    # candidate segments

    def _segments(self) -> tuple[np.ndarray, ...]:
        """Every tangent segment as (px, py, qx, qy, circle at P, circle at Q); circle -1 is the
        start and -2 the goal (always at P)."""
        cx, cy, reach = self.cx, self.cy, self.reach
        n = len(cx)
        parts: list[tuple[np.ndarray, ...]] = []
        everyone = np.arange(n)
        for code, (x, y) in ((-1, self.start), (-2, self.goal)):
            ax, ay = x - cx, y - cy
            distance = np.sqrt(ax * ax + ay * ay)
            cos = np.minimum(reach / distance, 1.0)
            sin = np.sqrt(1.0 - cos * cos)
            ux, uy = ax / distance, ay / distance
            # the tangent points: the direction to the end turned by +-acos(R / d)
            along_x, along_y, across_x, across_y = ux * cos, uy * cos, -uy * sin, ux * sin
            tx = np.concatenate([cx + reach * (along_x + across_x), cx + reach * (along_x - across_x)])
            ty = np.concatenate([cy + reach * (along_y + across_y), cy + reach * (along_y - across_y)])
            circle = np.concatenate([everyone, everyone])
            parts.append((np.full(2 * n, x), np.full(2 * n, y), tx, ty, np.full(2 * n, code), circle))
        first, second, dx, dy, distance = self._pairs
        ux, uy = dx / distance, dy / distance
        theta = np.arctan2(dy, dx)
        apart = np.flatnonzero(distance >= 2 * reach - self.tol)
        cos = np.minimum(2 * reach / distance[apart], 1.0)
        sin = np.sqrt(1.0 - cos * cos)
        beta = np.arctan2(sin, cos)
        to, at, towards = first[apart], second[apart], theta[apart]
        quarter = math.pi / 2
        # outer bitangents: the centres moved by R to the left (+) or right (-) of A -> B; inner ones
        # touch A at R (u cos + turn(u) sin) and B at -R (u cos + turn(u) sin), the direction to B
        # turned by +-acos(2R / D). Each as: circles, the directions leaving A and B, their sides.
        kinds = (
            (first, second, theta, 0, theta + math.pi, 1, distance),
            (first, second, theta, 1, theta + math.pi, 0, distance),
            (to, at, towards + beta - quarter, 0, towards + beta + quarter, 0, distance[apart] * sin),
            (to, at, towards - beta + quarter, 1, towards - beta - quarter, 1, distance[apart] * sin),
        )
        kept = self._unshaded(kinds)
        one_x, one_y = reach * (ux[apart] * cos - uy[apart] * sin), reach * (uy[apart] * cos + ux[apart] * sin)
        two_x, two_y = reach * (ux[apart] * cos + uy[apart] * sin), reach * (uy[apart] * cos - ux[apart] * sin)
        side_x, side_y = -uy * reach, ux * reach
        for free, a, b, offset_x, offset_y, mirror in (
            (kept[0], first, second, side_x, side_y, 1.0),
            (kept[1], first, second, -side_x, -side_y, 1.0),
            (kept[2], to, at, one_x, one_y, -1.0),
            (kept[3], to, at, two_x, two_y, -1.0),
        ):
            a, b, offset_x, offset_y = a[free], b[free], offset_x[free], offset_y[free]
            parts.append(
                (cx[a] + offset_x, cy[a] + offset_y, cx[b] + mirror * offset_x, cy[b] + mirror * offset_y, a, b)
            )
        return tuple(np.concatenate([part[k] for part in parts]) for k in range(6))

    def _unshaded(
        self, kinds: tuple[tuple[np.ndarray, np.ndarray, np.ndarray, int, np.ndarray, int, np.ndarray], ...]
    ) -> list[np.ndarray]:
        """Per kind of tangent segment (circles a and b, the direction leaving a and a's side: 0 a on
        the segment's right, 1 on its left, the same for b, the length), which segments lie in the
        shadow of a neighbour at neither end (:meth:`_shadows`; only segments at least
        :attr:`_shadow_reach` long are looked up)."""
        kept = [np.ones(len(kind[0]), dtype=bool) for kind in kinds]
        far = [np.flatnonzero(kind[6] >= self._shadow_reach) for kind in kinds]
        groups, angles = [], []
        for (a, b, angle_a, side_a, angle_b, side_b, _), some in zip(kinds, far):
            groups += [2 * a[some] + side_a, 2 * b[some] + side_b]
            angles += [angle_a[some], angle_b[some]]
        bins = np.minimum((np.mod(np.concatenate(angles), _TAU) * (_BINS / _TAU)).astype(np.intp), _BINS - 1)
        shaded = self._shadows[np.concatenate(groups) * _BINS + bins]
        begin = 0
        for free, some in zip(kept, far):
            count = len(some)
            free[some] = ~(shaded[begin : begin + count] | shaded[begin + count : begin + 2 * count])
            begin += 2 * count
        return kept

    @functools.cached_property
    def _shadow_reach(self) -> float:
        """The farthest neighbour the shadows look at: two cells across and two up."""
        return math.hypot(_NEIGHBOURS * self.bx, _NEIGHBOURS * self.by)

    @functools.cached_property
    def _shadows(self) -> np.ndarray:
        """Per circle and side (row 2 x circle + side), per bin of :data:`_BINS` directions: True
        when every tangent ray leaving the circle in a direction of the bin, with the circle on that
        side (0: its right, 1: its left), enters a neighbour's circle within :attr:`_shadow_reach`.

        A ray tangent to circle A in direction phi, A on its right, runs along A's centre line moved
        R to the left. A circle C at distance d and direction psi from A's centre lies at h = d sin
        (psi - phi) to the left of that centre line and in front of A when cos(psi - phi) > 0; the
        ray enters C's inflated circle, before the ray has gone d, exactly when tolerance < h < 2R -
        tolerance: for psi - phi between asin(tolerance / d) and asin((2R - tolerance) / d) (at most
        90 degrees). Mirrored for A on the left. A segment at least :attr:`_shadow_reach` long whose
        direction lies in such a shadow at either end is blocked."""
        k = _NEIGHBOURS
        di, dj, first, last = _shadow_bins(self.bx, self.by, self.reach, self.tol)
        padded = np.full((self.rows + 2 * k, self.cols + 2 * k), -1, dtype=np.intp)
        padded[k:-k, k:-k] = self.index.reshape(self.rows, self.cols)
        held = padded[self.cell_rows[:, None] + (di + k), self.cell_cols[:, None] + (dj + k)] >= 0
        circle, which = np.nonzero(held)
        side = np.concatenate([np.zeros(len(which), dtype=np.intp), np.ones(len(which), dtype=np.intp)])
        which = np.concatenate([which, which])
        groups = 2 * np.concatenate([circle, circle]) + side
        first, last = first[side, which], last[side, which]
        whole = last >= first  # a shadow narrower than a bin marks none
        groups, first, last = groups[whole], first[whole], last[whole]
        span = 2 * _BINS + 2
        size = 2 * len(self.cx) * span
        steps = np.bincount(groups * span + first, minlength=size) - np.bincount(
            groups * span + last + 1, minlength=size
        )
        covered = np.cumsum(steps.reshape(-1, span), axis=1) > 0
        table: np.ndarray = (covered[:, :_BINS] | covered[:, _BINS : 2 * _BINS]).ravel()
        return table

    def _inside(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """True for the points in the region, within the tolerance."""
        xmin, ymin, xmax, ymax = self.bounds
        tol = self.tol
        inside: np.ndarray = (x >= xmin - tol) & (x <= xmax + tol) & (y >= ymin - tol) & (y <= ymax + tol)
        return inside

    # the segment test

    def _enters(
        self, px: np.ndarray, py: np.ndarray, sx: np.ndarray, sy: np.ndarray, circle: np.ndarray, reach2: float
    ) -> np.ndarray:
        """True where the segment from (px, py) along (sx, sy) passes closer than sqrt(``reach2``)
        to the centre of ``circle`` (arrays of one length): the exact segment-to-point distance."""
        ox, oy = self.cx[circle] - px, self.cy[circle] - py
        t = (ox * sx + oy * sy) / np.maximum(sx * sx + sy * sy, 1e-300)
        t = np.minimum(np.maximum(t, 0.0), 1.0)
        gx, gy = ox - t * sx, oy - t * sy
        entered: np.ndarray = gx * gx + gy * gy < reach2
        return entered

    def _free(
        self, px: np.ndarray, py: np.ndarray, sx: np.ndarray, sy: np.ndarray, reach2: float | None = None
    ) -> np.ndarray:
        """True for each segment from (px, py) along (sx, sy) that enters no inflated circle (comes
        no closer than sqrt(``reach2``) to a centre: R - tolerance unless told)."""
        reach2 = self.reach2 if reach2 is None else reach2
        count = len(px)
        free = np.ones(count, dtype=bool)
        if not len(self.cx) or not count:
            return free
        xmin, ymin = self.bounds[0], self.bounds[1]
        cols = self.cols
        # the cells whose circle can reach a segment: those overlapping its box grown by R
        slack, reach = 1e-9, self.reach
        low_x, high_x = np.minimum(px, px + sx) - reach, np.maximum(px, px + sx) + reach
        low_y, high_y = np.minimum(py, py + sy) - reach, np.maximum(py, py + sy) + reach
        j_low = np.maximum(np.ceil((low_x - xmin) / self.bx - 0.5 - slack), 0).astype(np.intp)
        j_high = np.minimum(np.floor((high_x - xmin) / self.bx - 0.5 + slack), cols - 1).astype(np.intp)
        i_low = np.maximum(np.ceil((low_y - ymin) / self.by - 0.5 - slack), 0).astype(np.intp)
        i_high = np.minimum(np.floor((high_y - ymin) / self.by - 0.5 + slack), self.rows - 1).astype(np.intp)
        width = np.maximum(j_high - j_low + 1, 0)
        cells = width * np.maximum(i_high - i_low + 1, 0)
        # pass 1, a quick rejection while the exact pass would have many cells to look at: the
        # circle of the cell under points about a cell apart along each segment, one point of
        # every segment still in question per round
        if int(cells.sum()) > _QUICK_CELLS * count + _QUICK_FLOOR:
            samples = np.ceil(np.sqrt(sx * sx + sy * sy) / min(self.bx, self.by)).astype(np.intp)
            samples = np.maximum(samples, 1)
            order = _sample_order(int(samples.max()))
            ids, ax, ay, asx, asy, m = np.arange(count), px, py, sx, sy, samples
            for column in order.T:
                k = column[m]
                going = k >= 0
                if not going.all():
                    ids, ax, ay, asx, asy, m, k = (v[going] for v in (ids, ax, ay, asx, asy, m, k))
                if not len(ids):
                    break
                t = (k + 0.5) / m
                x, y = ax + t * asx, ay + t * asy
                i = np.minimum(((y - ymin) / self.by).astype(np.intp), self.rows - 1)
                j = np.minimum(((x - xmin) / self.bx).astype(np.intp), cols - 1)
                circle = self.index[np.maximum(i, 0) * cols + np.maximum(j, 0)]
                held = np.flatnonzero(circle >= 0)
                hit = held[self._enters(ax[held], ay[held], asx[held], asy[held], circle[held], reach2)]
                if len(hit):
                    free[ids[hit]] = False
                    going = np.ones(len(ids), dtype=bool)
                    going[hit] = False
                    ids, ax, ay, asx, asy, m = (v[going] for v in (ids, ax, ay, asx, asy, m))
                left = np.flatnonzero(free)
                if int(cells[left].sum()) <= _QUICK_CELLS * len(left) + _QUICK_FLOOR:
                    break
        # pass 2, exact: every circle whose cell overlaps the segment's box grown by R
        left = np.flatnonzero(free)
        j_low, i_low, width, cells = j_low[left], i_low[left], width[left], cells[left]
        which = np.repeat(np.arange(len(left)), cells)
        local = np.arange(len(which)) - np.repeat(np.cumsum(cells) - cells, cells)
        wide = width[which]
        circle = self.index[(i_low[which] + local // wide) * cols + j_low[which] + local % wide]
        held = circle >= 0
        which, circle = left[which[held]], circle[held]
        free[which[self._enters(px[which], py[which], sx[which], sy[which], circle, reach2)]] = False
        return free

    # arcs

    def _covered(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The open arcs of each circle inside another inflated circle or outside the region, shrunk
        by :data:`_ANGLE_SLACK`: (circle, first angle in [0, 2 pi), last angle)."""
        cx, cy, reach, tol = self.cx, self.cy, self.reach, self.tol
        circle_parts, middle_parts, half_parts = [], [], []
        first, second, dx, dy, distance = self._pairs
        overlap = np.flatnonzero(distance < 2 * reach - tol)
        if len(overlap):
            theta = np.arctan2(dy[overlap], dx[overlap])
            half = np.arccos(np.minimum(distance[overlap] / (2 * reach), 1.0))
            circle_parts += [first[overlap], second[overlap]]
            middle_parts += [theta, theta + math.pi]
            half_parts += [half, half]
        xmin, ymin, xmax, ymax = self.bounds
        for direction, inset in (
            (0.0, xmax - cx),
            (math.pi / 2, ymax - cy),
            (math.pi, cx - xmin),
            (-math.pi / 2, cy - ymin),
        ):
            out = np.flatnonzero(inset < reach - tol)
            if len(out):
                circle_parts.append(out)
                middle_parts.append(np.full(len(out), direction))
                half_parts.append(np.arccos(np.clip(inset[out] / reach, -1.0, 1.0)))
        if not circle_parts:
            nothing = np.zeros(0)
            return nothing.astype(np.intp), nothing, nothing
        circle = np.concatenate(circle_parts)
        middle = np.concatenate(middle_parts)
        half = np.concatenate(half_parts) - _ANGLE_SLACK
        kept = half > 0
        circle, middle, half = circle[kept], middle[kept], half[kept]
        low = np.mod(middle - half, _TAU)
        return circle, low, low + 2 * half

    def _arcs(self, circle: np.ndarray, angle: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The free arcs between consecutive tangent points of each circle: (node, next node
        counterclockwise, angle from the one to the other), nodes numbered as ``circle``."""
        order = np.argsort(circle * 8.0 + angle, kind="stable")  # by circle, then angle (in [0, 2 pi])
        sorted_circle, sorted_angle = circle[order], angle[order]
        same = np.flatnonzero(sorted_circle[1:] == sorted_circle[:-1])
        # around the end: the last node of each circle to its first (when it has two or more)
        boundary = np.flatnonzero(sorted_circle[1:] != sorted_circle[:-1]) + 1
        starts = np.concatenate([[0], boundary])
        stops = np.concatenate([boundary, [len(order)]]) - 1
        several = stops > starts
        starts, stops = starts[several], stops[several]
        lower = np.concatenate([order[same], order[stops]])
        upper = np.concatenate([order[same + 1], order[starts]])
        span = np.concatenate(
            [sorted_angle[same + 1] - sorted_angle[same], sorted_angle[starts] + _TAU - sorted_angle[stops]]
        )
        span = np.maximum(span, 0.0)
        free = np.ones(len(lower), dtype=bool)
        covered_circle, covered_low, covered_high = self._covered()
        if len(covered_circle) and len(lower):
            # every (arc, covered part of the arc's circle) pair
            by_circle = np.argsort(covered_circle, kind="stable")
            covered_circle = covered_circle[by_circle]
            covered_low, covered_high = covered_low[by_circle], covered_high[by_circle]
            arc_circle = circle[lower]
            begin = np.searchsorted(covered_circle, arc_circle, side="left")
            count = np.searchsorted(covered_circle, arc_circle, side="right") - begin
            which = np.repeat(np.arange(len(lower)), count)
            part = np.arange(len(which)) - np.repeat(np.cumsum(count) - count, count) + begin[which]
            a = angle[lower][which]
            e = a + span[which]
            low, high = covered_low[part], covered_high[part]
            cut = np.zeros(len(which), dtype=bool)
            for shift in (-_TAU, 0.0, _TAU):
                cut |= (low + shift < e) & (high + shift > a)
            free[which[cut]] = False
        # a circle with two nodes has two arcs between them, one inside and one around the end:
        # keep the shorter free one
        two = np.flatnonzero(stops - starts == 1)
        around, inside = len(same) + two, np.searchsorted(same, starts[two])
        both = free[around] & free[inside]
        free[np.where(span[around] >= span[inside], around, inside)[both]] = False
        return lower[free], upper[free], span[free]

    # the graph

    def _search(self) -> ShortestPath | None:
        px, py, qx, qy, a_circle, b_circle = self._segments()
        keep = self._inside(qx, qy) & ((a_circle < 0) | self._inside(px, py))
        px, py, qx, qy, a_circle, b_circle = (v[keep] for v in (px, py, qx, qy, a_circle, b_circle))
        free = self._free(px, py, qx - px, qy - py)
        px, py, qx, qy, a_circle, b_circle = (v[free] for v in (px, py, qx, qy, a_circle, b_circle))
        count = len(px)
        # nodes: 0 the start, 1 the goal, then one per segment end on a circle
        on_circle = np.flatnonzero(a_circle >= 0)
        a_node = np.where(a_circle == -1, 0, 1)
        a_node[on_circle] = 2 + np.arange(len(on_circle))
        b_node = 2 + len(on_circle) + np.arange(count)
        node_circle = np.concatenate([[-1, -1], a_circle[on_circle], b_circle])
        node_x = np.concatenate([[self.start[0], self.goal[0]], px[on_circle], qx])
        node_y = np.concatenate([[self.start[1], self.goal[1]], py[on_circle], qy])
        nodes = len(node_circle)
        ring = node_circle[2:]
        node_angle = np.zeros(nodes)
        node_angle[2:] = np.mod(np.arctan2(node_y[2:] - self.cy[ring], node_x[2:] - self.cx[ring]), _TAU)
        lower, upper, span = self._arcs(ring, node_angle[2:])
        # edges: segments then arcs (no two between the same nodes), both ways
        sx, sy = qx - px, qy - py
        lengths = np.sqrt(sx * sx + sy * sy)
        weight = np.concatenate([lengths, self.reach * span])
        u = np.concatenate([a_node, lower + 2])
        v = np.concatenate([b_node, upper + 2])
        graph = csr_matrix(
            (np.concatenate([weight, weight]), (np.concatenate([u, v]), np.concatenate([v, u]))), shape=(nodes, nodes)
        )
        distance, before = dijkstra(graph, directed=True, indices=0, return_predecessors=True)
        length = float(distance[1])
        if not math.isfinite(length):
            return None
        route = [1]
        while route[-1] != 0:
            route.append(int(before[route[-1]]))
        route.reverse()
        # the hops between two nodes of one circle are arcs: counterclockwise from lower to upper
        hops = np.array(route)
        turns = np.full(len(hops) - 1, np.nan)
        on_arc = np.flatnonzero(node_circle[hops[:-1]] == node_circle[hops[1:]])
        if len(on_arc):
            here, there = hops[on_arc, None] - 2, hops[on_arc + 1, None] - 2
            forward = (lower == here) & (upper == there)
            backward = (lower == there) & (upper == here)
            turns[on_arc] = np.where(
                forward.any(axis=1), span[np.argmax(forward, axis=1)], -span[np.argmax(backward, axis=1)]
            )
        # the drawing DRAW_MARGIN x R out, or on the circles where that comes closer than R to a
        # centre (a circle touching the path, as inflated neighbours touch when robot_radius = b)
        segment = np.concatenate([[0.0, 0.0], lengths[on_circle], lengths])
        points = self._draw(route, turns, node_circle, node_angle, segment, DRAW_MARGIN)
        if not self._clear(points):
            points = self._draw(route, turns, node_circle, node_angle, segment, 0.0)
        return ShortestPath(length, tuple((x, y) for x, y in points.tolist()))

    def _clear(self, points: np.ndarray) -> bool:
        """True when the polyline comes no closer than R to any centre (no tolerance)."""
        px, py = points[:-1, 0], points[:-1, 1]
        sx, sy = points[1:, 0] - px, points[1:, 1] - py
        reach2 = self.reach * self.reach
        if len(px) * len(self.cx) <= _DIRECT_PAIRS:
            ox, oy = self.cx[None, :] - px[:, None], self.cy[None, :] - py[:, None]
            t = (ox * sx[:, None] + oy * sy[:, None]) / np.maximum(sx * sx + sy * sy, 1e-300)[:, None]
            t = np.minimum(np.maximum(t, 0.0), 1.0)
            gx, gy = ox - t * sx[:, None], oy - t * sy[:, None]
            return not bool((gx * gx + gy * gy < reach2).any())
        return bool(self._free(px, py, sx, sy, reach2).all())

    # drawing

    def _draw(
        self,
        route: list[int],
        turns: np.ndarray,
        node_circle: np.ndarray,
        node_angle: np.ndarray,
        segment: np.ndarray,
        margin: float,
    ) -> np.ndarray:
        """The polyline (k, 2) of a route of nodes, ``turns`` the signed angle of each hop along its
        circle (NaN for a segment), ``segment`` the length of each node's segment: each arc as the
        tangents to the circle of radius R' = R (1 + margin) at every multiple of ARC_STEP it
        passes (so at every multiple of 90 degrees), the vertices between two tangency angles on the
        circle of radius R' / cos(half their difference); each node on a circle margin x R out, or
        L^2 / 4R for a segment of length L shorter than about sqrt(margin) x 2R, whose ends, pushed
        apart sideways, would otherwise turn it into its own circles. From a node (at most R' out) to
        the first vertex the distance to the centre only grows, so no chord comes inside R."""
        drawn = self.reach * (1 + margin)
        out = np.minimum(margin * self.reach, segment * segment / (4 * self.reach))
        hops = np.array(route)
        node, following = hops[:-1], hops[1:]
        arc = np.flatnonzero(~np.isnan(turns))
        begin = node_angle[node[arc]]
        turn = turns[arc]
        finish = begin + turn
        first = np.floor(np.minimum(begin, finish) / ARC_STEP).astype(np.intp) + 1
        last = np.ceil(np.maximum(begin, finish) / ARC_STEP).astype(np.intp) - 1
        stops = np.maximum(last - first + 1, 0) + 2  # tangency angles per arc, both ends included
        owner = np.repeat(np.arange(len(arc)), stops)
        k = np.arange(len(owner)) - np.repeat(np.cumsum(stops) - stops, stops)
        angle = np.where(turn[owner] > 0, first[owner] + k - 1, last[owner] - k + 1) * ARC_STEP
        angle = np.where(k == 0, begin[owner], np.where(k == stops[owner] - 1, finish[owner], angle))
        pairs = np.flatnonzero(owner[1:] == owner[:-1])
        middle = (angle[pairs + 1] + angle[pairs]) / 2
        far = drawn / np.cos((angle[pairs + 1] - angle[pairs]) / 2)
        circle = node_circle[node[arc]][owner[pairs]]
        vertex_x = self.cx[circle] + far * np.cos(middle)
        vertex_y = self.cy[circle] + far * np.sin(middle)
        # per hop: the arc's vertices, then the node it reaches
        vertices = np.zeros(len(node), dtype=np.intp)
        vertices[arc] = stops - 1
        offset = 1 + np.cumsum(vertices + 1) - (vertices + 1)
        at = np.repeat(offset[arc], stops - 1) + k[pairs]
        points = np.empty((1 + int((vertices + 1).sum()), 2))
        points[0] = self.start
        points[at, 0], points[at, 1] = vertex_x, vertex_y
        ring = node_circle[following]
        on = ring >= 0
        reached = node_angle[following[on]]
        ends = offset + vertices
        radius = self.reach + out[following[on]]
        points[ends[on], 0] = self.cx[ring[on]] + radius * np.cos(reached)
        points[ends[on], 1] = self.cy[ring[on]] + radius * np.sin(reached)
        points[-1] = self.goal
        xmin, ymin, xmax, ymax = self.bounds
        np.clip(points[:, 0], xmin, xmax, out=points[:, 0])
        np.clip(points[:, 1], ymin, ymax, out=points[:, 1])
        kept: np.ndarray = points[np.concatenate([[True], (points[1:] != points[:-1]).any(axis=1)])]
        return kept


@functools.lru_cache(maxsize=64)
def _shadow_bins(bx: float, by: float, reach: float, tol: float) -> tuple[np.ndarray, ...]:
    """The shadows of the neighbours at each cell offset (di, dj) (:meth:`_Solver._shadows`): (di,
    dj, first bin, last bin), the bins (2, offsets) for the circle on the right (row 0) and on the
    left (row 1), shifted by one turn (bins 0 .. 2 x _BINS) and shrunk by :data:`_SHADOW_SLACK`:
    the bins wholly inside the shadow; last < first for none."""
    k = _NEIGHBOURS
    di, dj = (grid.ravel() for grid in np.mgrid[-k : k + 1, -k : k + 1])
    off = (di != 0) | (dj != 0)
    di, dj = di[off], dj[off]
    ox, oy = dj * bx, di * by
    d = np.sqrt(ox * ox + oy * oy)
    psi = np.arctan2(oy, ox)
    low = np.arcsin(tol / d)
    high = np.arcsin(np.minimum((2 * reach - tol) / d, 1.0))
    begin = np.stack([psi - high, psi + low]) + (_TAU + _SHADOW_SLACK)
    end = np.stack([psi - low, psi + high]) + (_TAU - _SHADOW_SLACK)
    width = _TAU / _BINS
    first = np.floor(begin / width).astype(np.intp) + 1
    last = np.ceil(end / width).astype(np.intp) - 2
    for array in (di, dj, first, last):
        array.flags.writeable = False
    return di, dj, first, last
