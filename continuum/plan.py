"""From a loading case to a model: the rod (:mod:`continuum.ribbon`) or the plate (:mod:`continuum.plate`), and why.

The choice sits above both models: ``fidelity = "plate"``, or "auto" for a wide ribbon
(``continuum.plate.plan.auto_choice``), builds the 2D sheet, every other fidelity the rod.  ``check`` refuses what
``build`` would, without building.
"""

from __future__ import annotations

from .case import Case
from .errors import ParameterError
from .plate import plan as plate_plan
from .ribbon import plan as rod_plan
from .solver import LoadPath


def uses_plate(case: Case) -> tuple[bool, str]:
    """(build the plate?, why): the scene's fidelity, or the width rule of ``plate.plan.auto_choice`` for "auto"."""
    return plate_plan.auto_choice(case) if case.fidelity == "auto" else (case.fidelity == "plate", "")


def check(case: Case) -> None:
    """Everything ``build`` would refuse (one-line ParameterError), without building: the fields the mode needs,
    a pinned mesh too coarse, what the plate cannot do."""
    rod_plan.fields_for(case)
    rod_plan.check_mesh(case)
    if uses_plate(case)[0]:
        plate_plan.check(case)


def build(case: Case) -> tuple[object, LoadPath, dict]:
    """The model (a RibbonModel or a PlateModel), its load path and the ``model`` record (fidelity, fields, dofs,
    mesh_nm, why)."""
    use_plate, why_auto = uses_plate(case)
    fields, why_f = rod_plan.fields_for(case)
    if use_plate:
        if case.edges is not None:
            raise ParameterError("[continuum] edges: the edge term is the rod's; the plate has none")
        model, path, info = plate_plan.build(case, fields)
        info["why"] = "; ".join(x for x in (why_auto, info["why"], why_f) if x)
        return model, path, info
    model, path, info = rod_plan.build_rod(case, fields, why_f)
    info["why"] = "; ".join(x for x in (why_auto, info["why"]) if x)
    return model, path, info


__all__ = ["check", "build", "uses_plate"]
