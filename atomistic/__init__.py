"""gnrvdw.atomistic: ASE builders, LAMMPS runs (Kolmogorov-Crespi between layers), MDAnalysis analysis.

Imports no sibling package.  Lengths at this package's public edges are in nm
(LAMMPS works in metal units, Angstrom and eV, inside).
"""

from .errors import AtomisticSetupError, LammpsRunError
from .lammps_loader import LammpsUnavailable, lammps_module, new_lammps, potential_file, potentials_dir

__all__ = ["LammpsUnavailable", "lammps_module", "new_lammps", "potential_file", "potentials_dir",
           "AtomisticSetupError", "LammpsRunError", "build_system", "System", "RibbonSimulation",
           "QuasiStaticRun", "Interactions", "Minimiser", "Loading"]


def __getattr__(name):  # the builders and runners load on first use (scipy/ASE/LAMMPS stay lazy)
    if name in ("build_system", "System"):
        from . import build

        return getattr(build, name)
    if name in ("RibbonSimulation", "QuasiStaticRun", "Interactions", "Minimiser", "Loading"):
        from . import lammps_run

        return getattr(lammps_run, name)
    raise AttributeError(f"module 'atomistic' has no attribute {name!r}")
