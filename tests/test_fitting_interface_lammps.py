"""The LAMMPS-equivalent DC variant against LAMMPS's own pair kolmogorov/crespi/full (tiny real runs)."""

import math

import numpy as np
import pytest

from gnrvdw.atomistic.references import (KCSetup, atom_monolayer_energies_eV, bilayer_energies_eV_per_atom,
                                  single_atom_energy_eV)
from gnrvdw.fitting.dc import AtomMonolayer, make_variant
from gnrvdw.fitting.kc import read_kc_file

TOL_MEV = 1e-4


def _grid():
    a = 1.42
    x, y, z = np.meshgrid(np.linspace(-a, 1.5 * a, 5), np.linspace(-a, 1.6 * a, 4), [3.0, 3.34, 4.0, 5.0],
                          indexing="ij")
    return x.ravel(), y.ravel(), z.ravel()


@pytest.mark.lammps
@pytest.mark.parametrize("kc_name, taper", [("CC.KC-full", 0), ("CC.KC-full", 1), ("CH_taper.KC", 1)])
def test_atom_on_grid_matches_lammps(kc_name, taper):
    x, y, z = _grid()
    setup = KCSetup(kc_file=kc_name, rcut_nm=1.6, taper=taper)
    ref = 1e3 * atom_monolayer_energies_eV(x / 10, y / 10, z / 10, setup)
    dc = AtomMonolayer(read_kc_file(kc_name), make_variant("lammps", rcut_A=16.0, taper=bool(taper)))(x, y, z)
    assert np.abs(dc - ref).max() < TOL_MEV


@pytest.mark.lammps
def test_per_atom_bookkeeping_matches_a_one_probe_total_energy():
    """Twice pe/atom of a probe (many probes per run) = the total energy of a run with that probe alone."""
    setup = KCSetup()
    pts = [(0.0, 0.0, 0.334), (0.05, 0.03, 0.31)]
    many = atom_monolayer_energies_eV([p[0] for p in pts], [p[1] for p in pts], [p[2] for p in pts], setup)
    for p, e in zip(pts, many):
        assert single_atom_energy_eV(*p, setup) == pytest.approx(e, abs=1e-12)


@pytest.mark.lammps
@pytest.mark.parametrize("kc_name, taper", [("CC.KC-full", 0), ("CH_taper.KC", 1)])
def test_bilayer_AA_AB_SP_3_to_5_A_matches_lammps(kc_name, taper):
    z = np.linspace(3.0, 5.0, 9)
    setup = KCSetup(kc_file=kc_name, rcut_nm=1.6, taper=taper)
    ref = 1e3 * bilayer_energies_eV_per_atom(["AA", "AB", "SP"], z / 10, setup)
    W = AtomMonolayer(read_kc_file(kc_name), make_variant("lammps", rcut_A=16.0, taper=bool(taper)))
    dc = np.array([W.stacking_meV_per_atom(s, z) for s in ("AA", "AB", "SP")])
    assert np.abs(dc - ref).max() < TOL_MEV


@pytest.mark.lammps
def test_bilayer_any_shift_matches_lammps_and_is_periodic():
    a = 1.42
    shifts = np.array([[0.31, -0.77], [1.1, 0.4], [0.31 + math.sqrt(3) * a, -0.77]])   # last = first + a1
    setup = KCSetup(rcut_nm=1.2, taper=1)
    ref = 1e3 * bilayer_energies_eV_per_atom(shifts / 10, [0.32, 0.36], setup)
    W = AtomMonolayer(read_kc_file("CC.KC-full"), make_variant("lammps", rcut_A=12.0, taper=True))
    dc = W.bilayer_meV_per_atom(shifts[:, 0:1], shifts[:, 1:2], np.array([[3.2, 3.6]]))
    assert np.abs(dc - ref).max() < TOL_MEV
    np.testing.assert_allclose(ref[0], ref[2], atol=1e-9)


def test_setup_validation():
    with pytest.raises(ValueError, match="taper"):
        KCSetup(taper=2)
