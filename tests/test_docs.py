"""The docs' Python snippets run as written, given a planner of the user's."""

import re
from pathlib import Path

import pytest
from planners import straight

DOCS = Path(__file__).resolve().parents[1] / "docs"


def snippets(page):
    return re.findall(r"```python\n(.*?)```", (DOCS / page).read_text(), re.S)


def shortest(scenario):
    """The layout's exact shortest path: it meets the snippets' budget of 130 on their seed."""
    return scenario.shortest_path().points


@pytest.mark.parametrize("planner", [shortest, straight], ids=["passing", "failing"])
def test_the_api_page_s_snippets_run_as_written(planner, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # the failure store's snippet writes to ./failures
    blocks = snippets("api.md")
    assert len(blocks) >= 3
    namespace = {"my_planner": planner}
    for block in blocks:
        exec(compile(block, "api.md", "exec"), namespace)
    assert namespace["result"].passed is (planner is shortest)  # a passing result has no reproduction
    if planner is straight:  # the store saved the failure, and a second run replays it
        exec(compile(blocks[1], "api.md", "exec"), namespace)
        assert namespace["result"].replays and namespace["result"].replays[0].failed
