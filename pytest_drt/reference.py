"""Reference tables generated from the registries (settings, verdict kinds, strategies), so the
docs cannot drift from the code. ``python -m pytest_drt.reference FILE ...`` rewrites every
generated block of those Markdown files in place, and the report schema's settings
(``report/schema.json``); tests check both are current.

A block is written between ``<!-- generated: NAME -->`` and ``<!-- end generated -->`` lines,
NAME one of :data:`TABLES`.
"""

from __future__ import annotations

import re
import sys
from collections.abc import Callable
from pathlib import Path

from .kinds import KINDS
from .settings import INI_PREFIX, SETTINGS, settings_schema
from .strategy_registry import BUILT_IN, StrategyEntry

SCHEMA = Path(__file__).parent / "report" / "schema.json"

BEGIN = "<!-- generated: {name} -->"
END = "<!-- end generated -->"
_BLOCK = re.compile(r"(<!-- generated: (?P<name>[a-z_]+) -->\n)(?P<body>.*?)(<!-- end generated -->)", re.DOTALL)


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def settings_table() -> str:
    """Every setting: keyword, default, what is allowed and what it means, its ini and command-line twins."""
    rows = ["| keyword | default | allowed | ini | command line |", "|---|---|---|---|---|"]
    for name, entry in SETTINGS.items():
        ini = f"`{INI_PREFIX}{name}`" if entry.ini else "-"
        option = f"`{entry.option}`" if entry.option else "-"
        rows.append(f"| `{name}` | {_cell(entry.shown_default)} | {_cell(entry.allowed)} | {ini} | {option} |")
    return "\n".join(rows) + "\n"


def verdicts_table() -> str:
    """Every verdict kind, in the order the oracle checks them."""
    rows = ["| verdict | when |", "|---|---|"]
    rows += [f"| `{kind.name}` | {_cell(kind.meaning)} |" for kind in KINDS]
    return "\n".join(rows) + "\n"


def strategies_table(entries: tuple[StrategyEntry, ...] = BUILT_IN) -> str:
    """The built-in strategies: what each does and the strategy parameters it reads."""
    rows = ["| strategy | what it does | parameters |", "|---|---|---|"]
    for entry in entries:
        parameters = ", ".join(f"`{name}`" for name in entry.parameters) or "none"
        rows.append(f'| `strategy="{entry.name}"` | {_cell(entry.summary)} | {parameters} |')
    return "\n".join(rows) + "\n"


TABLES: dict[str, Callable[[], str]] = {
    "settings": settings_table,
    "verdicts": verdicts_table,
    "strategies": strategies_table,
}


def render(text: str) -> str:
    """``text`` with every generated block rewritten from the registries (an unknown NAME is a ValueError)."""

    def block(match: re.Match[str]) -> str:
        name = match.group("name")
        if name not in TABLES:
            raise ValueError(f"unknown generated block {name!r}: the blocks are {', '.join(TABLES)}")
        return match.group(1) + TABLES[name]() + match.group(4)

    return _BLOCK.sub(block, text)


def blocks(text: str) -> list[str]:
    """The names of the generated blocks in ``text``, in order."""
    return [match.group("name") for match in _BLOCK.finditer(text)]


def schema_text(text: str) -> str:
    """The report schema ``text`` with its campaigns' settings, strategy names and verdict kinds
    from the registries."""
    import json

    schema = json.loads(text)
    campaign = schema["$defs"]["campaign"]["properties"]
    campaign["settings"] = settings_schema()
    names = [entry.name for entry in BUILT_IN]
    campaign["label"]["examples"] = campaign["strategy"]["examples"] = names
    schema["$defs"]["kind"]["enum"] = [kind.name for kind in KINDS]
    return json.dumps(schema, indent=2) + "\n"


def main(paths: list[str]) -> int:
    text = SCHEMA.read_text(encoding="utf-8")
    if schema_text(text) != text:
        SCHEMA.write_text(schema_text(text), encoding="utf-8")
        print(f"{SCHEMA}: rewrote the settings")
    for path in map(Path, paths):
        text = path.read_text(encoding="utf-8")
        updated = render(text)
        if updated != text:
            path.write_text(updated, encoding="utf-8")
            print(f"{path}: rewrote {', '.join(blocks(text))}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:] or ["README.md"]))
