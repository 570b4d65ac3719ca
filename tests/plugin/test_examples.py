"""The examples are what the README's first command runs: they must do what the README and the docs say."""

import os
import shlex
from pathlib import Path

import pytest

pytest.importorskip("ompl")

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
README = (ROOT / "README.md").read_text()
GETTING_STARTED = (ROOT / "docs" / "getting-started.md").read_text()
ELIDED = "..."
"""A line of a shown failure message that stands for lines left out."""


def main_job_arguments():
    """The pytest arguments of the README's first command, with the examples' path made absolute."""
    command = README.split("```bash", 1)[1].split("```", 1)[0].strip()
    arguments = shlex.split(command.split(".venv/bin/pytest", 1)[1])
    return [str(EXAMPLES) if argument == "examples" else argument for argument in arguments]


def test_the_main_job_falsifies_rrt_passes_the_rest_and_writes_the_report(pytester):
    arguments = main_job_arguments()
    assert arguments[0] == str(EXAMPLES) and "--drt-report" in arguments
    result = pytester.runpytest_subprocess(*arguments, "-rfp")
    result.assert_outcomes(failed=1, passed=9)
    result.stdout.fnmatch_lines(["FAILED *examples/test_ompl_rrt.py::test_rrt_meets_the_voyage_budget*"])
    result.stdout.fnmatch_lines(  # the ratio budgets hold: a correct A* and RRT* are within them
        [
            "PASSED *examples/test_ratio_budgets.py::test_grid_astar_stays_within_6_percent_of_the_optimum*",
            "PASSED *examples/test_ratio_budgets.py::test_rrtstar_stays_within_40_percent_of_the_optimum*",
        ]
    )
    text = result.stdout.str()
    here = os.path.relpath(EXAMPLES, pytester.path)  # from where pytest ran, as its FAILED line says
    assert f"rerun: pytest '{here}/test_ompl_rrt.py::test_rrt_meets_the_voyage_budget' --drt-seed=0" in text
    assert "verdict: budget at iteration" in text and "> budget 200" in text
    assert "nanobind" not in text + result.stderr.str()
    page = (pytester.path / "drt-report.html").read_text()
    assert page.count('<section class="test"') == 8  # the comparison uses falsify() directly
    assert "Vargha-Delaney A12" in page
    assert len(page.encode()) <= 1_500_000  # the examples' report (maps 830 px wide since issue 17) stays under 1.5 MB


def shown_pieces(page):
    """The failure message a page shows under "## The failure message", as runs of lines the real
    message holds one after the other (the page may leave lines out between them)."""
    shown = page.split("## The failure message", 1)[1].split("```")[1].strip().splitlines()
    pieces = [[]]
    for line in shown:
        if line == ELIDED:
            pieces.append([])
        else:
            pieces[-1].append(line)
    return [piece for piece in pieces if piece]


def test_the_readme_and_the_docs_show_the_real_failure_message(pytester, monkeypatch):
    monkeypatch.chdir(ROOT)  # run from the repository's top, as the docs' command is
    result = pytester.runpytest_subprocess(str(EXAMPLES / "test_ompl_rrt.py"), "-p", "no:cacheprovider")
    result.assert_outcomes(failed=1)
    lines = result.stdout.lines
    assert len(shown_pieces(GETTING_STARTED)) == 1  # the docs show all of it
    for page in (README, GETTING_STARTED):
        start = 0
        for piece in shown_pieces(page):
            start = lines.index(piece[0], start)
            assert lines[start : start + len(piece)] == piece
            start += len(piece)


def test_the_main_job_installs_only_what_the_examples_need():
    import tomllib

    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    command = README.split("```bash", 1)[1].split("```", 1)[0]
    assert '.venv/bin/pip install -e ".[examples]"' in command
    assert extras["examples"] == ["pytest-drt[ompl,report]"]  # OMPL for the planners, matplotlib for the report
    assert not {"mypy", "ruff", "jsonschema"} & {name.split(">")[0] for name in extras["examples"]}
