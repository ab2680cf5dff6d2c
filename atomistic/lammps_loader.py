"""The one place that makes the PyPI ``lammps[mpi]`` wheel importable.

The wheel's ``liblammps.so`` links ``libmpi.so.12``, which the ``mpich`` wheel
installs into the environment's ``lib/`` directory -- a directory the dynamic
loader does not search.  Instead of asking users for LD_LIBRARY_PATH we load
that library once with RTLD_GLOBAL before the first ``lammps.lammps`` instance
(importing the ``lammps`` package loads neither library: its instances open
``liblammps.so``); the symbols are then resolved from the already-loaded copy.
"""

from __future__ import annotations

import ctypes
import os
import sys
from functools import lru_cache
from pathlib import Path

try:
    import lammps as _lammps
except (ImportError, OSError) as _exc:  # an install without the wheel: LammpsUnavailable on first use
    _lammps, _IMPORT_ERROR = None, str(_exc)


class LammpsUnavailable(ImportError):
    """The LAMMPS Python module or its MPI library cannot be loaded."""


def _mpi_library_candidates():
    for prefix in dict.fromkeys([sys.prefix, sys.base_prefix, os.environ.get("CONDA_PREFIX", "")]):
        if prefix:
            yield Path(prefix) / "lib" / "libmpi.so.12"


@lru_cache(maxsize=None)
def lammps_module():
    """Return the imported ``lammps`` module, preloading the wheel's MPI library."""
    if _lammps is None:
        raise LammpsUnavailable(
            f"the LAMMPS Python module cannot be loaded ({_IMPORT_ERROR}); install gnrvdw with pip, "
            "which brings lammps[mpi]")
    for candidate in _mpi_library_candidates():
        if candidate.exists():
            try:
                ctypes.CDLL(str(candidate), mode=ctypes.RTLD_GLOBAL)
            except OSError as exc:  # pragma: no cover - broken installs only
                raise LammpsUnavailable(f"cannot load {candidate}: {exc}") from None
            break
    return _lammps


def new_lammps(*, screen: bool = False, log: str | None = None, extra_args: list[str] | None = None):
    """A fresh ``lammps.lammps`` instance, quiet by default."""
    mod = lammps_module()
    args = ["-nocite", "-log", log or "none"]
    if not screen:
        args += ["-screen", "none"]
    args += list(extra_args or [])
    try:
        return mod.lammps(cmdargs=args)
    except Exception as exc:  # the C library raises plain Exceptions
        raise LammpsUnavailable(f"cannot start LAMMPS: {exc}") from None


@lru_cache(maxsize=None)
def potentials_dir() -> Path:
    """Directory of the potential files shipped inside the lammps package."""
    mod = lammps_module()
    path = Path(mod.__file__).resolve().parent / "share" / "lammps" / "potentials"
    if not path.is_dir():
        raise LammpsUnavailable(f"the lammps package has no potentials directory at {path}")
    return path


def potential_file(name: str) -> Path:
    """Resolve a potential file: an existing path as given, else a name in :func:`potentials_dir`."""
    given = Path(name)
    if given.is_file():
        return given.resolve()
    candidate = potentials_dir() / name
    if candidate.is_file():
        return candidate
    raise FileNotFoundError(
        f"potential file {name!r} not found (neither a path nor a file in {potentials_dir()})")
