"""gnrvdw.atomistic: ASE builders, LAMMPS runs (Kolmogorov-Crespi between layers), MDAnalysis analysis.

Imports no sibling package.  Lengths at this package's public edges are in nm
(LAMMPS works in metal units, Angstrom and eV, inside).  :func:`build` gives the structure as an ase.Atoms
(:mod:`.structure`; :func:`to_atoms` and :func:`system_from_atoms` convert to and from the System of
:mod:`.builder`), the quasi-static runs are in :mod:`.quasistatic`.
"""

from .errors import AtomisticSetupError, LammpsRunError
from .structure import build, system_from_atoms, to_atoms
from .lammps_loader import LammpsUnavailable, lammps_module, new_lammps, potential_file, potentials_dir

__all__ = ["build", "to_atoms", "system_from_atoms", "LammpsUnavailable", "lammps_module", "new_lammps",
           "potential_file", "potentials_dir", "AtomisticSetupError", "LammpsRunError"]
