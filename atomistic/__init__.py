"""gnrvdw.atomistic: ASE builders, LAMMPS runs (Kolmogorov-Crespi between layers), MDAnalysis analysis.

Imports no sibling package.  Lengths at this package's public edges are in nm
(LAMMPS works in metal units, Angstrom and eV, inside).
"""

from .lammps_loader import LammpsUnavailable, lammps_module, new_lammps, potential_file, potentials_dir

__all__ = ["LammpsUnavailable", "lammps_module", "new_lammps", "potential_file", "potentials_dir"]
