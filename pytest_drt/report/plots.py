"""The report's plots, drawn with matplotlib's object API (no pyplot, no global state) and
returned as ``data:`` URIs of SVG, so the page needs no other file and no network."""

from __future__ import annotations

import base64
import io
from typing import Any

from matplotlib.figure import Figure

DRT_COLOUR = "#1f5fbf"
RANDOM_COLOUR = "#222222"
BUDGET_COLOUR = "#c0392b"


def data_uri(figure: Figure) -> str:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="svg", bbox_inches="tight", metadata={"Date": None})
    return "data:image/svg+xml;base64," + base64.b64encode(buffer.getvalue()).decode("ascii")


def lengths_plot(campaigns: list[dict[str, Any]], budget: float | None) -> str:
    """The paper's Fig. 2(b): path length per scenario, the running worst, and the budget line."""
    figure = Figure(figsize=(7.5, 3.4))
    axes = figure.add_subplot()
    for campaign in campaigns:
        drt = campaign["role"] == "main"
        colour = DRT_COLOUR if drt else RANDOM_COLOUR
        style = "-" if drt else "--"
        points = [(k + 1, length) for k, length in enumerate(campaign["lengths"]) if length is not None]
        if not points:
            continue
        xs, ys = zip(*points)
        axes.plot(xs, ys, style, color=colour, linewidth=0.8, alpha=0.55, label=f"{campaign['label']}: length")
        running, best = [], 0.0
        for length in ys:
            best = max(best, length)
            running.append(best)
        axes.plot(xs, running, style, color=colour, linewidth=2.0, label=f"{campaign['label']}: worst so far")
        failed = [(k + 1) for k, kind in enumerate(campaign["kinds"]) if kind not in ("ok", "budget")]
        if failed:
            axes.plot(failed, [0] * len(failed), "x", color=colour, label=f"{campaign['label']}: no length (failure)")
    if budget is not None:
        axes.axhline(budget, color=BUDGET_COLOUR, linewidth=1.2, linestyle=":", label=f"budget {budget:g}")
    axes.set_xlabel("scenario")
    axes.set_ylabel("path length")
    axes.legend(fontsize=7, loc="best")
    axes.grid(alpha=0.3)
    return data_uri(figure)


def scenario_plot(scenario: dict[str, Any], geometry: dict[str, Any], title: str) -> str:
    """The paper's Fig. 2(c): region, circles, start, goal and the planner's path."""
    from matplotlib.patches import Circle, Rectangle

    xmin, ymin, xmax, ymax = geometry["region"]
    rows, cols = geometry["grid"]
    width, height = xmax - xmin, ymax - ymin
    figure = Figure(figsize=(3.6, 3.6 * height / width + 0.4))
    axes = figure.add_subplot()
    axes.add_patch(Rectangle((xmin, ymin), width, height, fill=False, edgecolor="#555555"))
    for i, j in scenario["obstacles"]:
        centre = (xmin + (j + 0.5) * width / cols, ymin + (i + 0.5) * height / rows)
        axes.add_patch(Circle(centre, geometry["radius"], facecolor="#9aa5b1", edgecolor="#4a5560", linewidth=0.6))
    if scenario["path"]:
        xs, ys = zip(*scenario["path"])
        axes.plot(xs, ys, "-", color=DRT_COLOUR, linewidth=1.4)
        axes.plot(xs, ys, ".", color=DRT_COLOUR, markersize=3)
    axes.plot(*geometry["start"], "o", color="#27ae60", markersize=8, label="start")
    axes.plot(*geometry["goal"], "*", color=BUDGET_COLOUR, markersize=12, label="goal")
    axes.set_xlim(xmin - 0.02 * width, xmax + 0.02 * width)
    axes.set_ylim(ymin - 0.02 * height, ymax + 0.02 * height)
    axes.set_aspect("equal")
    axes.set_title(title, fontsize=8)
    axes.tick_params(labelsize=7)
    return data_uri(figure)


def profile_plot(snapshots: list[dict[str, Any]], scenarios: int) -> str:
    """The test profile X as heat maps: at a few points of the campaign and at its end."""
    figure = Figure(figsize=(1.9 * len(snapshots) + 0.8, 2.3))
    grid = figure.subplots(1, len(snapshots), squeeze=False)[0]
    image = None
    for axes, snapshot in zip(grid, snapshots):
        image = axes.imshow(snapshot["profile"], origin="lower", vmin=0.0, vmax=1.0, cmap="viridis")
        at = f"after {scenarios} scenarios" if snapshot["iteration"] is None else f"at scenario {snapshot['iteration']}"
        axes.set_title(f"X {at}", fontsize=8)
        axes.set_xticks([])
        axes.set_yticks([])
    if image is not None:
        figure.colorbar(image, ax=list(grid), fraction=0.03, pad=0.02, label="P(obstacle)")
    return data_uri(figure)
