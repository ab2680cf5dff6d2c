"""The Appendix route (A5-A14): the fits of W0(z), W1(z) (A6, A7) and of A9, their parameters, their sensitivity.

Angstrom and meV inside (the Appendix's units); a, b in eV A^4 and eV A^10 as in the paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from gnrvdw.continuum import MaterialParams
from gnrvdw.units import (EV_IN_MEV, MEV_IN_EV, NM_PER_ANGSTROM, GPa_from_eV_per_nm3, N_per_m_from_eV_per_nm2,
                          eV_per_nm2_from_N_per_m)

from ..dc import BOND_A, AtomMonolayer
from ..errors import FitConvergenceError, FitError

Z_GRID_A = np.round(np.arange(2.8, 8.0 + 1e-9, 0.02), 10)   # the W0/W1 data (A)
DEFAULT_WINDOW_A = (3.0, 5.0)
WINDOWS_A = [(3.0, 4.0), (3.0, 4.5), (3.0, 5.0), (3.0, 6.0), (3.2, 5.0), (2.9, 4.5), (3.1, 4.2), (2.8, 8.0)]
WEIGHTINGS = ("uniform", "relative", "near_z0")
#: Generic in-plane shifts (in units of a, from AB) used with AA, AB, SP in the direct A9 fit.
_GENERIC_SHIFTS_A_UNITS = [(0.3, 0.4), (0.5, -0.2), (0.8, 0.7), (0.2, 1.5), (0.6, 2.3)]
YOUNGS_2D_N_PER_M = MaterialParams().youngs_2d_N_per_m   # the paper's Et = 345 N/m (for Fx^max)


# --- small fits -----------------------------------------------------------------

def window_mask(z_A, window_A, min_points: int = 3) -> np.ndarray:
    """Boolean mask of z inside [lo, hi]; FitError if the window is malformed or holds < min_points."""
    try:
        lo, hi = (float(v) for v in window_A)
    except (TypeError, ValueError):
        raise FitError(f"z-window = {window_A!r}: must be two numbers (lo, hi) in Angstrom") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise FitError(f"z-window = {window_A!r}: need 0 < lo < hi (Angstrom)")
    z = np.asarray(z_A, float)
    m = (z >= lo - 1e-9) & (z <= hi + 1e-9)
    if m.sum() < min_points:
        raise FitError(f"z-window [{lo}, {hi}] A holds {int(m.sum())} data points "
                       f"(the z grid spans {z.min():.2f}-{z.max():.2f} A); need >= {min_points}")
    return m


def _check_finite(values, what: str):
    bad = ~np.isfinite(values)
    if bad.any():
        raise FitError(f"{what}: {int(bad.sum())} non-finite value(s) in the fit window")


def _sigma(z, w, weighting: str, z0: float):
    """Per-point standard deviation for a weighting (least squares minimises sum ((fit - w)/sigma)^2)."""
    if weighting == "uniform":
        return np.ones_like(w)
    if weighting == "relative":
        # relative residuals; a floor keeps a zero crossing of W0 from dominating
        return np.maximum(np.abs(w), 1e-2 * np.abs(w).max())
    if weighting == "near_z0":
        # Gaussian emphasis (0.3 A) on the equilibrium region the ribbon explores
        return np.exp(0.5 * ((z - z0) / 0.3) ** 2)
    raise FitError(f"weighting = {weighting!r}: allowed: {', '.join(WEIGHTINGS)}")


@dataclass(frozen=True)
class PowerFit:
    """W(z) = a / z^4 + b / z^10 (Eqs A6, A7); a in eV A^4, b in eV A^10; residuals in meV."""

    a_eV_A4: float
    b_eV_A10: float
    window_A: tuple[float, float]
    weighting: str
    rms_meV: float
    max_abs_meV: float
    n_points: int

    def __call__(self, z_A):
        z = np.asarray(z_A, float)
        return EV_IN_MEV * (self.a_eV_A4 / z**4 + self.b_eV_A10 / z**10)

    def derivative(self, z_A):
        z = np.asarray(z_A, float)
        return EV_IN_MEV * (-4.0 * self.a_eV_A4 / z**5 - 10.0 * self.b_eV_A10 / z**11)


def fit_power(z_A, w_meV, window_A=DEFAULT_WINDOW_A, weighting="uniform", z0_A=3.34) -> PowerFit:
    """Weighted linear least squares of W = a/z^4 + b/z^10 over the window (meV data)."""
    z, w = np.asarray(z_A, float), np.asarray(w_meV, float)
    m = window_mask(z, window_A)
    z, w = z[m], w[m]
    _check_finite(w, "W data")
    s = _sigma(z, w, weighting, z0_A)
    B = np.stack([z**-4, z**-10], axis=1) * EV_IN_MEV
    coef, *_ = np.linalg.lstsq(B / s[:, None], w / s, rcond=None)
    if not np.all(np.isfinite(coef)):
        raise FitConvergenceError(f"A6/A7 fit over {window_A} A ({weighting}) gave non-finite coefficients")
    r = B @ coef - w
    return PowerFit(float(coef[0]), float(coef[1]), tuple(float(v) for v in window_A), weighting,
                    float(np.sqrt(np.mean(r**2))), float(np.abs(r).max()), int(m.sum()))


@dataclass(frozen=True)
class ExpFit:
    """An alternative W1(z) form: ``exp``: -B exp(-kappa (z - z0)); ``exp_pow``: the same times (z0/z)^n."""

    form: str
    B_meV: float
    kappa_per_A: float
    n: float
    z0_A: float
    window_A: tuple[float, float]
    weighting: str
    rms_meV: float
    max_abs_meV: float
    n_points: int

    def __call__(self, z_A):
        z = np.asarray(z_A, float)
        return -self.B_meV * np.exp(-self.kappa_per_A * (z - self.z0_A)) * (self.z0_A / z) ** self.n

    def derivative(self, z_A):
        z = np.asarray(z_A, float)
        return -(self.kappa_per_A + self.n / z) * self(z)


def fit_exponential(z_A, w_meV, form="exp", window_A=DEFAULT_WINDOW_A, weighting="uniform", z0_A=3.34,
                    max_nfev: int = 20000) -> ExpFit:
    """Nonlinear least squares of an exponential W1 form (W1 < 0 throughout the window).

    Raises FitConvergenceError if scipy's least_squares does not converge or
    returns non-finite parameters; FitError for an unknown form.
    """
    if form not in ("exp", "exp_pow"):
        raise FitError(f"W1 form = {form!r}: allowed: exp, exp_pow")
    z, w = np.asarray(z_A, float), np.asarray(w_meV, float)
    m = window_mask(z, window_A, min_points=4)
    z, w = z[m], w[m]
    _check_finite(w, "W1 data")
    if not np.all(w < 0):
        raise FitError(f"W1 changes sign in the z-window {window_A} A; the exponential forms need W1 < 0")
    s = _sigma(z, w, weighting, z0_A)
    # start from the log-linear fit of -W1
    k0, lnB = np.polyfit(-(z - z0_A), np.log(-w), 1)
    x0 = [lnB, k0] + ([0.0] if form == "exp_pow" else [])

    def model(p):
        n = p[2] if form == "exp_pow" else 0.0
        return -np.exp(p[0]) * np.exp(-p[1] * (z - z0_A)) * (z0_A / z) ** n

    res = least_squares(lambda p: (model(p) - w) / s, x0, method="lm", xtol=1e-14, ftol=1e-14, gtol=1e-14,
                        max_nfev=max_nfev)
    if not res.success or not np.all(np.isfinite(res.x)):
        raise FitConvergenceError(f"W1 '{form}' fit over {window_A} A ({weighting}) did not converge: {res.message}")
    r = model(res.x) - w
    return ExpFit(form, float(np.exp(res.x[0])), float(res.x[1]), float(res.x[2]) if form == "exp_pow" else 0.0,
                  float(z0_A), tuple(float(v) for v in window_A), weighting, float(np.sqrt(np.mean(r**2))),
                  float(np.abs(r).max()), int(m.sum()))


# --- from W0, W1 to the continuum parameters (A11-A14) ---------------------------

def derived_quantities(eps0_meV: float, eps1_meV: float, beta: float, z0_A: float, bond_A: float = BOND_A) -> dict:
    """Gamma0, U1e, tau_xm (Eq 16), Fx^max per width (Eq 22, Et = 345 N/m) from eps0, eps1, beta."""
    u1e_meV = (beta - 1.0) * eps1_meV
    out = {"beta_minus_1_times_epsilon1_meV": u1e_meV}
    a_nm = NM_PER_ANGSTROM * bond_A
    A0_nm2 = 3.0 * math.sqrt(3.0) / 4.0 * a_nm**2
    G1 = 4.0 * math.pi / (3.0 * a_nm)
    out["Gamma0_J_per_m2"] = N_per_m_from_eV_per_nm2(eps0_meV * MEV_IN_EV / A0_nm2)   # J/m^2 = N/m
    U1e = u1e_meV * MEV_IN_EV / A0_nm2                    # eV/nm^2
    out["U1e_J_per_m2"] = N_per_m_from_eV_per_nm2(U1e)
    out["tau_xm_GPa"] = GPa_from_eV_per_nm3(0.5 * math.sqrt(3.0) * U1e * G1) if U1e > 0 else float("nan")
    Et = eV_per_nm2_from_N_per_m(YOUNGS_2D_N_PER_M)       # eV/nm^2
    out["Fx_max_N_per_m"] = N_per_m_from_eV_per_nm2(4.0 / (3.0**0.75 * a_nm)
                                                    * math.sqrt(max(u1e_meV, 0.0) * MEV_IN_EV * Et))
    return out


def appendix_parameters(f0: PowerFit, f1: PowerFit, z0_A: float, bond_A: float = BOND_A) -> dict:
    """eps0, eps1, beta from a0, b0, a1, b1 at z0 (A11-A14), with the A13 consistency checks.

    eps1 = a1/z0^4, beta = -b1/(a1 z0^6) (A14).  eps0 = -(W0(z0) + 3/2 W1(z0))
    (A11 at uz = 0, since A13 gives U0(0) = -rho_s eps0).  A13 holds exactly only
    if (a0 + 3/2 a1)/z0^4 = -5/3 eps0 and (b0 + 3/2 b1)/z0^10 = 2/3 eps0, i.e.
    if the fitted AB energy has its minimum at z0; both "eps0 from the z^-4
    term" and "from the z^-10 term" are reported to show how far it is.
    """
    z0 = z0_A
    w0, w1 = float(f0(z0)), float(f1(z0))
    eps1 = EV_IN_MEV * f1.a_eV_A4 / z0**4
    beta = -f1.b_eV_A10 / (f1.a_eV_A4 * z0**6) if f1.a_eV_A4 != 0 else float("nan")
    eps0 = -(w0 + 1.5 * w1)
    c4 = f0.a_eV_A4 + 1.5 * f1.a_eV_A4
    c10 = f0.b_eV_A10 + 1.5 * f1.b_eV_A10
    z_min = (2.5 * c10 / -c4) ** (1.0 / 6.0) if c4 < 0 < c10 else float("nan")
    out = {"z0_A": z0, "W0_z0_meV": w0, "W1_z0_meV": w1, "epsilon0_meV": eps0, "epsilon1_meV": eps1, "beta": beta,
           "epsilon0_from_z4_term_meV": -0.6 * EV_IN_MEV * c4 / z0**4,
           "epsilon0_from_z10_term_meV": 1.5 * EV_IN_MEV * c10 / z0**10,
           "AB_minimum_of_fit_A": z_min}
    out.update(derived_quantities(eps0, eps1, beta, z0, bond_A))
    return out


# --- the direct fit of A9 ---------------------------------------------------------

def registry_f(ux_A, uy_A, bond_A: float = BOND_A):
    """Eq A10 in Angstrom: f(ux, uy) from AB (0 at AB, 4.5 at AA, 0.5 at SP)."""
    G = 4.0 * math.pi / (3.0 * bond_A)
    ph = G * (np.asarray(uy_A, float) - bond_A)
    return 1.5 + np.cos(ph) + 2.0 * np.cos(0.5 * ph) * np.cos(0.5 * math.sqrt(3.0) * G * np.asarray(ux_A, float))


def bilayer_dataset(W: AtomMonolayer, window_A, dz_A: float = 0.05):
    """DC bilayer energies for the direct fit: AA, AB, SP and generic shifts over the window.

    Returns (ux, uy, z, E_meV_per_atom) flat arrays; (ux, uy) from AB as in A9
    (the shift from AA is (ux, uy - a)).
    """
    lo, hi = window_A
    z = np.round(np.arange(lo, hi + 1e-9, dz_A), 10)
    window_mask(z, window_A)
    a = W.bond_A
    shifts = [(0.0, 0.0), (0.0, a), (0.5 * math.sqrt(3.0) * a, a)]   # AB, AA, SP as (ux, uy)
    shifts += [(p * a, q * a) for p, q in _GENERIC_SHIFTS_A_UNITS]
    ux, uy, zz = (np.array(v, float).ravel() for v in
                  np.broadcast_arrays(np.array(shifts)[:, None, 0], np.array(shifts)[:, None, 1], z[None, :]))
    e = W.bilayer_meV_per_atom(ux, uy - a, zz)
    return ux, uy, zz, e


def fit_bilayer_direct(ux_A, uy_A, z_A, e_meV, z0_A=None, bond_A: float = BOND_A, max_nfev: int = 20000,
                       weighting: str = "uniform") -> dict:
    """Fit A9 (eps0, eps1, beta; z0 too when ``z0_A`` is None) to bilayer energies per atom (meV).

    With z0 fixed the model is linear in (eps0, eps1, eps1*beta); with z0 free
    it is solved by scipy least_squares from the fixed-z0 solution at the data's
    AB minimum.  ``weighting`` as for :func:`fit_power` (near_z0 centres on the
    data's AB minimum).  FitConvergenceError if the fit does not converge.
    """
    ux, uy, z, e = (np.asarray(v, float) for v in (ux_A, uy_A, z_A, e_meV))
    _check_finite(e, "bilayer energies")
    if e.size < 5:
        raise FitError(f"direct A9 fit needs >= 5 bilayer energies, got {e.size}")
    f = registry_f(ux, uy, bond_A)
    ab = f < 1e-9
    z_start = float(z[ab][np.argmin(e[ab])]) if ab.any() else 3.4
    sig = _sigma(z, e, weighting, z_start if z0_A is None else float(z0_A))

    def linear(z0):
        s = z0 / z
        B = np.stack([-5.0 / 3.0 * s**4 + 2.0 / 3.0 * s**10, -(s**4) * f, s**10 * f], axis=1)
        c, *_ = np.linalg.lstsq(B / sig[:, None], e / sig, rcond=None)
        return c, B @ c - e

    if z0_A is None:
        c, _ = linear(z_start)

        def resid(p):
            s = p[3] / z
            return p[0] * (-5.0 / 3.0 * s**4 + 2.0 / 3.0 * s**10) + (-p[1] * s**4 + p[2] * s**10) * f - e

        res = least_squares(lambda p: resid(p) / sig, [*c, z_start], method="lm", xtol=1e-14, ftol=1e-14,
                            gtol=1e-14, max_nfev=max_nfev)
        if not res.success or not np.all(np.isfinite(res.x)):
            raise FitConvergenceError(f"direct A9 fit with free z0 ({weighting}) did not converge: {res.message}")
        c, z0 = res.x[:3], float(res.x[3])
        r = resid(res.x)
    else:
        z0 = float(z0_A)
        c, r = linear(z0)
    eps0, eps1, eps1beta = (float(v) for v in c)
    beta = eps1beta / eps1 if eps1 != 0 else float("nan")
    out = {"z0_A": z0, "z0_free": z0_A is None, "weighting": weighting, "epsilon0_meV": eps0, "epsilon1_meV": eps1,
           "beta": beta,
           "rms_meV_per_atom": float(np.sqrt(np.mean(r**2))), "max_abs_meV_per_atom": float(np.abs(r).max()),
           "n_points": int(e.size), "z_window_A": [float(z.min()), float(z.max())]}
    out.update(derived_quantities(eps0, eps1, beta, z0, bond_A))
    return out


def a9_model_meV(p: dict, ux_A, uy_A, z_A, bond_A: float = BOND_A):
    """A9 per atom (meV) for a fitted parameter dict (epsilon0_meV, epsilon1_meV, beta, z0_A)."""
    s = p["z0_A"] / np.asarray(z_A, float)
    return (p["epsilon0_meV"] * (-5.0 / 3.0 * s**4 + 2.0 / 3.0 * s**10)
            + p["epsilon1_meV"] * (-(s**4) + p["beta"] * s**10) * registry_f(ux_A, uy_A, bond_A))


# --- sensitivity ------------------------------------------------------------------

_KEYS = ("epsilon0_meV", "epsilon1_meV", "beta", "beta_minus_1_times_epsilon1_meV", "Gamma0_J_per_m2",
         "tau_xm_GPa", "Fx_max_N_per_m")


def _spread(rows: list[dict], keys) -> dict:
    out = {}
    for k in keys:
        v = np.array([r[k] for r in rows if k in r and r[k] is not None and np.isfinite(r[k])], float)
        if v.size:
            out[k] = {"min": float(v.min()), "max": float(v.max()), "median": float(np.median(v)),
                      "half_range": float(0.5 * (v.max() - v.min())), "n": int(v.size)}
    return out


def sensitivity(z_A, w0_meV, w1_meV, z0_A, W: AtomMonolayer | None = None,
                windows=WINDOWS_A, weightings=WEIGHTINGS) -> dict:
    """Every fitted number for each z-window x weighting, by the Appendix route and (when ``W`` is
    given) by the direct A9 fit with z0 free; with their ranges."""
    rows = []
    for win in windows:
        for wt in weightings:
            f0 = fit_power(z_A, w0_meV, win, wt, z0_A)
            f1 = fit_power(z_A, w1_meV, win, wt, z0_A)
            row = {"window_A": list(win), "weighting": wt, "a0_eV_A4": f0.a_eV_A4, "b0_eV_A10": f0.b_eV_A10,
                   "a1_eV_A4": f1.a_eV_A4, "b1_eV_A10": f1.b_eV_A10, "W0_rms_meV": f0.rms_meV,
                   "W1_rms_meV": f1.rms_meV, "W0_max_abs_meV": f0.max_abs_meV, "W1_max_abs_meV": f1.max_abs_meV}
            row.update(appendix_parameters(f0, f1, z0_A, W.bond_A if W else BOND_A))
            try:
                fe = fit_exponential(z_A, w1_meV, "exp", win, wt, z0_A)
                row["W1_exp_rms_meV"] = fe.rms_meV
                row["W1_exp_z0_meV"] = float(fe(z0_A))
            except FitError:
                pass
            rows.append(row)
    direct = []
    if W is not None:
        for win in windows:
            data = bilayer_dataset(W, win)
            for wt in weightings:
                d = fit_bilayer_direct(*data, z0_A=None, bond_A=W.bond_A, weighting=wt)
                d["window_A"] = list(win)
                direct.append(d)
    coef_keys = ("a0_eV_A4", "b0_eV_A10", "a1_eV_A4", "b1_eV_A10", "W1_z0_meV", "W0_z0_meV", "AB_minimum_of_fit_A")
    return {"appendix_route": rows, "appendix_route_spread": _spread(rows, coef_keys + _KEYS),
            "direct_A9": direct, "direct_A9_spread": _spread(direct, ("z0_A",) + _KEYS)}
