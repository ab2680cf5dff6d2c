"""Closed forms of Sections 3 and 5 against every number the paper states (tolerances = the paper's rounding)."""

import math

import numpy as np
import pytest

from gnrvdw.continuum import InterfaceParams, MaterialParams, ParameterError
from gnrvdw.continuum import closed_form as cf
from gnrvdw.continuum import potential as P
from gnrvdw.units import GPa_from_eV_per_nm3, N_per_m_from_eV_per_nm2, eV_per_nm_from_nN, nN_from_eV_per_nm
from gnrvdw.validation.report.claims import CLAIMS

IP, MP = InterfaceParams(), MaterialParams()
A = IP.bond_nm


def _paper(key: str):
    """The paper's value of a closed form within its rounding, as the report's claim states them."""
    c = CLAIMS[f"closed:{key}"]
    return pytest.approx(c.paper, **c.tol)


def test_length_scales():
    assert cf.lambda_z_nm() == _paper("lambda_z_nm")  # "~0.32 nm"
    assert cf.lambda_x_nm() == _paper("lambda_x_nm")  # "~4.85 nm"
    assert N_per_m_from_eV_per_nm2(IP.gamma0_eV_per_nm2) == _paper("Gamma0_J_per_m2")


def test_peel_stiffness_eq14():
    assert N_per_m_from_eV_per_nm2(cf.K_z_eV_per_nm2(1.0)) == _paper("K_z_inf_N_per_m")  # K_z^inf, b = 1 nm
    # the L -> infinity limit of Eq (14) is K_z^inf and short ribbons are softer (Fig 3b)
    assert cf.K_z_eV_per_nm2(1.0, 50.0) == pytest.approx(cf.K_z_eV_per_nm2(1.0), rel=1e-12)
    assert cf.K_z_eV_per_nm2(1.0, 5.0) == pytest.approx(cf.K_z_eV_per_nm2(1.0), rel=1e-6)
    assert cf.K_z_eV_per_nm2(1.0, 0.5) < 0.8 * cf.K_z_eV_per_nm2(1.0)
    # small-L limit: a rigid plate on springs lifted at one end pivots about L/3 from the tail:
    # force and moment balance give K = k_z b L / 4 (Eq 14 expanded to leading order in L / lambda_z)
    assert cf.K_z_eV_per_nm2(1.0, 0.02) == pytest.approx(cf.k_z_eV_per_nm4() * 0.02 / 4, rel=1e-3)


def test_peel_inversions_round_trip():
    b = 1.3
    G = cf.gamma0_eV_per_nm2_from_steady_force(cf.F_z_steady_eV_per_nm(b), b)
    assert G == pytest.approx(IP.gamma0_eV_per_nm2)
    kz = cf.k_z_eV_per_nm4_from_peel_stiffness(cf.K_z_eV_per_nm2(b), b)
    assert kz == pytest.approx(cf.k_z_eV_per_nm4(), rel=1e-12)
    assert cf.z0_nm_from_stiffness(G, kz) == pytest.approx(IP.z0_nm, rel=1e-12)


def test_zigzag_sliding_eqs_16_to_27():
    assert cf.eps_xm() == _paper("eps_xm")
    fx = nN_from_eV_per_nm(cf.F_x_max_eV_per_nm(1.0))
    assert fx == _paper("F_xmax_nN")  # "~5.6 N/m x b"
    assert nN_from_eV_per_nm(cf.F_x_max_eV_per_nm(2.0)) == pytest.approx(2 * fx)
    # Eq (21) peaks at delta = sqrt(3) a / 2 with the value of Eq (22), and Et b eps_xm = F_x_max
    assert cf.F_x_eV_per_nm(math.sqrt(3) * A / 2, 1.0) == pytest.approx(cf.F_x_max_eV_per_nm(1.0), rel=1e-12)
    assert MP.youngs_2d_eV_per_nm2 * cf.eps_xm() == pytest.approx(cf.F_x_max_eV_per_nm(1.0), rel=1e-12)
    # tau_xm = (beta - 1) 8 pi eps1 / (9 a^3), the second form in Sec 3.2
    assert cf.tau_xm_eV_per_nm3() == pytest.approx((IP.beta - 1) * 8 * math.pi * IP.epsilon1_meV * 1e-3 / (9 * A**3))
    # the linearised traction of Eq (23) is the Hessian of U at AB
    H = P.hessian(np.zeros(3))
    assert H[0, 0] == pytest.approx(cf.k_x_eV_per_nm4(), rel=1e-12)
    assert H[1, 1] == pytest.approx(cf.k_y_eV_per_nm4(), rel=1e-12)
    assert H[2, 2] == pytest.approx(cf.k_z_eV_per_nm4(), rel=1e-12)
    assert cf.k_x_eV_per_nm4() == pytest.approx(cf.k_y_eV_per_nm4(), rel=1e-14)           # "k_y = k_x"
    # Eq (27): K_x^inf = b sqrt(Et k_x)
    assert cf.K_x_eV_per_nm2(1.0) == pytest.approx(math.sqrt(MP.youngs_2d_eV_per_nm2 * cf.k_x_eV_per_nm4()))
    assert cf.K_x_eV_per_nm2(1.0, 2.0) == pytest.approx(cf.K_x_eV_per_nm2(1.0) * math.tanh(2.0 / cf.lambda_x_nm()))


def test_armchair_sliding_eqs_28_to_33():
    u1eG = IP.u1e_eV_per_nm2 * IP.G1_per_nm
    assert cf.tau_ym_eV_per_nm3() / u1eG == pytest.approx(1.76, abs=0.005)    # "tau_ym = 1.76 U1e G1"
    assert cf.tau_ym_eV_per_nm3() / cf.tau_xm_eV_per_nm3() == _paper("tau_ym_over_tau_xm")  # "about twice"
    uy = np.linspace(0, 3 * A, 30001)
    assert np.max(cf.tau_y_1d_eV_per_nm3(uy)) == pytest.approx(cf.tau_ym_eV_per_nm3(), rel=1e-6)
    assert cf.eps_ym() == _paper("eps_ym")
    e = cf.eps_y(uy)
    assert e.max() == pytest.approx(cf.eps_ym(), rel=1e-9)
    assert uy[np.argmax(e)] == pytest.approx(A, abs=1e-3 * A)       # maximum at u_y = a (AA)
    # secondary maximum eps_ym / 3 = 0.008 at u_y = (3n - 1/2) a, i.e. 2.5 a
    sec = (uy > 2 * A) & (uy < 3 * A)
    assert e[sec].max() == pytest.approx(cf.eps_ym() / 3, rel=1e-6)
    assert cf.eps_ym() / 3 == _paper("eps_ym_secondary")
    assert uy[sec][np.argmax(e[sec])] == pytest.approx(2.5 * A, abs=1e-3 * A)
    assert cf.F_y_max_eV_per_nm(1.0) == 1.5 * cf.F_x_max_eV_per_nm(1.0)                  # "exactly 50 % higher"
    assert np.max(cf.F_y_eV_per_nm(uy, 1.0)) == pytest.approx(cf.F_y_max_eV_per_nm(1.0), rel=1e-9)
    # the tractions of Eq (28) and Eq (7) agree on the 1D path
    assert np.allclose(cf.tau_y_1d_eV_per_nm3(uy), P.tractions(np.stack([0 * uy, uy, 0 * uy], -1))[2])


def test_unconstrained_narrow_ribbon_eqs_34_to_41():
    ux = np.linspace(0, math.sqrt(3) * A, 2001)
    uy = cf.lateral_nm_for_zigzag_slide(ux)
    assert uy.min() >= -1e-12 and uy.max() == pytest.approx(A / 2)    # between 0 and a/2 (Fig 8b)
    u = np.stack([ux, uy, 0 * ux], -1)
    _, tx, ty = P.tractions(u)
    assert np.max(np.abs(ty)) < 1e-9 * cf.tau_xm_eV_per_nm3()                    # Eq (34) makes tau_y = 0
    np.testing.assert_allclose(tx, cf.tau_x_unconstrained_eV_per_nm3(ux), atol=1e-9 * cf.tau_xm_eV_per_nm3())  # Eq (35)
    d = np.linspace(0, 2 * A, 20001)
    assert np.max(cf.F_x_unconstrained_eV_per_nm(d, 1.0)) == pytest.approx(0.5 * cf.F_x_max_eV_per_nm(1.0), rel=1e-6)
    # armchair, Eq (41): primary peak F_y_max / 3 and period 1.5 a; branches cross at (3n - 2) a / 4
    d = np.linspace(0, 6 * A, 60001)
    F = cf.F_y_unconstrained_eV_per_nm(d, 1.0)
    assert F.max() == pytest.approx(cf.F_y_max_eV_per_nm(1.0) / 3, rel=1e-6)
    np.testing.assert_allclose(cf.F_y_unconstrained_eV_per_nm(d + 1.5 * A, 1.0), F, atol=1e-9 * F.max())
    assert cf.rigid_flake_peak_eV_per_nm(1, 1, "unconstrained-armchair") / cf.rigid_flake_peak_eV_per_nm(1, 1, "constrained-armchair") \
        == pytest.approx(0.568, abs=0.001)                              # "0.568 tau_ym"


@pytest.mark.parametrize("nu", [-0.5, 0.0, 0.16, 0.45])
@pytest.mark.parametrize("jump_deg", [-30.0, 10.0, 30.0, 60.0, 80.0])
def test_soliton_band_angle_minimises_the_line_energy_per_width(nu, jump_deg):
    # the band crossing the width at phi costs sqrt(M(phi - beta)) / sin(phi) per unit width: the closed form is
    # its minimum over a dense scan of directions, and a stationary point (central difference)
    mp = MaterialParams(poisson=nu)
    phi = np.linspace(-89.99, 90.0, 180001)
    per_width = cf.soliton_line_energy_ratio(phi, jump_deg, mp) / np.abs(np.sin(np.radians(phi)))
    best = cf.soliton_band_angle_deg(jump_deg, mp)
    assert -90.0 < best <= 90.0
    assert best == pytest.approx(phi[np.argmin(per_width)], abs=2e-3)
    h = 1e-3
    f = [float(cf.soliton_line_energy_ratio(best + s * h, jump_deg, mp) / abs(math.sin(math.radians(best + s * h))))
         for s in (-1, 0, 1)]
    assert abs(f[2] - f[0]) / (2 * h) < 1e-6 and f[0] > f[1] < f[2]


def test_soliton_band_angle_limits_and_the_papers_bands():
    # a jump along or across the pull leaves the band across the ribbon (pure tensile / pure shear)
    assert cf.soliton_band_angle_deg(0.0) == pytest.approx(90.0) and cf.soliton_band_angle_deg(90.0) == 90.0
    # mirror symmetry: a jump at -beta turns the band to -phi
    assert cf.soliton_band_angle_deg(-30.0) == pytest.approx(-cf.soliton_band_angle_deg(30.0))
    # an orientation-independent line energy (G = C11, nu -> -1) takes the shortest line, across the ribbon
    assert cf.soliton_band_angle_deg(30.0, MaterialParams(poisson=-0.999)) == pytest.approx(90.0, abs=0.1)
    # the paper's zigzag band (jump ~30 deg) and armchair shear band (jump 60 deg from the pull) at nu = 0.16:
    # 66.0 and 73.6 deg, not its "+-60"; the softer the shear (larger nu), the closer to 60 deg
    assert cf.soliton_band_angle_deg(30.0) == pytest.approx(66.03, abs=0.01)
    assert cf.soliton_band_angle_deg(60.0) == pytest.approx(73.63, abs=0.01)
    angles = [cf.soliton_band_angle_deg(30.0, MaterialParams(poisson=nu)) for nu in (-0.3, 0.0, 0.16, 0.3, 0.45)]
    assert np.all(np.diff(angles) < 0) and angles[-1] < 60.0 < angles[-2]
    with pytest.raises(ParameterError, match="jump_angle_deg"):
        cf.soliton_band_angle_deg(float("nan"))


def test_peeling_with_sliding_eqs_42_to_45():
    fx = eV_per_nm_from_nN(2.7)                                        # F_x^peak = 2.7 N/m x b, b = 1 nm
    assert cf.critical_angle_deg(fx, 1.0) == _paper("theta_c_deg")
    assert nN_from_eV_per_nm(cf.F_z_peak_eV_per_nm(fx, 1.0)) == _paper("F_z_peak_nN")
    # both forms of Eq (45) agree, and Eq (43) holds at theta_c
    th = math.radians(cf.critical_angle_deg(fx, 1.0))
    assert cf.F_z_peak_eV_per_nm(fx, 1.0) == pytest.approx(fx * math.tan(th), rel=1e-12)
    assert fx == pytest.approx(IP.gamma0_eV_per_nm2 * math.cos(th) / (1 - math.cos(th)), rel=1e-12)
    assert cf.resultant_peel_force_eV_per_nm(th, 1.0) * math.cos(th) == pytest.approx(fx, rel=1e-12)
    G, f = cf.friction_from_peel(cf.F_z_peak_eV_per_nm(fx, 1.0), math.degrees(th), 1.0)
    assert (G, f) == pytest.approx((IP.gamma0_eV_per_nm2, fx), rel=1e-12)
    # armchair (Sec 5.3.1): 0.458 and 0.333 F_y_max give 20 and 23 deg, 1.4 and 1.2 nN
    for frac, angle, force in ((0.458, 20.0, 1.4), (1 / 3, 23.0, 1.2)):
        f = frac * cf.F_y_max_eV_per_nm(1.0)
        assert cf.critical_angle_deg(f, 1.0) == pytest.approx(angle, abs=0.6)
        assert nN_from_eV_per_nm(cf.F_z_peak_eV_per_nm(f, 1.0)) == pytest.approx(force, abs=0.05)


def test_shear_strength_in_GPa_is_consistent_with_units():
    # tau_xm = sqrt(3)/2 U1e G1 with U1e = 0.0225 J/m^2 and G1 = 29.5 /nm: 0.576 GPa
    assert GPa_from_eV_per_nm3(cf.tau_xm_eV_per_nm3()) == pytest.approx(0.866 * 0.022534 * 29.50, rel=2e-3)


# --- n shells: the same quantities from the actual landscape --------------------------------

def test_landscape_forms_equal_the_closed_forms_on_the_papers_landscape():
    """A second shell with zero amplitude leaves U as Eq (3) but takes the landscape route: same numbers."""
    ip1 = InterfaceParams()
    ip2 = InterfaceParams(harmonics=2, shell_s4_meV=[0.0], shell_s10_meV=[0.0], shell_s16_meV=[0.0])
    assert ip1.is_paper_form and not ip2.is_paper_form
    mp, b = MaterialParams(), 1.0
    for fun in (cf.k_z_eV_per_nm4, cf.k_x_eV_per_nm4, cf.k_y_eV_per_nm4, cf.tau_xm_eV_per_nm3, cf.tau_ym_eV_per_nm3):
        assert fun(ip2) == pytest.approx(fun(ip1), rel=1e-7), fun.__name__
    for fun in (cf.eps_xm, cf.eps_ym, cf.lambda_x_nm):
        assert fun(ip2, mp) == pytest.approx(fun(ip1, mp), rel=1e-7), fun.__name__
    for fun in (cf.F_x_max_eV_per_nm, cf.F_y_max_eV_per_nm):
        assert fun(b, ip2, mp) == pytest.approx(fun(b, ip1, mp), rel=1e-7), fun.__name__
    d = np.linspace(0.0, 0.5, 37)
    for fun in (cf.F_x_eV_per_nm, cf.F_y_eV_per_nm, cf.F_x_unconstrained_eV_per_nm, cf.F_y_unconstrained_eV_per_nm):
        np.testing.assert_allclose(fun(d, b, ip2, mp), fun(d, b, ip1, mp), rtol=1e-5, atol=1e-6 * cf.F_x_max_eV_per_nm(b))
    np.testing.assert_allclose(cf.tau_y_1d_eV_per_nm3(d, ip2), cf.tau_y_1d_eV_per_nm3(d, ip1), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(cf.eps_y(d, ip2, mp), cf.eps_y(d, ip1, mp), rtol=1e-9, atol=1e-12)
    with pytest.raises(ParameterError, match="one-shell"):
        cf.tau_x_unconstrained_eV_per_nm3(d, ip2)
    with pytest.raises(ParameterError, match="one-shell"):
        cf.rigid_flake_peak_eV_per_nm(1.0, 5.0, "unconstrained-zigzag", ip2)


def test_third_power_changes_k_z():
    ip = InterfaceParams(curvature0_meV=5.0)
    assert cf.k_z_eV_per_nm4(ip) == pytest.approx((40 * 41.1 + 72 * 5.0) * 1e-3 / ip.cell_area_nm2 / ip.z0_nm**2, rel=1e-10)
