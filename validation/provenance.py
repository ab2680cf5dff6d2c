"""Which code made a result: the package version and a hash of the source files each kind of run depends on.

``result.json`` records it (``"code"``), so that a stored run made by other code is not reused as if it were
current: ``gnrvdw compare`` reruns an engine whose finished run's code differs, and the report's run cache keys
its entries by it.

The files are named as in the source tree ("continuum/potential.py": the folder that installs as the package
``gnrvdw.continuum``) and read from the installed package, so the hash is the same from a checkout, an editable
install or a wheel, and the same for the same file contents.
"""

from __future__ import annotations

import hashlib
import importlib.util
from functools import lru_cache
from importlib.metadata import version
from pathlib import Path

#: the checkout's root, for what only a checkout has (the report's benchmarks and git commit); the source hash
#: does not use it
REPO = Path(__file__).resolve().parents[1]

#: the code each kind of run depends on (source-tree files or folders; a change there is new code)
_FOUNDATION = ["gnrvdw/constants.py", "gnrvdw/files.py", "gnrvdw/stacking.py", "gnrvdw/units.py"]
SOURCES = {
    "continuum": _FOUNDATION + ["continuum", "validation/engines/continuum_engine.py", "validation/recorder.py",
                                "validation/runner.py", "validation/metrics.py", "validation/stiffness.py",
                                "validation/scene.py", "validation/engines/protocol.py"],
    "lammps": _FOUNDATION + ["atomistic", "validation/engines/lammps_engine.py", "validation/recorder.py",
                             "validation/runner.py", "validation/metrics.py", "validation/stiffness.py", "validation/scene.py",
                             "fitting/dc.py", "validation/fit_cache.py", "validation/engines/protocol.py"],
}
SOURCES["compare"] = sorted(set(SOURCES["continuum"] + SOURCES["lammps"] + ["fitting", "validation/compare.py"]))


def package_version() -> str:
    try:
        return version("gnrvdw")
    except Exception:  # noqa: BLE001 - not installed (a plain checkout on PYTHONPATH)
        return "0+unknown"


def _package_root(folder: str) -> Path:
    """Where the installed package of a source folder lives ("continuum" -> gnrvdw.continuum's folder; "gnrvdw",
    the foundation, -> the gnrvdw package's own folder)."""
    name = "gnrvdw" if folder == "gnrvdw" else f"gnrvdw.{folder}"
    spec = importlib.util.find_spec(name)
    if spec is None or not spec.submodule_search_locations:
        raise ValueError(f"source path {folder!r}: no installed package {name}")
    return Path(next(iter(spec.submodule_search_locations)))


def source_hash(rel_paths) -> str:
    """Hash of the .py files under each source-tree path (a file or a folder, its first part a package folder):
    each file's source-tree name and its bytes, read from the installed package."""
    h = hashlib.sha256()
    for rel in rel_paths:
        folder, _, inner = str(rel).partition("/")
        if folder == "gnrvdw" and not inner.endswith(".py"):
            # installed, the gnrvdw folder holds every sub-package: the foundation is listed file by file
            raise ValueError(f"source path {rel!r}: name the foundation's files (gnrvdw/units.py), not a folder")
        root = _package_root(folder)
        p = root / inner if inner else root
        for f in (sorted(p.rglob("*.py")) if p.is_dir() else [p]):
            if "__pycache__" not in f.parts:
                h.update(f"{folder}/{f.relative_to(root).as_posix()}".encode())
                h.update(f.read_bytes())
    return h.hexdigest()[:16]


@lru_cache(maxsize=None)
def code_of(kind: str) -> dict:
    """``{"version": ..., "source": ...}`` of a kind of run (an engine name or "compare"); {} for an unknown one."""
    if kind not in SOURCES:
        return {}
    return {"version": package_version(), "source": source_hash(SOURCES[kind])}
