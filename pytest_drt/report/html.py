"""The HTML report: one self-contained page (inline CSS, plots as data: URIs, no scripts, no fetches)."""

from __future__ import annotations

import re
from html import escape
from typing import Any

from ..message import MACHINE_SPEED, rate_text
from . import plots
from .summary import summary_rows

STYLE = """
body { font: 14px/1.45 system-ui, -apple-system, "Segoe UI", sans-serif; margin: 0 auto; max-width: 1100px;
       padding: 1.5em; color: #1d232a; background: #fbfbfc; }
h1 { font-size: 1.6em; margin: 0 0 .2em; } h2 { font-size: 1.15em; margin: 0; word-break: break-all; }
h3 { font-size: 1em; margin: 1.2em 0 .4em; color: #444; }
table { border-collapse: collapse; margin: .4em 0; font-size: .92em; }
th, td { border-bottom: 1px solid #e1e4e8; padding: .25em .7em; text-align: left; vertical-align: top; }
td.num, th.num { text-align: right; font-variant-numeric: tabular-nums; }
section.test { background: #fff; border: 1px solid #e1e4e8; border-radius: 8px; padding: 1em 1.2em; margin: 1.2em 0; }
.badge { display: inline-block; padding: .05em .6em; border-radius: 1em; font-size: .85em; font-weight: 600;
         color: #fff; margin-left: .5em; vertical-align: middle; }
.passed { background: #2e7d32; } .failed { background: #c62828; } .error, .interrupted { background: #ef6c00; }
.plots { display: flex; flex-wrap: wrap; gap: .8em; align-items: flex-start; }
.plots figure { margin: 0; } .plots img { max-width: 100%; }
details { margin: .4em 0; } summary { cursor: pointer; color: #444; }
figcaption { font-size: .85em; color: #555; }
code, pre { font-family: ui-monospace, "SFMono-Regular", Menlo, monospace; font-size: .88em; }
pre { background: #f4f5f7; padding: .6em; border-radius: 4px; overflow-x: auto; }
p.meta { color: #555; margin: .2em 0 1em; }
"""


def anchor(nodeid: str) -> str:
    return "test-" + re.sub(r"[^A-Za-z0-9]+", "-", nodeid).strip("-")


def _summary_table(document: dict[str, Any]) -> str:
    rows = summary_rows(document)
    numeric = {1, 2, 5}

    def cell(tag: str, column: int, text: str) -> str:
        return f"<{tag}{' class=num' if column in numeric else ''}>{text}</{tag}>"

    header = "".join(cell("th", k, escape(title)) for k, title in enumerate(rows[0]))
    body = []
    for test, row in zip(document["tests"], rows[1:]):
        link = f'<a href="#{anchor(test["nodeid"])}">{escape(row[0])}</a>'
        cells = [cell("td", 0, link)] + [cell("td", k, escape(v)) for k, v in enumerate(row[1:], start=1)]
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><tr>{header}</tr>{''.join(body)}</table>"


def _settings_table(campaign: dict[str, Any]) -> str:
    settings = campaign["settings"]
    shown = {**settings, "budget": "none" if settings["budget"] is None else settings["budget"]}
    cells = [
        f"<tr><th>{escape(key)}</th><td><code>{escape(str(value))}</code></td></tr>" for key, value in shown.items()
    ]
    return f"<table>{''.join(cells)}</table>"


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
    accepted = campaign["accepted_counts"]
    if accepted:
        facts.append(("accepted (not in fail_on)", ", ".join(f"{k}: {n}" for k, n in sorted(accepted.items()))))
    for reproduction in campaign["reproductions"]:
        facts.append((f"reproduction: {reproduction['kind']}", _reproduction_text(reproduction)))
    rows = [f"<tr><th>{escape(name)}</th><td>{escape(value)}</td></tr>" for name, value in facts]
    return f"<table>{''.join(rows)}</table>"


def _reproduction_text(reproduction: dict[str, Any]) -> str:
    """How a failure was shrunk and confirmed, its labels and the line that replays it."""
    minimal = reproduction["minimal"]
    found = len(reproduction["failure"]["obstacles"])
    if minimal is None:
        parts = [f"{found} obstacles, not shrunk" + (": waived as found" if reproduction["screening"] else "")]
    elif minimal["inherited"]:
        parts = [f"{found} obstacles, saved 1-minimal: not shrunk again"]
    else:
        how = "1-minimal" if minimal["one_minimal"] else f"stopped early ({minimal['bound']})"
        parts = [f"{found} -> {len(minimal['obstacles'])} obstacles, {how}, {minimal['calls']} planner calls"]
        if minimal["bound"] == "shrink_time":
            parts.append(MACHINE_SPEED)
    for prefix, confirmation in (("as found, ", reproduction["screening"]), ("", reproduction["confirmation"])):
        if confirmation is None:
            continue
        parts.append(f"{prefix}fails in " + rate_text(confirmation["failures"], confirmation["runs"], "fresh seeds"))
        if confirmation["flaky"]:
            parts.append("flaky: it failed with its own seed only")
        if not confirmation["reproduced"]:
            parts.append(f"did not fail again with its own seed (gave {confirmation['own']}): not reproducible")
    if reproduction["waived"]:
        parts.append("waived: below min_fail_rate")
    return "; ".join([*parts, str(reproduction["regression"])])


def _scenario_title(name: str, scenario: dict[str, Any]) -> str:
    origin = scenario["origin"]
    where = (
        f"iteration {scenario['iteration']}" if origin in ("search", "shrink") else f"{origin} #{scenario['iteration']}"
    )
    length = "no path" if scenario["length"] is None else f"length {scenario['length']:.1f}"
    title = f"{name}: {where}, {scenario['kind']}, {length}, {len(scenario['obstacles'])} obstacles"
    points = scenario.get("path_points")
    if scenario["path"] and points is not None and points > len(scenario["path"]):
        title += f"\n(path drawn with {len(scenario['path'])} of its {points} points)"
    return title


def _drawn(campaign: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    """The scenarios to draw: the worst (longest path), the first failure, its minimal
    reproduction; one drawing when the worst and the first failure are the same scenario."""
    worst, first = campaign["worst"], campaign["first_failure"]
    same = (
        worst is not None
        and first is not None
        and (worst["origin"], worst["iteration"])
        == (
            first["origin"],
            first["iteration"],
        )
    )
    drawn = []
    if worst is not None:
        drawn.append(("worst (longest path) and first failure" if same else "worst (longest path)", worst))
    if first is not None and not same:
        drawn.append(("first failure", first))
    if campaign["minimal"] is not None:
        drawn.append(("minimal reproduction", campaign["minimal"]))
    return drawn


def _figure(uri: str, caption: str) -> str:
    return f'<figure><img src="{uri}" alt="{escape(caption)}"></figure>'


def _test_section(test: dict[str, Any]) -> str:
    campaigns = test["campaigns"]
    outcome = test["outcome"]
    parts = [
        f'<section class="test" id="{anchor(test["nodeid"])}" data-nodeid="{escape(test["nodeid"])}">',
        f'<h2>{escape(test["nodeid"])}<span class="badge {escape(outcome)}">{escape(outcome)}</span></h2>',
    ]
    drt = [c for c in campaigns if c["role"] == "main"]
    main = drt[0] if drt else campaigns[0]
    budget = main["settings"]["budget"]
    parts.append("<h3>Path length per scenario</h3>")
    if any(campaign["scenarios"] for campaign in campaigns):
        parts.append('<div class="plots">' + _figure(plots.lengths_plot(campaigns, budget), "path lengths") + "</div>")
    else:
        parts.append("<p>The search did not run: a replayed layout failed first.</p>")
    if test["comparison"]:
        a12 = test["comparison"]["a12_lengths"]
        meaning = "0.5: no difference; above 0.5: DRT's paths are longer"
        parts.append(
            f"<p>Vargha-Delaney A12 of DRT's path lengths over random testing's: <b>{a12:.2f}</b> ({meaning}).</p>"
        )
    for campaign in campaigns:
        parts.append(f"<h3>Campaign {escape(campaign['label'])}</h3>")
        parts.append(_campaign_facts(campaign))
        parts.append(f"<details><summary>settings</summary>{_settings_table(campaign)}</details>")
        drawings = []
        for name, scenario in _drawn(campaign):
            title = _scenario_title(name, scenario)
            drawings.append(_figure(plots.scenario_plot(scenario, campaign["geometry"], title), title))
        if drawings:
            parts.append('<div class="plots">' + "".join(drawings) + "</div>")
        if campaign["strategy"] == "random":
            parts.append(f"<p>Pure random testing: X stays at {campaign['settings']['initial']:g} in every cell.</p>")
        elif campaign["scenarios"] and campaign["profiles"]:
            profile = plots.profile_plot(campaign["profiles"], campaign["scenarios"])
            parts.append('<div class="plots">' + _figure(profile, "test profile X") + "</div>")
    parts.append("</section>")
    return "\n".join(parts)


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
    )
    comparison = document["comparison"]
    compared = ""
    if comparison and comparison["a12_worst"] is not None:
        pairs = comparison["campaigns"][0]
        compared = f"<p>Across {pairs} campaign pairs, A12 of DRT's worst lengths over random testing's: "
        compared += f"<b>{comparison['a12_worst']:.2f}</b>.</p>"
    body = "\n".join(_test_section(test) for test in tests) if tests else "<p>No drt test ran.</p>"
    return (
        "<!DOCTYPE html>\n<html lang=en><head><meta charset=utf-8>"
        "<meta name=viewport content='width=device-width, initial-scale=1'>"
        f"<title>pytest-drt report</title><style>{STYLE}</style></head><body>"
        f"<h1>pytest-drt report</h1><p class=meta>{head}</p>"
        f"{_summary_table(document) if tests else ''}{compared}\n{body}\n</body></html>\n"
    )
