"""Planner calls on any ``concurrent.futures.Executor``, a Dask cluster's included.

:class:`ExecutorRunner` submits each call of a batch as one task (:func:`remote_call`) and
collects the trials in the order of the calls. The planner travels pickled with every task and
is loaded once per process (by the digest of its pickle); ``sys.path`` travels with it, so that a
worker can import the planner's module the way the test session did. A task that the executor
loses (its process died, a Dask worker went away after ``retries``) is run again alone, and lost
again it is the verdict ``crash``: another call of its batch may have taken its worker down.

:class:`DaskSession` connects to a ``dask.distributed`` scheduler (or starts a ``LocalCluster``
for ``"local"``) and gives its client's executor, with one retry for a call lost with a worker.
Dask is an optional dependency: ``pip install "pytest-drt[dask]"``.
"""

from __future__ import annotations

import hashlib
import importlib
import math
import pickle
import sys
import time
from collections.abc import Sequence
from concurrent.futures import Executor, Future
from types import TracebackType
from typing import Any

from .runner import Call, Planner, Trial, call_planner, check_planner, seed_generators, unsendable
from .scenario import Scenario, Workspace
from .worker import check_picklable

INSTALL_DASK = 'pip install "pytest-drt[dask]"'

_PLANNERS: dict[str, Planner] = {}
"""In each process that runs tasks: the planners loaded so far, by the digest of their pickle."""

_WORKSPACES: dict[Workspace, Workspace] = {}
"""In each process that runs tasks: the workspaces seen so far (equal by value), each keeping its
cached geometry, so that a task does not rebuild it from a freshly unpickled copy."""


def remote_call(
    key: str,
    path: list[str],
    payload: bytes,
    workspace: Workspace,
    matrix: Any,
    seed: int,
    seed_globals: bool,
    timeout: float,
) -> Trial:
    """One planner call, wherever the executor runs it: load the planner (once per process), seed
    the global generators, call, and make sure the trial can travel back."""
    planner = _PLANNERS.get(key)
    if planner is None:
        sys.path.extend(entry for entry in path if entry not in sys.path)
        planner = _PLANNERS.setdefault(key, pickle.loads(payload))
    workspace = _WORKSPACES.setdefault(workspace, workspace)  # its cached geometry, built once per process
    if seed_globals:
        seed_generators(seed)
    trial = call_planner(planner, Scenario(workspace, matrix, seed), timeout)
    try:
        pickle.dumps(trial.answer)
    except Exception as exc:
        trial = unsendable(trial, exc)
    return trial


class ExecutorRunner:
    """Planner calls as tasks of ``executor``; ``parallelism`` is how many run at once (the engine
    hands batches that wide). The executor is the caller's: the runner never shuts it down, but
    cancels what it submitted when a campaign ends early (Ctrl-C, SIGTERM).

    Use a process-based executor (``ProcessPoolExecutor``, Dask): in threads, seeding the global
    generators per call races (turn ``seed_globals`` off for a thread-safe planner).
    """

    def __init__(
        self,
        planner: Planner,
        executor: Executor,
        *,
        seed_globals: bool = True,
        timeout: float = math.inf,
        parallelism: int = 2,
    ) -> None:
        check_planner(planner)
        self.planner = planner
        self.executor = executor
        self.payload = check_picklable(planner)
        self.key = hashlib.blake2b(self.payload, digest_size=16).hexdigest()
        self.seed_globals = seed_globals
        self.timeout = timeout
        self.parallelism = parallelism
        self._pending: list[Future[Trial]] = []

    def __repr__(self) -> str:
        return f"ExecutorRunner({self.planner!r}, {self.executor!r}, parallelism={self.parallelism})"

    def __enter__(self) -> ExecutorRunner:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None
    ) -> None:
        for future in self._pending:
            future.cancel()
        self._pending = []

    def run(self, calls: Sequence[Call]) -> list[Trial]:
        """The trials of ``calls``, run at once. A call the executor lost while others ran beside
        it is run again alone: a worker that another call took down takes the calls queued on it
        too (Dask gives them ``KilledWorker``), so only a call lost on its own is a ``crash``."""
        trials = self._run(calls)
        if len(calls) > 1:
            trials = [
                self._alone(call, trial) if trial.status == "crashed" else trial for trial, call in zip(trials, calls)
            ]
        return trials

    def _alone(self, call: Call, lost: Trial) -> Trial:
        """``call`` run again by itself; ``lost`` when the executor refuses it now (a process pool
        that a dead process broke refuses every call after)."""
        try:
            return self._run([call])[0]
        except KeyboardInterrupt:
            raise
        except Exception:
            return lost

    def _run(self, calls: Sequence[Call]) -> list[Trial]:
        path = list(sys.path)
        started = time.perf_counter()
        self._pending = [
            self.executor.submit(
                remote_call,
                self.key,
                path,
                self.payload,
                call.scenario.workspace,
                call.scenario.matrix,
                call.seed,
                self.seed_globals,
                self.timeout,
            )
            for call in calls
        ]
        trials = [self._collect(future, call, started) for future, call in zip(self._pending, calls)]
        self._pending = []
        return trials

    @staticmethod
    def _collect(future: Future[Trial], call: Call, started: float) -> Trial:
        """The call's trial; ``crashed`` only when the executor lost it (:func:`remote_call` turns
        whatever the planner raises into a trial)."""
        try:
            return future.result()
        except KeyboardInterrupt:
            raise
        except BaseException as lost:  # noqa: B036 - the executor lost the call (a dead process, a lost worker)
            detail = f"the executor lost the call: {type(lost).__name__}: {lost}"
            return Trial(call.seed, None, "crashed", time.perf_counter() - started, None, "", detail)


class DaskSession:
    """A Dask client for ``address`` (``"local"``: a new 2-worker ``LocalCluster``, closed with it)
    and its executor. A call that raises in Dask's own machinery is retried once (``retries=1``); a
    call lost with its worker is rescheduled by the scheduler up to its ``allowed-failures`` times
    (the LocalCluster's: once; a cluster of yours: its configuration, Dask's default 3), then it is
    a ``crash``."""

    def __init__(self, address: str) -> None:
        try:
            distributed: Any = importlib.import_module("distributed")
        except ImportError as error:
            raise ImportError(f"--drt-dask needs dask.distributed: {INSTALL_DASK} ({error})") from None
        self.cluster: Any = None
        if address == "local":
            dask: Any = importlib.import_module("dask")
            with dask.config.set({"distributed.scheduler.allowed-failures": 1}):  # a lost call: once more
                self.cluster = distributed.LocalCluster(
                    n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
                )
            self.client: Any = distributed.Client(self.cluster)
        else:
            self.client = distributed.Client(address)
        self.executor: Executor = self.client.get_executor(retries=1, pure=False)
        self.parallelism = sum(self.client.nthreads().values()) or 1
        """The cluster's threads: how many calls run at once."""

    def runner(self, planner: Planner, *, seed_globals: bool = True, timeout: float = math.inf) -> ExecutorRunner:
        return ExecutorRunner(
            planner, self.executor, seed_globals=seed_globals, timeout=timeout, parallelism=self.parallelism
        )

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()
