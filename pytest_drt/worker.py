"""Process isolation: planner calls in a worker process that survives its planner.

:class:`WorkerRunner` starts one worker (a fresh interpreter run as ``python -c``, in a session of
its own, talking over a socket pair with ``multiprocessing.connection``), sends it ``sys.path`` and
the pickled planner once, then sends it one call at a time and waits for the trial, at most
``timeout`` seconds. The worker's file descriptors 1 and 2
go to a file, so what a call prints (Python or C) is kept, its last lines only, and nothing
reaches the terminal. A worker that dies during a call (segfault, abort, ``os._exit``, SIGKILL)
gives the trial status ``crashed`` with its signal or exit code and its last output lines (with
faulthandler's traceback of the crash); a call past ``timeout`` gets the worker killed. Either
way the next call starts a new worker. Leaving the runner stops its worker: no process outlives
a campaign.
"""

from __future__ import annotations

import contextlib
import math
import os
import pickle
import queue
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from multiprocessing.connection import Connection
from types import TracebackType

from .runner import Call, Planner, Trial, call_planner, check_planner, seed_generators, tail_lines, unsendable
from .scenario import Scenario, Workspace

SERVE = "import sys; from pytest_drt.worker import serve; serve(int(sys.argv[1]))"
"""The worker's program (``python -u -c``: unbuffered, so nothing printed before a crash is lost)."""

START_SECONDS = 120.0
"""How long a new worker may take to import the planner's module and say it is ready."""

TAIL_BYTES = 64 * 1024
"""Bytes read from the end of a call's output to find its last lines."""


class PlannerNotPicklable(TypeError):
    """``isolate=True`` with a planner that cannot be sent to a worker process."""


class WorkerStartError(RuntimeError):
    """The worker process could not load the planner."""


MAIN_HINT = (
    " (it, or something it holds, is defined in the script that was run, __main__, which a worker process"
    " does not run: define it in a module of its own and import it from there)"
)
"""Why a planner from ``__main__`` pickles but does not load: pickle names it ``__main__.name``."""


def check_picklable(planner: Planner) -> bytes:
    """The pickled planner, or PlannerNotPicklable saying why it cannot be sent to a worker."""
    try:
        return pickle.dumps(planner)
    except Exception as exc:
        raise PlannerNotPicklable(
            f"isolate=True runs the planner in a worker process (so do workers= and executors), which receives it "
            f"pickled, and {planner!r} cannot be pickled ({type(exc).__name__}: {exc}): define the planner at "
            "module level, not as a lambda or a function inside a function (functools.partial of a module-level "
            "function works)"
        ) from None


def describe_exit(code: int | None) -> str:
    if code is None:
        return "the worker process died"
    if code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        return f"the worker process was killed by {name} (signal {-code})"
    return f"the worker process exited with code {code}"


def _read_tail(path: str) -> str:
    try:
        with open(path, "rb") as handle:
            handle.seek(0, os.SEEK_END)
            size = handle.tell()
            handle.seek(max(size - TAIL_BYTES, 0))
            return tail_lines(handle.read().decode("utf-8", "replace"))
    except OSError:
        return ""


class _Worker:
    """One worker process and the parent's end of its socket."""

    def __init__(self, payload: bytes, seed_globals: bool) -> None:
        descriptor, self.output = tempfile.mkstemp(prefix="pytest-drt-worker-", suffix=".log")
        parent, child = socket.socketpair()
        command = [sys.executable, "-u", "-c", SERVE]
        try:
            self.process = subprocess.Popen(
                [*command, str(child.fileno())],
                stdin=subprocess.DEVNULL,
                stdout=descriptor,
                stderr=subprocess.STDOUT,
                pass_fds=(child.fileno(),),
                start_new_session=True,  # Ctrl-C and SIGTERM are for the parent, which stops the worker
            )
        finally:
            os.close(descriptor)
            child.close()
        self.connection = Connection(parent.detach())
        try:
            self.connection.send((list(sys.path), payload, seed_globals))
            ready = self.connection.poll(START_SECONDS)
            message = self.connection.recv() if ready else ("failed", f"no answer within {START_SECONDS:g}s")
        except (EOFError, OSError):
            code = self.process.wait(5)
            tail = _read_tail(self.output)
            self.stop()
            raise WorkerStartError(f"{describe_exit(code)} while loading the planner:\n{tail}") from None
        if message[0] != "ready":
            self.stop()
            hint = MAIN_HINT if "<module '__main__'" in message[1] else ""
            raise WorkerStartError(f"the worker process could not load the planner{hint}:\n{message[1]}")

    def alive(self) -> bool:
        return self.process.poll() is None

    def exit_code(self) -> int | None:
        try:
            return self.process.wait(5)
        except subprocess.TimeoutExpired:
            return None

    def stop(self) -> None:
        with contextlib.suppress(OSError):
            self.connection.close()
        if self.process.poll() is None:
            self.process.kill()
        with contextlib.suppress(subprocess.TimeoutExpired):
            self.process.wait(5)
        with contextlib.suppress(OSError):
            os.unlink(self.output)


class _Slot:
    """One place in the pool: a worker process, started on demand and again after a death."""

    def __init__(self, payload: bytes, seed_globals: bool, timeout: float) -> None:
        self.payload = payload
        self.seed_globals = seed_globals
        self.timeout = timeout
        self.worker: _Worker | None = None
        self.starts = 0

    def stop(self) -> None:
        if self.worker is not None:
            self.worker.stop()
            self.worker = None

    def call(self, call: Call) -> Trial:
        """One call in this slot's worker: a trial, ``crashed`` when the worker died, ``timeout``
        (and the worker killed) when it ran past the timeout."""
        if self.worker is None or not self.worker.alive():
            self.stop()
            self.worker = _Worker(self.payload, self.seed_globals)
            self.starts += 1
        worker = self.worker
        scenario = call.scenario
        started = time.perf_counter()
        try:
            worker.connection.send((scenario.workspace, scenario.matrix, call.seed))
            ready = worker.connection.poll(None if math.isinf(self.timeout) else self.timeout)
            if ready:
                status, trial = worker.connection.recv()
                if status == "interrupted":
                    raise KeyboardInterrupt("the planner raised KeyboardInterrupt")
                assert isinstance(trial, Trial)
                return trial
        except (EOFError, OSError, pickle.UnpicklingError):
            code = worker.exit_code()
            seconds = time.perf_counter() - started
            output = _read_tail(worker.output)
            self.stop()
            return Trial(call.seed, None, "crashed", seconds, None, output, describe_exit(code))
        output = _read_tail(worker.output)
        self.stop()
        detail = f"the planner call ran past timeout={self.timeout:g}s; its worker process was killed"
        return Trial(call.seed, None, "timeout", time.perf_counter() - started, None, output, detail)


class WorkerRunner:
    """Calls the planner in worker processes: one (``isolate=True``) or a pool of ``workers``
    (``workers=N``), each loading the planner once; see the module docstring.

    A batch of calls is spread over the pool, one call per worker at a time, and the trials come
    back in the order of the calls: which worker made a call changes nothing, as long as the
    planner keeps no state between calls (the global generators are seeded per call). A death or
    a timeout costs only its own worker, which restarts on its next call.

    Raises :class:`PlannerNotPicklable` at once for a planner that cannot be pickled. Costs one
    process start (an interpreter, numpy and the planner's module) per worker when it makes its
    first call and after every crash or timeout, and a pickled round trip per call.
    """

    def __init__(
        self, planner: Planner, *, seed_globals: bool = True, timeout: float = math.inf, workers: int = 1
    ) -> None:
        check_planner(planner)
        self.planner = planner
        self.payload = check_picklable(planner)
        self.seed_globals = seed_globals
        self.timeout = timeout
        self.parallelism = workers
        """How many calls run at once: the engine hands batches this wide to the pool."""
        self._slots = [_Slot(self.payload, seed_globals, timeout) for _ in range(workers)]
        self._idle: queue.SimpleQueue[_Slot] = queue.SimpleQueue()
        for slot in self._slots:
            self._idle.put(slot)
        self._threads: ThreadPoolExecutor | None = None

    @property
    def starts(self) -> int:
        """Worker processes started so far."""
        return sum(slot.starts for slot in self._slots)

    @property
    def _worker(self) -> _Worker | None:  # the first worker, for tests of a single one
        return self._slots[0].worker

    def __repr__(self) -> str:
        return (
            f"WorkerRunner({self.planner!r}, seed_globals={self.seed_globals}, timeout={self.timeout:g}, "
            f"workers={self.parallelism})"
        )

    def __enter__(self) -> WorkerRunner:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None
    ) -> None:
        self.close()

    def close(self) -> None:
        """Stop every worker and the threads that wait on them."""
        for slot in self._slots:
            slot.stop()
        if self._threads is not None:
            self._threads.shutdown(wait=True, cancel_futures=True)
            self._threads = None

    def run(self, calls: Sequence[Call]) -> list[Trial]:
        if self.parallelism == 1 or len(calls) < 2:
            return [self._one(call) for call in calls]
        if self._threads is None:
            self._threads = ThreadPoolExecutor(self.parallelism, thread_name_prefix="pytest-drt-pool")
        return list(self._threads.map(self._one, calls))

    def _one(self, call: Call) -> Trial:
        slot = self._idle.get()
        try:
            return slot.call(call)
        finally:
            self._idle.put(slot)


def serve(descriptor: int) -> None:
    """The worker process (``python -c`` from :class:`_Worker`): load the planner, then answer
    calls until the socket closes. Its stdout and stderr are the output file."""
    import faulthandler
    import traceback

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    faulthandler.enable(all_threads=False)
    connection = Connection(descriptor)
    _watch_parent()
    path, payload, seed_globals = connection.recv()
    sys.path[:] = path
    try:
        planner = pickle.loads(payload)
    except BaseException:
        connection.send(("failed", traceback.format_exc()))
        return
    connection.send(("ready", None))
    workspaces: dict[Workspace, Workspace] = {}
    while True:
        try:
            workspace, matrix, seed = connection.recv()
        except (EOFError, OSError):
            return
        workspace = workspaces.setdefault(workspace, workspace)
        _flush()
        if os.fstat(1).st_size:  # the previous call printed: start the file afresh
            os.ftruncate(1, 0)
            os.lseek(1, 0, os.SEEK_SET)
        if seed_globals:
            seed_generators(seed)
        try:
            trial = call_planner(planner, Scenario(workspace, matrix, seed), capture=False)
        except KeyboardInterrupt:
            connection.send(("interrupted", None))
            continue
        _flush()
        if os.fstat(1).st_size:
            trial = replace(trial, output=_read_tail("/proc/self/fd/1"))
        try:
            connection.send(("done", trial))
        except Exception as exc:  # the answer does not pickle
            connection.send(("done", unsendable(trial, exc)))


def _watch_parent() -> None:
    """End the worker when its parent is gone (killed without stopping it), even mid-call."""
    import threading

    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(3)

    threading.Thread(target=watch, daemon=True, name="pytest-drt-parent-watch").start()


def _flush() -> None:
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
