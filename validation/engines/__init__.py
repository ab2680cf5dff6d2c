"""Scene adapters, one per engine.

Each adapter module defines ``parse_options(table) -> dict`` (its scene table,
defaults filled, unknown keys rejected) and ``run(scene, recorder, *, progress)``
(drives its engine and feeds the recorder); see docs/result.md.
"""

from __future__ import annotations

import importlib

#: engine name (CLI ``--engine``) -> (adapter module, scene table it owns)
ENGINES = {
    "continuum": ("validation.engines.continuum_engine", "continuum"),
    "lammps": ("validation.engines.lammps_engine", "atomistic"),
}


def adapter(engine: str):
    """The adapter module of an engine."""
    if engine not in ENGINES:
        raise ValueError(f"engine {engine!r}: allowed {', '.join(ENGINES)}")
    return importlib.import_module(ENGINES[engine][0])
