"""The report's data: the session document around the campaigns' plain data (:mod:`pytest_drt.outcome`).

This is what travels from pytest-xdist workers to the controller (as a JSON string on each test
report) and what ``--drt-report-json`` writes. The schema is ``schema.json`` next to this file;
``SCHEMA_VERSION`` changes whenever a field changes meaning or goes away.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..stats import a12_of_counts, pair_counts, vargha_delaney_a12

SCHEMA_ID = "pytest-drt report"
SCHEMA_VERSION = 6
"""What each version added: CHANGELOG.md ("Report JSON schema versions")."""
RESAMPLES = 2_000
"""Bootstrap resamples behind the A12's 95 % interval."""
BOOTSTRAP_SEED = 0
"""The bootstrap's seed: the same lengths give the same interval, so the page is deterministic."""
INTERVAL_SAMPLES = 5
"""An A12 gets a bootstrap interval only with at least this many values on each side: resampling
one or two values gives an interval of a point (1.00-1.00 for one path a side)."""


def lengths_of(campaign: dict[str, Any]) -> list[float]:
    return [length for length in campaign["lengths"] if length is not None]


def search_longest(campaign: dict[str, Any]) -> float | None:
    """The longest path of a campaign's search (its replayed layouts left out: the comparison sets
    searches against each other; :func:`pytest_drt.wording.longest_length` counts them)."""
    lengths = lengths_of(campaign)
    return max(lengths) if lengths else None


def interval_if_enough(first: list[float], second: list[float]) -> list[float] | None:
    """:func:`a12_interval`, or None with fewer than :data:`INTERVAL_SAMPLES` values on a side."""
    return a12_interval(first, second) if min(len(first), len(second)) >= INTERVAL_SAMPLES else None


def a12_interval(first: list[float], second: list[float]) -> list[float]:
    """The bootstrap 95 % percentile interval of A12(first, second): each side resampled with
    replacement (:data:`RESAMPLES` times, from :data:`BOOTSTRAP_SEED`, so it is deterministic).

    A resample is a count per value, so A12 of a resample is sum_i w_i (less_i + ties_i / 2) / (m n)
    with less_i and ties_i the resampled ``second`` values below and equal to first_i: cumulative
    sums over ``second`` sorted, O(m + n) per resample."""
    x = np.asarray(first, dtype=float)
    y = np.sort(np.asarray(second, dtype=float))
    m, n = len(x), len(y)
    low = np.searchsorted(y, x, side="left")
    high = np.searchsorted(y, x, side="right")
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    values = []
    chunk = max(1, 2**20 // (m + n))
    for begin in range(0, RESAMPLES, chunk):
        size = min(chunk, RESAMPLES - begin)
        weights_x = _counts(rng.integers(0, m, (size, m)), m)
        weights_y = _counts(rng.integers(0, n, (size, n)), n)
        cumulative = np.concatenate([np.zeros((size, 1)), np.cumsum(weights_y, axis=1)], axis=1)
        less, upto = cumulative[:, low], cumulative[:, high]
        values.append((weights_x * (less + (upto - less) / 2)).sum(axis=1) / (m * n))
    lower, upper = np.quantile(np.concatenate(values), [0.025, 0.975])
    return [float(lower), float(upper)]


def _counts(draws: np.ndarray, size: int) -> np.ndarray:
    """How often each of ``size`` indices was drawn, per row of ``draws``."""
    rows = len(draws)
    flat = (draws + np.arange(rows)[:, None] * size).ravel()
    counts: np.ndarray = np.bincount(flat, minlength=rows * size).reshape(rows, size)
    return counts


def ratios_of(campaign: dict[str, Any]) -> list[float]:
    return [ratio for ratio in campaign["ratios"] if ratio is not None]


def comparison(campaigns: list[dict[str, Any]]) -> dict[str, Any] | None:
    """A12 of DRT's path lengths over random testing's, when both ran (``--drt-compare=random``),
    with the fractions of pairs where DRT's path was longer and equal, the sample sizes and a
    bootstrap interval (:func:`interval_if_enough`); also of the campaigns' longest lengths when
    several campaign pairs ran, and, when the campaigns rank layouts by ``quality="ratio"``, of
    their ratios (length / optimum), what such a search drives up."""
    drt = [c for c in campaigns if c["role"] == "main"]
    random = [c for c in campaigns if c["role"] == "comparison"]
    drt_lengths = [length for c in drt for length in lengths_of(c)]
    random_lengths = [length for c in random for length in lengths_of(c)]
    if not drt_lengths or not random_lengths:
        return None
    drt_longest = [w for w in map(search_longest, drt) if w is not None]
    random_longest = [w for w in map(search_longest, random) if w is not None]
    several = len(drt_longest) > 1 and len(random_longest) > 1
    lengths = a12_summary(drt_lengths, random_lengths)
    by_ratio = all(c["settings"].get("quality") == "ratio" for c in drt + random)
    drt_ratios = [ratio for c in drt for ratio in ratios_of(c)]
    random_ratios = [ratio for c in random for ratio in ratios_of(c)]
    return {
        "a12_lengths": lengths["a12"],
        "a12_lengths_interval": lengths["interval"],
        "longer": lengths["larger"],
        "ties": lengths["ties"],
        "samples": lengths["samples"],
        "a12_longest": vargha_delaney_a12(drt_longest, random_longest) if several else None,
        "a12_longest_interval": interval_if_enough(drt_longest, random_longest) if several else None,
        "longest_samples": [len(drt_longest), len(random_longest)],
        "ratios": a12_summary(drt_ratios, random_ratios) if by_ratio and drt_ratios and random_ratios else None,
        "paired": None,
        "resamples": RESAMPLES,
        "campaigns": [len(drt), len(random)],
    }


def a12_summary(drt: list[float], random: list[float]) -> dict[str, Any]:
    """A12 of DRT's values over random testing's (each side has one at least), with its interval
    (:func:`interval_if_enough`), the fractions of pairs where DRT's was larger and equal, and
    the sample sizes."""
    larger, ties, pairs = pair_counts(drt, random)
    return {
        "a12": a12_of_counts(larger, ties, pairs),
        "interval": interval_if_enough(drt, random),
        "larger": larger / pairs,
        "ties": ties / pairs,
        "samples": [len(drt), len(random)],
    }


def report_entry(nodeid: str, outcome: str, duration: float, campaigns: list[dict[str, Any]]) -> dict[str, Any]:
    return {
        "nodeid": nodeid,
        "outcome": outcome,
        "duration": duration,
        "campaigns": campaigns,
        "comparison": comparison(campaigns),
    }


def ordered_tests(tests: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The tests in node id order, the report's, a parametrized test's cases by their ids
    (``[RRT]`` before ``[RRTConnect]``: plain string order puts ``]`` after every letter)."""
    return sorted(tests, key=lambda test: nodeid_key(test["nodeid"]))


def nodeid_key(nodeid: str) -> tuple[str, str]:
    """A node id's sort key: the test's name, then its parameters' id without the closing bracket."""
    name, _, case = nodeid.partition("[")
    return name, case.removesuffix("]")


def document(tests: list[dict[str, Any]], base_seed: int, interrupted: bool) -> dict[str, Any]:
    """The whole report: every drt test, in node id order, and the session-wide comparison."""
    ordered = ordered_tests(tests)
    from .. import __version__

    return {
        "schema": SCHEMA_ID,
        "version": SCHEMA_VERSION,
        "pytest_drt": __version__,
        "base_seed": base_seed,
        "interrupted": interrupted,
        "tests": ordered,
        "comparison": session_comparison(ordered),
    }


def session_comparison(tests: list[dict[str, Any]]) -> dict[str, Any] | None:
    """:func:`comparison` of every test's campaigns pooled, with ``paired``: in how many tests the
    search went further than random testing (each test against its own comparison, whatever the
    planners and budgets of the others), by its longest path, or by its largest ratio for a
    ``quality="ratio"`` search; a test with fewer than :data:`INTERVAL_SAMPLES` values a side (a
    campaign that stopped at its first failures) is counted as too few, and one whose search did
    not run (a replayed layout failed first: nothing to compare) as not searched."""
    pooled = comparison([campaign for test in tests for campaign in test["campaigns"]])
    if pooled is None:
        return None
    counts = {"longer": 0, "shorter": 0, "same": 0, "too_few": 0, "not_searched": 0}
    for test in tests:
        found = test["comparison"]
        if found is None:
            main = [c for c in test["campaigns"] if c["role"] == "main"]
            compared = any(c["role"] == "comparison" for c in test["campaigns"])
            ran = any(c["scenarios"] for c in main)
            counts["not_searched"] += bool(main) and not ran
            counts["too_few"] += compared and ran  # a side measured no length: none to compare
            continue
        by_ratio = found["ratios"] is not None
        values = ratios_of if by_ratio else lengths_of
        samples = found["ratios"]["samples"] if by_ratio else found["samples"]
        if min(samples) < INTERVAL_SAMPLES:
            counts["too_few"] += 1
            continue
        searched = max(v for c in test["campaigns"] if c["role"] == "main" for v in values(c))
        drawn = max(v for c in test["campaigns"] if c["role"] == "comparison" for v in values(c))
        counts["longer" if searched > drawn else "shorter" if searched < drawn else "same"] += 1
    return {**pooled, "paired": counts}
