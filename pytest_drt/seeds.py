"""Seed derivation: stable across processes, platforms and Python's hash randomisation."""

from __future__ import annotations

import hashlib

SEED_LIMIT = 2**31 - 1
"""Derived seeds lie in [1, SEED_LIMIT]: positive (OMPL ignores 0) and 32-bit safe."""


def derive_seed(*parts: object) -> int:
    """A seed in [1, 2**31 - 1] determined by ``parts`` (ints and strings), e.g. (base seed, node id)."""
    text = "\x1f".join(f"{type(part).__name__}:{part}" for part in parts)
    digest = hashlib.blake2b(text.encode("utf-8"), digest_size=8).digest()
    return int.from_bytes(digest, "big") % SEED_LIMIT + 1


def scenario_seed(campaign_seed: int, iteration: int) -> int:
    """The planner seed of a campaign's ``iteration``-th scenario (1-based)."""
    return derive_seed("scenario", campaign_seed, iteration)
