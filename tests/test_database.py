import contextlib
import json
import os
import socket
import threading
from dataclasses import replace

import pytest
from helpers import share_planners
from planners import below, pair_planner

from pytest_drt import Example, falsify
from pytest_drt.database import (
    MAX_BYTES,
    DatabaseProblem,
    DirectoryFailureStore,
    FailureDatabase,
    FailureStore,
    InMemoryFailureStore,
    ReadOnlyFailureStore,
    SavedFailure,
    newest,
    replayed,
    saved_from,
    updated,
)
from pytest_drt.plugin.saved import DrtDatabaseWarning, SavedFailures
from pytest_drt.settings import make_settings

NODE = "tests/test_nav.py::test_voyage"
PAIR = SavedFailure(((4, 4), (4, 5)), 123, "no_path", (9, 9), one_minimal=True)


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
                "length": None,  # no_path: no length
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
        (saved_file([{"obstacles": [], "seed": 1, "kind": "budget", "grid": [9, 9], "length": "130"}]), "malformed"),
        (saved_file([{"obstacles": [], "seed": 1, "kind": "budget", "grid": [9, 9], "length": -1.0}]), "malformed"),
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
    saved = [other, PAIR]  # oldest first: PAIR is the newest, replayed first
    assert replayed(saved, 20) == [PAIR, other]
    passing = falsify(below, budget=1000, iterations=3, examples=[e.example() for e in replayed(saved, 20)])
    assert updated(saved, passing) == []
    failing = falsify(pair_planner, budget=1000, iterations=3, examples=[e.example() for e in replayed(saved, 20)])
    assert [r.origin for r in failing.replays] == ["database"]  # stopped at the first failure
    assert updated(saved, failing) == [other, PAIR]


def test_updated_keeps_the_entries_max_saved_left_out_of_the_replays():
    first, second = SavedFailure(((1, 1),), 7, "budget", (9, 9)), SavedFailure(((2, 2),), 8, "budget", (9, 9))
    saved = [PAIR, first, second]  # PAIR, the oldest, is not replayed with max_saved=2
    assert replayed(saved, 2) == [second, first] and replayed(saved, 0) == []
    examples = [e.example() for e in replayed(saved, 2)]
    result = falsify(pair_planner, budget=1000, iterations=3, initial=0.0, max_saved=2, examples=examples)
    assert [r.seed for r in result.replays] == [8, 7] and result.passed
    assert updated(saved, result) == [PAIR]  # the two replayed passed: dropped; PAIR stays


def test_updated_replaces_a_failing_entry_in_its_place():
    bigger = SavedFailure(((0, 0), (4, 4), (4, 5)), 123, "no_path", (9, 9))
    older, newer = SavedFailure(((1, 1),), 7, "budget", (9, 9)), SavedFailure(((2, 2),), 8, "budget", (9, 9))
    saved = [older, bigger, newer]
    result = falsify(pair_planner, budget=1000, examples=[e.example() for e in replayed(saved, 20)])
    assert [r.seed for r in result.replays] == [8, 123]  # newer passed, bigger failed, older not reached
    assert updated(saved, result) == [older, PAIR]


def test_updated_keeps_saved_failures_when_a_drt_example_fails_first():
    example = Example(((4, 4), (4, 5)), 5, "drt_example")
    result = falsify(pair_planner, budget=1000, examples=[example, PAIR.example()])
    assert result.failure.origin == "drt_example"
    assert updated([PAIR], result) == [PAIR]


def test_updated_replaces_a_saved_failure_by_its_new_minimal():
    bigger = SavedFailure(((0, 0), (4, 4), (4, 5)), 123, "no_path", (9, 9))
    result = falsify(pair_planner, budget=1000, examples=[bigger.example()])
    assert updated([bigger], result) == [PAIR]


def valid_file(size=None):
    """A valid database file of PAIR, padded with spaces to ``size`` bytes."""
    text = json.dumps({"format": "pytest-drt failures", "version": 2, "nodeid": NODE, "failures": [PAIR.to_dict()]})
    return (text if size is None else text.ljust(size)).encode("utf-8")


@contextlib.contextmanager
def unblocked(fifo):
    """While the block runs, a thread opens ``fifo`` for writing after 10 s if the block has not
    finished: a reader stuck in a blocking open gets EOF instead of hanging the test suite."""
    done = threading.Event()

    def writer():
        if not done.wait(10):
            with contextlib.suppress(OSError):
                os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))  # ENXIO unless a reader waits

    thread = threading.Thread(target=writer, daemon=True)
    thread.start()
    try:
        yield
    finally:
        done.set()
        thread.join()


@pytest.mark.parametrize(
    "content, reason",
    [
        (b'{"format": "pytest-drt failures", "nodeid": "caf\xe9"}', "not UTF-8 (invalid continuation byte at byte 48)"),
        (b"\xff\xff\xff", "not UTF-8 (invalid start byte at byte 0)"),
        (valid_file().decode().encode("utf-16"), "not UTF-8"),
        (b"[" * 10**5, "not usable JSON (nested too deeply)"),
        (b"[" * 10**7, f"is 10000000 bytes, larger than the {MAX_BYTES} read"),
        (valid_file(MAX_BYTES + 1), f"is {MAX_BYTES + 1} bytes, larger than the {MAX_BYTES} read"),
        (b"\xef\xbb\xbf" + valid_file(), "not JSON (Unexpected UTF-8 BOM"),
        (json.dumps({"format": "pytest-drt failures", "version": 2, "nodeid": "x" * 10**5}).encode(), "'xxxxx"),
    ],
    ids=["latin-1", "invalid", "utf-16", "nested", "nested-huge", "too-large", "utf-8-bom", "long-nodeid"],
)
def test_load_refuses_bytes_that_are_not_a_small_utf8_json_file(tmp_path, content, reason):
    db = FailureDatabase(tmp_path)
    db.path(NODE).write_bytes(content)
    with pytest.raises(DatabaseProblem) as caught:
        db.load(NODE)
    message = str(caught.value)
    assert message.startswith(f"{db.path(NODE)}: ") and reason in message
    assert len(message) < 500  # a message quotes the file's content cut short


def test_load_reads_a_file_of_max_bytes(tmp_path):
    db = FailureDatabase(tmp_path)
    db.path(NODE).write_bytes(valid_file(MAX_BYTES))
    assert db.load(NODE) == [PAIR]


def test_a_deeply_nested_entry_is_malformed_not_an_error(tmp_path):
    db = FailureDatabase(tmp_path)
    deep = "[" * 900 + "]" * 900  # json reads it; its repr in the message is cut short
    db.path(NODE).write_text(
        f'{{"format": "pytest-drt failures", "version": 2, "nodeid": "{NODE}", "failures": [{deep}]}}'
    )
    with pytest.raises(DatabaseProblem, match="a failure entry is malformed: "):
        db.load(NODE)


def test_load_refuses_a_directory(tmp_path):
    db = FailureDatabase(tmp_path)
    db.path(NODE).mkdir()
    with pytest.raises(DatabaseProblem, match="is a directory, not a regular file") as caught:
        db.load(NODE)
    assert str(db.path(NODE)) in str(caught.value)


def test_load_refuses_a_fifo_without_blocking(tmp_path):
    db = FailureDatabase(tmp_path)
    os.mkfifo(db.path(NODE))
    with (
        unblocked(db.path(NODE)),
        pytest.raises(DatabaseProblem, match=r"is a FIFO \(named pipe\), not a regular file") as caught,
    ):
        db.load(NODE)
    assert str(db.path(NODE)) in str(caught.value)


def test_load_refuses_a_link_to_a_character_device(tmp_path):
    # /dev/null, not /dev/zero: read without a bound, /dev/zero never ends (test_database_zoo runs
    # that one in a subprocess with a timeout)
    db = FailureDatabase(tmp_path)
    db.path(NODE).symlink_to(os.devnull)
    with pytest.raises(DatabaseProblem, match="is a character device, not a regular file") as caught:
        db.load(NODE)
    assert str(db.path(NODE)) in str(caught.value)


def test_load_refuses_a_socket(tmp_path, monkeypatch):
    db = FailureDatabase(tmp_path)
    monkeypatch.chdir(tmp_path)  # a short relative name: socket paths are limited to about 100 bytes
    with socket.socket(socket.AF_UNIX) as listener:
        listener.bind(db.path(NODE).name)
        with pytest.raises(DatabaseProblem, match="is a socket, not a regular file"):
            db.load(NODE)


def test_load_follows_a_link_to_a_regular_file(tmp_path):
    db = FailureDatabase(tmp_path)
    (tmp_path / "elsewhere.json").write_bytes(valid_file())
    db.path(NODE).symlink_to(tmp_path / "elsewhere.json")
    assert db.load(NODE) == [PAIR]


def test_save_leaves_a_directory_in_place_of_the_file_alone(tmp_path):
    db = FailureDatabase(tmp_path)
    db.path(NODE).mkdir()
    (db.path(NODE) / "kept").write_text("x")
    for failures in ([PAIR], []):
        with pytest.raises(OSError, match="is a directory, not a regular file") as caught:
            db.save(NODE, failures)
        assert str(db.path(NODE)) in str(caught.value)
    assert (db.path(NODE) / "kept").read_text() == "x"
    assert sorted(p.name for p in tmp_path.iterdir()) == [db.path(NODE).name]  # no temporary file left


def test_save_leaves_a_fifo_or_a_link_to_a_device_alone(tmp_path):
    db = FailureDatabase(tmp_path)
    fifo, link = db.path(NODE), db.path("other.py::test")
    os.mkfifo(fifo)
    link.symlink_to(os.devnull)
    for nodeid, what in ((NODE, r"a FIFO \(named pipe\)"), ("other.py::test", "a character device")):
        for failures in ([PAIR], []):
            with pytest.raises(OSError, match=f"is {what}, not a regular file"):
                db.save(nodeid, failures)
    assert fifo.is_fifo() and link.is_symlink() and os.readlink(link) == os.devnull


def saved_failures(tmp_path, count, **settings):
    """A SavedFailures over a file of ``count`` entries (oldest first), seeds 0 to ``count`` - 1."""
    db = FailureDatabase(tmp_path)
    db.save(NODE, [SavedFailure(PAIR.obstacles, seed, "no_path", (9, 9)) for seed in range(count)])
    return db, SavedFailures(db, NODE, make_settings(budget=1000, **settings))


def test_only_the_newest_max_saved_failures_are_replayed_newest_first(tmp_path):
    db, saved = saved_failures(tmp_path, 30, max_saved=5)
    assert [example.seed for example in saved.examples()] == [29, 28, 27, 26, 25]
    assert {example.origin for example in saved.examples()} == {"database"}
    assert len(db.load(NODE)) == 30  # loading alone does not rewrite the file
    assert [example.seed for example in saved_failures(tmp_path, 30)[1].examples()] == list(range(29, 9, -1))


def test_max_saved_0_replays_none_and_keeps_none(tmp_path):
    db, saved = saved_failures(tmp_path, 30, max_saved=0)
    assert saved.examples() == []
    result = falsify(pair_planner, budget=1000, iterations=500, seed=1, max_saved=0, examples=saved.examples())
    assert not result.passed and result.failure.origin == "search"
    saved.record(result)
    assert not db.path(NODE).exists()


def test_saving_keeps_the_newest_max_saved(tmp_path):
    db, saved = saved_failures(tmp_path, 30, max_saved=5)
    passing = falsify(below, budget=1000, iterations=3, max_saved=5, examples=saved.examples())
    assert [r.seed for r in passing.replays] == [29, 28, 27, 26, 25]
    saved.record(passing)  # the five replayed pass: dropped; of the other 25 the newest 5 are kept
    assert [entry.seed for entry in db.load(NODE)] == [20, 21, 22, 23, 24]
    assert [example.seed for example in saved.examples()] == [24, 23, 22, 21, 20]

    failing = falsify(pair_planner, budget=1000, iterations=3, max_saved=5, examples=saved.examples())
    assert [r.seed for r in failing.replays] == [24]  # the newest fails first
    saved.record(failing)
    assert [(entry.seed, entry.one_minimal) for entry in db.load(NODE)] == [
        (20, False),
        (21, False),
        (22, False),
        (23, False),
        (24, True),  # replaced by its reproduction, 1-minimal now
    ]


def test_a_new_failure_pushes_out_the_oldest(tmp_path):
    db, saved = saved_failures(tmp_path, 3, max_saved=3)
    result = falsify(pair_planner, budget=1000, iterations=500, seed=1, max_saved=3, examples=[])
    saved.record(result)  # nothing replayed: the three stay, the new one is added, the oldest goes
    assert [entry.seed for entry in db.load(NODE)] == [1, 2, result.failure.seed]


def test_saved_failures_warn_when_the_file_is_not_a_regular_file(tmp_path):
    db = FailureDatabase(tmp_path)
    db.path(NODE).mkdir()
    with pytest.warns(DrtDatabaseWarning, match="ignored: .* is a directory, not a regular file"):
        saved = SavedFailures(db, NODE, make_settings(budget=1000))
    assert saved.examples() == []
    with pytest.warns(DrtDatabaseWarning, match="could not save failures of .* is a directory, not a regular file"):
        saved.record(falsify(below, budget=1000, iterations=3))
    assert db.path(NODE).is_dir()


def test_the_in_memory_store_keeps_copies_by_node_id():
    store = InMemoryFailureStore()
    assert isinstance(store, FailureStore) and store.load(NODE) == []
    failures = [PAIR]
    store.save(NODE, failures)
    failures.append(PAIR)  # the store kept a copy
    loaded = store.load(NODE)
    loaded.clear()  # and hands out copies
    assert store.load(NODE) == [PAIR] and store.load("other.py::test") == []
    assert store.entries == {NODE: [PAIR]} and store.location(NODE) == "an in-memory store"
    store.save(NODE, [])
    assert store.entries == {}


def test_an_engine_user_replays_and_keeps_failures_in_any_store():
    store = InMemoryFailureStore()
    first = falsify(pair_planner, budget=1000, iterations=500, seed=1)
    store.save("pair", newest(updated(store.load("pair"), first), 20))
    assert [entry.obstacles for entry in store.load("pair")] == [((4, 4), (4, 5))]
    examples = [entry.example() for entry in replayed(store.load("pair"), 20)]
    again = falsify(pair_planner, budget=1000, iterations=500, seed=2, examples=examples)
    assert again.failure.origin == "database" and again.replays[0].seed == first.failure.seed
    fixed = falsify(below, budget=1000, iterations=3, examples=examples)
    store.save("pair", newest(updated(store.load("pair"), fixed), 20))
    assert store.entries == {}  # the saved failure passed: dropped


def test_saved_failures_live_in_an_in_memory_store():
    store = InMemoryFailureStore()
    store.save(NODE, [SavedFailure(((4, 4),), 3, "no_path", (5, 5)), PAIR])
    with pytest.warns(DrtDatabaseWarning, match="dropped a saved failure of .* in an in-memory store: saved for a"):
        saved = SavedFailures(store, NODE, make_settings(budget=1000))
    assert store.load(NODE) == [PAIR]  # the other grid's entry was dropped from the store
    saved.record(falsify(below, budget=1000, iterations=3, examples=saved.examples()))
    assert store.entries == {}


def test_a_saved_failure_that_fails_another_way_now_says_so():
    from pytest_drt import failure_message

    saved = SavedFailure(((4, 4),), 3, "error", (9, 9), one_minimal=True)  # saved when the planner raised
    result = falsify(lambda s: [s.start, s.goal], budget=1000, examples=[saved.example()], confirm=0)
    replay = result.replays[0]
    assert (replay.kind, replay.saved_kind, result.failure is replay) == ("collision", "error", True)
    message = failure_message(result)
    assert message.startswith(
        "A saved failure layout still breaks the planner (saved as error, it fails now as collision); the search"
    )
    assert result.to_dict()["failure"]["saved_kind"] == "error"
    same = falsify(lambda s: [s.start, s.goal], budget=1000, examples=[replace(saved, kind="collision").example()])
    assert "saved as" not in failure_message(same)  # the same kind: nothing to say


def test_the_read_only_wrapper_loads_and_never_writes(tmp_path):
    directory = DirectoryFailureStore(tmp_path)
    directory.save(NODE, [PAIR])
    before = directory.path(NODE).read_bytes()
    store = ReadOnlyFailureStore(directory)
    assert store.load(NODE) == [PAIR] and store.location(NODE) == str(directory.path(NODE))
    store.save(NODE, [])
    store.save(NODE, [PAIR, SavedFailure(((1, 1),), 7, "budget", (9, 9))])
    store.save("other.py::test", [PAIR])
    assert directory.path(NODE).read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == [directory.path(NODE).name]

    saved = SavedFailures(store, NODE, make_settings(budget=1000))
    assert [example.seed for example in saved.examples()] == [123]
    saved.record(falsify(below, budget=1000, iterations=3, examples=saved.examples()))
    assert saved.examples() == [] and directory.path(NODE).read_bytes() == before  # dropped for this run only
    with pytest.raises(TypeError, match="ReadOnlyFailureStore wraps a FailureStore, got"):
        ReadOnlyFailureStore(tmp_path)


def test_failure_database_is_the_directory_store():
    assert FailureDatabase is DirectoryFailureStore and issubclass(FailureDatabase, FailureStore)
    with pytest.raises(TypeError):
        FailureStore()


PLANNER = """
import pytest
from planners import below, pair_planner
"""

PAIR_TEST = """
@pytest.mark.drt(budget=1000, iterations=500, seed={seed})
def test_pair_{seed}(drt_scenarios):
    drt_scenarios.check(pair_planner)
"""
REPLAYED = "verdict: no_path at saved failure #1 (replayed before the search)"


def write_tests(pytester, *seeds):
    share_planners(pytester)
    pytester.makepyfile(test_pair=PLANNER + "".join(PAIR_TEST.format(seed=seed) for seed in seeds))


def saved_files(directory):
    """Every file under ``directory``, by name, with its bytes."""
    return {path.name: path.read_bytes() for path in directory.iterdir()}


def test_a_shared_directory_carries_failures_from_one_session_to_the_next(pytester, tmp_path_factory):
    shared = tmp_path_factory.mktemp("team") / "drt-failures"  # outside the project; created on the first save
    write_tests(pytester, 1)
    first = pytester.runpytest("-p", "no:cacheprovider", f"--drt-database={shared}")  # no cache needed
    first.assert_outcomes(failed=1)
    first.stdout.fnmatch_lines([f"drt: base seed 0 (--drt-seed=0), failure database {shared}"])
    store = DirectoryFailureStore(shared)
    [entry] = store.load("test_pair.py::test_pair_1")
    assert entry.obstacles == ((4, 4), (4, 5)) and list(shared.iterdir()) == [store.path("test_pair.py::test_pair_1")]

    second = pytester.runpytest(f"--drt-database={shared}")  # a new session: replays from the directory
    second.assert_outcomes(failed=1)
    text = second.stdout.str()
    assert "A saved failure layout still breaks the planner; the search did not run." in text and REPLAYED in text
    line = f"regression (paste above the test): @pytest.mark.drt_example(obstacles=[(4, 4), (4, 5)], seed={entry.seed})"
    assert line in text
    assert (
        f"rerun: pytest 'test_pair.py::test_pair_1' (the marker fixes the campaign seed) --drt-database={shared}"
        in text
    )
    assert not (pytester.path / ".pytest_cache" / "d" / "pytest-drt").exists()  # not in pytest's cache
    cache_only = pytester.runpytest()  # the default stays pytest's cache, where nothing was saved
    assert REPLAYED not in cache_only.stdout.str()
    assert (pytester.path / ".pytest_cache" / "d" / "pytest-drt").is_dir()


def test_database_paths_are_relative_to_the_invocation_directory_or_the_rootdir(pytester, monkeypatch):
    write_tests(pytester, 1)
    pytester.makeini(
        """
        [pytest]
        drt_database = ci/drt-failures
        """
    )
    monkeypatch.chdir(pytester.mkdir("elsewhere"))
    node = "test_pair.py::test_pair_1"
    from_ini = pytester.runpytest(str(pytester.path / "test_pair.py"))
    from_ini.assert_outcomes(failed=1)
    ini_dir = pytester.path / "ci" / "drt-failures"  # beside the ini file, not under "elsewhere"
    from_ini.stdout.fnmatch_lines([f"drt: base seed 0 (--drt-seed=0), failure database {ini_dir}"])
    assert [path.name for path in ini_dir.iterdir()] == [DirectoryFailureStore(ini_dir).path(node).name]
    rerun = "rerun: pytest '../test_pair.py::test_pair_1' (the marker fixes the campaign seed)"
    assert f"{rerun}\n" in from_ini.stdout.str()  # the ini names the folder for the rerun too
    from_command_line = pytester.runpytest(str(pytester.path / "test_pair.py"), "--drt-database=mine")
    from_command_line.assert_outcomes(failed=1)  # the command line wins over the ini
    assert REPLAYED not in from_command_line.stdout.str()
    assert DirectoryFailureStore(pytester.path / "elsewhere" / "mine").load(node) != []
    assert f"{rerun} --drt-database=mine\n" in from_command_line.stdout.str()  # as typed: no runner's path


@pytest.mark.parametrize("how", ["option", "ini"])
def test_a_read_only_database_replays_and_never_writes(pytester, monkeypatch, how):
    shared = pytester.path / "shared"
    write_tests(pytester, 1)
    pytester.runpytest("--drt-database=shared").assert_outcomes(failed=1)
    before = saved_files(shared)
    assert len(before) == 1
    if how == "ini":
        pytester.makeini("[pytest]\ndrt_database = shared\ndrt_database_readonly = true\n")
        args = ()
    else:
        args = ("--drt-database=shared", "--drt-database-readonly")
    write_tests(pytester, 1, 2)  # test_pair_2 is new: its failure is found by the search
    result = pytester.runpytest(*args)
    result.assert_outcomes(failed=2)
    text = result.stdout.str()
    assert f"failure database {shared} (read-only: failures are replayed, not saved)" in text
    assert REPLAYED in text and "verdict: no_path at iteration" in text  # test_pair_2's, reported
    assert saved_files(shared) == before  # no new file, the old one byte-identical
    rerun = "rerun: pytest 'test_pair.py::test_pair_2' (the marker fixes the campaign seed)"
    if how == "option":  # a rerun stays read-only (user trial 19); the ini's setting applies to it by itself
        assert f"{rerun} --drt-database=shared --drt-database-readonly\n" in text
    else:
        assert f"{rerun}\n" in text

    monkeypatch.setenv("FIXED", "1")  # the saved failure passes now: a writable database would drop it
    pytester.runpytest(*args).assert_outcomes(passed=2)
    assert saved_files(shared) == before


def test_a_read_only_database_in_pytest_s_cache_replays_and_never_writes(pytester, monkeypatch):
    write_tests(pytester, 1)
    pytester.runpytest().assert_outcomes(failed=1)
    cache = pytester.path / ".pytest_cache" / "d" / "pytest-drt"
    before = saved_files(cache)
    result = pytester.runpytest("--drt-database-readonly")
    result.assert_outcomes(failed=1)
    assert "failure database in pytest's cache (read-only: failures are replayed, not saved)" in result.stdout.str()
    assert REPLAYED in result.stdout.str()
    monkeypatch.setenv("FIXED", "1")  # passes now: a writable database would remove the file
    pytester.runpytest("--drt-database-readonly").assert_outcomes(passed=1)
    assert saved_files(cache) == before


def test_xdist_workers_write_their_own_tests_files_in_the_database_directory(pytester):
    pytest.importorskip("xdist")
    write_tests(pytester, 0, 1, 2, 3)
    result = pytester.runpytest_subprocess("-n", "2", "-p", "no:cacheprovider", "--drt-database=shared")
    result.assert_outcomes(failed=4)
    store = DirectoryFailureStore(pytester.path / "shared")
    nodes = [f"test_pair.py::test_pair_{k}" for k in range(4)]
    assert all([entry.obstacles for entry in store.load(node)] == [((4, 4), (4, 5))] for node in nodes)
    assert sorted(saved_files(store.directory)) == sorted(store.path(node).name for node in nodes)


@pytest.mark.parametrize(
    "args, expected",
    [
        (
            ("--drt-no-db", "--drt-database=shared"),
            "--drt-no-db cannot be used with --drt-database: --drt-no-db neither replays nor saves failures",
        ),
        (("--drt-database-readonly", "--drt-no-db"), "--drt-no-db cannot be used with --drt-database-readonly: "),
        (
            ("--drt-no-db", "--drt-database=x", "--drt-database-readonly"),
            "--drt-no-db cannot be used with --drt-database and --drt-database-readonly: ",
        ),
        (("--drt-database=afile",), "--drt-database=afile: {path}/afile is a regular file, not a directory: give a"),
        (("--drt-database=afile/db",), "--drt-database=afile/db: {path}/afile/db cannot be used (Not a directory)"),
        (("--drt-database=null",), "--drt-database=null: {path}/null is a character device, not a directory"),
    ],
    ids=["no-db-and-database", "no-db-and-readonly", "no-db-and-both", "a-file", "below-a-file", "a-device"],
)
def test_database_options_that_cannot_work_are_usage_errors(pytester, args, expected):
    write_tests(pytester, 1)
    (pytester.path / "afile").write_text("x")
    (pytester.path / "null").symlink_to(os.devnull)
    result = pytester.runpytest(*args)
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    assert expected.format(path=pytester.path) in result.stderr.str()
    assert (pytester.path / "afile").read_text() == "x" and not (pytester.path / "x").exists()


@pytest.mark.parametrize(
    "ini, expected",
    [
        ("drt_database = afile", "ini option drt_database = 'afile' is not allowed: {path}/afile is a regular file"),
        ("drt_database_readonly = maybe", "ini option drt_database_readonly = 'maybe' is not allowed: it must be true"),
    ],
)
def test_bad_database_ini_options_are_usage_errors(pytester, ini, expected):
    write_tests(pytester, 1)
    (pytester.path / "afile").write_text("x")
    pytester.makeini(f"[pytest]\n{ini}\n")
    result = pytester.runpytest()
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    assert expected.format(path=pytester.path) in result.stderr.str()


def test_no_db_wins_over_the_ini_database_settings(pytester):
    write_tests(pytester, 1)
    pytester.makeini("[pytest]\ndrt_database = shared\ndrt_database_readonly = true\n")
    result = pytester.runpytest("--drt-no-db")
    result.assert_outcomes(failed=1)
    assert "failure database" not in result.stdout.str() and not (pytester.path / "shared").exists()


def test_a_saved_failure_replayed_on_another_path_warns_that_the_seed_does_not_fix_the_planner():
    import random

    from pytest_drt import Example, failure_message, falsify

    unseeded = random.Random(0)

    def drifting(scenario):  # over the budget past (4, 4), on a path that moves every call
        if scenario.matrix[4, 4]:
            return [(0.0, 50.0), (0.0, 0.0), (100.0, 0.0), (100.0, 99.0 - unseeded.random()), (100.0, 50.0)]
        return [(0.0, 50.0), (0.0, 0.0), (100.0, 0.0), (100.0, 50.0)]

    first = falsify(drifting, budget=250, seed=1)
    saved = saved_from(first.reproduction, first.settings)
    assert saved.length == first.reproduction.layout.length and saved.one_minimal
    again = falsify(drifting, budget=250, seed=1, examples=[saved.example()])
    confirmation = again.reproduction.confirmation
    assert again.minimal.inherited and confirmation.own == "budget" and confirmation.own_path_moved
    assert "the layout gave budget again, on another path" in failure_message(again)
    steady = Example(saved.obstacles, saved.seed, "database", saved.example().minimal_for, "budget", None)
    assert not falsify(drifting, budget=250, seed=1, examples=[steady]).reproduction.confirmation.own_path_moved
