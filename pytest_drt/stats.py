"""Small statistics for comparing campaigns."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def pair_counts(first: Sequence[float], second: Sequence[float]) -> tuple[int, int, int]:
    """Of every (first, second) pair: how many have first > second, how many are ties, and how
    many there are; in O((m + n) log n) (``second`` sorted, each of ``first`` looked up in it).
    A NaN is neither greater than, less than nor equal to anything."""
    ordered = np.sort(np.asarray(second, dtype=float))  # NaN sorts last: never below nor equal
    values = np.asarray(first, dtype=float)
    values = values[~np.isnan(values)]
    below = np.searchsorted(ordered, values, side="left")
    ties = np.searchsorted(ordered, values, side="right") - below
    return int(below.sum()), int(ties.sum()), len(first) * len(second)


def a12_of_counts(greater: int, ties: int, pairs: int) -> float:
    """A12 from :func:`pair_counts`: (greater + ties / 2) / pairs (sums of halves are exact)."""
    return (greater + ties / 2) / pairs


def vargha_delaney_a12(first: Sequence[float], second: Sequence[float]) -> float:
    """Vargha-Delaney A12: the probability that a value drawn from ``first`` exceeds one drawn from
    ``second``, ties counting half. 0.5 means no difference; 0.71 is conventionally a large effect."""
    if len(first) == 0 or len(second) == 0:
        raise ValueError("A12 needs at least one value on each side")
    return a12_of_counts(*pair_counts(first, second))


def clopper_pearson(failures: int, runs: int, confidence: float = 0.95) -> tuple[float, float]:
    """The exact (Clopper-Pearson) interval for a failure rate of ``failures`` in ``runs``.

    Lower bound Beta^-1(a/2; k, n - k + 1), upper bound Beta^-1(1 - a/2; k + 1, n - k), with 0 and 1
    at the ends (k = 0, k = n). The inverse regularised incomplete beta function is scipy's.
    """
    if not 0 <= failures <= runs or runs < 1:
        raise ValueError(f"a rate needs 0 <= failures <= runs and runs >= 1, got {failures} of {runs}")
    from scipy.special import betaincinv

    alpha = 1.0 - confidence
    low = 0.0 if failures == 0 else float(betaincinv(failures, runs - failures + 1, alpha / 2))
    high = 1.0 if failures == runs else float(betaincinv(failures + 1, runs - failures, 1 - alpha / 2))
    return low, high
