"""The engines the runner drives (``validation.runner`` documents the protocol), one adapter module each.

Each adapter module defines ``parse_options(table) -> dict`` (its scene table, defaults filled, unknown keys
rejected: the table's parser in ``validation.scene``), ``check(scene)`` (its own limits, before anything is
touched), ``resume_key(scene)``, ``checkpoint_every(scene)`` and ``open_session(scene, workdir, writer=...)``; a
session returns ``validation.engines.protocol.Step`` records; see docs/result.md.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType

import gnrvdw.validation.engines.continuum_engine as continuum_engine

import gnrvdw.validation.engines.lammps_engine as lammps_engine
#: engine name (CLI ``--engine``) -> (adapter module, scene table it owns)
ENGINES = {
    "continuum": (continuum_engine, "continuum"),
    "lammps": (lammps_engine, "atomistic"),
}


def adapter(name: str) -> ModuleType:
    """The adapter module of an engine."""
    if name not in ENGINES:
        raise ValueError(f"engine {name!r}: allowed {', '.join(ENGINES)}")
    return ENGINES[name][0]


@dataclass(frozen=True)
class Engine:
    """An engine as the runner sees it (the adapter module's protocol functions)."""

    name: str
    table: str
    module: ModuleType

    def parse_options(self, table: dict) -> dict:
        return self.module.parse_options(table)

    def check(self, scene) -> None:
        self.module.check(scene)

    def resume_key(self, scene) -> dict:
        return self.module.resume_key(scene)

    def checkpoint_every(self, scene) -> int:
        return int(self.module.checkpoint_every(scene))

    def open(self, scene, workdir, *, writer: bool = True):
        return self.module.open_session(scene, workdir, writer=writer)


def engine(name: str) -> Engine:
    return Engine(name, ENGINES[name][1] if name in ENGINES else "", adapter(name))


def check(name: str, scene) -> None:
    """Refuse (SceneError) a scene the engine cannot run, before any output folder is touched."""
    engine(name).check(scene)
