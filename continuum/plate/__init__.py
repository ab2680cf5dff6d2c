"""Continuum model of a wide graphene nanoribbon on graphene: a 2D von Karman sheet (Sec. 5.2, Figs 13-14).

Laid out as the math goes: :mod:`.mesh` (structured grid) -> :mod:`.element` (membrane, bending,
interface energies per cell, with exact derivatives) -> :mod:`.model` (assembly into E, gradient and
sparse Hessian over the reduced unknowns) -> :mod:`.linalg` (sparse factorisation/eigen-solver for the
rod's path following, :mod:`continuum.ribbon.solver`) -> :mod:`.plan` (case -> model, mesh, why);
:mod:`.wide`: the infinitely wide sheet's 1D limit (Fig. 13's b -> infinity, ``wide_sheet_peak``).

    from gnrvdw.continuum.ribbon import Case, solve_path
    from gnrvdw.continuum.plate import build, solver_options
    model, path, info = build(Case(20, 10, 0, "slide", 0.3), ("axial", "lateral", "normal"))
    states = solve_path(model, path, solver_options(step_nm=0.0025))
"""

import importlib

#: the package's names and the modules they live in, imported on first use (PEP 562): a rod run asks the plan
#: whether a plate is needed, and should not pay for scipy.sparse and the plate's assembly (0.24 s) to hear no
_EXPORTS = {"SparseAlgebra": ".linalg", "Grid": ".mesh", "grid_for": ".mesh", "FIELDS": ".model",
            "PlateModel": ".model", "PlateSpec": ".model", "auto_choice": ".plan", "build": ".plan",
            "check": ".plan", "solver_options": ".plan", "WideSheet": ".wide", "WidePeak": ".wide",
            "wide_sheet_peak": ".wide"}


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["Grid", "grid_for", "PlateModel", "PlateSpec", "FIELDS", "SparseAlgebra", "build", "check",
           "auto_choice", "solver_options", "WideSheet", "WidePeak", "wide_sheet_peak"]
