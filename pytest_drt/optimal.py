"""The exact shortest collision-free path of a disc robot among a scenario's circles.

:func:`shortest_path` answers for a robot of radius ``robot_radius`` whose centre stays in the
closed region and keeps at least R = r + ``robot_radius`` from every obstacle's centre (touching
allowed): the centre moves among the *inflated* circles of radius R.

**Method.** The tangent (bitangent) visibility graph of the inflated circles. Its nodes are the
start, the goal and tangent points on the circles; its edges are

* free tangent segments: from the start and the goal to the two tangent points of each circle,
  and between each pair of circles their two outer and (when the circles do not overlap) two
  inner bitangents. A segment is blocked when it passes strictly closer than R - ``TOLERANCE`` x r
  to a centre. The test is exact (segment-to-point distance), in two vectorised passes: a cheap
  rejection against the circle of the cell under each of points spaced one cell apart along the
  segment, then every circle whose cell overlaps the segment's bounding box grown by R (a circle
  can only reach a segment whose box it overlaps so grown);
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
  tangent points outside the region (by more than the tolerance) are dropped with their segments,
  and the arcs of a circle that crosses an edge are cut there like the arcs inside another
  circle. The free space is bounded by the region's straight edges and the circles' arcs; where
  an edge meets a circle, or at a corner of the region, the free space's angle is below 180
  degrees, and a shortest path never bends at such a point (cutting the corner is shorter and
  stays free). So a shortest path bends only around circles, never at the boundary, and needs no
  node on it; a circle crossing an edge can still close a corridor, which the cut arcs and the
  dropped tangent points express: the goal is then unreachable and the answer is None.
* *Enclosed or blocked ends.* A start or goal outside the closed region, or strictly closer than
  R - tolerance to a centre, has no path (None); an end walled off by circles (and the region's
  edges) has no path in the graph (None). An end on an inflated circle (within the tolerance)
  has both of its tangent points at itself.

**The points.** :attr:`ShortestPath.points` is a polyline that itself keeps out of every inflated
circle: every point of the geodesic on a circle is drawn ``DRAW_MARGIN`` x R further out, and
each arc as the tangent lines of that slightly larger circle at angles at most ``ARC_STEP`` apart
(polygon vertices on a circle of radius R' / cos(step / 2)), so each chord touches the circle or
passes outside it. The tangency angles include every multiple of 90 degrees an arc passes, so the
drawn arc stays in the arc's bounding box, that is in the region (points are finally clipped to
the region, which moves them by rounding only). Its length is a little above :attr:`length`
(about 3e-5 of the arcs' length, plus the margin).

Results are cached per layout (workspace, obstacle cells, robot radius) by an LRU cache of
``CACHE_SIZE`` entries. See ``benchmarks/optimal.py`` for the time per layout.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from numbers import Real

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from .scenario import Cell, Scenario, Workspace
from .settings import Point

__all__ = ["ARC_STEP", "DRAW_MARGIN", "TOLERANCE", "ShortestPath", "shortest_path"]

TOLERANCE = 1e-9
"""The touching tolerance, a fraction of r: a segment blocks on a circle only when it passes
closer than R - TOLERANCE x r to its centre; circles overlap only when their centres lie closer
than 2 R - TOLERANCE x r; an end within the tolerance of an inflated circle lies on it."""

DRAW_MARGIN = 2e-9
"""How much further out than R the drawn points of the geodesic lie on a circle, a fraction of R:
above the tolerance, so a segment that grazes a third circle within the tolerance keeps out of it
once drawn, and far above rounding, so the oracle's exact test passes the drawn polyline."""

ARC_STEP = math.radians(1.0)
"""The largest angle between two tangency points of a drawn arc."""

CACHE_SIZE = 1024
"""How many layouts' answers :func:`shortest_path` keeps."""

_ANGLE_SLACK = 1e-12
"""Radians by which a covered arc is shrunk at each end before tangent points are tested against
it: absorbs the rounding of angles computed by different formulas."""

_TAU = 2 * math.pi


@dataclass(frozen=True)
class ShortestPath:
    """The shortest collision-free path of a disc robot from the start to the goal."""

    length: float
    """The exact geodesic length: tangent segments plus arcs along the inflated circles."""
    points: tuple[Point, ...]
    """A polyline from start to goal that keeps out of every inflated circle (arcs drawn as
    chords outside them); its length is at least :attr:`length` and exceeds it by about 3e-5 of
    the arcs' length."""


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
        self.start = np.array(workspace.start, dtype=float)
        self.goal = np.array(workspace.goal, dtype=float)
        self.ends = (workspace.start, workspace.goal)
        self.index = np.full(workspace.grid, -1, dtype=np.intp)
        if cells:
            at = tuple(np.array(cells, dtype=np.intp).T)
            self.centres = workspace.centres[at].reshape(-1, 2)
            self.index[at] = np.arange(len(cells))
        else:
            self.centres = np.zeros((0, 2))

    # the ends

    def _end_is_free(self, point: np.ndarray) -> bool:
        xmin, ymin, xmax, ymax = self.bounds
        if not (xmin <= point[0] <= xmax and ymin <= point[1] <= ymax):
            return False
        gaps = self.centres - point
        return not bool(((gaps * gaps).sum(axis=1) < self.reach2).any())

    def solve(self) -> ShortestPath | None:
        if not (self._end_is_free(self.start) and self._end_is_free(self.goal)):
            return None
        direct = self.start[None, :], (self.goal - self.start)[None, :]
        if self._free(*direct)[0]:
            return ShortestPath(math.dist(*self.ends), self.ends)
        return self._search()

    # candidate segments

    def _segments(self) -> tuple[np.ndarray, ...]:
        """Every tangent segment: (P, step, circle at P, angle at P, circle at Q, angle at Q), with
        circle -1 for the start and -2 for the goal (their angle unused)."""
        centres, reach = self.centres, self.reach
        n = len(centres)
        parts: list[tuple[np.ndarray, ...]] = []
        for code, end in ((-1, self.start), (-2, self.goal)):
            away = end - centres
            phi = np.arctan2(away[:, 1], away[:, 0])
            gamma = np.arccos(np.minimum(reach / np.hypot(away[:, 0], away[:, 1]), 1.0))
            angles = np.concatenate([phi + gamma, phi - gamma])
            circle = np.tile(np.arange(n), 2)
            tangent = centres[circle] + reach * np.stack([np.cos(angles), np.sin(angles)], axis=1)
            p = np.broadcast_to(end, tangent.shape)
            parts.append((p, tangent - p, np.full(2 * n, code), np.zeros(2 * n), circle, angles))
        first, second = np.triu_indices(n, 1)
        between = centres[second] - centres[first]
        distance = np.hypot(between[:, 0], between[:, 1])
        theta = np.arctan2(between[:, 1], between[:, 0])
        apart = distance >= 2 * reach - self.tol
        beta = np.arccos(np.minimum(2 * reach / distance[apart], 1.0))
        a_circle = np.concatenate([first, first, first[apart], first[apart]])
        b_circle = np.concatenate([second, second, second[apart], second[apart]])
        half = math.pi / 2
        t_apart = theta[apart]
        a_angle = np.concatenate([theta + half, theta - half, t_apart + beta, t_apart - beta])
        b_angle = np.concatenate([theta + half, theta - half, t_apart + beta + math.pi, t_apart - beta + math.pi])
        p = centres[a_circle] + reach * np.stack([np.cos(a_angle), np.sin(a_angle)], axis=1)
        q = centres[b_circle] + reach * np.stack([np.cos(b_angle), np.sin(b_angle)], axis=1)
        parts.append((p, q - p, a_circle, a_angle, b_circle, b_angle))
        return tuple(np.concatenate([part[k] for part in parts]) for k in range(6))

    def _inside(self, points: np.ndarray) -> np.ndarray:
        """True for the points in the region, within the tolerance."""
        xmin, ymin, xmax, ymax = self.bounds
        tol = self.tol
        x, y = points[:, 0], points[:, 1]
        inside: np.ndarray = (x >= xmin - tol) & (x <= xmax + tol) & (y >= ymin - tol) & (y <= ymax + tol)
        return inside

    # the segment test

    def _blocked_by(self, p: np.ndarray, step: np.ndarray, which: np.ndarray, circle: np.ndarray) -> np.ndarray:
        """Per pair (segment ``which``, circle ``circle``): True when the segment enters the circle."""
        centre = self.centres[circle]
        sx, sy = step[which, 0], step[which, 1]
        ox, oy = centre[:, 0] - p[which, 0], centre[:, 1] - p[which, 1]
        length2 = sx * sx + sy * sy
        with np.errstate(invalid="ignore", divide="ignore"):
            t = np.where(length2 > 0, (ox * sx + oy * sy) / length2, 0.0)
        t = np.clip(t, 0.0, 1.0)
        gx, gy = ox - t * sx, oy - t * sy
        entered: np.ndarray = gx * gx + gy * gy < self.reach2
        return entered

    def _free(self, p: np.ndarray, step: np.ndarray) -> np.ndarray:
        """True for each segment (from ``p`` along ``step``) that enters no inflated circle."""
        count = len(p)
        free = np.ones(count, dtype=bool)
        if not len(self.centres) or not count:
            return free
        xmin, ymin = self.bounds[0], self.bounds[1]
        # pass 1: the circle of the cell under points one cell apart along each segment
        length = np.hypot(step[:, 0], step[:, 1])
        samples = np.maximum(1, np.ceil(length / min(self.bx, self.by))).astype(np.intp)
        which = np.repeat(np.arange(count), samples)
        k = np.arange(len(which)) - np.repeat(np.cumsum(samples) - samples, samples)
        t = (k + 0.5) / samples[which]
        x = p[which, 0] + t * step[which, 0]
        y = p[which, 1] + t * step[which, 1]
        i = np.clip(((y - ymin) // self.by).astype(np.intp), 0, self.rows - 1)
        j = np.clip(((x - xmin) // self.bx).astype(np.intp), 0, self.cols - 1)
        circle = self.index[i, j]
        held = circle >= 0
        which, circle = which[held], circle[held]
        free[which[self._blocked_by(p, step, which, circle)]] = False
        # pass 2: every circle whose cell overlaps the box grown by the reach
        left = np.flatnonzero(free)
        if not len(left):
            return free
        ends = p[left] + step[left]
        low = np.minimum(p[left], ends) - self.reach
        high = np.maximum(p[left], ends) + self.reach
        slack = 1e-9
        j_low = np.maximum(np.ceil((low[:, 0] - xmin) / self.bx - 0.5 - slack), 0).astype(np.intp)
        j_high = np.minimum(np.floor((high[:, 0] - xmin) / self.bx - 0.5 + slack), self.cols - 1).astype(np.intp)
        i_low = np.maximum(np.ceil((low[:, 1] - ymin) / self.by - 0.5 - slack), 0).astype(np.intp)
        i_high = np.minimum(np.floor((high[:, 1] - ymin) / self.by - 0.5 + slack), self.rows - 1).astype(np.intp)
        width = np.maximum(j_high - j_low + 1, 0)
        cells = width * np.maximum(i_high - i_low + 1, 0)
        which = np.repeat(np.arange(len(left)), cells)
        local = np.arange(len(which)) - np.repeat(np.cumsum(cells) - cells, cells)
        wide = width[which]
        circle = self.index[i_low[which] + local // wide, j_low[which] + local % wide]
        held = circle >= 0
        which, circle = left[which[held]], circle[held]
        free[which[self._blocked_by(p, step, which, circle)]] = False
        return free

    # arcs

    def _covered(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The open arcs of each circle inside another inflated circle or outside the region, shrunk
        by :data:`_ANGLE_SLACK`: (circle, first angle in [0, 2 pi), last angle)."""
        centres, reach, tol = self.centres, self.reach, self.tol
        n = len(centres)
        circle_parts, middle_parts, half_parts = [], [], []
        first, second = np.triu_indices(n, 1)
        between = centres[second] - centres[first]
        distance = np.hypot(between[:, 0], between[:, 1])
        overlap = distance < 2 * reach - tol
        if overlap.any():
            a, b, between, distance = first[overlap], second[overlap], between[overlap], distance[overlap]
            theta = np.arctan2(between[:, 1], between[:, 0])
            half = np.arccos(np.minimum(distance / (2 * reach), 1.0))
            circle_parts += [a, b]
            middle_parts += [theta, theta + math.pi]
            half_parts += [half, half]
        xmin, ymin, xmax, ymax = self.bounds
        for direction, inset in (
            (0.0, xmax - centres[:, 0]),
            (math.pi / 2, ymax - centres[:, 1]),
            (math.pi, centres[:, 0] - xmin),
            (-math.pi / 2, centres[:, 1] - ymin),
        ):
            out = np.flatnonzero(inset < reach - tol)
            if len(out):
                circle_parts.append(out)
                middle_parts.append(np.full(len(out), direction))
                half_parts.append(np.arccos(np.clip(inset[out] / reach, -1.0, 1.0)))
        if not circle_parts:
            empty = np.zeros(0)
            return empty.astype(np.intp), empty, empty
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
        order = np.lexsort((angle, circle))
        sorted_circle, sorted_angle = circle[order], angle[order]
        same = sorted_circle[1:] == sorted_circle[:-1]
        lower, upper = order[:-1][same], order[1:][same]
        span = sorted_angle[1:][same] - sorted_angle[:-1][same]
        # around the end: the last node of each circle to its first (when it has two or more)
        boundary = np.flatnonzero(np.diff(sorted_circle)) + 1
        starts = np.concatenate([[0], boundary])
        stops = np.concatenate([boundary, [len(order)]]) - 1
        several = stops > starts
        starts, stops = starts[several], stops[several]
        lower = np.concatenate([lower, order[stops]])
        upper = np.concatenate([upper, order[starts]])
        span = np.concatenate([span, sorted_angle[starts] + _TAU - sorted_angle[stops]])
        covered_circle, covered_low, covered_high = self._covered()
        if len(covered_circle) and len(lower):
            # pairs (arc, covered part of the same circle), by the covered parts' circle
            order_c = np.argsort(covered_circle, kind="stable")
            covered_circle, covered_low, covered_high = (
                covered_circle[order_c],
                covered_low[order_c],
                covered_high[order_c],
            )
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
            free = np.ones(len(lower), dtype=bool)
            free[which[cut]] = False
            lower, upper, span = lower[free], upper[free], span[free]
        return lower, upper, span

    # the graph

    def _search(self) -> ShortestPath | None:
        p, step, a_circle, a_angle, b_circle, b_angle = self._segments()
        q = p + step
        keep = self._inside(q) & ((a_circle < 0) | self._inside(p))
        p, step, q = p[keep], step[keep], q[keep]
        a_circle, a_angle, b_circle, b_angle = a_circle[keep], a_angle[keep], b_circle[keep], b_angle[keep]
        free = self._free(p, step)
        p, step, q = p[free], step[free], q[free]
        a_circle, a_angle, b_circle, b_angle = a_circle[free], a_angle[free], b_circle[free], b_angle[free]
        count = len(p)
        # nodes: 0 the start, 1 the goal, then one per segment end on a circle
        on_circle = a_circle >= 0
        a_node = np.where(a_circle == -1, 0, 1)
        a_node[on_circle] = 2 + np.arange(int(on_circle.sum()))
        b_node = 2 + int(on_circle.sum()) + np.arange(count)
        node_circle = np.concatenate([[-1, -1], a_circle[on_circle], b_circle])
        node_angle = np.mod(np.concatenate([[0.0, 0.0], a_angle[on_circle], b_angle]), _TAU)
        node_point = np.concatenate([np.stack([self.start, self.goal]), p[on_circle], q])
        nodes = len(node_circle)
        circle_nodes = np.arange(2, nodes)
        lower, upper, span = self._arcs(node_circle[2:], node_angle[2:])
        lower, upper = circle_nodes[lower], circle_nodes[upper]
        # edges: segments then arcs; arcs run counterclockwise from u to v
        u = np.concatenate([a_node, lower])
        v = np.concatenate([b_node, upper])
        weight = np.concatenate([np.hypot(step[:, 0], step[:, 1]), self.reach * span])
        arc_span = np.concatenate([np.full(count, np.nan), span])
        key = np.minimum(u, v) * nodes + np.maximum(u, v)
        order = np.lexsort((weight, key))
        key, order = key[order], order
        first = np.concatenate([[True], key[1:] != key[:-1]])
        key, order = key[first], order[first]
        u, v, weight, arc_span = u[order], v[order], weight[order], arc_span[order]
        graph = csr_matrix((weight, (u, v)), shape=(nodes, nodes))
        distance, before = dijkstra(graph, directed=False, indices=0, return_predecessors=True)
        length = float(distance[1])
        if not math.isfinite(length):
            return None
        route = [1]
        while route[-1] != 0:
            route.append(int(before[route[-1]]))
        route.reverse()
        hops = np.array(route)
        pair = np.minimum(hops[:-1], hops[1:]) * nodes + np.maximum(hops[:-1], hops[1:])
        edge = np.searchsorted(key, pair)
        points = self._draw(route, edge, u, arc_span, node_circle, node_angle, node_point)
        return ShortestPath(length, points)

    # drawing

    def _draw(
        self,
        route: list[int],
        edge: np.ndarray,
        u: np.ndarray,
        arc_span: np.ndarray,
        node_circle: np.ndarray,
        node_angle: np.ndarray,
        node_point: np.ndarray,
    ) -> tuple[Point, ...]:
        """The polyline of the route: its circle points DRAW_MARGIN further out, arcs as tangents."""
        drawn = self.reach * (1 + DRAW_MARGIN)
        pieces: list[np.ndarray] = [np.array([self.start])]
        for hop, (node, following) in enumerate(zip(route[:-1], route[1:])):
            span = float(arc_span[edge[hop]])
            if not math.isnan(span):
                if int(u[edge[hop]]) != node:
                    span = -span
                centre = self.centres[node_circle[node]]
                pieces.append(_arc(centre, drawn, float(node_angle[node]), span))
            if node_circle[following] >= 0:
                centre = self.centres[node_circle[following]]
                angle = float(node_angle[following])
                pieces.append(np.array([centre + drawn * np.array([math.cos(angle), math.sin(angle)])]))
            else:
                pieces.append(node_point[following][None, :])
        points = np.concatenate(pieces)
        xmin, ymin, xmax, ymax = self.bounds
        points[:, 0] = np.clip(points[:, 0], xmin, xmax)
        points[:, 1] = np.clip(points[:, 1], ymin, ymax)
        points[0], points[-1] = self.start, self.goal
        points = points[np.concatenate([[True], (points[1:] != points[:-1]).any(axis=1)])]
        return tuple((float(x), float(y)) for x, y in points.tolist())


def _arc(centre: np.ndarray, radius: float, start: float, span: float) -> np.ndarray:
    """The vertices strictly between the ends of an arc drawn as tangents to the circle of
    ``radius``: from angle ``start`` over ``span`` (negative: clockwise), tangent at both ends, at
    every multiple of 90 degrees it passes and at angles at most :data:`ARC_STEP` apart."""
    end = start + span
    low, high = min(start, end), max(start, end)
    quarter = math.pi / 2
    marks = [k * quarter for k in range(math.floor(low / quarter) + 1, math.ceil(high / quarter))]
    marks = [mark for mark in marks if low < mark < high]
    if span < 0:
        marks.reverse()
    stops = [start, *marks, end]
    tangency: list[np.ndarray] = []
    for a, b in zip(stops[:-1], stops[1:]):
        steps = max(1, math.ceil(abs(b - a) / ARC_STEP))
        tangency.append(a + (b - a) * np.arange(steps) / steps)
    angles = np.concatenate([*tangency, [end]])
    middle = (angles[1:] + angles[:-1]) / 2
    far = radius / np.cos((angles[1:] - angles[:-1]) / 2)
    vertices: np.ndarray = centre + far[:, None] * np.stack([np.cos(middle), np.sin(middle)], axis=1)
    return vertices
