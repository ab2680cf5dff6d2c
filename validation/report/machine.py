"""Section 5's environment: the interpreter, packages, machine, load and (in a git checkout) the commit."""

from __future__ import annotations

import importlib.metadata as metadata
import os
import platform
import subprocess
import sys
from pathlib import Path

from ..provenance import REPO, package_version
from .runs import cpu_count

PACKAGES = ("numpy", "scipy", "matplotlib", "ase", "MDAnalysis", "lammps", "tqdm", "mpich")


def _git(*args) -> str:
    """A git command's output in the package's checkout; "" when the package is not in one (an installed copy)."""
    if not (REPO / ".git").exists():
        return ""
    try:
        return subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def _cpu() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for ln in Path("/proc/cpuinfo").read_text().splitlines():
            if ln.startswith("model name"):
                return ln.split(":", 1)[1].strip()
    except OSError:
        pass
    return cpu


def environment(load_before) -> dict:
    pk = {}
    for p in PACKAGES:
        try:
            pk[p] = metadata.version(p)
        except metadata.PackageNotFoundError:
            pk[p] = None
    return {"python": sys.version.split()[0], "gnrvdw": package_version(), "packages": pk,
            "platform": platform.platform(), "cpu": _cpu(), "cores": os.cpu_count(), "usable_cores": cpu_count(),
            "load_average_start": load_before, "load_average_end": list(os.getloadavg()),
            "git_commit": _git("rev-parse", "HEAD"),
            "git_dirty": bool(_git("status", "--porcelain", "--untracked-files=no")), "host": platform.node()}
