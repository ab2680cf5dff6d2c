"""fit.json of an interface fit: its content from the stages' results, made JSON-safe, and the one-line summary."""

from __future__ import annotations

import json
from pathlib import Path


from gnrvdw.files import atomic_write_text

from ..dc import AtomMonolayer, DCVariant
from ..kc import KCParams
from .checks import CHECK_DEFINITIONS
from .references import Z_REF_A, paper_comparison
from .stages import AppendixRoute, ChosenParameters, ReferenceChecks


def write_fit_json(path: Path, report: dict) -> None:
    """fit.json, one space of indent, written atomically."""
    atomic_write_text(path, json.dumps(report, indent=1) + "\n")


def _lammps_beside(lmp_ref: dict | None) -> dict:
    """The LAMMPS numbers set beside the DC's at Z_REF_A (None where LAMMPS did not run)."""
    return {"atom_monolayer": None if lmp_ref is None else {"W0": lmp_ref["W0_meV"], "W1": lmp_ref["W1_meV"]},
            "bilayer": None if lmp_ref is None else lmp_ref["bilayer"]}


def fit_report(*, variant: str, dc_variant: DCVariant, p: KCParams, W: AtomMonolayer, route: AppendixRoute,
               direct: dict, direct_fixed: dict, sens: dict, landscape: tuple, lmp_ref: dict | None, lmp_note: str,
               ref: ReferenceChecks, chosen: ChosenParameters, checks: dict, window_A, weighting: str) -> dict:
    """fit.json's content (before the plots, the time and :func:`json_safe`), in its key order."""
    r = route
    zeq, dc_bilayer, higher_harmonics = landscape
    spread = sens["appendix_route_spread"]
    dspread = sens["direct_A9_spread"]
    beside = _lammps_beside(lmp_ref)
    return {
        "variant": variant,
        "variant_settings": {"rcut_A": dc_variant.rcut_A, "smoothing_A": dc_variant.smoothing_A,
                             "taper": dc_variant.taper, "tail": dc_variant.name == "paper"},
        "kc_file": str(p.source),
        "kc_parameters": p.as_dict(),
        "bond_A": W.bond_A,
        "atom_monolayer_meV": {"z_angstrom": Z_REF_A, "W0": r.w0_ref_meV, "W1": r.w1_ref_meV,
                               "lammps": beside["atom_monolayer"]},
        "bilayer_meV_per_atom": {"z_angstrom": Z_REF_A, "lammps": beside["bilayer"], "dc": dc_bilayer},
        "lammps_reference": lmp_ref if lmp_ref is not None else {"unavailable": lmp_note},
        "registry_higher_harmonics": higher_harmonics,
        "AB_equilibrium_spacing_dc_A": float(zeq),
        "AB_energy_at_equilibrium_dc_meV_per_atom": float(W.stacking_meV_per_atom("AB", zeq)),
        "data": {"z_A": r.z.tolist(), "W0_meV": r.w0.tolist(), "W1_meV": r.w1.tolist()},
        "fit_window_A": list(window_A), "weighting": weighting,
        "W0_fit_A6": {"a0_eV_A4": r.f0.a_eV_A4, "b0_eV_A10": r.f0.b_eV_A10, "rms_meV": r.f0.rms_meV,
                      "max_abs_meV": r.f0.max_abs_meV, "n_points": r.f0.n_points},
        "W1_fit_A7": {"a1_eV_A4": r.f1.a_eV_A4, "b1_eV_A10": r.f1.b_eV_A10, "rms_meV": r.f1.rms_meV,
                      "max_abs_meV": r.f1.max_abs_meV, "n_points": r.f1.n_points},
        "appendix_route": r.appendix,
        "W1_alternative_forms": r.alt_effect,
        "direct_A9_fit": direct,
        "direct_A9_fit_z0_fixed_at_kc_z0": direct_fixed,
        "interface_toml": {"source": chosen.source,
                           "z_window_A": list(window_A) if chosen.shells is None else chosen.shells["window_A"],
                           **chosen.params.to_mapping()},
        "checks": checks,
        "checks_reference": ref.source,
        "checks_definitions": {**CHECK_DEFINITIONS, "rel_error": "model / reference - 1", "model": "the written "
                               "interface.toml's U (continuum.potential), E per atom = A0 U", "dc": "the DC lattice sum"
                               " of this variant", "lammps": "pair kolmogorov/crespi/full at the lammps settings"},
        "checks_worst_rel_error": max(abs(row["rel_error"]) for row in checks.values()),
        "checks_lammps_seconds": ref.lammps_seconds,
        "shell_fit": chosen.shells,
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
        "comparison": paper_comparison(r.f0, r.f1, r.w0_ref_meV, r.w1_ref_meV, r.appendix, direct, W.bond_A),
    }


def summary(p: KCParams, variant: str, route: AppendixRoute, direct: dict, how: str, ref_source: str) -> str:
    """The one-line summary of a fit (``fit_interface``'s 'summary')."""
    return (
        f"{Path(str(p.source)).name} ({variant}): W0(3.34) = {route.w0_ref_meV:.2f} meV (paper -38.8), "
        f"W1(3.34) = {route.w1_ref_meV:.3f} meV (paper -3.3); direct A9 fit: eps0 = {direct['epsilon0_meV']:.2f} meV, "
        f"eps1 = {direct['epsilon1_meV']:.4f} meV, beta = {direct['beta']:.2f}, z0 = {direct['z0_A']:.3f} A, "
        f"(beta-1) eps1 = {direct['beta_minus_1_times_epsilon1_meV']:.3f} meV, "
        f"Gamma0 = {direct['Gamma0_J_per_m2']:.4f} J/m^2; interface.toml: {how} (checks against "
        f"{ref_source})")
