"""The failure database meets files it cannot use, as a user meets them: through pytest.

Each bad entry gives a passing test and a DrtDatabaseWarning naming the file, promptly: never an
error of the test, a hang, or a read without end. The runs that a regression could hang run in a
subprocess with a timeout.
"""

import json
import os

import pytest
from helpers import share_planners

from pytest_drt.database import MAX_BYTES, FailureDatabase

EMPTY_MAPS_ARE_MEANT = ("-W", "ignore::pytest_drt.settings.DrtVacuousWarning")
"""These runs use initial=0 (empty maps) on purpose: only the database warnings count."""

NODE = "test_pair.py::test_pair"

PLANNER = """
import pytest
from planners import below, pair_planner
"""

TEST = """
@pytest.mark.drt(budget=1000, iterations=500{settings})
def test_pair(drt_scenarios):
    drt_scenarios.check(pair_planner)
"""


def write(pytester, settings="", body=TEST):
    share_planners(pytester)
    pytester.makepyfile(test_pair=PLANNER + body.format(settings=settings))


def database(pytester):
    return FailureDatabase(pytester.path / ".pytest_cache" / "d" / "pytest-drt")


def padded_file(size):
    """A valid database file, holding no failures, padded with spaces to ``size`` bytes."""
    text = json.dumps({"format": "pytest-drt failures", "version": 2, "nodeid": NODE, "failures": []})
    return text.ljust(size).encode("utf-8")


@pytest.mark.parametrize(
    "content, reason",
    [
        (b'{"format": "pytest-drt failures", "nodeid": "caf\xe9"}', "not UTF-8"),
        (padded_file(100).decode().encode("utf-16"), "not UTF-8"),
        (b"[" * 10**7, f"is 10000000 bytes, larger than the {MAX_BYTES} read"),
        (b"[" * (MAX_BYTES // 2), "not usable JSON (nested too deeply)"),
        (padded_file(MAX_BYTES + 1), f"is {MAX_BYTES + 1} bytes, larger than the {MAX_BYTES} read"),
    ],
    ids=["non-utf8", "utf-16-bom", "nested-10e7", "nested-within-bound", "larger-than-bound"],
)
def test_a_bad_file_warns_naming_it_and_is_replaced(pytester, content, reason):
    write(pytester, settings=", initial=0.0")  # no obstacles: the search passes
    path = database(pytester).path(NODE)
    path.parent.mkdir(parents=True)
    path.write_bytes(content)
    result = pytester.runpytest("-W", "always", *EMPTY_MAPS_ARE_MEANT)
    result.assert_outcomes(passed=1, warnings=1)
    text = result.stdout.str()
    assert "DrtDatabaseWarning: pytest-drt failure database: ignored: " in text
    assert str(path) in text and reason in text
    assert not path.exists()  # the test passed: nothing to save, the bad file is gone


def directory(path):
    path.mkdir()
    (path / "kept").write_text("x")


def fifo(path):
    os.mkfifo(path)


def link_to_dev_zero(path):
    if not os.path.exists("/dev/zero"):
        pytest.skip("no /dev/zero")
    path.symlink_to("/dev/zero")


@pytest.mark.parametrize(
    "make, what",
    [(directory, "a directory"), (fifo, "a FIFO (named pipe)"), (link_to_dev_zero, "a character device")],
    ids=["directory", "fifo", "link-to-dev-zero"],
)
def test_something_not_a_regular_file_warns_naming_it_and_is_left_alone(pytester, make, what):
    write(pytester, settings=", initial=0.0")
    path = database(pytester).path(NODE)
    path.parent.mkdir(parents=True)
    make(path)
    result = pytester.runpytest_subprocess("-W", "always", *EMPTY_MAPS_ARE_MEANT, timeout=60)
    result.assert_outcomes(passed=1, warnings=2)
    text = result.stdout.str()
    assert f"DrtDatabaseWarning: pytest-drt failure database: ignored: {path}: is {what}, not a regular file" in text
    assert f"could not save failures of {NODE} in {path}: {path} is {what}, not a regular file" in text
    assert os.path.lexists(path) and not path.is_file()
    if make is directory:
        assert (path / "kept").read_text() == "x"


def test_a_failure_found_beside_a_directory_is_reported_and_not_saved(pytester):
    write(pytester)  # the search finds the pair
    path = database(pytester).path(NODE)
    path.parent.mkdir(parents=True)
    directory(path)
    result = pytester.runpytest("-W", "always", *EMPTY_MAPS_ARE_MEANT)
    result.assert_outcomes(failed=1, warnings=2)
    text = result.stdout.str()
    assert "verdict: no_path" in text
    assert f"could not save failures of {NODE} in {path}: {path} is a directory, not a regular file" in text
    assert (path / "kept").read_text() == "x"


RECORDING_TEST = """
@pytest.mark.drt(budget=1000, iterations=3, initial=0.0, max_saved=5)
def test_pair(drt_scenarios):
    result = drt_scenarios.check(pair_planner)
    print("replayed seeds:", [record.seed for record in result.replays])
"""


def test_only_the_newest_max_saved_failures_are_replayed_and_kept(pytester):
    write(pytester, body=RECORDING_TEST)
    db = database(pytester)
    db.directory.mkdir(parents=True)
    entries = [{"obstacles": [[1, 1]], "seed": seed, "kind": "no_path", "grid": [9, 9]} for seed in range(30)]
    data = {"format": "pytest-drt failures", "version": 2, "nodeid": NODE, "failures": entries}
    db.path(NODE).write_text(json.dumps(data))
    result = pytester.runpytest("-s")
    result.assert_outcomes(passed=1)
    assert "replayed seeds: [29, 28, 27, 26, 25]" in result.stdout.str()
    # the five replayed passed and were dropped; of the 25 not replayed the newest 5 are kept
    assert [entry.seed for entry in db.load(NODE)] == [20, 21, 22, 23, 24]
    result = pytester.runpytest("-s")
    assert "replayed seeds: [24, 23, 22, 21, 20]" in result.stdout.str()
    assert not db.path(NODE).exists()
