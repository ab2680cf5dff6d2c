"""Continuum model of a narrow graphene nanoribbon on graphene (a rod), path-followed by :mod:`continuum.solver`.

Library API::

    from gnrvdw.continuum.case import Case
    from gnrvdw.continuum.plan import build
    from gnrvdw.continuum.solver import SolverOptions, solve_path
    model, path, info = build(Case(length_nm=150, width_nm=1, mode="slide", end_displacement_nm=0.6,
                                   lateral="fixed", normal="fixed"))
    states = solve_path(model, path, SolverOptions(step_nm=0.0025))
    force_eV_per_nm = [s.reaction[0] for s in states]

(``build`` of :mod:`continuum.plan` builds this rod, or the plate of :mod:`continuum.plate` for a wide ribbon.)
Lower level here: :class:`RibbonSpec` / :class:`RibbonModel` (energy, gradient, banded Hessian),
:func:`build_rod`, :func:`fields_for`, :func:`mesh_for`; in :mod:`continuum.solver` :func:`minimize`,
:func:`init_path` / :func:`step` over the immutable :class:`PathState`.
"""

from .mesh import graded, uniform
from .model import FIELDS, RibbonModel, RibbonSpec
from .plan import build_rod, fields_for, mesh_for

__all__ = ["FIELDS", "RibbonModel", "RibbonSpec", "build_rod", "fields_for", "mesh_for", "uniform", "graded"]
