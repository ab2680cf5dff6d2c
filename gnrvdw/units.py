"""The one internal unit system of gnrvdw and the conversions at its edges (imports nothing of gnrvdw).

Internally every length is in nm and every energy in eV, so that

* force            eV/nm      (``1 eV/nm = 0.1602 nN``)
* energy per area  eV/nm^2    (``1 eV/nm^2 = 0.1602 J/m^2 = 0.1602 N/m``)
* traction         eV/nm^3    (``1 eV/nm^3 = 0.1602 GPa``)
* interface stiffness eV/nm^4 (``1 eV/nm^4 = 0.1602 N/m per nm^2 = 1.602e17 N/m^3``)

Public names carry their unit (``force_nN``, ``youngs_2d_N_per_m``); the
functions below are the only places where the factor appears.
"""

from __future__ import annotations

EV_J = 1.602176634e-19
#: 1 eV/nm in nN (also 1 eV/nm^2 in N/m, and 1 eV/nm^3 in GPa).
EV_PER_NM_IN_NN = EV_J / 1e-9 * 1e9  # = 0.1602176634

NM_PER_ANGSTROM = 0.1
#: LAMMPS's metal units work in Angstrom: Angstrom per nm, the factor at the atomistic edge.
ANGSTROM_PER_NM = 10.0
#: 1 eV/Angstrom in nN (LAMMPS metal-unit forces).  Written as the exact decimal: the product
#: EV_PER_NM_IN_NN * ANGSTROM_PER_NM rounds to 1.6021766339999999, one ulp below it.
EV_PER_ANGSTROM_IN_NN = 1.602176634
#: 1 eV/Angstrom^2 in N/m (LAMMPS metal-unit stiffnesses and energies per area): 1.602176634e-19 J / 1e-20 m^2.
EV_PER_ANGSTROM2_IN_N_PER_M = EV_J / 1e-20  # = 16.02176634
MEV_IN_EV = 1e-3
#: 1 eV in meV (the Appendix's and the KC files' energies are in meV).
EV_IN_MEV = 1e3
#: 1 meV/Angstrom in eV/nm (a force per atom at the KC edge).
MEV_PER_ANGSTROM_IN_EV_PER_NM = MEV_IN_EV * ANGSTROM_PER_NM  # = 0.01
#: 1 eV/nm in meV/Angstrom.
EV_PER_NM_IN_MEV_PER_ANGSTROM = EV_IN_MEV * NM_PER_ANGSTROM  # = 100.0
#: 1 meV/Angstrom^2 in eV/nm^2 (a stiffness per atom at the KC edge).
MEV_PER_ANGSTROM2_IN_EV_PER_NM2 = MEV_IN_EV * ANGSTROM_PER_NM ** 2  # = 0.1


def nN_from_eV_per_nm(x):
    return x * EV_PER_NM_IN_NN


def eV_per_nm_from_nN(x):
    return x / EV_PER_NM_IN_NN


def N_per_m_from_eV_per_nm2(x):
    return x * EV_PER_NM_IN_NN


def eV_per_nm2_from_N_per_m(x):
    return x / EV_PER_NM_IN_NN


def GPa_from_eV_per_nm3(x):
    return x * EV_PER_NM_IN_NN


def N_per_m3_from_eV_per_nm4(x):
    """eV/nm^4 -> N/m^3 (1 eV/nm^4 = 1.602e-19 J / 1e-36 m^4)."""
    return x * EV_J * 1e36
