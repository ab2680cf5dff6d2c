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


#: the function of each adapter that checks a scene against the engine's own limits, without running anything
_CHECKS = {"continuum": "_check", "lammps": "_check_scene"}


def check(engine: str, scene) -> None:
    """Refuse (SceneError) a scene the engine cannot run, before any output folder is touched."""
    getattr(adapter(engine), _CHECKS[engine])(scene)
