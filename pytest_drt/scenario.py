"""The paper's geometry: a region split into equal cells, one possible circular obstacle per cell.

Cell (i, j) (row i counted from the lowest y, column j from the lowest x) has its centre at
((j + 0.5) Bx, (i + 0.5) By) from the region's corner. Its circle has radius r = B/2 - b with
B = min(Bx, By) and b = B/20, so every circle keeps a margin of at least b inside its own cell
and a point can only lie in the circle of its own cell: point tests are O(1).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from .settings import Bounds, Point, Settings

if TYPE_CHECKING:
    from shapely.geometry.base import BaseGeometry

Cell = tuple[int, int]

CIRCLE_QUAD_SEGMENTS = 16
"""Segments per quarter circle of the polygons in :attr:`Scenario.geometry`."""


def cells_of(matrix: np.ndarray) -> tuple[Cell, ...]:
    """(row, col) of every True cell of an obstacle matrix, row-major."""
    return tuple((int(i), int(j)) for i, j in zip(*np.nonzero(matrix)))


class Example(NamedTuple):
    """A layout to replay before the search: obstacle cells and the planner seed."""

    obstacles: tuple[Cell, ...]
    seed: int
    origin: str = "example"
    """Where it comes from: ``"drt_example"`` (a marker), ``"database"`` (a saved failure), ..."""
    minimal_for: tuple[str, int, int] | None = None
    """(kind, shrink_seeds, needed) when the layout was saved 1-minimal for that shrink predicate:
    if it fails with that kind again, it is confirmed without being shrunk again."""


class Circle(NamedTuple):
    """A circular obstacle: centre (x, y) and radius r."""

    x: float
    y: float
    r: float


@dataclass(frozen=True)
class Workspace:
    """What stays fixed over a campaign: region, grid, start and goal."""

    bounds: Bounds
    grid: tuple[int, int]
    start: Point
    goal: Point

    @classmethod
    def from_settings(cls, settings: Settings) -> Workspace:
        return cls(settings.region, settings.grid, settings.start, settings.goal)

    def __reduce__(self) -> tuple[Any, ...]:
        return Workspace, (self.bounds, self.grid, self.start, self.goal)  # without the cached arrays

    @property
    def width(self) -> float:
        return self.bounds[2] - self.bounds[0]

    @property
    def height(self) -> float:
        return self.bounds[3] - self.bounds[1]

    @cached_property
    def cell_size(self) -> tuple[float, float]:
        """(Bx, By): the width and height of one cell."""
        rows, cols = self.grid
        return self.width / cols, self.height / rows

    @cached_property
    def margin(self) -> float:
        """b = B/20 with B = min(Bx, By)."""
        return min(self.cell_size) / 20

    @cached_property
    def radius(self) -> float:
        """r = B/2 - b."""
        return min(self.cell_size) / 2 - self.margin

    @property
    def tolerance(self) -> float:
        """How far a path's ends and points may stray: 1e-6 x max(width, height)."""
        return 1e-6 * max(self.width, self.height)

    def centre(self, i: int, j: int) -> Point:
        """Centre of cell (i, j)."""
        bx, by = self.cell_size
        return self.bounds[0] + (j + 0.5) * bx, self.bounds[1] + (i + 0.5) * by

    def cell_of(self, x: float, y: float) -> Cell:
        """The cell holding point (x, y); points on a shared edge belong to the higher cell."""
        rows, cols = self.grid
        bx, by = self.cell_size
        i = min(max(int((y - self.bounds[1]) // by), 0), rows - 1)
        j = min(max(int((x - self.bounds[0]) // bx), 0), cols - 1)
        return i, j

    @cached_property
    def centres(self) -> np.ndarray:
        """Array (rows, cols, 2) of cell centres."""
        rows, cols = self.grid
        bx, by = self.cell_size
        xs = self.bounds[0] + (np.arange(cols) + 0.5) * bx
        ys = self.bounds[1] + (np.arange(rows) + 0.5) * by
        grid_x, grid_y = np.meshgrid(xs, ys)
        return np.stack([grid_x, grid_y], axis=-1)

    @cached_property
    def centre_rows(self) -> list[list[list[float]]]:
        """:attr:`centres` as nested Python lists, for the O(1) point tests."""
        rows: list[list[list[float]]] = self.centres.tolist()
        return rows

    @cached_property
    def can_hold(self) -> np.ndarray:
        """Bool (rows, cols): False for cells whose circle would cover the start or the goal."""
        allowed = np.ones(self.grid, dtype=bool)
        for point in (self.start, self.goal):
            distance = np.hypot(self.centres[..., 0] - point[0], self.centres[..., 1] - point[1])
            allowed &= distance > self.radius
        allowed.flags.writeable = False
        return allowed

    def matrix(self, cells: Iterable[Cell]) -> np.ndarray:
        """The obstacle matrix holding obstacles in ``cells`` ((row, col) pairs).

        Raises ValueError for a cell outside the grid or one that cannot hold an obstacle.
        """
        rows, cols = self.grid
        matrix = np.zeros(self.grid, dtype=bool)
        for cell in cells:
            i, j = cell
            if not (0 <= i < rows and 0 <= j < cols):
                limits = f"rows 0-{rows - 1}, cols 0-{cols - 1}"
                raise ValueError(f"cell {cell} lies outside the {rows} x {cols} grid ({limits})")
            if not self.can_hold[i, j]:
                raise ValueError(f"cell {cell} never holds an obstacle: its circle would cover the start or the goal")
            matrix[i, j] = True
        return matrix

    def scenario(self, matrix: Any, seed: int) -> Scenario:
        """The scenario with obstacles where ``matrix`` is true (cells that cannot hold one stay free)."""
        return Scenario(self, matrix, seed)


class Scenario:
    """One test case: the workspace, its obstacle matrix C and the planner's seed.

    ``matrix[i, j]`` is True where cell (i, j) holds an obstacle (C = 1 means obstacle), row 0 at
    the lowest y. The matrix is read-only.
    """

    def __init__(self, workspace: Workspace, matrix: Any, seed: int) -> None:
        cells = np.array(matrix, dtype=bool)
        if cells.shape != workspace.grid:
            raise ValueError(f"obstacle matrix has shape {cells.shape}, the grid is {workspace.grid}")
        cells &= workspace.can_hold
        cells.flags.writeable = False
        self.workspace = workspace
        self.matrix = cells
        self.seed = int(seed)
        self._bounds = workspace.bounds
        self._cell_size = workspace.cell_size
        self._rows, self._cols = workspace.grid
        self._r = workspace.radius

    @cached_property
    def _centre_of(self) -> list[list[tuple[float, float] | None]]:
        """Per cell, the centre of its obstacle or None: built on the first point or segment test."""
        centres = self.workspace.centre_rows
        return [
            [(centres[i][j][0], centres[i][j][1]) if held else None for j, held in enumerate(row)]
            for i, row in enumerate(self.matrix.tolist())
        ]

    def with_seed(self, seed: int) -> Scenario:
        """The same layout with another planner seed (shares the geometry, costs no rebuild)."""
        twin = Scenario.__new__(Scenario)
        twin.__dict__.update(self.__dict__)
        twin.seed = int(seed)
        return twin

    def __reduce__(self) -> tuple[Any, ...]:
        return Scenario, (self.workspace, self.matrix, self.seed)

    @property
    def start(self) -> Point:
        return self.workspace.start

    @property
    def goal(self) -> Point:
        return self.workspace.goal

    @property
    def bounds(self) -> Bounds:
        """(xmin, ymin, xmax, ymax) of the region."""
        return self.workspace.bounds

    @property
    def grid(self) -> tuple[int, int]:
        """(rows, cols)."""
        return self.workspace.grid

    @property
    def radius(self) -> float:
        return self._r

    @cached_property
    def cells(self) -> tuple[Cell, ...]:
        """(row, col) of every obstacle, row-major."""
        return cells_of(self.matrix)

    @cached_property
    def obstacles(self) -> tuple[Circle, ...]:
        """The obstacles as circles, in the order of :attr:`cells`."""
        centres = self.workspace.centres
        return tuple(Circle(float(centres[i, j, 0]), float(centres[i, j, 1]), self._r) for i, j in self.cells)

    @cached_property
    def geometry(self) -> BaseGeometry:
        """The obstacles as one shapely MultiPolygon.

        Each circle becomes a regular polygon drawn *around* it (circumscribed), so a path that
        avoids this geometry never comes closer than r to a centre.
        """
        import shapely

        if not self.obstacles:
            return shapely.MultiPolygon()
        sides = 4 * CIRCLE_QUAD_SEGMENTS
        outer = self._r / math.cos(math.pi / sides)
        centres = shapely.points([(c.x, c.y) for c in self.obstacles])
        return shapely.multipolygons(shapely.buffer(centres, outer, quad_segs=CIRCLE_QUAD_SEGMENTS))

    def _cell_index(self, value: float, low: float, size: float, count: int) -> int:
        index = int((value - low) // size)
        return 0 if index < 0 else count - 1 if index >= count else index

    def is_free(self, x: float, y: float) -> bool:
        """True when (x, y) lies in the region and not strictly inside an obstacle. O(1)."""
        xmin, ymin, xmax, ymax = self._bounds
        if not (xmin <= x <= xmax and ymin <= y <= ymax):
            return False
        bx, by = self._cell_size
        i = self._cell_index(y, ymin, by, self._rows)
        j = self._cell_index(x, xmin, bx, self._cols)
        centre = self._centre_of[i][j]
        if centre is None:
            return True
        dx = x - centre[0]
        dy = y - centre[1]
        return dx * dx + dy * dy >= self._r * self._r

    def segment_is_free(self, x1: float, y1: float, x2: float, y2: float, clearance: float = 0.0) -> bool:
        """True when the segment stays in the region and never comes closer than r + clearance to a centre.

        Exact (segment-to-point distance), looking only at the cells the segment's bounding box
        touches: a circle lies inside its own cell.
        """
        xmin, ymin, xmax, ymax = self._bounds
        if not (xmin <= x1 <= xmax and ymin <= y1 <= ymax and xmin <= x2 <= xmax and ymin <= y2 <= ymax):
            return False
        bx, by = self._cell_size
        j_low = self._cell_index(min(x1, x2) - clearance, xmin, bx, self._cols)
        j_high = self._cell_index(max(x1, x2) + clearance, xmin, bx, self._cols)
        i_low = self._cell_index(min(y1, y2) - clearance, ymin, by, self._rows)
        i_high = self._cell_index(max(y1, y2) + clearance, ymin, by, self._rows)
        reach = self._r + clearance
        reach2 = reach * reach
        dx = x2 - x1
        dy = y2 - y1
        length2 = dx * dx + dy * dy
        for i in range(i_low, i_high + 1):
            row = self._centre_of[i]
            for j in range(j_low, j_high + 1):
                centre = row[j]
                if centre is None:
                    continue
                px = centre[0] - x1
                py = centre[1] - y1
                if length2 > 0.0:
                    t = (px * dx + py * dy) / length2
                    t = 0.0 if t < 0.0 else 1.0 if t > 1.0 else t
                    px -= t * dx
                    py -= t * dy
                if px * px + py * py < reach2:
                    return False
        return True

    def __repr__(self) -> str:
        rows, cols = self.grid
        return f"Scenario({rows}x{cols} grid, {len(self.cells)} obstacles, seed={self.seed})"
