"""The examples are what the README's first command runs: they must do what the README says."""

from pathlib import Path

import pytest

pytest.importorskip("ompl")

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def test_examples_falsify_rrt_and_pass_the_rest(pytester):
    result = pytester.runpytest_subprocess(str(EXAMPLES), "-p", "no:cacheprovider", "-rf")
    result.assert_outcomes(failed=1, passed=4)
    result.stdout.fnmatch_lines(["FAILED *examples/test_ompl_rrt.py::test_rrt_meets_the_voyage_budget*"])
    assert (
        "rerun: pytest 'examples/test_ompl_rrt.py::test_rrt_meets_the_voyage_budget' --drt-seed=0"
        in result.stdout.str()
    )
    text = result.stdout.str()
    assert "verdict: budget at iteration" in text and "> budget 200" in text
    assert "nanobind" not in text + result.stderr.str()


def test_the_readme_shows_the_real_failure_message(pytester):
    readme = (EXAMPLES.parent / "README.md").read_text()
    shown = readme.split("## The failure message", 1)[1].split("```")[1].strip().splitlines()
    result = pytester.runpytest_subprocess(str(EXAMPLES / "test_ompl_rrt.py"), "-p", "no:cacheprovider")
    result.assert_outcomes(failed=1)
    lines = result.stdout.lines
    start = lines.index(shown[0])
    assert lines[start : start + len(shown)] == shown
