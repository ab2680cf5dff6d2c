"""The stages of :func:`gnrvdw.fitting.interface.driver.fit_interface`, in the order it runs them.

Each stage returns its part of fit.json (meV and Angstrom, as the Appendix): the Appendix route at the KC z0,
the DC landscape's registry harmonics, the checks of the reference, and the parameters that go into
interface.toml (the direct A9 fit, or the n-shell fit).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from gnrvdw.continuum import InterfaceParams
from gnrvdw.units import NM_PER_ANGSTROM

from ..dc import AtomMonolayer, DCVariant
from .appendix import (Z_GRID_A, ExpFit, PowerFit, appendix_parameters, derived_quantities, fit_exponential,
                       fit_power)
from .checks import compare_checks, dc_checks, lammps_checks, model_checks
from .references import Z_REF_A
from .shells import CHECK_TOLERANCE, MAX_AUTO_HARMONICS, SHELL_HALF_WINDOW_A, choose_harmonics, fit_shells

#: the derived quantities whose change an alternative W1 form reports
_ALTERNATIVE_CHANGES = ("Gamma0_J_per_m2", "tau_xm_GPa", "Fx_max_N_per_m", "beta_minus_1_times_epsilon1_meV")


@dataclass(frozen=True)
class AppendixRoute:
    """W0(z), W1(z) of the DC on Z_GRID_A, their A6/A7 fits and A11-A14 at the KC z0, and the exponential W1s."""

    z: np.ndarray
    w0: np.ndarray
    w1: np.ndarray
    w0_ref_meV: float            # W0, W1 at Z_REF_A
    w1_ref_meV: float
    f0: PowerFit
    f1: PowerFit
    appendix: dict
    alts: dict[str, ExpFit]
    alt_effect: dict


def _alternative_effect(fa: ExpFit, f0: PowerFit, appendix: dict, z0_A: float, bond_A: float) -> dict:
    """What an exponential W1 form changes in eps0, eps1, beta and the derived quantities (beside A7)."""
    w1a = float(fa(z0_A))
    eps0a = -(float(f0(z0_A)) + 1.5 * w1a)
    # (beta-1) eps1 = -W1(z0) (A12, A14); an equivalent (eps1, beta) that matches W1 and dW1/dz at z0:
    # eps1 (1 - beta) = W1, eps1 (10 beta - 4) / z0 = W1'  ->  beta = (k z0 - 4)/(k z0 - 10), k = -W1'/W1
    kz = -float(fa.derivative(z0_A)) / w1a * z0_A
    beta_eq = (kz - 4.0) / (kz - 10.0) if abs(kz - 10.0) > 1e-9 else float("nan")
    eps1_eq = -w1a / (beta_eq - 1.0) if np.isfinite(beta_eq) and beta_eq != 1 else float("nan")
    d = derived_quantities(eps0a, eps1_eq, beta_eq, z0_A, bond_A)
    return {"B_meV": fa.B_meV, "kappa_per_A": fa.kappa_per_A, "n": fa.n, "rms_meV": fa.rms_meV,
            "max_abs_meV": fa.max_abs_meV, "W1_z0_meV": w1a, "epsilon0_meV": eps0a,
            "slope_matched_epsilon1_meV": eps1_eq, "slope_matched_beta": beta_eq, **d,
            "change_vs_A7": {k: d[k] - appendix[k] for k in _ALTERNATIVE_CHANGES}}


def appendix_route(W: AtomMonolayer, window_A, weighting: str, z0_A: float) -> AppendixRoute:
    """The Appendix route at the KC z0 (the paper's convention) and at the chosen window and weighting."""
    z = Z_GRID_A
    w0, w1 = W.two_point_W0_W1_meV(z)
    w0_ref, w1_ref = (float(v) for v in W.two_point_W0_W1_meV(Z_REF_A))
    f0 = fit_power(z, w0, window_A, weighting, z0_A)
    f1 = fit_power(z, w1, window_A, weighting, z0_A)
    appendix = appendix_parameters(f0, f1, z0_A, W.bond_A)
    alts = {form: fit_exponential(z, w1, form, window_A, weighting, z0_A) for form in ("exp", "exp_pow")}
    alt_effect = {form: _alternative_effect(fa, f0, appendix, z0_A, W.bond_A) for form, fa in alts.items()}
    return AppendixRoute(z, w0, w1, w0_ref, w1_ref, f0, f1, appendix, alts, alt_effect)


def dc_landscape(W: AtomMonolayer, w1_ref_meV: float):
    """(AB equilibrium spacing, DC bilayer energies at Z_REF_A, what the first harmonic of A5/A8 misses)."""
    zeq = minimize_scalar(lambda q: float(W.stacking_meV_per_atom("AB", q)), bounds=(3.0, 4.0),
                          method="bounded", options={"xatol": 1e-7}).x
    dc_bilayer = {s: float(W.stacking_meV_per_atom(s, Z_REF_A)) for s in ("AA", "AB", "SP")}
    # Eqs A5/A8 keep only the first star of reciprocal vectors; KC's higher harmonics show up as
    # SP - AB != (AA - AB)/9 and as the miss of A5 at the bond midpoint
    bx = 0.5 * math.sqrt(3.0) * W.bond_A
    higher_harmonics = {"z_A": Z_REF_A, "AA_minus_AB_meV": dc_bilayer["AA"] - dc_bilayer["AB"],
                        "SP_minus_AB_meV": dc_bilayer["SP"] - dc_bilayer["AB"],
                        "SP_minus_AB_first_harmonic_meV": (dc_bilayer["AA"] - dc_bilayer["AB"]) / 9.0,
                        "A8_AA_minus_AB_from_W1_meV": -4.5 * w1_ref_meV,
                        "A8_SP_minus_AB_from_W1_meV": -0.5 * w1_ref_meV,
                        "atom_bond_midpoint_dc_meV": float(W(bx, 0.0, Z_REF_A)),
                        "atom_bond_midpoint_A5_meV": float(W.two_point_W0_W1_meV(Z_REF_A)[0]) - 2.0 * w1_ref_meV}
    return zeq, dc_bilayer, higher_harmonics


@dataclass(frozen=True)
class ReferenceChecks:
    """The checks of the DC and (with LAMMPS) of pair kolmogorov/crespi/full, and which one is the reference."""

    dc: dict
    lammps: dict | None
    lammps_seconds: float
    reference: dict
    source: str


def reference_checks(W: AtomMonolayer, variant: str, lmp_variant: DCVariant, kc_path: str,
                     with_lammps: bool) -> ReferenceChecks:
    """LAMMPS is the reference of the lammps variant; the DC lattice sum that of the paper variant (and of the
    lammps variant without LAMMPS)."""
    dc_chk = dc_checks(W)
    lmp_chk, lmp_chk_s = (lammps_checks(kc_path, lmp_variant.rcut_A, lmp_variant.taper, W.bond_A) if with_lammps
                          else (None, 0.0))
    if variant == "lammps" and lmp_chk is not None:
        ref_chk, ref_src = lmp_chk, (f"LAMMPS kolmogorov/crespi/full {lmp_variant.rcut_A:g} A, taper "
                                     f"{int(lmp_variant.taper)} (rigid periodic bilayer, atomistic.references)")
    else:
        ref_chk, ref_src = dc_chk, f"DC lattice sum, {variant} variant (fitting.dc)"
    return ReferenceChecks(dc_chk, lmp_chk, lmp_chk_s, ref_chk, ref_src)


def checks_table(ref: ReferenceChecks, model: dict) -> dict:
    """fit.json's ``checks``: the written potential beside the reference, the DC and (with LAMMPS) LAMMPS."""
    checks = compare_checks(ref.reference, model, ref.dc)
    if ref.lammps is not None:
        for k, row in checks.items():
            row["lammps"] = ref.lammps[k]
    return checks


@dataclass(frozen=True)
class ChosenParameters:
    """What goes into interface.toml, its checks, how it was made (one line), and the shell fit's record."""

    params: InterfaceParams
    model_checks: dict
    how: str
    source: str
    shells: dict | None


def _shell_record(sh: dict, n: int, harmonics, worst: dict) -> dict:
    """fit.json's ``shell_fit``: the z-forms, the chosen n and each shell's coefficients and residuals."""
    return {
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


def interface_parameters(W: AtomMonolayer, direct: dict, window_A, harmonics, reference: dict,
                         say: Callable[[str], None]) -> ChosenParameters:
    """harmonics None: the direct A9 fit; n or "auto": the n-shell fit (the fewest shells within CHECK_TOLERANCE
    of ``reference`` for "auto")."""
    if harmonics is None:
        params = InterfaceParams(epsilon0_meV=direct["epsilon0_meV"], epsilon1_meV=direct["epsilon1_meV"],
                                 beta=direct["beta"], z0_nm=NM_PER_ANGSTROM * direct["z0_A"],
                                 bond_nm=NM_PER_ANGSTROM * W.bond_A)
        how = (f"direct fit of Eq A9 to the DC bilayer energies, z window {list(window_A)} A, "
               f"z0 free; rms {direct['rms_meV_per_atom']:.3g} meV/atom")
        return ChosenParameters(params, model_checks(params), how, "direct_A9_fit", None)
    say(f"shells of the DC landscape over z0 +- {SHELL_HALF_WINDOW_A} A, harmonics = {harmonics}")
    sh = fit_shells(W, MAX_AUTO_HARMONICS if harmonics == "auto" else harmonics)
    n, params, model_chk, worst = choose_harmonics(sh, reference, harmonics)
    how = (f"{n} reciprocal-lattice shells fitted to the DC bilayer landscape over z "
           f"{sh['window_A'][0]:.3f}-{sh['window_A'][1]:.3f} A (harmonics = {harmonics}); "
           f"worst check {100 * worst[n]:.2f} %")
    return ChosenParameters(params, model_chk, how, "shell_fit", _shell_record(sh, n, harmonics, worst))
