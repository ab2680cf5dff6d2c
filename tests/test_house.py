"""The house rules, checked on the code itself: ruff clean, no folder imported by its bare name, the import contracts
of pyproject.toml kept, no import circle at any grain (function-level imports included), no module over 600 lines, no
function over 120 lines, and every package folder installed.

The folders install under one namespace through ``package-dir`` (``continuum/`` is ``gnrvdw.continuum``), so the
import graph is read from a mirror of the installed layout: ``gnrvdw/`` with the folders linked inside it.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import grimp
import pytest

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
PACKAGE_DIRS = PYPROJECT["tool"]["setuptools"]["package-dir"]
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 120
#: a function that must stay one piece says why in a comment starting so, on the line above its ``def``
ONE_PIECE = "# one piece:"
BIN = Path(sys.executable).parent
#: the console script's module (pyproject [project.scripts])
ENTRY_POINT = "validation/cli.py"


def _source_files() -> list[Path]:
    files = []
    for folder in PACKAGE_DIRS.values():
        files += sorted((ROOT / folder).rglob("*.py"))
    return files


@pytest.fixture(scope="module")
def installed_layout(tmp_path_factory) -> Path:
    """A folder holding ``gnrvdw/`` as a wheel lays it out: the root package's files, each mapped folder inside."""
    top = tmp_path_factory.mktemp("layout")
    pkg = top / "gnrvdw"
    pkg.mkdir()
    for f in (ROOT / PACKAGE_DIRS["gnrvdw"]).glob("*.py"):
        (pkg / f.name).symlink_to(f)
    for name, folder in PACKAGE_DIRS.items():
        if name != "gnrvdw":
            (pkg / name.split(".", 1)[1]).symlink_to(ROOT / folder, target_is_directory=True)
    return top


def test_ruff_is_clean():
    p = subprocess.run([str(BIN / "ruff"), "check", "--no-cache", "."], cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 0, p.stdout[-4000:] + p.stderr[-2000:]


def test_the_package_has_no_function_level_import():
    """Even one kept under a ``noqa``: an import inside a function is how a circle hides.  The one exception is the
    command line's entry point, whose subcommands load what they run (a 0.3 s start instead of 1.6 s); the circle
    check below reads those imports too."""
    folders = [str(ROOT / f) for f in PACKAGE_DIRS.values()]
    p = subprocess.run([str(BIN / "ruff"), "check", "--no-cache", "--select", "PLC0415", "--ignore-noqa",
                        "--exclude", ENTRY_POINT, *folders], cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 0, p.stdout[-4000:]


def test_no_folder_is_imported_by_its_bare_name():
    """The folders install as gnrvdw.continuum, ...: ``import continuum`` works only in the checkout, as another module."""
    bare = {name.split(".", 1)[1] for name in PACKAGE_DIRS if "." in name}
    found = []
    for f in _source_files() + sorted((ROOT / "tests").glob("*.py")) + sorted((ROOT / "benchmarks").glob("*.py")) \
            + sorted((ROOT / "docs").rglob("*.py")):
        for node in ast.walk(ast.parse(f.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module or ""] if isinstance(node, ast.ImportFrom) and node.level == 0 else [])
            found += [f"{f.relative_to(ROOT)}:{node.lineno} {n}" for n in names if n.split(".")[0] in bare]
    assert found == []


def test_the_import_contracts_hold(installed_layout):
    env = {**os.environ, "PYTHONPATH": str(installed_layout)}
    p = subprocess.run([str(BIN / "lint-imports"), "--config", str(ROOT / "pyproject.toml"), "--no-cache"],
                       cwd=installed_layout, capture_output=True, text=True, env=env)
    assert p.returncode == 0, p.stdout[-6000:] + p.stderr[-2000:]
    assert "0 broken" in p.stdout


def _strongly_connected(edges: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's strongly connected components with more than one member (iterative: deep graphs are fine)."""
    index, low, on_stack, stack, out, counter = {}, {}, set(), [], [], [0]
    for root in edges:
        if root in index:
            continue
        work = [(root, iter(edges[root]))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            v, children = work[-1]
            for w in children:
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(edges[w])))
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        out.append(sorted(comp))
    return out


def test_no_module_imports_a_module_that_imports_it_back(installed_layout, monkeypatch):
    monkeypatch.syspath_prepend(str(installed_layout))
    for name in [m for m in sys.modules if m == "gnrvdw" or m.startswith("gnrvdw.")]:
        monkeypatch.delitem(sys.modules, name)
    graph = grimp.build_graph("gnrvdw", cache_dir=None)
    edges = {m: set(graph.find_modules_directly_imported_by(m)) for m in graph.modules}
    assert _strongly_connected(edges) == []


def test_no_module_is_over_600_lines():
    long = {str(f.relative_to(ROOT)): n for f in _source_files()
            if (n := len(f.read_text().splitlines())) > MAX_MODULE_LINES}
    assert long == {}


def test_no_function_is_over_120_lines_unless_it_says_why():
    long = {}
    for f in _source_files():
        lines = f.read_text().splitlines()
        for node in ast.walk(ast.parse("\n".join(lines))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                first = min([node.lineno] + [d.lineno for d in node.decorator_list])
                n = node.end_lineno - node.lineno + 1
                if n > MAX_FUNCTION_LINES and not lines[first - 2].strip().startswith(ONE_PIECE):
                    long[f"{f.relative_to(ROOT)}:{node.lineno} {node.name}"] = n
    assert long == {}


def test_every_package_folder_is_installed():
    listed = set(PYPROJECT["tool"]["setuptools"]["packages"])
    found = set()
    for name, folder in PACKAGE_DIRS.items():
        for init in (ROOT / folder).rglob("__init__.py"):
            rel = init.parent.relative_to(ROOT / folder)
            found.add(".".join([name, *rel.parts]))
    assert found == listed
