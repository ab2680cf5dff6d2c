"""Closed-form results of Sections 3 and 5, in internal units (nm, eV).

Every function takes the parameter objects explicitly (defaults: the paper's)
and returns plain floats or arrays; forces are in eV/nm (multiply by
``units.EV_PER_NM_IN_NN`` for nN), stiffnesses per area in eV/nm^4, tractions in
eV/nm^3.  ``b`` is the ribbon width and ``L`` its length, both in nm.

One shell or n.  The closed forms of Secs 3 and 5 assume Eqs (2)-(4): one Fourier shell and the 4-10 powers
(``InterfaceParams.is_paper_form``); for those parameters every function below is the paper's formula.  For
an n-shell potential (``harmonics > 1``, or the terms beyond Eqs 2-4 in use) the functions that have an exact
generalisation compute it from the actual landscape of :mod:`continuum.potential` instead of silently
returning one-shell numbers:

* stiffnesses k_z, k_x, k_y: the Hessian of U at AB (so lambda_z, lambda_x, K_z, K_x follow);
* tau_xm, tau_ym: the largest shear traction along the zigzag line u = (t, 0, 0) and along the armchair line
  over AA u = (0, t, 0) (rigid-flake peaks);
* Eqs (20)-(22), (30)-(32), (36), (41): a semi-infinite ribbon sliding on a landscape has the first integral
  F = b sqrt(2 Et dU(delta)) with dU the energy rise along its path (the paper's formulas are this for
  Eq 3), so F_x, F_x_max, eps_xm, F_y, F_y_max, eps_y, eps_ym use dU along the straight line and the
  unconstrained forms dU minimised over the lateral coordinate at each delta (Eqs 34 and 38 pick that
  minimum for one shell);
* Eq (34)'s lateral path, Eqs (35) and (38)'s tractions and the unconstrained rigid-flake peaks have no such
  form here: they raise ParameterError for an n-shell potential.
"""

from __future__ import annotations

import math

import numpy as np

import gnrvdw.continuum.potential as potential
from .errors import ParameterError
from .parameters import InterfaceParams, MaterialParams

_I = InterfaceParams()
_M = MaterialParams()

SQRT3 = math.sqrt(3.0)


def _landscape_dU(ip: InterfaceParams, ux, uy):
    """U(ux, uy, 0) - U(0) (eV/nm^2) on the actual landscape (any number of shells)."""
    ux, uy = np.broadcast_arrays(np.asarray(ux, float), np.asarray(uy, float))
    u = np.stack([ux, uy, np.zeros_like(ux)], axis=-1)
    return potential.energy_density(u, ip) + ip.gamma0_eV_per_nm2


def _landscape_grad(ip: InterfaceParams, ux, uy):
    ux, uy = np.broadcast_arrays(np.asarray(ux, float), np.asarray(uy, float))
    return potential.evaluate(np.stack([ux, uy, np.zeros_like(ux)], axis=-1), ip, order=1)[1]


def _landscape_hessian0(ip: InterfaceParams):
    return potential.hessian(np.zeros(3), ip)


def _line_max(values_of_t, t):
    """Max of a smooth function sampled densely on t (parabolic refinement at the best sample)."""
    v = values_of_t(t)
    i = int(np.argmax(v))
    if 0 < i < t.size - 1:
        y0, y1, y2 = v[i - 1], v[i], v[i + 1]
        den = y0 - 2.0 * y1 + y2
        if den < 0:
            return float(y1 - 0.125 * (y2 - y0) ** 2 / den)
    return float(v[i])


_ZIGZAG_T = np.linspace(0.0, 1.0, 4001)  # fractions of the path length


def _dU_max_zigzag(ip):
    return _line_max(lambda t: _landscape_dU(ip, t, 0.0), SQRT3 * ip.bond_nm * _ZIGZAG_T)


def _dU_max_armchair(ip):
    return _line_max(lambda t: _landscape_dU(ip, 0.0, t), ip.bond_nm * _ZIGZAG_T)


def _dU_min_lateral(ip, delta, along_x: bool):
    """min over the lateral coordinate of dU at each delta (the unconstrained path), eV/nm^2."""
    d = np.atleast_1d(np.asarray(delta, float))
    period = 3.0 * ip.bond_nm if along_x else SQRT3 * ip.bond_nm
    lat = np.linspace(-0.5 * period, 0.5 * period, 1440, endpoint=False)
    X, Y = (d[:, None], lat[None, :]) if along_x else (lat[None, :], d[:, None])
    v = _landscape_dU(ip, X, Y)
    i = np.argmin(v, axis=1)
    r = np.arange(d.size)
    y0, y1, y2 = v[r, (i - 1) % lat.size], v[r, i], v[r, (i + 1) % lat.size]
    den = y0 - 2.0 * y1 + y2
    out = np.where(den > 0, y1 - 0.125 * (y2 - y0) ** 2 / np.where(den > 0, den, 1.0), y1)
    return np.maximum(out, 0.0).reshape(np.shape(delta))


def _needs_one_shell(ip: InterfaceParams, what: str):
    if not ip.is_paper_form:
        raise ParameterError(f"{what} is a closed form of the one-shell model (Eq 3); this interface has "
                             f"harmonics = {ip.harmonics} (or terms beyond Eqs 2-4): use the ribbon solver")


def _positive(name, value):
    if not (value > 0 and math.isfinite(value)):
        raise ParameterError(f"{name} = {value!r}: must be a positive number")
    return float(value)


def _non_negative(name, value):
    if not (value >= 0 and math.isfinite(value)):
        raise ParameterError(f"{name} = {value!r}: must be a number >= 0")
    return float(value)


# --- 3.1 peeling ---------------------------------------------------------------

def k_z_eV_per_nm4(ip: InterfaceParams = _I) -> float:
    """Eq (12): initial normal interface stiffness k_z = 40 Gamma0 / z0^2 (eV/nm^4); n shells: d2U/duz2 at AB."""
    if not ip.is_paper_form:
        return float(_landscape_hessian0(ip)[2, 2])
    return 40.0 * ip.gamma0_eV_per_nm2 / ip.z0_nm**2


def lambda_z_nm(ip: InterfaceParams = _I, mp: MaterialParams = _M) -> float:
    """Eq (13): lambda_z = (4 D / k_z)^(1/4) (nm); the paper quotes ~0.32 nm."""
    return (4.0 * mp.bending_eV / k_z_eV_per_nm4(ip)) ** 0.25


def K_z_eV_per_nm2(b: float, L: float | None = None, ip: InterfaceParams = _I, mp: MaterialParams = _M) -> float:
    """Eq (14): linear peeling stiffness K_z_eV_per_nm2(L) (eV/nm^2); L = None gives K_z^inf = k_z lambda_z b / 2."""
    b = _positive("width_nm", b)
    lz = lambda_z_nm(ip, mp)
    kinf = 0.5 * k_z_eV_per_nm4(ip) * lz * b
    if L is None:
        return kinf
    x = 2.0 * _positive("length_nm", L) / lz
    if x > 60.0:  # cosh/sinh ratio is 1 to machine precision; avoids overflow
        return kinf
    return kinf * (math.cosh(x) + math.cos(x) - 2.0) / (math.sinh(x) - math.sin(x))


def F_z_steady_eV_per_nm(b: float, ip: InterfaceParams = _I) -> float:
    """Eq (15): steady-state (Rivlin) peeling force Gamma0 b (eV/nm)."""
    return ip.gamma0_eV_per_nm2 * _positive("width_nm", b)


def gamma0_eV_per_nm2_from_steady_force(F_ss: float, b: float) -> float:
    """Inversion of Eq (15): Gamma0 = F_z^SS / b (eV/nm^2 for F in eV/nm)."""
    return _positive("steady force", F_ss) / _positive("width_nm", b)


def k_z_eV_per_nm4_from_peel_stiffness(K_z_inf: float, b: float, mp: MaterialParams = _M) -> float:
    """Inversion of K_z^inf (Sec. 5.1): k_z = (4 K_z^4 / (D b^4))^(1/3) (eV/nm^4)."""
    K = _positive("peel stiffness", K_z_inf)
    return (4.0 * K**4 / (mp.bending_eV * _positive("width_nm", b) ** 4)) ** (1.0 / 3.0)


def z0_nm_from_stiffness(gamma0: float, kz: float) -> float:
    """Inversion of Eq (12): z0 = sqrt(40 Gamma0 / k_z) (nm).

    The paper (Sec. 5.1) prints z0 = sqrt(4 Gamma0 / k_z); that drops the factor 10
    of Eq (12), k_z = 40 Gamma0 / z0^2, and would give z0 three times too small.
    We invert Eq (12) as written.
    """
    return math.sqrt(40.0 * _positive("Gamma0", gamma0) / _positive("k_z", kz))


# --- 3.2 one-dimensional sliding -------------------------------------------------

def tau_xm_eV_per_nm3(ip: InterfaceParams = _I) -> float:
    """Eq (16): interface shear strength along zigzag, sqrt(3)/2 U1e G1 (eV/nm^3).

    n shells: the largest tau_x on the zigzag line u = (t, 0, 0)."""
    if not ip.is_paper_form:
        return _line_max(lambda t: np.abs(_landscape_grad(ip, t, 0.0)[..., 0]), SQRT3 * ip.bond_nm * _ZIGZAG_T)
    return 0.5 * SQRT3 * ip.u1e_eV_per_nm2 * ip.G1_per_nm


def k_x_eV_per_nm4(ip: InterfaceParams = _I) -> float:
    """Eq (23): initial shear stiffness sqrt(3)/2 tau_xm G1 (eV/nm^4); Eq (33) k_y is identical.

    n shells: the Hessian of U at AB."""
    if not ip.is_paper_form:
        return float(_landscape_hessian0(ip)[0, 0])
    return 0.5 * SQRT3 * tau_xm_eV_per_nm3(ip) * ip.G1_per_nm


def k_y_eV_per_nm4(ip: InterfaceParams = _I) -> float:
    """Eq (33): k_y = 3/4 U1e G1^2 (eV/nm^4), equal to k_x by hexagonal symmetry; n shells: Hessian at AB."""
    if not ip.is_paper_form:
        return float(_landscape_hessian0(ip)[1, 1])
    return 0.75 * ip.u1e_eV_per_nm2 * ip.G1_per_nm**2


def lambda_x_nm(ip: InterfaceParams = _I, mp: MaterialParams = _M) -> float:
    """Eq (24): lambda_x = sqrt(Et / k_x) (nm); the paper quotes ~4.85 nm; inf without corrugation (eps1 = 0)."""
    kx = k_x_eV_per_nm4(ip)
    if kx == 0.0:
        return math.inf  # the superlubric limit: no length over which the interface takes up the strain
    return math.sqrt(mp.youngs_2d_eV_per_nm2 / kx)


def K_x_eV_per_nm2(b: float, L: float | None = None, ip: InterfaceParams = _I, mp: MaterialParams = _M) -> float:
    """Eq (27): linear sliding stiffness (Et b / lambda_x) tanh(L / lambda_x) (eV/nm^2)."""
    b = _positive("width_nm", b)
    lx = lambda_x_nm(ip, mp)
    kinf = mp.youngs_2d_eV_per_nm2 * b / lx
    return kinf if L is None else kinf * math.tanh(_positive("length_nm", L) / lx)


def eps_xm(ip: InterfaceParams = _I, mp: MaterialParams = _M) -> float:
    """Eq (20): peak soliton strain sqrt(8 tau_xm / (sqrt(3) G1 Et)); paper: 0.0162; n shells: sqrt(2 dU_max / Et)."""
    if not ip.is_paper_form:
        return math.sqrt(2.0 * _dU_max_zigzag(ip) / mp.youngs_2d_eV_per_nm2)
    return math.sqrt(8.0 * tau_xm_eV_per_nm3(ip) / (SQRT3 * ip.G1_per_nm * mp.youngs_2d_eV_per_nm2))


def F_x_eV_per_nm(delta, b: float, ip: InterfaceParams = _I, mp: MaterialParams = _M):
    """Eq (21): pulling force of constrained zigzag sliding vs end displacement (eV/nm); n shells: b sqrt(2 Et dU)."""
    if not ip.is_paper_form:
        return b * np.sqrt(2.0 * mp.youngs_2d_eV_per_nm2 * np.maximum(_landscape_dU(ip, delta, 0.0), 0.0))
    G, Et = ip.G1_per_nm, mp.youngs_2d_eV_per_nm2
    arg = 4.0 * tau_xm_eV_per_nm3(ip) * Et / (SQRT3 * G) * (1.0 - np.cos(0.5 * SQRT3 * G * np.asarray(delta, float)))
    return b * np.sqrt(np.maximum(arg, 0.0))


def F_x_max_eV_per_nm(b: float, ip: InterfaceParams = _I, mp: MaterialParams = _M) -> float:
    """Eq (22): 4 b / (3^(3/4) a) sqrt((beta - 1) Et eps1) (eV/nm); paper: ~5.6 N/m x b.

    n shells: b sqrt(2 Et dU_max), dU_max the largest energy rise on the zigzag line."""
    if not ip.is_paper_form:
        return _positive("width_nm", b) * math.sqrt(2.0 * mp.youngs_2d_eV_per_nm2 * _dU_max_zigzag(ip))
    eps1 = ip.epsilon1_meV * 1e-3
    return 4.0 * _positive("width_nm", b) / (3.0**0.75 * ip.bond_nm) * math.sqrt(
        (ip.beta - 1.0) * mp.youngs_2d_eV_per_nm2 * eps1)


def tau_y_1d_eV_per_nm3(uy, ip: InterfaceParams = _I):
    """Eq (28): primary shear traction of 1D armchair sliding (eV/nm^3); n shells: dU/duy on u = (0, uy, 0)."""
    if not ip.is_paper_form:
        return _landscape_grad(ip, 0.0, uy)[..., 1]
    G = ip.G1_per_nm
    t = G * (np.asarray(uy, float) - ip.bond_nm)
    return -ip.u1e_eV_per_nm2 * G * (np.sin(t) + np.sin(0.5 * t))


def tau_ym_eV_per_nm3(ip: InterfaceParams = _I) -> float:
    """Maximum of Eq (28), 1.76 U1e G1 in the paper (here in closed form).

    d/dt [sin t + sin(t/2)] = 0 gives 2c^2 + c/2 - 1 = 0 with c = cos(t/2), so
    c = (sqrt(33) - 1) / 8 and the maximum is 1.7602 U1e G1.  n shells: max |tau_y| on u = (0, t, 0), 0 <= t <= a.
    """
    if not ip.is_paper_form:
        return _line_max(lambda t: np.abs(_landscape_grad(ip, 0.0, t)[..., 1]), ip.bond_nm * _ZIGZAG_T)
    t = 2.0 * math.acos((math.sqrt(33.0) - 1.0) / 8.0)
    return (math.sin(t) + math.sin(0.5 * t)) * ip.u1e_eV_per_nm2 * ip.G1_per_nm


def eps_y(uy, ip: InterfaceParams = _I, mp: MaterialParams = _M):
    """Eq (30): strain of 1D armchair sliding vs local displacement; n shells: sqrt(2 dU / Et)."""
    if not ip.is_paper_form:
        return np.sqrt(2.0 * np.maximum(_landscape_dU(ip, 0.0, uy), 0.0) / mp.youngs_2d_eV_per_nm2)
    G = ip.G1_per_nm
    t = G * (np.asarray(uy, float) - ip.bond_nm)
    return np.sqrt(2.0 * ip.u1e_eV_per_nm2 / mp.youngs_2d_eV_per_nm2
                   * np.maximum(np.cos(t) + 2.0 * np.cos(0.5 * t) + 1.5, 0.0))


def eps_ym(ip: InterfaceParams = _I, mp: MaterialParams = _M) -> float:
    """Eq (30): sqrt(9 U1e / Et); paper: 0.024 (secondary maximum eps_ym / 3 = 0.008); n shells: sqrt(2 dU_max / Et)."""
    if not ip.is_paper_form:
        return math.sqrt(2.0 * _dU_max_armchair(ip) / mp.youngs_2d_eV_per_nm2)
    return math.sqrt(9.0 * ip.u1e_eV_per_nm2 / mp.youngs_2d_eV_per_nm2)


def F_y_eV_per_nm(delta, b: float, ip: InterfaceParams = _I, mp: MaterialParams = _M):
    """Eq (31): pulling force of constrained armchair sliding vs end displacement (eV/nm)."""
    return mp.youngs_2d_eV_per_nm2 * b * eps_y(delta, ip, mp)


def F_y_max_eV_per_nm(b: float, ip: InterfaceParams = _I, mp: MaterialParams = _M) -> float:
    """Eq (32): 6 b / (3^(3/4) a) sqrt((beta - 1) Et eps1), exactly 1.5 F_x_max; n shells: Et b eps_ym."""
    if not ip.is_paper_form:
        return mp.youngs_2d_eV_per_nm2 * _positive("width_nm", b) * eps_ym(ip, mp)
    return 1.5 * F_x_max_eV_per_nm(b, ip, mp)


# --- 5.2.2 unconstrained sliding of a narrow ribbon -------------------------------

def lateral_nm_for_zigzag_slide(ux, ip: InterfaceParams = _I):
    """Eq (34): the lateral displacement u_y in [0, a/2] that makes tau_y = 0 for a given u_x."""
    _needs_one_shell(ip, "Eq (34)")
    G = ip.G1_per_nm
    c = np.clip(-0.5 * np.cos(0.5 * SQRT3 * G * np.asarray(ux, float)), -1.0, 1.0)
    # cos(G (uy - a)/2) = c, with G (uy - a) / 2 in [-2 pi/3, -pi/2] for uy in [0, a/4]...[a/2]
    return ip.bond_nm - 2.0 / G * np.arccos(c)


def tau_x_unconstrained_eV_per_nm3(ux, ip: InterfaceParams = _I):
    """Eq (35): tau_x = tau_xm / 2 sin(sqrt(3) G1 u_x) on the zigzag path."""
    _needs_one_shell(ip, "Eq (35)")
    return 0.5 * tau_xm_eV_per_nm3(ip) * np.sin(SQRT3 * ip.G1_per_nm * np.asarray(ux, float))


def F_x_unconstrained_eV_per_nm(delta, b: float, ip: InterfaceParams = _I, mp: MaterialParams = _M):
    """Eq (36): unconstrained zigzag pulling force; its maximum is F_x_max / 2, period sqrt(3) a / 2.

    n shells: b sqrt(2 Et dU_min(delta)), dU minimised over the lateral displacement."""
    if not ip.is_paper_form:
        return b * np.sqrt(2.0 * mp.youngs_2d_eV_per_nm2 * _dU_min_lateral(ip, delta, True))
    G, Et = ip.G1_per_nm, mp.youngs_2d_eV_per_nm2
    arg = tau_xm_eV_per_nm3(ip) * Et / (SQRT3 * G) * (1.0 - np.cos(SQRT3 * G * np.asarray(delta, float)))
    return b * np.sqrt(np.maximum(arg, 0.0))


def tau_y_unconstrained_eV_per_nm3(uy, ip: InterfaceParams = _I):
    """Eq (38): the lower-energy of the two branches (+/-) of the armchair shear traction.

    The branch is the one the stair-like path of Fig. 9b takes: the lateral
    displacement jumps at uy = (3n - 2) a / 4, n odd, where the branches cross.
    We select, at each uy, the branch whose force (Eq 41) is lower, as the paper
    does in Fig. 10a.
    """
    _needs_one_shell(ip, "Eq (38)")
    G = ip.G1_per_nm
    t = G * (np.asarray(uy, float) - ip.bond_nm)
    plus = -ip.u1e_eV_per_nm2 * G * (np.sin(t) + np.sin(0.5 * t))
    minus = -ip.u1e_eV_per_nm2 * G * (np.sin(t) - np.sin(0.5 * t))
    lower_plus = (np.cos(0.5 * t) <= 0.0)  # Eq (40): the "+" branch has the lower strain when cos(t/2) <= 0
    return np.where(lower_plus, plus, minus)


def F_y_unconstrained_eV_per_nm(delta, b: float, ip: InterfaceParams = _I, mp: MaterialParams = _M):
    """Eq (41): the lower of the two branches; primary peak b sqrt(Et U1e) = F_y_max / 3, period 1.5 a.

    n shells: b sqrt(2 Et dU_min(delta)), dU minimised over the lateral displacement (the lower branch)."""
    if not ip.is_paper_form:
        return b * np.sqrt(2.0 * mp.youngs_2d_eV_per_nm2 * _dU_min_lateral(ip, delta, False))
    G = ip.G1_per_nm
    t = G * (np.asarray(delta, float) - ip.bond_nm)
    c = np.cos(t) + 1.5
    branch = np.minimum(c + 2.0 * np.cos(0.5 * t), c - 2.0 * np.cos(0.5 * t))
    return b * np.sqrt(2.0 * mp.youngs_2d_eV_per_nm2 * ip.u1e_eV_per_nm2 * np.maximum(branch, 0.0))


def rigid_flake_peak_eV_per_nm(b: float, L: float, mode: str = "constrained-zigzag", ip: InterfaceParams = _I) -> float:
    """Peak force of a rigid flake sliding uniformly (Sec. 5.2): tau * b * L (eV/nm).

    mode: "constrained-zigzag" (tau_xm), "constrained-armchair" (tau_ym),
    "unconstrained-zigzag" (tau_xm / 2, Eq 35), "unconstrained-armchair" (G1 U1e = 0.568 tau_ym, Eq 38).
    """
    tau = {"constrained-zigzag": tau_xm_eV_per_nm3(ip), "constrained-armchair": tau_ym_eV_per_nm3(ip),
           "unconstrained-zigzag": 0.5 * tau_xm_eV_per_nm3(ip),
           "unconstrained-armchair": ip.G1_per_nm * ip.u1e_eV_per_nm2}
    if mode not in tau:
        raise ParameterError(f"mode = {mode!r}: allowed {', '.join(tau)}")
    if mode.startswith("unconstrained"):
        _needs_one_shell(ip, f"rigid_flake_peak_eV_per_nm({mode!r})")
    return tau[mode] * _positive("width_nm", b) * _positive("length_nm", L)


# --- 5.2 wide ribbons (Fig. 14): the orientation of a 2D strain soliton ------------------------

def _band_modulus_ratio(mp: MaterialParams) -> float:
    """G / C11 = (1 - nu) / 2: the shear modulus over the uniaxial-strain (plane-stress sheet) modulus."""
    return 0.5 * (1.0 - mp.poisson)


def soliton_line_energy_ratio(band_angle_deg, jump_angle_deg: float, mp: MaterialParams = _M):
    """sqrt(M(theta) / C11): a straight soliton's energy per unit length relative to a tensile one's.

    A straight band at angle phi (from the pulling direction x) across which the ribbon's displacement
    jumps by a fixed vector at angle beta: the displacement varies only across the band, so the strains
    are e_nn = d'_n, g_nt = d'_t and e_tt = 0, the strain energy density 1/2 M(theta) |d'|^2 with
    M(theta) = C11 sin^2 theta + G cos^2 theta, theta = phi - beta (C11 = Et / (1 - nu^2), G = Et / (2 (1 + nu))).
    The interface energy along the jump's straight path (AB -> SP -> BA) does not depend on phi, so the
    soliton's first integral (Sec. 5.1, Eq 20's sqrt(2 Et dU) with M for Et) gives a line energy proportional
    to sqrt(M(theta)).  Dimensionless; Et drops out.
    """
    r = _band_modulus_ratio(mp)
    theta = np.radians(np.asarray(band_angle_deg, float) - float(jump_angle_deg))
    return np.sqrt(np.sin(theta) ** 2 + r * np.cos(theta) ** 2)


def soliton_band_angle_deg(jump_angle_deg: float, mp: MaterialParams = _M) -> float:
    """The band angle (deg from the pulling direction, in (-90, 90]) of least soliton energy per unit width.

    A band at angle phi crosses a ribbon of width b over a length b / sin phi, so a soliton that lets the
    ribbon slip by the jump (angle beta from x) costs b sqrt(M(phi - beta)) / sin phi (see
    :func:`soliton_line_energy_ratio`).  With x = cot phi that is b sqrt(C11) times
    sqrt(r (1 + x^2) + (1 - r) (cos beta - x sin beta)^2), r = G / C11 = (1 - nu) / 2, a quadratic in x
    whose minimum is exact:

        cot phi = (1 - r) sin beta cos beta / (r + (1 - r) sin^2 beta).

    The paper (Sec. 5.2, Fig. 14) reads the band of a wide ribbon as "+-60 deg" from the pulling direction
    and the jump as ~30 deg (zigzag sliding); this criterion gives 66.0 deg for beta = 30 deg and 73.6 deg
    for the armchair shear soliton's beta = 60 deg at nu = 0.16, and the band follows nu (55.5 ... 78.4
    deg for nu = 0.45 ... -0.3, zigzag).  A jump along or across the pull (beta = 0 or 90 deg) leaves the band
    across the ribbon (90 deg: tensile, shear).
    """
    if not math.isfinite(jump_angle_deg):
        raise ParameterError(f"jump_angle_deg = {jump_angle_deg!r}: must be a finite angle in degrees")
    r = _band_modulus_ratio(mp)
    beta = math.radians(jump_angle_deg)
    s, c = math.sin(beta), math.cos(beta)
    cot = (1.0 - r) * s * c / (r + (1.0 - r) * s * s)
    phi = math.degrees(math.atan2(1.0, cot))  # in (0, 180)
    return phi - 180.0 if phi > 90.0 else phi  # a direction, as soliton_angle_deg: in (-90, 90]


# --- 5.3.1 peeling with sliding -------------------------------------------------------

def resultant_peel_force_eV_per_nm(theta_rad, b: float, ip: InterfaceParams = _I):
    """Eq (42): F = Gamma0 b / (1 - cos theta) along the detached ribbon (eV/nm)."""
    return ip.gamma0_eV_per_nm2 * b / (1.0 - np.cos(theta_rad))


def critical_angle_deg(F_x_peak: float, b: float, ip: InterfaceParams = _I) -> float:
    """Eq (44): cos theta_c = (1 + Gamma0 b / F_x^peak)^-1; paper: 24 deg for F_x^peak = 2.7 N/m x b.

    F_x^peak = 0 (no corrugation, eps1 = 0) is the limit cos theta_c = F_x^peak / (Gamma0 b) -> 0: 90 deg, the
    ribbon peels straight up while the adhered part slides freely."""
    F = _non_negative("F_x_peak", F_x_peak)
    if F == 0.0:
        return 90.0
    return math.degrees(math.acos(1.0 / (1.0 + ip.gamma0_eV_per_nm2 * b / F)))


def F_z_peak_eV_per_nm(F_x_peak: float, b: float, ip: InterfaceParams = _I) -> float:
    """Eq (45): Gamma0 b sqrt(1 + 2 F_x^peak / (Gamma0 b)) (eV/nm); paper: 1.2 nN for b = 1 nm.

    F_x^peak = 0 (eps1 = 0) gives Gamma0 b, Eq (15)'s steady peel force."""
    G = ip.gamma0_eV_per_nm2 * _positive("width_nm", b)
    return G * math.sqrt(1.0 + 2.0 * _non_negative("F_x_peak", F_x_peak) / G)


def friction_from_peel(F_z_pk: float, theta_c_deg: float, b: float) -> tuple[float, float]:
    """Invert Eqs (44)-(45): (Gamma0, F_x^peak) from a measured peak peel force and critical angle.

    F_x^peak = F_z^peak / tan(theta_c) (Eq 45, first form) and, from Eq (43),
    Gamma0 b = F_x^peak (1 - cos theta_c) / cos theta_c.
    """
    th = math.radians(theta_c_deg)
    if not 0.0 < th < 0.5 * math.pi:
        raise ParameterError(f"theta_c_deg = {theta_c_deg!r}: must be between 0 and 90")
    fx = _positive("F_z_peak", F_z_pk) / math.tan(th)
    return fx * (1.0 - math.cos(th)) / math.cos(th) / _positive("width_nm", b), fx
