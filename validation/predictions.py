"""Closed-form predictions for a scene (the lines overlaid on curve.png and stored in result.json).

Which closed form applies depends on the mode, the orientation and the
constraints; where none applies the functions return None.  All forces in nN.
"""

from __future__ import annotations

import numpy as np

from continuum import closed_form as cf
from continuum.units import N_per_m_from_eV_per_nm2, nN_from_eV_per_nm

from .scene import Scene


def _is(angle: float, target: float) -> bool:
    """Orientation test modulo the lattice's 60-degree symmetry (0 ~ 60 ~ 120 zigzag; 30 ~ 90 armchair)."""
    return abs(((angle - target) + 30.0) % 60.0 - 30.0) < 1e-9


def force_curve(scene: Scene, d_nm: np.ndarray):
    """(label, force_nN) of the closed form along the controlled direction, or None."""
    ip, mp, b, L = scene.interface, scene.material, scene.ribbon.width_nm, scene.ribbon.length_nm
    mode, angle = scene.loading.mode, scene.ribbon.angle_deg
    lateral_fixed = scene.constraints.lateral == "fixed"
    normal_fixed = scene.constraints.normal == "fixed"
    d = np.asarray(d_nm, float)
    if mode == "peel":
        return "Eq (14) linear", nN_from_eV_per_nm(cf.K_z(b, L, ip, mp) * d)
    if mode != "slide":
        return None
    if _is(angle, 0.0):
        if lateral_fixed:
            label = "Eq (21)" + ("" if normal_fixed else " (normal fixed in theory)")
            return label, nN_from_eV_per_nm(cf.F_x(d, b, ip, mp))
        return "Eq (36)", nN_from_eV_per_nm(cf.F_x_unconstrained(d, b, ip, mp))
    if _is(angle, 30.0):
        if lateral_fixed:
            label = "Eq (31)" + ("" if normal_fixed else " (normal fixed in theory)")
            return label, nN_from_eV_per_nm(cf.F_y(d, b, ip, mp))
        return "Eq (41)", nN_from_eV_per_nm(cf.F_y_unconstrained(d, b, ip, mp))
    return None


def reference_values(scene: Scene) -> dict:
    """Closed-form numbers a reader compares the metrics with (nN, N/m, deg)."""
    ip, mp, b, L = scene.interface, scene.material, scene.ribbon.width_nm, scene.ribbon.length_nm
    mode, angle = scene.loading.mode, scene.ribbon.angle_deg
    out: dict = {}
    if mode in ("peel", "peel-fixed"):
        out["initial_stiffness_N_per_m"] = N_per_m_from_eV_per_nm2(cf.K_z(b, L, ip, mp))
        out["steady_force_nN"] = nN_from_eV_per_nm(cf.F_z_steady(b, ip))
        if mode == "peel-fixed":
            fx = 0.485 * (cf.F_x_max(b, ip, mp) if _is(angle, 0.0) else cf.F_y_max(b, ip, mp) * 0.458 / 0.485)
            out["F_x_peak_assumed_nN"] = nN_from_eV_per_nm(fx)
            out["critical_angle_deg"] = cf.critical_angle_deg(fx, b, ip)
            out["peak_force_nN"] = nN_from_eV_per_nm(cf.F_z_peak(fx, b, ip))
        return out
    out["initial_stiffness_N_per_m"] = N_per_m_from_eV_per_nm2(cf.K_x(b, L, ip, mp))
    free = scene.constraints.lateral == "free"
    if _is(angle, 0.0):
        out["peak_force_nN"] = nN_from_eV_per_nm(cf.F_x_max(b, ip, mp) * (0.5 if free else 1.0))
    elif _is(angle, 30.0):
        out["peak_force_nN"] = nN_from_eV_per_nm(cf.F_y_max(b, ip, mp) / (3.0 if free else 1.0))
    return out
