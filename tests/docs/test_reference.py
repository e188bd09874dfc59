"""The configuration and command-line references are generated from the code and complete.

``docs/_ext/symdesign_reference.py`` writes them from the argparse parser and the
configuration schema; these tests fail when a flag has no help text, when a flag or key
is missing from the generated page, or when a key has no description.
"""

from __future__ import annotations

import argparse
import importlib.util
import re
import sys
from pathlib import Path

import pytest

from symdesign.cli.app import build_parser
from symdesign.config import keydocs, schema

EXT = Path(__file__).resolve().parents[2] / "docs" / "_ext" / "symdesign_reference.py"


@pytest.fixture(scope="module")
def reference():
    spec = importlib.util.spec_from_file_location("symdesign_reference", EXT)
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("symdesign_reference", module)
    spec.loader.exec_module(module)
    return module


def _sections(page: str) -> dict[str, str]:
    """The page's ``## `symdesign NAME` `` sections by command name."""
    parts = re.split(r"^## `symdesign ([a-z_-]+)`$", page, flags=re.M)
    return dict(zip(parts[1::2], parts[2::2]))


def test_every_command_and_flag_is_in_the_cli_reference(reference):
    page = reference.cli_reference()
    sections = _sections(page)
    subs = reference.subcommands(build_parser())
    assert list(sections) == list(subs) and len(subs) >= 11
    for name, sub in subs.items():
        for action in reference.arguments(sub):
            term = reference._argument_term(action)
            assert term in sections[name], f"symdesign {name}: {term} is not in the reference"
            for option in action.option_strings:
                assert f"`{option}" in sections[name], (name, option)


def test_every_flag_has_a_help_text():
    missing = []
    for name, sub in _subparsers(build_parser()).items():
        for action in sub._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            if not action.help or action.help == argparse.SUPPRESS:
                missing.append(f"symdesign {name} {'/'.join(action.option_strings) or action.dest}")
    assert not missing, f"give these arguments a help= text (the CLI reference shows it): {missing}"


def _subparsers(parser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices
    return {}


def test_every_key_is_in_the_configuration_reference(reference):
    page = reference.config_reference()
    for table, keys in schema.VALID_KEYS.items():
        assert f"## `[{table}]`" in page
        section = page.split(f"## `[{table}]`", 1)[1].split("\n## ", 1)[0]
        for key in keys:
            row = next((line for line in section.splitlines() if line.startswith(f"| `{key}` |")), None)
            assert row is not None, f"{table}.{key} is not in the configuration reference"
            assert reference._md(keydocs.KEY_DOCS[table][key]) in row
            for word in keydocs.KEY_CHOICES.get(f"{table}.{key}", ()):
                assert f'`"{word}"`' in row, (table, key, word)


def test_a_missing_description_or_help_would_be_caught(reference, monkeypatch):
    # The checks above can fail: a key without a line, and a flag without help.
    monkeypatch.delitem(keydocs.KEY_DOCS["plant"], "J")
    assert "| `J` |" in reference.config_reference()          # the key is still listed ...
    missing = [k for k in schema.VALID_KEYS["plant"] if not keydocs.KEY_DOCS["plant"].get(k)]
    assert missing == ["J"]                                    # ... but has no description
    parser = build_parser()
    sub = _subparsers(parser)["design"]
    sub.add_argument("--undocumented", action="store_true")
    flags = [a for a in sub._actions if "--undocumented" in a.option_strings]
    assert flags and not flags[0].help


def test_write_pages_rewrites_only_what_changed(reference, tmp_path):
    paths = reference.write_pages(tmp_path)
    rels = {p.relative_to(tmp_path).as_posix() for p in paths}
    assert {"reference/cli.md", "reference/configuration.md", "reference/api.md"} <= rels
    stamp = {p: p.stat().st_mtime_ns for p in paths}
    stale = tmp_path / "reference" / "api" / "symdesign.gone.md"
    stale.write_text("# gone\n")
    again = reference.write_pages(tmp_path)
    assert {p: p.stat().st_mtime_ns for p in again} == stamp
    assert not stale.exists()
    assert "symdesign.cli.app" not in (tmp_path / "reference" / "api.md").read_text()
