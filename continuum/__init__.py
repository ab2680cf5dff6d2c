"""gnrvdw.continuum: the periodic interlayer potential, closed forms, ribbon models and solvers.

Imports no sibling package.  Internal units: nm and eV (see :mod:`gnrvdw.units`).  A loading case
(:mod:`.case`) becomes a rod or a plate in :mod:`.plan`, path-followed by :mod:`.solver`; those are not imported
here: they add 0.39 s (scipy.linalg, scipy.sparse, both models) to this package's 0.19 s (measured), which a script
that only reads parameters or closed forms should not pay.
"""

from .errors import ParameterError, SolverError
from .parameters import InterfaceParams, MaterialParams, load_parameter_file, write_parameter_file
from .potential import InterfacePotential, start_stacking

__all__ = [
    "InterfaceParams", "MaterialParams", "InterfacePotential", "ParameterError", "SolverError",
    "load_parameter_file", "write_parameter_file", "start_stacking",
]
