"""The docs' reference is generated from the registries: it is current, it names everything the
registries hold, and the README and the changelog agree with the code."""

import re
from pathlib import Path

from pytest_drt import reference
from pytest_drt.database import VERSION as DATABASE_VERSION
from pytest_drt.kinds import VERDICT_KINDS
from pytest_drt.plugin import options
from pytest_drt.report.data import SCHEMA_VERSION
from pytest_drt.settings import INI_PREFIX, INI_SETTINGS, SETTING_NAMES
from pytest_drt.strategy_registry import BUILT_IN

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


def test_the_generated_docs_are_current():
    assert reference.stale() == [], f"regenerate with: {reference.COMMAND}"
    assert reference.main(["--check"]) == 0


def test_every_setting_kind_and_strategy_is_in_the_reference():
    settings, verdicts, strategies, errors = (
        reference.PAGES[name]() for name in ("settings.md", "verdicts.md", "strategies.md", "errors.md")
    )
    assert all(f"| `{name}` |" in settings for name in SETTING_NAMES)
    assert all(f"| `{kind}` |" in verdicts for kind in VERDICT_KINDS)
    assert all(f"## {entry.name}\n" in strategies for entry in BUILT_IN)
    assert all(f"| `{name}` |" in strategies for entry in BUILT_IN for name in entry.parameters)
    assert all(f"| `{name}=" in errors and f"| {name} must be " in errors for name in SETTING_NAMES)
    assert "'crash', 'timeout', 'error', 'no_path', 'invalid', 'endpoints', 'bounds', 'collision', 'budget'" in (
        settings
    )


def test_every_option_and_ini_name_is_in_the_reference():
    page = reference.options_page()
    constants = {name: value for name, value in vars(options).items() if isinstance(value, str)}
    declared = [
        value for name, value in constants.items() if name.startswith(("OPTION_", "INI_")) and name != "INI_PREFIX"
    ]
    declared += list(options.TWINS) + [INI_PREFIX + name for name in INI_SETTINGS]
    assert declared and all(f"| `{name}" in page for name in declared)


def test_a_stale_page_is_named(tmp_path, monkeypatch):
    monkeypatch.setattr(reference, "REFERENCE", tmp_path)
    (tmp_path / "settings.md").write_text("# Settings\n")
    (tmp_path / "old.md").write_text("# Nobody writes this\n")
    stale = reference.stale()
    assert tmp_path / "settings.md" in stale and tmp_path / "old.md" in stale
    assert tmp_path / "options.md" in stale  # missing


def _slug(heading):
    return re.sub(r"[-\s]+", "-", re.sub(r"[^\w\s-]", "", heading).strip().lower())


def test_the_readmes_links_lead_to_pages_and_headings():
    for target in re.findall(r"\]\(([^)#]+\.md)(?:#([\w-]+))?\)", README):
        path, anchor = target
        page = ROOT / path
        assert page.is_file(), path
        if anchor:
            headings = re.findall(r"^#+ (.+)$", page.read_text(), re.MULTILINE)
            assert anchor in {_slug(heading) for heading in headings}, f"{path}#{anchor}"


def test_the_readme_stays_short_and_first_shows_the_two_commands():
    assert len(README.encode()) <= 10_000
    commands = re.findall(r"```bash\n(.*?)\n```", README, re.DOTALL)[:2]
    assert commands[0].endswith(".venv/bin/pytest examples --drt-no-db --drt-report --drt-compare=random")
    assert commands[1] == 'python3 -m venv .venv && .venv/bin/pip install -e ".[dev]" && .venv/bin/pytest tests -n 2'


def test_the_changelog_lists_the_current_versions():
    import pytest_drt

    changelog = (ROOT / "CHANGELOG.md").read_text()
    assert f"## [{pytest_drt.__version__}]" in changelog
    assert f"- **{SCHEMA_VERSION}**" in changelog.split("### Report JSON schema versions", 1)[1]
    assert f"- **{DATABASE_VERSION}**" in changelog.split("### Failure database file versions", 1)[1]
