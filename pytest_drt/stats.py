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
