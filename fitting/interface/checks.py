"""The checks of an interface potential: what a rigid flat flake on it feels, and their table against a reference.

Each landscape (the continuum potential, the DC lattice sum, LAMMPS's kolmogorov/crespi/full) is probed for
the same quantities (:data:`CHECK_DEFINITIONS`), in meV and Angstrom inside and in eV and nm in the keys.
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.optimize import minimize_scalar

from gnrvdw.atomistic.references import KCSetup, RigidBilayer
from gnrvdw.continuum import InterfaceParams
from gnrvdw.continuum import potential as cpot
from gnrvdw.units import (ANGSTROM_PER_NM, EV_IN_MEV, EV_PER_NM_IN_MEV_PER_ANGSTROM, MEV_PER_ANGSTROM2_IN_EV_PER_NM2,
                          MEV_PER_ANGSTROM_IN_EV_PER_NM, NM_PER_ANGSTROM)

from ..dc import BOND_A, AtomMonolayer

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
        "shear_stiffness_x_eV_per_nm2_per_atom": MEV_PER_ANGSTROM2_IN_EV_PER_NM2 * kx,
        "shear_stiffness_y_eV_per_nm2_per_atom": MEV_PER_ANGSTROM2_IN_EV_PER_NM2 * ky,
        "adhesion_meV_per_atom": -e0,
        "z0_nm": NM_PER_ANGSTROM * z0,
        "normal_curvature_eV_per_nm2_per_atom": MEV_PER_ANGSTROM2_IN_EV_PER_NM2 * kzz,
        "max_force_zigzag_line_eV_per_nm_per_atom":
            MEV_PER_ANGSTROM_IN_EV_PER_NM * path_max((1.0, 0.0), math.sqrt(3.0) * a),
        "max_force_SP_path_eV_per_nm_per_atom": MEV_PER_ANGSTROM_IN_EV_PER_NM * path_max((0.0, -1.0), a),
        "max_force_over_AA_eV_per_nm_per_atom": MEV_PER_ANGSTROM_IN_EV_PER_NM * path_max((0.0, 1.0), a),
    }


def model_checks(ip: InterfaceParams) -> dict:
    """The checks of the continuum potential itself (E per atom = A0 U)."""
    A0 = ip.cell_area_nm2

    def ev(ux, uy, z):
        return cpot.evaluate(np.array([NM_PER_ANGSTROM * ux, NM_PER_ANGSTROM * uy, NM_PER_ANGSTROM * z - ip.z0_nm]),
                             ip, order=1)

    z0 = ANGSTROM_PER_NM * ip.z0_nm
    return landscape_checks(lambda x, y, z: EV_IN_MEV * A0 * float(ev(x, y, z)[0]),
                            lambda x, y, z: EV_PER_NM_IN_MEV_PER_ANGSTROM * A0 * ev(x, y, z)[1][:2],
                            ANGSTROM_PER_NM * ip.bond_nm,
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
    t = time.perf_counter()
    a = NM_PER_ANGSTROM * bond_A
    setup = KCSetup(kc_file=kc_path, rcut_nm=NM_PER_ANGSTROM * rcut_A, taper=int(taper), bond_nm=a)
    with RigidBilayer(setup) as rb:
        def at(ux, uy, z):   # Angstrom, u from AB -> the bilayer's shift from AA and spacing, nm
            return (NM_PER_ANGSTROM * ux, NM_PER_ANGSTROM * uy - a), NM_PER_ANGSTROM * z

        def e(ux, uy, z):
            return EV_IN_MEV * rb.energy_force(*at(ux, uy, z))[0]

        def g(ux, uy, z):
            return -EV_PER_NM_IN_MEV_PER_ANGSTROM * rb.energy_force(*at(ux, uy, z))[1][:2]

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
