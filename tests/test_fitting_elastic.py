"""Elastic constants of the MD ribbon potential: real tiny LAMMPS runs.

The whole REBO measurement (flat sheet, two strain grids, two uniaxial paths,
22 tubes of 20-208 atoms) takes ~4 s, so it runs once per module.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from gnrvdw.atomistic import elastic_runs as er
from gnrvdw.continuum import load_parameter_file
from gnrvdw.fitting.elastic import fit_elastic, fit_uniaxial
from gnrvdw.fitting.errors import FitConvergenceError, FitError

pytestmark = pytest.mark.lammps


@pytest.fixture(scope="module")
def rebo(tmp_path_factory):
    out = tmp_path_factory.mktemp("elastic_rebo")
    return out, fit_elastic("rebo", out, progress=False)


# --------------------------------------------------------------------------------------
# the two independent in-plane measurements


@pytest.mark.slow
@pytest.mark.parametrize("quantity", ["Et_N_per_m", "poisson"])
def test_energy_and_stress_routes_agree_within_their_uncertainty(rebo, quantity):
    """Energy route (fixed-box grid, E only) vs stress route (box/relax, virial): same Et and nu."""
    _, res = rebo
    for d in er.DIRECTIONS:
        e = res["estimates"]["energy"][d][quantity]
        s = res["estimates"]["stress"][d][quantity]
        assert abs(e["value"] - s["value"]) <= e["uncertainty"] + s["uncertainty"], (d, e["value"], s["value"])
        # the uncertainties are small but not zero: a meaningful statement, not a blanket
        for est in (e, s):
            assert 0 < est["uncertainty"] < 0.005 * abs(est["value"])
            assert len(est["windows"]) >= 3
    assert res["independent_estimates_agree"][quantity]


@pytest.mark.slow
def test_in_plane_isotropy_of_the_hexagonal_lattice(rebo):
    """Linear elasticity of a hexagonal lattice is isotropic: zigzag == armchair, C11 == C22."""
    _, res = rebo
    for route in ("energy", "stress"):
        for q in ("Et_N_per_m", "poisson"):
            z, a = (res["estimates"][route][d][q] for d in er.DIRECTIONS)
            assert abs(z["value"] - a["value"]) <= z["uncertainty"] + a["uncertainty"]
    cij = res["details"]["energy"]["zigzag"]["Cij_by_window"]["0.001"]
    assert cij["C11_N_per_m"] == pytest.approx(cij["C22_N_per_m"], rel=1e-4)


@pytest.mark.slow
def test_rebo_constants_match_the_literature(rebo):
    """REBO-II graphene: Et = 243 N/m, nu = 0.397 (Lu & Huang 2009), D = 1.4 eV (Lu, Arroyo & Huang 2009).

    Tolerances: 1 % on Et, 0.01 on nu, 0.05 eV on D -- the literature values are
    quoted to 3, 3 and 2 digits.
    """
    _, res = rebo
    assert res["Et_N_per_m"] == pytest.approx(243.0, rel=0.01)
    assert res["poisson"] == pytest.approx(0.397, abs=0.01)
    assert res["bending_eV"] == pytest.approx(1.40, abs=0.05)
    # and REBO is not the paper's continuum ribbon (Et = 345 N/m, nu = 0.16, D = 1.5 eV)
    assert abs(res["Et_N_per_m"] - res["paper"]["Et_N_per_m"]) > 50
    assert res["flat_sheet"]["bond_nm"] == pytest.approx(0.1420, abs=2e-4)


@pytest.mark.slow
def test_bending_modulus_from_two_tube_chiralities_agree(rebo):
    """(n, n) and (n, 0) tubes sample different bond orientations; D is a continuum (isotropic) constant."""
    _, res = rebo
    arm, zig = (res["bending_by_kind"][k] for k in ("armchair", "zigzag"))
    assert abs(arm["value"] - zig["value"]) <= arm["uncertainty"] + zig["uncertainty"]
    assert res["independent_estimates_agree"]["bending_eV"]
    # D + b/R^2 + c/R^4 describes the tubes to well below the quoted uncertainty of D,
    # and dropping the smallest tubes moves D by less than that uncertainty
    for k in ("armchair", "zigzag"):
        est = res["bending_estimates"][k]
        assert all(f["residual_rms"] < 1e-3 for f in est["windows"])
        assert all(abs(f["value"] - est["value"]) <= est["uncertainty"] for f in est["windows"])


@pytest.mark.slow
def test_outputs_are_readable_and_consistent(rebo):
    out, res = rebo
    _, material = load_parameter_file(out / "material.toml")
    assert material.youngs_2d_N_per_m == pytest.approx(res["Et_N_per_m"], rel=1e-12)
    assert material.poisson == pytest.approx(res["poisson"], rel=1e-12)
    assert material.bending_eV == pytest.approx(res["bending_eV"], rel=1e-12)
    on_disk = json.loads((out / "fit.json").read_text())
    for key in ("Et_N_per_m", "Et_uncertainty_N_per_m", "poisson", "poisson_uncertainty",
                "bending_eV", "bending_uncertainty_eV", "method", "ranges", "paper"):
        assert key in on_disk
    assert on_disk["paper"] == {**on_disk["paper"], "Et_N_per_m": 345.0, "poisson": 0.16, "bending_eV": 1.5}
    for name in ("energy_strain.png", "stress_strain.png", "bending.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(out.glob("*.tmp"))


# --------------------------------------------------------------------------------------
# the measurements themselves


def test_virial_stress_is_the_strain_derivative_of_the_energy():
    """Work conjugacy checks the -P*Lz conversion: dE/d eps_a / A0 = sigma_aa (1 + eps_t) (nominal stress)."""
    sheet = er.relax_flat_sheet("rebo", reps=(1, 1))
    h, e0 = 1e-5, 2e-3
    c = er.uniaxial_stretch("rebo", "armchair", [e0 - h, e0, e0 + h], reps=(1, 1), sheet=sheet)
    dEde = (c.energy_eV_per_nm2[2] - c.energy_eV_per_nm2[0]) / (2 * h) * 0.1602176634  # N/m
    nominal = c.stress_axial_N_per_m[1] * (1.0 + c.strain_transverse[1])
    assert dEde == pytest.approx(nominal, rel=1e-5)
    assert abs(c.stress_transverse_N_per_m).max() < 1e-4


def test_results_do_not_depend_on_the_periodic_cell():
    """The 4-atom cell and a 6x4 supercell (96 atoms) are the same crystal."""
    small = er.relax_flat_sheet("rebo", reps=(1, 1))
    big = er.relax_flat_sheet("rebo", reps=(6, 4))
    assert big.energy_per_atom_eV == pytest.approx(small.energy_per_atom_eV, abs=1e-10)
    assert big.bond_nm == pytest.approx(small.bond_nm, rel=1e-9)
    a = er.uniaxial_stretch("rebo", "zigzag", [1e-3], reps=(1, 1), sheet=small)
    b = er.uniaxial_stretch("rebo", "zigzag", [1e-3], reps=(6, 4), sheet=small)
    assert b.stress_axial_N_per_m[0] == pytest.approx(a.stress_axial_N_per_m[0], rel=1e-7)
    assert b.strain_transverse[0] == pytest.approx(a.strain_transverse[0], rel=1e-6)


def test_tube_of_two_periods_equals_one_period():
    sheet = er.relax_flat_sheet("rebo", reps=(1, 1))
    one = er.relax_nanotube("rebo", "zigzag", 10, sheet, periods=1)
    two = er.relax_nanotube("rebo", "zigzag", 10, sheet, periods=2)
    assert two[3] == 2 * one[3]
    assert two[1] == pytest.approx(one[1], abs=1e-10)  # excess energy per atom (eV)
    assert two[0] == pytest.approx(one[0], rel=1e-8)  # radius


@pytest.mark.parametrize("name", ["airebo", "tersoff"])
def test_other_intralayer_potentials_run(name):
    """AIREBO and Tersoff are selectable and give a stable, distinct graphene."""
    sheet = er.relax_flat_sheet(name, reps=(1, 1))
    rebo = er.relax_flat_sheet("rebo", reps=(1, 1))
    assert 0.138 < sheet.bond_nm < 0.146
    assert abs(sheet.bond_nm - rebo.bond_nm) > 1e-4
    c = er.uniaxial_stretch(name, "zigzag", [-5e-4, 0.0, 5e-4], reps=(1, 1), sheet=sheet)
    slope = (c.stress_axial_N_per_m[2] - c.stress_axial_N_per_m[0]) / 1e-3
    assert 150 < slope < 450  # a graphene-like 2D modulus (N/m)
    assert np.all(np.diff(c.strain_transverse) < 0)  # positive Poisson ratio


# --------------------------------------------------------------------------------------
# bad input -> one-line errors


def test_unknown_intralayer_is_a_one_line_fit_error(tmp_path):
    with pytest.raises(FitError) as info:
        fit_elastic("lennard-jones", tmp_path, progress=False)
    msg = str(info.value)
    assert "lennard-jones" in msg and "rebo" in msg and "\n" not in msg
    assert not list(tmp_path.iterdir())  # nothing was run or written


def test_bad_out_dir_is_a_fit_error(tmp_path):
    a_file = tmp_path / "f"
    a_file.write_text("x")
    with pytest.raises(FitError, match="not a directory"):
        fit_elastic("rebo", a_file, progress=False)
    with pytest.raises(FitError, match="out_dir"):
        fit_elastic("rebo", None, progress=False)


def test_underdetermined_fit_is_a_convergence_error():
    sheet = er.relax_flat_sheet("rebo", reps=(1, 1))
    c = er.uniaxial_stretch("rebo", "zigzag", [-1e-3, 0.0, 1e-3], reps=(1, 1), sheet=sheet)
    with pytest.raises(FitConvergenceError) as info:
        fit_uniaxial(c, windows=(1e-3,), primary=1e-3)
    assert "3 points for 5 parameters" in str(info.value) and "\n" not in str(info.value)


def test_bad_run_arguments():
    with pytest.raises(er.ElasticRunError, match="direction"):
        er.uniaxial_stretch("rebo", "diagonal", [1e-3])
    with pytest.raises(er.ElasticRunError, match="strain"):
        er.strain_energy_grid("rebo", "zigzag", [0.5], [0.0])
    with pytest.raises(er.ElasticRunError, match="n = 2"):
        er.relax_nanotube("rebo", "armchair", 2, er.relax_flat_sheet("rebo", reps=(1, 1)))
    assert math.isfinite(er.relax_flat_sheet("rebo", reps=(1, 1)).energy_per_atom_eV)
