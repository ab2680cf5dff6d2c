"""The refit of the periodic interlayer potential (Eqs 1-4) from Kolmogorov-Crespi, as in the Appendix.

Route of the Appendix (A5-A14):

1. W0(z), W1(z) at each z from the DC atom-monolayer energy at two in-plane
   points (Eq A5): W(0, 0, z) = W0 + 6 W1 (hexagon centre) and
   W(a/sqrt3, 0, z) = W0 (the point where the registry sum of A5 vanishes).
2. Linear least squares of A6 and A7 (W = a/z^4 + b/z^10) over a z-window
   -> a0, b0, a1, b1; then A11-A14 at z0 -> eps0, eps1, beta and
   Gamma0 = eps0 / A0.
3. Independently, a direct fit of A9 (per atom: eps0 [-5/3 s^4 + 2/3 s^10] +
   eps1 [-s^4 + beta s^10] f(ux, uy), s = z0/z) to the DC bilayer energies at
   AA, AB, SP and generic shifts over the window, with z0 free.
4. Residuals; the sensitivity of every number to the window and the weighting;
   alternative W1(z) forms (exponential), with their effect on Gamma0,
   tau_xm (Eq 16) and Fx^max (Eq 22); the spread of (beta-1) eps1 and Gamma0.
5. LAMMPS references beside the DC numbers, and the paper's numbers checked
   against each other and against ours.

Which parameter set goes into ``interface.toml``: the direct A9 fit (z0 free)
over the default window - it is the very function the continuum model uses,
fitted to the quantity it represents (the bilayer energy per atom vs shift and
spacing), and its z0 is the fitted equilibrium spacing, so the continuum ribbon
rests where KC puts it.  The Appendix-route numbers (z0 fixed at the KC z0 as
the paper does) are in fit.json beside it.

Units: Angstrom and meV inside (the Appendix's and LAMMPS metal units), coefficients
a, b in eV A^4 and eV A^10 as in the paper; converted to nm / eV at the edge to
:mod:`continuum` (InterfaceParams takes meV and nm).
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gnrvdw.continuum import InterfaceParams, MaterialParams, write_parameter_file
from gnrvdw.units import EV_PER_NM_IN_NN

from .dc import (BOND_A, AtomMonolayer, areal_density_per_A2, bilayer_shells_meV, make_variant, sheet_atoms_A,
                 stacking_shift_A)
from .errors import FitConvergenceError, FitError
from .kc import KCParams, read_kc_file

#: The paper's Appendix numbers (eV A^n for a, b; meV for energies).
PAPER = {"a0_eV_A4": -8.316, "b0_eV_A10": 5402.0, "a1_eV_A4": 0.01651, "b1_eV_A10": -658.1,
         "W0_3p34_meV": -38.8, "W1_3p34_meV": -3.3, "epsilon0_meV": 41.1, "epsilon1_meV": 0.133,
         "beta": 28.7, "z0_A": 3.34, "gamma_meV": 41.1, "rho_s_per_A2": 0.382, "Gamma0_J_per_m2": 0.25,
         "Fx_max_N_per_m": 5.6}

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
        return 1e3 * (self.a_eV_A4 / z**4 + self.b_eV_A10 / z**10)

    def derivative(self, z_A):
        z = np.asarray(z_A, float)
        return 1e3 * (-4.0 * self.a_eV_A4 / z**5 - 10.0 * self.b_eV_A10 / z**11)


def fit_power(z_A, w_meV, window_A=DEFAULT_WINDOW_A, weighting="uniform", z0_A=3.34) -> PowerFit:
    """Weighted linear least squares of W = a/z^4 + b/z^10 over the window (meV data)."""
    z, w = np.asarray(z_A, float), np.asarray(w_meV, float)
    m = window_mask(z, window_A)
    z, w = z[m], w[m]
    _check_finite(w, "W data")
    s = _sigma(z, w, weighting, z0_A)
    B = np.stack([z**-4, z**-10], axis=1) * 1e3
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
    from scipy.optimize import least_squares  # noqa: PLC0415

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
    a_nm = 0.1 * bond_A
    A0_nm2 = 3.0 * math.sqrt(3.0) / 4.0 * a_nm**2
    G1 = 4.0 * math.pi / (3.0 * a_nm)
    out["Gamma0_J_per_m2"] = eps0_meV * 1e-3 / A0_nm2 * EV_PER_NM_IN_NN
    U1e = u1e_meV * 1e-3 / A0_nm2                         # eV/nm^2
    out["U1e_J_per_m2"] = U1e * EV_PER_NM_IN_NN
    out["tau_xm_GPa"] = 0.5 * math.sqrt(3.0) * U1e * G1 * EV_PER_NM_IN_NN if U1e > 0 else float("nan")
    Et = YOUNGS_2D_N_PER_M / EV_PER_NM_IN_NN              # eV/nm^2
    out["Fx_max_N_per_m"] = (4.0 / (3.0**0.75 * a_nm) * math.sqrt(max(u1e_meV, 0.0) * 1e-3 * Et)
                             * EV_PER_NM_IN_NN)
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
    eps1 = 1e3 * f1.a_eV_A4 / z0**4
    beta = -f1.b_eV_A10 / (f1.a_eV_A4 * z0**6) if f1.a_eV_A4 != 0 else float("nan")
    eps0 = -(w0 + 1.5 * w1)
    c4 = f0.a_eV_A4 + 1.5 * f1.a_eV_A4
    c10 = f0.b_eV_A10 + 1.5 * f1.b_eV_A10
    z_min = (2.5 * c10 / -c4) ** (1.0 / 6.0) if c4 < 0 < c10 else float("nan")
    out = {"z0_A": z0, "W0_z0_meV": w0, "W1_z0_meV": w1, "epsilon0_meV": eps0, "epsilon1_meV": eps1, "beta": beta,
           "epsilon0_from_z4_term_meV": -0.6e3 * c4 / z0**4, "epsilon0_from_z10_term_meV": 1.5e3 * c10 / z0**10,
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
    from scipy.optimize import least_squares  # noqa: PLC0415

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
    out = {"z0_A": z0, "z0_free": z0_A is None, "weighting": weighting, "epsilon0_meV": eps0, "epsilon1_meV": eps1, "beta": beta,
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


# --- the n-shell fit (continuum.potential with harmonics = n) and its checks -----------------------------

#: The slides and the attached part of a peel sample the interface within about +-0.3 A of the AB minimum (the
#: 3-5 A window of the Appendix route missed the normal curvature there by 17 %); the z-forms are fitted there.
SHELL_HALF_WINDOW_A = 0.3
MAX_AUTO_HARMONICS = 13
CHECK_TOLERANCE = 0.02

CHECK_DEFINITIONS = {
    "AA_minus_AB_meV_per_atom": "rigid flat bilayer at the AB spacing z0: E(AA) - E(AB) per atom of one layer",
    "SP_minus_AB_meV_per_atom": "the same, E(SP) - E(AB), SP = AB shifted by (0, -a/2)",
    "shear_stiffness_x_eV_per_nm2_per_atom": "d2E/dux2 at AB, z0 fixed (ux along zigzag x), per atom",
    "shear_stiffness_y_eV_per_nm2_per_atom": "d2E/duy2 at AB, z0 fixed (uy along armchair y), per atom",
    "adhesion_meV_per_atom": "-E(AB) at z0, per atom",
    "z0_nm": "the AB spacing of least energy",
    "normal_curvature_eV_per_nm2_per_atom": "d2E/dz2 of AB stacking at z0, per atom",
    "max_force_zigzag_line_eV_per_nm_per_atom":
        "max |dE/dt| of the rigid flake along u = (t, 0), 0 <= t <= sqrt3 a, at z0 (constrained zigzag slide)",
    "max_force_SP_path_eV_per_nm_per_atom":
        "max |dE/dt| along u = (0, -t), 0 <= t <= a: AB -> SP -> BA at z0 (the armchair path that avoids AA)",
    "max_force_over_AA_eV_per_nm_per_atom":
        "max |dE/dt| along u = (0, t), 0 <= t <= a: AB -> AA at z0 (constrained armchair slide)",
}


def landscape_checks(energy_meV, grad_meV_per_A, bond_A: float = BOND_A, z_bounds_A=(3.0, 4.0)) -> dict:
    """The check quantities of a rigid flat flake on a landscape given as E(ux, uy, z) (meV per atom, u from AB,
    Angstrom) and its in-plane gradient (meV/A per atom); see CHECK_DEFINITIONS.  Units of the keys."""
    from scipy.optimize import minimize_scalar  # noqa: PLC0415

    a = bond_A
    z0 = float(minimize_scalar(lambda z: energy_meV(0.0, 0.0, z), bounds=z_bounds_A, method="bounded",
                               options={"xatol": 1e-7}).x)
    e0 = energy_meV(0.0, 0.0, z0)
    hz, hx = 0.005, 0.002
    kzz = (energy_meV(0.0, 0.0, z0 + hz) + energy_meV(0.0, 0.0, z0 - hz) - 2.0 * e0) / hz**2
    kx = (grad_meV_per_A(hx, 0.0, z0)[0] - grad_meV_per_A(-hx, 0.0, z0)[0]) / (2.0 * hx)
    ky = (grad_meV_per_A(0.0, hx, z0)[1] - grad_meV_per_A(0.0, -hx, z0)[1]) / (2.0 * hx)

    def path_max(e, length):
        e = np.asarray(e, float)

        def force(t):
            return -abs(float(np.dot(grad_meV_per_A(t * e[0], t * e[1], z0), e)))

        t = np.linspace(0.0, length, 41)
        vals = [force(x) for x in t]
        i = int(np.argmin(vals))
        lo, hi = t[max(i - 1, 0)], t[min(i + 1, t.size - 1)]
        r = minimize_scalar(force, bounds=(lo, hi), method="bounded", options={"xatol": 1e-6 * a})
        return -min(float(r.fun), vals[i])

    return {
        "AA_minus_AB_meV_per_atom": energy_meV(0.0, a, z0) - e0,
        "SP_minus_AB_meV_per_atom": energy_meV(0.0, -0.5 * a, z0) - e0,
        "shear_stiffness_x_eV_per_nm2_per_atom": 0.1 * kx,
        "shear_stiffness_y_eV_per_nm2_per_atom": 0.1 * ky,
        "adhesion_meV_per_atom": -e0,
        "z0_nm": 0.1 * z0,
        "normal_curvature_eV_per_nm2_per_atom": 0.1 * kzz,
        "max_force_zigzag_line_eV_per_nm_per_atom": 0.01 * path_max((1.0, 0.0), math.sqrt(3.0) * a),
        "max_force_SP_path_eV_per_nm_per_atom": 0.01 * path_max((0.0, -1.0), a),
        "max_force_over_AA_eV_per_nm_per_atom": 0.01 * path_max((0.0, 1.0), a),
    }


def model_checks(ip: InterfaceParams) -> dict:
    """The checks of the continuum potential itself (E per atom = A0 U)."""
    from gnrvdw.continuum import potential as cpot  # noqa: PLC0415

    A0 = ip.cell_area_nm2

    def ev(ux, uy, z):
        return cpot.evaluate(np.array([0.1 * ux, 0.1 * uy, 0.1 * z - ip.z0_nm]), ip, order=1)

    z0 = 10.0 * ip.z0_nm
    return landscape_checks(lambda x, y, z: 1e3 * A0 * float(ev(x, y, z)[0]),
                            lambda x, y, z: 1e2 * A0 * ev(x, y, z)[1][:2], 10.0 * ip.bond_nm,
                            (z0 - 0.5, z0 + 0.5))


def dc_checks(W: AtomMonolayer) -> dict:
    """The checks of the DC lattice sum (the gradient by central differences, h = 1e-4 A)."""
    a, h = W.bond_A, 1e-4

    def e(ux, uy, z):
        return float(W.bilayer_meV_per_atom(ux, uy - a, z))

    def g(ux, uy, z):
        return np.array([e(ux + h, uy, z) - e(ux - h, uy, z), e(ux, uy + h, z) - e(ux, uy - h, z)]) / (2 * h)

    return landscape_checks(e, g, a)


def lammps_checks(kc_path: str, rcut_A: float, taper: bool, bond_A: float = BOND_A):
    """The checks from pair kolmogorov/crespi/full itself (LAMMPS forces for the gradient); (dict, seconds)."""
    from gnrvdw.atomistic.references import KCSetup, RigidBilayer  # noqa: PLC0415

    t = time.perf_counter()
    a = 0.1 * bond_A
    with RigidBilayer(KCSetup(kc_file=kc_path, rcut_nm=0.1 * rcut_A, taper=int(taper), bond_nm=a)) as rb:
        def e(ux, uy, z):
            return 1e3 * rb.energy_force((0.1 * ux, 0.1 * uy - a), 0.1 * z)[0]

        def g(ux, uy, z):
            return -1e2 * rb.energy_force((0.1 * ux, 0.1 * uy - a), 0.1 * z)[1][:2]

        out = landscape_checks(e, g, bond_A)
    return out, time.perf_counter() - t


def compare_checks(reference: dict, model: dict, dc: dict | None = None) -> dict:
    """{check: {"reference", "model", "rel_error"[, "dc"]}}; rel_error = model / reference - 1."""
    out = {}
    for k, ref in reference.items():
        row = {"reference": ref, "model": model[k], "rel_error": model[k] / ref - 1.0 if ref else float("nan")}
        if dc is not None:
            row["dc"] = dc[k]
        out[k] = row
    return out


def fit_shells(W: AtomMonolayer, n_shells: int, half_window_A: float = SHELL_HALF_WINDOW_A, n_z: int = 13) -> dict:
    """z-forms of U0 and of the first n shells from the DC lattice sum over z0 +- half_window.

    U0: z0 and eps0 are the DC AB minimum and its depth, curvature0 matches the DC curvature there
    (so adhesion, z0 and the normal stiffness are exact), anharmonicity0 by least squares over the window.
    Each shell: (c4, c10, c16) of c4 s^4 + c10 s^10 + c16 s^16 (s = z0/z) by least squares over the
    window, with the value at z0 held exact (the in-plane checks are taken at z0).
    Returns a dict (meV per atom, Angstrom) with the residuals.
    """
    from scipy.optimize import minimize_scalar  # noqa: PLC0415

    if not (isinstance(n_shells, int) and 1 <= n_shells <= MAX_AUTO_HARMONICS):
        raise FitError(f"harmonics = {n_shells!r}: must be an integer from 1 to {MAX_AUTO_HARMONICS} or 'auto'")
    z0 = float(minimize_scalar(lambda q: float(W.stacking_meV_per_atom("AB", q)), bounds=(3.0, 4.0),
                               method="bounded", options={"xatol": 1e-8}).x)
    z = z0 + np.linspace(-half_window_A, half_window_A, n_z)
    mid = n_z // 2
    z[mid] = z0
    e_ab, U, levels = bilayer_shells_meV(W, z, n_shells)
    eps0 = -e_ab[mid]
    h = 0.002
    eh = [float(W.stacking_meV_per_atom("AB", z0 + d)) for d in (-h, h)]
    kzz = (eh[0] + eh[1] - 2.0 * e_ab[mid]) / h**2           # meV/A^2
    curvature0 = (kzz * z0**2 - 40.0 * eps0) / 72.0           # k = (40 eps0 + 72 c) / z0^2
    s = z0 / z
    u0_model = eps0 * (-5.0 / 3.0 * s**4 + 2.0 / 3.0 * s**10) + curvature0 * s**4 * (1 - s**6) ** 2
    g3 = s**4 * (1 - s**6) ** 3  # zero value, slope and curvature at z0: least squares over the window
    anharmonicity0 = float(np.dot(g3, e_ab - u0_model) / np.dot(g3, g3))
    u0_model = u0_model + anharmonicity0 * g3
    coef = np.empty((n_shells, 3))
    resid = []
    for k in range(n_shells):
        y = U[:, k]
        B = np.stack([s**4 - s**16, s**10 - s**16], axis=1)
        c, *_ = np.linalg.lstsq(B, y - y[mid] * s**16, rcond=None)
        coef[k] = [c[0], c[1], y[mid] - c[0] - c[1]]
        fit = coef[k, 0] * s**4 + coef[k, 1] * s**10 + coef[k, 2] * s**16
        resid.append({"shell": k + 1, "G_over_G1": float(math.sqrt(levels[k])), "U_z0_meV": float(y[mid]),
                      "max_abs_meV": float(np.abs(fit - y).max()),
                      "max_rel": float(np.abs(fit - y).max() / max(np.abs(y).max(), 1e-30))})
    return {"z0_A": z0, "epsilon0_meV": eps0, "curvature0_meV": curvature0, "anharmonicity0_meV": anharmonicity0,
            "coefficients_meV": coef,
            "window_A": [float(z[0]), float(z[-1])], "n_z": n_z, "U0_max_abs_meV": float(np.abs(u0_model - e_ab).max()),
            "shell_residuals": resid, "shells_G2_over_G1sq": levels.tolist(), "bond_A": W.bond_A}


def params_from_shells(sh: dict, n: int) -> InterfaceParams:
    """The InterfaceParams of the first n shells of a :func:`fit_shells` result."""
    c = sh["coefficients_meV"][:n]
    eps1 = -float(c[0, 0])
    if not eps1 > 0 or not c[0, 1] / eps1 > 1:
        raise FitError(f"first shell s^4, s^10 coefficients {c[0, :2].tolist()} meV: need eps1 > 0 and beta > 1")
    return InterfaceParams(epsilon0_meV=sh["epsilon0_meV"], epsilon1_meV=eps1, beta=float(c[0, 1]) / eps1,
                           z0_nm=0.1 * sh["z0_A"], bond_nm=0.1 * sh["bond_A"], curvature0_meV=sh["curvature0_meV"],
                           anharmonicity0_meV=sh["anharmonicity0_meV"],
                           epsilon1_s16_meV=float(c[0, 2]), harmonics=n,
                           shell_s4_meV=[float(v) for v in c[1:, 0]], shell_s10_meV=[float(v) for v in c[1:, 1]],
                           shell_s16_meV=[float(v) for v in c[1:, 2]])


def choose_harmonics(sh: dict, reference: dict, harmonics, tolerance: float = CHECK_TOLERANCE):
    """(n, params, model checks, per-n worst error) for harmonics = n or 'auto' (fewest within tolerance)."""
    n_max = len(sh["coefficients_meV"])
    trials = range(1, n_max + 1) if harmonics == "auto" else [int(harmonics)]
    worst = {}
    for n in trials:
        ip = params_from_shells(sh, n)
        mc = model_checks(ip)
        worst[n] = max(abs(mc[k] / reference[k] - 1.0) for k in reference)
        if harmonics != "auto" or worst[n] <= tolerance:
            return n, ip, mc, worst
    return n, ip, mc, worst


# --- output helpers ------------------------------------------------------------------

def _atomic_write_text(path: Path, text: str):
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    tmp.write_text(text)
    os.replace(tmp, path)


def _atomic_savefig(fig, path: Path):
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    fig.savefig(tmp, format="png", dpi=110)
    os.replace(tmp, path)


def _clean(obj):
    """JSON-safe: numpy scalars to Python, NaN/inf to None."""
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    return obj


def paper_consistency(bond_A: float = BOND_A) -> dict:
    """The paper's Appendix numbers checked against each other (A3, A6, A7, A11, A13, A14)."""
    P = PAPER
    z0 = P["z0_A"]
    w0 = 1e3 * (P["a0_eV_A4"] / z0**4 + P["b0_eV_A10"] / z0**10)
    w1 = 1e3 * (P["a1_eV_A4"] / z0**4 + P["b1_eV_A10"] / z0**10)
    eps1 = 1e3 * P["a1_eV_A4"] / z0**4
    beta = -P["b1_eV_A10"] / (P["a1_eV_A4"] * z0**6)
    c4 = P["a0_eV_A4"] + 1.5 * P["a1_eV_A4"]
    c10 = P["b0_eV_A10"] + 1.5 * P["b1_eV_A10"]
    rho = areal_density_per_A2(bond_A)
    gamma = 0.3 * math.pi * 10.238 * P["rho_s_per_A2"] * z0**2
    out = {
        "A6_at_z0_from_a0_b0_meV": w0, "stated_W0_3p34_meV": P["W0_3p34_meV"],
        "A7_at_z0_from_a1_b1_meV": w1, "stated_W1_3p34_meV": P["W1_3p34_meV"],
        "A14_epsilon1_from_a1_meV": eps1, "stated_epsilon1_meV": P["epsilon1_meV"],
        "A14_beta_from_a1_b1": beta, "stated_beta": P["beta"],
        "A11_epsilon0_from_fits_meV": -(w0 + 1.5 * w1),
        "A11_epsilon0_from_stated_W0_W1_meV": -(P["W0_3p34_meV"] + 1.5 * P["W1_3p34_meV"]),
        "A13_epsilon0_from_z4_coefficients_meV": -0.6e3 * c4 / z0**4,
        "A13_epsilon0_from_z10_coefficients_meV": 1.5e3 * c10 / z0**10,
        "AB_minimum_of_paper_fits_A": (2.5 * c10 / -c4) ** (1.0 / 6.0),
        "gamma_3_10_pi_A_rho_s_z0sq_meV": gamma, "stated_epsilon0_meV": P["epsilon0_meV"],
        "rho_s_lattice_per_A2": rho,
        "Gamma0_from_stated_epsilon0_J_per_m2": derived_quantities(P["epsilon0_meV"], eps1, beta, z0)["Gamma0_J_per_m2"],
    }
    out["findings"] = [
        f"A6 with a0, b0 gives W0(3.34) = {w0:.2f} meV, not the stated -38.8 meV ({100 * (w0 / -38.8 - 1):+.1f} %).",
        f"A7 with a1, b1 gives W1(3.34) = {w1:.3f} meV, not the stated -3.3 meV ({100 * (w1 / -3.3 - 1):+.1f} %); "
        "(beta-1) eps1 = 0.133 x 27.7 = 3.68 meV follows a1, b1, not the stated W1.",
        f"eps1 = a1/z0^4 = {eps1:.4f} meV and beta = -b1/(a1 z0^6) = {beta:.2f} are consistent with a1, b1 (A14).",
        f"eps0 = 41.1 meV equals -(W0 + 1.5 W1) at z0 from the fitted a0..b1 ({-(w0 + 1.5 * w1):.2f} meV, A11) and also "
        f"gamma = 3/10 pi A rho_s z0^2 = {gamma:.2f} meV (A3): the two coincide; from the stated W0, W1 A11 gives "
        f"{-(P['W0_3p34_meV'] + 1.5 * P['W1_3p34_meV']):.2f} meV instead.",
        f"A13 cannot hold exactly with these a0..b1: the z^-4 terms give eps0 = {-0.6e3 * c4 / z0**4:.2f} meV, "
        f"the z^-10 terms {1.5e3 * c10 / z0**10:.2f} meV; the fitted AB energy has its minimum at "
        f"{(2.5 * c10 / -c4) ** (1 / 6):.3f} A, not at z0 = 3.34 A.",
    ]
    return out


# --- plots -----------------------------------------------------------------------------

def _plots(out_dir: Path, z, w0, w1, f0, f1, alts, W, z0_A, direct):
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    lo, hi = f0.window_A
    m = (z >= lo - 1e-9) & (z <= hi + 1e-9)
    fig, ax = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    ax[0, 0].plot(z, w0, "k.", ms=3, label="DC two-point W0")
    ax[0, 0].plot(z, f0(z), "r-", label=f"A6 fit {lo}-{hi} A")
    ax[0, 0].set_ylim(min(w0[m].min(), -50) * 1.1, 20)
    ax[0, 0].set_ylabel("W0 (meV)")
    ax[0, 0].legend()
    ax[1, 0].plot(z[m], f0(z[m]) - w0[m], "r-")
    ax[1, 0].axhline(0, color="k", lw=0.5)
    ax[1, 0].set_ylabel("A6 fit - DC (meV)")
    ax[1, 0].set_xlabel("z (A)")
    ax[0, 1].semilogy(z, -w1, "k.", ms=3, label="DC two-point -W1")
    ax[0, 1].semilogy(z, np.abs(f1(z)), "r-", label="|A7 fit|")
    styles = ["b--", "g:"]
    for (name, fa), st in zip(alts.items(), styles):
        ax[0, 1].semilogy(z, -fa(z), st, label=f"-W1 {name}")
    ax[0, 1].set_ylabel("-W1 (meV)")
    ax[0, 1].legend()
    ax[1, 1].plot(z[m], f1(z[m]) - w1[m], "r-", label="A7")
    for (name, fa), st in zip(alts.items(), styles):
        ax[1, 1].plot(z[m], fa(z[m]) - w1[m], st, label=name)
    ax[1, 1].axhline(0, color="k", lw=0.5)
    ax[1, 1].set_ylabel("fit - DC (meV)")
    ax[1, 1].set_xlabel("z (A)")
    ax[1, 1].legend()
    for a in ax.ravel():
        a.axvline(z0_A, color="0.6", lw=0.5)
    fig.suptitle(f"W0(z), W1(z) (Eq A5 two-point) and fits (A6, A7, exponential); {W.variant.name} variant")
    fig.tight_layout()
    _atomic_savefig(fig, out_dir / "W0_W1_fits.png")
    plt.close(fig)

    # Fig A1: atom-monolayer landscape at z0
    a = W.bond_A
    g = np.linspace(-2.5 * a, 2.5 * a, 121)
    X, Y = np.meshgrid(g, g)
    E = W(X, Y, z0_A)
    fig, ax = plt.subplots(figsize=(6, 5))
    cs = ax.contourf(X, Y, E, 30, cmap="viridis")
    fig.colorbar(cs, label="W_DC (meV)")
    at = sheet_atoms_A(3.0 * a, a)
    ax.plot(at[:, 0], at[:, 1], "wo", ms=4)
    ax.set_aspect("equal")
    ax.set_xlim(g[0], g[-1])
    ax.set_ylim(g[0], g[-1])
    ax.set_xlabel("x (A, zigzag)")
    ax.set_ylabel("y (A, armchair)")
    ax.set_title(f"C atom on graphene, z = {z0_A:.3f} A (cf. Fig A1b)")
    fig.tight_layout()
    _atomic_savefig(fig, out_dir / "landscape_atom.png")
    plt.close(fig)

    # Fig A2: bilayer landscape (shift from AA), DC and the direct A9 fit
    g = np.linspace(-2.0 * a, 2.0 * a, 61)
    X, Y = np.meshgrid(g, g)
    E = W.bilayer_meV_per_atom(X, Y, z0_A)
    Efit = a9_model_meV(direct, X, Y + a, np.full_like(X, z0_A), a)
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.6))
    cs = ax[0].contourf(X, Y, E, 30, cmap="viridis")
    fig.colorbar(cs, ax=ax[0], label="meV/atom")
    for name in ("AA", "AB", "SP"):
        sx, sy = stacking_shift_A(name, a)
        ax[0].plot(sx, sy, "w+")
        ax[0].annotate(name, (sx, sy), color="w")
    ax[0].set_title(f"DC bilayer energy per atom, z = {z0_A:.3f} A (cf. Fig A2b)")
    cs = ax[1].contourf(X, Y, Efit - E, 30, cmap="coolwarm")
    fig.colorbar(cs, ax=ax[1], label="meV/atom")
    ax[1].set_title("direct A9 fit - DC")
    for a_ in ax:
        a_.set_aspect("equal")
        a_.set_xlabel("shift x from AA (A)")
        a_.set_ylabel("shift y from AA (A)")
    fig.tight_layout()
    _atomic_savefig(fig, out_dir / "landscape_bilayer.png")
    plt.close(fig)
    return ["W0_W1_fits.png", "landscape_atom.png", "landscape_bilayer.png"]


# --- the entry point -----------------------------------------------------------------

def _lammps_references(kc_path: str, W: AtomMonolayer, z_ref_A: float, lammps_variant):
    """LAMMPS KC-full (the lammps variant's cutoff and taper) beside the DC at z_ref; None without LAMMPS."""
    try:
        from gnrvdw.atomistic.references import KCSetup, atom_monolayer_energies_eV, bilayer_energies_eV_per_atom  # noqa
        v = lammps_variant
        setup = KCSetup(kc_file=kc_path, rcut_nm=0.1 * v.rcut_A, taper=int(v.taper), bond_nm=0.1 * W.bond_A)
        t = time.perf_counter()
        e = atom_monolayer_energies_eV(np.array([0.0, W.bond_A / math.sqrt(3.0)]) / 10, 0.0, z_ref_A / 10, setup)
        zs = np.round(np.arange(3.0, 5.0 + 1e-9, 0.25), 10)
        b = bilayer_energies_eV_per_atom(["AA", "AB", "SP"], zs / 10, setup) * 1e3
        b_ref = bilayer_energies_eV_per_atom(["AA", "AB", "SP"], [z_ref_A / 10], setup)[:, 0] * 1e3
        elapsed = time.perf_counter() - t
    except ImportError as exc:
        return None, f"LAMMPS unavailable: {exc}"
    w0 = 1e3 * e[1]
    w1 = 1e3 * (e[0] - e[1]) / 6.0
    dc_z = np.array([W.stacking_meV_per_atom(s, zs) for s in ("AA", "AB", "SP")])
    ref = {"settings": {"pair_style": f"hybrid/overlay zero 4.0 kolmogorov/crespi/full {10 * setup.rcut_nm:g} "
                                      f"{setup.taper}", "kc_file": kc_path},
           "W0_meV": w0, "W1_meV": w1,
           "bilayer": {k: float(v) for k, v in zip(("AA", "AB", "SP"), b_ref)},
           "bilayer_z_A": zs.tolist(), "bilayer_vs_z_meV_per_atom": {k: b[i].tolist() for i, k in
                                                                    enumerate(("AA", "AB", "SP"))},
           "max_abs_lammps_minus_dc_meV_per_atom_3_to_5A": float(np.abs(b - dc_z).max()),
           "seconds": elapsed}
    return ref, ""


def fit_interface(kc: str = "CC.KC-full", variant: str = "paper", out_dir: Path | str = Path("fit_interface"),
                  progress: bool = True, window_A=DEFAULT_WINDOW_A, weighting: str = "uniform",
                  lammps_rcut_A: float | None = None, lammps_taper: bool | None = None, harmonics=None) -> dict:
    """Refit eps0, eps1, beta (and z0) from a KC parameter file; write interface.toml, fit.json and plots.

    kc      : KC file (path, or a name in LAMMPS's potentials dir); its C-C row is used
    variant : 'paper' (r_cut 20 A, d 2 A, continuum tail) or 'lammps' (pair kolmogorov/crespi/full itself)
    lammps_rcut_A, lammps_taper : the pair style's cutoff and taper flag for the lammps variant and for the
              LAMMPS reference numbers (default 16 A and taper 0, the pair style's own default; CH_taper.KC was
              parametrised with taper 1, and the MD engine runs with taper 1 by default -- see
              atomistic.quasistatic.interactions.Interactions -- so refit with lammps_taper=True to match those runs)
    harmonics : None (the paper's route: the direct A9 fit over ``window_A`` goes into interface.toml), an
              integer n (the n-shell potential of :func:`fit_shells`, z-forms fitted over z0 +- 0.3 A), or
              "auto": the fewest shells whose checks are all within 2 % (:func:`choose_harmonics`)
    fit.json's ``checks`` compares the written potential with the reference: LAMMPS (pair
    kolmogorov/crespi/full at the lammps settings) for the lammps variant, the DC lattice sum for the paper
    variant (LAMMPS cannot run its 20 A smoothing and continuum tail; its LAMMPS numbers are beside).
    Returns the fit.json content (plus a one-line 'summary').  FitError on bad
    input (malformed KC file, unknown variant, empty z-window),
    FitConvergenceError if a nonlinear fit does not converge.
    """
    t_start = time.perf_counter()
    if not (harmonics is None or harmonics == "auto" or (isinstance(harmonics, int) and not isinstance(harmonics, bool)
                                                         and 1 <= harmonics <= MAX_AUTO_HARMONICS)):
        raise FitError(f"harmonics = {harmonics!r}: allowed: 'auto' or an integer from 1 to {MAX_AUTO_HARMONICS}")
    lmp_variant = make_variant("lammps", rcut_A=lammps_rcut_A, taper=lammps_taper)
    dc_variant = lmp_variant if variant == "lammps" else make_variant(variant)
    window_mask(Z_GRID_A, window_A)
    p: KCParams = read_kc_file(kc)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    W = AtomMonolayer(p, dc_variant)
    z0_kc = p.z0_A

    def say(msg):
        if progress:
            print(f"[fit interface] {msg}", file=sys.stderr, flush=True)

    say(f"{p.source}: DC ({variant}) W0(z), W1(z) on {Z_GRID_A.size} spacings")
    z = Z_GRID_A
    w0, w1 = W.two_point_W0_W1_meV(z)
    w0_334, w1_334 = (float(v) for v in W.two_point_W0_W1_meV(3.34))

    # Appendix route at the KC z0 (the paper's convention) and at the chosen window/weighting
    f0 = fit_power(z, w0, window_A, weighting, z0_kc)
    f1 = fit_power(z, w1, window_A, weighting, z0_kc)
    appendix = appendix_parameters(f0, f1, z0_kc, W.bond_A)
    alts = {form: fit_exponential(z, w1, form, window_A, weighting, z0_kc) for form in ("exp", "exp_pow")}
    alt_effect = {}
    for form, fa in alts.items():
        w1a = float(fa(z0_kc))
        eps0a = -(float(f0(z0_kc)) + 1.5 * w1a)
        # (beta-1) eps1 = -W1(z0) (A12, A14); an equivalent (eps1, beta) that matches W1 and dW1/dz at z0:
        # eps1 (1 - beta) = W1, eps1 (10 beta - 4) / z0 = W1'  ->  beta = (k z0 - 4)/(k z0 - 10), k = -W1'/W1
        kz = -float(fa.derivative(z0_kc)) / w1a * z0_kc
        beta_eq = (kz - 4.0) / (kz - 10.0) if abs(kz - 10.0) > 1e-9 else float("nan")
        eps1_eq = -w1a / (beta_eq - 1.0) if np.isfinite(beta_eq) and beta_eq != 1 else float("nan")
        d = derived_quantities(eps0a, eps1_eq, beta_eq, z0_kc, W.bond_A)
        alt_effect[form] = {"B_meV": fa.B_meV, "kappa_per_A": fa.kappa_per_A, "n": fa.n, "rms_meV": fa.rms_meV,
                            "max_abs_meV": fa.max_abs_meV, "W1_z0_meV": w1a, "epsilon0_meV": eps0a,
                            "slope_matched_epsilon1_meV": eps1_eq, "slope_matched_beta": beta_eq, **d,
                            "change_vs_A7": {k: d[k] - appendix[k] for k in
                                             ("Gamma0_J_per_m2", "tau_xm_GPa", "Fx_max_N_per_m",
                                              "beta_minus_1_times_epsilon1_meV")}}
    say("direct A9 fit to the DC bilayer energies")
    data = bilayer_dataset(W, window_A)
    direct = fit_bilayer_direct(*data, z0_A=None, bond_A=W.bond_A)
    direct_fixed = fit_bilayer_direct(*data, z0_A=z0_kc, bond_A=W.bond_A)
    say("sensitivity to window and weighting")
    sens = sensitivity(z, w0, w1, z0_kc, W)

    from scipy.optimize import minimize_scalar  # noqa: PLC0415
    zeq = minimize_scalar(lambda q: float(W.stacking_meV_per_atom("AB", q)), bounds=(3.0, 4.0),
                          method="bounded", options={"xatol": 1e-7}).x
    dc_bilayer = {s: float(W.stacking_meV_per_atom(s, 3.34)) for s in ("AA", "AB", "SP")}
    # Eqs A5/A8 keep only the first star of reciprocal vectors; KC's higher harmonics show up as
    # SP - AB != (AA - AB)/9 and as the miss of A5 at the bond midpoint
    bx = 0.5 * math.sqrt(3.0) * W.bond_A
    higher_harmonics = {"z_A": 3.34, "AA_minus_AB_meV": dc_bilayer["AA"] - dc_bilayer["AB"],
                 "SP_minus_AB_meV": dc_bilayer["SP"] - dc_bilayer["AB"],
                 "SP_minus_AB_first_harmonic_meV": (dc_bilayer["AA"] - dc_bilayer["AB"]) / 9.0,
                 "A8_AA_minus_AB_from_W1_meV": -4.5 * w1_334, "A8_SP_minus_AB_from_W1_meV": -0.5 * w1_334,
                 "atom_bond_midpoint_dc_meV": float(W(bx, 0.0, 3.34)),
                 "atom_bond_midpoint_A5_meV": float(W.two_point_W0_W1_meV(3.34)[0]) - 2.0 * w1_334}

    say("LAMMPS references")
    lmp_ref, lmp_note = _lammps_references(str(p.source), W, 3.34, lmp_variant)

    say("checks: rigid flat flake on the DC landscape" + ("" if lmp_ref is None else " and in LAMMPS"))
    dc_chk = dc_checks(W)
    lmp_chk, lmp_chk_s = (None, 0.0) if lmp_ref is None else lammps_checks(str(p.source), lmp_variant.rcut_A,
                                                                          lmp_variant.taper, W.bond_A)
    if variant == "lammps" and lmp_chk is not None:
        ref_chk, ref_src = lmp_chk, (f"LAMMPS kolmogorov/crespi/full {lmp_variant.rcut_A:g} A, taper "
                                     f"{int(lmp_variant.taper)} (rigid periodic bilayer, atomistic.references)")
    else:
        ref_chk, ref_src = dc_chk, f"DC lattice sum, {variant} variant (fitting.dc)"
    shells = None
    if harmonics is None:
        params = InterfaceParams(epsilon0_meV=direct["epsilon0_meV"], epsilon1_meV=direct["epsilon1_meV"],
                                 beta=direct["beta"], z0_nm=0.1 * direct["z0_A"], bond_nm=0.1 * W.bond_A)
        model_chk = model_checks(params)
        how = (f"direct fit of Eq A9 to the DC bilayer energies, z window {list(window_A)} A, "
               f"z0 free; rms {direct['rms_meV_per_atom']:.3g} meV/atom")
        source = "direct_A9_fit"
    else:
        say(f"shells of the DC landscape over z0 +- {SHELL_HALF_WINDOW_A} A, harmonics = {harmonics}")
        sh = fit_shells(W, MAX_AUTO_HARMONICS if harmonics == "auto" else harmonics)
        n, params, model_chk, worst = choose_harmonics(sh, ref_chk, harmonics)
        how = (f"{n} reciprocal-lattice shells fitted to the DC bilayer landscape over z "
               f"{sh['window_A'][0]:.3f}-{sh['window_A'][1]:.3f} A (harmonics = {harmonics}); "
               f"worst check {100 * worst[n]:.2f} %")
        source = "shell_fit"
        shells = {
            "z_form": "U_k(z) A0 = c4 s^4 + c10 s^10 + c16 s^16, s = z0 / z, value at z0 exact, least squares over "
                      "the window; U0 = eps0 (-5/3 s^4 + 2/3 s^10) + curvature0 s^4 (1 - s^6)^2 + anharmonicity0 "
                      "s^4 (1 - s^6)^3 with z0, eps0 and the curvature at z0 those of the DC AB curve, "
                      "anharmonicity0 by least squares over the window",
            "window_A": sh["window_A"], "n_z": sh["n_z"], "z0_A": sh["z0_A"], "epsilon0_meV": sh["epsilon0_meV"],
            "curvature0_meV": sh["curvature0_meV"], "anharmonicity0_meV": sh["anharmonicity0_meV"],
            "U0_max_abs_error_over_window_meV": sh["U0_max_abs_meV"],
            "harmonics": n, "harmonics_requested": harmonics, "tolerance": CHECK_TOLERANCE,
            "worst_check_rel_error_by_harmonics": {str(k): v for k, v in worst.items()},
            "shells": [{**r, "c4_meV": float(c[0]), "c10_meV": float(c[1]), "c16_meV": float(c[2])}
                       for r, c in zip(sh["shell_residuals"], sh["coefficients_meV"])],
        }
    write_parameter_file(out_dir / "interface.toml", interface=params,
                         comment=f"gnrvdw fit interface: kc = {p.source}, variant = {variant}\n{how}")
    checks = compare_checks(ref_chk, model_chk, dc_chk)
    if lmp_chk is not None:
        for k, row in checks.items():
            row["lammps"] = lmp_chk[k]

    pw = PAPER
    comparison = {
        "ours_vs_paper": {
            "a0_eV_A4": [f0.a_eV_A4, pw["a0_eV_A4"]], "b0_eV_A10": [f0.b_eV_A10, pw["b0_eV_A10"]],
            "a1_eV_A4": [f1.a_eV_A4, pw["a1_eV_A4"]], "b1_eV_A10": [f1.b_eV_A10, pw["b1_eV_A10"]],
            "W0_3p34_meV": [w0_334, pw["W0_3p34_meV"]], "W1_3p34_meV": [w1_334, pw["W1_3p34_meV"]],
            "epsilon0_meV_appendix_route": [appendix["epsilon0_meV"], pw["epsilon0_meV"]],
            "epsilon1_meV_appendix_route": [appendix["epsilon1_meV"], pw["epsilon1_meV"]],
            "beta_appendix_route": [appendix["beta"], pw["beta"]],
            "epsilon0_meV_direct": [direct["epsilon0_meV"], pw["epsilon0_meV"]],
            "epsilon1_meV_direct": [direct["epsilon1_meV"], pw["epsilon1_meV"]],
            "beta_direct": [direct["beta"], pw["beta"]],
            "beta_minus_1_times_epsilon1_meV_direct": [direct["beta_minus_1_times_epsilon1_meV"],
                                                      (pw["beta"] - 1) * pw["epsilon1_meV"]],
            "Gamma0_J_per_m2_direct": [direct["Gamma0_J_per_m2"], pw["Gamma0_J_per_m2"]],
            "_format": "[ours, paper]",
        },
        "W0_3p34_relative_deviation": w0_334 / pw["W0_3p34_meV"] - 1.0,
        "W1_3p34_relative_deviation": w1_334 / pw["W1_3p34_meV"] - 1.0,
        "paper_self_consistency": paper_consistency(W.bond_A),
    }
    spread = sens["appendix_route_spread"]
    dspread = sens["direct_A9_spread"]
    report = {
        "variant": variant,
        "variant_settings": {"rcut_A": dc_variant.rcut_A, "smoothing_A": dc_variant.smoothing_A,
                             "taper": dc_variant.taper, "tail": dc_variant.name == "paper"},
        "kc_file": str(p.source),
        "kc_parameters": p.as_dict(),
        "bond_A": W.bond_A,
        "atom_monolayer_meV": {"z_angstrom": 3.34, "W0": w0_334, "W1": w1_334,
                               "lammps": (None if lmp_ref is None else {"W0": lmp_ref["W0_meV"],
                                                                          "W1": lmp_ref["W1_meV"]})},
        "bilayer_meV_per_atom": {"z_angstrom": 3.34, "lammps": None if lmp_ref is None else lmp_ref["bilayer"],
                                 "dc": dc_bilayer},
        "lammps_reference": lmp_ref if lmp_ref is not None else {"unavailable": lmp_note},
        "registry_higher_harmonics": higher_harmonics,
        "AB_equilibrium_spacing_dc_A": float(zeq),
        "AB_energy_at_equilibrium_dc_meV_per_atom": float(W.stacking_meV_per_atom("AB", zeq)),
        "data": {"z_A": z.tolist(), "W0_meV": w0.tolist(), "W1_meV": w1.tolist()},
        "fit_window_A": list(window_A), "weighting": weighting,
        "W0_fit_A6": {"a0_eV_A4": f0.a_eV_A4, "b0_eV_A10": f0.b_eV_A10, "rms_meV": f0.rms_meV,
                      "max_abs_meV": f0.max_abs_meV, "n_points": f0.n_points},
        "W1_fit_A7": {"a1_eV_A4": f1.a_eV_A4, "b1_eV_A10": f1.b_eV_A10, "rms_meV": f1.rms_meV,
                      "max_abs_meV": f1.max_abs_meV, "n_points": f1.n_points},
        "appendix_route": appendix,
        "W1_alternative_forms": alt_effect,
        "direct_A9_fit": direct,
        "direct_A9_fit_z0_fixed_at_kc_z0": direct_fixed,
        "interface_toml": {"source": source, "z_window_A": list(window_A) if shells is None else shells["window_A"],
                           **params.to_mapping()},
        "checks": checks,
        "checks_reference": ref_src,
        "checks_definitions": {**CHECK_DEFINITIONS, "rel_error": "model / reference - 1", "model": "the written "
                               "interface.toml's U (continuum.potential), E per atom = A0 U", "dc": "the DC lattice sum"
                               " of this variant", "lammps": "pair kolmogorov/crespi/full at the lammps settings"},
        "checks_worst_rel_error": max(abs(r["rel_error"]) for r in checks.values()),
        "checks_lammps_seconds": lmp_chk_s,
        "shell_fit": shells,
        "what_sliding_and_peeling_depend_on": {
            "beta_minus_1_times_epsilon1_meV": {
                "direct_A9": direct["beta_minus_1_times_epsilon1_meV"],
                "spread_direct_A9_over_windows_and_weightings": dspread.get("beta_minus_1_times_epsilon1_meV"),
                "spread_appendix_route_over_windows_and_weightings": spread.get("beta_minus_1_times_epsilon1_meV")},
            "Gamma0_J_per_m2": {
                "direct_A9": direct["Gamma0_J_per_m2"],
                "spread_direct_A9_over_windows_and_weightings": dspread.get("Gamma0_J_per_m2"),
                "spread_appendix_route_over_windows_and_weightings": spread.get("Gamma0_J_per_m2")},
        },
        "sensitivity": sens,
        "comparison": comparison,
    }
    report["plots"] = _plots(out_dir, z, w0, w1, f0, f1, alts, W, direct["z0_A"], direct)
    report["seconds"] = time.perf_counter() - t_start
    report = _clean(report)
    _atomic_write_text(out_dir / "fit.json", json.dumps(report, indent=1) + "\n")
    report["summary"] = (
        f"{Path(str(p.source)).name} ({variant}): W0(3.34) = {w0_334:.2f} meV (paper -38.8), "
        f"W1(3.34) = {w1_334:.3f} meV (paper -3.3); direct A9 fit: eps0 = {direct['epsilon0_meV']:.2f} meV, "
        f"eps1 = {direct['epsilon1_meV']:.4f} meV, beta = {direct['beta']:.2f}, z0 = {direct['z0_A']:.3f} A, "
        f"(beta-1) eps1 = {direct['beta_minus_1_times_epsilon1_meV']:.3f} meV, "
        f"Gamma0 = {direct['Gamma0_J_per_m2']:.4f} J/m^2; interface.toml: {how} (checks against "
        f"{ref_src})")
    say(report["summary"])
    return report
