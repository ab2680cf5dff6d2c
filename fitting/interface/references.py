"""The numbers fit.json sets beside ours: the paper's Appendix (and its self-consistency), and LAMMPS's own.

Angstrom and meV inside, as the Appendix.
"""

from __future__ import annotations

import math
import time

import numpy as np

from gnrvdw.atomistic.references import KCSetup, atom_monolayer_energies_eV, bilayer_energies_eV_per_atom
from gnrvdw.units import ANGSTROM_PER_NM, EV_IN_MEV, NM_PER_ANGSTROM

from ..dc import BOND_A, AtomMonolayer, DCVariant, areal_density_per_A2
from ..kc import PAPER_KC
from .appendix import PowerFit, derived_quantities

#: The paper's Appendix numbers (eV A^n for a, b; meV for energies).
PAPER = {"a0_eV_A4": -8.316, "b0_eV_A10": 5402.0, "a1_eV_A4": 0.01651, "b1_eV_A10": -658.1,
         "W0_3p34_meV": -38.8, "W1_3p34_meV": -3.3, "epsilon0_meV": 41.1, "epsilon1_meV": 0.133,
         "beta": 28.7, "z0_A": 3.34, "gamma_meV": 41.1, "rho_s_per_A2": 0.382, "Gamma0_J_per_m2": 0.25,
         "Fx_max_N_per_m": 5.6}

#: The spacing at which the paper quotes W0, W1 and the bilayer energies (its z0), and fit.json does too.
Z_REF_A = PAPER["z0_A"]


def paper_consistency(bond_A: float = BOND_A) -> dict:
    """The paper's Appendix numbers checked against each other (A3, A6, A7, A11, A13, A14)."""
    P = PAPER
    z0 = P["z0_A"]
    w0 = EV_IN_MEV * (P["a0_eV_A4"] / z0**4 + P["b0_eV_A10"] / z0**10)
    w1 = EV_IN_MEV * (P["a1_eV_A4"] / z0**4 + P["b1_eV_A10"] / z0**10)
    eps1 = EV_IN_MEV * P["a1_eV_A4"] / z0**4
    beta = -P["b1_eV_A10"] / (P["a1_eV_A4"] * z0**6)
    c4 = P["a0_eV_A4"] + 1.5 * P["a1_eV_A4"]
    c10 = P["b0_eV_A10"] + 1.5 * P["b1_eV_A10"]
    rho = areal_density_per_A2(bond_A)
    eps0_z4 = -0.6 * EV_IN_MEV * c4 / z0**4         # A13 from the z^-4 terms
    eps0_z10 = 1.5 * EV_IN_MEV * c10 / z0**10       # and from the z^-10 terms
    eps0_a11 = -(w0 + 1.5 * w1)
    z_min = (2.5 * c10 / -c4) ** (1.0 / 6.0)
    gamma = 0.3 * math.pi * PAPER_KC.A_meV * P["rho_s_per_A2"] * z0**2   # A3, A the KC attraction
    out = {
        "A6_at_z0_from_a0_b0_meV": w0, "stated_W0_3p34_meV": P["W0_3p34_meV"],
        "A7_at_z0_from_a1_b1_meV": w1, "stated_W1_3p34_meV": P["W1_3p34_meV"],
        "A14_epsilon1_from_a1_meV": eps1, "stated_epsilon1_meV": P["epsilon1_meV"],
        "A14_beta_from_a1_b1": beta, "stated_beta": P["beta"],
        "A11_epsilon0_from_fits_meV": eps0_a11,
        "A11_epsilon0_from_stated_W0_W1_meV": -(P["W0_3p34_meV"] + 1.5 * P["W1_3p34_meV"]),
        "A13_epsilon0_from_z4_coefficients_meV": eps0_z4,
        "A13_epsilon0_from_z10_coefficients_meV": eps0_z10,
        "AB_minimum_of_paper_fits_A": z_min,
        "gamma_3_10_pi_A_rho_s_z0sq_meV": gamma, "stated_epsilon0_meV": P["epsilon0_meV"],
        "rho_s_lattice_per_A2": rho,
        "Gamma0_from_stated_epsilon0_J_per_m2":
            derived_quantities(P["epsilon0_meV"], eps1, beta, z0)["Gamma0_J_per_m2"],
    }
    out["findings"] = [
        f"A6 with a0, b0 gives W0(3.34) = {w0:.2f} meV, not the stated -38.8 meV ({100 * (w0 / -38.8 - 1):+.1f} %).",
        f"A7 with a1, b1 gives W1(3.34) = {w1:.3f} meV, not the stated -3.3 meV ({100 * (w1 / -3.3 - 1):+.1f} %); "
        "(beta-1) eps1 = 0.133 x 27.7 = 3.68 meV follows a1, b1, not the stated W1.",
        f"eps1 = a1/z0^4 = {eps1:.4f} meV and beta = -b1/(a1 z0^6) = {beta:.2f} are consistent with a1, b1 (A14).",
        f"eps0 = 41.1 meV equals -(W0 + 1.5 W1) at z0 from the fitted a0..b1 ({eps0_a11:.2f} meV, A11) and also "
        f"gamma = 3/10 pi A rho_s z0^2 = {gamma:.2f} meV (A3): the two coincide; from the stated W0, W1 A11 gives "
        f"{-(P['W0_3p34_meV'] + 1.5 * P['W1_3p34_meV']):.2f} meV instead.",
        f"A13 cannot hold exactly with these a0..b1: the z^-4 terms give eps0 = {eps0_z4:.2f} meV, "
        f"the z^-10 terms {eps0_z10:.2f} meV; the fitted AB energy has its minimum at "
        f"{z_min:.3f} A, not at z0 = 3.34 A.",
    ]
    return out


def lammps_references(kc_path: str, W: AtomMonolayer, z_ref_A: float, lammps_variant: DCVariant):
    """LAMMPS KC-full (the lammps variant's cutoff and taper) beside the DC at z_ref: (dict, ""), or (None, why)
    without LAMMPS."""
    v = lammps_variant
    setup = KCSetup(kc_file=kc_path, rcut_nm=NM_PER_ANGSTROM * v.rcut_A, taper=int(v.taper),
                    bond_nm=NM_PER_ANGSTROM * W.bond_A)
    zs = np.round(np.arange(3.0, 5.0 + 1e-9, 0.25), 10)
    try:
        t = time.perf_counter()
        e = atom_monolayer_energies_eV(np.array([0.0, W.bond_A / math.sqrt(3.0)]) / ANGSTROM_PER_NM, 0.0,
                                       z_ref_A / ANGSTROM_PER_NM, setup)
        b = bilayer_energies_eV_per_atom(["AA", "AB", "SP"], zs / ANGSTROM_PER_NM, setup) * EV_IN_MEV
        b_ref = bilayer_energies_eV_per_atom(["AA", "AB", "SP"], [z_ref_A / ANGSTROM_PER_NM], setup)[:, 0] * EV_IN_MEV
        elapsed = time.perf_counter() - t
    except ImportError as exc:
        return None, f"LAMMPS unavailable: {exc}"
    w0 = EV_IN_MEV * e[1]
    w1 = EV_IN_MEV * (e[0] - e[1]) / 6.0
    dc_z = np.array([W.stacking_meV_per_atom(s, zs) for s in ("AA", "AB", "SP")])
    rcut_A = ANGSTROM_PER_NM * setup.rcut_nm
    ref = {"settings": {"pair_style": f"hybrid/overlay zero 4.0 kolmogorov/crespi/full {rcut_A:g} {setup.taper}",
                        "kc_file": kc_path},
           "W0_meV": w0, "W1_meV": w1,
           "bilayer": {k: float(v) for k, v in zip(("AA", "AB", "SP"), b_ref)},
           "bilayer_z_A": zs.tolist(), "bilayer_vs_z_meV_per_atom": {k: b[i].tolist() for i, k in
                                                                    enumerate(("AA", "AB", "SP"))},
           "max_abs_lammps_minus_dc_meV_per_atom_3_to_5A": float(np.abs(b - dc_z).max()),
           "seconds": elapsed}
    return ref, ""


def paper_comparison(f0: PowerFit, f1: PowerFit, w0_ref_meV: float, w1_ref_meV: float, appendix: dict, direct: dict,
                     bond_A: float) -> dict:
    """Ours beside the paper's: the A6/A7 coefficients, W0, W1 at Z_REF_A, both routes' parameters; and the paper's
    own consistency."""
    pw = PAPER
    return {
        "ours_vs_paper": {
            "a0_eV_A4": [f0.a_eV_A4, pw["a0_eV_A4"]], "b0_eV_A10": [f0.b_eV_A10, pw["b0_eV_A10"]],
            "a1_eV_A4": [f1.a_eV_A4, pw["a1_eV_A4"]], "b1_eV_A10": [f1.b_eV_A10, pw["b1_eV_A10"]],
            "W0_3p34_meV": [w0_ref_meV, pw["W0_3p34_meV"]], "W1_3p34_meV": [w1_ref_meV, pw["W1_3p34_meV"]],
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
        "W0_3p34_relative_deviation": w0_ref_meV / pw["W0_3p34_meV"] - 1.0,
        "W1_3p34_relative_deviation": w1_ref_meV / pw["W1_3p34_meV"] - 1.0,
        "paper_self_consistency": paper_consistency(bond_A),
    }
