"""KC parameter files, the DC atom-monolayer energy (Eqs A1-A5) and the rigid bilayer, without LAMMPS."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from gnrvdw.fitting.dc import (AtomMonolayer, DCVariant, areal_density_per_A2, lattice_vectors_A, make_variant,
                        stacking_shift_A)
from gnrvdw.fitting.errors import FitError
from gnrvdw.fitting.kc import PAPER_KC, read_kc_file
from gnrvdw.validation.report.claims import CLAIMS

A = 1.42


@pytest.fixture(scope="module")
def kc():
    return read_kc_file("CC.KC-full")


@pytest.fixture(scope="module")
def paper(kc):
    return AtomMonolayer(kc, "paper")


# --- KC files ---------------------------------------------------------------------

def test_cc_kc_full_is_the_papers_parameter_set(kc):
    for name in ("z0_A", "C0_meV", "C2_meV", "C4_meV", "C_meV", "delta_A", "lambda_per_A", "A_meV"):
        assert getattr(kc, name) == pytest.approx(getattr(PAPER_KC, name), rel=1e-12)


def test_ch_taper_cc_row_and_S_scaling(tmp_path):
    p = read_kc_file("CH_taper.KC")
    assert p.z0_A == pytest.approx(3.416084) and p.A_meV == pytest.approx(14.3132588)
    # S scales every energy: W_DC (all terms linear in the energies) doubles exactly
    line = "C C 3.34 15.71 12.29 4.933 3.030 0.578 3.629 10.238 {S} 2.0\n"
    (tmp_path / "s1.KC").write_text("# test\n" + line.format(S=1.0))
    (tmp_path / "s2.KC").write_text(line.format(S=2.0) + "C H 1 1 1 1 1 1 1 1 1 1\n")
    w1 = AtomMonolayer(read_kc_file(tmp_path / "s1.KC"), "paper")(0.3, 0.2, [3.0, 3.4, 4.0])
    w2 = AtomMonolayer(read_kc_file(tmp_path / "s2.KC"), "paper")(0.3, 0.2, [3.0, 3.4, 4.0])
    np.testing.assert_allclose(w2, 2.0 * w1, rtol=1e-13)


@pytest.mark.parametrize("text, needle", [
    ("C C 3.34 15.71 12.29 4.933 3.030 0.578 3.629 10.238 1.0\n", "fields"),
    ("C C 3.34 15.71 12.29 4.933 3.030 0.578 abc 10.238 1.0 2.0\n", "non-numeric"),
    ("C H 3.34 15.71 12.29 4.933 3.030 0.578 3.629 10.238 1.0 2.0\n", "no C C row"),
    ("C C 3.34 15.71 12.29 4.933 3.030 0.578 3.629 10.238 1.0 2.0\n" * 2, "duplicate"),
    ("C C -3.34 15.71 12.29 4.933 3.030 0.578 3.629 10.238 1.0 2.0\n", "z0_A"),
    ("C C 3.34 15.71 12.29 4.933 3.030 0.578 3.629 10.238 0.0 2.0\n", "S = 0"),
])
def test_malformed_kc_file_gives_one_line_error(tmp_path, text, needle):
    f = tmp_path / "bad.KC"
    f.write_text(text)
    with pytest.raises(FitError) as err:
        read_kc_file(f)
    assert needle in str(err.value) and "\n" not in str(err.value)


def test_missing_kc_file_and_bad_variant():
    with pytest.raises(FitError, match="not found"):
        read_kc_file("no-such-file.KC")
    with pytest.raises(FitError, match="allowed: paper, lammps"):
        make_variant("exact")
    with pytest.raises(FitError, match="rcut_A"):
        DCVariant("lammps", rcut_A=1.0)


# --- W_DC: symmetry, tail, the paper's numbers ------------------------------------------

def test_lattice_periodicity_and_hexagonal_symmetry(paper):
    rng = np.random.default_rng(0)
    x, y, z = rng.uniform(-2, 2, 50), rng.uniform(-2, 2, 50), rng.uniform(3.0, 4.5, 50)
    w = paper(x, y, z)
    L = lattice_vectors_A(A)
    np.testing.assert_allclose(paper(x + 2 * L[0, 0] - L[1, 0], y + 2 * L[0, 1] - L[1, 1], z), w, atol=1e-11)
    np.testing.assert_allclose(paper(-x, y, z), w, atol=1e-11)          # mirror x -> -x
    c, s = math.cos(math.pi / 3), math.sin(math.pi / 3)
    np.testing.assert_allclose(paper(c * x - s * y, s * x + c * y, z), w, atol=1e-11)   # C6 about the hexagon centre


def test_extrema_as_in_fig_a1(paper):
    """Min over the hexagon centre, max over an atom, saddle over a bond midpoint (Appendix text)."""
    z = 3.34
    centre, atom, bond = paper(0, 0, z), paper(0, A, z), paper(0.5 * math.sqrt(3) * A, 0, z)
    assert centre < bond < atom
    g = np.linspace(-0.15, 0.15, 7)
    X, Y = np.meshgrid(g, g)
    assert paper(X, Y, z).min() >= centre - 1e-12
    assert paper(X, A + Y, z).max() <= atom + 1e-12
    # saddle: the bond (sqrt3 a/2, +-a/2) runs along y; a minimum along it, a maximum across it
    # (along x, from one hexagon centre to the next)
    bx = 0.5 * math.sqrt(3) * A
    assert paper(bx + g, 0, z).max() <= bond + 1e-12
    assert paper(bx, g, z).min() >= bond - 1e-12


def test_continuum_tail_is_the_integral_of_the_r6_term_beyond_rcut(kc, paper):
    rho_s = areal_density_per_A2(A)
    for z in (3.0, 3.34, 5.0):
        integral, _ = quad(lambda r: -kc.A_meV * (kc.z0_A**2 / (r * r + z * z)) ** 3 * 2 * math.pi * r * rho_s,
                           20.0, np.inf, epsabs=1e-14)
        assert float(paper.tail_meV(z)) == pytest.approx(integral, rel=1e-10)
    # gamma = 3/10 pi A rho_s z0^2 = 41.1 meV (Eq A3's text)
    assert paper.gamma_meV == pytest.approx(41.1, abs=0.05)


def test_tail_replaces_the_discrete_sum_beyond_rcut(kc, paper):
    """The paper variant (20 A + tail) agrees with a 60 A discrete sum to the smoothing loss, without it not."""
    far = AtomMonolayer(kc, DCVariant("lammps", rcut_A=60.0, taper=False))
    shift = 2 * kc.A_meV * (kc.z0_A / 60.0) ** 6 * (math.pi * 60.0**2 * areal_density_per_A2(A))   # LAMMPS offsets
    for z in (3.2, 3.34, 4.0):
        ref = float(far(0.2, 0.1, z)) - shift
        with_tail = float(paper(0.2, 0.1, z))
        assert abs(with_tail - ref) < 0.025
        assert abs(with_tail - float(paper.tail_meV(z)) - ref) > 0.04


def test_papers_W0_W1_at_3p34(paper):
    """Paper: W0(3.34 A) = -38.8 meV, W1(3.34 A) = -3.3 meV (two-point fit of Eq A5)."""
    w0, w1 = paper.two_point_W0_W1_meV(3.34)
    assert float(w0) == pytest.approx(CLAIMS["appendix:W0"].paper, **CLAIMS["appendix:W0"].tol)
    assert float(w1) == pytest.approx(CLAIMS["appendix:W1"].paper, **CLAIMS["appendix:W1"].tol)


def test_two_point_fit_reproduces_eq_a5_landscape(paper):
    """Eq A5 with the two-point W0, W1 is exact at its two points and within ~5 % of the landscape's range
    elsewhere ("agrees closely", Fig A1b); the largest miss is at the bond midpoint (KC's higher harmonics)."""
    z = 3.34
    w0, w1 = (float(v) for v in paper.two_point_W0_W1_meV(z))
    G1 = 4 * math.pi / (3 * A)

    def a5(x, y):
        return w0 + 2 * w1 * np.cos(G1 * y) + 4 * w1 * np.cos(G1 * y / 2) * np.cos(math.sqrt(3) * G1 * x / 2)

    for x, y in ((0.0, 0.0), (A / math.sqrt(3), 0.0)):
        assert a5(x, y) == pytest.approx(float(paper(x, y, z)), abs=1e-11)
    g = np.linspace(-2, 2, 41)
    X, Y = np.meshgrid(g, g)
    dc = paper(X, Y, z)
    miss = np.abs(a5(X, Y) - dc)
    assert miss.max() < 0.05 * (dc.max() - dc.min())
    bx = 0.5 * math.sqrt(3) * A
    assert abs(a5(bx, 0.0) - float(paper(bx, 0.0, z))) == pytest.approx(miss.max(), rel=0.05)


def test_bilayer_stackings_and_first_harmonic_relation(paper):
    z = 3.34
    e = {s: float(paper.stacking_meV_per_atom(s, z)) for s in ("AA", "AB", "SP")}
    assert e["AB"] < e["SP"] < e["AA"]
    w0, w1 = (float(v) for v in paper.two_point_W0_W1_meV(z))
    # Eq A8: AA - AB = -4.5 W1 (first harmonic); KC's higher harmonics make it good to ~1 %
    assert e["AA"] - e["AB"] == pytest.approx(-4.5 * w1, rel=0.02)
    # Eq A8's AB energy W0 + 1.5 W1
    assert e["AB"] == pytest.approx(w0 + 1.5 * w1, abs=0.1)
    # per atom = mean over the upper layer's two basis atoms; a lattice translation of the shift changes nothing
    L = lattice_vectors_A(A)
    sx, sy = stacking_shift_A("SP", A)
    assert float(paper.bilayer_meV_per_atom(sx + L[1, 0], sy + L[1, 1], z)) == pytest.approx(e["SP"], abs=1e-11)


def test_bad_points_raise(paper):
    with pytest.raises(FitError, match="z_A"):
        paper(0.0, 0.0, [3.0, -1.0])
    with pytest.raises(FitError, match="stacking"):
        stacking_shift_A("ABC")
