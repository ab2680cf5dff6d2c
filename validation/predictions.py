"""Closed-form predictions for a scene (the lines overlaid on curve.png and stored in result.json).

Which closed form applies depends on the mode, the orientation and the
constraints; where none applies the functions return None.  All forces in nN.
"""

from __future__ import annotations

import numpy as np

from gnrvdw.continuum import ParameterError, potential
from gnrvdw.continuum import closed_form as cf
from gnrvdw.continuum.loading import mode as loading_mode
from gnrvdw.units import N_per_m_from_eV_per_nm2, nN_from_eV_per_nm

from .scene import Scene


def _is(angle: float, target: float) -> bool:
    """Orientation test modulo the lattice's 60-degree symmetry (0 ~ 60 ~ 120 zigzag; 30 ~ 90 armchair)."""
    return abs(((angle - target) + 30.0) % 60.0 - 30.0) < 1e-9


def direction(angle_deg: float) -> str | None:
    """"zigzag", "armchair" or None (a chiral direction: the paper derives no closed form, Fig. 11 is numerical).

    The AB landscape (Eq 3) has only 3-fold symmetry: from AB a pull at 30 degrees meets BA first, one at 90
    degrees AA.  Both engines start a ribbon whose sin(3 theta) > 0 in BA (``continuum.start_stacking``), so that
    every armchair angle (30, 90, 150, ...) meets AB -> AA -> BA -> SP as Fig. 6 does: the armchair closed forms
    apply at 30 degrees as at 90, in phase."""
    if _is(angle_deg, 0.0):
        return "zigzag"
    if _is(angle_deg, 30.0):
        return "armchair"
    return None


def _long_ribbon(scene: Scene, dirn: str, d: np.ndarray):
    """(label, F eV/nm) of the semi-infinite ribbon (Eqs 21, 31, 36, 41)."""
    ip, mp, b = scene.interface, scene.material, scene.ribbon.width_nm
    lateral_fixed = scene.constraints.lateral == "fixed"
    nf = "" if scene.constraints.normal == "fixed" else " (normal fixed in theory)"
    if dirn == "zigzag":
        if lateral_fixed:
            return "long ribbon, Eq (21)" + nf, cf.F_x_eV_per_nm(d, b, ip, mp)
        return "long ribbon, Eq (36)", cf.F_x_unconstrained_eV_per_nm(d, b, ip, mp)
    if lateral_fixed:
        return "long ribbon, Eq (31)" + nf, cf.F_y_eV_per_nm(d, b, ip, mp)
    return "long ribbon, Eq (41)", cf.F_y_unconstrained_eV_per_nm(d, b, ip, mp)


def _rigid_flake(scene: Scene, dirn: str, d: np.ndarray):
    """(label, F eV/nm) of a rigid flake sliding uniformly: b L times the traction on its path (Sec. 5.2)."""
    ip, bl = scene.interface, scene.ribbon.width_nm * scene.ribbon.length_nm
    zero = np.zeros_like(d)
    if scene.constraints.lateral == "fixed":  # the straight line: Eq (16) along x, Eq (28) along y
        u = np.stack([d, zero, zero] if dirn == "zigzag" else [zero, d, zero], axis=-1)
        _, tx, ty = potential.tractions(u, ip)
        eq = ("Eq (16)" if dirn == "zigzag" else "Eq (28)") if ip.is_paper_form else "n-shell landscape"
        return f"rigid flake b L tau_{'x' if dirn == 'zigzag' else 'y'}, {eq}", bl * (tx if dirn == "zigzag" else ty)
    if dirn == "zigzag":
        return "rigid flake b L tau_x, Eq (35)", bl * cf.tau_x_unconstrained_eV_per_nm3(d, ip)
    return "rigid flake b L tau_y, Eq (38)", bl * cf.tau_y_unconstrained_eV_per_nm3(d, ip)


def force_curve(scene: Scene, d_nm: np.ndarray):
    """(label, force_nN) of the closed form that applies to the scene along the controlled direction, or None.

    Slides: a ribbon whose rigid-flake peak (tau b L) is below the long ribbon's (Eqs 22, 32, 36, 41) cannot hold
    the soliton those assume (its width ~3 lambda_x does not fit: L < ~2 lambda_x for the constrained zigzag), and
    slides as a flake: the rigid-flake curve applies; otherwise the semi-infinite ribbon's.  The peak of the
    actual ribbon lies below both (at L = 5 nm both engines give 2.7-2.9 nN, the rigid flake 2.88, Eq 22 5.58)."""
    ip, mp, b, L = scene.interface, scene.material, scene.ribbon.width_nm, scene.ribbon.length_nm
    m = loading_mode(scene.loading.mode)
    d = np.asarray(d_nm, float)
    if m.steady_force:      # the 90-degree peel
        return "Eq (14) linear", nN_from_eV_per_nm(cf.K_z_eV_per_nm2(b, L, ip, mp) * d)
    if m.leaves_substrate:  # the lifted modes: no closed curve
        return None
    dirn = direction(scene.ribbon.angle_deg)
    if dirn is None:
        return None
    try:
        probe = np.linspace(0.0, cf.SQRT3 * ip.bond_nm if dirn == "zigzag" else 3.0 * ip.bond_nm, 2001)  # a period
        long_peak = float(np.max(_long_ribbon(scene, dirn, probe)[1]))
        rigid_peak = float(np.max(_rigid_flake(scene, dirn, probe)[1]))
        label, f = (_rigid_flake if rigid_peak < long_peak else _long_ribbon)(scene, dirn, d)
    except ParameterError:  # an n-shell potential: Eqs 35 and 38 have no generalisation here
        return None
    return label, nN_from_eV_per_nm(f)


def reference_values(scene: Scene) -> dict:
    """Closed-form numbers a reader compares the metrics with (nN, N/m, deg)."""
    ip, mp, b, L = scene.interface, scene.material, scene.ribbon.width_nm, scene.ribbon.length_nm
    m, angle = loading_mode(scene.loading.mode), scene.ribbon.angle_deg
    out: dict = {}
    if m.controlled == "normal":
        out["initial_stiffness_N_per_m"] = N_per_m_from_eV_per_nm2(cf.K_z_eV_per_nm2(b, L, ip, mp))
        out["steady_force_nN"] = nN_from_eV_per_nm(cf.F_z_steady_eV_per_nm(b, ip))
        if m.critical_angle:   # peel-fixed
            fx = 0.485 * (cf.F_x_max_eV_per_nm(b, ip, mp) if _is(angle, 0.0) else cf.F_y_max_eV_per_nm(b, ip, mp) * 0.458 / 0.485)
            out["F_x_peak_assumed_nN"] = nN_from_eV_per_nm(fx)
            out["critical_angle_deg"] = cf.critical_angle_deg(fx, b, ip)
            out["peak_force_nN"] = nN_from_eV_per_nm(cf.F_z_peak_eV_per_nm(fx, b, ip))
        return out
    out["initial_stiffness_N_per_m"] = N_per_m_from_eV_per_nm2(cf.K_x_eV_per_nm2(b, L, ip, mp))
    dirn, period = direction(angle), np.linspace(0.0, 3.0 * ip.bond_nm, 4001)
    if not m.leaves_substrate and dirn is not None:  # the peak of the closed form that applies (force_curve)
        pred = force_curve(scene, period)
        if pred is not None:
            out["peak_force_nN"] = float(np.max(pred[1]))
    elif dirn is not None:  # slide-lifted: the peaks are those of the unconstrained long ribbon (Fig. 17)
        try:
            out["peak_force_nN"] = float(nN_from_eV_per_nm(np.max(_long_ribbon(scene, dirn, period)[1])))
        except ParameterError:
            pass
    return out
