"""One LAMMPS session: the plumbing every atomistic run shares (units metal: Angstrom, eV, bar).

:class:`LammpsSession` owns one LAMMPS instance: it starts it (log, screen), sends commands (a LAMMPS
error becomes a one-line :class:`~atomistic.errors.LammpsRunError`), builds the structure (from a data
file or from positions: the box comes from the structure), gathers and scatters per-atom vectors by
atom ID, evaluates the energy and forces, minimises, and closes.  The runs are recipes on it:
:class:`atomistic.quasistatic.simulation.RibbonSimulation` (MPI ranks, the substrate field), the elastic-constant
cells of :mod:`atomistic.elastic_runs` (box changes, box/relax) and the interface references of
:mod:`atomistic.references` (rigid layers, per-atom energies).

The potentials registry (:data:`INTRALAYER_POTENTIALS`, :func:`kc_pair_style`) is the one list of the
intralayer styles and files the runs accept.  This module imports nothing from the project but the
loader and the errors.
"""

from __future__ import annotations

import re

import numpy as np

from .errors import LammpsRunError
from .lammps_loader import new_lammps

CARBON_MASS = 12.011

#: name -> (pair style with its arguments, default potential file, elements it has, description).  AIREBO with
#: its LJ (cutoff 3 sigma) and torsion terms on; Tersoff uses the Lindsay-Broido carbon row shipped in
#: BNC.tersoff (tuned for graphene phonons), not Tersoff's 1988 carbon.
INTRALAYER_POTENTIALS = {
    "rebo": ("rebo", "CH.rebo", ("C", "H"), "Brenner 2002 REBO-II (pair_style rebo, CH.rebo)"),
    "airebo": ("airebo 3.0 1 1", "CH.airebo", ("C", "H"),
               "Stuart 2000 AIREBO, LJ 3 sigma + torsion (pair_style airebo, CH.airebo)"),
    "tersoff": ("tersoff", "BNC.tersoff", ("C",),
                "Tersoff form, Lindsay-Broido 2010 carbon row of BNC.tersoff (Kinaci et al. 2012)"),
}


def kc_pair_style(cutoff_A: float, taper: bool | int, fmt: str = ".6f") -> str:
    """The ``kolmogorov/crespi/full`` sub-style with its cutoff (Angstrom) and taper flag."""
    return f"kolmogorov/crespi/full {cutoff_A:{fmt}} {int(bool(taper))}"


def lammps_message(exc: Exception) -> str:
    """The one-line text of a LAMMPS exception, without its source-file references."""
    text = " ".join(str(exc).split())
    return re.sub(r"\s*\((?:\.\./)*src/[^)]*\)", "", text) or type(exc).__name__


class LammpsSession:
    """One LAMMPS instance (context manager).  All MPI ranks must call the same methods in the same order."""

    def __init__(self, *, log: str | None = None, screen: bool = False):
        self.lmp = new_lammps(screen=screen, log=log)
        self.rank = int(self.lmp.extract_setting("world_rank"))
        self.nprocs = int(self.lmp.extract_setting("world_size"))
        self.n_atoms = 0
        #: whether the last command was an evaluation (``evaluate_positions``): LAMMPS's setup then stands, and the
        #: next evaluation may skip it (any other command -- a fix, a minimisation, displace_atoms -- clears it)
        self._setup_current = False

    # --- plumbing ---------------------------------------------------------------------
    def command(self, cmd: str) -> None:
        self._setup_current = False
        try:
            self.lmp.command(cmd)
        except Exception as exc:  # the LAMMPS module raises plain Exceptions
            raise LammpsRunError(f"LAMMPS error: {lammps_message(exc)} (in '{cmd[:60]}')") from None

    def commands(self, cmds) -> None:
        for c in cmds:
            self.command(c)

    def close(self) -> None:
        if self.lmp is not None:
            self.lmp.close()
            self.lmp = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # --- structure ----------------------------------------------------------------------
    def read_data(self, path, header=("units metal", "atom_style full")) -> None:
        """Read a data file (e.g. :func:`atomistic.builder.write_lammps_data`): its box and atoms."""
        self.commands([*header, f"read_data {path}"])
        self.n_atoms = int(self.lmp.get_natoms())

    def create_atoms(self, bounds_A, positions_A, types=None, *, boundary: str = "p p p",
                     atom_style: str = "atomic", masses=None, extra=()) -> None:
        """A box ``bounds_A`` ((3, 2) lo, hi) holding atoms at ``positions_A`` ((n, 3), IDs 1..n).

        ``types``: (n,) atom types (all 1 by default); ``masses``: {type: mass} (carbon for every type by
        default); ``extra``: commands between the header (units, atom_style, boundary) and the box.
        """
        x = np.asarray(positions_A, float).reshape(-1, 3)
        n = len(x)
        types = [1] * n if types is None else [int(t) for t in types]
        n_types = max(types) if types else 1
        masses = masses or {t: CARBON_MASS for t in range(1, n_types + 1)}
        b = [float(v) for v in np.asarray(bounds_A, float).ravel()]       # Python floats: repr is the number
        self.commands(["units metal", f"atom_style {atom_style}", "atom_modify map array sort 0 0.0",
                       f"boundary {boundary}", *extra,
                       f"region box block {b[0]!r} {b[1]!r} {b[2]!r} {b[3]!r} {b[4]!r} {b[5]!r} "
                       "units box", f"create_box {n_types} box", *[f"mass {t} {m}" for t, m in masses.items()]])
        self.lmp.create_atoms(n, list(range(1, n + 1)), types, [float(v) for v in x.ravel()])
        self.n_atoms = int(self.lmp.get_natoms())
        if self.n_atoms != n:
            raise LammpsRunError(f"LAMMPS created {self.n_atoms} of {n} atoms (some outside the box)")

    # --- state ----------------------------------------------------------------------------
    def gather(self, name: str) -> np.ndarray:
        """(n_atoms, 3) per-atom vector ('x' or 'f') over all ranks, ordered by atom ID."""
        c = self.lmp.gather_atoms(name, 1, 3)
        return np.ctypeslib.as_array(c).reshape(-1, 3).copy()

    def scatter(self, name: str, values: np.ndarray) -> None:
        """Set the (n_atoms, 3) per-atom vector ``name`` ('x'), ordered by atom ID, on all ranks."""
        v = np.ascontiguousarray(values, dtype=np.float64).ravel()
        self.lmp.scatter_atoms(name, 1, 3, np.ctypeslib.as_ctypes(v))

    def positions_A(self) -> np.ndarray:
        return self.gather("x")

    def set_positions_A(self, x: np.ndarray) -> None:
        self.scatter("x", x)

    def forces_eV_per_A(self) -> np.ndarray:
        return self.gather("f")

    def run0(self) -> None:
        """Energy and forces of the current state (``run 0 post no``)."""
        self.command("run 0 post no")

    def evaluate_positions(self, x_A: np.ndarray) -> tuple[float, np.ndarray]:
        """(energy eV, (n_atoms, 3) forces eV/A after the active fixes) at positions ``x_A`` (by atom ID).

        The first evaluation after any other command runs LAMMPS's full setup (``run 0 post no``: init, neighbour
        lists, ~half the cost of a call at L = 5 nm); the next ones run one step with no integrator and no setup
        (``run 1 pre no post no``): the atoms stay where they were put, the forces, the fixes (setforce,
        aveforce) and the thermo energy are computed at the step, and LAMMPS's own neighbour check (``neigh_modify
        check yes``: rebuild when an atom moved more than half the skin) keeps the lists valid.  (``run 0 pre no``
        computes nothing.)  Same numbers as ``run 0`` (tests/test_newton.py)."""
        self.scatter("x", x_A)
        reuse = self._setup_current
        self.command("run 1 pre no post no" if reuse else "run 0 post no")
        self._setup_current = True
        return self.energy_eV(), self.gather("f")

    def energy_eV(self) -> float:
        """The potential energy of the last evaluation (thermo ``pe``)."""
        return float(self.lmp.get_thermo("pe"))

    def box_lengths_A(self) -> tuple[float, float, float]:
        lo, hi = self.lmp.extract_box()[:2]
        return tuple(float(h - l) for l, h in zip(lo, hi))

    def minimize(self, ftol_eV_per_A: float, max_iterations: int, max_evaluations: int) -> None:
        """LAMMPS ``minimize 0 ftol maxiter maxeval`` (energy tolerance off: the force decides)."""
        self.command(f"minimize 0.0 {ftol_eV_per_A:.6g} {int(max_iterations)} {int(max_evaluations)}")
