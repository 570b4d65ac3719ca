"""The session survives its planner: worker processes, crashes, timeouts, output, and time limits."""

import math
import os
import re
import signal
import sys
import time
import warnings

import faulty_planners as faulty
import pytest

from pytest_drt import DrtStoppedWarning, PlannerNotPicklable, WorkerRunner, failure_message, falsify
from pytest_drt.campaign import CampaignInterrupted, make_runner
from pytest_drt.reproduction import PROBE
from pytest_drt.runner import OUTPUT_LINES, Call, InProcessRunner
from pytest_drt.scenario import Workspace
from pytest_drt.settings import make_settings

FAST = dict(budget=250, iterations=30, confirm=3, seed=1)
"""Small campaigns: a few planner calls spent shrinking and confirming."""


@pytest.mark.parametrize(
    "planner, signature",
    [
        (faulty.segfaults, "killed by SIGSEGV (signal 11)"),
        (faulty.aborts, "killed by SIGABRT (signal 6)"),
        (faulty.exits_0, "exited with code 0"),
        (faulty.kills_itself, "killed by SIGKILL (signal 9)"),
    ],
)
def test_a_worker_death_is_a_crash_shrunk_like_any_failure(planner, signature):
    result = falsify(planner, isolate=True, **FAST)
    failure = result.failure
    assert failure.kind == "crash" and signature in failure.verdict.detail
    assert result.minimal.cells == ((4, 4),) and result.minimal.one_minimal
    assert result.reproduction.confirmation.failures == 3  # each fresh seed crashed a new worker
    assert f"why: {failure.verdict.detail}" in failure_message(result)


def test_a_segfault_leaves_its_last_output_and_faulthandlers_traceback():
    result = falsify(faulty.segfaults, isolate=True, **FAST)
    output = result.failure.trials[0].output
    assert "about to read address 0" in output and "Fatal Python error: Segmentation fault" in output
    assert "in segfaults" in output
    assert "planner output (the last lines of trial seed" in failure_message(result)


def test_a_call_past_timeout_kills_its_worker_and_is_a_timeout():
    started = time.perf_counter()
    result = falsify(faulty.sleeps_forever, isolate=True, timeout=0.5, **FAST)
    assert result.failure.kind == "timeout" and "ran past timeout=0.5s" in result.failure.verdict.detail
    assert result.minimal.cells == ((4, 4),)
    assert time.perf_counter() - started < 60  # the sleeps were cut short


def test_no_worker_outlives_the_campaign():
    runner = WorkerRunner(faulty.below)
    workspace = Workspace.from_settings(make_settings(budget=250))
    scenario = workspace.scenario(workspace.matrix([(4, 4)]), 1)
    with runner:
        runner.run([Call(scenario, 1), Call(scenario, 2)])
        process = runner._worker.process
        assert process.poll() is None and runner.starts == 1  # one worker for both calls
    assert runner._worker is None and process.poll() is not None
    with pytest.raises(ProcessLookupError):
        os.kill(process.pid, 0)


def test_a_worker_is_restarted_after_a_death_and_the_campaign_goes_on():
    runner = WorkerRunner(faulty.exits_0)
    workspace = Workspace.from_settings(make_settings(budget=250))
    blocked = workspace.scenario(workspace.matrix([(4, 4)]), 1)
    free = workspace.scenario(workspace.matrix([]), 1)
    with runner:
        trials = runner.run([Call(free, 1), Call(blocked, 2), Call(free, 3)])
    assert [trial.status for trial in trials] == ["returned", "crashed", "returned"]
    assert runner.starts == 2


def test_isolated_and_in_process_campaigns_agree():
    options = dict(budget=250, iterations=40, explore=True, repeats=2, confirm=4, seed=3)
    local = falsify(faulty.chatters, **options)
    isolated = falsify(faulty.chatters, isolate=True, **options)
    assert [r.verdict for r in local.history] == [r.verdict for r in isolated.history]
    assert local.minimal.cells == isolated.minimal.cells
    assert failure_message(local) == failure_message(isolated)


def test_a_planner_that_cannot_be_pickled_is_a_clear_error():
    with pytest.raises(
        PlannerNotPicklable,
        match=r"isolate=True runs the planner in a worker process \(so do workers= and executors\), which",
    ):
        falsify(lambda scenario: None, isolate=True, **FAST)

    def local(scenario):
        return None

    with pytest.raises(PlannerNotPicklable, match="define the planner at module level"):
        make_runner(local, make_settings(budget=250, isolate=True))


def test_a_planner_from_the_script_that_was_run_is_a_clear_error(monkeypatch):
    """A function of ``__main__`` pickles by name, and a worker's ``__main__`` has no such name."""
    from pytest_drt.worker import WorkerStartError

    def from_a_script(scenario):
        return None

    from_a_script.__module__, from_a_script.__qualname__ = "__main__", "from_a_script"
    monkeypatch.setattr(sys.modules["__main__"], "from_a_script", from_a_script, raising=False)
    with pytest.raises(WorkerStartError, match=r"is defined in the script that was run, __main__, which a worker"):
        falsify(from_a_script, isolate=True, **FAST)


def test_a_chatty_planner_keeps_only_its_last_lines():
    for isolate in (False, True):
        result = falsify(faulty.chatters, isolate=isolate, **FAST)
        output = result.failure.trials[0].output.splitlines()
        assert len(output) == OUTPUT_LINES and output[-1] == "iteration 4999 of the planner's debug output"
        message = failure_message(result)
        assert message.count("of the planner's debug output") == OUTPUT_LINES


def test_an_answer_that_cannot_be_sent_back_is_invalid():
    result = falsify(faulty.prints_and_returns_garbage, isolate=True, **FAST)
    assert result.failure.kind == "invalid" and "cannot be sent back" in result.failure.verdict.detail
    assert result.failure.trials[0].output == "hello from the planner"


def test_an_answer_that_cannot_be_sent_back_but_reads_as_points_is_judged_as_in_process():
    local = falsify(faulty.returns_a_locked_path, explore=True, **FAST)
    isolated = falsify(faulty.returns_a_locked_path, explore=True, isolate=True, **FAST)
    assert {record.kind for record in local.history} == {"collision", "ok"}
    assert [r.verdict for r in isolated.history] == [r.verdict for r in local.history]


@pytest.mark.parametrize("isolate", [False, True])
def test_keyboard_interrupt_raised_by_the_planner_stops_the_campaign(isolate):
    with pytest.raises(CampaignInterrupted) as caught:
        falsify(faulty.interrupts, isolate=isolate, **FAST)
    assert caught.value.result.interrupted and all(r.kind == "ok" for r in caught.value.result.history)


def test_any_other_base_exception_is_an_error():
    result = falsify(faulty.raises_base_exception, **FAST)
    assert result.failure.kind == "error" and "Odd: not an Exception" in result.failure.verdict.detail


def test_an_in_process_timeout_interrupts_python_code_and_sleeps():
    for planner in (faulty.spins_forever, faulty.sleeps_forever):
        result = falsify(planner, timeout=0.2, **FAST)
        assert result.failure.kind == "timeout" and "was interrupted" in result.failure.verdict.detail
        assert result.minimal.cells == ((4, 4),)
    assert signal.getsignal(signal.SIGALRM) == signal.SIG_DFL and signal.getitimer(signal.ITIMER_REAL)[0] == 0


def test_an_in_process_timeout_gives_way_to_an_alarm_someone_else_holds(recwarn):
    def outer(signum, frame):
        raise AssertionError("not ours")

    previous = signal.signal(signal.SIGALRM, outer)
    try:
        runner = InProcessRunner(faulty.below, timeout=0.1)
        workspace = Workspace.from_settings(make_settings(budget=250))
        with runner:
            (trial,) = runner.run([Call(workspace.scenario(workspace.matrix([]), 1), 1)])
        assert trial.status == "returned" and signal.getsignal(signal.SIGALRM) is outer
    finally:
        signal.signal(signal.SIGALRM, previous)


def test_max_time_ends_the_campaign_with_what_it_found():
    def slow(scenario):
        time.sleep(0.02)
        return faulty.below(scenario)

    said = r"pytest-drt: max_time=0.5s ended the campaign after (\d+) of its 10000 scenarios, and it passed on those"
    with pytest.warns(DrtStoppedWarning, match=said) as caught:
        result = falsify(slow, budget=250, iterations=10_000, max_time=0.5)
    assert result.stopped == "max_time" and result.passed and 5 < len(result.history) < 10_000
    assert "stopped at max_time=0.5s" in failure_message(result)
    (warned,) = caught
    assert warned.filename == __file__  # at the line that called falsify
    assert re.match(said, str(warned.message)).group(1) == str(len(result.history))
    with warnings.catch_warnings():
        warnings.simplefilter("error", DrtStoppedWarning)
        assert falsify(slow, budget=250, iterations=5, max_time=60).stopped is None  # it ran them all: no warning


def test_a_passing_test_that_max_time_cut_short_warns_at_its_line(pytester):
    pytester.makepyfile(
        test_cut="""
        import time
        import pytest

        def slow(scenario):
            time.sleep(0.05)
            return [scenario.start, (0, 0), (100, 0), scenario.goal]

        @pytest.mark.drt(budget=250, iterations=1000, max_time=0.3)
        def test_cut(drt_scenarios):
            drt_scenarios.check(slow)

        @pytest.mark.drt(budget=250, iterations=3, max_time=60)
        def test_whole(drt_scenarios):
            drt_scenarios.check(slow)

        @pytest.mark.drt(budget=250, iterations=1000)
        def test_unbounded(drt_scenarios):
            drt_scenarios.check(slow)
        """
    )
    twin = pytester.runpytest_subprocess("--drt-no-db", "--drt-max-time=0.3", "-k", "whole or unbounded")
    twin.assert_outcomes(passed=2, warnings=1)  # the command line's max_time, the marker's beating it
    twin.stdout.fnmatch_lines(["*test_cut.py:16: DrtStoppedWarning: pytest-drt: max_time=0.3s ended the campaign*"])
    result = pytester.runpytest_subprocess("--drt-no-db", "-k", "not unbounded")  # inline runs share our filters
    result.assert_outcomes(passed=2, warnings=1)
    result.stdout.fnmatch_lines(
        [
            "test_cut.py::test_cut",
            "*test_cut.py:8: DrtStoppedWarning: pytest-drt: max_time=0.3s ended the campaign after * of its 1000 "
            "scenarios, and it passed on those: raise max_time, or set iterations to what fits in it",
        ]
    )
    strict = pytester.runpytest_subprocess(
        "--drt-no-db", "-k", "not unbounded", "-W", "error::pytest_drt.DrtStoppedWarning"
    )
    strict.assert_outcomes(passed=1, failed=1)  # the warning is the failure, in its own words
    strict.stdout.fnmatch_lines(["DrtStoppedWarning: pytest-drt: max_time=0.3s ended the campaign after *"])
    assert "_pytest" not in strict.stdout.str()  # not pytest's Node.warn source


def slow_after_the_failure(seconds, by_seed=False):
    """A planner with no path when (4, 4) and (4, 5) hold obstacles, quick but for the first call
    after its first failure (the first call of shrinking, or of confirmation with shrink=False),
    which sleeps ``seconds``: the campaign's time limit falls in that phase, whatever the machine.
    With ``by_seed`` it collides there instead, on a path that depends on its seed (so confirmation
    does not stop after its first batch as it does for a planner that ignores its seed)."""
    calls = []

    def planner(scenario):
        if calls and calls[-1] and not any(calls[:-1]):
            time.sleep(seconds)
        blocked = bool(scenario.matrix[4, 4] and scenario.matrix[4, 5])
        calls.append(blocked)
        if not blocked:
            return faulty.below(scenario)
        return [scenario.start, (50.0, 50.0 + scenario.seed % 997 / 1000), scenario.goal] if by_seed else None

    return planner


def test_max_time_stops_shrinking():
    result = falsify(slow_after_the_failure(0.5), budget=1000, iterations=500, seed=4, max_time=0.5)
    assert result.stopped == "max_time" and not result.passed and result.failure.kind == "no_path"
    assert result.minimal.bound == "max_time" and result.minimal.calls == 1  # the sleeping call, then no more
    assert result.minimal.cells == result.failure.cells  # cut short before anything was removed
    assert result.reproduction.confirmation is None  # no time left to confirm
    message = failure_message(result)
    assert "shrinking stopped at the campaign's max_time=0.5s" in message
    assert "note: the campaign stopped at max_time=0.5s" in message


def test_max_time_stops_confirmation():
    planner = slow_after_the_failure(0.5, by_seed=True)
    result = falsify(planner, budget=1000, iterations=500, seed=4, max_time=0.5, shrink=False)
    assert result.stopped == "max_time" and not result.passed and result.minimal is None
    confirmation = result.reproduction.confirmation
    assert not confirmation.deterministic and result.failure.kind == "collision"
    assert confirmation.runs == PROBE - 1 < result.settings.confirm  # the first batch (the recheck in it)
    message = failure_message(result)
    assert f"confirmation: fails in {confirmation.runs} of {confirmation.runs} fresh seeds" in message
    assert "note: the campaign stopped at max_time=0.5s" in message


def test_a_seed_too_large_for_numpy_still_seeds_it():
    runner = InProcessRunner(faulty.below)
    workspace = Workspace.from_settings(make_settings(budget=250))
    with runner:
        (trial,) = runner.run([Call(workspace.scenario(workspace.matrix([]), 2**40), 2**40)])
    assert trial.status == "returned"


def test_isolation_needs_no_main_guard_in_a_script(tmp_path):
    script = tmp_path / "script.py"
    script.write_text(
        "import sys\n"
        f"sys.path.insert(0, {str(os.path.dirname(faulty.__file__))!r})\n"
        "import faulty_planners\n"
        "from pytest_drt import falsify\n"
        "print(falsify(faulty_planners.exits_0, budget=250, iterations=5, confirm=1, isolate=True).failure.kind)\n"
    )
    import subprocess

    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120)
    assert done.stdout.strip().splitlines()[-1] == "crash", done.stderr


def test_timeouts_and_limits_are_settings():
    from pytest_drt import SettingsError

    for name, value in (("timeout", 0), ("timeout", -1), ("max_time", float("nan")), ("max_saved", -1)):
        with pytest.raises(SettingsError, match=name):
            make_settings(budget=1, **{name: value})
    assert make_settings(budget=1).timeout == math.inf and make_settings(budget=1, isolate=True).isolate
