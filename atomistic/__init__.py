"""gnrvdw.atomistic: ASE builders, LAMMPS runs (Kolmogorov-Crespi between layers), MDAnalysis analysis.

Imports no sibling package.  Lengths at this package's public edges are in nm
(LAMMPS works in metal units, Angstrom and eV, inside).  The builders are in :mod:`.build`, the quasi-static runs
in :mod:`.quasistatic`; this module imports only the light names below, so that a caller of :mod:`.lattice` or
:func:`potential_file` does not load scipy, ASE and MDAnalysis (1.3 s against 0.3 s measured).
"""

from .errors import AtomisticSetupError, LammpsRunError
from .lammps_loader import LammpsUnavailable, lammps_module, new_lammps, potential_file, potentials_dir

__all__ = ["LammpsUnavailable", "lammps_module", "new_lammps", "potential_file", "potentials_dir",
           "AtomisticSetupError", "LammpsRunError"]
