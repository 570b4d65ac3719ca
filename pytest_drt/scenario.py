"""The paper's geometry: a region split into equal cells, one possible circular obstacle per cell.

Cell (i, j) (row i counted from the lowest y, column j from the lowest x) has its centre at
((j + 0.5) Bx, (i + 0.5) By) from the region's corner. Its circle has radius r = B/2 - b with
B = min(Bx, By) and b = B/20, so every circle keeps a margin of at least b inside its own cell
and a point can only lie in the circle of its own cell: point tests are O(1).

A cell never holds an obstacle when its centre lies within r + ``clearance`` of the start or the
goal (``clearance`` 0 is the paper's rule: only cells whose circle would cover them stay free).
:meth:`Scenario.occupancy` turns a scenario into a conservative occupancy grid for grid planners.
The point and segment formulas are :mod:`pytest_drt.geometry`'s, shared with the oracle and the
OMPL adapter.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable
from dataclasses import dataclass
from functools import cached_property
from numbers import Real
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from . import geometry
from .geometry import Layout, cell_index
from .settings import Bounds, Point, Settings, check_clearance, check_point, check_value

if TYPE_CHECKING:
    from shapely.geometry.base import BaseGeometry

    from .optimal import ShortestPath

Cell = tuple[int, int]

CIRCLE_QUAD_SEGMENTS = 16
"""Segments per quarter circle of the polygons in :attr:`Scenario.geometry`."""
GEOMETRY_MARGIN = 1e-7
"""How far outside its circle each edge of ``scenario.geometry``'s polygons lies, as a fraction of r:
rounding puts a point on an edge within about 1e-15 r of it, never inside the circle."""

MAX_OCCUPANCY_CELLS = 10**8
"""The most fine cells :meth:`Scenario.occupancy` builds (a bool each)."""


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
    saved_kind: str | None = None
    """The verdict kind a saved failure had when it was saved (None for other origins)."""
    saved_length: float | None = None
    """A saved failure's path length when it was saved (None without one, or for other origins)."""


class Circle(NamedTuple):
    """A circular obstacle: centre (x, y) and radius r."""

    x: float
    y: float
    r: float


@dataclass(frozen=True)
class Workspace:
    """What stays fixed over a campaign: region, grid, start, goal and the endpoints' clearance."""

    bounds: Bounds
    grid: tuple[int, int]
    start: Point
    goal: Point
    clearance: float = 0.0
    """A cell holds no obstacle when its centre lies within r + clearance of the start or the goal,
    so every circle keeps more than ``clearance`` from both (0: the paper's rule). A finite number
    >= 0, else :class:`pytest_drt.SettingsError`."""
    robot_radius: float = 0.0
    """The robot is a disc of this radius: the oracle's collision verdict asks whether its centre's
    path comes closer than r + robot_radius to a centre (0: a point robot, the paper's)."""

    def __post_init__(self) -> None:
        """Every field checked as its setting is (a SettingsError naming it): Hypothesis prints
        failures as ``Workspace(...)`` code that users copy and edit (user trial 19: a grid of
        (6, 0) raised ZeroDivisionError, a start outside the region passed)."""
        bounds = check_value("region", self.bounds)
        object.__setattr__(self, "bounds", bounds)
        object.__setattr__(self, "grid", check_value("grid", self.grid))
        for name in ("start", "goal"):
            object.__setattr__(self, name, check_point(name, getattr(self, name), bounds))
        object.__setattr__(self, "clearance", check_clearance(self.clearance))
        object.__setattr__(self, "robot_radius", check_value("robot_radius", self.robot_radius))

    @classmethod
    def from_settings(cls, settings: Settings) -> Workspace:
        """The workspace of ``settings`` (one per distinct region, grid, ends, clearance and robot
        radius, with its cached arrays: a campaign, its strategy and its reports share it)."""
        return _workspace(
            settings.region, settings.grid, settings.start, settings.goal, settings.clearance, settings.robot_radius
        )

    def __reduce__(self) -> tuple[Any, ...]:
        # without the cached arrays
        return Workspace, (self.bounds, self.grid, self.start, self.goal, self.clearance, self.robot_radius)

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

    @cached_property
    def point_reach2(self) -> float:
        """The planner-side checks' squared reach without clearance: :func:`pytest_drt.geometry.reach2` of r."""
        return geometry.reach2(self.radius)

    @cached_property
    def oracle_reach2(self) -> float:
        """The oracle's squared reach for this robot: :func:`pytest_drt.geometry.oracle_reach2`."""
        return geometry.oracle_reach2(self.radius, self.robot_radius)

    @cached_property
    def tolerance(self) -> float:
        """How far a path's ends and points may stray: 1e-6 x max(width, height)."""
        return 1e-6 * max(self.width, self.height)

    def centre(self, i: int, j: int) -> Point:
        """Centre of cell (i, j)."""
        bx, by = self.cell_size
        return self.bounds[0] + (j + 0.5) * bx, self.bounds[1] + (i + 0.5) * by

    def cell_of(self, x: float, y: float) -> Cell:
        """The cell holding point (x, y); points on a shared edge belong to the higher cell, points
        outside the region to the nearest cell on its edge."""
        rows, cols = self.grid
        bx, by = self.cell_size
        return cell_index(y, self.bounds[1], by, rows), cell_index(x, self.bounds[0], bx, cols)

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
    def centre_axes(self) -> tuple[list[float], list[float]]:
        """The x of each column's centres and the y of each row's, as Python floats, for the scalar
        checks: cell (i, j)'s centre is (xs[j], ys[i]), the values of :attr:`centres`."""
        centres = self.centres
        return centres[0, :, 0].tolist(), centres[:, 0, 1].tolist()

    @cached_property
    def can_hold(self) -> np.ndarray:
        """Bool (rows, cols): False for cells whose centre lies within r + clearance of the start or
        the goal (with clearance 0: the cells whose circle would cover one of them)."""
        allowed = np.ones(self.grid, dtype=bool)
        reach = self.radius + self.clearance
        for point in (self.start, self.goal):
            distance = np.hypot(self.centres[..., 0] - point[0], self.centres[..., 1] - point[1])
            allowed &= distance > reach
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
                why = "its circle would cover the start or the goal"
                if self.clearance:
                    why = f"its circle would come within clearance={self.clearance:g} of the start or the goal"
                raise ValueError(f"cell {cell} never holds an obstacle: {why}")
            matrix[i, j] = True
        return matrix

    def scenario(self, matrix: Any, seed: int) -> Scenario:
        """The scenario with obstacles where ``matrix`` is true (cells that cannot hold one stay free)."""
        return Scenario(self, matrix, seed)


@functools.lru_cache(maxsize=64)
def _workspace(
    region: Bounds, grid: tuple[int, int], start: Point, goal: Point, clearance: float, robot_radius: float
) -> Workspace:
    return Workspace(region, grid, start, goal, clearance, robot_radius)


class Scenario:
    """One test case: the workspace, its obstacle matrix C and the planner's seed.

    ``matrix[i, j]`` is True where cell (i, j) holds an obstacle (C = 1 means obstacle), row 0 at
    the lowest y. The matrix is read-only.
    """

    def __init__(self, workspace: Workspace, matrix: Any, seed: int) -> None:
        if type(matrix) is np.ndarray and matrix.dtype.kind == "b" and matrix.shape == workspace.grid:
            cells = np.logical_and(matrix, workspace.can_hold)  # a strategy's draw: one new array
        else:
            cells = np.array(matrix, dtype=bool)
            if cells.shape != workspace.grid:
                raise ValueError(f"obstacle matrix has shape {cells.shape}, the grid is {workspace.grid}")
            cells &= workspace.can_hold
        cells.setflags(write=False)
        self.workspace = workspace
        self.matrix = cells
        self.seed = int(seed)
        self._bounds = workspace.bounds
        self._r = workspace.radius
        self._reach2 = workspace.point_reach2

    @cached_property
    def layout(self) -> Layout:
        """This scenario as :mod:`pytest_drt.geometry`'s scalar checks read it (the obstacle matrix
        as bytes): built on the first point or segment test."""
        space = self.workspace
        (xmin, ymin, xmax, ymax), (bx, by), (rows, cols) = space.bounds, space.cell_size, space.grid
        return Layout(xmin, ymin, xmax, ymax, bx, by, rows, cols, self.matrix.tobytes(), *space.centre_axes)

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

    @property
    def robot_radius(self) -> float:
        """The robot's radius (``robot_radius``): a planner for a disc robot keeps its path's
        centre at least r + robot_radius from every centre (``segment_is_free(..., clearance=
        scenario.robot_radius)``, ``occupancy(resolution, inflate=scenario.robot_radius)``)."""
        return self.workspace.robot_radius

    def shortest_path(self) -> ShortestPath | None:
        """The exact shortest path for the robot (a disc of ``robot_radius``) on this layout, or None
        when none exists (:func:`pytest_drt.optimal.shortest_path`; cached per layout): ``length``
        and ``points``, a polyline that itself passes the oracle. A reference planner, too."""
        from .optimal import shortest_path

        return shortest_path(self, self.robot_radius)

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
        """The obstacles as one shapely MultiPolygon: :meth:`polygons` with
        4 x :data:`CIRCLE_QUAD_SEGMENTS` (64) sides a circle.

        Each circle becomes a regular polygon drawn *around* it, its edges :data:`GEOMETRY_MARGIN`
        x r outside the circle (far beyond the touching tolerance), so a path that avoids this
        geometry, or runs along its edges, never enters a circle. For a disc robot, buffer it by
        ``scenario.robot_radius``, or take ``polygons(clearance=scenario.robot_radius)``.
        """
        return self.polygons(4 * CIRCLE_QUAD_SEGMENTS)

    def polygons(self, sides: int = 8, clearance: float = 0.0) -> BaseGeometry:
        """The obstacles as one shapely MultiPolygon of regular ``sides``-gons (a multiple of 4, at
        least 4), each drawn *around* its circle grown by ``clearance`` (pass
        ``scenario.robot_radius`` for a disc robot's centre), its edges :data:`GEOMETRY_MARGIN` x
        its radius outside: a path that avoids them, or runs along their edges, never enters a
        circle. Few sides suit a visibility graph (its cost grows with the vertices;
        :attr:`geometry` has 64 a circle). An edge faces each of the four neighbouring cells, so the
        corridors between neighbours and the room around the start and the goal stay as wide as the
        circles leave them; the corners, r / cos(pi / sides) out (8 % beyond r with 8 sides), point
        between them. With a clearance above b, neighbouring polygons overlap, which shapely calls
        an invalid MultiPolygon (``shapely.union_all`` merges them)."""
        if isinstance(sides, bool) or not isinstance(sides, int) or sides < 4 or sides % 4:
            raise ValueError(f"sides={sides!r} is not allowed: sides must be a whole multiple of 4, at least 4")
        if clearance != 0:
            self._grown_reach2(clearance)  # a ValueError for a clearance that is not a finite number >= 0
        import shapely

        if not self.obstacles:
            return shapely.MultiPolygon()
        outer = (self._r + clearance) * (1 + GEOMETRY_MARGIN) / math.cos(math.pi / sides)
        ring = outer * _symmetric_ring(sides)
        centres = np.array([(c.x, c.y) for c in self.obstacles])
        return shapely.multipolygons(shapely.polygons(centres[:, None, :] + ring[None, :, :]))

    def is_free(self, x: float, y: float, clearance: float = 0.0) -> bool:
        """True when (x, y) lies in the region and not strictly inside an obstacle grown by
        ``clearance`` (pass ``scenario.robot_radius`` for a disc robot's centre). O(1): a clearance
        below b keeps each grown circle inside its own cell; a larger one takes
        :meth:`segment_is_free`'s exact test of the point."""
        if clearance == 0:
            return geometry.point_is_free(x, y, self.layout, self._reach2)
        reach2 = self._grown_reach2(clearance)
        if clearance < self.workspace.margin:
            return geometry.point_is_free(x, y, self.layout, reach2)
        return geometry.segment_is_free(x, y, x, y, self.layout, reach2)

    def segment_is_free(self, x1: float, y1: float, x2: float, y2: float, clearance: float = 0.0) -> bool:
        """True when the segment stays in the region and never comes closer than r + clearance to a centre.

        Exact (segment-to-point distance), looking only at the circles whose centres lie within
        r + clearance of the segment's bounding box.
        """
        reach2 = self._reach2 if clearance == 0 else self._grown_reach2(clearance)
        return geometry.segment_is_free(x1, y1, x2, y2, self.layout, reach2)

    def _grown_reach2(self, clearance: float) -> float:
        """The squared reach of a circle grown by ``clearance`` (> 0; else ValueError saying what is allowed)."""
        if isinstance(clearance, bool) or not isinstance(clearance, Real) or not 0 < clearance < math.inf:
            raise ValueError(f"clearance={clearance!r} is not allowed: clearance must be a finite number >= 0")
        return geometry.reach2(self._r, clearance)

    def occupancy(self, resolution: float, inflate: float = 0.0) -> Occupancy:
        """A conservative occupancy grid of this scenario for grid planners, at ``resolution``.

        The region is cut into ny x nx fine cells, nx = ceil(width / resolution) and ny =
        ceil(height / resolution): cells of side ``resolution`` when it divides the width and the
        height, else slightly smaller, so the grid covers the region exactly and no cell lies partly
        outside it. A fine cell is **blocked** when some point of it, the cell taken closed (edges
        and corners included), lies within r + ``inflate`` of an obstacle's centre, that distance
        included: the centre's distance to the cell's closest point is <= r + inflate. So every
        point of a free cell is free (:meth:`is_free`) and lies further than r + inflate from every
        centre, and a straight move between the centres of two free cells that share an edge or a
        corner stays inside them. ``inflate`` (>= 0) is the robot's radius, or a safety margin.

        The fine cells each circle blocks are worked out once per grid (see :func:`_stamps`), so a
        campaign's grids cost about 0.1 ms each at resolution 0.5 on the default 100 x 100 region.
        Raises ValueError for a resolution that is not a finite number > 0 or that gives more than
        10^8 cells, or an inflate that is not a finite number >= 0.
        """
        if isinstance(resolution, bool) or not isinstance(resolution, Real) or not 0 < resolution < math.inf:
            raise ValueError(
                f"resolution={resolution!r} is not allowed: resolution must be a finite number > 0 (a fine cell's side)"
            )
        if isinstance(inflate, bool) or not isinstance(inflate, Real) or not 0 <= inflate < math.inf:
            raise ValueError(
                f"inflate={inflate!r} is not allowed: inflate must be a finite number >= 0 "
                "(how far beyond r a fine cell counts as blocked: the robot's radius)"
            )
        xmin, ymin, xmax, ymax = self._bounds
        counts = [max(1, math.ceil(extent / resolution * (1 - 1e-12))) for extent in (xmax - xmin, ymax - ymin)]
        if counts[0] * counts[1] > MAX_OCCUPANCY_CELLS:
            raise ValueError(
                f"resolution={resolution!r} is not allowed: it gives {counts[1]} x {counts[0]} fine cells, "
                f"more than {MAX_OCCUPANCY_CELLS:,}"
            )
        x_edges = _edges(xmin, xmax, counts[0])
        y_edges = _edges(ymin, ymax, counts[1])
        stamps = _stamps(self.workspace, counts[0], counts[1], float(inflate))
        if stamps is None:
            blocked = _blocked(x_edges, y_edges, self.workspace.centres[self.matrix], self._r, float(inflate))
        else:  # the fine cells each circle blocks, worked out once for the grid: the same cells
            indices, offsets = stamps
            held = np.flatnonzero(self.matrix).tolist()
            blocked = np.zeros(counts[0] * counts[1], dtype=bool)
            if held:
                blocked[np.concatenate([indices[offsets[k] : offsets[k + 1]] for k in held])] = True
            blocked = blocked.reshape(counts[1], counts[0])
        return Occupancy(blocked, x_edges, y_edges, float(inflate), self.start, self.goal)

    def __repr__(self) -> str:
        rows, cols = self.grid
        return f"Scenario({rows}x{cols} grid, {len(self.cells)} obstacles, seed={self.seed})"


def _edges(low: float, high: float, count: int) -> np.ndarray:
    """``count + 1`` increasing cell edges from ``low`` to exactly ``high``."""
    edges = low + np.arange(count + 1) * ((high - low) / count)
    edges[-1] = high
    clipped: np.ndarray = np.minimum(edges, high)
    return clipped


STAMP_CELLS = 1 << 20
"""At most this many (circle, blocked fine cell) pairs are kept per grid by :func:`_stamps` (8 MB);
a finer grid computes its blocked cells per scenario instead."""


@functools.lru_cache(maxsize=4)
def _stamps(workspace: Workspace, nx: int, ny: int, inflate: float) -> tuple[np.ndarray, np.ndarray] | None:
    """For the fine grid of nx x ny cells over ``workspace``'s region: the flat indices of the fine
    cells each cell's circle blocks, by circle (``indices[offsets[k] : offsets[k + 1]]`` for cell
    k = i * cols + j), the cells :func:`_blocked` finds; None when the windows of every circle hold
    more than :data:`STAMP_CELLS` fine cells. A campaign's scenarios share a workspace and a
    planner its resolution, so each occupancy grid is then one scatter of its circles' cells."""
    xmin, ymin, xmax, ymax = workspace.bounds
    x_edges, y_edges = _edges(xmin, xmax, nx), _edges(ymin, ymax, ny)
    centres = workspace.centres.reshape(-1, 2)
    radius = workspace.radius
    x_first, width, y_first, height = _windows(x_edges, y_edges, centres, radius + inflate)
    if len(centres) * width * height > STAMP_CELLS:
        return None
    near, rows, cols = _near(x_edges, y_edges, centres, x_first, y_first, width, height, radius, inflate)
    which, row, col = np.nonzero(near)  # by circle, then row-major in its window
    indices = rows[which, row] * nx + cols[which, col]
    offsets = np.zeros(len(centres) + 1, dtype=np.intp)
    offsets[1:] = np.cumsum(np.bincount(which, minlength=len(centres)))
    return indices, offsets


_CHUNK = 1 << 20
"""How many (obstacle, fine cell) distances :func:`_blocked` holds at once."""

_SMALL_WINDOW = 400
"""Windows of at most this many fine cells are marked by one scatter, larger ones by a slice each."""


def _window(centres: np.ndarray, origin: float, size: float, count: int, reach: float) -> tuple[np.ndarray, int]:
    """Per centre coordinate, the first index of a window of fine cells, and the window's width:
    the window holds every cell within ``reach`` of the coordinate (one cell of slack each side)."""
    width = min(count, math.ceil(2 * reach / size) + 4)
    first = geometry.cell_indices(centres - reach, origin, size, count) - 1
    return np.minimum(np.maximum(first, 0), count - width), width  # np.clip's numbers, for less


def _windows(
    x_edges: np.ndarray, y_edges: np.ndarray, centres: np.ndarray, reach: float
) -> tuple[np.ndarray, int, np.ndarray, int]:
    """Each centre's window of fine cells (:func:`_window`) along x, its width, along y, its height."""
    nx, ny = len(x_edges) - 1, len(y_edges) - 1
    x_first, width = _window(centres[:, 0], x_edges[0], (x_edges[-1] - x_edges[0]) / nx, nx, reach)
    y_first, height = _window(centres[:, 1], y_edges[0], (y_edges[-1] - y_edges[0]) / ny, ny, reach)
    return x_first, width, y_first, height


def _near(
    x_edges: np.ndarray,
    y_edges: np.ndarray,
    centres: np.ndarray,
    x_first: np.ndarray,
    y_first: np.ndarray,
    width: int,
    height: int,
    radius: float,
    inflate: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Bool (k, height, width): which fine cells of each centre's window the circle blocks (see
    :func:`_blocked`), with the windows' rows (k, height) and columns (k, width)."""
    cx = centres[:, 0, None]
    cy = centres[:, 1, None]
    cols = x_first[:, None] + np.arange(width)  # (k, width)
    rows = y_first[:, None] + np.arange(height)  # (k, height)
    gx = np.maximum(np.maximum(x_edges[cols] - cx, cx - x_edges[cols + 1]), 0.0)
    gy = np.maximum(np.maximum(y_edges[rows] - cy, cy - y_edges[rows + 1]), 0.0)
    near = (gy * gy)[:, :, None] + (gx * gx)[:, None, :] <= geometry.blocking_reach2(radius, inflate)
    return near, rows, cols


def _blocked(
    x_edges: np.ndarray, y_edges: np.ndarray, centres: np.ndarray, radius: float, inflate: float
) -> np.ndarray:
    """Bool (ny, nx): True for every closed fine cell whose closest point to some centre lies at
    distance <= radius + inflate (its square at most :func:`geometry.blocking_reach2
    <pytest_drt.geometry.blocking_reach2>`: exact, no touching tolerance, so the grid stays conservative).

    The closest point's offsets are computed as ``is_free`` computes a point's (a difference, then
    squares summed), and rounding is monotone: a cell found free has every point free.
    """
    nx, ny = len(x_edges) - 1, len(y_edges) - 1
    blocked = np.zeros((ny, nx), dtype=bool)
    if len(centres) == 0:
        return blocked
    x_first, width, y_first, height = _windows(x_edges, y_edges, centres, radius + inflate)
    step = max(1, _CHUNK // (width * height))
    for begin in range(0, len(centres), step):
        part = slice(begin, begin + step)
        near, rows, cols = _near(
            x_edges, y_edges, centres[part], x_first[part], y_first[part], width, height, radius, inflate
        )
        if width * height <= _SMALL_WINDOW:  # many small windows: one scatter
            which, row, col = np.nonzero(near)
            blocked[rows[which, row], cols[which, col]] = True
        else:  # few large ones: one slice each
            for k, (row, col) in enumerate(zip(y_first[part].tolist(), x_first[part].tolist())):
                blocked[row : row + height, col : col + width] |= near[k]
    return blocked


def _index(edges: np.ndarray, value: float) -> int:
    """The cell of ``edges`` holding ``value``: a shared edge belongs to the higher cell, values
    beyond the first or last edge to the first or last cell."""
    index = int(np.searchsorted(edges, value, side="right")) - 1
    return min(max(index, 0), len(edges) - 2)


class Occupancy:
    """A conservative occupancy grid of one scenario, for grid planners: see :meth:`Scenario.occupancy`.

    ``blocked`` (and its negation ``free``) is a read-only bool array of ``shape`` (ny, nx), row 0
    at the lowest y as in the obstacle matrix: ``blocked[row, col]``. ``start`` and ``goal`` are the
    (row, col) of the fine cells holding the scenario's start and goal; :meth:`path` turns a list of
    (row, col) from the start's cell to the goal's into the points a planner returns.
    """

    def __init__(
        self, blocked: np.ndarray, x_edges: np.ndarray, y_edges: np.ndarray, inflate: float, start: Point, goal: Point
    ) -> None:
        blocked.flags.writeable = False
        free = ~blocked
        free.flags.writeable = False
        self.blocked = blocked
        """Bool (ny, nx): True where some point of the fine cell lies within r + inflate of a centre."""
        self.free = free
        """Bool (ny, nx): ``~blocked``; every point of a free cell is further than r + inflate from every centre."""
        self.inflate = inflate
        """How far beyond r a cell counts as blocked."""
        self._x_edges = x_edges
        self._y_edges = y_edges
        self._start_point = start
        self._goal_point = goal
        self.start: Cell = self.cell(*start)
        """(row, col) of the fine cell holding the scenario's start."""
        self.goal: Cell = self.cell(*goal)
        """(row, col) of the fine cell holding the scenario's goal."""

    @property
    def shape(self) -> tuple[int, int]:
        """(ny, nx): rows and columns of fine cells."""
        return self.blocked.shape[0], self.blocked.shape[1]

    @property
    def origin(self) -> Point:
        """(xmin, ymin): the region's lower-left corner, the lower-left corner of cell (0, 0)."""
        return float(self._x_edges[0]), float(self._y_edges[0])

    @property
    def cell_size(self) -> tuple[float, float]:
        """(dx, dy): a fine cell's width and height (the resolution, or slightly less)."""
        ny, nx = self.shape
        return (
            float(self._x_edges[-1] - self._x_edges[0]) / nx,
            float(self._y_edges[-1] - self._y_edges[0]) / ny,
        )

    def cell(self, x: float, y: float) -> Cell:
        """(row, col) of the fine cell holding (x, y): a point on a shared edge belongs to the higher
        cell, a point outside the region to the nearest cell on its edge."""
        return _index(self._y_edges, y), _index(self._x_edges, x)

    def extent(self, row: int, col: int) -> Bounds:
        """(x0, y0, x1, y1): the closed fine cell (row, col)."""
        x = self._x_edges
        y = self._y_edges
        return float(x[col]), float(y[row]), float(x[col + 1]), float(y[row + 1])

    def centre(self, row: int, col: int) -> Point:
        """The centre (x, y) of fine cell (row, col)."""
        x0, y0, x1, y1 = self.extent(row, col)
        return (x0 + x1) / 2, (y0 + y1) / 2

    def path(self, cells: Iterable[tuple[int, int]]) -> list[Point]:
        """The points a planner returns for a path of fine cells: the start, the centre of each cell
        of ``cells`` ((row, col), from the start's cell to the goal's), then the goal.

        When every cell is free and each follows the one before it as one of its 8 neighbours,
        every segment stays inside free cells (a diagonal move passes through the shared corner).
        """
        if isinstance(cells, np.ndarray):
            if cells.size and (cells.ndim != 2 or cells.shape[1] != 2):
                raise ValueError(f"cells must be (row, col) pairs, got an array of shape {cells.shape}")
            pairs: Any = cells.T
        else:
            listed = cells if isinstance(cells, (list, tuple)) else list(cells)
            if listed and set(map(len, listed)) != {2}:
                raise ValueError("cells must be (row, col) pairs, each of two indices")
            pairs = tuple(zip(*listed))  # the rows, then the columns: numpy reads two flat lists quickly
        if not len(pairs):
            return [self._start_point, self._goal_point]
        rows, cols = np.asarray(pairs[0]).astype(np.intp), np.asarray(pairs[1]).astype(np.intp)  # int() of each
        x, y = self._x_edges, self._y_edges
        xs, ys = (x[cols] + x[cols + 1]) / 2, (y[rows] + y[rows + 1]) / 2  # centre()'s floats, all at once
        return [self._start_point, *zip(xs.tolist(), ys.tolist()), self._goal_point]

    def __repr__(self) -> str:
        ny, nx = self.shape
        return f"Occupancy({ny}x{nx} cells of {self.cell_size[0]:g} x {self.cell_size[1]:g}, inflate={self.inflate:g})"


def _symmetric_ring(sides: int) -> np.ndarray:
    """The unit ``sides``-gon (a multiple of 4) with its corners between the axes, counterclockwise
    from pi / sides, symmetric to the bit: the other quadrants mirror the first, which mirrors
    itself across the diagonal. A corner and its mirror image then share a coordinate exactly,
    where cos and sin of mirrored angles differ in the last bit, which trips visibility-graph
    planners' inside-the-polygon tests (pyvisgraph drew a chord through an octagon)."""
    quarter = sides // 4
    cosines = np.cos(np.pi * (2 * np.arange(quarter) + 1) / sides)
    first = np.column_stack([cosines, cosines[::-1]])  # sin(t) = cos(pi / 2 - t), the same floats
    second = first[::-1] * (-1.0, 1.0)
    third = first * (-1.0, -1.0)
    fourth = first[::-1] * (1.0, -1.0)
    return np.concatenate([first, second, third, fourth])
