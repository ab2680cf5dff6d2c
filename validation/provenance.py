"""Which code made a result: the package version and a hash of the source files each kind of run depends on.

``result.json`` records it (``"code"``), so that a stored run made by other code is not reused as if it were
current: ``gnrvdw compare`` reruns an engine whose finished run's code differs, and the report's run cache keys
its entries by it.
"""

from __future__ import annotations

import hashlib
from functools import lru_cache
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

#: the code each kind of run depends on (repository-relative files or folders; a change there is new code)
SOURCES = {
    "continuum": ["continuum", "validation/engines/continuum_engine.py", "validation/recorder.py", "validation/runner.py",
                  "validation/metrics.py", "validation/stiffness.py", "validation/scene.py"],
    "lammps": ["atomistic", "validation/engines/lammps_engine.py", "validation/recorder.py", "validation/runner.py",
               "validation/metrics.py", "validation/stiffness.py", "validation/scene.py", "fitting/dc.py",
               "validation/compare.py"],
}
SOURCES["compare"] = sorted(set(SOURCES["continuum"] + SOURCES["lammps"] + ["fitting", "validation/compare.py"]))


def package_version() -> str:
    try:
        from importlib.metadata import version  # noqa: PLC0415
        return version("gnrvdw")
    except Exception:  # noqa: BLE001 - not installed (a plain checkout on PYTHONPATH)
        return "0+unknown"


def source_hash(rel_paths) -> str:
    """Hash of the .py files under each repository-relative path (a file or a folder)."""
    h = hashlib.sha256()
    for rel in rel_paths:
        p = REPO / rel
        for f in (sorted(p.rglob("*.py")) if p.is_dir() else [p]):
            if "__pycache__" not in f.parts:
                h.update(str(f.relative_to(REPO)).encode())
                h.update(f.read_bytes())
    return h.hexdigest()[:16]


@lru_cache(maxsize=None)
def code_of(kind: str) -> dict:
    """``{"version": ..., "source": ...}`` of a kind of run (an engine name or "compare"); {} for an unknown one."""
    if kind not in SOURCES:
        return {}
    return {"version": package_version(), "source": source_hash(SOURCES[kind])}
