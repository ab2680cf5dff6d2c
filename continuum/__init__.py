"""gnrvdw.continuum: the periodic interlayer potential, closed forms, ribbon models and solvers.

Imports no sibling package.  Internal units: nm and eV (see :mod:`gnrvdw.units`).
"""

from .errors import ParameterError, SolverError
from .parameters import InterfaceParams, MaterialParams, load_parameter_file, write_parameter_file
from .potential import InterfacePotential, start_stacking

__all__ = [
    "InterfaceParams", "MaterialParams", "InterfacePotential", "ParameterError", "SolverError",
    "load_parameter_file", "write_parameter_file", "start_stacking",
]
