"""Choosing the rod model for a loading case: which fields, which mesh, and why (``mesh_nm = "auto"``).

:mod:`continuum.plan` decides between the rod and the plate; the plate obeys the mesh limits set here.

Only what the case needs: a ``fixed`` constraint removes its field; the 90-degree
peel (mode ``peel``) drops the lateral field because nothing loads it (no
in-plane force on the ribbon, the adhered part stays in AB registry, Sec. 5.1);
the mesh resolves lambda_z ~ 0.32 nm where the ribbon peels and lambda_x ~ 4.85 nm
where it slides, fine only where it peels.  A pinned ``mesh_nm`` too coarse for those
lengths is refused before any work (``check_mesh``); a load step past ``step_limit_nm`` is
refined by the engine adapter (the limits are measured, see PEEL_H_MAX_OVER_LAMBDA_Z and
PEEL_STEP_MAX_OVER_Z0).
"""

from __future__ import annotations

import contextlib
import contextvars
import math
from dataclasses import dataclass

import numpy as np

import gnrvdw.continuum.closed_form as cf
from ..case import Case
from ..errors import ParameterError
from ..loading import MODES as LOADING_MODES
from ..potential import InterfacePotential
from ..solver import LoadPath
import gnrvdw.continuum.ribbon.mesh as _mesh
from .edges import rest_registry
from .model import RibbonModel, RibbonSpec

#: mesh spacing of mesh_nm = "auto" as a fraction of the characteristic lengths (mesh-convergence tests: the
#: peak forces change < 1e-3 relative when halved; the armchair exception below)
PEEL_H_OVER_LAMBDA_Z = 1.0 / 5.0
SLIDE_H_OVER_LAMBDA_X = 1.0 / 5.0
#: an armchair-direction slide with the lateral field free peaks where the straight path bifurcates (Fig. 10,
#: Eq 38's two branches); that peak converges slowly (order ~1.4): on examples/slide_armchair_unconstrained.toml
#: (L = 150 nm) against h = 0.25 nm it is +5.4 % at h = 1.94, +2.7 % at 1.2, +2.1 % at lambda_x/5 = 0.97,
#: +0.5 % at 0.5 nm (+0.8 % against the extrapolated limit), with 123 spurious slips at 1.94 nm instead of 13-18.
#: The chiral 45-degree slide at lambda_x/5 is within 0.4 % of h = 0.5 nm, the zigzag ones within 0.1 %.
BIFURCATION_H_OVER_LAMBDA_X = 1.0 / 10.0
#: ... and the coarsest a scene may pin for it: ~+1.0 % at lambda_x/8 by the order-1.4 fit of those numbers
BIFURCATION_H_MAX_OVER_LAMBDA_X = 1.0 / 8.0

#: the coarsest spacing a scene may pin (mesh_nm = x), as fractions of the length it has to resolve, such that
#: peak force and initial stiffness are within ~1 % of the converged values.  Measured with uniform meshes
#: (the actual spacing L / ceil(L / h) is what is checked):
#: * peel (lambda_z), examples/peel_L7.toml at step 0.01 nm against h = 0.04 nm: initial stiffness +29.6 % at
#:   h = 2 lambda_z, +2.74 % at lambda_z, +1.68 % at 0.87 lambda_z, +0.82 % at 0.75 lambda_z (0.24 nm), +0.18 % at
#:   lambda_z/2, +0.011 % at lambda_z/4 (order 4); peak -4.2 %, -0.10 %, -0.03 % at 2, 1, 0.75 lambda_z; the
#:   plateau is lost (no steady force found) at 1.5 lambda_z.  mesh_nm = 1.5 gives peak +69 %, stiffness 34 for 14
#:   N/m and a spurious slip every node.  peel-fixed (examples/peel_fixed_zigzag_L100.toml) uniform 0.24 nm:
#:   peak Fz -0.01 %, stiffness +0.98 % against 0.12 nm;
#: * slide (lambda_x; the soliton's FWHM is ~3 lambda_x), against h = 0.25 nm: constrained zigzag L = 150 nm,
#:   stiffness +0.94 % and peak -0.02 % at lambda_x/2 (2.4 nm); unconstrained zigzag: peak +0.42 %, stiffness
#:   +0.68 % at lambda_x/2.5 (1.94 nm), +1.5 %, +1.8 % at 0.66 lambda_x, +4.9 %, +4.1 % at lambda_x (order 2);
#:   +0.46 %, +0.74 % at 2.0 nm, +0.55 %, +0.87 % at 2.2 nm; at 2.4 nm the unconstrained solve fails (no stable
#:   equilibrium at 0.59 nm), hence 0.45 lambda_x (2.18 nm);
#:   short ribbons (L = 5 nm, unconstrained zigzag): 2 elements of 2.5 nm give peak +0.16 %, stiffness +1.5 %;
#: * the armchair bifurcation: BIFURCATION_H_MAX_OVER_LAMBDA_X.
PEEL_H_MAX_OVER_LAMBDA_Z = 0.75
SLIDE_H_MAX_OVER_LAMBDA_X = 0.45

#: the largest load step (the scene always pins it), measured on the same scenes at the auto mesh:
#: * peel: the initial stiffness is read from the points below 10 % of the peak's displacement (0.041 z0,
#:   validation.metrics.initial_stiffness) and needs four of them for its quadratic; the solver starts with
#:   steps of 1/8, 1/4, 1/2 of step_nm, so step_nm <= 0.047 z0.  Against step 0.0025 nm (z0 = 0.334 nm):
#:   -15.7 % at z0/10 (the previous limit), -9.9 % at 0.02 nm, -0.76 % at 0.015, -0.69 % at 0.0125, -0.94 % at
#:   0.01 (the default), -0.20 % at 0.005 nm; peak and plateau within 0.02 % at all of them.  z0/25 = 0.0134 nm;
#: * slide: the force has period >= sqrt(3) a / 2 (Eq 36); unconstrained zigzag at a/8 (0.0177 nm): peak -0.58 %,
#:   stiffness -0.58 %, period 0.1239 nm (sqrt(3) a / 2 = 0.1230) against step a/114.
#: * the armchair bifurcation (lateral free): its peak is where the straight path leaves its branch, which the
#:   load grid has to land near; L = 30 nm against step 0.0025 nm (peak 23.518 eV/nm, 5 slips): +0.05 % at
#:   0.00125, 0.00 % at 0.005, -1.04 % at a/24, -0.36 % at a/16, -2.37 % (7 slips) at a/12, -2.39 % (9 slips) at a/8.
PEEL_STEP_MAX_OVER_Z0 = 1.0 / 25.0
SLIDE_STEP_MAX_OVER_A = 1.0 / 8.0
BIFURCATION_STEP_MAX_OVER_A = 1.0 / 28.0

#: the error estimate's coarse rerun (validation.accuracy) multiplies every spacing by this factor after the
#: limits are checked (on what the scene asked for)
_MESH_SCALE: contextvars.ContextVar[float] = contextvars.ContextVar("mesh_scale", default=1.0)


@contextlib.contextmanager
def coarsened(factor: float):
    """Within the block every mesh built here (rod and plate) is ``factor`` times coarser (nested blocks multiply)."""
    token = _MESH_SCALE.set(_MESH_SCALE.get() * float(factor))
    try:
        yield
    finally:
        _MESH_SCALE.reset(token)


def mesh_scale() -> float:
    """The factor of the enclosing ``coarsened`` blocks (1 outside them)."""
    return _MESH_SCALE.get()


#: the detached part makes >= 20 deg with the substrate in peel-fixed / slide-lifted (theta_c ~ 24 deg,
#: Eq 44), so it is at most delta_z / sin(20 deg) = 2.92 delta_z long; plus the ~2 nm interaction zone
DETACHED_PER_LIFT = 2.92
FRONT_MARGIN_NM = 3.0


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


#: how close to the armchair direction a slide still peaks at a (now imperfect) bifurcation of the straight
#: path, which needs the same fine mesh and load step: a ribbon at 90 +- 0.01 deg leaves it at the same point
#: as the perfect one (tests/test_hard_cases.py), one at 90.5 deg only slightly earlier
NEAR_ARMCHAIR_DEG = 2.0


def _is_armchair(angle_deg: float) -> bool:
    """Within NEAR_ARMCHAIR_DEG of the armchair direction modulo the lattice's 60-degree symmetry (30, 90, 150
    deg from zigzag)."""
    return abs(((angle_deg - 30.0) + 30.0) % 60.0 - 30.0) < NEAR_ARMCHAIR_DEG


def _bifurcates(case: Case) -> bool:
    """A slide whose peak is the armchair bifurcation (lateral field free, see BIFURCATION_H_OVER_LAMBDA_X)."""
    return (not LOADING_MODES[case.mode].leaves_substrate and case.lateral == "free" and case.fidelity not in ("chain", "rod-planar")
            and _is_armchair(case.angle_deg))


def mesh_limit_nm(case: Case) -> tuple[float, str]:
    """The coarsest uniform spacing a scene may pin for this case, and the length it resolves (see the constants).

    lambda_x may be infinite (no corrugation, eps1 = 0): then only lambda_z (peels) limits the mesh."""
    lz = cf.lambda_z_nm(case.interface, case.material)
    lx = lambda_x_nm(case)
    peel = (PEEL_H_MAX_OVER_LAMBDA_Z * lz, f"{PEEL_H_MAX_OVER_LAMBDA_Z:g} lambda_z (lambda_z = {lz:.3g} nm)")
    if _bifurcates(case):
        slide = (BIFURCATION_H_MAX_OVER_LAMBDA_X * lx, f"lambda_x/{1 / BIFURCATION_H_MAX_OVER_LAMBDA_X:g} for the armchair "
                                                   f"bifurcation (lambda_x = {lx:.3g} nm)")
    else:
        slide = (SLIDE_H_MAX_OVER_LAMBDA_X * lx, f"{SLIDE_H_MAX_OVER_LAMBDA_X:g} lambda_x (lambda_x = {lx:.3g} nm)")
    m = LOADING_MODES[case.mode]
    if m.steady_force:          # the peel front travels the whole ribbon
        return peel
    if not m.leaves_substrate:  # a slide
        return slide
    return min(peel, slide)  # peel-fixed, slide-lifted: a peel front and a sliding part on one uniform mesh


def check_mesh(case: Case) -> None:
    """One-line ParameterError for a pinned mesh_nm too coarse for the case's length scales (before any work)."""
    if case.mesh_nm == "auto":
        return
    h = float(case.mesh_nm)
    actual = case.length_nm / max(2, math.ceil(case.length_nm / h - 1e-9))  # what mesh.uniform makes of it
    limit, what = mesh_limit_nm(case)
    if actual > limit * (1 + 1e-9):
        raise ParameterError(f"[continuum] mesh_nm = {case.mesh_nm!r}: too coarse for mode = {case.mode!r} "
                             f"(spacing {actual:.4g} nm); must be <= {limit:.4g} nm = {what}, for peak force and "
                             f"stiffness within ~1 % (or 'auto')")


def step_limit_nm(case: Case) -> tuple[float, str]:
    """The largest load step for this case, and why (see PEEL_STEP_MAX_OVER_Z0, SLIDE_STEP_MAX_OVER_A)."""
    ip = case.interface
    if _bifurcates(case):
        return BIFURCATION_STEP_MAX_OVER_A * ip.bond_nm, ("a/28: the peak of an armchair slide with the lateral "
                                                          "field free is a bifurcation the load grid must land near")
    if not LOADING_MODES[case.mode].leaves_substrate or LOADING_MODES[case.mode].lift_phase:
        return SLIDE_STEP_MAX_OVER_A * ip.bond_nm, "a/8: the force period is >= sqrt(3) a/2 (Eq 36)"
    return PEEL_STEP_MAX_OVER_Z0 * ip.z0_nm, ("z0/25: the initial stiffness needs four points below 10 % of the "
                                              "peak's displacement (0.41 z0)")


def lambda_x_nm(case: Case) -> float:
    """lambda_x of the case (Eq 24), inf without corrugation (eps1 = 0)."""
    try:
        return cf.lambda_x_nm(case.interface, case.material)
    except ZeroDivisionError:  # no corrugation: nothing varies along the axis on the substrate
        return math.inf


@dataclass(frozen=True)
class MeshPlan:
    """The rod's mesh as numbers, before any node exists: uniform at ``h_nm`` (graded: ``h_fine_nm`` over the last
    ``length_nm - fine_from_nm``, growing x1.25 to ``h_nm`` toward the tail), and why.  ``nodes()`` builds it;
    ``n_nodes()`` counts it without building (what a memory estimate of a 1e9 nm ribbon needs)."""

    length_nm: float
    h_nm: float
    why: str
    h_fine_nm: float | None = None
    fine_from_nm: float = 0.0

    @property
    def graded(self) -> bool:
        return self.h_fine_nm is not None

    def nodes(self) -> np.ndarray:
        if self.graded:
            return _mesh.graded(self.length_nm, self.h_nm, self.h_fine_nm, self.fine_from_nm)
        return _mesh.uniform(self.length_nm, self.h_nm)

    def n_nodes(self) -> float:
        def uniform(length, h):
            return max(2.0, math.ceil(length / h - 1e-9)) + 1.0
        if not self.graded or self.h_fine_nm >= self.h_nm or self.fine_from_nm <= 0:
            return uniform(self.length_nm, min(self.h_nm, self.h_fine_nm or self.h_nm))
        fine = self.length_nm - self.fine_from_nm
        grading = math.log(self.h_nm / self.h_fine_nm) / math.log(1.25)   # the x1.25 steps between the spacings
        return uniform(fine, self.h_fine_nm) + grading + self.fine_from_nm / self.h_nm


def mesh_plan(case: Case) -> MeshPlan:
    """The mesh of a case (rules and their measurements above).  A pinned mesh_nm is checked first (check_mesh)."""
    check_mesh(case)
    scale = mesh_scale()
    note = f" (x{scale:g}: the error estimate's coarse rerun)" if scale != 1.0 else ""
    L = case.length_nm
    lz = cf.lambda_z_nm(case.interface, case.material)
    lx = lambda_x_nm(case)
    m = LOADING_MODES[case.mode]
    h_peel = PEEL_H_OVER_LAMBDA_Z * lz * scale
    h_slide = min(SLIDE_H_OVER_LAMBDA_X * lx, L / 20.0) * scale
    if case.mesh_nm != "auto":
        h = float(case.mesh_nm) * scale
        return MeshPlan(L, h, f"uniform {h:.4g} nm as set by mesh_nm{note}")
    if m.steady_force:      # the peel front travels the whole ribbon
        h = min(PEEL_H_OVER_LAMBDA_Z * lz, L / 20.0) * scale
        return MeshPlan(L, h, f"uniform {h:.4g} nm = lambda_z/5 (lambda_z = {lz:.3g} nm): the peel front travels "
                              f"the whole ribbon{note}")
    if not m.leaves_substrate:  # a slide: lambda_x everywhere
        if _bifurcates(case):
            h = min(BIFURCATION_H_OVER_LAMBDA_X * lx, L / 20.0) * scale
            return MeshPlan(L, h, f"uniform {h:.4g} nm = lambda_x/10 (lambda_x = {lx:.3g} nm), refined from "
                                  f"lambda_x/5: the peak of an armchair slide with the lateral field free is the "
                                  f"bifurcation of the straight path, +2 % at lambda_x/5, +0.8 % at lambda_x/10{note}")
        if math.isinf(lx):  # eps1 = 0: no corrugation, no slide length scale; h_slide is then L/20
            return MeshPlan(L, h_slide, f"uniform {h_slide:.4g} nm = L/20: no corrugation (eps1 = 0), so lambda_x "
                                        "is infinite")
        why_n = ("; the normal field follows the registry locally (no peel front), so lambda_x sets the mesh"
                 if case.normal == "free" and case.fidelity not in ("chain", "rod-inplane") else "")
        return MeshPlan(L, h_slide, f"uniform {h_slide:.4g} nm = min(lambda_x/5, L/20) (lambda_x = {lx:.3g} nm)"
                                    f"{why_n}{note}")
    # only the lifted end peels (peel-fixed, slide-lifted): fine there, lambda_x elsewhere
    lift = case.end_displacement_nm if m.controlled == "normal" else case.lift_nm
    extra = case.end_displacement_nm if m.lift_phase else 0.0
    fine_len = min(L, DETACHED_PER_LIFT * lift + FRONT_MARGIN_NM + extra)
    h_fine = min(h_peel, h_slide)
    return MeshPlan(L, h_slide, f"graded: {h_fine:.4g} nm (lambda_z/5) over the last {fine_len:.3g} nm where the "
                                f"ribbon peels (detached length <= 2.92 x {lift:.3g} nm at >= 20 deg, + 3 nm front"
                                f"{' + slide distance' if extra else ''}), growing x1.25 to {h_slide:.4g} nm "
                                f"(lambda_x/5){note}", h_fine_nm=h_fine, fine_from_nm=L - fine_len)


def mesh_for(case: Case) -> tuple[object, float | None, str]:
    """(nodes_nm, mesh_nm or None when graded, why): ``mesh_plan(case)`` built."""
    mp = mesh_plan(case)
    return mp.nodes(), (None if mp.graded else mp.h_nm), mp.why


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


def build_rod(case: Case, fields: tuple[str, ...], why_fields: str = "") -> tuple[RibbonModel, LoadPath, dict]:
    """The rod's model, its load path and the ``model`` record (fidelity, fields, dofs, mesh_nm, why); ``fields``
    and ``why_fields`` as chosen by ``fields_for`` (:func:`continuum.plan.build` decides between rod and plate)."""
    nodes, h, why_m = mesh_for(case)
    nodes = _with_grip_node(nodes, case.length_nm, case.grip_nm)
    pres = tuple(p for p in prescribed_for(case.mode))
    clamp, why_g = grip_clamps_rotation_for(case)
    if "lateral" not in fields:
        why_g = ""
    if case.grip_nm > 0:
        why_g = (f"rigid flat grip segment over the last {case.grip_nm:g} nm (translates with the end: no stretch, "
                 f"bending or rotation inside it, like the MD grip)")
    registry, why_e = (0.0, 0.0, 0.0), ""
    if case.edges is not None:      # the MD ribbon relaxes to its edges' rest before it is loaded: start there
        registry = tuple(rest_registry(case.edges, InterfacePotential(case.interface, case.angle_deg), case.width_nm))
        why_e = ("edge term at each long edge, started at its rest registry (" +
                 ", ".join(f"{1e3 * x:+.2f}" for x in registry) + " pm axial, lateral, normal off AB)")
    spec = RibbonSpec(case.length_nm, case.width_nm, nodes, case.angle_deg, fields, pres,
                      case.material, case.interface, grip_clamps_rotation=clamp, grip_nm=case.grip_nm,
                      edges=case.edges, registry_nm=registry)
    model = RibbonModel(spec)
    fid = case.fidelity if case.fidelity != "auto" else "rod"
    why = "; ".join(x for x in (f"1D ribbon (b << L): elastica in the axial-normal plane, in-plane beam, "
                                f"interface integrated with {spec.gauss_axis} Gauss points per element x "
                                f"{spec.gauss_width} across the width", why_fields, why_m, why_g, why_e) if x)
    info = {"fidelity": fid, "fields": list(fields), "dofs": model.n_dofs, "mesh_nm": h, "why": why,
            "nodes": model.n_nodes, "h_min_nm": float(min(model.h)), "h_max_nm": float(max(model.h)),
            "prescribed": list(pres), "grip_rotation": ("clamped" if clamp else "free") if "lateral" in fields else None,
            "grip_nm": case.grip_nm, "grip_nodes": int(model.grip_nodes.size)}
    return model, path_for(case), info
