"""What the report shows of a campaign: each failure with why, its regression line, the rerun
command, the planner's traceback and output and its rates; every failure of an explore campaign;
maps and heat maps labelled by cell, row 0 at the bottom; length plots that show every scenario;
the A12 in plain words with its interval; folded passed tests; the size of a 200 x 200 test's
page (its drawing time: benchmarks/report.py); one vocabulary (worst = lowest quality, longest =
longest path)."""

import html
import json
import math
import re
import shutil
import subprocess
import urllib.parse
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from planners import below, straight

from pytest_drt import falsify, oracle, wording
from pytest_drt.campaign import compare_with_random, make_runner
from pytest_drt.message import failure_message
from pytest_drt.oracle import judge
from pytest_drt.outcome import TEXT_CAP, campaign_data, longest, scenario_data
from pytest_drt.records import ScenarioRecord, TrialRecord
from pytest_drt.report import html as page_module
from pytest_drt.report import plots
from pytest_drt.report.data import document, report_entry
from pytest_drt.report.html import render
from pytest_drt.scenario import Workspace
from pytest_drt.settings import make_settings

SCHEMA = json.loads((Path(__file__).resolve().parents[2] / "pytest_drt" / "report" / "schema.json").read_text())
RERUN = "pytest 'test_x.py::test_x' --drt-seed=0"


def validate(doc):
    jsonschema.validate(doc, SCHEMA, cls=jsonschema.Draft202012Validator)


def page_of(*tests):
    """A document of ``(nodeid, outcome, campaigns)`` tests, validated, and its page."""
    doc = document([report_entry(nodeid, outcome, 0.1, campaigns) for nodeid, outcome, campaigns in tests], 0, False)
    validate(doc)
    return doc, render(doc)


def svg_of(uri):
    """The SVG text of a data URI as :func:`plots.data_uri` writes it into an HTML attribute."""
    prefix = "data:image/svg+xml;charset=utf-8,"
    assert uri.startswith(prefix)
    return urllib.parse.unquote(html.unescape(uri[len(prefix) :]))


def images(page):
    return re.findall(r'<img src="([^"]+)"', page)


def talkative(scenario):
    print("searching from", scenario.start)
    raise ValueError("no luck today")


def by_seed(scenario):
    """error, no_path, collision or a long way round, by the planner seed."""
    k = scenario.seed % 4
    if k == 0:
        raise ValueError("boom")
    if k == 1:
        return None
    return straight(scenario) if k == 2 else below(scenario)


def collision_first(scenario):
    """A collision (length 100) on the first scenario, then a long way round (length 200)."""
    return straight(scenario) if scenario.seed == collision_first.first else below(scenario)


# 1. every failure: why, regression line, rerun command, traceback and output, rates


def test_campaign_data_takes_the_rerun_command_and_falsify_users_get_none():
    result = falsify(straight, 130, iterations=3, confirm=0)
    assert campaign_data(result, rerun=RERUN)["rerun"] == RERUN
    assert campaign_data(result)["rerun"] is None and campaign_data(result, "comparison")["rerun"] is None
    _, with_command = page_of(("t.py::t", "failed", [campaign_data(result, rerun=RERUN)]))
    assert f'<div class="copyable"><pre><code>{html.escape(RERUN)}</code></pre></div>' in with_command
    _, without = page_of(("t.py::t", "failed", [campaign_data(result)]))
    assert "falsify(planner, budget=130, seed=0, ...) with the same settings" in without


@pytest.mark.parametrize(
    ("bounds", "said"),
    [
        ({"ratio": 1.5}, "ratio=1.5"),  # no budget given: none shown (it read budget=math.inf, and no ratio)
        ({"budget": 130.25, "ratio": 3.5}, "budget=130.25, ratio=3.5"),  # over the budget, within 3.5 x
        ({"budget": math.inf}, "budget=math.inf"),
    ],
)
def test_a_falsify_failure_s_rerun_line_gives_the_bounds_it_was_judged_by(bounds, said):
    result = falsify(below, iterations=3, confirm=0, seed=4, **bounds)
    assert result.failure is not None or bounds == {"budget": math.inf}
    campaign = campaign_data(result)
    assert wording.rerun_fallback(campaign["settings"], campaign["seed"]).startswith(f"falsify(planner, {said}, seed=")
    if result.failure is not None:
        assert f"rerun: falsify(planner, {said}, seed={result.seed}, ...)" in failure_message(result)


def test_a_failure_shows_why_its_traceback_output_rates_and_regression_line():
    result = falsify(talkative, 200, iterations=3, repeats=2, confirm=4)
    campaign = campaign_data(result, rerun=RERUN)
    failure = campaign["failure"]
    assert failure["kind"] == "error" and failure["traceback"].rstrip().endswith("ValueError: no luck today")
    assert "searching from (0.0, 50.0)" in failure["output"]
    assert campaign["minimal"]["traceback"] == failure["traceback"]
    (reproduction,) = campaign["reproductions"]
    _, page = page_of(("t.py::t", "failed", [campaign]))
    block = page[page.index('<div class="failure">') :]
    assert "<th>why</th><td>the planner raised ValueError: no luck today</td>" in block
    assert '<pre class="log">Traceback (most recent call last):' in block
    assert re.search(r"ValueError: no luck today\s*</pre>", block) and "searching from (0.0, 50.0)" in block
    assert "<th>trials</th><td>error in 2 of 2 trial seeds (100 %, 95 % CI 16-100 %)</td>" in block
    assert "fails in 3 of 3 fresh seeds (100 %, 95 % CI 29-100 %); the same verdict, error, on 4 seeds" in block
    assert f"<code>{html.escape(reproduction['regression'])}</code>" in block
    assert f"<code>{html.escape(RERUN)}</code>" in block
    assert block.count("planner traceback") == 1  # the minimal layout's is the same: shown once


def test_planner_texts_are_capped_in_the_report_data():
    settings = make_settings(budget=200.0)
    workspace = Workspace.from_settings(settings)
    scenario = workspace.scenario(workspace.matrix([]), seed=1)
    huge = "Traceback (most recent call last):\n" + "x" * 1_000_000 + "\nValueError: end"
    verdict = judge(None, scenario, 200.0, traceback=huge)
    trial = TrialRecord(1, "raised", 0.0, verdict, None, output="y" * 1_000_000)
    data = scenario_data(ScenarioRecord(1, scenario.matrix, None, (trial,), verdict, True))
    for text in (data["traceback"], data["output"]):
        assert len(text) < TEXT_CAP + 100 and "characters cut] ..." in text
    assert data["traceback"].endswith("ValueError: end")


# 2. with explore, every failure is in the JSON and listed on the page


def test_explore_puts_every_failure_in_the_json_and_a_folded_table():
    result = falsify(by_seed, 150, iterations=40, explore=True, shrink_calls=40, confirm=2)
    campaign = campaign_data(result)
    failures = campaign["failures"]
    assert len(failures) == len(result.failures) > page_module.OPEN_ROWS
    assert [entry["iteration"] for entry in failures] == [record.iteration for record in result.failures]
    assert {entry["kind"] for entry in failures} == {"error", "no_path", "collision", "budget"}
    first = result.failures[0]
    assert failures[0] == {
        "iteration": first.iteration,
        "origin": "search",
        "chain": 0,
        "kind": first.kind,
        "length": first.length,
        "ratio": None,  # no optimum: neither ratio= nor quality="ratio"
        "depth": None,  # an error, not a collision
        "obstacles": [list(cell) for cell in first.cells],
        "seed": first.seed,
        "detail": first.verdict.detail,
        "rate": {"failures": 1, "runs": 1, "rate": 1.0, "interval": [pytest.approx(0.025), 1.0]},
        "waived": False,
        "path": None,  # an error: no path (a failure with one carries it, thinned)
        "path_points": None,
    }
    _, page = page_of(("t.py::t", "failed", [campaign]))
    assert page.count("<tr data-kind=") == len(failures)
    counts = ", ".join(f"{kind}: {n}" for kind, n in sorted(result.failure_counts.items()))
    assert f"<details><summary>every failure: {len(failures)} ({counts})</summary>" in page  # folded: long
    assert page.count('<div class="failure">') == len(result.reproductions) == 4  # one per kind, drawn


# 3. maps that match the regression line, heat maps in the same orientation


def tick_positions(axis):
    return {tick.get_text(): position for tick, position in zip(axis.get_ticklabels(), axis.get_ticklocs())}


def geometry_of(result):
    return campaign_data(result)["geometry"]


def test_a_map_labels_rows_and_columns_as_the_regression_line_does():
    settings = make_settings(budget=500.0)
    workspace = Workspace.from_settings(settings)
    matrix = workspace.matrix([(7, 2), (0, 8)])
    path = np.array([settings.start, (0.0, 0.0), (100.0, 0.0), settings.goal])
    verdict = judge(path, workspace.scenario(matrix, 1), 500.0)
    scenario = scenario_data(
        ScenarioRecord(1, matrix, None, (TrialRecord(1, "returned", 0.0, verdict, path),), verdict, False)
    )
    result = falsify(below, 500, iterations=1)
    figure = plots.scenario_figure(scenario, geometry_of(result), 500.0)
    axes = figure.axes[0]
    columns, rows = tick_positions(axes.xaxis), tick_positions(axes.yaxis)
    assert list(columns) == list(rows) == [str(k) for k in range(9)]
    assert rows["0"] < rows["8"]  # row 0 at the bottom (lowest y), as in the matrix
    (circles,) = axes.collections[2:]  # after the grid lines: one collection for every obstacle
    assert type(circles).__name__ == "EllipseCollection" and not axes.patches[1:]  # no patch per circle
    centres = circles.get_offsets().tolist()
    assert centres == [[columns["8"], rows["0"]], [columns["2"], rows["7"]]]  # cells (0, 8) and (7, 2)
    labels = [text.get_text() for text in axes.get_legend().get_texts()]
    assert labels == ["obstacle (2)", "planner's path", "start", "goal"]
    assert axes.get_xlabel() == "column" and axes.get_ylabel() == "row (0 = lowest y)"


def test_a_collision_names_its_segment_and_cell_and_the_map_draws_them():
    result = falsify(straight, 130, iterations=1, confirm=0, shrink=False)
    failure = campaign_data(result)["failure"]
    assert failure["collision"] == {
        "segment": 0,
        "cell": [4, 0],
        "points": [[0.0, 50.0], [100.0, 50.0]],
        "colliding": 1,  # the one segment, through the centre of (4, 0) and of every obstacle of row 4
        "deepest": {
            "segment": 0,
            "cell": [4, 0],
            "depth": pytest.approx(result.settings.region[2] / 9 / 2 * 0.9),
            "points": [[0.0, 50.0], [100.0, 50.0]],
        },
    }
    assert campaign_data(falsify(below, 250, iterations=1))["longest"]["collision"] is None
    axes = plots.scenario_figure(failure, geometry_of(result), 130.0).axes[0]
    hit = [line for line in axes.lines if line.get_color() == plots.OFFENDING_COLOUR]
    assert [line.get_xydata().tolist() for line in hit] == [[[0.0, 50.0], [100.0, 50.0]]]
    (ring,) = [patch for patch in axes.patches if patch.get_edgecolor()[:3] == (216 / 255, 27 / 255, 96 / 255)]
    assert ring.center == pytest.approx(Workspace.from_settings(result.settings).centre(4, 0))
    assert "segment 0: enters cell (4, 0)" in [text.get_text() for text in axes.get_legend().get_texts()]


def test_a_collision_message_counts_the_colliding_segments_and_names_the_deepest():
    def split_straight(scenario):  # the straight line in 9 segments, through the centres of row 4
        return [(float(x), 50.0) for x in np.linspace(0.0, 100.0, 10)]

    result = falsify(split_straight, 130, iterations=1, confirm=0, shrink=False, seed=2)
    collision = campaign_data(result)["failure"]["collision"]
    scenario = Workspace.from_settings(result.settings).scenario(result.failure.matrix, 1)
    count, deepest = oracle.collisions(np.array(split_straight(scenario)), scenario)
    assert collision["colliding"] == count > 1 and collision["deepest"]["segment"] == deepest[0]
    line = f"collisions: {count} of the path's 9 segments enter a circle; the deepest, segment {deepest[0]}"
    assert line in failure_message(result)
    many = {"collision": {**collision, "colliding": oracle.COLLISIONS_COUNTED}, "path_points": 80}
    assert wording.collisions_text(many, oracle.COLLISIONS_COUNTED).startswith(
        f"{oracle.COLLISIONS_COUNTED} or more of the path's 79 segments enter a circle; the deepest of the first"
    )
    _, page = page_of(("t.py::t", "failed", [campaign_data(result)]))
    assert f"{count} of the path&#x27;s 9 segments enter a circle; the deepest, segment {deepest[0]}" in page


def test_the_map_draws_the_deepest_colliding_segment_beside_the_first():
    def graze_then_cross(scenario):  # grazes the circle of (4, 1) by 0.1, then runs into (4, 4)'s centre
        return [scenario.start, (10.0, 45.1), (20.0, 45.1), (50.0, 50.0), (50.0, 100.0), (100.0, 100.0), scenario.goal]

    from pytest_drt import Example

    found = [Example(((4, 1), (4, 4)), 1, "drt_example")]
    result = falsify(graze_then_cross, 1000, iterations=1, confirm=0, shrink=False, examples=found)
    collision = campaign_data(result)["failure"]["collision"]
    assert collision["segment"] == 1 and collision["deepest"]["segment"] == 2
    assert collision["deepest"]["points"] == [[20.0, 45.1], [50.0, 50.0]]
    axes = plots.scenario_figure(campaign_data(result)["failure"], geometry_of(result), 1000.0).axes[0]
    deep = [line for line in axes.lines if line.get_color() == plots.DEEPEST_COLOUR]
    assert [line.get_xydata().tolist() for line in deep] == [[[20.0, 45.1], [50.0, 50.0]]]
    labels = [text.get_text() for text in axes.get_legend().get_texts()]
    assert "segment 1: enters cell (4, 1)" in labels and "segment 2: deepest, by 5, cell (4, 4)" in labels


def test_a_map_shows_the_region_whatever_the_path():
    settings = make_settings(budget=500.0)
    workspace = Workspace.from_settings(settings)
    scenario = workspace.scenario(workspace.matrix([(4, 4)]), 1)
    path = np.array([settings.start, (0.0, 1e308), (100.0, -1e308), settings.goal])  # near float's limits
    verdict = judge(path, scenario, 500.0)
    data = scenario_data(
        ScenarioRecord(1, scenario.matrix, None, (TrialRecord(1, "returned", 0.0, verdict, path),), verdict, False)
    )
    axes = plots.scenario_figure(data, geometry_of(falsify(below, 500, iterations=1)), 500.0).axes[0]
    assert axes.get_xlim() == pytest.approx((-2.0, 102.0)) and axes.get_ylim() == pytest.approx((-2.0, 102.0))


def test_a_disc_robot_s_map_dashes_each_reach_and_rings_the_reach_its_collision_entered():
    result = falsify(straight, 130, iterations=1, confirm=0, shrink=False, robot_radius=1.5)
    campaign = campaign_data(result)
    failure, robot = campaign["failure"], campaign["settings"]["robot_radius"]
    axes = plots.scenario_figure(failure, campaign["geometry"], 130.0, robot).axes[0]
    radius = campaign["geometry"]["radius"]
    circles, reach = axes.collections[2:]
    assert len(reach.get_offsets()) == len(circles.get_offsets()) == len(failure["obstacles"])
    assert reach.get_linestyle()[0][1] is not None  # dashed
    (ring,) = [patch for patch in axes.patches if patch.get_edgecolor()[:3] == (216 / 255, 27 / 255, 96 / 255)]
    assert ring.get_radius() == pytest.approx(radius + 1.5)  # the reach the segment entered, not r
    assert "obstacle + robot radius 1.5" in [text.get_text() for text in axes.get_legend().get_texts()]
    point = plots.scenario_figure(failure, campaign["geometry"], 130.0).axes[0]  # a point robot's map: as before
    assert len(point.collections[2:]) == 1


def test_a_thinned_paths_collision_keeps_the_segment_of_the_whole_path():
    settings = make_settings(budget=1000.0)
    workspace = Workspace.from_settings(settings)
    scenario = workspace.scenario(workspace.matrix([(4, 4)]), seed=7)
    points = np.column_stack([np.linspace(0.0, 100.0, 5001), np.full(5001, 50.0)])
    verdict = judge(points, scenario, settings.budget)
    data = scenario_data(
        ScenarioRecord(1, scenario.matrix, None, (TrialRecord(7, "returned", 0.0, verdict, points),), verdict, True)
    )
    segment = data["collision"]["segment"]
    assert data["collision"]["points"] == points[segment : segment + 2].tolist() and data["collision"]["cell"] == [4, 4]


def test_a_budget_failures_map_writes_its_length_budget_and_the_straight_line():
    def detour(scenario):
        return [scenario.start, (0.0, 0.0), (100.0, 0.0), scenario.goal]

    result = falsify(detour, 150, iterations=1, confirm=0, shrink=False)
    failure = campaign_data(result)["failure"]
    axes = plots.scenario_figure(failure, geometry_of(result), 150.0).axes[0]
    assert axes.get_title() == "path 200.0 > budget 150, straight line 100.0 (path 2.00 x)"
    assert "straight line 100.0" in [text.get_text() for text in axes.get_legend().get_texts()]
    svg = svg_of(plots.scenario_plot(failure, geometry_of(result), 150.0))
    assert "path 200.0 &gt; budget 150" in svg  # text stays text


def test_heat_maps_put_row_0_at_the_bottom_with_row_and_column_labels_and_the_endpoints():
    result = falsify(below, 250, iterations=8)
    campaign = campaign_data(result)
    figure = plots.profile_figure(campaign["profiles"], campaign["scenarios"], campaign["geometry"])
    heat_maps = [axes for axes in figure.axes if axes.images and axes.get_label() != "<colorbar>"]
    assert len(heat_maps) == len(campaign["profiles"])
    for axes in heat_maps:
        (image,) = axes.images
        assert image.origin == "lower" and list(image.get_extent()) == [0.0, 100.0, 0.0, 100.0]
        rows, columns = tick_positions(axes.yaxis), tick_positions(axes.xaxis)
        assert columns == {"0": pytest.approx(100 / 18), "2": pytest.approx(500 / 18), "4": 50.0,
                           "6": pytest.approx(1300 / 18), "8": pytest.approx(1700 / 18)}  # fmt: skip
        assert rows == columns or not any(rows)  # the first heat map labels the rows
        assert [line.get_xydata().tolist() for line in axes.lines] == [[[0.0, 50.0]], [[100.0, 50.0]]]
    assert heat_maps[0].get_ylabel() == "row (0 = lowest y)"


# 4. length plots


def lengths_campaign(lengths, kinds, role="main", label="drt"):
    return {"label": label, "role": role, "scenarios": len(lengths), "lengths": lengths, "kinds": kinds}


def test_a_one_scenario_campaign_is_a_point_on_the_length_plot():
    figure = plots.lengths_figure([lengths_campaign([150.0], ["ok"])], 200.0)
    (line,) = [line for line in figure.axes[0].lines if line.get_label() == "drt: length"]
    assert line.get_xydata().tolist() == [[1.0, 150.0]] and line.get_marker() not in (None, "None", "", " ")


def test_lengths_plot_strips_lengthless_verdicts_whole_ticks_and_a_legend_outside_with_every_campaign():
    drt = lengths_campaign([None, 150.0, 180.0, None, 120.0], ["no_path", "ok", "budget", "error", "collision"])
    random = lengths_campaign([None] * 5, ["no_path"] * 5, "comparison", "random")
    figure = plots.lengths_figure([drt, random], 170.0)
    figure.draw_without_rendering()
    lengths, strip = figure.axes
    assert [label.get_text() for label in strip.get_yticklabels()] == ["error", "no_path"]
    assert lengths.get_ylim()[0] > 100  # lengthless verdicts are not drawn at 0
    ticks = [tick for tick in strip.get_xticks() if 0.5 <= tick <= 5.5]
    assert ticks and all(float(tick).is_integer() for tick in ticks)
    legend = lengths.get_legend()
    assert legend.get_window_extent().x0 >= lengths.get_window_extent().x1  # outside the data
    labels = [text.get_text() for text in legend.get_texts()]
    assert "random: no path length in 5 scenarios" in labels and "drt: collision" in labels
    assert "random: verdict without a length (strip below)" in labels and "budget 170" in labels


def test_a_ratio_test_s_plot_draws_each_path_s_ratio_and_the_ratio_line():
    result = falsify(below, ratio=3, budget=250, iterations=6, seed=2)
    data = campaign_data(result)
    figure = plots.lengths_figure([data], 250.0, 3.0)
    (axes,) = figure.axes
    (line,) = [line for line in axes.lines if line.get_label() == "drt: length / optimum"]
    assert line.get_ydata().tolist() == [record.ratio for record in result.history]  # not the lengths
    labels = [text.get_text() for text in axes.get_legend().get_texts()]
    assert "ratio 3" in labels and "budget 250" not in labels and axes.get_ylabel() == "path length / optimum"
    (bound,) = [line for line in axes.lines if line.get_label() == "ratio 3"]
    assert set(bound.get_ydata()) == {3.0}
    _, page = page_of(("t.py::t", "passed", [data]))
    assert "<h3>Path length / optimum per scenario</h3>" in page
    _, plain = page_of(("t.py::t", "passed", [campaign_data(falsify(below, budget=250, iterations=3))]))
    assert "<h3>Path length per scenario</h3>" in plain


def test_compare_gives_a12_in_plain_words_with_a_bootstrap_interval():
    main = falsify(below, 500, iterations=30)
    runner = make_runner(straight, main.settings)
    random = compare_with_random(runner, main)
    doc, page = page_of(("t.py::t", "passed", [campaign_data(main), campaign_data(random, "comparison")]))
    found = doc["tests"][0]["comparison"]
    assert (found["a12_lengths"], found["longer"], found["ties"], found["samples"]) == (1.0, 1.0, 0.0, [30, 30])
    assert found["a12_lengths_interval"] == [1.0, 1.0] and found["resamples"] == 2000
    assert "DRT's paths were longer than random testing's in 100 % of pairs" in page
    assert "(95 % bootstrap interval 1.00-1.00)" in page and "each of DRT's 30 path lengths" in page


def test_the_comparison_names_the_strategy_and_matches_a_chained_campaigns_scenarios():
    main = falsify(below, 500, iterations=10, chains=2, strategy="guided", explore=True)
    random = compare_with_random(make_runner(below, main.settings), main)
    assert len(main.history) == len(random.history) == 20  # as many scenarios: not 20 per chain
    _, page = page_of(("t.py::t", "passed", [campaign_data(main), campaign_data(random, "comparison")]))
    assert "A12 of Guided's path lengths over random testing's" in page and "each of Guided's 20 path lengths" in page
    assert "DRT's" not in page


# 5. size: folded passed tests, links back, a 200 x 200 test


def test_passed_tests_are_folded_and_every_section_links_back_to_the_summary():
    passed = campaign_data(falsify(below, 250, iterations=3))
    failed = campaign_data(falsify(straight, 130, iterations=3, confirm=0))
    _, page = page_of(("a.py::passes", "passed", [passed]), ("b.py::fails", "failed", [failed]))
    sections = re.findall(r'<section class="test".*?</section>', page, flags=re.S)
    assert len(sections) == 2 and "<table id=summary>" in page
    assert all('<a class="back" href="#summary">back to summary</a>' in section for section in sections)
    assert "<details open><summary><h2>b.py::fails</h2>" in sections[0]  # what failed comes first
    assert "<details><summary><h2>a.py::passes</h2>" in sections[1]


def through_cells(scenario):
    """Along the centres of the row of cells just above y = 50 (on 200 x 200, y = 50 is a cell border)."""
    (x0, y0), (x1, y1) = scenario.start, scenario.goal
    y = y0 + (scenario.bounds[3] - scenario.bounds[1]) / scenario.grid[0] / 2
    return [(x0, y0), (x0, y), (x1, y), (x1, y1)]


def test_a_200_by_200_test_is_drawn_within_2_megabytes():
    """Its drawing time is a benchmark's figure, not an assertion: python benchmarks/report.py."""
    main = falsify(through_cells, 150, iterations=3, grid=(200, 200), shrink_calls=40, confirm=2)
    random = compare_with_random(make_runner(through_cells, main.settings), main)
    campaigns = [campaign_data(main, rerun=RERUN), campaign_data(random, "comparison")]
    doc = document([report_entry("t.py::big", "failed", 1.0, campaigns)], 0, False)
    assert len(doc["tests"][0]["campaigns"][0]["failure"]["obstacles"]) > 15_000
    page = render(doc)
    assert len(page.encode()) < 2_000_000
    assert len(images(page)) >= 5


# 6. one vocabulary


def test_worst_is_the_lowest_quality_scenario_and_longest_the_longest_path():
    collision_first.first = None
    probe = falsify(below, 250, iterations=2)
    collision_first.first = probe.history[1].seed  # the second scenario collides
    result = falsify(collision_first, 250, iterations=5, explore=True, confirm=0, shrink=False)
    campaign = campaign_data(result)
    assert campaign["worst"]["iteration"] == result.worst.iteration == 2 and campaign["worst"]["kind"] == "collision"
    assert campaign["longest"]["iteration"] == longest(result.history).iteration == 1
    assert campaign["longest"]["length"] == 200.0 and campaign["worst"]["length"] == 100.0
    _, page = page_of(("t.py::t", "failed", [campaign]))
    assert "<th>worst scenario (lowest quality)</th><td>iteration 2: collision, length 100.0</td>" in page
    assert "<th>longest path</th><td>200.0 at iteration 1</td>" in page
    assert "failure as found (also the worst scenario): iteration 2, collision" in page
    assert "longest path: iteration 1, ok, length 200.0" in page


# 7. the page itself


def test_the_page_is_deterministic_and_each_image_is_well_formed_svg():
    main = falsify(by_seed, 150, iterations=12, explore=True, shrink_calls=20, confirm=2)
    campaigns = [campaign_data(main, rerun=RERUN)]
    doc = document([report_entry("t.py::t", "failed", 1.0, campaigns)], 0, False)
    page = render(doc)
    assert render(json.loads(json.dumps(doc))) == page
    for uri in images(page):
        root = ElementTree.fromstring(svg_of(uri).encode())
        assert root.tag == "{http://www.w3.org/2000/svg}svg"
    assert len(images(page)) >= 6 and "base64," not in page.replace("data:image/png;base64,", "")


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--hide-scrollbars",
]


@pytest.mark.skipif(CHROMIUM is None, reason="needs Debian's chromium package (apt-get install chromium)")
def test_the_script_runs_without_console_errors_and_adds_copy_buttons_filters_and_unfolding(tmp_path):
    passed = campaign_data(falsify(below, 250, iterations=3))
    failing = falsify(by_seed, 150, iterations=30, explore=True, shrink_calls=20, confirm=2)
    _, page = page_of(
        ("a.py::passes", "passed", [passed]), ("b.py::fails", "failed", [campaign_data(failing, rerun=RERUN)])
    )
    target = tmp_path / "page.html"
    target.write_text(page)
    url = target.as_uri() + "#" + page_module.anchor("a.py::passes")
    common = [CHROMIUM, *FLAGS, f"--user-data-dir={tmp_path / 'profile'}", "--enable-logging=stderr", "--v=0"]
    run = subprocess.run([*common, "--dump-dom", url], capture_output=True, text=True, timeout=120)
    console = [line for line in run.stderr.splitlines() if "CONSOLE" in line or "Uncaught" in line]
    assert console == [] and "</html>" in run.stdout, run.stderr[-2000:]
    dom = run.stdout
    assert dom.count('<button type="button" class="copy">copy</button>') == page.count('<div class="copyable">')
    assert '<label class="filter">show: <select>' in dom  # the failure table has four kinds
    assert re.search(r'id="test-a-py-passes"[^>]*>\s*<a class="back"[^>]*>[^<]*</a>\s*<details open=""', dom)


@pytest.mark.parametrize(("bounds", "shown"), [({"budget": 130}, "bound 130"), ({"ratio": 1.5}, "bound 1.5 x optimum")])
def test_a_failure_s_length_fact_names_the_bound_it_was_judged_by(bounds, shown):
    result = falsify(below, iterations=3, confirm=0, shrink=False, **bounds)
    _, page = page_of(("t.py::t", "failed", [campaign_data(result)]))
    assert f"{result.failure.length:.4f} ({shown}, straight line 100.0)" in page
    assert "budget inf" not in page  # a ratio test has no budget to name


def test_a_budget_far_above_the_paths_is_named_not_drawn_so_they_are_not_squashed():
    """budget=1000 drew its line at 1000 and squashed lengths of 110-170 flat (user trial 17)."""
    lengths = [110.0, 170.0, 140.0]
    figure = plots.lengths_figure([lengths_campaign(lengths, ["ok"] * 3)], 1000.0)
    (axes,) = figure.axes
    assert not [line for line in axes.lines if line.get_label().startswith("budget")]
    assert axes.get_ylim()[1] < 200  # the paths fill the plot
    labels = [text.get_text() for text in axes.get_legend().get_texts()]
    assert "budget 1000 (above the plot)" in labels
    near = plots.lengths_figure([lengths_campaign(lengths, ["ok"] * 3)], 250.0)
    assert [line for line in near.axes[0].lines if line.get_label() == "budget 250"]  # near: drawn
    none = plots.lengths_figure([lengths_campaign([None], ["no_path"])], 200.0)
    labels = [text.get_text() for text in none.axes[0].get_legend().get_texts()]
    assert "budget 200 (no path to draw against it)" in labels and "drt: no path length in 1 scenario" in labels
