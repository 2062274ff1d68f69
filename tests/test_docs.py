"""The docs are current: every repository path README.md and docs/*.md name is tracked, every file the layout
lists is in its folder, every `make` target and variable they pass is the Makefile's, and every command they
show (in a code block or inline) runs an entry point that answers --help and lists each option passed to it:
a module or script of this repository, or snakemake."""

from __future__ import annotations

import ast
import fnmatch
import os
import re
import subprocess
import sys
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
# What runs write (not in a fresh clone): a path under these is an output the page describes.
OUTPUTS = ("artifacts/", "logs/", "results/smoke/", ".snakemake/")
FENCE = re.compile(r"^\s*```(\w*)\s*$")
INLINE = re.compile(r"`([^`]+)`")
LINK = re.compile(r"\]\(([^)\s]+)\)")
COMMAND = re.compile(r"(python -m \S+|python \S+\.py|make|snakemake)(\s|$)")
OPTION = re.compile(r"--[a-z][\w-]*")
TRIM = "\"'.,;:()[]"


@cache
def tracked() -> frozenset[str]:
    """Every tracked file and every folder above one, relative to the root (folders end in /)."""
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True)
    paths = set()
    for file in files.stdout.splitlines():
        parts = file.split("/")
        paths.add(file)
        paths.update("/".join(parts[:i]) + "/" for i in range(1, len(parts)))
    return frozenset(paths)


@cache
def _split(page: Path) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """A page's lines outside code blocks, and the lines of its command blocks (fences other than ```python
    and the layout's tree; a line ending in \\ joined to the next)."""
    prose, block, language = [], [], None
    for line in page.read_text().splitlines():
        fence = FENCE.match(line)
        if fence:
            language = None if language is not None else fence[1]
        elif language is None:
            prose.append(line)
        elif language != "python" and page.name != "layout.md":
            if block and block[-1].endswith("\\"):
                block[-1] = block[-1][:-1] + " " + line.strip()
            else:
                block.append(line.strip())
    return tuple(prose), tuple(block)


def _spans(prose: tuple[str, ...]) -> list[str]:
    """The inline code of a page's prose, a span broken over lines joined (none spans a paragraph break)."""
    return [" ".join(s.split()) for s in INLINE.findall("\n".join(prose)) if "\n\n" not in s]


def _commands(page: Path) -> list[str]:
    """The commands a page shows: command-block lines and inline code that start with python -m, python
    <script>.py, make or snakemake; comments cut."""
    prose, block = _split(page)
    return [re.split(r"\s#", c)[0].strip() for c in [*block, *_spans(prose)] if COMMAND.match(c)]


def _named_paths(page: Path) -> set[str]:
    """The repository paths a page names, relative to the root: words of its inline code and command blocks
    whose first part is a tracked top-level entry (or, for a module, a name in it or a folder, a subpackage
    of vtao_lib, as the pages abbreviate them: ``sim/env.py``), and its relative links (from the page's
    folder)."""
    prose, block = _split(page)
    top = {p for p in tracked() if re.fullmatch(r"[^/]+/", p)}
    packages = {p.removeprefix("vtao_lib/") for p in tracked() if re.fullmatch(r"vtao_lib/[^/]+/", p)}
    words = [w.strip(TRIM) for text in [*_spans(prose), *block] for w in text.split()]
    named = set()
    for word in words:
        word = re.sub(r"(#.*|:\d[\d-]*)$", "", word)  # an anchor, a line range
        first = word.split("/")[0] + "/"
        if "/" in word and first in top:
            named.add(word)
        elif "/" in word and first in packages and re.search(r"(\.\w+|/)$", word):
            named.add("vtao_lib/" + word)  # a module, a module's name or a folder (data/demo_0 is HDF5's)
    for link in (link for line in prose for link in LINK.findall(line)):
        if "://" not in link and not link.startswith("#"):
            named.add(os.path.relpath(os.path.normpath(page.parent / link.split("#")[0]), ROOT))
    return named


def _expand(path: str) -> list[str]:
    """``path`` with every {a,b} group expanded."""
    group = re.search(r"\{([^{}]*)\}", path)
    if not group:
        return [path]
    return [
        p for alt in group[1].split(",") for p in _expand(path[: group.start()] + alt + path[group.end() :])
    ]


def _exists(path: str) -> bool:
    """``path`` is tracked (or under a run's ``OUTPUTS``); <placeholders> and * match any tracked path; a
    ``module.name`` path names a module that defines ``name``."""
    if path.startswith(OUTPUTS):
        return True
    pattern = re.sub(r"<[^>]+>", "*", path)
    if "*" in pattern:
        return any(fnmatch.fnmatch(p.rstrip("/"), pattern.rstrip("/")) for p in tracked())
    if path in tracked() or path.rstrip("/") + "/" in tracked():
        return True
    module, _, name = path.rpartition(".")
    return f"{module}.py" in tracked() and name in _defined(ROOT / f"{module}.py")


@cache
def _defined(path: Path) -> frozenset[str]:
    """The names a module defines at its top level (functions, classes, assignments)."""
    names = set()
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            names.add(node.name)
        elif isinstance(node, ast.Assign | ast.AnnAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            names.update(t.id for t in targets if isinstance(t, ast.Name))
    return frozenset(names)


def _layout_entries() -> list[tuple[str, str]]:
    """(folder, file) for each file docs/layout.md's tree lists: a line starting with ``name/`` opens that
    folder inside the one whose line is indented less; a file may sit anywhere below its folder (the tree's
    prose names ``rules/common.smk`` and then ``task.smk``)."""
    tree = (ROOT / "docs/layout.md").read_text().split("```")[1].splitlines()[1:]
    stack: list[tuple[int, str]] = []  # (indentation, folder) of the open folders
    entries = []
    for line in tree:
        indent, text = len(line) - len(line.lstrip()), line.lstrip()
        stack = [(i, f) for i, f in stack if i < indent]
        folder = re.match(r"([\w.-]+/)(\s+|$)", text)
        if folder:
            stack.append((indent, (stack[-1][1] if stack else "") + folder[1]))
            text = text[folder.end() :]
        for name in re.findall(r"(?<![\w/.{<])([\w-]+(?:/[\w-]+)*\.(?:py|smk|yaml|json|ipynb))\b", text):
            entries.append((stack[-1][1] if stack else "", name))
    return entries


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_path_a_page_names_exists(page):
    missing = sorted(p for p in _named_paths(page) if not all(_exists(e) for e in _expand(p)))
    assert not missing, f"{page.name} names paths that are not in the repository: {missing}"


def test_every_file_the_layout_lists_is_in_its_folder():
    entries = _layout_entries()
    assert len(entries) > 100, entries  # the tree was read
    missing = [
        f"{folder}{name}"
        for folder, name in entries
        if not any(p.startswith(folder) and ("/" + p).endswith("/" + name) for p in tracked())
    ]
    assert not missing, f"docs/layout.md lists files that are not where it puts them: {missing}"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_make_target_and_variable_a_page_names_is_the_makefiles(page):
    makefile = (ROOT / "Makefile").read_text()
    targets = set(re.findall(r"^([\w-]+):", makefile, flags=re.M))
    words = [w for c in _commands(page) if c.split()[0] == "make" for w in c.split()[1:]]
    unknown = sorted({w for w in words if "=" not in w and w not in targets})
    assert not unknown, f"{page.name} names make targets the Makefile lacks: {unknown}"
    variables = {w.split("=")[0] for w in words if "=" in w}
    unset = sorted(v for v in variables if not re.search(rf"^{v}\s*\??=", makefile, flags=re.M))
    assert not unset, f"{page.name} passes make variables the Makefile does not set: {unset}"


def _entry_points() -> dict[tuple[str, ...], set[str]]:
    """Each entry point the pages' commands run (python -m vtao_lib..., python <script>.py, snakemake) as
    its python arguments, with the options the pages pass it."""
    found: dict[tuple[str, ...], set[str]] = {}
    for command in (c for page in PAGES for c in _commands(page)):
        words = command.split()
        if words[0] == "snakemake":
            entry = ("-m", "snakemake")
        elif words[0] == "python" and words[1] == "-m" and words[2].startswith("vtao_lib"):
            entry = ("-m", words[2])
        elif words[0] == "python" and words[1] != "-m":
            entry = (words[1],)
        else:
            continue  # make (above), python -m venv or pip: not this repository's
        options = {w.strip(TRIM).split("=")[0] for w in words}
        found.setdefault(entry, set()).update(o for o in options if OPTION.fullmatch(o))
    return found


ENTRY_POINTS = _entry_points()


@pytest.mark.parametrize("entry", sorted(ENTRY_POINTS), ids=" ".join)
def test_every_command_a_page_shows_answers_help_and_takes_its_options(entry):
    done = subprocess.run(
        [sys.executable, *entry, "--help"], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, f"python {' '.join(entry)} --help failed:\n{done.stderr[-2000:]}"
    offered = set(OPTION.findall(done.stdout))
    unknown = sorted(ENTRY_POINTS[entry] - offered)
    assert not unknown, f"python {' '.join(entry)} does not take the options the docs pass it: {unknown}"


def test_the_readme_is_a_front_door_not_the_reference():
    """At most 200 lines (the reference is docs/), with a picture of the task and its two commands."""
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 200
    assert "![" in text and "make reproduce" in text and "make test" in text
