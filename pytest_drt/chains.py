"""``chains=k``: independent campaigns from derived seeds, side by side on a runner that makes
several calls at once (else one after the other), merged into one result in chain order.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from types import TracebackType

from .progress import CampaignInterrupted, ProgressListener, StopListener
from .result import Result
from .runner import Call, Runner, Trial
from .scenario import Example
from .search import Campaign
from .seeds import chain_seed
from .settings import Settings


class SharedRunner:
    """A runner entered once for several campaigns: theirs enter and leave it without effect."""

    def __init__(self, runner: Runner) -> None:
        self.runner = runner
        self.parallelism = runner.parallelism

    def run(self, calls: Sequence[Call]) -> list[Trial]:
        return self.runner.run(calls)

    def __enter__(self) -> SharedRunner:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None
    ) -> None:
        return None


def run_chains(
    runner: Runner,
    settings: Settings,
    examples: Sequence[Example] = (),
    progress: ProgressListener | None = None,
    on_stopped: StopListener | None = None,
) -> Result:
    """``chains`` independent campaigns, chain k from :func:`pytest_drt.seeds.chain_seed`, merged
    into one result (see :func:`merge_chains`). Chain 0 replays the examples first; when one of them
    fails, the other chains do not run. With a runner that makes several calls at once, the chains
    run side by side (their calls share it); otherwise one after the other. The result is the same
    either way. Stopped early, the finished chains and what the stopped ones had found go to
    ``on_stopped``, merged."""
    seeds = [chain_seed(settings.seed, index) for index in range(settings.chains)]
    each = [replace(settings, seed=seed, chains=1) for seed in seeds]
    started = time.perf_counter()
    finished: list[Result] = []
    stopped: list[Result] = []
    with runner:
        shared = SharedRunner(runner)
        try:
            first = Campaign(shared, each[0], examples, progress, 0, on_stopped=stopped.append).run()
            finished.append(first)
            if first.history or not first.replays:  # a failing replay: the search, and the chains, did not run
                if shared.parallelism > 1:
                    finished += _side_by_side(shared, each[1:], stopped)
                else:
                    for k in range(1, len(each)):
                        finished.append(Campaign(shared, each[k], (), progress, k, on_stopped=stopped.append).run())
        except BaseException as interruption:  # Ctrl-C, or a harness stopping the test: keep the finished chains
            found = sorted([*finished, *stopped], key=lambda result: seeds.index(result.seed))  # chain order
            merged = merge_chains(settings, found, started, interrupted=True)
            if on_stopped is not None:
                on_stopped(merged)
            if isinstance(interruption, KeyboardInterrupt):
                raise CampaignInterrupted(merged) from interruption
            raise
    return merge_chains(settings, finished, started)


def _side_by_side(shared: SharedRunner, each: Sequence[Settings], stopped: list[Result]) -> list[Result]:
    """Chains 1.. as threads that share the runner; Ctrl-C (in this thread) stops them all, each
    handing what it found to ``stopped``."""
    stop = threading.Event()
    lock = threading.Lock()

    def keep(result: Result) -> None:
        with lock:
            stopped.append(result)

    campaigns = [
        Campaign(shared, settings, (), None, index, stop, on_stopped=keep) for index, settings in enumerate(each, 1)
    ]
    with ThreadPoolExecutor(len(campaigns), thread_name_prefix="pytest-drt-chain") as pool:
        futures = [pool.submit(campaign.run) for campaign in campaigns]
        try:
            return [future.result() for future in futures]
        except BaseException:
            stop.set()
            for future in futures:  # finished chains count as found; the others hand theirs to keep()
                try:
                    keep(future.result())
                except BaseException:  # its partial result went to keep()
                    continue
            raise


def merge_chains(settings: Settings, results: Sequence[Result], started: float, interrupted: bool = False) -> Result:
    """The chains' results as one, in chain order: their scenarios and reproductions one chain after
    the other (each record knows its ``chain``), chain 0's replays and final profile. The failure
    it reports is the first one, in chain order, that is not waived."""
    return Result(
        settings=settings,
        history=tuple(record for result in results for record in result.history),
        profile=results[0].profile if results else None,
        seconds=time.perf_counter() - started,
        planner_seconds=sum(result.planner_seconds for result in results),
        interrupted=interrupted or any(result.interrupted for result in results),
        replays=results[0].replays if results else (),
        reproductions=tuple(reproduction for result in results for reproduction in result.reproductions),
        stopped=next((result.stopped for result in results if result.stopped), None),
        planner_randomness=results[0].planner_randomness if results else None,
    )
