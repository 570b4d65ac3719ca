"""Every seed of a campaign, each derived by one named function here.

Derivation is a blake2b hash of the parts, so it is the same in every process, on every platform
and under Python's hash randomisation. Derived seeds lie in [1, 2**31 - 1]: positive (OMPL ignores
a seed of 0) and small enough for every generator a planner may use (``np.random.seed`` takes
32 bits). The docs' "Seeds and determinism" table (docs/guarantees.md) lists these functions.
"""

from __future__ import annotations

import functools
import hashlib
from typing import Any

SEED_LIMIT = 2**31 - 1
"""Derived seeds lie in [1, SEED_LIMIT]."""


def derive_seed(*parts: object) -> int:
    """A seed in [1, 2**31 - 1] determined by ``parts`` (ints and strings)."""
    text = "\x1f".join(f"{type(part).__name__}:{part}" for part in parts)
    digest = hashlib.blake2b(text.encode("utf-8"), digest_size=8).digest()
    return int.from_bytes(digest, "big") % SEED_LIMIT + 1


@functools.lru_cache(maxsize=64)
def _scenario_prefix(campaign: int) -> Any:
    return hashlib.blake2b(f"str:scenario\x1fint:{campaign}\x1f".encode(), digest_size=8)


def campaign_seed(base_seed: int, nodeid: str) -> int:
    """A pytest test's campaign seed: from the session's base seed (``--drt-seed``) and its node id."""
    return derive_seed(base_seed, nodeid)


def scenario_seed(campaign: int, iteration: int) -> int:
    """The planner seed of a campaign's ``iteration``-th scenario (1-based); its first trial's seed.
    ``derive_seed("scenario", campaign, iteration)``, with the hash of the common prefix kept."""
    hasher = _scenario_prefix(int(campaign)).copy()
    hasher.update(f"int:{int(iteration)}".encode())
    return int.from_bytes(hasher.digest(), "big") % SEED_LIMIT + 1


def trial_seed(scenario: int, trial: int) -> int:
    """The seed of a scenario's ``trial``-th trial (0-based). Trial 0 is the scenario seed itself,
    so ``repeats=1`` plans every scenario with its scenario seed."""
    return scenario if trial == 0 else derive_seed("trial", scenario, trial)


def chain_seed(campaign: int, chain: int) -> int:
    """The campaign seed of chain ``chain`` (0-based) of a campaign with ``chains``; chain 0 is the
    campaign itself."""
    return campaign if chain == 0 else derive_seed("chain", campaign, chain)


def example_seed(campaign: int, index: int) -> int:
    """The planner seed of the ``index``-th ``drt_example`` (1-based) written without ``seed=``."""
    return derive_seed("example", campaign, index)


def comparison_seed(campaign: int) -> int:
    """The campaign seed of the random-testing campaign run beside a campaign (``--drt-compare``)."""
    return derive_seed("compare", campaign)


def shrink_seed(failing: int, index: int) -> int:
    """The ``index``-th (0-based) of the ``shrink_seeds`` seeds a candidate layout is tried with while
    shrinking a failure whose failing trial had seed ``failing``. Index 0 is that seed itself."""
    return failing if index == 0 else derive_seed("shrink", failing, index)


def confirmation_seed(layout: int, index: int) -> int:
    """The ``index``-th (1-based) fresh seed a minimal layout whose own seed is ``layout`` is replayed
    with to measure its failure rate. Never one of the layout's shrink or trial seeds (other hash parts)."""
    return derive_seed("confirm", layout, index)


def global_seed(trial: int) -> int:
    """What Python's ``random`` and numpy's legacy global generator are seeded with before a trial
    (``seed_globals``): the trial seed itself, so a planner run by hand with ``random.seed(seed)``
    and ``np.random.seed(seed)`` draws what it drew in the campaign."""
    return trial
