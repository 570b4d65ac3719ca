"""The end-of-session table, one row per drt test: for the terminal and the HTML page."""

from __future__ import annotations

from collections import Counter
from typing import Any

from ..wording import kind_counts, longest_length, percent, plural, rate_text, ratio_number, regression_line
from .data import lengths_of, nodeid_key

WAIVED_LINES = 10
"""At most this many waived layouts are listed under the table."""

HEADER = ("test", "scenarios", "longest / budget", "verdict", "obstacles", "time")
"""``longest`` is the longest path, ``budget`` the bound it was judged by (:func:`bound_text`);
``verdict`` is the failure reported (a failure counts worst), then the other kinds reproduced."""
OUTCOMES = ("failed", "interrupted", "passed", "skipped")
"""The tests' outcomes in the order the page lists them: what failed first."""
COUNTED = ("failed", "passed", "interrupted")
"""Outcomes the page's counts line always names (other outcomes when a test has them)."""


def outcome_rank(outcome: str) -> int:
    """Where tests of ``outcome`` come on the page: failed, interrupted, passed, skipped, then any other."""
    return OUTCOMES.index(outcome) if outcome in OUTCOMES else len(OUTCOMES)


def page_order(tests: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The tests as the page lists them: failed, then interrupted, then passed (then the rest),
    each group in node id order."""
    return sorted(tests, key=lambda test: (outcome_rank(test["outcome"]), nodeid_key(test["nodeid"])))


def outcome_counts(tests: list[dict[str, Any]]) -> list[tuple[str, int]]:
    """How many tests had each outcome: failed, passed and interrupted always (0 too), other
    outcomes when some test had them, in :func:`page_order`'s order for the rest."""
    counts = {outcome: 0 for outcome in COUNTED}
    for test in tests:
        counts[test["outcome"]] = counts.get(test["outcome"], 0) + 1
    others = sorted((o for o in counts if o not in COUNTED), key=lambda o: (outcome_rank(o), o))
    return [(outcome, counts[outcome]) for outcome in (*COUNTED, *others)]


def bound_text(settings: dict[str, Any]) -> str:
    """The bound a campaign judged lengths by, for the summary: ``130``, ``1.06 x optimum``, both
    (``130, 1.06 x optimum``), or ``inf`` (the settings as JSON: an infinite budget is null)."""
    budget, ratio = settings["budget"], settings.get("ratio")
    bounds = [] if budget is None else [f"{budget:g}"]
    if ratio is not None:
        bounds.append(f"{ratio:g} x optimum")
    return ", ".join(bounds) or "inf"


def _row(test: dict[str, Any]) -> tuple[str, ...]:
    drt = [c for c in test["campaigns"] if c["role"] == "main"] or test["campaigns"]
    scenarios = sum(c["scenarios"] for c in drt)
    replays = sum(len(c["replays"]) for c in drt)
    lengths = [length for c in drt if (length := longest_length(c)) is not None]
    longest = f"{max(lengths):.1f}" if lengths else "-"
    failing = next((c for c in drt if c["failure"] is not None), None)
    verdict = "ok" if scenarios + replays else "-"
    if failing is not None:  # the failure reported first, then any other kind reproduced (explore, a batch)
        shown = [r["kind"] for c in drt for r in c["reproductions"] if not r["waived"]]
        verdict = ", ".join(dict.fromkeys([failing["failure"]["kind"], *shown]))
    waived = sum(r["waived"] for c in drt for r in c["reproductions"])
    counts: dict[str, int] = {}
    for c in drt:
        for kind, count in c["accepted_counts"].items():
            counts[kind] = counts.get(kind, 0) + count
    accepted = ", ".join(f"{count} {kind}" for kind, count in sorted(counts.items()))
    unsolvable = sum(c["unsolvable"] for c in drt)
    notes = [f"{waived} waived"] * bool(waived) + [f"{accepted} accepted"] * bool(accepted)
    notes += [f"{unsolvable} unsolvable"] * bool(unsolvable)
    if notes:
        verdict += f" ({', '.join(notes)})"
    if failing is None and test.get("outcome") == "failed":  # an assert after check(), a second check()
        verdict += " (the test failed outside the campaign)"
    if any(c["interrupted"] for c in drt):
        verdict += " (interrupted)"
    elif any(c.get("stopped") for c in drt):
        verdict += " (max_time)"
    obstacles = "-"
    if failing is not None:
        found = len(failing["failure"]["obstacles"])
        minimal = failing["minimal"]
        obstacles = f"{found} -> {len(minimal['obstacles'])}" if minimal is not None else str(found)
    seconds = sum(c["seconds"] for c in drt)  # the test's own campaigns: a comparison's time is in its section
    count = f"{scenarios} + {replays} replayed" if replays else str(scenarios)  # the longest may be a replay's
    judged = f"{longest} / {bound_text(drt[0]['settings'])}"
    ratios = [c["worst_ratio"] for c in drt if c["settings"].get("ratio") is not None and c["worst_ratio"] is not None]
    if ratios:  # a ratio bound: the worst ratio reached says more than a length
        judged += f", worst {ratio_number(max(ratios), drt[0]['settings'].get('ratio'))} x"
    return (test["nodeid"], count, judged, verdict, obstacles, f"{seconds:.2f}s")


def summary_rows(document: dict[str, Any]) -> list[tuple[str, ...]]:
    """The header and one row of text cells per test (the terminal's and the HTML page's)."""
    return [HEADER] + [_row(test) for test in document["tests"]]


def summary_lines(document: dict[str, Any], width: int | None = None) -> list[str]:
    """The table as aligned lines: text left, numbers right. Given the terminal's ``width``, node
    ids too long for it are cut from the left (``...t_nav.py::test_voyage``), down to 40
    characters; a table still wider than the terminal (a ratio budget's cells are long) is printed
    a test a block (:func:`_stacked_lines`)."""
    rows = summary_rows(document)
    widths = [max(len(row[k]) for row in rows) for k in range(len(HEADER))]
    if width is not None:
        others = sum(widths[1:]) + 2 * (len(HEADER) - 1)
        room = max(len(HEADER[0]), 40, width - others)  # a node id stays readable
        if min(widths[0], room) + others > width:  # still wider than the terminal: a test a block
            return _stacked_lines(rows[1:], width)
        if widths[0] > room:
            rows = [rows[0]] + [(_cut_left(row[0], room), *row[1:]) for row in rows[1:]]
            widths[0] = max(len(row[0]) for row in rows)
    right = {1, 2, 5}
    lines = []
    for row in rows:
        cells = [cell.rjust(widths[k]) if k in right else cell.ljust(widths[k]) for k, cell in enumerate(row)]
        lines.append("  ".join(cells).rstrip())
    return lines


def _stacked_lines(rows: list[tuple[str, ...]], width: int) -> list[str]:
    """The table for a terminal narrower than its rows: each test's node id on a line of its own
    (cut from the left when longer than the terminal), then its cells, each after its header,
    indented under it and broken between cells."""
    lines = []
    for row in rows:
        lines.append(_cut_left(row[0], width))
        line = ""
        for cell in (f"{name} {cell}" for name, cell in zip(HEADER[1:], row[1:]) if cell != "-"):
            if line and len(line) + 2 + len(cell) + 1 > width:  # room for "; " before it and ";" after
                lines.append(line + ";")
                line = ""
            line = f"{line}; {cell}" if line else f"    {cell}"
        lines.append(line)
    return lines


def _cut_left(text: str, width: int) -> str:
    return text if len(text) <= width else "..." + text[len(text) - width + 3 :]


def waived_lines(document: dict[str, Any]) -> list[str]:
    """The layouts ``min_fail_rate`` waived, per test: the one that failed most often (the test,
    the kind, the confirmed rate, the replay line), then how many more the report lists."""
    lines = []
    for test in document["tests"]:
        waived = []
        for campaign in test["campaigns"]:
            threshold = f"min_fail_rate {percent(campaign['settings']['min_fail_rate'])}"
            for reproduction in campaign["reproductions"]:
                if reproduction["waived"]:
                    decisive = reproduction["screening"] or reproduction["confirmation"]
                    waived.append((decisive, reproduction, threshold))
        if not waived:
            continue
        decisive, reproduction, threshold = max(waived, key=lambda entry: entry[0]["rate"])  # the first of the most
        rate = rate_text(decisive["failures"], decisive["runs"], "fresh seeds")
        found = f"{reproduction['kind']} in {rate}"
        lines.append(f"waived: {test['nodeid']}: {found} < {threshold}: {reproduction['regression']}")
        if len(waived) > 1:
            lines.append(f"waived: {test['nodeid']}: and {plural(len(waived) - 1, 'more layout')} (in the report)")
    if len(lines) > WAIVED_LINES:
        lines[WAIVED_LINES:] = [f"waived: ... and {len(lines) - WAIVED_LINES} more layouts (in the report)"]
    return lines


def comparison_lines(document: dict[str, Any]) -> list[str]:
    """With ``--drt-compare=random``: each test's A12 of its campaign's path lengths over random
    testing's (of its ratios, length / optimum, for a ``quality="ratio"`` search), then the
    session's of the campaigns' longest paths (the report says more)."""
    from ..strategy_registry import strategy_label

    lines = []
    for test in document["tests"]:
        found = test["comparison"]
        if found is None:  # a side measured no length: no A12, but what random testing found is said
            lines += unmeasured_lines(test) + missed_lines(test)
            continue
        main = next(c for c in test["campaigns"] if c["role"] == "main")
        who = strategy_label(main["strategy"])
        ratios = found.get("ratios")
        if ratios is not None:
            a12, interval, (drt, random) = ratios["a12"], ratios["interval"], ratios["samples"]
            measured = f"{who}'s ratios (length / optimum)"
        else:
            a12, interval, (drt, random) = found["a12_lengths"], found["a12_lengths_interval"], found["samples"]
            measured = f"{who}'s path lengths"
        lines.append(
            f"compared: {test['nodeid']}: {a12_text(a12, interval)} of {measured} over random testing's, "
            f"{drt} and {random} paths{too_few(interval)}"
        )
        lines += missed_lines(test)
    session = document.get("comparison")
    if session is not None and (text := paired_text(session.get("paired"))) is not None:
        lines.append(f"compared: the session: {text}")
    if session is not None and session.get("a12_longest") is not None:
        interval = session["a12_longest_interval"]
        drt, random = session["longest_samples"]
        lines.append(
            f"compared: the session: {a12_text(session['a12_longest'], interval)} of the campaigns' "
            f"longest paths over random testing's, {drt} and {random} campaigns (every test pooled){too_few(interval)}"
        )
    return lines


def unmeasured_lines(test: dict[str, Any]) -> list[str]:
    """For a compared test with no A12 (a side measured no path length): which side, in how many
    scenarios, with its verdicts; nothing for a test that was not compared or whose search did not
    run (a replayed layout failed first: the session's line counts those)."""
    sides = {role: [c for c in test["campaigns"] if c["role"] == role] for role in ("main", "comparison")}
    if not sides["comparison"] or not any(c["scenarios"] for c in sides["main"]):
        return []
    for role, who in (("main", "the search"), ("comparison", "random testing")):
        if not any(lengths_of(c) for c in sides[role]):
            kinds = Counter(kind for c in sides[role] for kind in c["kinds"])
            scenarios = sum(c["scenarios"] for c in sides[role])
            return [
                f"compared: {test['nodeid']}: no A12: {who} measured no path length in "
                f"{plural(scenarios, 'scenario')} ({kind_counts(kinds, 'verdict')})"
            ]
    return []


def missed_lines(test: dict[str, Any]) -> list[str]:
    """What the random-testing comparison found and the test's own campaigns did not: its failures
    of kinds they never failed with, counted by kind, with the line that replays the first (the
    layout as found: comparisons are not shrunk). A test with ``min_fail_rate`` is told that they
    are unconfirmed: each failed on one seed, and the test fails a layout only at its rate (its
    replay line may pass). Empty when there are none."""
    mains = [c for c in test["campaigns"] if c["role"] == "main"]
    own = {f["kind"] for c in mains for f in c["failures"]}
    missed = [
        failure
        for c in test["campaigns"]
        if c["role"] == "comparison"
        for failure in c["failures"]
        if failure["kind"] not in own and not failure["waived"]
    ]
    if not missed:
        return []
    counts = kind_counts(Counter(failure["kind"] for failure in missed))
    first = missed[0]
    rate = max((c["settings"]["min_fail_rate"] for c in mains), default=0.0)
    where = "in the report"
    if rate:
        where += (
            f"; unconfirmed, each on one seed: this test fails a layout only at min_fail_rate {percent(rate)} "
            "of fresh seeds, and the line replays it so"
        )
    return [
        f"compared: {test['nodeid']}: random testing found {counts} the search did not ({where}); "
        f"the first: {regression_line(first['obstacles'], first['seed'])}"
    ]


def paired_text(paired: dict[str, int] | None) -> str | None:
    """The session's test-by-test count (:func:`~pytest_drt.report.data.session_comparison`), when
    more than one test was compared."""
    if not paired or sum(paired.values()) < 2:
        return None
    compared = paired["longer"] + paired["shorter"] + paired["same"]
    text = (
        f"the search went further than random testing (longest path, or largest ratio) in {paired['longer']} of"
        f" {compared} tests ({paired['shorter']} less far, {paired['same']} as far)"
    )
    if paired["too_few"]:
        text += f"; {plural(paired['too_few'], 'test')} with too few paths to compare"
    if paired["not_searched"]:
        not_run = "not compared (a replayed layout failed, so the search did not run)"
        text += f"; {plural(paired['not_searched'], 'test')} {not_run}"
    return text


def a12_text(a12: float, interval: list[float] | None) -> str:
    """``A12 0.78 (0.69-0.87)``; without its interval ``A12 0.78``."""
    return f"A12 {a12:.2f}" + ("" if interval is None else f" ({interval[0]:.2f}-{interval[1]:.2f})")


def too_few(interval: list[float] | None) -> str:
    """What a comparison line says when its A12 has no interval (:data:`INTERVAL_SAMPLES`)."""
    from .data import INTERVAL_SAMPLES

    return "" if interval is not None else f" (too few for an interval: {INTERVAL_SAMPLES} a side needed)"


def replay_lines(document: dict[str, Any]) -> list[str]:
    """One line per test whose replayed layouts (``drt_example`` markers, saved failures) all passed:
    a pasted regression line that now passes says so."""
    lines = []
    for test in document["tests"]:
        replays = [
            replay for campaign in test["campaigns"] if campaign["role"] == "main" for replay in campaign["replays"]
        ]
        if replays and not any(replay["failed"] for replay in replays):
            kinds = sorted({replay["origin"] for replay in replays})
            named = " and ".join("saved failure" if kind == "database" else kind for kind in kinds)
            lines.append(f"replayed: {test['nodeid']}: {plural(len(replays), 'layout')} ({named}): passes")
    return lines
