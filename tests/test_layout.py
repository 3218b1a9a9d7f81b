"""ARCHITECTURE.md's layout table matches the files: every module of the packages and of the
rule base (the files directly in their folders, and in the rooms of the planner's package) is
named in it exactly once, each folder below them is named, and every path it names exists. Each
module opens with a comment that says what it holds."""

from __future__ import annotations

import ast
import re
from collections import Counter

import pytest

from kb.paths import ROOT

FOLDERS = ("kb", "planner_backend", "api", "ontoplan", "prolog_rules")
SOURCES = ("*.py", "*.pl")
#: The package whose folders are rooms of its concepts (search, robots, guidance, ...): their
#: modules are in the table one by one, as the package's own.
ROOMS = "planner_backend"


def layout_paths() -> Counter:
    """The paths named in backticks in the first column of the table under "## Layout"."""
    text = (ROOT / "ARCHITECTURE.md").read_text(encoding="utf-8")
    section = text.split("\n## Layout\n", 1)[1].split("\n## ", 1)[0]
    rows = [line.split("|")[1] for line in section.splitlines() if line.startswith("| `")]
    return Counter(path for cell in rows for path in re.findall(r"`([^`]+)`", cell))


def modules() -> list[str]:
    found = {p for folder in FOLDERS for pattern in SOURCES for p in (ROOT / folder).glob(pattern)}
    found |= {p for p in (ROOT / ROOMS).glob("*/*.py")}
    return sorted(str(p.relative_to(ROOT)) for p in found)


def test_the_planner_has_rooms():
    """The rooms are seen: modules in folders of the planner's package are in the list."""
    assert "planner_backend/search/automaton.py" in modules()


def test_every_module_is_in_the_layout_once():
    named = layout_paths()
    assert {m: named[m] for m in modules() if named[m] != 1} == {}


def test_every_folder_below_the_packages_is_in_the_layout():
    folders = [f"{p.relative_to(ROOT)}/" for folder in FOLDERS for p in (ROOT / folder).iterdir()
               if p.is_dir() and not p.name.startswith((".", "__"))]
    assert [f for f in folders if f not in layout_paths()] == []


def test_the_layout_names_only_what_exists():
    assert [p for p in layout_paths() if not (ROOT / p).exists()] == []


#: The most lines a module of the packages may have: past it a module holds several jobs.
MOST_LINES = 450


def test_no_module_of_the_packages_is_too_long():
    sources = [p for folder in FOLDERS for p in (ROOT / folder).rglob("*.py")]
    assert len(sources) > len(FOLDERS)
    long = {str(p.relative_to(ROOT)): n for p in sources
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MOST_LINES}
    assert long == {}


@pytest.mark.parametrize("module", modules())
def test_every_module_says_what_it_holds(module):
    text = (ROOT / module).read_text(encoding="utf-8")
    if module.endswith(".py"):
        opening = ast.get_docstring(ast.parse(text)) or ""
    else:
        found = re.search(r"/\*\* <module> (.+)", text)
        opening = found.group(1) if found else ""
    assert len(opening.split()) >= 5, f"{module} opens with no sentence saying what it holds"
