"""The equilibrium spacing of an infinite rigid AB bilayer under Kolmogorov-Crespi."""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy.optimize import minimize_scalar

from gnrvdw.constants import BOND_NM
from gnrvdw.units import ANGSTROM_PER_NM

from ..builder import honeycomb
from ..lammps_loader import potential_file
from ..session import LammpsSession, kc_pair_style


@lru_cache(maxsize=None)
def kc_equilibrium_spacing_nm(interlayer_file: str = "CC.KC-full", cutoff_nm: float = 1.6, taper: bool = True,
                              bond_nm: float = BOND_NM) -> float:
    """Spacing d minimising the energy of an infinite rigid AB bilayer under kolmogorov/crespi/full.

    Periodic 2-layer cell (in-plane ~4 nm square, whole lattice cells); Brent on d.
    """
    a = bond_nm * ANGSTROM_PER_NM
    cx, cy = math.sqrt(3.0) * a, 3.0 * a
    nx, ny = math.ceil(40.0 / cx), math.ceil(40.0 / cy)
    Lx, Ly = nx * cx, ny * cy
    bottom = honeycomb(0, Lx, 0, Ly, a, 0.0)
    top = honeycomb(0, Lx, 0, Ly, a, a)
    top[:, 1] = np.mod(top[:, 1], Ly)
    kc = potential_file(interlayer_file)
    nb, n = len(bottom), len(bottom) + len(top)
    x = np.zeros((n, 3))
    x[:nb, :2], x[nb:, :2], x[nb:, 2] = bottom, top, 3.4
    with LammpsSession() as ses:
        # the bottom layer is type 2, molecule 2; the top type 1, molecule 1 (KC/full acts between molecules)
        ses.create_atoms([[0.0, Lx], [0.0, Ly], [-10.0, 20.0]], x, [2] * nb + [1] * len(top), boundary="p p f",
                         atom_style="full", extra=["newton on"])
        ses.commands([f"group top id {nb + 1}:{n}", "set atom * mol 2", "set group top mol 1",
                      f"pair_style hybrid/overlay {kc_pair_style(cutoff_nm * ANGSTROM_PER_NM, taper)}",
                      f"pair_coeff * * kolmogorov/crespi/full {kc} C C", "thermo_style custom step pe"])
        state = {"z": 3.4}

        def energy(z):
            ses.command(f"displace_atoms top move 0 0 {z - state['z']:.12f} units box")
            state["z"] = z
            ses.run0()
            return ses.energy_eV() / len(top)

        res = minimize_scalar(energy, bounds=(3.0, 3.9), method="bounded", options={"xatol": 1e-6})
        return float(res.x) / ANGSTROM_PER_NM
