"""Writes a run as it goes and turns it into ``result.json`` (schema ``gnrvdw.result/1``).

Every finished load step is appended to ``progress.jsonl`` (one JSON line,
flushed), field snapshots go to ``fields/step_NNNNNN.npz`` (temp file + rename),
so a killed run never leaves a half-written file and keeps every step it
finished; ``sync()`` (the runner calls it with each checkpoint) fsyncs them, so
a power cut loses at most the steps since the last checkpoint, and costs one
fsync per checkpoint instead of one per step (most of the bookkeeping time of a
sub-second continuum run).  ``finish`` writes ``result.json``, ``curve.csv``,
``curve.png`` and ``fields.npz`` (each atomically).  Resuming: the runner
(``validation.runner``) restores a checkpoint holding a step count n and calls
``rewind(n)``, which keeps exactly the first n steps.  See docs/result.md.
"""

from __future__ import annotations

import csv
import io
import json
import os
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gnrvdw.constants import COMPONENTS
from gnrvdw.files import atomic_write_bytes, atomic_write_text, json_safe

from .metrics import curve_metrics
from .plots import plot_curve
from .provenance import code_of
from .scene import Scene

SCHEMA = "gnrvdw.result/1"


@dataclass
class StepFields:
    """Fields along the ribbon at one step.

    s_nm: (m,) reference position along the axis (0 = tail, L = pulled end);
    u_nm: (m, 3) displacement (axial, lateral, normal) in the ribbon frame;
    axial_strain: (m,) axial strain at those points.
    """

    s_nm: np.ndarray
    u_nm: np.ndarray
    axial_strain: np.ndarray

    def __post_init__(self):
        self.s_nm = np.asarray(self.s_nm, float)
        self.u_nm = np.asarray(self.u_nm, float)
        self.axial_strain = np.asarray(self.axial_strain, float)
        m = self.s_nm.shape[0]
        if self.s_nm.ndim != 1 or self.u_nm.shape != (m, 3) or self.axial_strain.shape != (m,):
            raise ValueError(f"StepFields shapes: s {self.s_nm.shape}, u {self.u_nm.shape}, "
                             f"strain {self.axial_strain.shape}; expected (m,), (m, 3), (m,)")

    def save(self, path: Path, durable: bool = True, compressed: bool = True) -> None:
        data = _npz_bytes(compressed, s_nm=self.s_nm, u_nm=self.u_nm, axial_strain=self.axial_strain)
        atomic_write_bytes(path, data, durable)

    @classmethod
    def load(cls, path: Path) -> "StepFields":
        with np.load(path) as z:
            return cls(z["s_nm"], z["u_nm"], z["axial_strain"])


def _npz_bytes(compressed: bool = True, **arrays) -> bytes:
    buf = io.BytesIO()
    (np.savez_compressed if compressed else np.savez)(buf, **arrays)
    return buf.getvalue()


class RunRecorder:
    """Streams the steps of one run to ``out_dir`` (see module docstring and docs/result.md)."""

    PROGRESS = "progress.jsonl"

    def __init__(self, out_dir: str | Path, scene: Scene, engine: str, *, resume: bool = False, writer: bool = True):
        self.out_dir = Path(out_dir)
        self.scene = scene
        self.engine = engine
        self.resume = resume
        self.writer = writer
        self._steps: list[dict] = []
        self._progress = None       # the open progress.jsonl while steps are recorded
        self.extra_metrics: dict = {}
        #: what a resume dropped from progress.jsonl (a line cut by a kill mid-write), for the runner to say
        self.dropped: str | None = None
        self.fields_dir = self.out_dir / "fields"
        if writer:
            self.out_dir.mkdir(parents=True, exist_ok=True)
            if not resume:
                for name in (self.PROGRESS, "result.json", "curve.csv", "curve.png", "fields.npz"):
                    (self.out_dir / name).unlink(missing_ok=True)
                shutil.rmtree(self.fields_dir, ignore_errors=True)
            self.fields_dir.mkdir(exist_ok=True)
        if resume:
            self._steps = self._read_progress()

    # --- progress on disk ---------------------------------------------------------
    def _read_progress(self) -> list[dict]:
        """The whole steps of progress.jsonl: its lines up to the first that is not the next step's record (a line
        cut by a kill mid-write, garbage a power cut left); that line and the rest are dropped (``dropped``)."""
        path = self.out_dir / self.PROGRESS
        steps = []
        if not path.exists():
            return steps
        lines = path.read_text(errors="replace").splitlines()
        for i, line in enumerate(lines):
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                rec = None
            if not isinstance(rec, dict) or rec.get("step") != len(steps):
                if i == len(lines) - 1:
                    self.dropped = (f"dropped the torn last line of progress.jsonl (not a whole record of step "
                                    f"{len(steps)}: a write cut short, as by a kill)")
                else:
                    self.dropped = (f"dropped lines {i + 1}-{len(lines)} of progress.jsonl (line {i + 1} is not a "
                                    f"whole record of step {len(steps)})")
                break
            steps.append(rec)
        return steps

    @property
    def n_steps(self) -> int:
        return len(self._steps)

    def rewind(self, n: int) -> None:
        """Keep exactly the first n recorded steps (the engine's checkpoint holds n)."""
        if n > len(self._steps):
            raise RuntimeError(f"checkpoint is at step {n} but only {len(self._steps)} steps are recorded; "
                               "rerun without --resume")
        self._steps = self._steps[:n]
        if not self.writer:
            return
        self.close()
        atomic_write_text(self.out_dir / self.PROGRESS,
                          "".join(json.dumps(s) + "\n" for s in self._steps))
        for path in self.fields_dir.glob("*.npz"):   # step_, preslip_step_ and the plate's plate_pre_/plate_post_
            tail = path.stem.rsplit("_", 1)[-1]
            if tail.isdigit() and int(tail) >= n:
                path.unlink()

    def wants_fields(self, step_index: int, slip: bool = False) -> bool:
        return slip or step_index % self.scene.output.fields_every == 0

    def record(self, step) -> None:
        """Record a :class:`validation.engines.protocol.Step`."""
        self.record_step(end_displacement_nm=step.end_displacement_nm, force_nN=step.force_nN, end_nm=step.end_nm,
                         tail_nm=step.tail_nm, energy_eV=step.energy_eV, stable=step.stable, slip=step.slip,
                         released_eV=step.released_eV, iterations=step.iterations, force_calls=step.force_calls,
                         fields=step.fields, pre_slip_fields=step.pre_slip_fields)

    def record_step(self, *, end_displacement_nm, force_nN, end_nm, tail_nm, energy_eV, stable,
                    slip=False, released_eV=0.0, iterations=0, force_calls=None,
                    fields: StepFields | None = None, pre_slip_fields: StepFields | None = None) -> None:
        step = len(self._steps)
        rec = json_safe({
            "step": step, "end_displacement_nm": float(end_displacement_nm),
            "force_nN": dict(zip(COMPONENTS, map(float, force_nN))),
            "end_nm": dict(zip(COMPONENTS, map(float, end_nm))),
            "tail_nm": dict(zip(COMPONENTS, map(float, tail_nm))),
            "energy_eV": float(energy_eV), "stable": bool(stable), "slip": bool(slip),
            "released_eV": float(released_eV), "iterations": int(iterations),
            "has_fields": fields is not None, "has_pre_slip_fields": pre_slip_fields is not None,
        })
        if force_calls is not None:     # engines that count energy + force evaluations (LAMMPS)
            rec["force_calls"] = int(force_calls)
        self._steps.append(rec)
        if not self.writer:
            return
        # fields first, then the progress line that refers to them
        if fields is not None:
            # while running, snapshots are stored plain (fields.npz, written at the end, is compressed)
            fields.save(self.fields_dir / f"step_{step:06d}.npz", durable=False, compressed=False)
        if pre_slip_fields is not None:
            pre_slip_fields.save(self.fields_dir / f"preslip_step_{step:06d}.npz", durable=False, compressed=False)
        if self._progress is None:
            self._progress = open(self.out_dir / self.PROGRESS, "a")
        self._progress.write(json.dumps(rec) + "\n")
        self._progress.flush()      # in the kernel's hands: a killed process loses nothing

    def close(self) -> None:
        if self._progress is not None:
            self._progress.close()
            self._progress = None

    def sync(self) -> None:
        """fsync the progress file and the fields folder (what a checkpoint refers to)."""
        if not self.writer:
            return
        for path in (self.out_dir / self.PROGRESS, self.fields_dir):
            if path.exists():
                fd = os.open(path, os.O_RDONLY)
                try:
                    os.fsync(fd)
                finally:
                    os.close(fd)

    # --- the result -------------------------------------------------------------------
    def curve(self) -> dict:
        st = self._steps
        return {
            "end_displacement_nm": [s["end_displacement_nm"] for s in st],
            "force_nN": {c: [s["force_nN"][c] for s in st] for c in COMPONENTS},
            "end_nm": {c: [s["end_nm"][c] for s in st] for c in COMPONENTS},
            "tail_nm": {c: [s["tail_nm"][c] for s in st] for c in COMPONENTS},
            "energy_eV": [s["energy_eV"] for s in st],
            "stable": [s["stable"] for s in st],
            "slip": [s["slip"] for s in st],
            **({"force_calls": [s.get("force_calls", 0) for s in st]} if any("force_calls" in s for s in st) else {}),
        }

    def slip_fields(self) -> StepFields | None:
        """Fields at the first slip: the pre-slip equilibrium when given, else the slip step's own."""
        for s in self._steps:
            if s["slip"]:
                pre = self.fields_dir / f"preslip_step_{s['step']:06d}.npz"
                own = self.fields_dir / f"step_{s['step']:06d}.npz"
                for path in (pre, own):
                    if path.exists():
                        return StepFields.load(path)
                return None
        return None

    def finish(self, *, model: dict, wall_s: float, plots: bool = True, annotate=None) -> dict:
        """Write result.json, curve.csv, curve.png (unless ``plots`` is False), fields.npz; return the result.
        ``annotate(result) -> dict``: more top-level keys, computed from the result before it is written."""
        self.close()
        scene = self.scene
        curve = self.curve()
        metrics = curve_metrics(curve, scene.loading.controlled, scene.loading.mode, self.slip_fields())
        metrics.update(self.extra_metrics)  # engine-specific (the plate's soliton geometry)
        slips = [s for s in self._steps if s["slip"]]
        result = json_safe({
            "schema": SCHEMA, "engine": self.engine, "code": code_of(self.engine), "scene": scene.to_dict(),
            "model": model,
            "wall_s": float(wall_s), "curve": curve, "metrics": metrics,
            "slips": {"end_displacement_nm": [s["end_displacement_nm"] for s in slips],
                      "released_eV": [s["released_eV"] for s in slips]},
            "iterations": {"total": sum(s["iterations"] for s in self._steps),
                           "per_step_mean": (sum(s["iterations"] for s in self._steps) / max(1, len(self._steps)))},
        })
        if annotate is not None:
            result.update(json_safe(annotate(result)))
        if not self.writer:
            return result
        atomic_write_text(self.out_dir / "result.json", json.dumps(result, indent=1) + "\n")
        self._write_csv(curve)
        self._write_fields_npz()
        if plots:
            plot_curve(result, self.out_dir / "curve.png")
        return result

    def _write_csv(self, curve: dict) -> None:
        buf = io.StringIO()
        w = csv.writer(buf)
        cols = (["end_displacement_nm"] + [f"force_{c}_nN" for c in COMPONENTS] + [f"end_{c}_nm" for c in COMPONENTS]
                + [f"tail_{c}_nm" for c in COMPONENTS] + ["energy_eV", "stable", "slip", "released_eV"])
        w.writerow(cols)
        for s in self._steps:
            w.writerow([s["end_displacement_nm"]] + [s["force_nN"][c] for c in COMPONENTS]
                       + [s["end_nm"][c] for c in COMPONENTS] + [s["tail_nm"][c] for c in COMPONENTS]
                       + [s["energy_eV"], int(s["stable"]), int(s["slip"]), s["released_eV"]])
        atomic_write_text(self.out_dir / "curve.csv", buf.getvalue())

    def _write_fields_npz(self) -> None:
        stored = [s for s in self._steps if s["has_fields"]]
        if not stored:
            return
        snaps = [StepFields.load(self.fields_dir / f"step_{s['step']:06d}.npz") for s in stored]
        m = {f.s_nm.shape[0] for f in snaps}
        arrays = {"step": np.array([s["step"] for s in stored]),
                  "end_displacement_nm": np.array([s["end_displacement_nm"] for s in stored]),
                  "slip": np.array([s["slip"] for s in stored])}
        if len(m) == 1:
            arrays.update(s_nm=np.stack([f.s_nm for f in snaps]), u_nm=np.stack([f.u_nm for f in snaps]),
                          axial_strain=np.stack([f.axial_strain for f in snaps]))
        else:  # meshes that change between steps: one array per snapshot
            for i, f in enumerate(snaps):
                arrays[f"s_nm_{i}"], arrays[f"u_nm_{i}"], arrays[f"axial_strain_{i}"] = f.s_nm, f.u_nm, f.axial_strain
        pre = sorted(self.fields_dir.glob("preslip_step_*.npz"))
        for path in pre:
            f = StepFields.load(path)
            k = int(path.stem.rsplit("_", 1)[1])
            arrays[f"preslip_{k}_s_nm"], arrays[f"preslip_{k}_u_nm"], arrays[f"preslip_{k}_axial_strain"] = (
                f.s_nm, f.u_nm, f.axial_strain)
        atomic_write_bytes(self.out_dir / "fields.npz", _npz_bytes(**arrays))
