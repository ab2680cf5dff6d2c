"""The GSFE-table fit: the reader's refusals, recovery of a known landscape, the covariance and its propagation."""

import csv
import math

import numpy as np
import pytest

from gnrvdw.continuum import load_parameter_file
from gnrvdw.continuum import closed_form as cf
from gnrvdw.continuum import potential as P
from gnrvdw.fitting.bundled import BUNDLED_FITS
from gnrvdw.fitting.errors import FitError
from gnrvdw.fitting.gsfe import (BUNDLED_DMC_TABLE, GSFE_STACKINGS, fit_gsfe, gsfe_checks, predictions_with_sigma,
                                 read_gsfe_table)
from gnrvdw.fitting.shellfit import propagate
from gnrvdw.validation.cli import main

SPACINGS_A = (3.0, 3.15, 3.3, 3.4, 3.5, 3.6, 3.75, 4.0, 4.5, 5.0, 6.0, 7.0)
HEADER = ["stacking", "disregistry", "d", "energy", "energy_err"]


def _truth():
    return load_parameter_file(BUNDLED_FITS / "interface_CH_taper.KC" / "interface.toml")[0]


def _synthetic_table(path, ip, err_meV, noise_scale, e_inf_meV=-1234.5, seed=3):
    """A table of the continuum potential itself (cpot.evaluate, not the fit's design matrix), meV per layer atom,
    with Gaussian noise of noise_scale x err_meV from a fixed draw."""
    rng = np.random.default_rng(seed)
    a = 10.0 * ip.bond_nm
    rows = []
    for name, d in GSFE_STACKINGS.items():
        for z in SPACINGS_A:
            u = np.array([0.0, -0.3 * a * d, 0.1 * z - ip.z0_nm])
            e = 1e3 * ip.cell_area_nm2 * float(P.evaluate(u, ip, order=0)[0]) + e_inf_meV
            rows.append([name, f"{d:.6f}", z, e + noise_scale * err_meV * rng.standard_normal(), err_meV])
    with open(path, "w", newline="") as fh:
        csv.writer(fh).writerows([HEADER] + rows)
    return read_gsfe_table(path, energy_unit="meV", per_atom_of="layer")


def test_reader_converts_the_dmc_table_to_meV_per_layer_atom():
    t = read_gsfe_table(BUNDLED_DMC_TABLE)
    with open(BUNDLED_DMC_TABLE, newline="") as fh:
        raw = list(csv.DictReader(fh))
    assert len(raw) == t.spacing_A.size == 44
    assert sorted(set(t.stacking)) == sorted(GSFE_STACKINGS)
    # the table is eV per atom of the 4-atom bilayer cell: the interlayer energy per atom of one layer is twice that
    e = np.array([float(r["energy"]) for r in raw])
    np.testing.assert_allclose(np.diff(t.energy_meV_per_atom), 2000.0 * np.diff(e), rtol=0, atol=1e-7)
    nm = read_gsfe_table(BUNDLED_DMC_TABLE, spacing_unit="nm")
    np.testing.assert_allclose(nm.spacing_A, 10.0 * t.spacing_A)


@pytest.mark.parametrize("edit, needle", [
    (lambda r: r[3].__setitem__(3, "abc"), r"row 3, column 'energy': 'abc' is not a number"),
    (lambda r: r[2].__setitem__(0, "ABC"), r"row 2, column 'stacking': 'ABC' is not a stacking; allowed: AB"),
    (lambda r: r[5].__setitem__(1, "0.3"), r"row 5, column 'disregistry': 0.3 does not match stacking"),
    (lambda r: r[4].__setitem__(4, "-1e-4"), r"row 4, column 'energy_err'.*> 0"),
    (lambda r: r[1].pop(), r"row 1: 4 fields, the header has 5"),
    (lambda r: r[0].__setitem__(2, "height"), r"no spacing column; allowed names: spacing, d"),
])
def test_malformed_tables_are_refused_naming_row_and_column(tmp_path, edit, needle):
    with open(BUNDLED_DMC_TABLE, newline="") as fh:
        rows = list(csv.reader(fh))
    edit(rows)
    p = tmp_path / "bad.csv"
    with open(p, "w", newline="") as fh:
        csv.writer(fh).writerows(rows)
    with pytest.raises(FitError, match=needle) as e:
        read_gsfe_table(p)
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("kw, needle", [(dict(energy_unit="kcal"), "energy_unit = 'kcal': allowed: eV, meV"),
                                        (dict(spacing_unit="pm"), "spacing_unit"), (dict(per_atom_of="cell"), "per_atom_of")])
def test_bad_units_are_refused(kw, needle):
    with pytest.raises(FitError, match=needle):
        read_gsfe_table(BUNDLED_DMC_TABLE, **kw)


def test_four_stackings_fix_three_shells_not_four():
    with pytest.raises(FitError, match="use fewer shells"):
        fit_gsfe(read_gsfe_table(BUNDLED_DMC_TABLE), harmonics=4)


def test_noiseless_table_of_a_known_landscape_is_recovered(tmp_path):
    ip = _truth()
    fit = fit_gsfe(_synthetic_table(tmp_path / "t.csv", ip, 0.01, 0.0), harmonics=3)
    assert fit.chi2_reduced < 1e-12 and not fit.covariance_scaled
    got = fit.params
    assert got.z0_nm == pytest.approx(ip.z0_nm, rel=1e-7)
    assert got.epsilon0_meV == pytest.approx(ip.epsilon0_meV, rel=1e-7)
    assert fit.offset_meV_per_atom == pytest.approx(-1234.5, abs=1e-6)
    for f in (cf.tau_xm_eV_per_nm3, cf.k_y_eV_per_nm4, lambda p: p.u1e_eV_per_nm2):
        assert f(got) == pytest.approx(f(ip), rel=1e-6)


def test_sigma_halves_with_the_errors_and_covers_the_truth(tmp_path):
    ip = _truth()
    # errors small enough that the predictions are linear in the coefficients over +-sigma (lambda_x ~ k_x^-1/2)
    full = fit_gsfe(_synthetic_table(tmp_path / "a.csv", ip, 0.05, 1.0), harmonics=3)
    half = fit_gsfe(_synthetic_table(tmp_path / "b.csv", ip, 0.025, 1.0), harmonics=3)
    p_full, p_half = predictions_with_sigma(full, 2.0), predictions_with_sigma(half, 2.0)
    truth = {"tau_xm_eV_per_nm3": cf.tau_xm_eV_per_nm3(ip), "steady_peel_force_eV_per_nm": cf.F_z_steady_eV_per_nm(2.0, ip),
             "lambda_x_nm": cf.lambda_x_nm(ip)}
    for k, v in truth.items():
        assert p_half[k]["sigma"] / p_full[k]["sigma"] == pytest.approx(0.5, abs=0.05), k
        assert abs(p_full[k]["value"] - v) < 4.0 * p_full[k]["sigma"], k


def test_propagation_of_a_coefficient_is_its_own_sigma():
    """A prediction that is one fitted coefficient (eps0) has exactly that coefficient's sigma."""
    fit = fit_gsfe(read_gsfe_table(BUNDLED_DMC_TABLE))
    v, s = propagate(fit, lambda p: p.epsilon0_meV)
    i = fit.names.index("epsilon0_meV")
    assert v == pytest.approx(fit.theta[i]) and s == pytest.approx(fit.sigma[i], rel=1e-6)
    # and the steady peel force Gamma0 b is eps0 b / A0: its sigma scales the same way
    pf = predictions_with_sigma(fit, 3.0)["steady_peel_force_eV_per_nm"]
    assert pf["sigma"] == pytest.approx(1e-3 * s * 3.0 / fit.params.cell_area_nm2, rel=1e-6)


def test_dmc_fit_reproduces_the_tables_stacking_differences_within_error():
    t = read_gsfe_table(BUNDLED_DMC_TABLE)
    fit = fit_gsfe(t)
    checks = gsfe_checks(t, fit)
    for key in ("AA_minus_AB_meV_per_atom", "SP_minus_AB_meV_per_atom"):
        row = checks[key]
        assert row["within_error"], (key, row)
        assert row["model_sigma"] > 0 and math.isfinite(row["model_sigma"])
    # AA is the highest and SP the lowest barrier on the armchair line, in the table and in the fit
    assert checks["AA_minus_AB_meV_per_atom"]["model"] > checks["SP_minus_AB_meV_per_atom"]["model"] > 0
    # the fit's own AB minimum lies between the tabulated spacings around the table's lowest AB row
    assert 0.335 < fit.params.z0_nm < 0.365


def test_cli_fits_a_table_and_refuses_a_bad_one(tmp_path, capsys):
    assert main(["fit", "interface", "--gsfe", str(BUNDLED_DMC_TABLE), "--out", str(tmp_path / "o")]) == 0
    ip = load_parameter_file(tmp_path / "o" / "interface.toml")[0]
    assert ip == fit_gsfe(read_gsfe_table(BUNDLED_DMC_TABLE)).params
    assert main(["fit", "interface", "--gsfe", str(tmp_path / "none.csv"), "--out", str(tmp_path / "p")]) == 2
    assert "none.csv" in capsys.readouterr().err
