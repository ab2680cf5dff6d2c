"""Continuum model of a wide graphene nanoribbon on graphene: a 2D von Karman sheet (Sec. 5.2, Figs 13-14).

Laid out as the math goes: :mod:`.mesh` (structured grid) -> :mod:`.element` (membrane, bending,
interface energies per cell, with exact derivatives) -> :mod:`.model` (assembly into E, gradient and
sparse Hessian over the reduced unknowns) -> :mod:`.linalg` (sparse factorisation/eigen-solver for the
path following of :mod:`continuum.solver`) -> :mod:`.plan` (case -> model, mesh, why);
:mod:`.wide`: the infinitely wide sheet's 1D limit (Fig. 13's b -> infinity, ``wide_sheet_peak``).

    from gnrvdw.continuum.case import Case
    from gnrvdw.continuum.solver import solve_path
    from gnrvdw.continuum.plate import build, solver_options
    model, path, info = build(Case(20, 10, 0, "slide", 0.3), ("axial", "lateral", "normal"))
    states = solve_path(model, path, solver_options(step_nm=0.0025))

Imported eagerly: scipy.sparse and the plate's modules add 0.04 s to the rod's 0.42 s import (measured).
"""

from .linalg import SparseAlgebra
from .mesh import Grid, grid_for
from .model import FIELDS, PlateModel, PlateSpec
from .plan import auto_choice, build, check, solver_options
from .wide import WidePeak, WideSheet, wide_sheet_peak

__all__ = ["Grid", "grid_for", "PlateModel", "PlateSpec", "FIELDS", "SparseAlgebra", "build", "check",
           "auto_choice", "solver_options", "WideSheet", "WidePeak", "wide_sheet_peak"]
