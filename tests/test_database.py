import json
import os

import pytest
from helpers import below

from pytest_drt import Example, falsify
from pytest_drt.database import DatabaseProblem, FailureDatabase, SavedFailure, updated

NODE = "tests/test_nav.py::test_voyage"
PAIR = SavedFailure(((4, 4), (4, 5)), 123, "no_path", (9, 9), one_minimal=True)


def pair_planner(scenario):
    return None if scenario.matrix[4, 4] and scenario.matrix[4, 5] else below(scenario)


def test_save_and_load(tmp_path):
    db = FailureDatabase(tmp_path / "db")
    assert db.load(NODE) == []
    db.save(NODE, [PAIR])
    assert db.load(NODE) == [PAIR]
    assert db.load("tests/test_nav.py::test_other") == []
    data = json.loads(db.path(NODE).read_text())
    assert data == {
        "format": "pytest-drt failures",
        "version": 2,
        "nodeid": NODE,
        "failures": [
            {
                "obstacles": [[4, 4], [4, 5]],
                "seed": 123,
                "kind": "no_path",
                "grid": [9, 9],
                "one_minimal": True,
                "shrink_seeds": 1,
                "needed": 1,
            }
        ],
    }
    db.save(NODE, [])
    assert not db.path(NODE).exists()


def test_writes_are_atomic_and_leave_no_temporary_files(tmp_path, monkeypatch):
    db = FailureDatabase(tmp_path)
    db.save(NODE, [PAIR])

    def broken_replace(source, target):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OSError, match="disk full"):
        db.save(NODE, [PAIR, PAIR])
    monkeypatch.undo()
    assert db.load(NODE) == [PAIR]  # the old file is untouched
    assert [p.name for p in tmp_path.iterdir()] == [db.path(NODE).name]


def test_one_file_per_node_id(tmp_path):
    db = FailureDatabase(tmp_path)
    assert db.path("a.py::test_a") != db.path("a.py::test_b")
    assert db.path("a.py::test_a") == FailureDatabase(tmp_path).path("a.py::test_a")


def saved_file(failures, version=2):
    return json.dumps({"format": "pytest-drt failures", "version": version, "nodeid": NODE, "failures": failures})


def test_version_1_files_are_read_as_not_known_to_be_1_minimal(tmp_path):
    db = FailureDatabase(tmp_path)
    db.path(NODE).write_text(saved_file([{"obstacles": [[4, 4]], "seed": 5, "kind": "budget", "grid": [9, 9]}], 1))
    assert db.load(NODE) == [SavedFailure(((4, 4),), 5, "budget", (9, 9), one_minimal=False)]
    assert db.load(NODE)[0].example().minimal_for is None


@pytest.mark.parametrize(
    "content, reason",
    [
        ("nonsense", "not JSON"),
        ('{"format": "pytest-drt failures", "version": 3}', "file of version 1 or 2"),
        ('{"format": "pytest-drt failures", "version": 1, "nodeid": "x", "failures": []}', "holds failures of 'x'"),
        (saved_file({}), "not a list"),
        (saved_file([{"obstacles": [[1, 1]], "seed": 1, "kind": "ok", "grid": [9, 9]}]), "malformed"),
        (saved_file([{"obstacles": [[1, True]], "seed": 1, "kind": "budget", "grid": [9, 9]}]), "malformed"),
        (saved_file([{"obstacles": [[1, 1]], "seed": -1, "kind": "budget", "grid": [9, 9]}]), "malformed"),
        (saved_file([{"obstacles": [[1, 1]], "seed": 1, "kind": "budget", "grid": [0, 9]}]), "malformed"),
        (saved_file([{"obstacles": [], "seed": 1, "kind": "budget", "grid": [9, 9], "one_minimal": 1}]), "malformed"),
        (saved_file([{"obstacles": [], "seed": 1, "kind": "budget", "grid": [9, 9], "needed": 2}]), "malformed"),
    ],
)
def test_bad_files_are_problems_naming_the_file(tmp_path, content, reason):
    db = FailureDatabase(tmp_path)
    db.path(NODE).write_text(content)
    with pytest.raises(DatabaseProblem) as caught:
        db.load(NODE)
    assert str(db.path(NODE)) in str(caught.value) and reason in str(caught.value)


def test_updated_adds_the_minimal_failure_of_a_search():
    result = falsify(pair_planner, budget=1000, iterations=500, seed=1)
    assert updated([], result) == [SavedFailure(((4, 4), (4, 5)), result.failure.seed, "no_path", (9, 9), True)]
    bounded = falsify(pair_planner, budget=1000, iterations=500, seed=1, shrink_calls=2)
    assert not updated([], bounded)[0].one_minimal  # shrinking stopped early: not known to be 1-minimal


def test_updated_drops_a_replayed_failure_that_passes_and_keeps_one_not_reached():
    other = SavedFailure(((1, 1),), 7, "budget", (9, 9))
    passing = falsify(below, budget=1000, iterations=3, examples=[PAIR.example(), other.example()])
    assert updated([PAIR, other], passing) == []
    failing = falsify(pair_planner, budget=1000, iterations=3, examples=[PAIR.example(), other.example()])
    assert [r.origin for r in failing.replays] == ["database"]  # stopped at the first failure
    assert updated([PAIR, other], failing) == [PAIR, other]


def test_updated_keeps_saved_failures_when_a_drt_example_fails_first():
    example = Example(((4, 4), (4, 5)), 5, "drt_example")
    result = falsify(pair_planner, budget=1000, examples=[example, PAIR.example()])
    assert result.failure.origin == "drt_example"
    assert updated([PAIR], result) == [PAIR]


def test_updated_replaces_a_saved_failure_by_its_new_minimal():
    bigger = SavedFailure(((0, 0), (4, 4), (4, 5)), 123, "no_path", (9, 9))
    result = falsify(pair_planner, budget=1000, examples=[bigger.example()])
    assert updated([bigger], result) == [PAIR]
