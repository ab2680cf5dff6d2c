"""The LAMMPS-only landscape route: the n-shell interface fitted to rigid-bilayer energies LAMMPS itself computes.

For any pair style LAMMPS can evaluate between two rigid flat sheets (:class:`gnrvdw.atomistic.bilayer_grid.PairSetup`:
``kolmogorov/crespi/full`` with CC.KC-full, ``ilp/graphene/hbn`` with BNCH.ILP, ...), with no lattice sum of our own:

1. the AB spacing z0 of least energy (``run 0`` on the periodic bilayer, a bounded 1-D minimisation);
2. the energy on a registry x spacing grid: an N x N grid over the primitive cell of shifts (which resolves the
   shells with |m|, |n| < N/2 in the reciprocal basis) times ``n_z`` spacings over z0 +- ``half_window_A``
   (the window the scenes sample, as :func:`~gnrvdw.fitting.interface.shells.fit_shells`);
3. at each spacing, the shell amplitudes U_k(z) by least squares of E(u) - E_AB over the registry grid (exact for
   the shells the grid resolves), then the z-forms of the KC route (:func:`~gnrvdw.fitting.interface.shells.
   shells_from_samples`: z0, the AB depth and curvature and every shell at z0 held exact), and n given or 'auto'
   (the fewest shells whose checks are all within 2 %, :func:`~gnrvdw.fitting.interface.shells.choose_harmonics`);
4. the checks of :mod:`~gnrvdw.fitting.interface.checks` for a rigid flat flake, the reference being the same
   LAMMPS bilayer (its forces for the gradients), written as the same ``checks`` table (reference, model,
   rel_error) into fit.json beside interface.toml.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from scipy.optimize import minimize_scalar

from gnrvdw.atomistic.bilayer_grid import GridBilayer, PairSetup
from gnrvdw.continuum import write_parameter_file
from gnrvdw.continuum.potential import shell_norms
from gnrvdw.files import atomic_write_json, json_safe
from gnrvdw.units import ANGSTROM_PER_NM, EV_IN_MEV, EV_PER_NM_IN_MEV_PER_ANGSTROM, NM_PER_ANGSTROM

from .errors import FitError
from .interface.checks import CHECK_DEFINITIONS, compare_checks, landscape_checks
from .interface.shells import CHECK_TOLERANCE, MAX_AUTO_HARMONICS, choose_harmonics, shells_from_samples
from .shellfit import registry_functions, registry_grid_A

LANDSCAPE_HALF_WINDOW_A = 0.3

#: pair styles as strings: the interlayer potentials of the bundled fits and the ILP of graphene
PAIR_PRESETS = {
    "kc-full": PairSetup("hybrid/overlay zero 4.0 kolmogorov/crespi/full 16.0 0",
                         ("* * zero", "* * kolmogorov/crespi/full {file:CC.KC-full} C"), label="CC.KC-full, 16 A, taper 0"),
    "ilp-graphene": PairSetup("hybrid/overlay zero 4.0 ilp/graphene/hbn 16.0 1",
                              ("* * zero", "* * ilp/graphene/hbn {file:BNCH.ILP} C"), label="BNCH.ILP C-C, 16 A, taper 1"),
}


class _Landscape:
    """E(ux, uy, z) (meV per atom, u from AB, Angstrom) and its in-plane gradient from one GridBilayer."""

    def __init__(self, rb: GridBilayer, bond_A: float):
        self.rb, self.a = rb, bond_A

    def _at(self, ux, uy, z):
        return (NM_PER_ANGSTROM * ux, NM_PER_ANGSTROM * (uy - self.a)), NM_PER_ANGSTROM * z

    def energy(self, ux, uy, z) -> float:
        return EV_IN_MEV * self.rb.energy_force(*self._at(ux, uy, z))[0]

    def gradient(self, ux, uy, z) -> np.ndarray:
        return -EV_PER_NM_IN_MEV_PER_ANGSTROM * self.rb.energy_force(*self._at(ux, uy, z))[1][:2]


def symmetry_classes(n_registry: int) -> tuple[np.ndarray, np.ndarray]:
    """(class of each grid point, one grid point per class) of :func:`registry_grid_A` under the 12 operations of
    the lattice's point group about AA (rotations by 60 deg and the mirror swapping a1 and a2), under which a rigid
    bilayer's energy is unchanged: LAMMPS runs one shift per class.  Needs n_registry divisible by 3 (AA on the grid)."""
    n = n_registry
    if n % 3:
        raise FitError(f"n_registry = {n}: must be divisible by 3 (AA stacking, u = (0, a), on the grid)")
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    p, q = i.ravel() + n // 3, j.ravel() - 2 * n // 3       # fractional shift from AA: u_AA = (-1/3, 2/3)
    orbit = []
    for _ in range(6):
        p, q = -q, p + q                                      # rotation by 60 deg: a1 -> a2, a2 -> a2 - a1
        for pp, qq in ((p, q), (q, p)):
            orbit.append(((pp - n // 3) % n) * n + (qq + 2 * n // 3) % n)
    canon = np.min(orbit, axis=0)
    first, key = np.unique(canon, return_inverse=True)
    return key, first


def lammps_landscape(rb: GridBilayer, n_registry: int = 36, n_z: int = 13,
                     half_window_A: float = LANDSCAPE_HALF_WINDOW_A) -> dict:
    """The LAMMPS bilayer sampled for the z-form fit: {z_A (z0 in the middle), u_A (N^2, 2), energy_meV (N^2, nz),
    e_ab_meV (nz,), kzz_meV_per_A2 (the AB curvature at z0)}, meV per atom of one layer, u from AB."""
    if isinstance(n_z, bool) or not isinstance(n_z, int) or n_z < 3 or n_z % 2 == 0:
        raise FitError(f"n_z = {n_z!r}: must be an odd integer >= 3 (z0 in the middle)")
    if not (isinstance(half_window_A, (int, float)) and 0.0 < half_window_A < 1.5):
        raise FitError(f"half_window_A = {half_window_A!r}: must be in (0, 1.5) Angstrom")
    a = ANGSTROM_PER_NM * rb.setup.bond_nm
    L = _Landscape(rb, a)
    z0 = float(minimize_scalar(lambda z: L.energy(0.0, 0.0, z), bounds=(3.0, 4.0), method="bounded",
                               options={"xatol": 1e-8}).x)
    z = z0 + np.linspace(-half_window_A, half_window_A, n_z)
    z[n_z // 2] = z0
    u = registry_grid_A(n_registry, a)
    key, first = symmetry_classes(n_registry)
    e = np.array([[L.energy(*u[i], zz) for zz in z] for i in first])[key]
    h = 0.002
    kzz = (L.energy(0.0, 0.0, z0 - h) + L.energy(0.0, 0.0, z0 + h) - 2.0 * e[0, n_z // 2]) / h**2
    return {"z_A": z, "u_A": u, "energy_meV": e, "e_ab_meV": e[0].copy(), "kzz_meV_per_A2": kzz, "bond_A": a}


def grid_shells(sample: dict, n_shells: int) -> tuple[np.ndarray, np.ndarray, float]:
    """(U (nz, n) shell amplitudes, |G|^2/G1^2 (n,), largest misfit of the projection (meV)) of a sampled grid."""
    u, a = sample["u_A"], sample["bond_A"]
    # a constant column beside f_k: f_k = (cosines) - (their value at AB), and the cosines of distinct stars are
    # orthogonal on the grid, so the constant takes every shell's offset and each U_k is its Fourier coefficient
    # whatever the number of shells (a truncation leaks nothing into the shells kept)
    F = np.column_stack([np.ones(len(u)), registry_functions(u[:, 0], u[:, 1], n_shells, a)])
    if np.linalg.matrix_rank(F) < n_shells + 1:
        raise FitError(f"harmonics = {n_shells}: a registry grid of {len(u)} shifts resolves fewer shells; "
                       f"raise n_registry")
    e = sample["energy_meV"]
    c, *_ = np.linalg.lstsq(F, e, rcond=None)
    levels = np.round(shell_norms(n_shells, NM_PER_ANGSTROM * a) ** 2, 6)
    return c[1:].T, levels, float(np.abs(F @ c - e).max())


def fit_lammps_landscape(setup: PairSetup | str = "kc-full", harmonics="auto", out_dir: Path | str | None = None,
                         n_registry: int = 36, n_z: int = 13, half_window_A: float = LANDSCAPE_HALF_WINDOW_A,
                         tolerance: float = CHECK_TOLERANCE) -> dict:
    """The n-shell interface fitted to LAMMPS's own rigid-bilayer energies; checks against the same LAMMPS bilayer.

    setup : a PairSetup, or a key of PAIR_PRESETS; harmonics : an integer 1..13 or 'auto'.
    Returns the report (fit.json content, plus 'params': the InterfaceParams); with out_dir,
    writes interface.toml and fit.json there."""
    t0 = time.perf_counter()
    if isinstance(setup, str):
        if setup not in PAIR_PRESETS:
            raise FitError(f"pair setup {setup!r}: allowed presets: {', '.join(PAIR_PRESETS)} (or a PairSetup)")
        setup = PAIR_PRESETS[setup]
    if not (harmonics == "auto" or (isinstance(harmonics, int) and not isinstance(harmonics, bool)
                                    and 1 <= harmonics <= MAX_AUTO_HARMONICS)):
        raise FitError(f"harmonics = {harmonics!r}: allowed: 'auto' or an integer from 1 to {MAX_AUTO_HARMONICS}")
    with GridBilayer(setup) as rb:
        sample = lammps_landscape(rb, n_registry, n_z, half_window_A)
        L = _Landscape(rb, sample["bond_A"])
        reference = landscape_checks(L.energy, L.gradient, sample["bond_A"])
    n_max = MAX_AUTO_HARMONICS if harmonics == "auto" else harmonics
    U, levels, misfit = grid_shells(sample, n_max)
    sh = shells_from_samples(sample["z_A"], sample["e_ab_meV"], U, levels, sample["kzz_meV_per_A2"], sample["bond_A"])
    try:
        n, params, mc, worst = choose_harmonics(sh, reference, harmonics, tolerance)
    except FitError as exc:  # e.g. ILP: a first shell with no attractive s^4 part (eps1 < 0) has no InterfaceParams
        raise FitError(f"{setup.label or setup.pair_style}: {exc} (U_1 at z0 = "
                       f"{sh['shell_residuals'][0]['U_z0_meV']:.4g} meV)") from None
    checks = compare_checks(reference, mc)
    z = sample["z_A"]
    report = {"route": "lammps landscape (rigid periodic bilayer, run 0)", "pair_style": setup.pair_style,
              "pair_coeff": list(setup.pair_coeff), "label": setup.label, "bond_nm": setup.bond_nm,
              "cells": list(setup.cells), "grid": {"n_registry": n_registry, "n_z": n_z,
                                                   "z_A": [float(z.min()), float(z.max())]},
              "harmonics": n, "worst_check_per_harmonics": worst, "projection_misfit_meV_per_atom": misfit,
              "shell_fit": {k: v for k, v in sh.items() if k != "coefficients_meV"},
              "interface": params.to_mapping(), "checks": checks, "checks_definitions": CHECK_DEFINITIONS,
              "seconds": time.perf_counter() - t0}
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        write_parameter_file(out / "interface.toml", interface=params,
                             comment=f"gnrvdw landscape fit: {setup.label or setup.pair_style}\n"
                                     f"{n} shells fitted to LAMMPS rigid-bilayer energies over z {z.min():.3f}-"
                                     f"{z.max():.3f} A")
        atomic_write_json(out / "fit.json", json_safe(report))
    return {**report, "params": params}


def worst_check(report: dict) -> tuple[str, float]:
    """(name, |rel_error|) of the worst row of a report's checks table."""
    k = max(report["checks"], key=lambda c: abs(report["checks"][c]["rel_error"]))
    return k, abs(report["checks"][k]["rel_error"])


__all__ = ["PAIR_PRESETS", "fit_lammps_landscape", "grid_shells", "lammps_landscape", "registry_grid_A", "worst_check"]
