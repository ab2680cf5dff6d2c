"""The n-shell interface fit: DC shells, the checks (rigid flat flake) and harmonics = "auto"."""

import math

import numpy as np
import pytest

from gnrvdw.continuum import InterfaceParams, load_parameter_file, write_parameter_file
from gnrvdw.continuum import closed_form as cf
from gnrvdw.continuum import potential as P
from gnrvdw.fitting.dc import AtomMonolayer, bilayer_shells_meV, make_variant
from gnrvdw.fitting.errors import FitError
from gnrvdw.fitting.interface.checks import compare_checks, dc_checks, lammps_checks, model_checks
from gnrvdw.fitting.interface.driver import fit_interface
from gnrvdw.fitting.interface.shells import choose_harmonics, fit_shells
from gnrvdw.fitting.kc import read_kc_file


@pytest.fixture(scope="module")
def W_md():
    """CC.KC-full as the MD engine runs it: 1.6 nm cutoff, taper on."""
    return AtomMonolayer(read_kc_file("CC.KC-full"), make_variant("lammps", 16.0, True))


def test_checks_of_the_papers_model_are_its_closed_forms():
    ip = InterfaceParams()
    c = model_checks(ip)
    A0, u1e = ip.cell_area_nm2, ip.u1e_eV_per_nm2
    assert c["AA_minus_AB_meV_per_atom"] == pytest.approx(1e3 * 4.5 * u1e * A0, rel=1e-6)
    assert c["SP_minus_AB_meV_per_atom"] == pytest.approx(1e3 * 0.5 * u1e * A0, rel=1e-6)
    assert c["shear_stiffness_x_eV_per_nm2_per_atom"] == pytest.approx(cf.k_x_eV_per_nm4(ip) * A0, rel=1e-5)
    assert c["shear_stiffness_y_eV_per_nm2_per_atom"] == pytest.approx(cf.k_y_eV_per_nm4(ip) * A0, rel=1e-5)
    assert c["normal_curvature_eV_per_nm2_per_atom"] == pytest.approx(cf.k_z_eV_per_nm4(ip) * A0, rel=1e-4)
    assert c["adhesion_meV_per_atom"] == pytest.approx(ip.epsilon0_meV, rel=1e-12)
    assert c["z0_nm"] == pytest.approx(ip.z0_nm, abs=1e-8)
    assert c["max_force_zigzag_line_eV_per_nm_per_atom"] == pytest.approx(cf.tau_xm_eV_per_nm3(ip) * A0, rel=1e-6)
    assert c["max_force_over_AA_eV_per_nm_per_atom"] == pytest.approx(cf.tau_ym_eV_per_nm3(ip) * A0, rel=1e-6)
    # the SP path AB -> SP -> BA: the secondary armchair peak, Eq (28) with the other sign of sin(t/2)
    t = 2.0 * math.acos((1.0 + math.sqrt(33.0)) / 8.0)
    sec = (math.sin(t) - math.sin(0.5 * t)) * u1e * ip.G1_per_nm * A0
    assert c["max_force_SP_path_eV_per_nm_per_atom"] == pytest.approx(abs(sec), rel=1e-6)


def test_dc_shells_rebuild_the_dc_landscape(W_md):
    """E_AB + sum_k U_k f_k with the DFT shell amplitudes is the DC bilayer energy (13 shells: < 1e-4 meV)."""
    z = np.array([3.2, 3.378, 3.6])
    e_ab, U, levels = bilayer_shells_meV(W_md, z, 13)
    np.testing.assert_allclose(levels[:8], [1, 3, 4, 7, 9, 12, 13, 16])
    rng = np.random.default_rng(7)
    a = W_md.bond_A
    ux, uy = rng.uniform(-2 * a, 2 * a, (2, 40))
    f = P.shell_registry(0.1 * ux, 0.1 * uy, 13, InterfaceParams(bond_nm=0.1 * a))
    for iz, zz in enumerate(z):
        model = e_ab[iz] + f @ U[iz]
        dc = W_md.bilayer_meV_per_atom(ux, uy - a, zz)
        assert np.max(np.abs(model - dc)) < 1e-4


def test_shell_parameters_round_trip_through_toml(tmp_path):
    ip = InterfaceParams(epsilon0_meV=36.7, curvature0_meV=3.6, epsilon1_s16_meV=0.2, harmonics=3,
                         shell_s4_meV=[0.1, -0.2], shell_s10_meV=[0.3, 0.4], shell_s16_meV=[-0.5, 0.6])
    write_parameter_file(tmp_path / "i.toml", interface=ip)
    back, _ = load_parameter_file(tmp_path / "i.toml")
    assert back == ip
    write_parameter_file(tmp_path / "p.toml", interface=InterfaceParams())
    text = (tmp_path / "p.toml").read_text()
    assert "harmonics" not in text and "shell_" not in text  # a paper-form file stays as it was
    assert load_parameter_file(tmp_path / "p.toml")[0] == InterfaceParams()


@pytest.mark.parametrize("kw, needle", [
    (dict(harmonics=0), "harmonics"), (dict(harmonics=2.0), "harmonics"), (dict(harmonics=40), "harmonics"),
    (dict(harmonics=3, shell_s4_meV=[1.0], shell_s10_meV=[1.0, 2.0], shell_s16_meV=[1.0, 2.0]), "shell_s4_meV"),
    (dict(harmonics=2, shell_s4_meV=["x"], shell_s10_meV=[1.0], shell_s16_meV=[1.0]), r"shell_s4_meV\[0\]"),
    (dict(harmonics=2, shell_s4_meV=[1.0], shell_s10_meV=[1.0]), "shell_s16_meV"),
    (dict(curvature0_meV=-30.0), "curvature0_meV"),
])
def test_bad_shell_parameters_one_line(kw, needle):
    from gnrvdw.continuum import ParameterError
    with pytest.raises(ParameterError, match=needle) as e:
        InterfaceParams(**kw)
    assert "\n" not in str(e.value)


def test_bad_harmonics_request(tmp_path):
    with pytest.raises(FitError, match="harmonics"):
        fit_interface(out_dir=tmp_path / "o", progress=False, harmonics="many")


@pytest.mark.lammps
@pytest.mark.slow
def test_cc_kc_full_md_fit_meets_every_check_within_2_percent(W_md):
    """CC.KC-full at 1.6 nm with the taper: the auto-chosen shells reproduce LAMMPS's rigid-flake checks."""
    ref, _ = lammps_checks(str(read_kc_file("CC.KC-full").source), 16.0, True)
    dc = dc_checks(W_md)
    for k in ref:  # the DC lattice sum is LAMMPS's energy to round-off
        assert dc[k] == pytest.approx(ref[k], rel=1e-5), k
    sh = fit_shells(W_md, 8)
    n, ip, model, worst = choose_harmonics(sh, ref, "auto")
    rows = compare_checks(ref, model)
    assert all(abs(r["rel_error"]) <= 0.02 for r in rows.values()), rows
    assert n >= 5  # one shell misses the AB well's shear stiffness by a factor 2.7
    assert worst[1] > 1.0
    assert max(r["max_rel"] for r in sh["shell_residuals"][:n]) < 0.02  # the z-forms over z0 +- 0.3 A
    assert sh["U0_max_abs_meV"] < 0.3  # of a 36.7 meV well


@pytest.mark.parametrize("value", ["99", "0", "many"])
def test_cli_rejects_a_bad_harmonics_value_in_one_line(value, tmp_path, capsys):
    from gnrvdw.validation.cli import main
    assert main(["fit", "interface", "--harmonics", value, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert "--harmonics" in err and len(err.splitlines()) == 1
