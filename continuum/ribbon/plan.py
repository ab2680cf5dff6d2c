"""Choosing the model for a loading case: which fields, which mesh, and why (``mesh_nm = "auto"``).

Only what the case needs: a ``fixed`` constraint removes its field; the 90-degree
peel (mode ``peel``) drops the lateral field because nothing loads it (no
in-plane force on the ribbon, the adhered part stays in AB registry, Sec. 5.1);
the mesh resolves lambda_z ~ 0.32 nm where the ribbon peels and lambda_x ~ 4.85 nm
where it slides, fine only where it peels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import closed_form as cf
from ..errors import ParameterError
from ..parameters import InterfaceParams, MaterialParams
from . import mesh as _mesh
from ..loading import MODES as LOADING_MODES
from .model import RibbonModel, RibbonSpec
from .solver import LoadPath

MODES = tuple(LOADING_MODES)
FIDELITIES = ("auto", "rod", "rod-planar", "rod-inplane", "chain", "plate")
GRIP_ROTATIONS = ("auto", "clamped", "free")

#: mesh spacing as a fraction of the characteristic lengths (mesh-convergence tests: the peak forces
#: change < 1e-3 relative when halved)
PEEL_H_OVER_LAMBDA_Z = 1.0 / 5.0
SLIDE_H_OVER_LAMBDA_X = 1.0 / 5.0
#: the detached part makes >= 20 deg with the substrate in peel-fixed / slide-lifted (theta_c ~ 24 deg,
#: Eq 44), so it is at most delta_z / sin(20 deg) = 2.92 delta_z long; plus the ~2 nm interaction zone
DETACHED_PER_LIFT = 2.92
FRONT_MARGIN_NM = 3.0


@dataclass(frozen=True)
class Case:
    """A loading case for the ribbon model (what a scene asks for), internal units nm."""

    length_nm: float
    width_nm: float
    angle_deg: float = 0.0
    mode: str = "slide"
    end_displacement_nm: float = 0.6
    lift_nm: float = 0.0
    lateral: str = "free"
    normal: str = "free"
    material: MaterialParams = field(default_factory=MaterialParams)
    interface: InterfaceParams = field(default_factory=InterfaceParams)
    fidelity: str = "auto"
    mesh_nm: float | str = "auto"
    grip_rotation: str = "auto"  # in-plane rotation of the pulled end: see grip_clamps_rotation_for
    grip_nm: float = 0.0  # rigid flat grip segment at the pulled end (RibbonSpec.grip_nm); 0 = a point grip

    def __post_init__(self):
        if self.mode not in MODES:
            raise ParameterError(f"mode = {self.mode!r}: allowed {', '.join(MODES)}")
        if self.fidelity not in FIDELITIES:
            raise ParameterError(f"[continuum] fidelity = {self.fidelity!r}: allowed {', '.join(FIDELITIES)}")
        if self.grip_rotation not in GRIP_ROTATIONS:
            raise ParameterError(f"[continuum] grip_rotation = {self.grip_rotation!r}: allowed "
                                 f"{', '.join(map(repr, GRIP_ROTATIONS))}")
        if not (isinstance(self.grip_nm, (int, float)) and 0.0 <= self.grip_nm < self.length_nm):
            raise ParameterError(f"[continuum] grip_nm = {self.grip_nm!r}: must be >= 0 and < length_nm "
                                 f"({self.length_nm:g})")
        for k in ("lateral", "normal"):
            if getattr(self, k) not in ("free", "fixed"):
                raise ParameterError(f"[constraints] {k} = {getattr(self, k)!r}: allowed 'free', 'fixed'")


def fields_for(case: Case) -> tuple[tuple[str, ...], str]:
    """The unknown fields and the reason."""
    m = LOADING_MODES[case.mode]
    fid = case.fidelity
    want = {"rod": ["axial", "lateral", "normal"], "rod-planar": ["axial", "normal"],
            "rod-inplane": ["axial", "lateral"], "chain": ["axial"], "plate": ["axial", "lateral", "normal"]}
    why = []
    if fid == "auto":
        fields = ["axial", "lateral", "normal"]
        if m.prescribed == ("normal",):
            fields.remove("lateral")
            why.append("lateral dropped: the 90-degree peel puts no in-plane load on the ribbon (Sec. 5.1)")
    else:
        fields = list(want[fid])
        why.append(f"fidelity {fid!r} set by the scene: fields {', '.join(fields)}")
    if case.lateral == "fixed" and "lateral" in fields:
        fields.remove("lateral")
        why.append("lateral fixed by the scene")
    if case.normal == "fixed" and "normal" in fields:
        fields.remove("normal")
        why.append("normal fixed by the scene")
    if m.leaves_substrate and "normal" not in fields:
        raise ParameterError(f"[continuum] fidelity = {fid!r} has no normal field, which mode = {case.mode!r} needs "
                             f"(allowed here: 'auto', 'rod', 'rod-planar')")
    return tuple(fields), "; ".join(why)


def mesh_for(case: Case) -> tuple[object, float | None, str]:
    """(nodes_nm, mesh_nm or None when graded, why)."""
    L = case.length_nm
    lz = cf.lambda_z(case.interface, case.material)
    lx = cf.lambda_x(case.interface, case.material)
    h_peel = PEEL_H_OVER_LAMBDA_Z * lz
    h_slide = min(SLIDE_H_OVER_LAMBDA_X * lx, L / 20.0)
    if case.mesh_nm != "auto":
        h = float(case.mesh_nm)
        return _mesh.uniform(L, h), h, f"uniform {h:.4g} nm as set by mesh_nm"
    if case.mode == "peel":
        h = min(h_peel, L / 20.0)
        return _mesh.uniform(L, h), h, (f"uniform {h:.4g} nm = lambda_z/5 (lambda_z = {lz:.3g} nm): the peel front "
                                        f"travels the whole ribbon")
    if case.mode == "slide":
        if case.normal == "free" and case.fidelity not in ("chain", "rod-inplane"):
            note = "; the normal field follows the registry locally (no peel front), so lambda_x sets the mesh"
        else:
            note = ""
        if math.isinf(lx):  # eps1 = 0: no corrugation, no slide length scale; h_slide is then L/20
            return _mesh.uniform(L, h_slide), h_slide, (f"uniform {h_slide:.4g} nm = L/20: no corrugation "
                                                        f"(eps1 = 0), so lambda_x is infinite")
        return _mesh.uniform(L, h_slide), h_slide, (f"uniform {h_slide:.4g} nm = lambda_x/5 (lambda_x = {lx:.3g} nm)"
                                                    + note)
    lift = case.end_displacement_nm if case.mode == "peel-fixed" else case.lift_nm
    extra = case.end_displacement_nm if case.mode == "slide-lifted" else 0.0
    fine_len = min(L, DETACHED_PER_LIFT * lift + FRONT_MARGIN_NM + extra)
    nodes = _mesh.graded(L, h_slide, min(h_peel, h_slide), L - fine_len)
    return nodes, None, (f"graded: {min(h_peel, h_slide):.4g} nm (lambda_z/5) over the last {fine_len:.3g} nm where the "
                         f"ribbon peels (detached length <= 2.92 x {lift:.3g} nm at >= 20 deg, + 3 nm front"
                         f"{' + slide distance' if extra else ''}), growing x1.25 to {h_slide:.4g} nm (lambda_x/5)")


def grip_clamps_rotation_for(case: Case) -> tuple[bool, str]:
    """Whether the grip holds the in-plane rotation of the pulled end, and why.

    The paper does not say how its ABAQUS grip is applied.  For the slides it is
    the end edge of the shell, displaced as a whole: every edge node gets the same
    axial displacement, so the edge cannot rotate in plane (and the MD grip, a
    rigid group of atoms, cannot either).  That clamp is what reproduces the
    unconstrained armchair peak of Fig. 10/12 (0.457 vs 0.458 F_y^max; with a free
    end rotation the ribbon leaves the straight path early and peaks at 0.411).
    For peel-fixed and slide-lifted the grip holds a lifted end, like the AFM tip
    the paper has in mind (Sec. 5.3): a free rotation there reproduces Figs 15-16
    (axial reaction 0.507 F_x^max; 0.535 with the clamp, against the paper's ~0.485).
    """
    if case.grip_rotation != "auto":
        return case.grip_rotation == "clamped", f"grip in-plane rotation {case.grip_rotation} (set by the scene)"
    if not LOADING_MODES[case.mode].leaves_substrate:
        return True, "grip clamps the end's in-plane rotation (the end edge is displaced as a whole)"
    return False, "grip leaves the lifted end's in-plane rotation free (a point grip, like an AFM tip)"


def prescribed_for(mode: str) -> tuple[str, ...]:
    return LOADING_MODES[mode].prescribed


def path_for(case: Case) -> LoadPath:
    m = LOADING_MODES[case.mode]
    if m.lift_phase:
        return LoadPath("lift-then-axial", case.lift_nm + case.end_displacement_nm, case.lift_nm)
    return LoadPath(m.controlled, case.end_displacement_nm)


def _with_grip_node(nodes, length_nm: float, grip_nm: float):
    """The mesh with a node exactly at the inner end of the rigid grip segment (the nearest node moved there)."""
    if grip_nm <= 0:
        return nodes
    nodes = np.array(nodes, dtype=float)
    target = length_nm - grip_nm
    i = int(np.argmin(np.abs(nodes - target)))
    if 0 < i < nodes.size - 1:
        nodes[i] = target
    else:
        nodes = np.sort(np.append(nodes, target))
    return nodes


def build(case: Case) -> tuple[RibbonModel, LoadPath, dict]:
    """The model, its load path and the ``model`` record (fidelity, fields, dofs, mesh_nm, why).

    ``fidelity = "plate"``, or "auto" for a wide ribbon, builds the 2D sheet of :mod:`continuum.plate` instead."""
    from ..plate import plan as _plate  # noqa: PLC0415 - the plate package builds on this one's solver
    use_plate, why_auto = _plate.auto_choice(case) if case.fidelity == "auto" else (case.fidelity == "plate", "")
    fields, why_f = fields_for(case)
    if use_plate:
        model, path, info = _plate.build(case, fields)
        info["why"] = "; ".join(x for x in (why_auto, info["why"], why_f) if x)
        return model, path, info
    nodes, h, why_m = mesh_for(case)
    nodes = _with_grip_node(nodes, case.length_nm, case.grip_nm)
    pres = tuple(p for p in prescribed_for(case.mode))
    clamp, why_g = grip_clamps_rotation_for(case)
    if "lateral" not in fields:
        why_g = ""
    if case.grip_nm > 0:
        why_g = (f"rigid flat grip segment over the last {case.grip_nm:g} nm (translates with the end: no stretch, "
                 f"bending or rotation inside it, like the MD grip)")
    spec = RibbonSpec(case.length_nm, case.width_nm, nodes, case.angle_deg, fields, pres,
                      case.material, case.interface, grip_clamps_rotation=clamp, grip_nm=case.grip_nm)
    model = RibbonModel(spec)
    fid = case.fidelity if case.fidelity != "auto" else "rod"
    why = "; ".join(x for x in (why_auto, f"1D ribbon (b << L): elastica in the axial-normal plane, in-plane beam, "
                                f"interface integrated with {spec.gauss_axis} Gauss points per element x "
                                f"{spec.gauss_width} across the width", why_f, why_m, why_g) if x)
    info = {"fidelity": fid, "fields": list(fields), "dofs": model.n_dofs, "mesh_nm": h, "why": why,
            "nodes": model.n_nodes, "h_min_nm": float(min(model.h)), "h_max_nm": float(max(model.h)),
            "prescribed": list(pres), "grip_rotation": ("clamped" if clamp else "free") if "lateral" in fields else None,
            "grip_nm": case.grip_nm, "grip_nodes": int(model.grip_nodes.size)}
    return model, path_for(case), info
