"""The paper's values the report checks, with their tolerances: one table, read by the report and by the tests.

Each :class:`Claim` is one row of Section 1: an id, the figure or equation, the quantity, the paper's value and
unit, and how close ours must be (``rel``: relative, ``abs``: absolute, ``lo``..``hi``: a range, ``below``: an upper
bound).  A claim with ``status`` has a fixed verdict instead ("paper inconsistent": the paper disagrees with
itself; "note": the paper gives no number to hold a tolerance against).  The tolerances are those of the test
suite (tests/test_closed_form.py, tests/test_ribbon_*.py, tests/test_fitting_interface_dc.py), which reads them
from here.  Paper values are for b = 1 nm at the paper's parameters.

The closed forms' normalisations (F_x^max, Gamma0 b, tau_xm, ...) are defined here too: the claims are ratios
to them and the report's sections share them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from gnrvdw.continuum import InterfaceParams
from gnrvdw.continuum import closed_form as cf
from gnrvdw.units import nN_from_eV_per_nm

from ..analytic import quantities

IP = InterfaceParams()
A = IP.bond_nm
Z0 = IP.z0_nm
FX = nN_from_eV_per_nm(cf.F_x_max_eV_per_nm(1.0))      # nN, b = 1 nm
FY = nN_from_eV_per_nm(cf.F_y_max_eV_per_nm(1.0))
G0B = nN_from_eV_per_nm(cf.F_z_steady_eV_per_nm(1.0))   # Gamma0 b, nN
TAU_X = nN_from_eV_per_nm(cf.tau_xm_eV_per_nm3())        # nN/nm^2 = GPa
TAU_Y = nN_from_eV_per_nm(cf.tau_ym_eV_per_nm3())


@dataclass(frozen=True)
class Claim:
    """One checked paper value: ours passes when it is within the one tolerance given."""

    id: str
    figure: str
    quantity: str          # may hold {fields} the report fills in (the width of Fig 13's last run)
    paper: float | None
    unit: str = ""
    rel: float | None = None
    abs: float | None = None
    lo: float | None = None
    hi: float | None = None
    below: float | None = None
    status: str | None = None
    note: str = ""

    @property
    def tol(self) -> dict:
        """The tolerance as pytest.approx's keyword ({"rel": x} or {"abs": x}; {} for a range or a bound)."""
        return {"rel": self.rel} if self.rel is not None else ({"abs": self.abs} if self.abs is not None else {})


_S3 = math.sqrt(3)
_INCONSISTENT = "paper inconsistent"

#: the closed forms that ``gnrvdw analytic`` shows with a paper value (validation/analytic.py declares the value, its
#: label and unit): the equation each checks and how close ours must be
_ANALYTIC_TOLERANCES = {
    "lambda_z_nm": ("Eq 13", {"abs": 0.005}), "lambda_x_nm": ("Eq 24", {"abs": 0.01}),
    "Gamma0_J_per_m2": ("Eq 2", {"abs": 0.005}), "K_z_inf_N_per_m": ("Eq 14", {"abs": 0.1}),
    "eps_xm": ("Eq 20", {"abs": 0.00005}), "F_xmax_nN": ("Eq 22", {"abs": 0.05}),
    "tau_ym_over_tau_xm": ("Sec 3.2", {"abs": 0.05}), "eps_ym": ("Eq 30", {"abs": 0.0005}),
    "eps_ym_secondary": ("Eq 30", {"abs": 0.0002}), "theta_c_deg": ("Eq 44", {"abs": 0.5}),
    "F_z_peak_nN": ("Eq 45", {"abs": 0.05}),
}
_ANALYTIC = {q.key: q for q in quantities()}
#: the closed-form rows of Section 1, in their order
ANALYTIC_KEYS = tuple(_ANALYTIC_TOLERANCES)

_TABLE = [
    # --- closed forms (Secs 3, 5) against the numbers the paper states: tests/test_closed_form.py
    *(Claim(f"closed:{key}", figure, _ANALYTIC[key].label, _ANALYTIC[key].paper, _ANALYTIC[key].unit, **tol)
      for key, (figure, tol) in _ANALYTIC_TOLERANCES.items()),
    Claim("closed:Fy_over_Fx", "Eqs 22, 32", "F_y^max / F_x^max (exactly 50 % higher)", 1.5, rel=1e-9),
    Claim("closed:z0_inversion", "Sec 5.1, Eq 12", "z0 from Gamma0 and k_z", Z0, "nm", rel=1e-9, status=_INCONSISTENT),
    # --- the Appendix fit (two-point fit of Eq A5): tests/test_fitting_interface_dc.py
    Claim("appendix:W0", "Appendix, Eq A5", "W0(3.34 Å), two-point fit", -38.8, "meV", rel=0.01),
    Claim("appendix:W1", "Appendix, Eq A5", "W1(3.34 Å), two-point fit", -3.3, "meV", rel=0.03),
    Claim("appendix:A11_epsilon0_from_fits_meV", "Appendix, Eqs A11-A13", "eps0 by A11 from the paper's a0..b1", 41.1,
       "meV", status=_INCONSISTENT),
    Claim("appendix:A11_epsilon0_from_stated_W0_W1_meV", "Appendix, Eqs A11-A13", "eps0 by A11 from the stated W0, W1",
       41.1, "meV", status=_INCONSISTENT),
    Claim("appendix:A13_epsilon0_from_z4_coefficients_meV", "Appendix, Eqs A11-A13", "eps0 by A13 from the z^-4 terms",
       41.1, "meV", status=_INCONSISTENT),
    Claim("appendix:A13_epsilon0_from_z10_coefficients_meV", "Appendix, Eqs A11-A13",
       "eps0 by A13 from the z^-10 terms", 41.1, "meV", status=_INCONSISTENT),
    Claim("appendix:AB_minimum", "Appendix", "AB minimum of the paper's fitted energy", 3.34, "Å", status=_INCONSISTENT,
       note="z0 = 3.34 Å is stated as the equilibrium; the paper's a0..b1 put the minimum elsewhere"),
    # the paper's value is the one the fit file records beside ours
    Claim("appendix:corrugation", "Appendix, Eq A9", "(beta-1) eps1, direct fit (what sliding depends on)", None, "meV",
       status="note"),
    # --- peeling (Fig 3): tests/test_ribbon_peel.py
    Claim("fig3:K0", "Fig 3 / Eq 14", "initial peel stiffness K_z (L = 7 nm)", 14.4, "N/m", rel=0.03),
    Claim("fig3:peak", "Fig 3", "peak peel force / Gamma0 b", 2.0, rel=0.05),
    Claim("fig3:peak_at", "Fig 3", "peak position / z0", 0.41, rel=0.10),
    Claim("fig3:plateau", "Fig 3 / Eq 15", "steady peel force / Gamma0 b (Rivlin)", 1.0, rel=0.03),
    Claim("fig3a:peeled_off", "Fig 3a", "force after complete peel-off / Gamma0 b (d >= L + 0.9 nm)", 0.0, below=0.01),
    Claim("fig3b:K_flat", "Fig 3b", "K_z(5 nm) / K_z(10 nm) (flat for L > 1 nm)", 1.0, rel=0.01),
    Claim("fig3b:peak_flat", "Fig 3b", "peak(5 nm) / peak(10 nm)", 1.0, rel=0.01),
    Claim("fig3b:K_short", "Fig 3b", "K_z(0.5 nm) / K_z(10 nm) (drops below ~1 nm)", None, below=0.8),
    Claim("fig3b:peak_short", "Fig 3b", "peak(0.5 nm) / peak(10 nm) (smaller below 1 nm)", None, below=0.7),
    # --- sliding (Figs 4-12): tests/test_ribbon_slide.py
    Claim("fig4:peak", "Fig 4 / Eq 22", "constrained zigzag peak / F_x^max (L = 150 nm)", 1.0, rel=0.01),
    Claim("fig4:peak_at", "Fig 4", "peak position (nm), sqrt(3) a / 2", _S3 * A / 2, "nm", abs=0.005),
    Claim("fig4:period", "Fig 4", "period (nm), sqrt(3) a", _S3 * A, "nm", rel=0.02),
    Claim("fig4a:peak", "Fig 4a", "normal free: peak / F_x^max (~10 % lower)", 0.9, lo=0.87, hi=0.93),
    Claim("fig4d:max_strain", "Fig 4d", "soliton max strain (~1.5 %)", 0.015, abs=0.001),
    Claim("fig4d:fwhm", "Fig 4d", "soliton FWHM (nm)", 14.0, "nm", abs=2.0),
    Claim("fig6:peak", "Fig 6 / Eq 32", "constrained armchair peak / F_y^max", 1.0, rel=0.01),
    Claim("fig6:peak_at", "Fig 6", "peak position (nm), a (AA)", A, "nm", abs=0.006),
    Claim("fig6:period", "Fig 6", "period (nm), 3a: distance of the primary peaks", 3 * A, "nm", rel=0.02,
       note="the curve covers 1.4 periods, too few for the period_nm metric; measured as in "
            "test_ribbon_slide: the spacing of the local maxima >= 0.8 of the highest"),
    Claim("fig6a:peak", "Fig 6a", "normal free: peak / F_y^max (~20 % lower)", 0.8, lo=0.76, hi=0.85),
    Claim("fig8:peak", "Fig 8", "unconstrained zigzag peak / F_x^max", 0.485, rel=0.04),
    Claim("fig8:period", "Fig 8", "period (nm), sqrt(3) a / 2", _S3 * A / 2, "nm", rel=0.03),
    Claim("fig10:peak", "Fig 10", "unconstrained armchair peak / F_y^max", 0.458, rel=0.05),
    Claim("fig10:period", "Fig 10", "period (nm), 1.5 a", 1.5 * A, "nm", rel=0.03),
    Claim("fig11:peak", "Fig 11", "unconstrained chiral 45 deg peak / F_x^max", 0.5, rel=0.04),
    Claim("fig5:flat", "Fig 5", "peak(20 nm) / peak(40 nm) (constrained, flat for L > 20 nm)", 1.0, rel=0.01),
    Claim("fig7:flat", "Fig 7", "peak(20 nm) / peak(40 nm) (constrained, flat for L > 20 nm)", 1.0, rel=0.01),
    Claim("fig12zz:flat", "Fig 12", "peak(20 nm) / peak(40 nm) (unconstrained, flat for L > 20 nm)", 1.0, rel=0.01),
    Claim("fig12ac:flat", "Fig 12", "peak(20 nm) / peak(40 nm) (unconstrained, flat for L > 20 nm)", 1.0, rel=0.01),
    Claim("fig12ac:plateau", "Fig 12", "unconstrained armchair plateau peak(40 nm) / F_y^max", 0.458, rel=0.05),
    # short ribbons slide like rigid flakes (Sec 5.2)
    Claim("fig5:rigid5", "Fig 5", "peak(5 nm) / rigid flake (rigid flake tau_xm b L)", 1.0, rel=0.03),
    Claim("fig12zz:rigid5", "Fig 12", "peak(5 nm) / rigid flake (rigid flake 0.5 tau_xm b L (Eq 35))", 1.0, rel=0.08),
    Claim("fig5:rigid2", "Fig 5", "peak(2 nm) / tau_xm b L", 1.0, rel=0.005),
    # --- width (Fig 13): the paper gives "around" values and a slight rise with width (Fig S10): no tolerance
    Claim("fig13:zigzag", "Fig 13", "zigzag: peak per width at b = {b} nm (N/m)", 2.7, "N/m", status="note"),
    Claim("fig13:armchair", "Fig 13", "armchair: peak per width at b = {b} nm (N/m)", 3.83, "N/m", status="note"),
    # --- peeling with the end fixed, sliding with the end lifted (Figs 15-17, Eqs 44-45): tests/test_ribbon_peel.py
    Claim("fig15:K0", "Fig 15 / Eq 14", "initial stiffness (N/m)", 14.4, "N/m", rel=0.03),
    Claim("fig15:first_slip", "Fig 15", "first slip at delta_z (nm), ~0.6", 0.6, "nm", lo=0.5, hi=0.7),
    Claim("fig15:Fz_peak", "Fig 15 / Eq 45", "peak peel force F_z (nN)", 1.2, "nN", abs=0.1),
    Claim("fig15:Fx_at_peak", "Fig 15", "axial force at the F_z peak / F_x^max", 0.485, rel=0.06,
       note="measured 0.507 at convergence: the end's lateral motion is fixed, which stiffens the "
            "snake-like relaxation near the grip"),
    Claim("fig15:theta_c", "Fig S11b / Eq 44", "critical angle (deg)", 24.0, "deg", abs=2.0),
    Claim("eq44:self", "Eq 44", "critical angle by Eq 44 from our F_x at the first slip (deg)", 24.0, "deg", abs=2.0),
    Claim("eq45:self", "Eq 45", "F_z^peak by Eq 45 from our F_x at the first slip (nN)", 1.2, "nN", abs=0.1),
    Claim("fig16:primary", "Fig 16 / Eq 45", "armchair primary peak peel force (nN)", 1.4, "nN", abs=0.1),
    Claim("fig16:secondary", "Fig 16 / Eq 45", "armchair secondary peak peel force (nN)", 1.2, "nN", abs=0.06),
    Claim("fig17a:peak", "Fig 17a", "lifted zigzag slide peak / F_x^max", 0.485, rel=0.04),
    Claim("fig17a:Fz", "Fig 17a", "normal reaction peak (nN), as in Fig 15", 1.2, "nN", abs=0.1),
    Claim("fig17b:peak", "Fig 17b", "lifted armchair slide peak / F_y^max", 0.458, rel=0.04,
       note="tolerance of the zigzag case (test_ribbon_peel), the paper gives no number"),
]

#: id -> Claim
CLAIMS: dict[str, Claim] = {c.id: c for c in _TABLE}
if len(CLAIMS) != len(_TABLE):
    raise RuntimeError("claims: an id is declared twice")
