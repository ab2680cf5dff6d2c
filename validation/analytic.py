"""``gnrvdw analytic``: the closed-form quantities of Sections 3 and 5 with units, beside the paper's values."""

from __future__ import annotations

import math
from dataclasses import dataclass

from gnrvdw.continuum import InterfaceParams, MaterialParams
from gnrvdw.continuum import closed_form as cf
from gnrvdw.units import (GPa_from_eV_per_nm3, N_per_m3_from_eV_per_nm4, N_per_m_from_eV_per_nm2,
                             nN_from_eV_per_nm)


@dataclass(frozen=True)
class Quantity:
    key: str          # JSON key (unit in the name)
    label: str        # what it is, with the equation
    value: float
    unit: str
    paper: float | None = None   # the paper's stated value for the default parameters and b = 1 nm, L = 150 nm
    scales_with_width: bool = False  # paper values per unit width (multiply by b)
    paper_at_b1_only: bool = False   # nonlinear in b: the paper's value holds for b = 1 nm only


#: fraction of F_x^max taken as the unconstrained sliding peak in Eqs (44)-(45), as the paper does (Sec. 5.3.1)
FX_PEAK_FRACTION = 0.485


def quantities(width_nm: float = 1.0, length_nm: float = 150.0, ip: InterfaceParams = InterfaceParams(),
               mp: MaterialParams = MaterialParams()) -> list[Quantity]:
    b, L = width_nm, length_nm
    fx_peak = FX_PEAK_FRACTION * cf.F_x_max_eV_per_nm(b, ip, mp)
    q = [
        Quantity("Gamma0_J_per_m2", "adhesion energy Gamma0 = eps0/A0 (Eq 2)", N_per_m_from_eV_per_nm2(ip.gamma0_eV_per_nm2), "J/m^2", 0.25),
        Quantity("U1e_J_per_m2", "corrugation U1e = (beta-1) eps1/A0 (Sec 3.2)", N_per_m_from_eV_per_nm2(ip.u1e_eV_per_nm2), "J/m^2"),
        Quantity("k_z_N_per_m3", "normal interface stiffness k_z (Eq 12)", N_per_m3_from_eV_per_nm4(cf.k_z_eV_per_nm4(ip)), "N/m^3"),
        Quantity("lambda_z_nm", "peel length scale lambda_z (Eq 13)", cf.lambda_z_nm(ip, mp), "nm", 0.32),
        Quantity("K_z_inf_N_per_m", "peel stiffness K_z, L -> inf (Eq 14)", N_per_m_from_eV_per_nm2(cf.K_z_eV_per_nm2(b, None, ip, mp)), "N/m", 14.4, True),
        Quantity("K_z_N_per_m", f"peel stiffness K_z(L = {L:g} nm) (Eq 14)", N_per_m_from_eV_per_nm2(cf.K_z_eV_per_nm2(b, L, ip, mp)), "N/m", 14.4, True),
        Quantity("F_z_ss_nN", "steady peel force Gamma0 b (Eq 15)", nN_from_eV_per_nm(cf.F_z_steady_eV_per_nm(b, ip)), "nN", 0.25, True),
        Quantity("F_z_peak_simple_nN", "simple-peel peak ~ 2 Gamma0 b (Sec 5.1, numerical)", 2 * nN_from_eV_per_nm(cf.F_z_steady_eV_per_nm(b, ip)), "nN", 0.5, True),
        Quantity("tau_xm_GPa", "shear strength tau_xm (Eq 16)", GPa_from_eV_per_nm3(cf.tau_xm_eV_per_nm3(ip)), "GPa"),
        Quantity("eps_xm", "max soliton strain, zigzag (Eq 20)", cf.eps_xm(ip, mp), "", 0.0162),
        Quantity("F_xmax_nN", "max pulling force, zigzag (Eq 22)", nN_from_eV_per_nm(cf.F_x_max_eV_per_nm(b, ip, mp)), "nN", 5.6, True),
        Quantity("k_x_N_per_m3", "shear interface stiffness k_x = k_y (Eqs 23, 33)", N_per_m3_from_eV_per_nm4(cf.k_x_eV_per_nm4(ip)), "N/m^3"),
        Quantity("lambda_x_nm", "slide length scale lambda_x (Eq 24)", cf.lambda_x_nm(ip, mp), "nm", 4.85),
        Quantity("K_x_N_per_m", f"slide stiffness K_x(L = {L:g} nm) (Eq 27)", N_per_m_from_eV_per_nm2(cf.K_x_eV_per_nm2(b, L, ip, mp)), "N/m"),
        Quantity("tau_ym_GPa", "max armchair shear traction tau_ym = 1.76 U1e G1 (Eq 28)", GPa_from_eV_per_nm3(cf.tau_ym_eV_per_nm3(ip)), "GPa"),
        Quantity("tau_ym_over_tau_xm", "tau_ym / tau_xm (Sec 3.2: about 2)", _shear_ratio(ip), "", 2.0),
        Quantity("eps_ym", "max soliton strain, armchair (Eq 30)", cf.eps_ym(ip, mp), "", 0.024),
        Quantity("eps_ym_secondary", "secondary strain maximum eps_ym/3 (Eq 30)", cf.eps_ym(ip, mp) / 3, "", 0.008),
        Quantity("F_ymax_nN", "max pulling force, armchair (Eq 32) = 1.5 F_xmax", nN_from_eV_per_nm(cf.F_y_max_eV_per_nm(b, ip, mp)), "nN", 1.5 * 5.6, True),
        Quantity("F_x_unconstrained_max_nN", "unconstrained zigzag max F_xmax/2 (Eq 36)", nN_from_eV_per_nm(0.5 * cf.F_x_max_eV_per_nm(b, ip, mp)), "nN"),
        Quantity("F_y_unconstrained_max_nN", "unconstrained armchair max F_ymax/3 (Eq 41)", nN_from_eV_per_nm(cf.F_y_max_eV_per_nm(b, ip, mp) / 3), "nN"),
        Quantity("F_x_peak_nN", f"sliding peak {FX_PEAK_FRACTION} F_xmax used in Eqs 44-45 (Sec 5.3.1)", nN_from_eV_per_nm(fx_peak), "nN", 2.7, True),
        Quantity("theta_c_deg", "critical peel angle (Eq 44)", cf.critical_angle_deg(fx_peak, b, ip), "deg", 24.0,
                 paper_at_b1_only=True),
        Quantity("F_z_peak_nN", "peak peel force with sliding (Eq 45)", nN_from_eV_per_nm(cf.F_z_peak_eV_per_nm(fx_peak, b, ip)), "nN", 1.2,
                 paper_at_b1_only=True),
    ]
    return q


def _shear_ratio(ip: InterfaceParams) -> float:
    """tau_ym / tau_xm; without corrugation (both 0) the one-shell limit 1.7602 / (sqrt(3)/2), else n/a (NaN)."""
    tx = cf.tau_xm_eV_per_nm3(ip)
    if tx != 0.0:
        return cf.tau_ym_eV_per_nm3(ip) / tx
    if ip.is_paper_form:  # both are proportional to U1e (Eqs 16, 28): the ratio is a constant of Eq 3's shape
        return cf.tau_ym_eV_per_nm3(ip.replace(epsilon1_meV=1.0)) / cf.tau_xm_eV_per_nm3(ip.replace(epsilon1_meV=1.0))
    return math.nan


def as_json(qs: list[Quantity], width_nm: float, length_nm: float) -> dict:
    out = {"width_nm": width_nm, "length_nm": length_nm}
    # JSON has no inf/nan: lambda_x without corrugation (inf) and a ratio with no limit (nan) are null
    out.update({q.key: q.value if math.isfinite(q.value) else None for q in qs})
    return out


def as_table(qs: list[Quantity], width_nm: float, length_nm: float, paper_defaults: bool) -> str:
    lines = [f"Closed forms (Xue et al., JMPS 2022) for b = {width_nm:g} nm, L = {length_nm:g} nm",
             f"{'quantity':<62} {'value':>12} {'unit':<6} {'paper':>9}"]
    for q in qs:
        paper = ""
        if q.paper is not None and paper_defaults and not (q.paper_at_b1_only and width_nm != 1.0):
            p = q.paper * (width_nm if q.scales_with_width else 1.0)
            paper = f"{p:9.4g}"
        value = f"{'n/a':>12}" if math.isnan(q.value) else f"{q.value:12.5g}"
        lines.append(f"{q.label:<62} {value} {q.unit:<6} {paper:>9}")
    if not paper_defaults:
        lines.append("(paper values are shown only for the paper's default parameters)")
    return "\n".join(lines)
