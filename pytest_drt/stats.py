"""Small statistics for comparing campaigns."""

from __future__ import annotations

from collections.abc import Sequence


def vargha_delaney_a12(first: Sequence[float], second: Sequence[float]) -> float:
    """Vargha-Delaney A12: the probability that a value drawn from ``first`` exceeds one drawn from
    ``second``, ties counting half. 0.5 means no difference; 0.71 is conventionally a large effect."""
    if not first or not second:
        raise ValueError("A12 needs at least one value on each side")
    greater = sum(1.0 if a > b else 0.5 if a == b else 0.0 for a in first for b in second)
    return greater / (len(first) * len(second))
