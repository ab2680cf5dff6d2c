"""A LAMMPS session holding one built system in the ribbon frame: energy, forces and positions in and out.

The run is in the ribbon frame (the data file of :mod:`atomistic.builder`): x axial, y
lateral, z normal, so every loading direction is a Cartesian component.
"""

from __future__ import annotations

import re
import tempfile
import time
from pathlib import Path

import numpy as np

from gnrvdw.units import ANGSTROM_PER_NM, EV_PER_ANGSTROM2_IN_N_PER_M

from ..builder import System, write_lammps_data
from ..session import LammpsSession
from ..substrate_field import LammpsField
from .interactions import Interactions


def _ranges(ids) -> str:
    """'1:40 57 60:62' for LAMMPS ``group id``."""
    ids = sorted(int(i) for i in ids)
    out, start, prev = [], None, None
    for i in ids:
        if start is None:
            start = prev = i
        elif i == prev + 1:
            prev = i
        else:
            out.append(f"{start}:{prev}" if prev > start else f"{start}")
            start = prev = i
    if start is not None:
        out.append(f"{start}:{prev}" if prev > start else f"{start}")
    return " ".join(out)


class RibbonSimulation(LammpsSession):
    """A :class:`~atomistic.session.LammpsSession` holding one :class:`~atomistic.builder.System` (ribbon frame).

    Low-level: energy/forces of the current state, positions in and out.  All MPI ranks
    must call the same methods in the same order (LAMMPS is SPMD); only rank 0 writes
    files (``self.writer``).
    """

    def __init__(self, system: System, interactions: Interactions = Interactions(), *,
                 workdir: str | Path | None = None, log: str | None = None, screen: bool = False,
                 substrate_field=None):
        """substrate_field: an :class:`~atomistic.substrate_field.SubstrateField` in the ribbon frame (see
        ``substrate_field.for_system``): the substrate is that analytic field acting on the ribbon's carbons
        instead of KC with substrate atoms (the system then normally has none; any it has feel nothing)."""
        self.system = system
        self.interactions = interactions
        has_h = bool((system.ribbon & (system.symbols == "H")).any())
        # checks files before LAMMPS starts
        pair = interactions.pair_commands(has_h) if substrate_field is None else interactions.intralayer_commands(has_h)
        super().__init__(screen=screen, log=log)
        self.writer = self.rank == 0
        self._tmp = None
        if workdir is None:
            self._tmp = tempfile.TemporaryDirectory(prefix="gnrvdw_lmp_")
            workdir = self._tmp.name
        self.workdir = Path(workdir)
        data = self.workdir / "structure.data"
        if self.writer:
            self.workdir.mkdir(parents=True, exist_ok=True)
            write_lammps_data(system, data)
        # only rank 0 opens the data file (read_data broadcasts it), so no barrier is needed here
        boundary = "p p f" if system.periodic_nm is not None else "f f f"
        groups = system.groups()
        self.n_atoms = len(system.symbols)
        self.ribbon_idx = np.flatnonzero(system.ribbon)
        self.grip_idx = np.flatnonzero(system.grip)
        self.tail_idx = np.flatnonzero(system.tail)
        self.free_idx = np.flatnonzero(system.ribbon & ~system.grip)
        self.force_calls = 0          # energy + force evaluations so far (see minimize)
        #: the LAMMPS log file open (start_log), which minimize() keeps open across its scratch log
        self.log_path: Path | None = None
        header = ("units metal", "dimension 3", f"boundary {boundary}", "atom_style full",
                  "atom_modify map array sort 0 0.0", "newton on")
        self.read_data(data, header=header)
        cmds = [*pair,
                f"group ribbon id {_ranges(groups['ribbon'])}",
                (f"group substrate id {_ranges(groups['substrate'])}" if groups["substrate"]
                 else "group substrate empty"),
                f"group grip id {_ranges(groups['grip'])}",
                f"group tail id {_ranges(groups['tail'])}",
                *([f"group midline id {_ranges(groups['midline'])}"] if groups.get("midline") else []),
                "group free subtract ribbon grip",
                "neighbor 2.0 bin", "neigh_modify every 1 delay 0 check yes"]
        if interactions.exclude_substrate_pairs:
            cmds.append("neigh_modify exclude molecule/intra substrate")
        cmds += ["fix freeze substrate setforce 0.0 0.0 0.0",
                 "thermo_style custom step pe fnorm fmax", "thermo_modify norm no lost error"]
        self.commands(cmds)
        #: the commands above as plain LAMMPS input, run in workdir (the data file by its name); None with a
        #: substrate field, a Python callback that plain LAMMPS cannot run
        self.setup_commands = [*header, f"read_data {data.name}", *cmds] if substrate_field is None else None
        self.field = None
        if substrate_field is not None:
            # defined before the run's fixes, so the grip's setforce reads the field's force too
            on = np.zeros(self.n_atoms + 1, bool)          # by atom ID: the ribbon's carbons
            on[1:] = system.ribbon & (system.symbols == "C")
            try:
                self.command("group dcfield type 1")
                # the positions by atom ID: the neighbours of the KC normals
                x_by_id = np.vstack([np.zeros((1, 3)), system.ribbon_frame_nm() * ANGSTROM_PER_NM])
                self.field = LammpsField(self.lmp, substrate_field, on, "dcfield", positions_by_id_A=x_by_id)
            except Exception:
                self.close()
                raise

    # --- plumbing -------------------------------------------------------------------
    def barrier(self) -> None:
        """Wait until every MPI rank gets here (a collective gather): rank 0 may still be writing files."""
        if self.lmp is not None and self.nprocs > 1:
            self.lmp.gather_atoms("type", 0, 1)

    def start_log(self, path: str | Path) -> None:
        """LAMMPS logs to path (rank 0 writes it) until stop_log."""
        self.command(f"log {path}")
        self.log_path = Path(path)

    def stop_log(self) -> None:
        current = self._setup_current
        self.command("log none")
        self._setup_current = current     # the log command leaves LAMMPS's setup as it stands
        self.log_path = None

    def close(self) -> None:
        super().close()
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    # --- state ------------------------------------------------------------------------
    def evaluate(self) -> tuple[float, np.ndarray]:
        """(potential energy eV, (n_atoms, 3) forces eV/A) of the current state, after the active fixes."""
        self.run0()
        self.force_calls += 1
        return self.energy_eV(), self.gather("f")

    def evaluate_positions(self, x_A: np.ndarray) -> tuple[float, np.ndarray]:
        """(energy, forces) at positions x_A (see LammpsSession.evaluate_positions), counted in force_calls."""
        self.force_calls += 1
        return super().evaluate_positions(x_A)

    def minimize(self, ftol_eV_per_A: float, max_iterations: int, max_evaluations: int) -> tuple[int, int]:
        """LAMMPS ``minimize 0 ftol maxiter maxeval``; returns (iterations, force evaluations).

        LAMMPS keeps its evaluation count (``Min::neval``) to itself; it prints it in the log
        ("Iterations, force evaluations = I E"), so the minimisation is logged to a scratch file
        and that line is read back.  The setup's evaluation is counted too (+1).  Only rank 0
        writes the log: other ranks count 1 evaluation per iteration (their count is not used).  With a log
        open (start_log) the scratch file's text is appended to it and the log continues.
        """
        n0 = int(self.lmp.extract_global("ntimestep"))
        log = self.workdir / "minimize.log"
        self.command(f"log {log}")
        try:
            super().minimize(ftol_eV_per_A, max_iterations, max_evaluations)
        finally:
            self.command("log none")
        iters = int(self.lmp.extract_global("ntimestep")) - n0
        neval = iters
        if self.writer:
            text = log.read_text()
            m = re.search(r"Iterations, force evaluations\s*=\s*(\d+)\s+(\d+)", text)
            if m:
                neval = int(m.group(2))
            if self.log_path is not None:
                with open(self.log_path, "a") as fh:
                    fh.write(text)
        if self.log_path is not None:
            self.command(f"log {self.log_path} append")
        self.force_calls += neval + 1
        return iters, neval + 1

    def rigid_translation_stiffness_N_per_m(self, x_A: np.ndarray, axis: int = 0, h_A: float = 0.01) -> float:
        """The energy's second difference for the whole ribbon moved rigidly by -h_A, 0, +h_A along ``axis``
        (ribbon frame) from positions x_A: a rigid translation leaves the ribbon's own energy unchanged, so this
        is the interface's stiffness for the ribbon as it stands there.  h_A = 0.01 A: its h^2 error is 0.06 %
        (23.083 / 23.094 / 23.140 / 23.321 N/m at h = 0.005 / 0.01 / 0.02 / 0.04 A, the built 5 nm zigzag
        ribbon on full KC), while the well's curvature changes by tens of % over 0.07 A (docs/compare.md)."""
        e = []
        for u in (-h_A, 0.0, h_A):
            x = np.array(x_A, dtype=float, copy=True)
            x[self.ribbon_idx, axis] += u
            e.append(self.evaluate_positions(x)[0])
        return (e[0] - 2.0 * e[1] + e[2]) / h_A ** 2 * EV_PER_ANGSTROM2_IN_N_PER_M

    def write_dump(self, path: str | Path, step: int) -> None:
        """Append one frame of the ribbon (id mol type x y z, sorted by ID; LAMMPS writes it on rank 0).

        The frame's timestep is the load step, so a resumed run can drop the frames it redoes.
        """
        self.command(f"reset_timestep {int(step)}")
        self.command(f"write_dump ribbon custom {path} id mol type x y z modify sort id append yes format float %.12g")

    def force_call_s(self, repeats: int = 5) -> float:
        """Wall seconds of one energy+force evaluation (``run 0``, which includes its setup)."""
        self.run0()
        t = time.perf_counter()
        for _ in range(repeats):
            self.run0()
        return (time.perf_counter() - t) / repeats
