"""The Python API of gnrvdw, the one the ``gnrvdw`` command calls: scenes in, results out.

    import gnrvdw
    scene = gnrvdw.Scene.from_keywords(length_nm=5, width_nm=1, orientation="zigzag", mode="slide",
                                       end_displacement_nm=0.3, step_nm=0.005, lateral="fixed", normal="fixed")
    result = gnrvdw.run(scene)                 # the continuum engine; engine="lammps" for the MD
    print(result.peak_force_nN, result.force_nN["axial"].max())

Every check of the CLI applies: a bad scene raises :class:`SceneError` (a ``ValueError``) with the one line the CLI
prints, before anything runs or is written.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from ase import Atoms

from gnrvdw.constants import COMPONENTS
from gnrvdw.files import atomic_write_json

import gnrvdw.validation.compare as _compare
import gnrvdw.validation.report as _report
import gnrvdw.validation.runner as runner
from .engines import lammps_engine
from .scene import Scene, SceneError, dumps_scene

RESULT_FILE = "result.json"
RESULT_SCHEMA = "gnrvdw.result/1"


@dataclass(frozen=True)
class Result:
    """One run's result, the ``result.json`` contract (``docs/result.md``) with the curve as arrays.

    Arrays have one entry a recorded load step, shape ``(n_steps,)``; ``force_nN``, ``end_nm`` and ``tail_nm`` map
    each component (``"axial"``, ``"lateral"``, ``"normal"``) to one.  ``data`` is the whole result.json mapping.
    """

    engine: str
    scene: dict
    model: dict
    metrics: dict
    wall_s: float
    end_displacement_nm: np.ndarray
    force_nN: dict[str, np.ndarray]
    end_nm: dict[str, np.ndarray]
    energy_eV: np.ndarray
    slips_nm: np.ndarray
    data: dict = field(repr=False)
    out_dir: Path | None = None

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], out_dir: str | Path | None = None) -> "Result":
        """A result from the result.json mapping (a ValueError naming what is missing if it is not one)."""
        if data.get("schema") != RESULT_SCHEMA:
            raise ValueError(f"not a gnrvdw result: schema {data.get('schema')!r}, expected {RESULT_SCHEMA!r}")
        curve = data["curve"]

        def arrays(key):
            return {c: np.asarray(curve[key][c], dtype=float) for c in COMPONENTS}

        return cls(engine=data["engine"], scene=data["scene"], model=data["model"], metrics=data["metrics"],
                   wall_s=float(data["wall_s"]),
                   end_displacement_nm=np.asarray(curve["end_displacement_nm"], dtype=float),
                   force_nN=arrays("force_nN"), end_nm=arrays("end_nm"),
                   energy_eV=np.asarray(curve["energy_eV"], dtype=float),
                   slips_nm=np.asarray(data["slips"]["end_displacement_nm"], dtype=float),
                   data=dict(data), out_dir=None if out_dir is None else Path(out_dir))

    @classmethod
    def load(cls, path: str | Path) -> "Result":
        """Read ``path/result.json`` (or the result.json file itself)."""
        path = Path(path)
        file = path / RESULT_FILE if path.is_dir() else path
        return cls.from_dict(json.loads(file.read_text()), out_dir=file.parent)

    def save(self, path: str | Path) -> Path:
        """Write the result as ``path/result.json`` (whole or not at all); returns the file written."""
        folder = Path(path)
        folder.mkdir(parents=True, exist_ok=True)
        atomic_write_json(folder / RESULT_FILE, self.data)
        return folder / RESULT_FILE

    @property
    def peak_force_nN(self) -> float:
        """The peak of the controlled force component (nN), ``metrics["peak_force_nN"]``."""
        return float(self.metrics["peak_force_nN"])

    @property
    def initial_stiffness_N_per_m(self) -> float | None:
        """The tangent of the force curve at zero load (N/m), ``metrics["initial_stiffness_N_per_m"]``."""
        value = self.metrics.get("initial_stiffness_N_per_m")
        return None if value is None else float(value)

    @property
    def initial_stiffness_uncertainty_N_per_m(self) -> float | None:
        """Its 1-sigma reading uncertainty (N/m), ``metrics["initial_stiffness_uncertainty_N_per_m"]``."""
        value = self.metrics.get("initial_stiffness_uncertainty_N_per_m")
        return None if value is None else float(value)


@dataclass(frozen=True)
class Comparison:
    """A matched comparison, the ``compare.json`` contract (``docs/compare.md``).

    ``metrics`` maps each matched metric to each engine's value, their ratio, the tolerance and pass/fail;
    ``passed`` is True when every metric with a verdict passes, None when no metric has one.
    """

    passed: bool | None
    metrics: dict
    data: dict = field(repr=False)
    out_dir: Path | None = None

    def summary(self) -> list[str]:
        """The lines ``gnrvdw compare`` prints, one a metric."""
        return _compare.summary_lines(self.data)


def mpi_rank() -> int:
    """This process's rank under mpirun (the MPI launchers set one of these variables), 0 otherwise."""
    for var in ("PMI_RANK", "OMPI_COMM_WORLD_RANK", "PMIX_RANK", "MPI_LOCALRANKID"):
        if var in os.environ:
            return int(os.environ[var])
    return 0


def mpi_size() -> int:
    """The number of ranks under mpirun, 1 otherwise."""
    for var in ("PMI_SIZE", "OMPI_COMM_WORLD_SIZE", "PMIX_SIZE"):
        if var in os.environ:
            return max(1, int(os.environ[var]))
    return 1


def _scene_file(scene: Scene | str | Path, folder: Path) -> Path:
    if isinstance(scene, Scene):
        path = folder / f"{scene.name or 'scene'}.toml"
        path.write_text(dumps_scene(scene.to_dict()))
        return path
    return Path(scene)


def _scene(scene: Scene | str | Path) -> Scene:
    if isinstance(scene, Scene):
        return scene
    if isinstance(scene, (str, Path)):
        return Scene.from_toml(scene)
    raise SceneError(f"scene = {scene!r}: must be a gnrvdw.Scene or the path of a scene file")


def build(scene: Scene | str | Path) -> Atoms:
    """The scene's ribbon on its substrate as an ase.Atoms (``gnrvdw build``'s structure.extxyz): paper frame,
    Angstrom, the per-atom arrays layer, ribbon, grip, tail, midline, s_nm and info stacking, n_carbon and the
    geometry (``gnrvdw.atomistic.structure``)."""
    return lammps_engine.atoms_for(_scene(scene))


def run(scene: Scene | str | Path, engine: str = "continuum", out: str | Path | None = None, *,
        resume: bool = False, progress: bool = False, max_memory_gb: float | None = None,
        max_time_h: float | None = None, error_estimate: bool = True) -> Result:
    """Run a scene with an engine (``"continuum"`` or ``"lammps"``) and return its :class:`Result`.

    out: the run folder (result.json, curve.csv, curve.png, fields.npz; ``docs/result.md``); None runs in a
    temporary folder and keeps only the returned result.  resume: continue a killed run in ``out``.
    max_memory_gb, max_time_h: the limits the run's estimate is checked against before it starts.
    Under mpirun (the LAMMPS engine's domain decomposition) every rank computes and rank 0 alone writes and shows
    progress.
    """
    scene = _scene(scene)
    writer = mpi_rank() == 0
    limits = {"max_memory_gb": max_memory_gb, "max_time_h": max_time_h, "ranks": mpi_size()}
    runner.check(scene, engine, **limits)  # the engine's limits, memory and time, before any folder is touched
    if out is None:
        with tempfile.TemporaryDirectory(prefix="gnrvdw-") as tmp:
            data = runner.run(scene, engine, tmp, progress=progress and writer, writer=writer, staging=False,
                              plots=False, limits=limits, error_estimate=error_estimate)
        return Result.from_dict(data)
    data = runner.run(scene, engine, out, resume=resume, progress=progress and writer, writer=writer,
                      limits=limits, error_estimate=error_estimate)
    return Result.from_dict(data, out_dir=out)


def compare(scene: Scene | str | Path, out: str | Path | None = None, *, engines: tuple[str, ...] = ("continuum",
            "lammps"), np_: int = 1, progress: bool = False) -> Comparison:
    """Run a scene with both engines on matched terms (``gnrvdw compare``) and return the :class:`Comparison`.

    out: the compare folder (compare.json, compare.png, one run folder an engine; a rerun reuses finished runs);
    None uses a temporary folder.  np_: MPI ranks of the LAMMPS run.
    """
    with tempfile.TemporaryDirectory(prefix="gnrvdw-") as tmp:
        path = _scene_file(scene, Path(tmp))
        folder = Path(out) if out is not None else Path(tmp) / "compare"
        data = _compare.compare(path, folder, engines=tuple(engines), np_=np_, progress=progress)
    return Comparison(passed=data.get("passed"), metrics=data.get("metrics", {}), data=data,
                      out_dir=None if out is None else Path(out))


def report(out: str | Path = "report", *, tier: str = "quick", workers: int = 1, kc: str | None = None,
           intralayer: str | None = None, progress: bool = False, only: tuple[str, ...] | None = None) -> dict:
    """Write the validation report (``gnrvdw report``): ``out/index.html`` and ``out/report.json``; returns the
    report.json mapping.  tier: ``"quick"``, ``"standard"`` or ``"full"`` (``docs/report.md``); only: keep just
    the runs whose name starts with one of these (a reduced report)."""
    return _report.report(out, tier=tier, workers=workers, kc=kc, intralayer=intralayer, progress=progress,
                          only=only)
