"""validation's import layers, read from the source: scene contract < engines < runner < compare < report < cli,
the fit cache below engines and compare; every import at module top (the three report files aside)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

VALIDATION = Path(__file__).resolve().parents[1] / "validation"
REPORT_FILES = {"report.py", "report_html.py", "report_runs.py"}


def _module(path: Path) -> str:
    parts = list(path.relative_to(VALIDATION).with_suffix("").parts)
    return ".".join(p for p in parts if p != "__init__")


def _imports(path: Path) -> set[str]:
    """The validation modules a file imports at its top (as "runner", "engines.protocol", ...)."""
    pkg = _module(path).split(".") if path.name == "__init__.py" else _module(path).split(".")[:-1]
    out = set()
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg[: len(pkg) - (node.level - 1)] + ([node.module] if node.module else [])
            elif node.module and node.module.startswith("gnrvdw.validation"):
                base = node.module.split(".")[2:]
            else:
                continue
            mod = ".".join(base)
            out |= {mod} | {f"{mod}.{a.name}" if mod else a.name for a in node.names}
    return {m for m in out if (VALIDATION / (m.replace(".", "/") + ".py")).is_file()
            or (VALIDATION / m.replace(".", "/") / "__init__.py").is_file()}


FILES = sorted(VALIDATION.rglob("*.py"))


@pytest.mark.parametrize("path", [p for p in FILES if p.name not in REPORT_FILES], ids=lambda p: p.name)
def test_every_import_is_at_module_top(path):
    tree = ast.parse(path.read_text())
    for fn in (n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))):
        inner = [n for n in ast.walk(fn) if isinstance(n, (ast.Import, ast.ImportFrom))]
        assert not inner, f"{path.name}:{inner[0].lineno}: an import inside {fn.name}()"


#: module -> the validation modules it must not import (directly)
FORBIDDEN = {
    "scene": {"engines", "runner", "compare", "accuracy", "budget", "recorder", "cli"},
    "fit_cache": {"engines", "compare", "runner", "scene", "cli"},
    "accuracy": {"runner", "compare", "cli"},
    "budget": {"runner", "compare", "cli"},
    "runner": {"compare", "cli"},
    "compare": {"cli"},
}
for _engine in ("engines", "engines.continuum_engine", "engines.lammps_engine", "engines.protocol",
                "engines.plate_fields"):
    FORBIDDEN[_engine] = {"runner", "compare", "accuracy", "budget", "cli"}


@pytest.mark.parametrize("module", sorted(FORBIDDEN))
def test_the_layers_hold(module):
    path = VALIDATION / (module.replace(".", "/") + ".py")
    path = path if path.is_file() else VALIDATION / module.replace(".", "/") / "__init__.py"
    imported = _imports(path)
    assert not imported & FORBIDDEN[module], (module, sorted(imported & FORBIDDEN[module]))
    assert not any(m.startswith("report") for m in imported), (module, sorted(imported))
