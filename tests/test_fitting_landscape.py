"""The LAMMPS-only landscape route: its registry symmetry, the generic bilayer, and the cross-checks with real LAMMPS."""

import math

import numpy as np
import pytest

from gnrvdw.atomistic import AtomisticSetupError, new_lammps, potential_file
from gnrvdw.atomistic.bilayer_grid import GridBilayer, PairSetup
from gnrvdw.continuum import load_parameter_file
from gnrvdw.fitting.errors import FitError
from gnrvdw.fitting.interface.driver import fit_interface
from gnrvdw.fitting.landscape import PAIR_PRESETS, fit_lammps_landscape, symmetry_classes
from gnrvdw.fitting.shellfit import registry_functions, registry_grid_A

CROSS_CHECKS = ("AA_minus_AB_meV_per_atom", "SP_minus_AB_meV_per_atom", "adhesion_meV_per_atom", "z0_nm")


@pytest.mark.parametrize("n", [9, 12, 18])
def test_symmetry_classes_hold_points_of_equal_registry(n):
    """Every shell function of continuum.potential (C6v-symmetric about AA) is constant over each class."""
    key, first = symmetry_classes(n)
    u = registry_grid_A(n, 1.42)
    F = registry_functions(u[:, 0], u[:, 1], 13, 1.42)
    np.testing.assert_allclose(F, F[first][key], atol=1e-9)
    assert len(first) < n * n / 6  # a generic point has 12 images; the special ones fewer
    assert key[first].tolist() == list(range(len(first)))


def test_bad_inputs_are_refused():
    with pytest.raises(FitError, match="divisible by 3"):
        symmetry_classes(10)
    with pytest.raises(FitError, match="allowed presets: kc-full"):
        fit_lammps_landscape("kc-ful")
    with pytest.raises(FitError, match="harmonics"):
        fit_lammps_landscape("kc-full", harmonics=0)
    with pytest.raises(AtomisticSetupError, match="pair_coeff"):
        PairSetup("zero 4.0", "* * zero")
    with pytest.raises(FileNotFoundError, match="no-such.KC"):
        PairSetup("zero 4.0", ("* * kolmogorov/crespi/full {file:no-such.KC} C",)).commands()


@pytest.mark.lammps
@pytest.mark.slow
def test_lammps_route_agrees_with_the_dc_route_on_kc_full(tmp_path):
    """The same potential (CC.KC-full, 16 A, taper 0) by two routes: LAMMPS's grid and our DC lattice sum."""
    grid = fit_lammps_landscape("kc-full", harmonics=7, n_registry=18, n_z=13, out_dir=tmp_path / "grid")
    dc = fit_interface(kc="CC.KC-full", variant="lammps", out_dir=tmp_path / "dc", progress=False, harmonics=7,
                       lammps_taper=False)
    for k in CROSS_CHECKS:
        assert grid["checks"][k]["model"] == pytest.approx(dc["checks"][k]["model"], rel=1e-3), k
    for k, row in grid["checks"].items():  # the references are the same LAMMPS bilayer, built twice
        assert row["reference"] == pytest.approx(dc["checks"][k]["reference"], rel=1e-9), k
    assert load_parameter_file(tmp_path / "grid" / "interface.toml")[0] == grid["params"]
    assert (tmp_path / "grid" / "fit.json").is_file()


def _honeycomb_A(nx, ny, a):
    """An independent build of a periodic flat sheet: primitive-cell atoms (0, 0), (0, a) on the oblique lattice,
    folded into the nx x ny rectangular box (sqrt3 a x 3a per cell)."""
    a1, a2 = np.array([math.sqrt(3) * a, 0.0]), np.array([0.5 * math.sqrt(3) * a, 1.5 * a])
    lx, ly = nx * math.sqrt(3) * a, ny * 3 * a
    pts = []
    for i in range(-4 * ny, 4 * nx + 1):
        for j in range(0, 2 * ny + 1):
            for b in ((0.0, 0.0), (0.0, a)):
                p = i * a1 + j * a2 + np.array(b)
                pts.append([p[0] % lx, p[1] % ly])
    pts = np.unique(np.round(np.array(pts), 6) % [round(lx, 6), round(ly, 6)], axis=0)
    assert len(pts) == 4 * nx * ny
    return pts, (lx, ly)


def _independent_run0_eV_per_atom(shift_A, z_A, a=1.42, cells=(4, 3)):
    lower, (lx, ly) = _honeycomb_A(*cells, a)
    n = len(lower)
    upper = np.column_stack([(lower[:, 0] + shift_A[0]) % lx, (lower[:, 1] + shift_A[1]) % ly])
    lines = ["bilayer (test)", "", f"{2 * n} atoms", "1 atom types", "",
             f"0 {float(lx)!r} xlo xhi", f"0 {float(ly)!r} ylo yhi", f"-10 {float(z_A) + 10!r} zlo zhi", "", "Masses", "", "1 12.011", "",
             "Atoms # full", ""]
    for k, (x, y) in enumerate(lower):
        lines.append(f"{k + 1} 1 1 0.0 {float(x)!r} {float(y)!r} 0.0")
    for k, (x, y) in enumerate(upper):
        lines.append(f"{n + k + 1} 2 1 0.0 {float(x)!r} {float(y)!r} {float(z_A)!r}")
    return lines, n


@pytest.mark.lammps
def test_ilp_bilayer_energy_matches_an_independent_run0(tmp_path):
    setup = PAIR_PRESETS["ilp-graphene"]
    shift_nm, z_nm = (0.031, -0.087), 0.335
    with GridBilayer(setup) as rb:
        e_grid, _ = rb.energy_force(shift_nm, z_nm)
    lines, n = _independent_run0_eV_per_atom((10 * shift_nm[0], 10 * shift_nm[1]), 10 * z_nm)
    data = tmp_path / "bilayer.data"
    data.write_text("\n".join(lines) + "\n")
    lmp = new_lammps()
    try:
        for c in ["units metal", "atom_style full", "boundary p p f", "newton on", f"read_data {data}",
                  "pair_style hybrid/overlay zero 4.0 ilp/graphene/hbn 16.0 1", "pair_coeff * * zero",
                  f"pair_coeff * * ilp/graphene/hbn {potential_file('BNCH.ILP')} C", "run 0"]:
            lmp.command(c)
        e_ref = lmp.get_thermo("pe") / n
    finally:
        lmp.close()
    assert e_grid < 0 and e_grid == pytest.approx(e_ref, rel=1e-9, abs=1e-12)
