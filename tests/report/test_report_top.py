"""What a new user meets first in the report (issue 17): the counts of outcomes and a summary
table with an outcome column, failing rows marked and listed first; a failing test's section that
starts with why it failed, its regression line, rerun command and maps, before the plots; the
random-testing comparison shown as such, with no regression line offered; the settings its
strategy reads, infinity as ``inf``; maps large enough to read, and one map when shrinking removed
nothing."""

import html
import json
import re
import urllib.parse
from pathlib import Path

import jsonschema
import pytest
from planners import below, pair_planner, straight

from pytest_drt import Example, falsify
from pytest_drt.campaign import compare_with_random, make_runner
from pytest_drt.outcome import campaign_data
from pytest_drt.report import plots
from pytest_drt.report.data import document, report_entry
from pytest_drt.report.html import render, setting_text, unread_parameters
from pytest_drt.report.summary import outcome_counts, page_order, summary_rows
from pytest_drt.settings import STRATEGY_SETTINGS
from pytest_drt.strategy_registry import strategies

SCHEMA = json.loads((Path(__file__).resolve().parents[2] / "pytest_drt" / "report" / "schema.json").read_text())
RERUN = "pytest 'test_x.py::test_x' --drt-seed=0"
OLD_MAP_WIDTH = 298.0
"""Points: the SVG width of a 9 x 9 failure's map before issue 17 (4-inch figure)."""


def page_of(*tests):
    """A validated document of ``(nodeid, outcome, campaigns)`` tests, and its page."""
    doc = document([report_entry(nodeid, outcome, 0.1, campaigns) for nodeid, outcome, campaigns in tests], 0, False)
    jsonschema.validate(doc, SCHEMA, cls=jsonschema.Draft202012Validator)
    return doc, render(doc)


def svg_of(uri):
    prefix = "data:image/svg+xml;charset=utf-8,"
    assert uri.startswith(prefix)
    return urllib.parse.unquote(html.unescape(uri[len(prefix) :]))


def svg_size(svg):
    """The SVG's width and height attributes, in points."""
    width, height = re.search(r'<svg[^>]*?width="([\d.]+)pt" height="([\d.]+)pt"', svg).groups()
    return float(width), float(height)


def font_sizes(svg):
    return {float(size) for size in re.findall(r"font-size: ?([\d.]+)px", svg)}


def images(text):
    """Each image tag's match (where it starts) and its alt text."""
    return [(found, found.group(1)) for found in re.finditer(r'<img src="[^"]+" alt="([^"]*)"', text)]


def section(page, nodeid):
    return re.search(rf'<section class="test"[^>]*data-nodeid="{re.escape(nodeid)}".*?</section>', page, re.S).group(0)


def comparison_block(page_section):
    start = page_section.index('<div class="comparison">')
    return page_section[start:]  # the comparison campaign is the section's last part


@pytest.fixture(scope="module")
def campaigns():
    """A failing test's DRT campaign and its random-testing comparison (which fails too), and a
    passing test's campaign."""
    main = falsify(straight, 130, iterations=3, confirm=2, shrink_calls=40)
    random = compare_with_random(make_runner(straight, main.settings), main)
    assert random.failures  # random testing collides too: its failures must not pass for the test's
    return {
        "failing": [campaign_data(main, rerun=RERUN), campaign_data(random, "comparison")],
        "passing": [campaign_data(falsify(below, 250, iterations=3))],
    }


@pytest.fixture(scope="module")
def page(campaigns):
    passing = campaigns["passing"]
    _, text = page_of(
        ("a.py::test_passes", "passed", passing),
        ("b.py::test_stopped", "interrupted", passing),
        ("c.py::test_fails", "failed", campaigns["failing"]),
        ("d.py::test_skipped", "skipped", passing),
        ("e.py::test_passes_too", "passed", passing),
        ("f.py::test_fails_too", "failed", campaigns["failing"]),
    )
    return text


# 2. the top says what failed


def test_the_counts_of_outcomes_stand_above_the_summary_table(page, campaigns):
    counts = re.search(r'<p class="counts" id="counts">(.*?)</p>', page)
    assert re.sub(r"<[^>]+>", "", counts.group(1)) == "2 failed, 2 passed, 1 interrupted, 1 skipped"
    assert '<span class="n-failed">2 failed</span>' in counts.group(1)
    assert counts.end() <= page.index("<table id=summary>") < page.index('<section class="test"')
    assert outcome_counts([{"outcome": "passed"}]) == [("failed", 0), ("passed", 1), ("interrupted", 0)]
    _, quiet = page_of(("a.py::t", "passed", campaigns["passing"]))
    assert '<span class="n-failed none">0 failed</span>' in quiet


def test_the_summary_table_has_an_outcome_column_and_lists_failing_rows_first_and_marked(page):
    table = page[page.index("<table id=summary>") : page.index("</table>", page.index("<table id=summary>"))]
    header = re.findall(r"<th[^>]*>(.*?)</th>", table)
    assert header[:3] == ["test", "outcome", "scenarios"]
    rows = re.findall(
        r'<tr class="row-(\w+)" data-outcome="(\w+)"><td><a href="#[^"]+">([^<]+)</a></td>(<td>.*?</td>)', table
    )
    assert [(outcome, nodeid) for _, outcome, nodeid, _ in rows] == [
        ("failed", "c.py::test_fails"),
        ("failed", "f.py::test_fails_too"),
        ("interrupted", "b.py::test_stopped"),
        ("passed", "a.py::test_passes"),
        ("passed", "e.py::test_passes_too"),
        ("skipped", "d.py::test_skipped"),
    ]
    assert all(marked == outcome for marked, outcome, _, _ in rows)
    assert rows[0][3] == '<td><span class="badge failed">FAILED</span></td>'
    assert "#summary tr.row-failed td:first-child { box-shadow: inset 5px 0 0 #c62828;" in page  # a red left edge
    assert re.match(
        r"<td><span [^>]+>FAILED</span></td><td class=num>\d+</td>", rows[0][3] + table.split(rows[0][3])[1]
    )
    sections = re.findall(r'<section class="test"[^>]*data-nodeid="([^"]+)"', page)
    assert sections == [nodeid for _, _, nodeid, _ in rows]  # the sections follow the table's order


def test_page_order_is_failed_interrupted_passed_then_the_rest_each_by_node_id():
    tests = [{"nodeid": n, "outcome": o} for n, o in [("b", "passed"), ("a", "weird"), ("c", "failed"), ("a", "passed"),
                                                      ("z", "interrupted"), ("d", "failed")]]  # fmt: skip
    assert [(t["outcome"], t["nodeid"]) for t in page_order(tests)] == [
        ("failed", "c"),
        ("failed", "d"),
        ("interrupted", "z"),
        ("passed", "a"),
        ("passed", "b"),
        ("weird", "a"),
    ]


def test_a_failing_section_starts_with_why_the_regression_line_rerun_and_maps_before_the_plots(page, campaigns):
    text = section(page, "c.py::test_fails")
    (reproduction,) = campaigns["failing"][0]["reproductions"]
    regression = f"<code>{html.escape(reproduction['regression'])}</code>"
    why = text.index("<th>why</th>")
    line = text.index(regression)
    rerun = text.index(f"<code>{html.escape(RERUN)}</code>")
    drawn = {alt.split(":")[0].split(" (")[0]: found.start() for found, alt in images(text)}
    found, minimal = drawn["failure as found"], drawn["minimal reproduction"]
    lengths, profile = drawn["path lengths"], drawn["test profile X"]
    first_image = min(drawn.values())
    assert text.index('<div class="failure">') < why < line < rerun < first_image == found < minimal
    assert minimal < text.index("<h3>Path length per scenario</h3>") < lengths < text.index("Vargha-Delaney A12")
    assert lengths < text.index("<h3>Campaign drt</h3>") < text.index("<th>planner time</th>") < profile
    copyable = '<div class="copyable"><pre>'  # where the script puts a copy button
    assert text[:line].endswith(copyable) and text[:rerun].endswith(copyable) and text[:rerun].count(copyable) == 2
    assert text.count(f"<code>{html.escape(RERUN)}</code>") == 1  # the rerun command once, in the failure


def test_a_passing_section_keeps_its_rerun_command_in_its_campaign(page):
    text = section(page, "a.py::test_passes")
    assert '<div class="failure' not in text
    assert text.index("<h3>Campaign drt</h3>") < text.index('<p class="label">rerun:</p>')


# 3. the comparison campaign is random testing, beside the test


def test_the_comparison_is_labelled_random_testing_and_offers_no_regression_line(page, campaigns):
    text = section(page, "c.py::test_fails")
    block = comparison_block(text)
    assert block.startswith(
        '<div class="comparison"><h3>Campaign random: random-testing comparison, not the test&#x27;s campaign</h3>'
    )
    assert "copyable" not in block and 'class="copy"' not in block  # the script adds copy buttons to .copyable
    assert "paste above the test" not in block and "rerun:<" not in block and "drt_example" not in block
    assert "regression line (" not in block and '<div class="failure' not in block
    random = campaigns["failing"][1]
    rows = re.findall(r'<tr data-kind="(\w+)">', block)
    assert len(rows) == len(random["failures"]) and set(rows) == {"collision"}  # listed all the same
    assert "<summary>every failure of random testing: " in block
    assert "<th>replay</th>" not in block
    assert text.count("paste above the test") == 1  # the DRT campaign's, only
    assert text[: text.index('<div class="comparison">')].count("<th>replay</th>") == 1  # the DRT campaign's table


# 4. the settings a campaign's strategy reads, infinity as inf


def settings_rows(block):
    table = re.search(r"<summary>settings</summary><table class=settings>(.*?)</table>", block).group(1)
    return dict(re.findall(r"<tr><th>([^<]+)</th><td><code>([^<]*)</code></td></tr>", table))


def test_the_settings_table_leaves_out_strategy_parameters_the_strategy_does_not_read(page):
    text = section(page, "c.py::test_fails")
    main, comparison = text[: text.index('<div class="comparison">')], comparison_block(text)
    drt, random = settings_rows(main), settings_rows(comparison)
    reads = {name: set(entry.parameters) for name, entry in strategies().items()}
    assert STRATEGY_SETTINGS & set(drt) == reads["drt"] == {"initial", "delta", "delta_prime"}
    assert STRATEGY_SETTINGS & set(random) == reads["random"] == {"initial", "batch"}
    assert drt["strategy"] == "drt" and random["strategy"] == "random" and drt["budget"] == "130.0"
    assert "Not shown: batch, elite, epsilon, rerun, smoothing (strategy drt does not read them)." in main
    assert (
        "Not shown: delta, delta_prime, elite, epsilon, rerun, smoothing (strategy random does not read them)."
        in comparison
    )


def test_a_saved_failures_rerun_says_the_database_replays_it():
    saved = Example(((4, 4), (4, 5)), 3, origin="database")
    _, page = page_of(("t.py::t", "failed", [campaign_data(falsify(pair_planner, budget=1000, examples=[saved]))]))
    label = '<p class="label">rerun (it replays this saved failure from the failure database; elsewhere the '
    assert label + "regression line does):</p>" in page
    searched = campaign_data(falsify(straight, 130, iterations=3, confirm=0))
    assert '<p class="label">rerun:</p>' in page_of(("t.py::t", "failed", [searched]))[1]  # a search's: no note


def test_a_failing_drt_example_is_not_offered_to_paste_again():
    pasted = Example(((4, 4), (4, 5)), 3, origin="drt_example")
    grown = Example(((0, 1), (4, 4), (4, 5)), 3, origin="drt_example")  # shrinks to a smaller layout
    labels = []
    for example in (pasted, grown):
        result = falsify(pair_planner, budget=1000, examples=[example], confirm=0)
        _, page = page_of(("t.py::t", "failed", [campaign_data(result)]))
        labels.append(re.findall(r'<p class="label">regression line \(([^)]*)\):</p>', page))
    assert labels == [["already above the test: the drt_example that failed"], ["paste above the test"]]


def test_the_minimal_layout_s_own_collision_is_on_the_page():
    def through_the_middle(scenario):  # across row 4, a little higher the more obstacles
        return [scenario.start, (50.0, 50.0 + 0.01 * len(scenario.cells)), scenario.goal]

    result = falsify(through_the_middle, budget=1000, seed=0, confirm=0)
    _, page = page_of(("t.py::t", "failed", [campaign_data(result)]))
    found, minimal = result.failure.verdict.detail, result.minimal.record.verdict.detail
    assert found != minimal and f"<tr><th>why</th><td>{html.escape(found)}</td></tr>" in page
    assert f"<tr><th>minimal why</th><td>{html.escape(minimal)}</td></tr>" in page
    plain = campaign_data(falsify(straight, 1000, seed=0, confirm=0))
    assert "minimal why" not in page_of(("t.py::t", "failed", [plain]))[1]  # the same words: said once


def test_a_map_s_caption_counts_obstacles_in_words_and_names_a_pathless_verdict_once():
    result = falsify(lambda s: None if s.matrix[4, 4] else below(s), budget=1000, seed=0, confirm=0)
    assert result.minimal.cells == ((4, 4),)
    _, page = page_of(("t.py::t", "failed", [campaign_data(result)]))
    captions = [alt for _, alt in images(page) if "minimal" in alt]
    assert captions and all("no_path, 1 obstacle (" in alt for alt in captions), captions
    assert "no_path, no path" not in page


@pytest.mark.parametrize(
    "settings, bound",
    [
        ({"budget": 250}, "250"),
        ({"ratio": 1.06}, "1.06 x optimum"),
        ({"budget": 250, "ratio": 1.5}, "250, 1.5 x optimum"),
    ],
)
def test_the_summary_names_the_bound_in_the_terminal_and_on_the_page(settings, bound):
    result = falsify(straight, iterations=2, **settings)
    doc, page = page_of(("t.py::t", "passed", [campaign_data(result)]))
    longest = f"{max(record.length for record in result.history):.1f}"
    assert summary_rows(doc)[1][2] == f"{longest} / {bound}"  # the terminal's table
    assert f"<td class=num>{longest} / {bound}</td>" in page  # the same words on the page


def test_infinite_settings_read_inf_and_a_null_ratio_none():
    result = falsify(below, float("inf"), iterations=2, strategy="cem", batch=2)
    campaign = campaign_data(result)
    settings = campaign["settings"]
    assert settings["budget"] is None and settings["timeout"] is None and settings["max_time"] is None  # JSON: null
    _, page = page_of(("t.py::t", "passed", [campaign]))
    shown = settings_rows(page)
    assert (shown["budget"], shown["timeout"], shown["max_time"], shown["ratio"]) == ("inf", "inf", "inf", "none")
    assert {"elite", "smoothing", "epsilon", "batch", "initial"} <= set(shown) and "delta" not in shown
    assert re.search(r"<td class=num>[\d.]+ / inf</td>", page)  # the summary table's budget too
    assert setting_text("shrink_time", None) == "inf" and setting_text("ratio", None) == "none"
    assert setting_text("batch", None) == "default" and setting_text("budget", 200.0) == "200.0"
    assert unread_parameters({**campaign, "strategy": "not-registered-here"}) == []  # then every setting is shown


# 9. maps large enough to read, drawn once when shrinking removed nothing


def test_a_failures_map_is_twice_as_large_as_before_with_readable_ticks():
    result = falsify(straight, 130, iterations=1, confirm=0)
    campaign = campaign_data(result)
    svg = svg_of(plots.scenario_plot(campaign["failure"], campaign["geometry"], 130.0))
    width, height = svg_size(svg)
    assert width >= 2 * OLD_MAP_WIDTH and height >= 2 * OLD_MAP_WIDTH
    assert min(font_sizes(svg)) >= 10  # tick labels, axis names and legend (6-7 px before)
    _, page = page_of(("t.py::t", "failed", [campaign_data(result, rerun=RERUN)]))
    uris = re.findall(r'<img src="([^"]+)" alt="[^"]*as found', page)
    maps = [svg_of(uri) for uri in uris]
    assert maps and all(svg_size(drawn)[0] >= 2 * OLD_MAP_WIDTH for drawn in maps)


def test_heat_maps_have_readable_ticks_and_fit_the_page():
    result = falsify(below, 250, iterations=8)
    campaign = campaign_data(result)
    svg = svg_of(plots.profile_plot(campaign["profiles"], campaign["scenarios"], campaign["geometry"]))
    width, _ = svg_size(svg)
    assert min(font_sizes(svg)) >= 10 and width <= 800  # about 1,000 CSS pixels: the page's width
    figure = plots.profile_figure(campaign["profiles"], campaign["scenarios"], campaign["geometry"])
    heat_maps = [axes for axes in figure.axes if axes.images and axes.get_label() != "<colorbar>"]
    assert len(heat_maps) == len(campaign["profiles"]) == 5
    assert [axes.get_ylabel() for axes in heat_maps] == ["row (0 = lowest y)", "", "", "row (0 = lowest y)", ""]


def test_a_failure_whose_minimal_layout_is_the_layout_found_is_drawn_once():
    result = falsify(straight, 130, examples=[Example(((4, 4),), 3, "drt_example")], confirm=2)
    campaign = campaign_data(result, rerun=RERUN)
    (reproduction,) = campaign["reproductions"]
    assert reproduction["minimal"]["obstacles"] == reproduction["failure"]["obstacles"] == [[4, 4]]
    _, page = page_of(("t.py::t", "failed", [campaign]))
    block = page[page.index('<div class="failure">') :]
    block = block[: block.index("<h3>Path length per scenario</h3>")]
    assert block.count("<img ") == 1 and "minimal reproduction" not in block
    assert '<p class="label minimal-same">minimal: the layout as found (drawn once).</p>' in block
    assert "(minimal: the layout as found; the layout the regression line replays)" in block
    shrunk = campaign_data(falsify(straight, 130, iterations=1, confirm=0), rerun=RERUN)  # 39 -> 1 obstacles
    _, page = page_of(("t.py::t", "failed", [shrunk]))
    block = page[page.index('<div class="failure">') : page.index("<h3>Path length per scenario</h3>")]
    assert block.count("<img ") == 2 and "minimal: the layout as found" not in block


def test_a_parametrized_test_s_cases_are_ordered_by_their_ids():
    """test_budget[RRTConnect] came before test_budget[RRT]: "]" sorts after every letter (user
    trial 18)."""
    from pytest_drt.report.data import ordered_tests

    names = ["t.py::test_budget[RRTConnect]", "t.py::test_budget[RRT]", "t.py::test_budget", "t.py::test_a"]
    tests = [{"nodeid": name, "outcome": "passed"} for name in names]
    expected = ["t.py::test_a", "t.py::test_budget", "t.py::test_budget[RRT]", "t.py::test_budget[RRTConnect]"]
    assert [test["nodeid"] for test in ordered_tests(tests)] == expected
    assert [test["nodeid"] for test in page_order(tests)] == expected
