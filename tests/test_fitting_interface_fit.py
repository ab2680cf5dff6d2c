"""The refit of eps0, eps1, beta (Appendix A5-A14), its residuals, sensitivity and the fit_interface outputs."""

import json
import math

import numpy as np
import pytest

from gnrvdw.continuum import InterfaceParams, load_parameter_file
from gnrvdw.continuum.potential import registry as continuum_registry
from gnrvdw.fitting.dc import AtomMonolayer
from gnrvdw.fitting.errors import FitConvergenceError, FitError
from gnrvdw.fitting.interface.appendix import (WEIGHTINGS, Z_GRID_A, ExpFit, PowerFit, a9_model_meV,
                                               appendix_parameters, bilayer_dataset, derived_quantities,
                                               fit_bilayer_direct, fit_exponential, fit_power, registry_f,
                                               window_mask)
from gnrvdw.fitting.interface.driver import fit_interface
from gnrvdw.fitting.interface.references import paper_consistency
from gnrvdw.fitting.kc import read_kc_file

Z = Z_GRID_A


@pytest.fixture(scope="module")
def dc():
    W = AtomMonolayer(read_kc_file("CC.KC-full"), "paper")
    w0, w1 = W.two_point_W0_W1_meV(Z)
    return W, w0, w1


# --- the small fits on synthetic data (closed forms) -------------------------------------

@pytest.mark.parametrize("weighting", WEIGHTINGS)
def test_power_fit_recovers_exact_coefficients(weighting):
    a, b = -9.1, 6100.0
    w = 1e3 * (a / Z**4 + b / Z**10)
    f = fit_power(Z, w, (3.0, 5.0), weighting)
    assert f.a_eV_A4 == pytest.approx(a, rel=1e-9) and f.b_eV_A10 == pytest.approx(b, rel=1e-9)
    assert f.max_abs_meV < 1e-9


def test_exponential_fits_recover_their_parameters():
    true = ExpFit("exp_pow", 3.3, 3.6, -0.5, 3.34, (3.0, 5.0), "uniform", 0, 0, 0)
    f = fit_exponential(Z, true(Z), "exp_pow", (3.0, 6.0))
    assert (f.B_meV, f.kappa_per_A, f.n) == pytest.approx((3.3, 3.6, -0.5), rel=1e-7)
    g = fit_exponential(Z, -2.0 * np.exp(-3.1 * (Z - 3.34)), "exp", (3.0, 6.0), "relative")
    assert (g.B_meV, g.kappa_per_A) == pytest.approx((2.0, 3.1), rel=1e-9)


def test_fit_derivatives_match_finite_differences():
    p = PowerFit(-9.0, 6000.0, (3, 5), "uniform", 0, 0, 0)
    e = ExpFit("exp_pow", 3.3, 3.6, -0.5, 3.34, (3, 5), "uniform", 0, 0, 0)
    z, h = np.array([3.1, 3.34, 4.2]), 1e-5
    for f in (p, e):
        np.testing.assert_allclose(f.derivative(z), (f(z + h) - f(z - h)) / (2 * h), rtol=1e-7)


def test_direct_a9_fit_recovers_synthetic_parameters(dc):
    W = dc[0]
    ux, uy, z, _ = bilayer_dataset(W, (3.0, 5.0))
    truth = {"epsilon0_meV": 43.0, "epsilon1_meV": 0.5, "beta": 8.0, "z0_A": 3.37}
    e = a9_model_meV(truth, ux, uy, z)
    got = fit_bilayer_direct(ux, uy, z, e)
    for k, v in truth.items():
        assert got[k] == pytest.approx(v, rel=1e-7)
    fixed = fit_bilayer_direct(ux, uy, z, e, z0_A=3.37)
    assert fixed["beta"] == pytest.approx(8.0, rel=1e-9) and fixed["max_abs_meV_per_atom"] < 1e-9


def test_registry_is_eq_a10_and_matches_the_continuum_package():
    a = 1.42
    assert registry_f(0.0, 0.0) == pytest.approx(0.0, abs=1e-12)                      # AB
    assert registry_f(0.0, a) == pytest.approx(4.5)                                  # AA
    assert registry_f(0.5 * math.sqrt(3) * a, a) == pytest.approx(0.5)                # SP
    rng = np.random.default_rng(5)
    ux, uy = rng.uniform(-3, 3, 30), rng.uniform(-3, 3, 30)
    np.testing.assert_allclose(registry_f(ux, uy), continuum_registry(ux / 10, uy / 10), atol=1e-12)


def test_derived_quantities_reproduce_the_papers_gamma0_and_fxmax():
    d = derived_quantities(41.1, 0.133, 28.7, 3.34)
    assert d["Gamma0_J_per_m2"] == pytest.approx(0.25, abs=0.005)       # Sec 2.1
    assert d["Fx_max_N_per_m"] == pytest.approx(5.6, abs=0.05)          # Eq 22, ~5.6 N/m
    p = InterfaceParams()
    assert d["Gamma0_J_per_m2"] == pytest.approx(p.gamma0_eV_per_nm2 * 0.1602176634, rel=1e-9)
    assert d["U1e_J_per_m2"] == pytest.approx(p.u1e_eV_per_nm2 * 0.1602176634, rel=1e-9)


def test_paper_self_consistency_arithmetic():
    c = paper_consistency()
    z0 = 3.34
    assert c["A7_at_z0_from_a1_b1_meV"] == pytest.approx(1e3 * (0.01651 / z0**4 - 658.1 / z0**10), rel=1e-12)
    assert c["A7_at_z0_from_a1_b1_meV"] == pytest.approx(-3.676, abs=0.002)       # not the stated -3.3
    assert c["A6_at_z0_from_a0_b0_meV"] == pytest.approx(-35.56, abs=0.01)        # not the stated -38.8
    assert c["A11_epsilon0_from_fits_meV"] == pytest.approx(41.1, abs=0.05)       # = the stated eps0 ...
    assert c["gamma_3_10_pi_A_rho_s_z0sq_meV"] == pytest.approx(41.1, abs=0.05)   # ... and = gamma
    assert c["A14_beta_from_a1_b1"] == pytest.approx(28.7, abs=0.05)
    assert c["A14_epsilon1_from_a1_meV"] == pytest.approx(0.133, abs=0.001)


# --- on the DC data: stated residuals hold ---------------------------------------------

def test_each_fit_reproduces_its_data_within_its_stated_residual(dc):
    W, w0, w1 = dc
    m = window_mask(Z, (3.0, 5.0))
    for w, fit in ((w0, fit_power(Z, w0)), (w1, fit_power(Z, w1)),
                   (w1, fit_exponential(Z, w1, "exp")), (w1, fit_exponential(Z, w1, "exp_pow"))):
        r = np.abs(fit(Z[m]) - w[m])
        assert r.max() <= fit.max_abs_meV * (1 + 1e-9) + 1e-12
        assert np.sqrt(np.mean(r**2)) == pytest.approx(fit.rms_meV, rel=1e-9)
    # the exponential forms fit W1 better than A7 does (by > 10x in rms)
    assert fit_exponential(Z, w1, "exp").rms_meV < 0.1 * fit_power(Z, w1).rms_meV
    ux, uy, z, e = bilayer_dataset(W, (3.0, 5.0))
    d = fit_bilayer_direct(ux, uy, z, e)
    assert np.abs(a9_model_meV(d, ux, uy, z) - e).max() <= d["max_abs_meV_per_atom"] * (1 + 1e-9)
    # and at spacings between the fitted ones (held out), within the same bound
    zh = np.array([3.125, 3.375, 4.125])
    for name, (sx, sy) in (("AB", (0.0, 0.0)), ("AA", (0.0, 1.42))):
        eh = W.bilayer_meV_per_atom(sx, sy - 1.42, zh)
        assert np.abs(a9_model_meV(d, sx, sy, zh) - eh).max() <= d["max_abs_meV_per_atom"]


# --- bad input --------------------------------------------------------------------------

@pytest.mark.parametrize("window, needle", [((10.0, 11.0), "holds 0 data points"), ((4.0, 3.0), "lo < hi"),
                                            (("a", 3.0), "two numbers"), ((3.0, 3.03), "holds 2")])
def test_bad_window_one_line(window, needle):
    with pytest.raises(FitError) as err:
        fit_power(Z, np.ones_like(Z), window)
    assert needle in str(err.value) and "\n" not in str(err.value)


def test_bad_weighting_nonfinite_data_and_nonconvergence(dc):
    _, _, w1 = dc
    with pytest.raises(FitError, match="allowed: uniform"):
        fit_power(Z, w1, (3.0, 5.0), "l1")
    bad = w1.copy()
    bad[40] = np.nan
    with pytest.raises(FitError, match="non-finite"):
        fit_power(Z, bad)
    with pytest.raises(FitConvergenceError, match="did not converge"):
        fit_exponential(Z, w1 * (1 + 0.05 * np.sin(7 * Z)), "exp_pow", max_nfev=2)
    with pytest.raises(FitError, match="changes sign"):
        fit_exponential(Z, -w1 * np.sign(Z - 4.0), "exp")


def test_fit_interface_rejects_bad_input_early(tmp_path):
    (tmp_path / "bad.KC").write_text("C C 1 2 3\n")
    with pytest.raises(FitError, match="fields"):
        fit_interface(kc=str(tmp_path / "bad.KC"), out_dir=tmp_path / "o", progress=False)
    with pytest.raises(FitError, match="variant"):
        fit_interface(variant="exact", out_dir=tmp_path / "o", progress=False)
    with pytest.raises(FitError, match="holds 0"):
        fit_interface(window_A=(9.0, 9.5), out_dir=tmp_path / "o", progress=False)
    assert not (tmp_path / "o" / "fit.json").exists()


# --- the entry point ------------------------------------------------------------------

@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("fit_paper")
    return out, fit_interface("CC.KC-full", "paper", out, progress=False)


@pytest.mark.lammps
@pytest.mark.slow
def test_fit_interface_writes_toml_json_and_plots(paper_run):
    out, rep = paper_run
    iface, mat = load_parameter_file(out / "interface.toml")
    assert mat is None
    d = rep["direct_A9_fit"]
    assert iface.epsilon0_meV == pytest.approx(d["epsilon0_meV"]) and iface.z0_nm == pytest.approx(0.1 * d["z0_A"])
    data = json.loads((out / "fit.json").read_text())
    assert data["variant"] == "paper" and data["kc_file"].endswith("CC.KC-full")
    am = data["atom_monolayer_meV"]
    assert am["z_angstrom"] == 3.34
    assert am["W0"] == pytest.approx(-38.8, rel=0.01) and am["W1"] == pytest.approx(-3.3, rel=0.03)
    bl = data["bilayer_meV_per_atom"]
    assert bl["z_angstrom"] == 3.34 and set(bl["lammps"]) == set(bl["dc"]) == {"AA", "AB", "SP"}
    for key in ("a0_eV_A4", "b0_eV_A10"):
        assert key in data["W0_fit_A6"]
    for key in ("epsilon0_meV", "epsilon1_meV", "beta", "Gamma0_J_per_m2", "W1_z0_meV"):
        assert key in data["appendix_route"]
    assert set(data["W1_alternative_forms"]) == {"exp", "exp_pow"}
    for png in data["plots"]:
        assert (out / png).stat().st_size > 10_000
    assert not list(out.glob("*.tmp*"))


@pytest.mark.lammps
@pytest.mark.slow
def test_refit_on_an_unlisted_window_stays_within_the_reported_spread(paper_run):
    """(beta-1) eps1 and Gamma0 refitted on a window not in the sensitivity list fall in the reported range."""
    _, rep = paper_run
    W = AtomMonolayer(read_kc_file("CC.KC-full"), "paper")
    d = fit_bilayer_direct(*bilayer_dataset(W, (3.05, 4.8)))
    spread = rep["sensitivity"]["direct_A9_spread"]
    for key in ("beta_minus_1_times_epsilon1_meV", "Gamma0_J_per_m2"):
        assert spread[key]["min"] <= d[key] <= spread[key]["max"]
    w0, w1 = W.two_point_W0_W1_meV(Z)
    for wt in WEIGHTINGS:
        ap = appendix_parameters(fit_power(Z, w0, (3.05, 4.8), wt), fit_power(Z, w1, (3.05, 4.8), wt), 3.34)
        sp = rep["sensitivity"]["appendix_route_spread"]
        for key in ("beta_minus_1_times_epsilon1_meV", "Gamma0_J_per_m2"):
            assert sp[key]["min"] <= ap[key] <= sp[key]["max"]


@pytest.mark.lammps
@pytest.mark.slow
def test_fit_interface_lammps_variant_agrees_with_lammps(tmp_path):
    rep = fit_interface("CH_taper.KC", "lammps", tmp_path, progress=False, lammps_taper=True)
    bl = rep["bilayer_meV_per_atom"]
    for s in ("AA", "AB", "SP"):
        assert bl["dc"][s] == pytest.approx(bl["lammps"][s], abs=1e-4)
    assert rep["lammps_reference"]["max_abs_lammps_minus_dc_meV_per_atom_3_to_5A"] < 1e-4
    am = rep["atom_monolayer_meV"]
    assert am["W0"] == pytest.approx(am["lammps"]["W0"], abs=1e-4)
    assert am["W1"] == pytest.approx(am["lammps"]["W1"], abs=1e-4)
