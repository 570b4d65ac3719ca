"""Every way of stopping a session keeps what was found: SIGTERM, Ctrl-C twice, pytest-xdist,
pytest-timeout, crashes under pytest, and many tests on many workers."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pytest

from pytest_drt.database import FailureDatabase

pytestmark = pytest.mark.usefixtures("shared_planners")  # the test files below import tests/planners.py

SLOW = """
import os
import time
from pathlib import Path

import pytest
from planners import below

CALLS = {}


def slow_pair(scenario):
    # 0.2 s a call; no path when (4, 4) and (4, 5) hold obstacles. It leaves files for the tests to
    # wait on: "judged-TEST" when TEST's second call begins (its first scenario is judged), "found"
    # when it first finds no path, and "after" on every call after that (shrinking, confirming).
    test = os.environ.get("PYTEST_CURRENT_TEST", "").split("::")[-1].split(" ")[0]
    CALLS[test] = CALLS.get(test, 0) + 1
    if CALLS[test] == 2:
        Path(f"judged-{test}").touch()
    if Path("found").exists():
        Path("after").touch()
    time.sleep(0.2)
    if scenario.matrix[4, 4] and scenario.matrix[4, 5]:
        Path("found").touch()
        return None
    return below(scenario)
"""


def start(pytester, *args, body="", name="test_slow"):
    """Run pytest on a slow campaign in its own process group, as a terminal or CI would: with
    Ctrl-C at its default, even when this suite runs where it is ignored (a shell starts a
    background job so, and a child inherits an ignored signal)."""
    pytester.makepyfile(**{name: SLOW + textwrap.dedent(body)})
    command = [sys.executable, "-m", "pytest", *args]
    return subprocess.Popen(
        command,
        cwd=pytester.path,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
        preexec_fn=ctrl_c_at_its_default,
    )


def ctrl_c_at_its_default():
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def wait_for(path: Path, seconds: float = 60) -> None:
    deadline = time.monotonic() + seconds
    while not path.exists():
        assert time.monotonic() < deadline, f"{path} never appeared"
        time.sleep(0.05)


ONE_TEST = """
@pytest.mark.drt(budget=1000, iterations=500, seed=4)
def test_pair(drt_scenarios):
    drt_scenarios.check(slow_pair)
"""


def test_sigterm_keeps_the_report_the_database_and_the_summary(pytester):
    process = start(pytester, "--drt-report-json=report.json", "-p", "no:randomly", body=ONE_TEST)
    wait_for(pytester.path / "after")  # shrinking (or confirming)
    process.send_signal(signal.SIGTERM)
    output, _ = process.communicate(timeout=60)
    assert process.returncode == pytest.ExitCode.INTERRUPTED, output
    assert "drt summary" in output and "CampaignInterrupted: the drt campaign was stopped after" in output
    document = json.loads((pytester.path / "report.json").read_text())
    assert document["interrupted"]
    (test,) = document["tests"]
    assert test["outcome"] == "interrupted" and test["campaigns"][0]["failure"]["kind"] == "no_path"
    saved = FailureDatabase(pytester.path / ".pytest_cache" / "d" / "pytest-drt").load("test_slow.py::test_pair")
    assert saved and {(4, 4), (4, 5)} <= set(saved[0].obstacles)


SPINNING = """
def spinning(scenario):
    # two quick scenarios, then a pure-Python loop that never returns on its own (no sleep, no I/O)
    calls = len(os.listdir("calls")) if os.path.isdir("calls") else 0
    os.makedirs("calls", exist_ok=True)
    Path("calls", str(calls)).touch()
    if calls < 2:
        return [scenario.start, (scenario.start[0], 0.0), (scenario.goal[0], 0.0), scenario.goal]
    Path("spinning").touch()
    count = 0
    while True:
        count += 1

@pytest.mark.drt(budget=1000, iterations=50, seed=4)
def test_spinning(drt_scenarios):
    drt_scenarios.check(spinning)
"""


@pytest.mark.parametrize("where", [(), ("--drt-isolate",)], ids=["in process", "in a worker"])
def test_sigterm_stops_a_planner_busy_in_a_python_loop_and_keeps_the_report(pytester, where):
    """SIGTERM interrupts the call itself (in process: the loop raises; in a worker: it is killed);
    the two judged scenarios reach the report, and the session ends well within CI's grace."""
    process = start(pytester, "--drt-report-json=report.json", "-p", "no:randomly", *where, body=SPINNING)
    wait_for(pytester.path / "spinning")
    process.send_signal(signal.SIGTERM)
    output, _ = process.communicate(timeout=60)  # a hang guard, not a measurement (benchmarks time it)
    assert process.returncode == pytest.ExitCode.INTERRUPTED, output
    (test,) = json.loads((pytester.path / "report.json").read_text())["tests"]
    assert test["outcome"] == "interrupted" and test["campaigns"][0]["scenarios"] == 2
    assert not workers_in(pytester.path)


STUCK_AFTER_THE_FAILURE = """
def stuck_after_the_failure(scenario):
    # slow_pair until it found no path; the next call (shrinking) waits for Ctrl-C and says it came
    if not Path("found").exists():
        return slow_pair(scenario)
    try:
        Path("stuck").touch()
        time.sleep(600)
    except KeyboardInterrupt:
        Path("interrupted").touch()
        raise

@pytest.mark.drt(budget=1000, iterations=500, seed=4)
def test_pair(drt_scenarios):
    drt_scenarios.check(stuck_after_the_failure)
"""


def test_a_second_ctrl_c_while_the_first_is_handled_leaves_a_truthful_report(pytester):
    process = start(pytester, "--drt-report-json=report.json", body=STUCK_AFTER_THE_FAILURE)
    wait_for(pytester.path / "stuck")
    os.killpg(process.pid, signal.SIGINT)
    wait_for(pytester.path / "interrupted")  # the first is being handled
    os.killpg(process.pid, signal.SIGINT)
    output, _ = process.communicate(timeout=60)
    document = json.loads((pytester.path / "report.json").read_text())
    assert document["interrupted"] and [test["nodeid"] for test in document["tests"]] == ["test_slow.py::test_pair"]
    assert document["tests"][0]["campaigns"][0]["scenarios"] > 0


def test_a_test_stopped_before_judging_anything_is_not_ok(pytester, monkeypatch):
    monkeypatch.setenv("COLUMNS", "200")  # the summary as one table, whether or not CI is set
    body = """
    def stuck(scenario):
        Path("found").touch()
        time.sleep(600)

    @pytest.mark.drt(budget=1000)
    def test_stuck(drt_scenarios):
        drt_scenarios.check(stuck)
    """
    process = start(pytester, "--drt-report-json=report.json", body=body)
    wait_for(pytester.path / "found")
    os.killpg(process.pid, signal.SIGINT)
    output, _ = process.communicate(timeout=60)
    row = next(line for line in output.splitlines() if line.startswith("test_slow.py::test_stuck"))
    assert "- (interrupted)" in row and " ok" not in row


def test_under_xdist_ctrl_c_keeps_the_stopped_tests_campaigns(pytester):
    pytest.importorskip("xdist")
    body = """
    @pytest.mark.drt(budget=1000, iterations=500, seed=4, explore=True)
    def test_one(drt_scenarios):
        drt_scenarios.check(slow_pair)

    @pytest.mark.drt(budget=1000, iterations=500, seed=5, explore=True)
    def test_two(drt_scenarios):
        drt_scenarios.check(slow_pair)
    """
    process = start(pytester, "-n", "2", "--drt-report-json=report.json", body=body)
    wait_for(pytester.path / "judged-test_one")  # each test has judged a scenario
    wait_for(pytester.path / "judged-test_two")
    os.killpg(process.pid, signal.SIGINT)
    output, _ = process.communicate(timeout=60)
    document = json.loads((pytester.path / "report.json").read_text())
    assert document["interrupted"], output
    stopped = {test["nodeid"]: test for test in document["tests"]}
    assert set(stopped) == {"test_slow.py::test_one", "test_slow.py::test_two"}, output
    assert all(test["outcome"] == "interrupted" and test["campaigns"][0]["scenarios"] > 0 for test in stopped.values())


def test_under_xdist_sigterm_to_the_controller_says_what_it_does(pytester):
    pytest.importorskip("xdist")
    process = start(pytester, "-n", "2", "--drt-report-json=report.json", body=ONE_TEST)
    wait_for(pytester.path / "after")
    process.send_signal(signal.SIGTERM)  # the controller only, as a CI runner may: no campaign runs there
    output, _ = process.communicate(timeout=60)
    assert process.returncode == pytest.ExitCode.INTERRUPTED, output
    assert (
        "KeyboardInterrupt: SIGTERM: pytest-drt stops the session as Ctrl-C does; the tests' findings are kept"
        in output
    )
    assert json.loads((pytester.path / "report.json").read_text())["interrupted"]


def test_pytest_timeout_signal_method_keeps_what_was_found(pytester):
    pytest.importorskip("pytest_timeout")
    body = """
    @pytest.mark.timeout(3, method="signal")
    @pytest.mark.drt(budget=1000, iterations=500, seed=4)
    def test_pair(drt_scenarios):
        drt_scenarios.check(slow_pair)
    """
    pytester.makepyfile(test_slow=SLOW + textwrap.dedent(body))
    result = pytester.runpytest_subprocess("--drt-report-json=report.json", timeout=120)
    result.assert_outcomes(failed=1)
    assert "Timeout" in result.stdout.str()
    (test,) = json.loads((pytester.path / "report.json").read_text())["tests"]
    campaign = test["campaigns"][0]
    assert campaign["interrupted"] and campaign["failure"]["kind"] == "no_path"
    saved = FailureDatabase(pytester.path / ".pytest_cache" / "d" / "pytest-drt").load("test_slow.py::test_pair")
    assert saved


def test_pytest_timeout_thread_method_kills_the_process_and_keeps_only_finished_tests_failures(pytester):
    """As docs/guarantees.md says: the thread method ends the process with os._exit, so no report is
    written; the failure database holds what the campaigns that had finished saved."""
    pytest.importorskip("pytest_timeout")
    body = """
    @pytest.mark.drt(budget=1000, iterations=500, seed=4)
    def test_a_finishes(drt_scenarios):
        drt_scenarios.check(lambda scenario: None)

    @pytest.mark.timeout(2, method="thread")
    @pytest.mark.drt(budget=1000, iterations=500, seed=4)
    def test_b_hangs(drt_scenarios):
        drt_scenarios.check(slow_pair)
    """
    pytester.makepyfile(test_slow=SLOW + textwrap.dedent(body))
    result = pytester.runpytest_subprocess("--drt-report-json=report.json", timeout=120)
    assert result.ret != 0 and not (pytester.path / "report.json").exists()
    database = FailureDatabase(pytester.path / ".pytest_cache" / "d" / "pytest-drt")
    assert database.load("test_slow.py::test_a_finishes") and not database.load("test_slow.py::test_b_hangs")


CRASHING = """
import pytest
from faulty_planners import exits_0


@pytest.mark.drt(budget=250, iterations=30, confirm=2)
def test_exits(drt_scenarios):
    drt_scenarios.check(exits_0)
"""


def test_os_exit_0_under_isolation_fails_the_test_and_keeps_junit_and_report(pytester):
    pytester.makepyfile(test_crash=CRASHING)
    result = pytester.runpytest_subprocess("--drt-isolate", "--junitxml=junit.xml", "--drt-report-json=r.json")
    assert result.ret == pytest.ExitCode.TESTS_FAILED
    result.assert_outcomes(failed=1)
    assert "verdict: crash at iteration" in result.stdout.str() and "exited with code 0" in result.stdout.str()
    assert "rerun: pytest 'test_crash.py::test_exits' --drt-seed=0 --drt-isolate" in result.stdout.str()
    case = next(ElementTree.parse(pytester.path / "junit.xml").iter("testcase"))
    assert case.find("failure") is not None
    assert json.loads((pytester.path / "r.json").read_text())["tests"][0]["campaigns"][0]["failure"]["kind"] == "crash"


def test_os_exit_0_without_isolation_ends_the_session_as_the_guarantees_say(pytester):
    pytester.makepyfile(test_crash=CRASHING)
    result = pytester.runpytest_subprocess("--junitxml=junit.xml")
    assert result.ret == 0 and not (pytester.path / "junit.xml").exists()  # what isolate is for


def test_a_lambda_under_isolation_is_a_usage_error_not_a_pickling_traceback(pytester):
    pytester.makepyfile(
        test_lambda="""
        import pytest

        @pytest.mark.drt(budget=250, isolate=True)
        def test_lambda(drt_scenarios):
            drt_scenarios.check(lambda scenario: None)
        """
    )
    result = pytester.runpytest()
    result.assert_outcomes(failed=1)
    text = result.stdout.str()
    assert (
        "usage error: isolate=True runs the planner in a worker process (so do workers= and executors), which" in text
    )
    assert "Traceback (most recent call last)" not in text and "pickle" in text.lower()
    failures = text[: text.index("short test summary info")]  # on CI (CI=true) pytest prints the summary line whole
    assert "During handling of the above exception" not in text and failures.count("runs the planner in a worker") == 1


def test_the_timeout_option_and_marker(pytester):
    pytester.makepyfile(
        test_hang="""
        import pytest
        from faulty_planners import sleeps_forever

        @pytest.mark.drt(budget=250, iterations=20, confirm=1)
        def test_hang(drt_scenarios):
            drt_scenarios.check(sleeps_forever)
        """
    )
    result = pytester.runpytest_subprocess("--drt-timeout=0.3", timeout=120)
    result.assert_outcomes(failed=1)
    assert "verdict: timeout at iteration" in result.stdout.str()
    assert "--drt-timeout=0.3" in result.stdout.str()  # in the rerun line


def test_fifty_drt_tests_under_xdist_lose_nothing_and_duplicate_nothing(pytester):
    pytest.importorskip("xdist")
    tests = "\n".join(
        textwrap.dedent(
            f"""
            @pytest.mark.drt(budget={130 if k % 5 == 0 else 250}, iterations=10, confirm=2)
            def test_{k:02d}(drt_scenarios):
                drt_scenarios.check(straight if {k} % 5 == 0 else below)
            """
        )
        for k in range(50)
    )
    pytester.makepyfile(
        test_many="""
import pytest
from planners import below, straight
"""
        + tests
    )
    result = pytester.runpytest_subprocess("-n", "2", "--drt-report-json=r.json", "--junitxml=j.xml", timeout=300)
    result.assert_outcomes(passed=40, failed=10)
    nodeids = [test["nodeid"] for test in json.loads((pytester.path / "r.json").read_text())["tests"]]
    assert nodeids == sorted(f"test_many.py::test_{k:02d}" for k in range(50))
    rows = [line for line in result.stdout.lines if line.startswith("test_many.py::test_")]
    assert len(rows) == 50 and len(set(rows)) == 50
    outcomes = {
        case.get("name"): "failed" if case.find("failure") is not None else "passed"
        for case in ElementTree.parse(pytester.path / "j.xml").iter("testcase")
    }
    report = {
        t["nodeid"].split("::")[1]: t["outcome"] for t in json.loads((pytester.path / "r.json").read_text())["tests"]
    }
    assert outcomes == report


def slow_tests(iterations, *names):
    """A test module whose drt tests plan 50 ms a scenario, ``iterations`` scenarios each."""
    head = "import time\n\nimport pytest\nfrom planners import below\n\n\ndef slow(scenario):\n"
    head += "    time.sleep(0.05)\n    return below(scenario)\n"
    marker = f"\n\n@pytest.mark.drt(budget=250, iterations={iterations})\ndef {{}}(drt_scenarios):\n"
    return head + "".join(marker.format(name) + "    drt_scenarios.check(slow)\n" for name in names)


def test_progress_shows_for_a_long_campaign_and_not_under_q(pytester):
    pytester.makepyfile(test_long=slow_tests(60, "test_long"))
    shown = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    shown.assert_outcomes(passed=1)
    lines = [line for line in shown.stdout.lines if line.startswith("drt test_long.py::test_long: scenario ")]
    assert lines and "0 failing" in lines[0] and "longest 200.0" in lines[0]
    assert len(lines) <= 2  # not a tty: a line at most every 10 seconds
    # in a log the progress is a line of its own: pytest's result letter lands on its own "file.py " line
    assert any(line.startswith("test_long.py .") for line in shown.stdout.lines)
    assert "." not in [line.strip() for line in shown.stdout.lines]
    quiet = pytester.runpytest_subprocess("-q", "-p", "no:cacheprovider")
    assert not any("drt test_long.py::test_long: scenario" in line for line in quiet.stdout.lines)


def test_a_log_gets_progress_lines_one_under_another_and_the_file_name_once_more_for_the_letter(pytester):
    pytester.makeconftest(
        """
        from pytest_drt.plugin import progress

        progress.QUIET_SECONDS, progress.LOG_SECONDS = 0.1, 0.3  # a log line every 0.3 s
        """
    )
    pytester.makepyfile(test_long=slow_tests(30, "test_long", "test_again"))
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    result.assert_outcomes(passed=2)
    lines = [line for line in result.stdout.lines if line.strip()]
    start = next(k for k, line in enumerate(lines) if line.startswith("drt test_long.py::test_long: "))
    end = next(k for k, line in enumerate(lines) if line.startswith("test_long.py ."))
    shown = lines[start:end]
    assert len(shown) >= 3 and all(line.startswith("drt test_long.py::") for line in shown), shown
    assert lines[end] == "test_long.py ." and lines[end + 1].startswith("drt test_long.py::test_again: ")
    assert lines[start - 1].strip() == "test_long.py"  # the file's name, then the progress: no name between
    assert sum(line.split()[0] == "test_long.py" for line in lines) == 3  # once at the start, once per letter


def test_under_xdist_an_isolated_crash_is_a_verdict_in_the_report(pytester):
    pytest.importorskip("xdist")
    pytester.makepyfile(test_crash=CRASHING)
    result = pytester.runpytest_subprocess("-n", "2", "--drt-isolate", "--drt-report-json=r.json", timeout=120)
    result.assert_outcomes(failed=1)
    (test,) = json.loads((pytester.path / "r.json").read_text())["tests"]
    assert test["nodeid"] == "test_crash.py::test_exits" and test["campaigns"][0]["failure"]["kind"] == "crash"


def test_sigterm_stops_a_pool_and_keeps_the_report(pytester):
    process = start(pytester, "--drt-workers=2", "--drt-report-json=report.json", body=ONE_TEST)
    wait_for(pytester.path / "after")  # shrinking (or confirming)
    process.send_signal(signal.SIGTERM)
    output, _ = process.communicate(timeout=60)
    assert process.returncode == pytest.ExitCode.INTERRUPTED, output
    (test,) = json.loads((pytester.path / "report.json").read_text())["tests"]
    assert test["outcome"] == "interrupted" and test["campaigns"][0]["failure"]["kind"] == "no_path"
    # pytest has exited: its pool stopped the workers before, at once (their own watch on their
    # parent would end them only up to 0.5 s later, so no wait here)
    assert not workers_in(pytester.path)


def workers_in(directory: Path) -> list[str]:
    """The process ids of the drt worker processes running in ``directory``."""
    found = subprocess.run(["pgrep", "-f", "pytest_drt.worker import serve"], capture_output=True, text=True)
    return [pid for pid in found.stdout.split() if _cwd(pid) == directory.resolve()]


def _cwd(pid: str) -> Path | None:
    try:
        return Path(f"/proc/{pid}/cwd").resolve(strict=True)
    except OSError:  # gone meanwhile
        return None
