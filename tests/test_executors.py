"""Campaigns that spread: a pool of worker processes, any executor, Dask; the same results as serial."""

import os
import time
from concurrent.futures import ProcessPoolExecutor

import faulty_planners as faulty
import pytest

from pytest_drt import failure_message, falsify
from pytest_drt.campaign import make_runner
from pytest_drt.settings import make_settings, worker_count

EXPLORE = dict(budget=250, iterations=40, explore=True, repeats=4, confirm=8, seed=3)


def signature(result):
    """Everything a campaign found, timings aside."""
    return (
        [(r.iteration, r.verdict, [t.seed for t in r.trials], r.matrix.tolist()) for r in result.history],
        [(r.kind, r.layout.cells, r.layout.seed, r.minimal.calls, r.confirmation.kinds) for r in result.reproductions],
        failure_message(result),
    )


@pytest.fixture(scope="module")
def serial():
    return signature(falsify(faulty.chatters, **EXPLORE))


def test_a_pool_of_two_workers_gives_the_serial_result(serial):
    assert signature(falsify(faulty.chatters, workers=2, **EXPLORE)) == serial


def test_a_process_pool_executor_gives_the_serial_result(serial):
    with ProcessPoolExecutor(2) as executor:
        assert signature(falsify(faulty.chatters, executor=executor, **EXPLORE)) == serial


def test_a_dask_local_cluster_gives_the_serial_result(serial):
    pytest.importorskip("distributed")
    from pytest_drt.executors import DaskSession

    session = DaskSession("local")
    try:
        runner = session.runner(faulty.chatters)
        assert runner.parallelism == 2
        assert signature(falsify(faulty.chatters, runner=runner, **EXPLORE)) == serial
    finally:
        session.close()


def test_shrinking_with_a_pool_reaches_the_serial_layout_with_the_serial_calls():
    def both(**options):
        result = falsify(faulty.segfaults, isolate=True, budget=250, iterations=30, confirm=4, seed=1, **options)
        return result.minimal.cells, result.minimal.calls, result.minimal.bound

    assert both(workers=2) == both()
    assert both(workers=2, shrink_calls=3) == both(shrink_calls=3)  # the bound bites at the same candidate


def test_a_segfault_under_a_pool_is_a_crash_not_a_hung_pool():
    started = time.perf_counter()
    result = falsify(faulty.segfaults, workers=2, budget=250, iterations=30, repeats=2, confirm=4, seed=1)
    assert result.failure.kind == "crash" and "SIGSEGV" in result.failure.verdict.detail
    confirmation = result.reproduction.confirmation  # a crash on every seed: the same answer, 3 fresh seeds
    assert confirmation.failures == confirmation.runs == 3 and time.perf_counter() - started < 60


def test_a_timeout_kills_only_its_worker():
    """The other worker of the pool lives through the timeout: the same process answers before,
    during and after it, and only the hung worker's process is gone and replaced."""
    from pytest_drt import Workspace
    from pytest_drt.runner import Call

    def pids(trials):
        return [int(trial.output.split()[-1]) for trial in trials]  # the planner prints "pid N"

    runner = make_runner(faulty.says_its_pid_and_sleeps_forever, make_settings(budget=250, workers=2, timeout=0.5))
    workspace = Workspace.from_settings(make_settings(budget=250))
    hang = workspace.scenario(workspace.matrix([(4, 4)]), 1)
    free = workspace.scenario(workspace.matrix([]), 1)
    with runner:
        started = runner.run([Call(free, 1), Call(free, 2)])  # both workers start
        assert [t.status for t in started] == ["returned", "returned"] and len(set(pids(started))) == 2
        trials = runner.run([Call(hang, 3), Call(free, 4), Call(free, 5)])
        assert [t.status for t in trials] == ["timeout", "returned", "returned"]
        (hung,) = set(pids(trials[:1]))
        (survivor,) = set(pids(trials[1:]))  # the free calls went to the other worker
        assert {hung, survivor} == set(pids(started))
        with pytest.raises(ProcessLookupError):
            os.kill(hung, 0)  # killed (and reaped)
        after = runner.run([Call(free, 6), Call(free, 7)])
        assert [t.status for t in after] == ["returned", "returned"]
        assert survivor in pids(after) and hung not in pids(after)  # the survivor still answers
        os.kill(survivor, 0)  # still running
        assert runner.starts == 3  # the hung worker was replaced, the other kept its process


def test_a_lost_executor_call_is_a_crash():
    with ProcessPoolExecutor(1) as executor:
        result = falsify(faulty.exits_0, executor=executor, budget=250, iterations=30, seed=1, shrink=False, confirm=0)
    assert result.failure.kind == "crash" and "the executor lost the call: BrokenProcessPool" in (
        result.failure.verdict.detail
    )


def test_auto_workers_share_the_cores_with_xdist(monkeypatch):
    monkeypatch.setenv("PYTEST_XDIST_WORKER_COUNT", "2")
    cores = len(os.sched_getaffinity(0))
    assert worker_count("auto") == max(1, cores // 2) and worker_count(3) == 3
    monkeypatch.delenv("PYTEST_XDIST_WORKER_COUNT")
    assert worker_count("auto") == cores


def test_chains_run_independent_campaigns_from_derived_seeds_and_merge_them():
    from pytest_drt.seeds import chain_seed

    pair = faulty.pair
    options = dict(budget=1000, iterations=20, explore=True, seed=5, confirm=2)
    merged = falsify(pair, chains=3, **options)
    alone = [falsify(pair, **{**options, "seed": chain_seed(5, k)}) for k in range(3)]
    assert [r.matrix.tolist() for r in merged.history] == [r.matrix.tolist() for a in alone for r in a.history]
    assert [r.chain for r in merged.history] == [k for k in range(3) for _ in range(20)]
    assert [r.layout.cells for r in merged.reproductions] == [r.layout.cells for a in alone for r in a.reproductions]
    first = next(a for a in alone if a.failure is not None)
    assert merged.failure.matrix.tolist() == first.failure.matrix.tolist()  # the first failure, in chain order
    assert merged.passed == all(a.passed for a in alone)
    message = failure_message(merged)
    assert (
        f"chain {merged.failure.chain} of 3" in message
        and f"chain {merged.failure.chain} {chain_seed(5, merged.failure.chain)}" in message
    )
    assert len(merged.reproductions) == 3  # one kind, one reproduction per chain
    assert "no_path failures); the worst of each kind in each chain is shown." in message
    pooled = falsify(pair, chains=3, workers=2, **options)  # side by side on a pool: the same
    assert signature(pooled)[:2] == signature(merged)[:2]
    stopping = falsify(pair, chains=3, **{**options, "explore": False})  # each chain stops at its failure
    assert [r.failure.chain for r in stopping.reproductions] == [0, 1, 2]
    assert "the worst of each kind in the batch that stopped each chain is shown." in failure_message(stopping)


def test_a_call_lost_with_a_dask_worker_is_retried_once_then_a_crash(tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    from pytest_drt import Workspace
    from pytest_drt.executors import DaskSession
    from pytest_drt.runner import Call

    attempts = tmp_path / "attempts"
    monkeypatch.setenv("DRT_ATTEMPTS", str(attempts))  # before the cluster's workers start
    session = DaskSession("local")
    try:
        runner = session.runner(faulty.notes_and_exits)  # takes its Dask worker down
        workspace = Workspace.from_settings(make_settings(budget=250))
        with runner:
            lost = runner.run([Call(workspace.scenario(workspace.matrix([(4, 4)]), 1), 1)])
            fine = runner.run([Call(workspace.scenario(workspace.matrix([]), 1), 2)])
        assert lost[0].status == "crashed" and "KilledWorker" in lost[0].detail
        assert attempts.read_text().count("attempt") == 2  # the call, and one retry
        assert fine[0].status == "returned"  # the cluster lives on
    finally:
        session.close()


def test_calls_lost_beside_a_crashing_call_on_dask_are_run_again_alone_and_only_it_is_a_crash():
    pytest.importorskip("distributed")
    from pytest_drt import Workspace
    from pytest_drt.executors import DaskSession
    from pytest_drt.runner import Call

    session = DaskSession("local")
    try:
        runner = session.runner(faulty.exits_0)  # takes its worker down with (4, 4): and what was queued on it
        workspace = Workspace.from_settings(make_settings(budget=250))
        crashing = Call(workspace.scenario(workspace.matrix([(4, 4)]), 1), 1)
        innocent = [Call(workspace.scenario(workspace.matrix([(0, k)]), 1), 10 + k) for k in range(6)]
        with runner:
            for _ in range(3):  # without the rerun, innocent calls were lost in 2 of 3 such batches
                trials = runner.run([crashing, *innocent])
                assert trials[0].status == "crashed" and "KilledWorker" in trials[0].detail
                assert [trial.status for trial in trials[1:]] == ["returned"] * 6
                assert [trial.seed for trial in trials] == [1, *range(10, 16)]
    finally:
        session.close()


DASK_TESTS = """
import pytest

def border(scenario):
    return [scenario.start, (0, 0), (100, 0), scenario.goal]

@pytest.mark.drt(budget=250, iterations=4)
def test_first(drt_scenarios):
    assert len(drt_scenarios.check(border).history) == 4

@pytest.mark.drt(budget=250, iterations=4)
def test_second(drt_scenarios):
    drt_scenarios.check(border)
"""


def test_the_plugin_runs_campaigns_on_a_dask_cluster_and_an_unreachable_one_is_one_usage_error(pytester):
    pytest.importorskip("distributed")
    pytester.makepyfile(test_on_dask=DASK_TESTS)
    pytester.makeconftest('import dask\ndask.config.set({"distributed.comm.timeouts.connect": "1s"})\n')
    local = pytester.runpytest_subprocess("--drt-no-db", "--drt-dask=local", "-p", "no:cacheprovider")
    local.assert_outcomes(passed=2)
    local.stdout.fnmatch_lines(["drt: base seed 0 (--drt-seed=0), planner calls on Dask (--drt-dask=local)"])
    unreachable = pytester.runpytest_subprocess("--drt-no-db", "--drt-dask=tcp://127.0.0.1:1", "-p", "no:cacheprovider")
    assert unreachable.ret == pytest.ExitCode.USAGE_ERROR
    said = unreachable.stdout.str()
    assert "--drt-dask=tcp://127.0.0.1:1: Timed out trying to connect to tcp://127.0.0.1:1 after 1 s" in said
    assert said.count("Timed out trying to connect") == 1  # once: the second test does not wait again
    assert "fixture.py" not in said and "passed" not in said
