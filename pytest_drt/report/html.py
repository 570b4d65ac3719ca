"""The HTML report: one self-contained page (inline CSS, plots as data: URIs, no fetches).

A small inline script adds copy buttons, a verdict filter for the failure tables and unfolds a
folded section the address points at; the page reads the same without it. Passed tests are folded
(``<details>``), every section links back to the summary table.

What failed comes first: the counts of outcomes above the summary table, failed tests' rows (marked)
and sections before interrupted and passed ones, and in a failing test's section its failures (why,
the regression line, the rerun command, the maps) before the plots and statistics. A comparison
campaign (``--drt-compare=random``) is shown as random testing beside the test: its failures are
listed, never offered as the test's regression line.
"""

from __future__ import annotations

import re
from html import escape
from typing import Any

from ..oracle import COLLISIONS_COUNTED
from ..settings import SETTINGS, STRATEGY_SETTINGS, Number, Whole
from ..strategy_registry import strategies, strategy_label
from ..wording import (
    collisions_text,
    confirmation_brief,
    kind_counts,
    percent,
    plural,
    rate_text,
    ratio_number,
    regression_label,
    regression_line,
    rerun_fallback,
    rerun_note,
    says_where_it_failed,
    shrinking_brief,
    where_brief,
)
from . import plots
from .data import INTERVAL_SAMPLES
from .summary import bound_text, outcome_counts, page_order, paired_text, summary_rows

FAILURE_ROWS = 500
"""At most this many rows in a campaign's table of every failure (the JSON has them all)."""
OPEN_ROWS = 10
"""A table of every failure with at most this many rows is unfolded."""
REPLAY_CELLS = 100
"""The table of every failure gives the replay line of a layout with at most this many obstacles."""
REGRESSION_CELLS = 1_000
"""A failure's regression line is on the page for a layout of at most this many obstacles (a longer
one, tens of kB, is in the JSON report)."""
SHOWN_DETAIL = 300
"""Characters of a verdict's detail in the table of every failure (the failure's own block has it whole)."""

STYLE = """
body { font: 14px/1.45 system-ui, -apple-system, "Segoe UI", sans-serif; margin: 0 auto; max-width: 1200px;
       padding: 1.5em; color: #1d232a; background: #fbfbfc; }
h1 { font-size: 1.6em; margin: 0 0 .2em; }
h2 { font-size: 1.15em; margin: 0; word-break: break-all; display: inline; }
h3 { font-size: 1em; margin: 1.2em 0 .4em; color: #444; }
h4 { font-size: .95em; margin: .2em 0 .4em; }
table { border-collapse: collapse; margin: .4em 0; font-size: .92em; }
th, td { border-bottom: 1px solid #e1e4e8; padding: .25em .7em; text-align: left; vertical-align: top; }
td.num, th.num { text-align: right; font-variant-numeric: tabular-nums; }
section.test { background: #fff; border: 1px solid #e1e4e8; border-radius: 8px; padding: 1em 1.2em; margin: 1.2em 0; }
section.test > details > summary { list-style-position: outside; margin-left: 1em; }
a.back { float: right; font-size: .85em; }
.badge { display: inline-block; padding: .05em .6em; border-radius: 1em; font-size: .85em; font-weight: 600;
         color: #fff; margin-left: .5em; vertical-align: middle; }
.passed { background: #2e7d32; } .failed { background: #c62828; } .error, .interrupted { background: #ef6c00; }
.skipped { background: #757575; }
.plots { display: flex; flex-wrap: wrap; gap: .8em; align-items: flex-start; }
.plots figure { margin: 0; } .plots img { max-width: 100%; }
details { margin: .4em 0; } summary { cursor: pointer; color: #444; }
figure { display: table; }
figcaption { display: table-caption; caption-side: top; font-size: .85em; color: #444; padding-bottom: .2em; }
code, pre { font-family: ui-monospace, "SFMono-Regular", Menlo, monospace; font-size: .88em; }
pre { background: #f4f5f7; padding: .6em; border-radius: 4px; overflow-x: auto; white-space: pre-wrap;
      word-break: break-all; margin: .2em 0 .6em; }
pre.log { max-height: 24em; overflow-y: auto; }
.copyable { position: relative; } .copyable pre { padding-right: 4.5em; }
button.copy { position: absolute; right: .3em; top: .3em; font-size: .8em; cursor: pointer; }
div.failure { border-left: 4px solid #c62828; padding: .2em 0 .2em 1em; margin: 1em 0; }
div.failure.waived { border-left-color: #9e9e9e; }
p.meta { color: #555; margin: .2em 0 1em; }
p.label { margin: .5em 0 0; font-size: .9em; color: #444; }
table.failures td { font-size: .9em; } table.failures code { word-break: break-all; }
label.filter { font-size: .9em; color: #444; }
p.counts { font-size: 1.1em; margin: .6em 0 .3em; }
p.counts span { font-weight: 600; } p.counts .n-failed { color: #c62828; }
p.counts .n-interrupted { color: #ef6c00; } p.counts .n-passed { color: #2e7d32; }
p.counts .none { color: #777; font-weight: 400; }
#summary .badge { margin-left: 0; }
#summary tr.row-failed td { background: #fdecea; }
#summary tr.row-failed td:first-child { box-shadow: inset 5px 0 0 #c62828; padding-left: 1em; }
#summary tr.row-interrupted td:first-child { box-shadow: inset 5px 0 0 #ef6c00; padding-left: 1em; }
div.comparison { border-left: 4px solid #9e9e9e; padding: .1em 0 .1em 1em; margin: 1.2em 0; }
div.comparison > h3 { margin-top: .3em; }
p.note { color: #555; font-size: .9em; margin: .3em 0; }
"""

SCRIPT = """
(function () {
  "use strict";
  function unfold() {
    var id = decodeURIComponent(window.location.hash.slice(1));
    var node = id ? document.getElementById(id) : null;
    if (node && node.matches("section.test")) { node.querySelector("details").open = true; }
    for (; node; node = node.parentElement) { if (node.tagName === "DETAILS") { node.open = true; } }
  }
  function select(node) {
    var range = document.createRange();
    range.selectNodeContents(node);
    var chosen = window.getSelection();
    chosen.removeAllRanges();
    chosen.addRange(range);
  }
  document.querySelectorAll(".copyable").forEach(function (box) {
    var pre = box.querySelector("pre");
    var button = document.createElement("button");
    button.type = "button";
    button.className = "copy";
    button.textContent = "copy";
    function said(text) {
      button.textContent = text;
      window.setTimeout(function () { button.textContent = "copy"; }, 1500);
    }
    button.addEventListener("click", function () {
      var text = pre.textContent;
      if (navigator.clipboard && window.isSecureContext) {
        navigator.clipboard.writeText(text).then(function () { said("copied"); },
          function () { select(pre); said("Ctrl+C"); });
      } else {
        select(pre);
        said("Ctrl+C");
      }
    });
    box.appendChild(button);
  });
  document.querySelectorAll("table.failures").forEach(function (table) {
    var rows = Array.prototype.slice.call(table.querySelectorAll("tr[data-kind]"));
    var kinds = [];
    rows.forEach(function (row) { if (kinds.indexOf(row.dataset.kind) < 0) { kinds.push(row.dataset.kind); } });
    if (kinds.length < 2) { return; }
    var menu = document.createElement("select");
    ["every verdict"].concat(kinds).forEach(function (kind, index) {
      var option = document.createElement("option");
      option.value = index ? kind : "";
      option.textContent = kind;
      menu.appendChild(option);
    });
    menu.addEventListener("change", function () {
      rows.forEach(function (row) { row.hidden = menu.value !== "" && row.dataset.kind !== menu.value; });
    });
    var label = document.createElement("label");
    label.className = "filter";
    label.textContent = "show: ";
    label.appendChild(menu);
    table.parentNode.insertBefore(label, table);
  });
  window.addEventListener("hashchange", unfold);
  unfold();
})();
"""


def anchor(nodeid: str) -> str:
    return "test-" + re.sub(r"[^A-Za-z0-9]+", "-", nodeid).strip("-")


def _counts_line(tests: list[dict[str, Any]]) -> str:
    """How many tests failed, passed and were interrupted (and had any other outcome), above the summary."""
    counts = [
        f'<span class="n-{escape(outcome)}{"" if count else " none"}">{count} {escape(outcome)}</span>'
        for outcome, count in outcome_counts(tests)
    ]
    return f'<p class="counts" id="counts">{", ".join(counts)}</p>'


def _summary_table(document: dict[str, Any]) -> str:
    """One row per test, failed first (then interrupted, then passed), with its outcome as a badge;
    a failing row is marked (``row-failed``: a red left edge)."""
    tests = page_order(document["tests"])
    rows = summary_rows({"tests": tests})
    numeric = {1, 2, 5}

    def cell(tag: str, column: int, text: str) -> str:
        return f"<{tag}{' class=num' if column in numeric else ''}>{text}</{tag}>"

    header = "".join(cell("th", k, escape(title)) for k, title in enumerate(rows[0]))
    header = header.replace("</th>", "</th><th>outcome</th>", 1)
    body = []
    for test, row in zip(tests, rows[1:]):
        outcome = escape(test["outcome"])
        link = f'<a href="#{anchor(test["nodeid"])}">{escape(row[0])}</a>'
        badge = f'<td><span class="badge {outcome}">{outcome.upper()}</span></td>'
        cells = [cell("td", 0, link), badge] + [cell("td", k, escape(v)) for k, v in enumerate(row[1:], start=1)]
        body.append(f'<tr class="row-{outcome}" data-outcome="{outcome}">' + "".join(cells) + "</tr>")
    return f"<table id=summary><tr>{header}</tr>{''.join(body)}</table>"


def setting_text(name: str, value: Any) -> str:
    """A setting's value as the page shows it: JSON's null is ``inf`` for a setting where it stands
    for infinity (budget, timeout, max_time, shrink_time), ``default`` for a whole number whose
    default is the strategy's (batch), else ``none`` (ratio: off)."""
    if value is not None:
        return str(value)
    rule = SETTINGS[name].rule if name in SETTINGS else None
    if isinstance(rule, Number) and rule.infinite:
        return "inf"
    if isinstance(rule, Whole) and rule.none:
        return "default"
    return "none"


def unread_parameters(campaign: dict[str, Any]) -> list[str]:
    """The strategy parameters the campaign's strategy does not read (none known for a strategy
    that is not registered here: then every setting is shown)."""
    entry = strategies().get(campaign["strategy"])
    if entry is None:
        return []
    return sorted(name for name in STRATEGY_SETTINGS & set(campaign["settings"]) if name not in entry.parameters)


def _settings_table(campaign: dict[str, Any]) -> str:
    """The campaign's settings, without the strategy parameters its strategy does not read."""
    unread = unread_parameters(campaign)
    cells = [
        f"<tr><th>{escape(key)}</th><td><code>{escape(setting_text(key, value))}</code></td></tr>"
        for key, value in campaign["settings"].items()
        if key not in unread
    ]
    table = f"<table class=settings>{''.join(cells)}</table>"
    if unread:
        table += (
            f'<p class="note">Not shown: {escape(", ".join(unread))} (strategy '
            f"{escape(campaign['strategy'])} does not read them).</p>"
        )
    return table


def _rows(facts: list[tuple[str, str]]) -> str:
    """A two-column table of already escaped HTML."""
    return "<table>" + "".join(f"<tr><th>{name}</th><td>{value}</td></tr>" for name, value in facts) + "</table>"


def _kind_and_length(scenario: dict[str, Any]) -> str:
    """``budget, length 231.2``; a verdict without a path alone (``no_path``, not ``no_path, no path``)."""
    if scenario["length"] is None:
        return str(scenario["kind"])
    return f"{scenario['kind']}, length {scenario['length']:.1f}"


def _campaign_facts(campaign: dict[str, Any]) -> str:
    counts = ", ".join(f"{kind}: {count}" for kind, count in sorted(campaign["failure_counts"].items())) or "none"
    facts = [
        ("campaign", f"{campaign['label']} (strategy {campaign['strategy']}, seed {campaign['seed']})"),
        ("scenarios", str(campaign["scenarios"]) + (" (interrupted)" if campaign["interrupted"] else "")),
        ("replayed layouts", str(len(campaign["replays"]))),
        ("failures by verdict", counts),
        ("planner time", f"{campaign['planner_seconds']:.3f} s"),
        ("plugin time", f"{campaign['plugin_seconds']:.3f} s (sampling, oracle, profile updates, bookkeeping)"),
    ]
    longest, worst = campaign["longest"], campaign["worst"]
    if longest is not None:
        facts.append(("longest path", f"{longest['length']:.1f} at {where_brief(longest)}"))
    if worst is not None:
        facts.append(("worst scenario (lowest quality)", f"{where_brief(worst)}: {_kind_and_length(worst)}"))
    accepted = campaign["accepted_counts"]
    if accepted:
        facts.append(("accepted (not in fail_on)", kind_counts(accepted, "verdict")))
    if campaign["unsolvable"]:
        robot = campaign["settings"]["robot_radius"]
        facts.append(
            ("no path exists (unsolvable)", f"{campaign['unsolvable']} layouts, for a robot of radius {robot:g}")
        )
    return _rows([(escape(name), escape(value)) for name, value in facts])


def _scenario_title(name: str, scenario: dict[str, Any]) -> str:
    title = f"{name}: {where_brief(scenario)}, {_kind_and_length(scenario)}, "
    title += plural(len(scenario["obstacles"]), "obstacle")
    points = scenario.get("path_points")
    if scenario["path"] and points is not None and points > len(scenario["path"]):
        title += f"\n(path drawn with {len(scenario['path'])} of its {points} points)"
    return title


def _key(scenario: dict[str, Any] | None) -> tuple[Any, ...] | None:
    """What tells scenarios of a campaign apart (a shrunk layout is never one of the search's)."""
    if scenario is None:
        return None
    return (scenario["origin"], scenario.get("chain", 0), scenario["iteration"], len(scenario["obstacles"]))


def _figure(uri: str, alt: str, caption: str = "") -> str:
    text = f"<figcaption>{escape(caption)}</figcaption>" if caption else ""
    return f'<figure><img src="{uri}" alt="{escape(alt)}">{text}</figure>'


def _copyable(text: str) -> str:
    return f'<div class="copyable"><pre><code>{escape(text)}</code></pre></div>'


def _rerun(campaign: dict[str, Any]) -> str:
    """The campaign's rerun command; for falsify() (no command known), how to call it again."""
    return str(campaign.get("rerun") or rerun_fallback(campaign["settings"], campaign["seed"]))


class Drawer:
    """Draws a campaign's scenarios, each once: a scenario that is also the longest path or the
    worst scenario says so in its drawing's name."""

    def __init__(self, campaign: dict[str, Any]) -> None:
        self.campaign = campaign
        self.budget = campaign["settings"]["budget"]
        self.also: dict[tuple[Any, ...], list[str]] = {}
        worst, longest = campaign["worst"], campaign["longest"]
        for name, scenario in (("the worst scenario", worst), ("the longest path", longest)):
            key = _key(scenario)
            if key is not None:
                self.also.setdefault(key, []).append(name)
        self.drawn: set[tuple[Any, ...] | None] = set()

    def draw(self, name: str, scenario: dict[str, Any], note: str = "") -> str:
        key = _key(scenario)
        also = self.also.get(key, []) if key is not None and scenario["origin"] != "shrink" else []
        if also:
            name += " (also " + " and ".join(also) + ")"
        self.drawn.add(key)
        return self._plain(name, scenario, note)

    def rest(self) -> list[str]:
        """The longest path and the worst scenario, unless a failure's drawing showed them."""
        campaign = self.campaign
        longest, worst = campaign["longest"], campaign["worst"]
        figures = []
        if worst is not None and _key(worst) not in self.drawn:
            name = "worst scenario (lowest quality)"
            if _key(longest) == _key(worst):
                name = "longest path and worst scenario"
            self.drawn.add(_key(worst))
            figures.append(self._plain(name, worst))
        if longest is not None and _key(longest) not in self.drawn:
            self.drawn.add(_key(longest))
            figures.append(self._plain("longest path", longest))
        return figures

    def _plain(self, name: str, scenario: dict[str, Any], note: str = "") -> str:
        title = _scenario_title(name, scenario)
        caption = title + (f" ({note})" if note else "")
        robot = self.campaign["settings"]["robot_radius"]
        return _figure(plots.scenario_plot(scenario, self.campaign["geometry"], self.budget, robot), caption, caption)


def same_layout(first: dict[str, Any], second: dict[str, Any]) -> bool:
    """Whether two scenarios are one layout run with one planner seed (their maps would be the same)."""
    cells = sorted(tuple(cell) for cell in first["obstacles"]) == sorted(tuple(cell) for cell in second["obstacles"])
    return cells and first["seed"] == second["seed"]


def _failure_block(
    campaign: dict[str, Any], reproduction: dict[str, Any] | None, failure: dict[str, Any], title: str, drawer: Drawer
) -> str:
    """One failure: why, where, its length against the budget, its rates, how it was shrunk, the
    regression line and the rerun command (with copy buttons), the planner's traceback and output,
    the map as found and the map of the layout the regression line replays (one map when the
    minimal layout is the layout as found)."""
    facts = [("why", escape(failure["detail"]) or "-")]
    if (collided := collisions_text(failure, COLLISIONS_COUNTED)) is not None:
        facts.append(("collisions", escape(collided)))
    facts.append(
        ("where", escape(where_brief(failure)) + f", planner seed {failure['seed']}, campaign seed {campaign['seed']}")
    )
    if failure["length"] is not None:
        straight = campaign["geometry"]["straight_line"]
        bound = bound_text(campaign["settings"])  # a ratio test's bound, not "budget inf"
        facts.append(("length", escape(f"{failure['length']:.4f} (bound {bound}, straight line {straight:.1f})")))
    if failure.get("optimum") is not None:
        robot = campaign["settings"]["robot_radius"]
        best = f"{failure['optimum']:.4f} for a robot of radius {robot:g}"
        if failure.get("ratio") is not None:
            best += f"; this path is {ratio_number(failure['ratio'], campaign['settings'].get('ratio'))} x it"
        facts.append(("shortest path", escape(best)))
    rate = failure["rate"]
    if rate is not None and rate["runs"] > 1:
        facts.append(
            ("trials", escape(f"{failure['kind']} in " + rate_text(rate["failures"], rate["runs"], "trial seeds")))
        )
    minimal = None if reproduction is None else reproduction["minimal"]
    if reproduction is not None:
        facts.append(("shrinking", escape("; ".join(shrinking_brief(reproduction)))))
        if minimal is not None:
            facts += _minimal_facts(minimal, failure)
        confirmed = confirmation_brief(reproduction)
        unconfirmed = "not confirmed" + (" (confirm=0)" if campaign["settings"].get("confirm") == 0 else "")
        facts.append(("failure rate", escape("; ".join(confirmed)) if confirmed else unconfirmed))
    parts = [
        f'<div class="failure{" waived" if reproduction and reproduction["waived"] else ""}">',
        f"<h3>{escape(title)}</h3>",
    ]
    parts.append(_rows(facts))
    if reproduction is not None:
        cells, label = len(reproduction["obstacles"]), f"regression line ({regression_label(reproduction)}):"
        regression = str(reproduction["regression"])
    else:
        cells, label = len(failure["obstacles"]), "replays it (not shrunk yet):"
        regression = regression_line(tuple((i, j) for i, j in failure["obstacles"]), failure["seed"])
    if cells <= REGRESSION_CELLS:
        parts.append(f'<p class="label">{label}</p>' + _copyable(regression))
    else:
        parts.append(f'<p class="label">{label} {cells} obstacles: too long for the page, in the JSON report.</p>')
    note = rerun_note(failure)
    parts.append(f'<p class="label">rerun{f" ({escape(note)})" if note else ""}:</p>' + _copyable(_rerun(campaign)))
    texts = [("", failure)]
    if minimal is not None:  # only what differs from the failure's
        texts.append(
            (
                " (minimal layout)",
                {
                    "seed": minimal["seed"],
                    **{key: None if minimal[key] == failure[key] else minimal[key] for key in ("traceback", "output")},
                },
            )
        )
    for which, scenario in texts:
        if scenario["traceback"]:
            parts.append(
                f"<details open><summary>planner traceback{which}</summary>"
                f'<pre class="log">{escape(scenario["traceback"])}</pre></details>'
            )
        if scenario["output"]:
            parts.append(
                f"<details><summary>planner output{which} (the last lines, trial seed {scenario['seed']})</summary>"
                f'<pre class="log">{escape(scenario["output"])}</pre></details>'
            )
    replayed = (
        minimal is not None
        and reproduction is not None
        and [list(cell) for cell in reproduction["obstacles"]] == minimal["obstacles"]
    )
    name = f"{title.split(':')[0].lower()} as found"
    if minimal is not None and same_layout(minimal, failure):  # shrinking removed nothing: one map
        found_note = "minimal: the layout as found" + ("; the layout the regression line replays" if replayed else "")
        figures = [drawer.draw(name, failure, found_note)]
        parts.append('<p class="label minimal-same">minimal: the layout as found (drawn once).</p>')
    else:
        found_note = "" if replayed or reproduction is None else "the layout the regression line replays"
        figures = [drawer.draw(name, failure, found_note)]
        if minimal is not None:
            note = "the layout the regression line replays" if replayed else "not replayed: it fails less often"
            figures.append(drawer.draw("minimal reproduction", minimal, note))
    parts.append('<div class="plots">' + "".join(figures) + "</div></div>")
    return "\n".join(parts)


def _minimal_facts(minimal: dict[str, Any], failure: dict[str, Any]) -> list[tuple[str, str]]:
    """What a failure block adds of its minimal layout: why, when it says where and differs from the
    layout as found's; how many segments collide; for no_path, the path that exists; the note on a
    blocked end cell."""
    facts = []
    if says_where_it_failed(minimal, failure):
        facts.append(("minimal why", escape(minimal["detail"])))
    if (collided := collisions_text(minimal, COLLISIONS_COUNTED)) is not None:
        facts.append(("minimal collisions", escape(collided)))
    if minimal["kind"] == "no_path":
        facts.append(("minimal verdict", escape(minimal["detail"])))  # the length of the path that exists
    if minimal["end_cell_note"]:
        facts.append(("note", escape(minimal["end_cell_note"])))
    return facts


def _failures_table(campaign: dict[str, Any]) -> str:
    """Every failing scenario of the campaign, one row each, with a replay line for small layouts
    (not for a comparison campaign's: they are random testing's, not the test's regression lines)."""
    failures = campaign.get("failures") or []
    if not failures:
        return ""
    replays = campaign["role"] != "comparison"
    columns = [
        ("scenario", False),
        ("kind", False),
        ("length", True),
        ("obstacles", True),
        ("seed", True),
        ("failing trials", True),
        ("why", False),
    ] + [("replay", False)] * replays
    header = "".join(f"<th{' class=num' if numeric else ''}>{name}</th>" for name, numeric in columns)
    rows = []
    for entry in failures[:FAILURE_ROWS]:
        length = "-" if entry["length"] is None else f"{entry['length']:.1f}"
        if entry.get("ratio") is not None:
            length += f" ({ratio_number(entry['ratio'], campaign['settings'].get('ratio'))} x)"
        rate = entry["rate"]
        detail = entry["detail"]
        detail = detail if len(detail) <= SHOWN_DETAIL else detail[:SHOWN_DETAIL] + " ..."
        obstacles = entry["obstacles"]
        if not replays:
            replay = ""
        elif len(obstacles) <= REPLAY_CELLS:
            replay = f"<code>{escape(regression_line(tuple((i, j) for i, j in obstacles), entry['seed']))}</code>"
        else:
            replay = "in the JSON report"
        where = where_brief(entry) + (" (waived)" if entry["waived"] else "")
        deep = "" if entry.get("depth") is None else f" by {entry['depth']:.3g}"  # its deepest segment's
        cells = [
            f"<td>{escape(where)}</td>",
            f"<td>{escape(entry['kind'] + deep)}</td>",
            f"<td class=num>{length}</td>",
            f"<td class=num>{len(obstacles)}</td>",
            f"<td class=num>{entry['seed']}</td>",
            f"<td class=num>{rate['failures']}/{rate['runs']}</td>",
            f"<td>{escape(detail)}</td>",
        ] + [f"<td>{replay}</td>"] * replays
        rows.append(f'<tr data-kind="{escape(entry["kind"])}">' + "".join(cells) + "</tr>")
    more = len(failures) - FAILURE_ROWS
    tail = f"<p>... and {more} more failures (in the JSON report).</p>" if more > 0 else ""
    opened = " open" if len(failures) <= OPEN_ROWS else ""
    counts = ", ".join(f"{kind}: {count}" for kind, count in sorted(campaign["failure_counts"].items()))
    summary = f"every failure{'' if replays else ' of random testing'}: {len(failures)} ({counts})"
    return (
        f"<details{opened}><summary>{escape(summary)}</summary>"
        f'<table class="failures"><tr>{header}</tr>{"".join(rows)}</table>{tail}</details>'
    )


def _waived_table(waived: list[dict[str, Any]]) -> str:
    rows = [
        f"<tr><td>{escape(r['kind'])}</td><td>{escape('; '.join(shrinking_brief(r) + confirmation_brief(r)))}</td>"
        f"<td><code>{escape(r['regression'])}</code></td></tr>"
        for r in waived
    ]
    summary = f"{len(waived)} layout{'s' if len(waived) != 1 else ''} waived by min_fail_rate"
    return (
        f"<details><summary>{summary}</summary><table><tr><th>kind</th><th>rate</th><th>replay</th></tr>"
        f"{''.join(rows)}</table></details>"
    )


def _failure_blocks(campaign: dict[str, Any], drawer: Drawer, prefix: str = "") -> list[str]:
    """The campaign's failures, each in its block (:func:`_failure_block`): its reproductions that
    were not waived, else the failure still being shrunk when the run stopped. None for a
    comparison campaign: its failures are random testing's, listed in its table of every failure."""
    if campaign["role"] == "comparison":
        return []
    reported = [r for r in campaign["reproductions"] if not r["waived"]]
    blocks = []
    for index, reproduction in enumerate(reported):
        failure = reproduction["failure"]
        count = f" {index + 1} of {len(reported)}" if len(reported) > 1 else ""
        title = f"{prefix}Failure{count}: {failure['kind']} at {where_brief(failure)}"
        blocks.append(_failure_block(campaign, reproduction, failure, title, drawer))
    if not reported and campaign["failure"] is not None:  # still being shrunk when the run stopped
        failure = campaign["failure"]
        title = f"{prefix}Failure: {failure['kind']} at {where_brief(failure)}"
        blocks.append(_failure_block(campaign, None, failure, title, drawer))
    return blocks


def _campaign_section(campaign: dict[str, Any], drawer: Drawer, failures_above: bool) -> str:
    """A campaign's facts, settings, waived layouts, table of every failure, its longest path and
    worst scenario (unless a failure's map showed them) and its profile; the rerun command when no
    failure block above (``failures_above``) gave it. A comparison campaign is labelled as random testing beside
    the test and offers no regression line or rerun command."""
    comparison = campaign["role"] == "comparison"
    if comparison:
        title = f"Campaign {campaign['label']}: random-testing comparison, not the test's campaign"
    else:
        title = f"Campaign {campaign['label']}"
    parts = [f"<h3>{escape(title)}</h3>"]
    if comparison:
        parts.append(
            '<p class="note">Pure random testing of as many scenarios, from its own seeds, run beside the '
            "test (--drt-compare=random) to compare with; it never changes the test's outcome, and its "
            "failures are listed, not offered as the test's regression lines.</p>"
        )
    parts.append(_campaign_facts(campaign))
    parts.append(f"<details><summary>settings</summary>{_settings_table(campaign)}</details>")
    waived = [r for r in campaign["reproductions"] if r["waived"]]
    if not comparison and not failures_above:
        parts.append('<p class="label">rerun:</p>' + _copyable(_rerun(campaign)))
    if waived and not comparison:
        parts.append(_waived_table(waived))
    parts.append(_failures_table(campaign))
    rest = drawer.rest()
    if rest:
        parts.append('<div class="plots">' + "".join(rest) + "</div>")
    if campaign["strategy"] == "random":
        parts.append(f"<p>Pure random testing: X stays at {campaign['settings']['initial']:g} in every cell.</p>")
    elif campaign["scenarios"] and campaign["profiles"]:
        profile = plots.profile_plot(campaign["profiles"], campaign["scenarios"], campaign["geometry"])
        parts.append('<div class="plots">' + _figure(profile, "test profile X") + "</div>")
    body = "\n".join(part for part in parts if part)
    return f'<div class="comparison">{body}</div>' if comparison else body


A12_WORDS = {
    "lengths": ("path lengths", "path", "paths", "longer", "as long"),
    "ratios": ("ratios (length / optimum)", "ratio", "ratios", "larger", "as large"),
}
"""How an A12 paragraph names what it compares: the measure, one of it, several, more of it, the same."""


def _a12_text(comparison: dict[str, Any], who: str = "DRT") -> str:
    """A12 of the lengths in plain words, with its bootstrap interval and what it rests on (and,
    before it, of the ratios for a ``quality="ratio"`` search); ``who`` names the campaign compared
    with random testing (its strategy's title)."""
    who = escape(who)
    resamples = comparison["resamples"]
    lengths = _a12_paragraph(
        who,
        "lengths",
        (comparison["a12_lengths"], comparison["a12_lengths_interval"], comparison["samples"]),
        (comparison["longer"], comparison["ties"]),
        resamples,
    )
    ratios = comparison.get("ratios")
    if ratios is None:
        return lengths
    found = (ratios["a12"], ratios["interval"], ratios["samples"])
    lead = "<p>The search ranks layouts by that ratio (quality=&quot;ratio&quot;). Of its path lengths:</p>"
    return _a12_paragraph(who, "ratios", found, (ratios["larger"], ratios["ties"]), resamples) + lead + lengths


def _a12_paragraph(
    who: str,
    words: str,
    found: tuple[float, list[float] | None, list[int]],
    pairs: tuple[float, float],
    resamples: int,
) -> str:
    """One A12 in plain words (``words``: a key of :data:`A12_WORDS`): ``found`` is the A12, its
    interval (None: too few values) and the sample sizes; ``pairs`` the fractions of pairs where
    ``who``'s value was the larger and where both were equal."""
    measure, one, several, more, same = A12_WORDS[words]
    a12, interval, (m, n) = found
    above, ties = pairs
    if ties:
        plain = (
            f"{who}'s {one} was {more} in {percent(above)} of the pairs and {same} in {percent(ties)}: counting "
            f"ties as half, {who}'s {several} were {more} than random testing's in {percent(a12)} of pairs"
        )
    else:
        plain = f"{who}'s {several} were {more} than random testing's in {percent(a12)} of pairs"
    if interval is None:
        bounds, resampled = f"no interval: fewer than {INTERVAL_SAMPLES} a side", ""
    else:
        bounds = f"95 % bootstrap interval {interval[0]:.2f}-{interval[1]:.2f}"
        resampled = f" The interval comes from resampling each side's scenarios {resamples} times."
    return (
        f"<p>Vargha-Delaney A12 of {who}'s {measure} over random testing's: <b>{a12:.2f}</b> ({bounds}). {plain} "
        f"(each of {who}'s {m} {measure} against each of random testing's {n}; 0.5 means no difference, above 0.5 "
        f"{who}'s {several} are {more}).{resampled}</p>"
    )


def _test_section(test: dict[str, Any]) -> str:
    """A test: first its campaigns' failures (why, regression line, rerun command, maps), then the
    path lengths, the A12 and each campaign's facts, settings and profile."""
    campaigns = test["campaigns"]
    outcome = test["outcome"]
    folded = outcome == "passed"
    parts = [
        f'<section class="test" id="{anchor(test["nodeid"])}" data-nodeid="{escape(test["nodeid"])}"'
        f' data-outcome="{escape(outcome)}">',
        '<a class="back" href="#summary">back to summary</a>',
        f"<details{'' if folded else ' open'}><summary><h2>{escape(test['nodeid'])}</h2>"
        f'<span class="badge {escape(outcome)}">{escape(outcome)}</span></summary>',
    ]
    drt = [c for c in campaigns if c["role"] == "main"]
    main = drt[0] if drt else campaigns[0]
    budget = main["settings"]["budget"]
    drawers = [Drawer(campaign) for campaign in campaigns]
    hoisted = []
    for campaign, drawer in zip(campaigns, drawers):
        prefix = f"Campaign {campaign['label']}: " if len(drt) > 1 else ""
        blocks = _failure_blocks(campaign, drawer, prefix)
        hoisted.append(bool(blocks))
        parts += blocks
    ratio = main["settings"].get("ratio")  # a ratio test's plot is of length / optimum
    heading, caption = (
        ("Path length / optimum", "path lengths / optimum") if ratio is not None else ("Path length", "path lengths")
    )
    parts.append(f"<h3>{heading} per scenario</h3>")
    if any(campaign["scenarios"] for campaign in campaigns):
        plot = plots.lengths_plot(campaigns, budget, ratio)
        parts.append('<div class="plots">' + _figure(plot, caption) + "</div>")
    else:
        parts.append("<p>The search did not run: a replayed layout failed first.</p>")
    if test["comparison"]:
        parts.append(_a12_text(test["comparison"], strategy_label(main["strategy"])))
    elif any(campaign["role"] == "comparison" for campaign in campaigns):
        parts.append("<p>No A12: one of the campaigns measured no path length.</p>")
    for campaign, drawer, shown in zip(campaigns, drawers, hoisted):
        parts.append(_campaign_section(campaign, drawer, shown))
    parts.append("</details></section>")
    return "\n".join(parts)


def _session_comparison(document: dict[str, Any]) -> str:
    comparison = document["comparison"]
    if not comparison or comparison.get("a12_longest") is None:
        return ""
    pairs = comparison["campaigns"][0]
    interval = comparison["a12_longest_interval"]
    m, n = comparison["longest_samples"]
    bounds = (
        f"no interval: fewer than {INTERVAL_SAMPLES} campaigns a side"
        if interval is None
        else f"95 % bootstrap interval {interval[0]:.2f}-{interval[1]:.2f}"
    )
    paired = paired_text(comparison.get("paired"))
    tested = "" if paired is None else f"<p>Test by test, {escape(paired)}.</p>"
    return tested + (
        f"<p>Across {pairs} campaign pairs, A12 of the searching campaigns' longest paths over random testing's: "
        f"<b>{comparison['a12_longest']:.2f}</b> ({bounds}, over {m} and {n} "
        f"campaigns): in {percent(comparison['a12_longest'])} of campaign pairs the searching campaign's longest "
        "path was the longer, ties counting half. It pools every drt test of the session, whatever its planner "
        "or budget.</p>"
    )


def render(document: dict[str, Any]) -> str:
    """The report page for ``document`` (see :mod:`pytest_drt.report.data`)."""
    tests = document["tests"]
    head = (
        f"pytest-drt {escape(document['pytest_drt'])}, base seed {document['base_seed']}, "
        f"{len(tests)} drt test{'s' if len(tests) != 1 else ''}"
        + (
            " &mdash; the run was interrupted: finished tests, and what the stopped one found"
            if document["interrupted"]
            else ""
        )
        + (" (passed tests are folded: click to unfold)" if any(t["outcome"] == "passed" for t in tests) else "")
    )
    body = "\n".join(map(_test_section, page_order(tests))) if tests else "<p id=summary>No drt test ran.</p>"
    return (
        "<!DOCTYPE html>\n<html lang=en><head><meta charset=utf-8>"
        "<meta name=viewport content='width=device-width, initial-scale=1'>"
        f"<title>pytest-drt report</title><style>{STYLE}</style></head><body>"
        f"<h1>pytest-drt report</h1><p class=meta>{head}</p>"
        f"{_counts_line(tests) + _summary_table(document) if tests else ''}{_session_comparison(document)}\n{body}\n"
        f"<script>{SCRIPT}</script>\n</body></html>\n"
    )
