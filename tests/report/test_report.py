"""--drt-report, --drt-report-json, --drt-compare, the terminal summary and JUnit properties."""

import json
import os
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import jsonschema
import pytest
from planners import below

from pytest_drt.outcome import finite
from pytest_drt.report import html, summary
from pytest_drt.report.data import SCHEMA_VERSION, comparison, document, report_entry
from pytest_drt.report.summary import summary_lines

SCHEMA = json.loads((Path(__file__).resolve().parents[2] / "pytest_drt" / "report" / "schema.json").read_text())

TESTS = """
import pytest
from planners import below, straight

@pytest.mark.drt(budget=250, iterations=20)
def test_passes(drt_scenarios):
    drt_scenarios.check(below)

@pytest.mark.drt(budget=130, iterations=20)
def test_collides(drt_scenarios):
    drt_scenarios.check(straight)

@pytest.mark.drt(budget=float("inf"), iterations=15, explore=True)
def test_unbounded(drt_scenarios):
    drt_scenarios.check(below)

LUCKY = []

def lucky(scenario):  # finds no path for the first seed it is given only
    LUCKY.append(LUCKY[0] if LUCKY else scenario.seed)
    return None if scenario.seed == LUCKY[0] else below(scenario)

@pytest.mark.drt(budget=250, iterations=10, min_fail_rate=0.5, repeats=2)
def test_waives(drt_scenarios):
    drt_scenarios.check(lucky)

def test_plain():
    pass
"""

NODES = (
    "test_drt.py::test_collides",
    "test_drt.py::test_passes",
    "test_drt.py::test_unbounded",
    "test_drt.py::test_waives",
)


@pytest.fixture
def project(pytester, shared_planners):
    pytester.makepyfile(test_drt=TESTS)
    return pytester


def validate(document):
    jsonschema.validate(document, SCHEMA, cls=jsonschema.Draft202012Validator)


def test_the_schema_is_a_valid_json_schema():
    jsonschema.Draft202012Validator.check_schema(SCHEMA)
    assert SCHEMA["properties"]["version"]["const"] == SCHEMA_VERSION


def test_json_report_validates_and_holds_every_drt_test(project):
    project.mkdir("out")
    result = project.runpytest("--drt-report-json=out/report.json", "--drt-no-db")
    result.assert_outcomes(passed=4, failed=1)
    document = json.loads((project.path / "out" / "report.json").read_text())
    validate(document)
    assert [test["nodeid"] for test in document["tests"]] == list(NODES)
    collides, passes, unbounded, waives = document["tests"]
    assert collides["outcome"] == "failed" and passes["outcome"] == "passed"
    campaign = collides["campaigns"][0]
    assert campaign["label"] == "drt" and campaign["failure_counts"] == {"collision": 1}
    assert campaign["rerun"] == "pytest 'test_drt.py::test_collides' --drt-seed=0"
    assert campaign["scenarios"] == 1 and campaign["failure"]["kind"] == "collision"
    assert campaign["minimal"]["one_minimal"] and len(campaign["minimal"]["obstacles"]) == 1
    assert passes["campaigns"][0]["scenarios"] == 20 and passes["campaigns"][0]["lengths"] == [200.0] * 20
    assert unbounded["campaigns"][0]["settings"]["budget"] is None
    assert len(passes["campaigns"][0]["profiles"]) == 5  # 4 points of the campaign and the end
    assert document["comparison"] is None and not document["interrupted"]
    assert "drt report: " in result.stdout.str() and "report.json" in result.stdout.str()
    (reproduction,) = campaign["reproductions"]
    # the straight line ignores its seed: the same path on the own seed and 3 fresh ones ends confirmation
    assert reproduction["confirmation"]["failures"] == reproduction["confirmation"]["runs"] == 3
    assert reproduction["confirmation"]["deterministic"]
    assert reproduction["confirmation"]["interval"] == [pytest.approx(0.2924, abs=1e-4), 1.0]
    assert reproduction["regression"].startswith("@pytest.mark.drt_example(obstacles=[(4, ")
    assert not reproduction["waived"] and campaign["failure"]["trials"][0]["kind"] == "collision"
    (waived,) = waives["campaigns"][0]["reproductions"]
    assert waived["waived"] and waived["screening"]["flaky"] and waives["outcome"] == "passed"
    assert waived["confirmation"] is None and waived["minimal"] is None
    assert waived["failure"]["rate"] == {
        "failures": 1,
        "runs": 2,
        "rate": 0.5,
        "interval": [pytest.approx(0.0126, abs=1e-4), pytest.approx(0.9874, abs=1e-4)],
    }


def test_html_report_is_self_contained_with_a_section_per_test(project):
    project.runpytest("--drt-report", "--drt-no-db").assert_outcomes(passed=4, failed=1)
    page = (project.path / "drt-report.html").read_text()
    for nodeid in NODES:
        assert f'data-nodeid="{nodeid}"' in page
    assert "test_plain" not in page
    assert page.count('<img src="data:image/svg+xml;charset=utf-8,') >= 3 * 2
    assert not re.search(r"""(src|href)=["']?(https?:|//)""", page)
    assert "<link" not in page and "<iframe" not in page
    assert re.findall(r"<script[^>]*>", page) == ["<script>"]  # one inline script, nothing it loads
    script = page[page.index("<script>") : page.index("</script>")]
    assert not re.search(r"fetch|XMLHttpRequest|import|https?:|src\s*=|WebSocket|eval", script)
    assert "Path length per scenario" in page and "minimal reproduction" in page
    assert "fails in 3 of 3 fresh seeds (100 %, 95 % CI 29-100 %); the same path on 4 seeds" in page
    assert "flaky, it failed with its own seed only" in page and "waived: below min_fail_rate" in page


def test_compare_runs_random_testing_beside_drt(project, monkeypatch):
    monkeypatch.setenv("COLUMNS", "200")  # the summary's rows as one table
    result = project.runpytest(
        "--drt-compare=random", "--drt-report-json=report.json", "--drt-report=r.html", "--drt-no-db"
    )
    result.assert_outcomes(passed=4, failed=1)  # the random campaigns do not change outcomes
    document = json.loads((project.path / "report.json").read_text())
    validate(document)
    for test in document["tests"]:
        drt, random = test["campaigns"]
        assert (drt["label"], random["label"], random["strategy"]) == ("drt", "random", "random")
        assert (drt["role"], random["role"]) == ("main", "comparison")
        assert random["scenarios"] == drt["scenarios"] and random["seed"] != drt["seed"]
        assert random["minimal"] is None
    passes = document["tests"][1]
    assert passes["comparison"]["a12_lengths"] == 0.5  # both always 200
    assert document["comparison"]["a12_longest"] is not None
    page = (project.path / "r.html").read_text()
    assert "Vargha-Delaney A12 of DRT's path lengths over random testing's: <b>0.50</b>" in page
    session = document["comparison"]
    assert session["longest_samples"] == [4, 4] and session["a12_longest_interval"] is None  # 4 values: no interval
    line = f"compared: the session: A12 {session['a12_longest']:.2f} of the campaigns' longest"
    assert line in result.stdout.str()  # the terminal says what the page says
    assert "4 and 4 campaigns (every test pooled) (too few for an interval: 5 a side needed)" in result.stdout.str()
    collides = document["tests"][0]["comparison"]  # failed at its first scenario: one path a side
    assert collides["samples"] == [1, 1] and collides["a12_lengths_interval"] is None
    assert "1 and 1 paths (too few for an interval: 5 a side needed)" in result.stdout.str()
    assert "(no interval: fewer than 5 a side)" in page
    assert passes["comparison"]["a12_lengths_interval"] == [0.5, 0.5]  # 20 a side: an interval
    row = next(line for line in result.stdout.lines if line.startswith(passes["nodeid"] + " "))
    assert row.endswith(f" {passes['campaigns'][0]['seconds']:.2f}s")  # the test's own campaign: not random's


def test_terminal_summary_has_one_aligned_row_per_drt_test(project, monkeypatch):
    monkeypatch.setenv("COLUMNS", "200")  # wide enough for whole node ids
    result = project.runpytest("--drt-no-db")
    lines = result.stdout.lines
    top = next(i for i, line in enumerate(lines) if "drt summary" in line)
    header, *rows = lines[top + 1 : top + 6]
    assert header.split() == ["test", "scenarios", "longest", "/", "budget", "verdict", "obstacles", "time"]
    assert [row.split()[0] for row in rows] == list(NODES)
    assert rows[0].split()[1:6] == ["1", "100.0", "/", "130", "collision"]
    assert rows[1].split()[1:6] == ["20", "200.0", "/", "250", "ok"]
    assert rows[2].split()[1:6] == ["15", "200.0", "/", "inf", "ok"]  # an infinite budget: as the page reads it
    end = header.index("scenarios") + len("scenarios")  # numbers are right-aligned under their header
    assert all(row[:end].endswith(count) for row, count in zip(rows, ["1", "20", "15", "10"]))
    assert rows[3].split()[5:8] == ["ok", "(1", "waived)"]
    assert lines[top + 6].startswith("waived: test_drt.py::test_waives: no_path in 0 of 20 fresh seeds")
    assert len({row.index(row.split()[1]) + len(row.split()[1]) for row in rows}) == 1


def test_the_summary_shows_each_test_s_most_frequent_waived_layout_and_counts_the_rest():
    from test_reproduction import rare_worst_common_milder

    from pytest_drt import falsify
    from pytest_drt.outcome import campaign_data
    from pytest_drt.report.data import document, report_entry
    from pytest_drt.report.summary import waived_lines
    from pytest_drt.wording import regression_line

    result = falsify(rare_worst_common_milder, budget=250, explore=True, min_fail_rate=0.5, seed=1, strategy="random")
    assert len(result.waived) == 3
    most = max(result.waived, key=lambda reproduction: reproduction.decisive.rate)
    doc = document([report_entry("t.py::t", "failed", 0.1, [campaign_data(result)])], 0, False)
    first, rest = waived_lines(doc)
    assert first.startswith("waived: t.py::t: budget in ")
    assert first.endswith(regression_line(most.layout.cells, most.layout.seed))
    assert rest == "waived: t.py::t: and 2 more layouts (in the report)"


def test_summary_lines_align_numbers_right():
    document = {
        "tests": [
            {"nodeid": "a.py::t", "campaigns": [campaign(lengths=[150.0], budget=130.0)]},
            {"nodeid": "b.py::longer_name", "campaigns": [campaign(lengths=[99.5, 101.25], budget=None)]},
        ]
    }
    header, first, second = summary_lines(document)
    assert first.index("150.0 / 130") + len("150.0 / 130") == second.index("101.2 / inf") + len("101.2 / inf")
    assert header.startswith("test ")


def test_the_summary_verdict_names_every_kind_reproduced():
    from pytest_drt import falsify
    from pytest_drt.outcome import campaign_data

    seen = []

    def lost_once(scenario):  # no path for the first seed it sees, else a detour over budget
        seen.append(seen[0] if seen else scenario.seed)
        return None if scenario.seed == seen[0] else [scenario.start, (0, 0), (100, 0), scenario.goal]

    result = falsify(lost_once, budget=1, iterations=8, strategy="random", batch=4, seed=5, confirm=0)
    doc = document([report_entry("t.py::t", "failed", 0.1, [campaign_data(result)])], 0, False)
    (_, row) = summary_lines(doc)[:2]
    assert "  no_path, budget  " in row and [r.kind for r in result.reproductions] == ["no_path", "budget"]


def campaign(lengths, budget, label="drt", ratios=None, quality="length"):
    measured = [length for length in lengths if length is not None]
    longest = {"length": max(measured), "origin": "search", "iteration": 1} if measured else None
    return {
        "label": label,
        "strategy": label,
        "role": "main" if label == "drt" else "comparison",
        "scenarios": len(lengths),
        "lengths": lengths,
        "ratios": ratios if ratios is not None else [None] * len(lengths),
        "longest": longest,
        "settings": {"budget": budget, "quality": quality},
        "failure": None,
        "failures": [],
        "minimal": None,
        "reproductions": [],
        "replays": [],
        "unsolvable": 0,
        "accepted_counts": {},
        "interrupted": False,
        "seconds": 0.5,
    }


def test_comparison_statistics():
    drt = [campaign([3.0, 4.0], 10.0), campaign([5.0], 10.0)]
    random = [campaign([1.0, 2.0], 10.0, "random"), campaign([None, 4.0], 10.0, "random")]
    found = comparison(drt + random)
    # lengths 3, 4, 5 against 1, 2, 4 (no length dropped): 2 + 2.5 + 3 of 9 pairs
    assert found["a12_lengths"] == pytest.approx(7.5 / 9)
    assert (found["longer"], found["ties"], found["samples"]) == (pytest.approx(7 / 9), pytest.approx(1 / 9), [3, 3])
    assert found["a12_lengths_interval"] is None and found["resamples"] == 2000  # 3 a side: too few for one
    # longest 4, 5 against 2, 4: 1.5 + 2 of 4 pairs
    assert found["a12_longest"] == pytest.approx(3.5 / 4) and found["campaigns"] == [2, 2]
    assert found["longest_samples"] == [2, 2] and found["a12_longest_interval"] is None
    assert found["ratios"] is None  # the campaigns rank by length
    assert comparison(drt) is None
    assert finite(float("inf")) is None and finite(2.5) == 2.5
    many = comparison(
        [campaign([3.0, 4.0, 5.0, 6.0, 2.0, 7.0], 10.0), campaign([1.0, 2.0, 4.0, 3.0, 1.5], 10.0, "random")]
    )
    low, high = many["a12_lengths_interval"]  # 6 and 5 a side: an interval
    assert 0 <= low <= many["a12_lengths"] <= high <= 1 and low < high
    assert (
        comparison(
            [campaign([3.0, 4.0, 5.0, 6.0, 2.0, 7.0], 10.0), campaign([1.0, 2.0, 4.0, 3.0, 1.5], 10.0, "random")]
        )
        == many
    )  # seeded


def test_the_session_counts_the_tests_whose_search_went_further_than_random_testing():
    def test(nodeid, searched, drawn, quality="length"):
        main = campaign(searched, 10.0, quality=quality, ratios=[v / 100 for v in searched])
        random = campaign(drawn, 10.0, "random", quality=quality, ratios=[v / 100 for v in drawn])
        return report_entry(nodeid, "passed", 1.0, [main, random])

    five = [1.0, 1.0, 1.0, 1.0]
    tests = [test("a.py::t", [5.0, *five], [4.0, *five]), test("b.py::t", [3.0, *five], [3.0, 2.0, *five])]
    tests += [test("c.py::t", [2.0, *five], [6.0, *five]), test("d.py::t", [900.0, *five], [100.0, *five])]
    tests.append(test("e.py::t", [50.0], [10.0]))  # stopped at its first failure: one path a side
    tests.append(test("f.py::t", [7.0, *five], [8.0, *five], "ratio"))  # by its ratios: 0.07 < 0.08
    replayed = campaign([], 10.0)  # a saved failure failed first: no search, no comparison
    replayed["replays"] = [{"length": None}]
    tests.append(report_entry("g.py::t", "failed", 1.0, [replayed]))
    doc = document(tests, 0, False)
    assert doc["comparison"]["paired"] == {"longer": 2, "shorter": 2, "same": 1, "too_few": 1, "not_searched": 1}
    assert all(t["comparison"]["paired"] is None for t in doc["tests"] if t["comparison"])  # per test: nothing to pair
    line = "compared: the session: the search went further than random testing (longest path, or largest ratio)"
    tail = (
        " in 2 of 5 tests (2 less far, 1 as far); 1 test with too few paths to compare; 1 test not compared (a"
        " replayed layout failed, so the search did not run)"
    )
    assert summary.comparison_lines(doc)[-2] == line + tail


def test_a_ratio_search_is_compared_by_its_ratios():
    lengths = [110.0, 120.0, 130.0, 140.0, 150.0]
    drt = campaign(lengths, None, ratios=[1.3, 1.2, 1.25, 1.4, 1.1], quality="ratio")  # shorter paths, worse ratios
    random = campaign([160.0, 170.0, 180.0, 190.0, None], None, "random", [1.05, 1.1, 1.0, 1.02, None], "ratio")
    found = comparison([drt, random])
    assert found["a12_lengths"] == 0.0  # every path shorter than random testing's
    ratios = found["ratios"]
    assert ratios["samples"] == [5, 4] and ratios["a12"] == pytest.approx((4 * 4 + 3.5) / 20)  # 1.1 ties 1.1 once
    assert ratios["larger"] == pytest.approx(19 / 20) and ratios["ties"] == pytest.approx(1 / 20)
    assert ratios["interval"] is None  # 4 ratios on random's side
    document = {
        "tests": [{"nodeid": "t.py::t", "campaigns": [{**drt, "strategy": "guided"}, random], "comparison": found}]
    }
    line = summary.comparison_lines(document)[0]
    assert line.startswith(f"compared: t.py::t: A12 {ratios['a12']:.2f} of Guided's ratios (length / optimum) over")
    page = html._a12_text(found, "Guided")  # the page: the ratios first, then the lengths
    assert (
        "A12 of Guided's ratios (length / optimum) over random testing's: <b>0.97</b> (no interval: fewer than 5"
        in page
    )
    assert page.index("ratios (length / optimum)") < page.index("Guided's path lengths over random testing's: <b>0.00")
    length_only = campaign(lengths, None, ratios=[1.3, 1.2, 1.25, 1.4, 1.1])  # quality="length": lengths compared
    assert comparison([length_only, random])["ratios"] is None


def test_junit_xml_carries_drt_properties(project):
    project.runpytest("--junitxml=junit.xml", "--drt-no-db")
    tree = ElementTree.parse(project.path / "junit.xml")
    cases = {case.get("name"): case for case in tree.iter("testcase")}
    properties = {prop.get("name"): prop.get("value") for prop in cases["test_collides"].iter("property")}
    assert properties == {
        "drt_scenarios": "1",
        "drt_worst_length": "100",
        "drt_budget": "130",
        "drt_verdict": "collision",
        "drt_confirmed": "3/3",
    }
    passed = {prop.get("name"): prop.get("value") for prop in cases["test_passes"].iter("property")}
    assert passed["drt_verdict"] == "ok" and passed["drt_scenarios"] == "20"
    assert not list(cases["test_plain"].iter("property"))


def test_junit_xml_names_the_ratio_and_the_layouts_replayed_and_counts_them_as_the_summary_does(
    pytester, shared_planners, monkeypatch
):
    monkeypatch.setenv("COLUMNS", "200")  # the summary's rows as one table
    pytester.makepyfile(
        test_junit="""
        import pytest
        from planners import below, straight

        @pytest.mark.drt(ratio=3, iterations=3)
        def test_ratio(drt_scenarios):
            drt_scenarios.check(below)

        @pytest.mark.drt_example(obstacles=[(1, 1)], seed=5)
        @pytest.mark.drt(budget=1000, iterations=3)
        def test_replays(drt_scenarios):
            drt_scenarios.check(below)

        @pytest.mark.drt_example(obstacles=[(4, 4)], seed=5)
        @pytest.mark.drt(budget=1000, iterations=3)
        def test_replayed_only(drt_scenarios):
            drt_scenarios.check(straight)
        """
    )
    result = pytester.runpytest("--junitxml=junit.xml", "--drt-no-db")
    result.assert_outcomes(passed=2, failed=1)
    result.stdout.re_match_lines(
        [
            r"test_junit.py::test_replayed_only +0 \+ 1 replayed +100\.0 / 1000 +collision",
            r"test_junit.py::test_replays +3 \+ 1 replayed +200\.0 / 1000 +ok",  # as JUnit
        ]
    )
    cases = {case.get("name"): case for case in ElementTree.parse(pytester.path / "junit.xml").iter("testcase")}
    ratio, replays, replayed_only = (
        {p.get("name"): p.get("value") for p in cases[name].iter("property")}
        for name in ("test_ratio", "test_replays", "test_replayed_only")
    )
    assert (ratio["drt_budget"], ratio["drt_ratio"], "drt_replayed" in ratio) == ("inf", "3", False)
    assert 1.5 < float(ratio["drt_worst_ratio"]) < 2  # below's 200 over optima of about 100-130
    assert "drt_worst_ratio" not in replays
    assert (replays["drt_replayed"], "drt_ratio" in replays, replays["drt_scenarios"]) == ("1", False, "3")
    # a replayed failure before any search: its length is the summary's longest, and JUnit's
    assert (replayed_only["drt_scenarios"], replayed_only["drt_replayed"]) == ("0", "1")
    assert replayed_only["drt_worst_length"] == "100" and replayed_only["drt_verdict"] == "collision"


def test_the_comparison_is_in_the_terminal_without_a_report_and_random_is_not_compared_with_itself(
    pytester, shared_planners
):
    pytester.makepyfile(
        test_compare="""
        import pytest
        from planners import below

        @pytest.mark.drt(budget=1000, iterations=6)
        def test_drt(drt_scenarios):
            drt_scenarios.check(below)

        @pytest.mark.drt(budget=1000, iterations=6, strategy="random")
        def test_random(drt_scenarios):
            drt_scenarios.check(below)
        """
    )
    result = pytester.runpytest("--drt-no-db", "--drt-compare=random", "--drt-report-json=r.json")
    result.assert_outcomes(passed=2)
    result.stdout.re_match_lines(
        [
            r"compared: test_compare.py::test_drt: A12 0\.50 \(0\.50-0\.50\) of DRT's path lengths over random "
            r"testing's, 6 and 6 paths"
        ]
    )
    assert "compared: test_compare.py::test_random" not in result.stdout.str()
    tests = {t["nodeid"]: t for t in json.loads((pytester.path / "r.json").read_text())["tests"]}
    roles = {nodeid: [c["role"] for c in test["campaigns"]] for nodeid, test in tests.items()}
    assert roles == {"test_compare.py::test_drt": ["main", "comparison"], "test_compare.py::test_random": ["main"]}
    plain = pytester.runpytest("--drt-no-db")
    assert "compared:" not in plain.stdout.str()


def test_xdist_gives_one_merged_report_and_one_summary(project):
    pytest.importorskip("xdist")
    result = project.runpytest_subprocess("-n", "2", "--drt-report-json=report.json", "--drt-report", "--drt-no-db")
    result.assert_outcomes(passed=4, failed=1)
    document = json.loads((project.path / "report.json").read_text())
    validate(document)
    assert [test["nodeid"] for test in document["tests"]] == list(NODES)
    assert result.stdout.str().count("drt summary") == 1
    assert sorted(p.name for p in project.path.iterdir() if p.name.startswith(("report", "drt-report"))) == [
        "drt-report.html",
        "report.json",
    ]
    plain = project.runpytest_subprocess("-p", "no:xdist", "--drt-report-json=plain.json", "--drt-no-db")
    plain.assert_outcomes(passed=4, failed=1)
    assert [t["nodeid"] for t in json.loads((project.path / "plain.json").read_text())["tests"]] == list(NODES)


def test_an_interrupted_run_still_writes_the_report_of_finished_tests(pytester, shared_planners):
    pytester.makepyfile(
        test_drt=TESTS
        + """
@pytest.mark.drt(budget=250, iterations=20)
def test_zz_interrupted(drt_scenarios):
    calls = []
    def planner(scenario):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return below(scenario)
    drt_scenarios.check(planner)
"""
    )
    result = pytester.runpytest("--drt-report-json=report.json", "--drt-report", "--drt-no-db")
    assert result.ret == pytest.ExitCode.INTERRUPTED
    document = json.loads((pytester.path / "report.json").read_text())
    validate(document)
    assert document["interrupted"] is True
    assert [test["nodeid"] for test in document["tests"]] == [*NODES, "test_drt.py::test_zz_interrupted"]
    stopped = document["tests"][-1]
    assert stopped["outcome"] == "interrupted" and stopped["campaigns"][0]["interrupted"]
    assert stopped["campaigns"][0]["scenarios"] == 2  # what it found before Ctrl-C is kept
    page = (pytester.path / "drt-report.html").read_text()
    assert "the run was interrupted: finished tests, and what the stopped one found" in page


@pytest.mark.parametrize(
    "option, expected",
    [
        ("--drt-report=test_drt.py/report.html", "cannot make the directory test_drt.py (a file is in the way)"),
        ("--drt-report-json=test_drt.py/a/r.json", "cannot make the directory test_drt.py/a (a file is in the way)"),
        ("--drt-report=.", "that is a directory"),
    ],
)
def test_an_unwritable_report_path_is_an_error_at_session_start(project, option, expected):
    result = project.runpytest(option)
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    assert expected in result.stderr.str()
    assert "passed" not in result.stdout.str() and "failed" not in result.stdout.str()


def test_a_missing_report_directory_is_made_as_junitxml_makes_its_own(project):
    """It was refused (user trial 16: --drt-report=reports/rrt.html with no reports/ yet)."""
    result = project.runpytest("--drt-report=reports/html/rrt.html", "--drt-report-json=reports/r.json", "--drt-no-db")
    assert result.ret in (pytest.ExitCode.OK, pytest.ExitCode.TESTS_FAILED)
    assert (project.path / "reports" / "html" / "rrt.html").is_file()
    validate(json.loads((project.path / "reports" / "r.json").read_text()))


@pytest.mark.skipif(getattr(os, "geteuid", lambda: 1)() == 0, reason="root may write into a read-only directory")
def test_a_read_only_directory_is_refused(project):
    locked = project.mkdir("locked")
    locked.chmod(0o500)
    result = project.runpytest(f"--drt-report={locked}/report.html")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    assert "cannot write there (permission denied)" in result.stderr.str()


def test_the_html_report_without_matplotlib_says_how_to_install_it(project, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    result = project.runpytest("--drt-report")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    assert 'draws its plots with matplotlib, which is not installed: pip install "pytest-drt[report]"' in (
        result.stderr.str()
    )
    project.runpytest("--drt-report-json=report.json", "--drt-no-db").assert_outcomes(passed=4, failed=1)


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
]


@pytest.mark.skipif(CHROMIUM is None, reason="needs Debian's chromium package (apt-get install chromium)")
def test_the_report_renders_in_headless_chromium(project, tmp_path):
    from PIL import Image

    project.runpytest("--drt-report=page.html", "--drt-compare=random", "--drt-no-db")
    page = (project.path / "page.html").as_uri()
    common = [CHROMIUM, *CHROMIUM_FLAGS, f"--user-data-dir={tmp_path / 'profile'}"]
    shot = tmp_path / "shot.png"
    screenshot = subprocess.run(
        [*common, "--window-size=1200,1600", f"--screenshot={shot}", "--enable-logging=stderr", "--v=0", page],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert shot.exists(), screenshot.stderr
    image = Image.open(shot).convert("L")
    low, high = image.getextrema()
    assert high - low > 100  # not blank
    assert len(image.resize((60, 80)).getcolors(maxcolors=4800)) > 10  # text and plots, not one flat colour
    console = [line for line in screenshot.stderr.splitlines() if "CONSOLE" in line or "Uncaught" in line]
    assert console == []
    dom = subprocess.run([*common, "--dump-dom", page], capture_output=True, text=True, timeout=120).stdout
    for nodeid in NODES:
        assert f'data-nodeid="{nodeid}"' in dom
    assert dom.count("<section") == len(NODES)


def test_a_failed_replay_shows_its_verdict_and_length_in_the_summary():
    from pytest_drt import Example, falsify
    from pytest_drt.outcome import campaign_data
    from pytest_drt.report.data import report_entry
    from pytest_drt.report.summary import summary_rows

    result = falsify(below, budget=130, examples=[Example(((4, 4),), 3, "drt_example")], confirm=0)
    assert not result.history and result.failure.origin == "drt_example"
    test = report_entry("t.py::test_replay", "failed", 0.1, [campaign_data(result)])
    (row,) = summary_rows({"tests": [test]})[1:]
    assert row[1:4] == ("0 + 1 replayed", "200.0 / 130", "budget")


def test_a_ratio_campaign_reports_the_worst_ratio_it_reached():
    from pytest_drt import failure_message, falsify
    from pytest_drt.outcome import campaign_data
    from pytest_drt.report.data import document, report_entry

    result = falsify(below, ratio=3, iterations=8, seed=2)
    ratios = [r.length / r.verdict.optimum for r in result.history]
    data = campaign_data(result)
    assert data["worst_ratio"] == max(ratios) and data["worst_ratio"] != 200 / data["longest"]["optimum"]
    assert f"worst ratio {max(ratios):.4f} x optimum (ratio 3)" in failure_message(result)
    doc = document([report_entry("t.py::t", "passed", 0.1, [data])], 0, False)
    validate(doc)
    assert f"200.0 / 3 x optimum, worst {max(ratios):.3f} x" in "\n".join(summary_lines(doc))
    plain = campaign_data(falsify(below, budget=250, iterations=3))
    assert (
        plain["worst_ratio"] is None
        and "worst" not in summary_lines(document([report_entry("t.py::t", "passed", 0.1, [plain])], 0, False))[1]
    )


def test_a_summary_wider_than_the_terminal_prints_each_test_as_a_block_that_fits():
    from pytest_drt import falsify
    from pytest_drt.outcome import campaign_data
    from pytest_drt.report.data import document, report_entry

    data = campaign_data(falsify(below, ratio=3, budget=250, iterations=8, seed=2))
    nodeid = "tests/test_navigation_stack.py::test_the_planner_stays_within_three_times_the_optimum"
    doc = document([report_entry(nodeid, "passed", 0.1, [data])] * 2, 0, False)
    header, row, _ = summary_lines(doc)
    assert len(row) > 80 and header.startswith("test ")  # no width given: the aligned table
    assert summary_lines(doc, len(row)) == [header[: len(row)].rstrip(), row, row]  # it fits: the table
    lines = summary_lines(doc, 80)
    assert all(len(line) <= 80 for line in lines) and len(lines) == 6
    first, *cells = lines[:3]
    assert first == "..." + nodeid[-77:]  # the node id on its own line, cut from the left
    said = " ".join(line.strip() for line in cells)
    assert said.startswith("scenarios 8; longest / budget ") and "250, 3 x optimum, worst " in said
    # an empty cell is left out
    assert said.endswith(f"; verdict ok; time {data['seconds']:.2f}s") and "obstacles" not in said
    assert lines[3:] == lines[:3]


@pytest.mark.parametrize("on_ci", [False, True])
def test_an_80_column_terminal_gets_each_test_as_a_block_and_a_ci_log_the_whole_table(project, monkeypatch, on_ci):
    monkeypatch.setenv("COLUMNS", "80")
    for name in ("CI", "BUILD_NUMBER"):
        monkeypatch.delenv(name, raising=False)
    if on_ci:
        monkeypatch.setenv("CI", "true")
    lines = project.runpytest("--drt-no-db", "-k", "passes or waives").stdout.lines
    top = next(i for i, line in enumerate(lines) if "drt summary" in line)
    shown = lines[top + 1 : next(i for i, line in enumerate(lines) if line.startswith("waived: "))]
    if on_ci:  # a log is read wide: the aligned table, rows longer than 80
        assert shown[0].split()[:2] == ["test", "scenarios"] and max(map(len, shown)) > 80
        assert [row.split()[0] for row in shown[1:]] == ["test_drt.py::test_passes", "test_drt.py::test_waives"]
    else:
        assert max(map(len, shown)) <= 80 and shown[0] == "test_drt.py::test_passes"
        assert shown[1].startswith("    scenarios 20; longest / budget 200.0 / 250; verdict ok")
        assert "test_drt.py::test_waives" in shown and any("verdict ok (1 waived)" in line for line in shown)


def test_every_line_of_the_summary_s_blocks_fits_the_terminal_whatever_its_width():
    from pytest_drt import falsify
    from pytest_drt.outcome import campaign_data
    from pytest_drt.report.data import document, report_entry

    data = campaign_data(falsify(below, ratio=3, budget=250, iterations=8, seed=2))
    doc = document([report_entry("t.py::test_a_planner_within_three_times_the_optimum", "passed", 0.1, [data])], 0, 0)
    widest = max(map(len, summary_lines(doc)))
    for width in range(62, widest + 1):  # from where the longest cell (56) fits, indented, with its ";"
        lines = summary_lines(doc, width)
        assert max(map(len, lines)) <= width, (width, lines)


def test_a_comparison_without_lengths_still_says_what_random_testing_found_and_is_counted():
    """Random testing that found only no_path got no compared: line and was left out of the
    session's count (user trial 18)."""
    from pytest_drt import falsify
    from pytest_drt.outcome import campaign_data
    from pytest_drt.report.data import document, report_entry
    from pytest_drt.report.summary import comparison_lines

    searched = falsify(below, budget=250, iterations=10, seed=1)
    lost = falsify(lambda scenario: None, budget=250, iterations=3, strategy="random", explore=True, seed=4)
    both = falsify(below, budget=250, iterations=10, strategy="random", explore=True, seed=5)
    tests = [
        report_entry("t.py::t_lost", "passed", 0.1, [campaign_data(searched), campaign_data(lost, "comparison")]),
        report_entry("t.py::t_both", "passed", 0.1, [campaign_data(searched), campaign_data(both, "comparison")]),
    ]
    doc = document(tests, 0, False)
    lines = comparison_lines(doc)
    assert (
        "compared: t.py::t_lost: no A12: random testing measured no path length in 3 scenarios (3 no_path verdicts)"
        in lines
    )
    assert any(line.startswith("compared: t.py::t_lost: random testing found 3 no_path failures the search did not")
               for line in lines)  # fmt: skip
    paired = doc["comparison"]["paired"]
    assert sum(paired.values()) == 2 and paired["too_few"] == 1  # every compared test counted
    assert any(line.startswith("compared: the session: the search went further") for line in lines)


def test_failures_only_the_random_comparison_found_are_said_with_a_line_that_replays_one():
    from pytest_drt import falsify
    from pytest_drt.outcome import campaign_data
    from pytest_drt.report.data import document, report_entry
    from pytest_drt.report.summary import comparison_lines
    from pytest_drt.wording import regression_line

    def lost_behind_the_centre(scenario):  # no path when the centre cell holds an obstacle
        return None if scenario.matrix[4, 4] else [scenario.start, (0, 0), (100, 0), scenario.goal]

    searched = falsify(lost_behind_the_centre, budget=250, iterations=10, strategy="random", initial=0.0)  # empty maps
    compared = falsify(lost_behind_the_centre, budget=250, iterations=10, strategy="random", explore=True, seed=4)
    assert searched.passed and not searched.failures and {f.kind for f in compared.failures} == {"no_path"}
    campaigns = [campaign_data(searched), campaign_data(compared, "comparison")]
    lines = comparison_lines(document([report_entry("t.py::t", "passed", 0.1, campaigns)], 0, False))
    first = compared.failures[0]
    count = len(compared.failures)
    said = f"compared: t.py::t: random testing found {count} no_path failure{'s' * (count > 1)} the search did not"
    assert f"{said} (in the report); the first: {regression_line(first.cells, first.seed)}" in lines
    rated = falsify(lost_behind_the_centre, budget=250, iterations=10, strategy="random", initial=0.0, min_fail_rate=1)
    campaigns = [campaign_data(rated), campaign_data(compared, "comparison")]
    lines = comparison_lines(document([report_entry("t.py::t", "passed", 0.1, campaigns)], 0, False))
    [line] = [line for line in lines if line.startswith(said)]
    assert line.startswith(  # the pasted line of a min_fail_rate test may pass: it is told so (user trial 17)
        f"{said} (in the report; unconfirmed, each on one seed: this test fails a layout only at min_fail_rate 100 % "
        "of fresh seeds, and the line replays it so); the first: "
    )
    both = [campaign_data(compared), campaign_data(compared, "comparison")]  # the search found them too
    assert not any(
        "the search did not" in line
        for line in comparison_lines(document([report_entry("t.py::t", "failed", 0.1, both)], 0, False))
    )
