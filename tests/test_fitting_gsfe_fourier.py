"""GSFE Fourier coefficients as the interface: the symmetry check, round trips through a known landscape."""

import math

import numpy as np
import pytest

from gnrvdw.continuum import load_parameter_file
from gnrvdw.continuum import closed_form as cf
from gnrvdw.continuum import potential as P
from gnrvdw.fitting.bundled import BUNDLED_FITS
from gnrvdw.fitting.errors import FitError
from gnrvdw.fitting.gsfe_fourier import (landscape_from_coefficients, params_with_registry,
                                         read_fourier_coefficients, zhou2015_series)
from gnrvdw.fitting.shellfit import fit_landscape


def _truth():
    return load_parameter_file(BUNDLED_FITS / "interface_CH_taper.KC" / "interface.toml")[0]


def _amplitudes_meV(ip, z_A):
    return 1e3 * ip.cell_area_nm2 * np.atleast_1d(P.shell_amplitudes(0.1 * z_A - ip.z0_nm, ip))


def _zhou_of_stars(U):
    """The AB-origin six-term series of star amplitudes U_1..U_3 (the phases of an AB origin on each star)."""
    c1, c2, c3 = -0.5 * U[0], U[1], -0.5 * U[2]
    return [-3.0 * (c1 + c2 + c3), c1, c2, c3, math.sqrt(3.0) * c1, math.sqrt(3.0) * c3]


def test_stars_at_five_spacings_refit_the_landscape(tmp_path):
    ip = _truth()
    lines = ['convention = "stars"', 'energy_unit = "meV"']
    for z in (3.1, 3.25, 3.4, 3.55, 3.7, 4.0):
        e_ab = 1e3 * ip.cell_area_nm2 * float(P.U0(0.1 * z - ip.z0_nm, ip))
        lines += ["[[spacing]]", f"spacing_A = {z}", f"E_AB = {e_ab!r}",
                  f"U = [{', '.join(repr(float(x)) for x in _amplitudes_meV(ip, z))}]"]
    (tmp_path / "s.toml").write_text("\n".join(lines) + "\n")
    fit = fit_landscape(landscape_from_coefficients(read_fourier_coefficients(tmp_path / "s.toml")), 3)
    for f in (cf.tau_xm_eV_per_nm3, cf.k_x_eV_per_nm4, lambda p: p.epsilon0_meV, lambda p: p.z0_nm):
        assert f(fit.params) == pytest.approx(f(ip), rel=1e-6)


def test_zhou_series_gives_back_its_stars_and_its_aa_barrier(tmp_path):
    ip = _truth()
    U = _amplitudes_meV(ip, 3.4)
    c = _zhou_of_stars(U)
    (tmp_path / "z.toml").write_text(f'convention = "zhou2015"\nenergy_unit = "meV"\n[[spacing]]\nspacing_A = 3.4\n'
                                     f"c = [{', '.join(repr(float(x)) for x in c)}]\n")
    block = read_fourier_coefficients(tmp_path / "z.toml")[0]
    np.testing.assert_allclose(block["U"], U, rtol=1e-9, atol=1e-12)
    # AA is the shift (0, a) from AB: fractional (-1/3, 2/3) of a1, a2; E(AA) - E(AB) from the series itself
    barrier = zhou2015_series(c, -1.0 / 3.0, 2.0 / 3.0) - zhou2015_series(c, 0.0, 0.0)
    got = params_with_registry(ip, block)
    e = [1e3 * got.cell_area_nm2 * float(P.evaluate(np.array([0.0, uy, 0.34 - got.z0_nm]), got, order=0)[0])
         for uy in (0.1 * 1.42, 0.0)]
    assert e[0] - e[1] == pytest.approx(barrier, rel=1e-9)
    assert got.epsilon0_meV == ip.epsilon0_meV and got.z0_nm == ip.z0_nm


def test_a_series_not_symmetric_about_aa_is_refused(tmp_path):
    c = _zhou_of_stars(_amplitudes_meV(_truth(), 3.4))
    c[5] = -c[5]
    (tmp_path / "z.toml").write_text(f'convention = "zhou2015"\n[[spacing]]\nspacing_A = 3.4\n'
                                     f"c = [{', '.join(repr(float(x)) for x in c)}]\n")
    with pytest.raises(FitError, match=r"\[\[spacing\]\] 1: the series is not symmetric about AA"):
        read_fourier_coefficients(tmp_path / "z.toml")


@pytest.mark.parametrize("text, needle", [
    ('convention = "rpa"\n[[spacing]]\nspacing_A = 3.4\nU = [1.0]\n', "convention = 'rpa': allowed: zhou2015, stars"),
    ('[[spacing]]\nspacing_A = 3.4\nU = [1.0]\nheight = 2\n', r"\[\[spacing\]\] 1: unknown key 'height'"),
    ('[[spacing]]\nspacing_A = 34\nU = [1.0]\n', "spacing_A = 34: must be a number of Angstrom"),
    ('convention = "zhou2015"\n[[spacing]]\nspacing_A = 3.4\nc = [1.0, 2.0]\n', "c must be a list of the 6"),
    ('energy_unit = "kJ"\n[[spacing]]\nspacing_A = 3.4\nU = [1.0]\n', "energy_unit = 'kJ'"),
])
def test_bad_coefficient_files_one_line(tmp_path, text, needle):
    (tmp_path / "c.toml").write_text(text)
    with pytest.raises(FitError, match=needle) as e:
        read_fourier_coefficients(tmp_path / "c.toml")
    assert "\n" not in str(e.value)


def test_one_spacing_cannot_fit_the_z_forms(tmp_path):
    (tmp_path / "c.toml").write_text('[[spacing]]\nspacing_A = 3.4\nE_AB = -40.0\nU = [1.0]\n')
    with pytest.raises(FitError, match="needs 3 or more spacings"):
        landscape_from_coefficients(read_fourier_coefficients(tmp_path / "c.toml"))
