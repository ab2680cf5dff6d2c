"""What an engine session hands the runner: one recorded load step (:class:`Step`) at a time, through the
session protocol (:class:`EngineSession`); ``validation.runner`` documents the whole engine protocol.

The engines import this module, never the runner.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Protocol

from ..recorder import RunRecorder, StepFields


@dataclass
class Step:
    """One recorded load step, as an engine session returns it (ribbon frame; nm, nN, eV).

    force_nN, end_nm, tail_nm: (axial, lateral, normal); fields / pre_slip_fields: the profiles along the ribbon
    at this step and at the last equilibrium before it (slips), when the runner asked for them.
    """

    end_displacement_nm: float
    force_nN: tuple
    end_nm: tuple
    tail_nm: tuple
    energy_eV: float
    stable: bool
    slip: bool = False
    released_eV: float = 0.0
    iterations: int = 0
    force_calls: int | None = None
    fields: StepFields | None = None
    pre_slip_fields: StepFields | None = None


class EngineSession(Protocol):
    def start(self, wants: Callable[[int, bool], bool]) -> Step: ...
    def advance(self, wants: Callable[[int, bool], bool]) -> Step: ...
    @property
    def finished(self) -> bool: ...
    def progress(self) -> tuple[float, float, str]: ...
    def state(self) -> dict: ...
    def restore(self, state: dict, n_steps: int) -> None: ...
    def after_record(self, out_dir: Path, k: int, step: Step) -> None: ...
    def finish(self, recorder: RunRecorder) -> tuple[dict, dict]: ...
    def close(self) -> None: ...
