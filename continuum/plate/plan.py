"""Choosing the plate model for a loading case: fields, mesh, memory estimate, why.

Modes: ``slide`` only (lateral and normal each free or fixed).  The peels need a large-rotation sheet
(the detached part turns by up to 90 degrees), which von Karman kinematics do not describe; they are
refused before any work.
"""

from __future__ import annotations

from ..errors import ParameterError
from ..ribbon.plan import check_mesh, lambda_x_nm, mesh_scale
from ..solver import LoadPath, SolverOptions
from .mesh import grid_for
from .model import PlateModel, PlateSpec

MODES = ("slide",)
#: cell size along the axis as a fraction of lambda_x (the rod's mesh, SLIDE_H_OVER_LAMBDA_X)
H_OVER_LAMBDA_X = 1.0 / 5.0
#: bytes per node of the sparse factor and Hessian, measured at 1e4 nodes (benchmarks/bench_plate.py:
#: SuperLU's L + U nnz ~ 190 per dof with the minimum-degree ordering, x 3 dofs x 12 bytes) plus the cell
#: arrays of the Hessian assembly (~18 kB per node in float64 temporaries); rounded up
BYTES_PER_NODE = 40_000
MEMORY_LIMIT_BYTES = 8 * 2**30


#: the slip test compares the grip work (trapezoid rule) with the stored energy.  An armchair sheet's force
#: has a quadratic term at the start (the registry is not symmetric about AB in the armchair direction: toward
#: AA it stiffens), so the trapezoid over a first step of a/64 is off by ~0.3 % of the work; above the rod's
#: 0.2 % relative tolerance once the sheet is wide enough for the work to beat the 2e-5 eV floor (b > ~5 nm).
#: Real slips of a sheet release tens of per cent of a step's work.
RELEASE_REL = 1e-2


#: model.why's words for the grip edge ([continuum] plate_edge)
EDGE_WHY = {"rigid": "the pulled edge displaced as a whole (plate_edge = 'rigid')",
            "axial": "the pulled edge's axial displacement prescribed, its nodes otherwise free (plate_edge = 'axial')"}


def solver_options(step_nm: float) -> SolverOptions:
    """The rod's path-following options with the plate's slip tolerance (see RELEASE_REL) and step control: after
    a retried step or a slip the next trial keeps the accepted size (``hold_step_after_retry``).  Each aborted
    trial on a sheet costs factorisations; along the b = L = 100 nm zigzag curve this saves 58 of 210 (CPU -17 %,
    the same slips and forces to 1.4e-4 of the peak; ``benchmarks/bench_plate.py --curve-sizes``)."""
    return SolverOptions(step_nm=step_nm, release_rel=RELEASE_REL, hold_step_after_retry=True)


def refuse(mode: str) -> None:
    if mode not in MODES:
        raise ParameterError(f"[continuum] fidelity = 'plate': mode = {mode!r} not supported; allowed: "
                             f"{', '.join(MODES)} (the peels turn the sheet beyond von Karman's moderate rotations)")


def grid_of(case):
    """The grid and why.  A pinned mesh_nm obeys the rod's limits (``ribbon.plan.check_mesh``: the same lambda_x
    along the axis); "auto" keeps lambda_x/5 also for the armchair bifurcation, where the rod refines to
    lambda_x/10: in 2D that would cost 4x the cells, and the error estimate reports what it leaves (~2 %)."""
    check_mesh(case)
    scale = mesh_scale()
    note = f" (x{scale:g}: the error estimate's coarse rerun)" if scale != 1.0 else ""
    lx = lambda_x_nm(case)
    if case.mesh_nm != "auto":
        h = float(case.mesh_nm) * scale
        why = f"cells {h:.4g} nm as set by mesh_nm{note}"
    else:
        h = min(H_OVER_LAMBDA_X * lx, case.length_nm / 20.0) * scale
        why = (f"cells <= {h:.4g} nm = min(lambda_x/5, L/20) (lambda_x = {lx:.3g} nm), >= 2 across the width"
               f"{note}")
    g = grid_for(case.length_nm, case.width_nm, h, strip_nm=case.grip_nm)
    if case.grip_nm > 0:
        why += f", {case.grip_nm:.4g} nm grip strip in whole cells"
    return g, why


def memory_estimate_bytes(n_nodes: int) -> int:
    return int(n_nodes * BYTES_PER_NODE)


def check(case) -> None:
    """One-line ParameterError for a case the plate cannot do, before any work."""
    refuse(case.mode)
    if case.grip_rotation == "free":
        raise ParameterError("[continuum] grip_rotation = 'free': the plate's grip is the pulled edge displaced as a "
                             "whole (no in-plane rotation); allowed with fidelity = 'plate': 'auto', 'clamped'")
    g, _ = grid_of(case)
    need = memory_estimate_bytes(g.n_nodes)
    if need > MEMORY_LIMIT_BYTES:
        raise ParameterError(f"[continuum] fidelity = 'plate': {g.n_nodes} nodes ({g.nx + 1} x {g.ny + 1}) need about "
                             f"{need / 2**30:.1f} GiB, more than the {MEMORY_LIMIT_BYTES / 2**30:.0f} GiB allowed; "
                             f"use a coarser mesh_nm or a smaller ribbon")


def build(case, fields: tuple[str, ...]):
    """(model, path, info) for a slide; ``fields`` as chosen by the rod's ``fields_for``."""
    check(case)
    g, why_m = grid_of(case)
    spec = PlateSpec(g, case.angle_deg, fields, ("axial",), case.material, case.interface, edge=case.plate_edge,
                     grip_nm=case.grip_nm)
    model = PlateModel(spec)
    why = (f"2D sheet: Q1 cells (membrane von Karman, shear at the cell centre), finite-difference bending, "
           f"interface {spec.gauss}x{spec.gauss} Gauss points per cell; grip: {EDGE_WHY[spec.edge]}"
           + (f", with the {model.grip_cells_along * g.hx:.3g} nm strip behind it (grip_nm {spec.grip_nm:g})"
              if model.grip_cells_along else "") + "; "
           f"{why_m}: {g.nx} x {g.ny} cells of {g.hx:.3g} x {g.hy:.3g} nm")
    info = {"fidelity": "plate", "fields": list(fields), "dofs": model.n_dofs, "mesh_nm": g.hx, "why": why,
            "nodes": g.n_nodes, "cells": [g.nx, g.ny], "h_min_nm": min(g.hx, g.hy), "h_max_nm": max(g.hx, g.hy),
            "prescribed": ["axial"], "grip_rotation": "clamped" if "lateral" in fields else None,
            "plate_edge": spec.edge, "grip_strip_nm": model.grip_cells_along * g.hx,
            "memory_estimate_MiB": round(memory_estimate_bytes(g.n_nodes) / 2**20, 1)}
    return model, LoadPath("axial", case.end_displacement_nm), info


def soliton_width_nm(case) -> float:
    """Width over which a strain soliton spreads: ~3 lambda_x (the FWHM of Fig. 4d is ~14 nm = 2.9 lambda_x)."""
    return 3.0 * lambda_x_nm(case)


def auto_choice(case) -> tuple[bool, str]:
    """(use the plate?, why) for fidelity = "auto".

    The rod holds each cross-section straight (in-plane beam): right while the width is small against the
    soliton's extent, so that the soliton cannot turn inside the ribbon.  The paper finds 2D (inclined)
    solitons for b > 10 nm (Sec. 5.2.2, Fig. 14) and a rod-like ribbon for b ~ 1 nm; the ratio of the
    in-plane bending stiffness over a soliton width to the interface's, Et b^3 / (12 w^4) against k b with
    w = 3 lambda_x and k = Et / lambda_x^2, is (b / w)^2 * 81 / 12: it reaches 1 at b ~ 0.4 w ~ 5.6 nm
    and the soliton can no longer bend the ribbon as a beam: the plate is used above 1.
    """
    if case.mode not in MODES:
        return False, f"rod: mode {case.mode!r} is not a plate mode"
    w = soliton_width_nm(case)
    ratio = (case.width_nm / w) ** 2 * 81.0 / 12.0
    says = (f"(in-plane bending / interface stiffness over a soliton width {w:.3g} nm = (b / w)^2 x 81/12 = "
            f"{ratio:.3g}")
    if ratio > 1.0:
        return True, f"plate: width {case.width_nm:g} nm {says} > 1: the soliton is 2D)"
    return False, f"rod: width {case.width_nm:g} nm {says} <= 1: the cross-section stays straight)"


__all__ = ["MODES", "build", "check", "auto_choice", "refuse", "grid_of", "memory_estimate_bytes", "solver_options"]
