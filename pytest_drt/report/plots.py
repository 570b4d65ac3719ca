"""The report's plots, drawn with matplotlib's object API (no pyplot; matplotlib's settings only
change inside :func:`svg_of`, for the time of one ``savefig``) and returned as ``data:`` URIs of
compact SVG, so the page needs no other file and no network.

Maps and heat maps share one orientation, the obstacle matrix's: row 0 at the bottom (lowest y),
column 0 at the left, each cell labelled with its index on the axes (the regression line's
``(row, col)``), the region's coordinates on the top and right axes.
"""

from __future__ import annotations

import io
import math
import re
from typing import Any, Literal

import numpy as np
from matplotlib import rc_context
from matplotlib.figure import Figure

from ..kinds import LENGTHLESS_KINDS, SCORED_KINDS, VERDICT_KINDS
from ..wording import plural

DRT_COLOUR = "#1f5fbf"
RANDOM_COLOUR = "#222222"
BUDGET_COLOUR = "#c0392b"
OFFENDING_COLOUR = "#d81b60"
DEEPEST_COLOUR = "#f57c00"
"""A collision's deepest segment, when it is not the first (which :data:`OFFENDING_COLOUR` marks)."""
START_COLOUR = "#27ae60"
OBSTACLE_FACE, OBSTACLE_EDGE = "#9aa5b1", "#4a5560"
GRID_COLOUR = "#d5dae0"

MARKED_POINTS = 60
"""Lines of at most this many points also get a marker per point: a one-scenario campaign is a dot,
a short one shows each scenario; a longer line shows them as its corners."""
GRID_LINES = 60
"""The cell grid is drawn when neither side has more cells than this (finer, it is a grey blur)."""
LABELLED_CELLS = 20
"""Up to this many rows (columns) every index is labelled; beyond, evenly spaced ones."""
SPACED_LABELS = 8
"""Beyond :data:`LABELLED_CELLS`, about this many labels per side (they must not run into each other)."""
HEAT_MAP_LABELS = 5
"""Heat maps label at most about this many rows and columns each (every other one of 9)."""
RASTER_OBSTACLES = 1_500
"""A map with more obstacles than this draws them as one embedded image, not one SVG shape each:
a 200 x 200 map stays a few hundred kB."""
RASTER_DPI = 150
"""Resolution of what is embedded as an image: dense obstacles, heat maps are embedded pixel for cell."""
MAP_RASTER_DPI = 100
"""A map's dense obstacles are embedded at this resolution: about one image pixel per CSS pixel of the
map on the page (its drawing time and size grow with the square)."""
MAP_WIDTH = 10.0
"""A map's width in inches (its SVG about 620 pt, 830 CSS pixels, wide): cells, row and column
indices and the legend stay readable, on a 30 x 30 grid too."""
MAP_FONT = 12.0
"""Font size, in points, of a map's row and column indices and axis names (its legend is a point smaller)."""
HEAT_MAP_WIDTH = 3.0
"""Each heat map's width in inches; :data:`HEAT_MAP_COLUMNS` of them side by side fill the page's width."""
HEAT_MAP_COLUMNS = 3
"""Heat maps per row: the five snapshots of a campaign are two rows."""
HEAT_MAP_FONT = 10.0
"""Font size, in points, of a heat map's indices and title."""
SVG_SALT = "pytest-drt"
"""matplotlib's SVG ids hash this fixed salt instead of a random one: the same data gives the same
page. Text is written as text (``svg.fonttype`` none: DejaVu Sans, else the browser's sans-serif),
not as a path per glyph, a third of the size."""
_GEOMETRY = re.compile(r'( (?:d|x|y|x1|x2|y1|y2|transform|points)=")([^"]*)"')
_DECIMALS = re.compile(r"(\d\.\d)\d+")
_BETWEEN_TAGS = re.compile(r">\s+<")
_ESCAPES = {"%": "%25", "#": "%23", '"': "%22", "\n": "%0A", "\t": "%09", "\r": "%0D", "&": "&amp;"}


def compact_svg(svg: str) -> str:
    """matplotlib's SVG without its XML declaration, doctype (a DTD address nothing needs),
    metadata, groups' names, null rotations and the indentation between tags, and with coordinates
    rounded to a tenth of a point (text is left alone)."""
    svg = re.sub(r"<metadata>.*?</metadata>|<\?xml[^>]*\?>|<!DOCTYPE[^>]*>", "", svg, flags=re.S)
    svg = re.sub(r'<g id="[^"]*">', "<g>", svg)  # artists' names: nothing refers to them
    svg = re.sub(r' transform="rotate\(-0 [^"]*\)"', "", svg)  # text at an angle of 0
    svg = _BETWEEN_TAGS.sub("><", svg)
    svg = re.sub(r"\s*\n\s*", " ", svg)
    return _GEOMETRY.sub(lambda found: found.group(1) + _DECIMALS.sub(r"\1", found.group(2)) + '"', svg)


def svg_of(figure: Figure, dpi: float = RASTER_DPI) -> str:
    """The figure as compact SVG; what is rasterized is embedded at ``dpi``."""
    buffer = io.BytesIO()
    with rc_context({"svg.hashsalt": SVG_SALT, "svg.fonttype": "none", "font.sans-serif": ["DejaVu Sans"]}):
        figure.savefig(buffer, format="svg", bbox_inches="tight", metadata={"Date": None}, dpi=dpi)
    return compact_svg(buffer.getvalue().decode("utf-8"))


def data_uri(figure: Figure, dpi: float = RASTER_DPI) -> str:
    """The figure as a ``data:`` URI of its SVG, ready for a double-quoted HTML attribute: the SVG
    is percent-encoded only where a URL or the attribute needs it (``%``, ``#``, ``"``, line breaks)
    and ``&`` written ``&amp;``; a third smaller than base64."""
    encoded = re.sub(r'[%#"\n\t\r&]', lambda found: _ESCAPES[found.group(0)], svg_of(figure, dpi))
    return "data:image/svg+xml;charset=utf-8," + encoded


def colour_of(campaign: dict[str, Any]) -> str:
    return DRT_COLOUR if campaign["role"] == "main" else RANDOM_COLOUR


LEAST_FILL = 0.25
"""The share of the lengths plot's height the paths must keep when the budget (or ratio) line is
drawn above them; a line further up is named in the legend only (a budget of 1000 squashed
lengths of 110-170 to the bottom; user trial 17)."""


def _keeps_paths_readable(bound: float, low: float, high: float) -> bool:
    """Whether a line at ``bound`` leaves paths from ``low`` (the shortest, or a ratio's 1) to
    ``high`` :data:`LEAST_FILL` of the height from ``low`` (paths of one length count as a tenth of
    it tall)."""
    return bound <= high or max(high - low, 0.1 * high) >= LEAST_FILL * (bound - low)


def lengths_plot(campaigns: list[dict[str, Any]], budget: float | None, ratio: float | None = None) -> str:
    """:func:`lengths_figure` as a data URI."""
    return data_uri(lengths_figure(campaigns, budget, ratio))


def lengths_figure(campaigns: list[dict[str, Any]], budget: float | None, ratio: float | None = None) -> Figure:
    """The paper's Fig. 2(b): path length per scenario, the running longest, and the budget line;
    with a ``ratio`` bound, each path's length / the layout's optimum and the ratio line instead
    (what a ratio test is judged by; lengths of different layouts do not compare).

    Every scenario with a length is a point (with a marker when there are few); verdicts without a
    length (no_path, error, crash, timeout, invalid) get a strip of their own below, one row per
    kind, so they neither vanish nor squash the lengths towards 0. Scenario numbers are whole, the
    legend sits outside the data, and every campaign is in it, also one without any length."""
    from matplotlib.lines import Line2D
    from matplotlib.ticker import MaxNLocator

    strip_kinds = [k for k in LENGTHLESS_KINDS if any(k in c["kinds"] for c in campaigns)]
    strip = 0.22 * len(strip_kinds) + 0.25 if strip_kinds else 0.0
    figure = Figure(figsize=(7.5, 3.2 + strip))
    if strip_kinds:
        axes, bar = figure.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3.2, strip], "hspace": 0.08})
    else:
        axes, bar = figure.add_subplot(), None
    handles: list[Any] = []
    measure = "length / optimum" if ratio is not None else "length"
    most = max((c["scenarios"] for c in campaigns), default=0)
    for rank, campaign in enumerate(campaigns):
        colour = colour_of(campaign)
        style: Literal["-", "--"] = "-" if campaign["role"] == "main" else "--"
        label = campaign["label"]
        values = campaign["ratios"] if ratio is not None else campaign["lengths"]
        points = [(k + 1, value) for k, value in enumerate(values) if value is not None]
        if points:
            xs, ys = zip(*points)
            marker = "." if len(points) <= MARKED_POINTS else None
            (line,) = axes.plot(
                xs,
                ys,
                style,
                color=colour,
                linewidth=0.8,
                alpha=0.6,
                marker=marker,
                markersize=4,
                label=f"{label}: {measure}",
            )
            running = np.maximum.accumulate(np.asarray(ys, dtype=float))
            (longest,) = axes.plot(
                xs,
                running,
                style,
                color=colour,
                linewidth=2.0,
                drawstyle="steps-post",
                label=f"{label}: {'largest' if ratio is not None else 'longest'} so far",
            )
            handles += [line, longest]
            failed = [
                (k + 1, value)
                for k, (value, kind) in enumerate(zip(values, campaign["kinds"]))
                if value is not None and kind not in SCORED_KINDS
            ]
            if failed:
                fx, fy = zip(*failed)
                kinds = sorted({campaign["kinds"][k - 1] for k in fx}, key=VERDICT_KINDS.index)
                (marks,) = axes.plot(
                    fx,
                    fy,
                    "o",
                    color=colour,
                    markerfacecolor="none",
                    markersize=7,
                    label=f"{label}: {', '.join(kinds)}",
                )
                handles.append(marks)
        else:
            count = campaign["scenarios"]
            what = "ratio" if ratio is not None else "path length"
            handles.append(
                Line2D(
                    [],
                    [],
                    linestyle=style,
                    color=colour,
                    label=f"{label}: no {what} in {plural(count, 'scenario')}",
                )
            )
        if bar is not None:
            offset = 0.18 * (rank - (len(campaigns) - 1) / 2)
            found = [
                (k + 1, strip_kinds.index(kind) + offset)
                for k, kind in enumerate(campaign["kinds"])
                if kind in strip_kinds
            ]
            if found:
                bx, by = zip(*found)
                (marks,) = bar.plot(
                    bx, by, "x" if campaign["role"] == "main" else "+", color=colour, markersize=6, linestyle="none"
                )
                marks.set_label(f"{label}: verdict without a length (strip below)")
                handles.append(marks)
    bound, name = (ratio, "ratio") if ratio is not None else (budget, "budget")
    drawn = [value for c in campaigns for value in (c["ratios"] if ratio is not None else c["lengths"]) if value]
    low = 1.0 if ratio is not None else min(drawn, default=0.0)  # a ratio's floor is the optimum's 1
    if bound is not None and drawn and _keeps_paths_readable(bound, low, max(drawn)):
        handles.append(
            axes.axhline(bound, color=BUDGET_COLOUR, linewidth=1.2, linestyle=":", label=f"{name} {bound:g}")
        )
    elif bound is not None:  # far above the paths (or none to draw): a line there would squash them flat
        where = "above the plot" if drawn else "no path to draw against it"
        handles.append(Line2D([], [], color=BUDGET_COLOUR, linestyle=":", label=f"{name} {bound:g} ({where})"))
    axes.set_ylabel("path length / optimum" if ratio is not None else "path length")
    axes.grid(alpha=0.3)
    lowest = bar if bar is not None else axes
    lowest.set_xlabel("scenario")
    lowest.xaxis.set_major_locator(MaxNLocator(integer=True, min_n_ticks=1))
    lowest.set_xlim(0.5, max(most, 1) + 0.5)
    if bar is not None:
        bar.set_yticks(range(len(strip_kinds)), strip_kinds, fontsize=7)
        bar.set_ylim(-0.6, len(strip_kinds) - 0.4)
        bar.grid(axis="x", alpha=0.3)
        for row in range(len(strip_kinds)):
            bar.axhline(row, color=GRID_COLOUR, linewidth=0.6, zorder=0)
    axes.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    return figure


def index_ticks(count: int, most: int = LABELLED_CELLS) -> list[int]:
    """The cell indices to label along a side of ``count`` cells: all of them up to ``most``,
    else multiples of a round step (1, 2, 5, 10, 20, ...) giving at most ``most`` and at most
    :data:`SPACED_LABELS` labels, and the last index."""
    if count <= most:
        return list(range(count))
    raw = count / min(most, SPACED_LABELS)
    step = min(s * 10**e for e in range(int(math.log10(raw)) + 2) for s in (1, 2, 5) if s * 10**e >= raw)
    ticks = list(range(0, count, step))
    if count - 1 - ticks[-1] >= step / 2:
        ticks.append(count - 1)
    return ticks


def cell_axes(
    axes: Any,
    geometry: dict[str, Any],
    fontsize: float = MAP_FONT,
    coordinates: bool = True,
    most: int = LABELLED_CELLS,
) -> None:
    """Label ``axes`` (in region coordinates) by cell: column indices below, row indices on the
    left (row 0 at the bottom); the region's x and y on the top and right when ``coordinates``."""
    xmin, ymin, xmax, ymax = geometry["region"]
    rows, cols = geometry["grid"]
    bx, by = (xmax - xmin) / cols, (ymax - ymin) / rows
    columns, lines = index_ticks(cols, most), index_ticks(rows, most)
    axes.set_xticks([xmin + (j + 0.5) * bx for j in columns], [str(j) for j in columns], fontsize=fontsize)
    axes.set_yticks([ymin + (i + 0.5) * by for i in lines], [str(i) for i in lines], fontsize=fontsize)
    axes.tick_params(length=3, pad=2)
    axes.set_xlabel("column", fontsize=fontsize, labelpad=2)
    axes.set_ylabel("row (0 = lowest y)", fontsize=fontsize, labelpad=2)
    if coordinates:
        for side in (axes.secondary_xaxis("top"), axes.secondary_yaxis("right")):
            side.tick_params(labelsize=fontsize - 2, colors="#777777", length=3, pad=2)


def endpoints(axes: Any, geometry: dict[str, Any], size: float = 1.0) -> list[Any]:
    """The start (a green disc) and the goal (a red star), never clipped at the region's edge."""
    (start,) = axes.plot(
        *geometry["start"],
        "o",
        color=START_COLOUR,
        markeredgecolor="white",
        markersize=8 * size,
        label="start",
        zorder=6,
    )
    (goal,) = axes.plot(
        *geometry["goal"],
        "*",
        color=BUDGET_COLOUR,
        markeredgecolor="white",
        markersize=13 * size,
        label="goal",
        zorder=6,
    )
    start.set_clip_on(False)
    goal.set_clip_on(False)
    return [start, goal]


def scenario_plot(
    scenario: dict[str, Any], geometry: dict[str, Any], budget: float | None = None, robot_radius: float = 0.0
) -> str:
    """:func:`scenario_figure` as a data URI (dense obstacles at :data:`MAP_RASTER_DPI`)."""
    return data_uri(scenario_figure(scenario, geometry, budget, robot_radius), MAP_RASTER_DPI)


def scenario_figure(
    scenario: dict[str, Any], geometry: dict[str, Any], budget: float | None = None, robot_radius: float = 0.0
) -> Figure:
    """The paper's Fig. 2(c), readable against the regression line: the cell grid, each row and
    column labelled with its index (row 0 at the bottom, as in the matrix), circles, start, goal,
    the planner's path and a legend; a collision's segment and the circle it enters in a colour of
    their own (the deepest colliding segment and its circle in another, when it is not the first);
    a budget failure's length, budget and straight-line distance written on the map. For a disc
    robot (``robot_radius`` > 0) each circle's reach, r + the robot's radius, is dashed around it,
    and a collision's circle is drawn at that reach, the one the path entered."""
    from matplotlib.collections import EllipseCollection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Rectangle

    xmin, ymin, xmax, ymax = geometry["region"]
    rows, cols = geometry["grid"]
    width, height = xmax - xmin, ymax - ymin
    radius = geometry["radius"]
    figure = Figure(figsize=(MAP_WIDTH, MAP_WIDTH * height / width + 1.6))
    axes = figure.add_subplot()
    axes.set_xlim(xmin - 0.02 * width, xmax + 0.02 * width)
    axes.set_ylim(ymin - 0.02 * height, ymax + 0.02 * height)
    axes.set_autoscale_on(False)  # the region, wherever a failing path goes (near float's limits, even)
    axes.add_patch(Rectangle((xmin, ymin), width, height, fill=False, edgecolor="#555555", linewidth=1.2))
    if max(rows, cols) <= GRID_LINES:
        axes.vlines(np.linspace(xmin, xmax, cols + 1)[1:-1], ymin, ymax, colors=GRID_COLOUR, linewidth=0.8, zorder=0)
        axes.hlines(np.linspace(ymin, ymax, rows + 1)[1:-1], xmin, xmax, colors=GRID_COLOUR, linewidth=0.8, zorder=0)
    cells = np.asarray(scenario["obstacles"], dtype=float).reshape(-1, 2)
    handles: list[Any] = []
    if len(cells):
        centres = np.column_stack(
            [xmin + (cells[:, 1] + 0.5) * width / cols, ymin + (cells[:, 0] + 0.5) * height / rows]
        )
        dense = len(cells) > RASTER_OBSTACLES  # a pixel or two each: drawn darker, without an edge
        circles = EllipseCollection(
            2 * radius,
            2 * radius,
            0.0,
            units="xy",
            offsets=centres,
            offset_transform=axes.transData,
            facecolors=OBSTACLE_EDGE if dense else OBSTACLE_FACE,
            edgecolors=OBSTACLE_EDGE,
            linewidths=0.0 if dense else 1.0,
            zorder=2,
        )
        circles.set_rasterized(dense)
        axes.add_collection(circles)
        if robot_radius > 0:  # where the robot's centre may not go
            reach = EllipseCollection(
                2 * (radius + robot_radius),
                2 * (radius + robot_radius),
                0.0,
                units="xy",
                offsets=centres,
                offset_transform=axes.transData,
                facecolors="none",
                edgecolors=OBSTACLE_EDGE,
                linewidths=0.8,
                linestyles="--",
                zorder=2,
            )
            reach.set_rasterized(dense)
            axes.add_collection(reach)
    handles.append(
        Line2D(
            [],
            [],
            marker="o",
            linestyle="none",
            markersize=11,
            markerfacecolor=OBSTACLE_FACE,
            markeredgecolor=OBSTACLE_EDGE,
            label=f"obstacle ({len(cells)})",
        )
    )
    if robot_radius > 0 and len(cells):
        handles.append(
            Line2D(
                [],
                [],
                color=OBSTACLE_EDGE,
                linewidth=0.8,
                linestyle="--",
                label=f"obstacle + robot radius {robot_radius:g}",
            )
        )
    path = scenario["path"]
    if path:
        xs, ys = zip(*path)
        (line,) = axes.plot(xs, ys, "-", color=DRT_COLOUR, linewidth=2.2, zorder=4, label="planner's path")
        if len(path) <= MARKED_POINTS:
            line.set_marker(".")
            line.set_markersize(5)
        handles.append(line)
    best = scenario.get("optimum_path")
    if best:
        xs, ys = zip(*best)
        label = f"shortest path for the robot ({scenario['optimum']:.1f})"
        (shortest,) = axes.plot(xs, ys, "--", color="#2e7d32", linewidth=1.6, zorder=3, label=label)
        handles.append(shortest)
    handles += endpoints(axes, geometry, size=1.5)
    collision = scenario.get("collision")
    if collision is not None:
        reach = radius + robot_radius  # the reach the segment came inside
        (i, j) = collision["cell"]
        label = f"segment {collision['segment']}: enters cell ({i}, {j})"
        handles.append(
            _mark_segment(axes, geometry, collision["points"], collision["cell"], reach, OFFENDING_COLOUR, label)
        )
        deepest = collision.get("deepest")
        if deepest is not None and deepest["segment"] != collision["segment"]:  # the text names it too
            (i, j) = deepest["cell"]
            label = f"segment {deepest['segment']}: deepest, by {deepest['depth']:.3g}, cell ({i}, {j})"
            handles.append(
                _mark_segment(axes, geometry, deepest["points"], deepest["cell"], reach, DEEPEST_COLOUR, label)
            )
    length = scenario["length"]
    if scenario["kind"] == "budget" and length is not None and budget is not None:
        straight = geometry["straight_line"]
        (chord,) = axes.plot(
            *zip(geometry["start"], geometry["goal"]),
            ":",
            color="#555555",
            linewidth=1.5,
            zorder=3,
            label=f"straight line {straight:.1f}",
        )
        handles.append(chord)
        ratio = f" (path {length / straight:.2f} x)" if straight > 0 else ""
        axes.set_title(  # above the map, where it hides no obstacle
            f"path {length:.1f} > budget {budget:g}, straight line {straight:.1f}{ratio}",
            fontsize=MAP_FONT,
            color=BUDGET_COLOUR,
            pad=22,
        )
    axes.set_aspect("equal")
    cell_axes(axes, geometry)
    axes.legend(
        handles=handles,
        fontsize=MAP_FONT - 1,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.08),
        ncol=3,
        frameon=False,
        handlelength=2.0,
        columnspacing=1.4,
    )
    return figure


def _mark_segment(
    axes: Any, geometry: dict[str, Any], points: Any, cell: Any, reach: float, colour: str, label: str
) -> Any:
    """A colliding segment drawn thick in ``colour``, and the circle it enters at ``reach`` (r plus
    the robot's radius) around the centre of ``cell``; returns the segment's line for the legend."""
    from matplotlib.patches import Circle

    xmin, ymin, xmax, ymax = geometry["region"]
    rows, cols = geometry["grid"]
    (a, b), (i, j) = points, cell
    (line,) = axes.plot(
        [a[0], b[0]], [a[1], b[1]], "-", color=colour, linewidth=4.8, solid_capstyle="round", zorder=5, label=label
    )
    centre = (xmin + (j + 0.5) * (xmax - xmin) / cols, ymin + (i + 0.5) * (ymax - ymin) / rows)
    axes.add_patch(Circle(centre, reach, fill=False, edgecolor=colour, linewidth=3.0, zorder=5))
    return line


def profile_plot(snapshots: list[dict[str, Any]], scenarios: int, geometry: dict[str, Any] | None = None) -> str:
    """:func:`profile_figure` as a data URI."""
    return data_uri(profile_figure(snapshots, scenarios, geometry))


def profile_figure(snapshots: list[dict[str, Any]], scenarios: int, geometry: dict[str, Any] | None = None) -> Figure:
    """The test profile X as heat maps, at a few points of the campaign and at its end, in the
    maps' orientation (row 0 at the bottom) with row and column indices and the start and goal;
    :data:`HEAT_MAP_COLUMNS` to a row, large enough to read."""
    count = max(len(snapshots), 1)
    columns = min(count, HEAT_MAP_COLUMNS)
    lines = -(-count // columns)
    first = np.asarray(snapshots[0]["profile"]) if snapshots else np.zeros((1, 1))
    if geometry is not None:
        xmin, ymin, xmax, ymax = geometry["region"]
        tall = (ymax - ymin) / (xmax - xmin)
    else:
        tall = first.shape[0] / first.shape[1]
    figure = Figure(
        figsize=(HEAT_MAP_WIDTH * columns + 1.0, (HEAT_MAP_WIDTH * tall + 0.9) * lines), layout="constrained"
    )
    grid = list(figure.subplots(lines, columns, squeeze=False).ravel())
    for spare in grid[len(snapshots) :]:
        figure.delaxes(spare)
    grid = grid[: len(snapshots)]
    image = None
    for index, (axes, snapshot) in enumerate(zip(grid, snapshots)):
        profile = np.asarray(snapshot["profile"], dtype=float)
        rows, cols = profile.shape
        shown = geometry or {"region": [0.0, 0.0, float(cols), float(rows)], "grid": [rows, cols]}
        xmin, ymin, xmax, ymax = shown["region"]
        image = axes.imshow(
            profile,
            origin="lower",
            extent=(xmin, xmax, ymin, ymax),
            vmin=0.0,
            vmax=1.0,
            cmap="viridis",
            interpolation="none",
            aspect="equal",
        )
        at = (
            f"after {plural(scenarios, 'scenario')}"
            if snapshot["iteration"] is None
            else f"at scenario {snapshot['iteration']}"
        )
        axes.set_title(f"X {at}", fontsize=HEAT_MAP_FONT + 1)
        cell_axes(axes, shown, fontsize=HEAT_MAP_FONT, coordinates=False, most=HEAT_MAP_LABELS)
        if index % columns:  # the rows are those of the row's first heat map
            axes.set_ylabel("")
            axes.tick_params(labelleft=False)
        if geometry is not None:
            endpoints(axes, geometry, size=1.0)
        axes.set_xlim(xmin, xmax)
        axes.set_ylim(ymin, ymax)
    if image is not None:
        bar = figure.colorbar(image, ax=grid, fraction=0.03, pad=0.02)
        bar.set_label("P(obstacle)", fontsize=HEAT_MAP_FONT)
        bar.ax.tick_params(labelsize=HEAT_MAP_FONT)
    return figure
