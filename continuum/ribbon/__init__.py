"""Continuum model of a narrow graphene nanoribbon on graphene and its quasi-static solver.

Library API::

    from gnrvdw.continuum.ribbon import Case, build, solve_path, SolverOptions
    model, path, info = build(Case(length_nm=150, width_nm=1, mode="slide", end_displacement_nm=0.6,
                                   lateral="fixed", normal="fixed"))
    states = solve_path(model, path, SolverOptions(step_nm=0.0025))
    force_eV_per_nm = [s.reaction[0] for s in states]

Lower level: :class:`RibbonSpec` / :class:`RibbonModel` (energy, gradient, banded
Hessian), :func:`minimize`, :func:`init_path` / :func:`step` over the immutable
:class:`PathState`.
"""

from .mesh import graded, uniform
from .model import FIELDS, RibbonModel, RibbonSpec
from .plan import Case, build, fields_for, mesh_for
from .solver import (LoadPath, MinResult, PathState, SolverOptions, band_matvec, init_path, lowest_eigenpair,
                     minimize, solve_path, step)

__all__ = ["FIELDS", "RibbonModel", "RibbonSpec", "Case", "build", "fields_for", "mesh_for", "LoadPath",
           "MinResult", "PathState", "SolverOptions", "init_path", "step", "solve_path", "minimize",
           "lowest_eigenpair", "band_matvec", "uniform", "graded"]
