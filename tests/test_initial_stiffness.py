"""The initial stiffness read as the tangent at the start with its uncertainty (validation.stiffness): curves of
known tangent with and without noise of known size, real continuum runs against Eqs 14 and 27, a tiny MD run,
and the uncertainty of the matched comparison's ratio."""

import dataclasses
import math

import numpy as np
import pytest

from gnrvdw.continuum import closed_form as cf
from gnrvdw.continuum.ribbon import plan
from gnrvdw.units import N_per_m_from_eV_per_nm2, nN_from_eV_per_nm
from gnrvdw.validation.compare import compare_metrics
from gnrvdw.validation.metrics import initial_stiffness, initial_stiffness_reading
from gnrvdw.validation.runner import run, run_in_memory
from gnrvdw.validation.scene import load_scene, scene_from_mapping

STEP = 0.005                             # the engines' sampling: 0.005 nm steps over the first 0.1 nm
D = np.arange(0.0, 0.1 + 1e-12, STEP)
T = 0.3                                  # a period-like length: the first peak at T / 4
K_SLIDE = N_per_m_from_eV_per_nm2(cf.K_x_eV_per_nm2(1.0))   # Eq 27, the tangent of Eq 21 at zero


def _sine(d):
    """A loaded start (slide-lifted) plus a sine of period T: tangent 2 pi / T."""
    return 0.7 + np.sin(2 * np.pi * d / T)


def _tanh(d):
    """A flattened sine, tanh(sin(2 pi d / T)): tangent 2 pi / T."""
    return np.tanh(np.sin(2 * np.pi * d / T))


def _peel(d, k=14.4, a=0.04):
    """A peel-like start: k a (1 - exp(-d / a)) exp(-(d / 0.5)^2), tangent k, softening by 1/a = 25 per nm
    (the continuum peel's f''/f' at the start), its peak at ~0.1 nm."""
    return k * a * (1.0 - np.exp(-d / a)) * np.exp(-(d / 0.5) ** 2)


CURVES = {  # name: (d, f, true tangent)
    "polynomial": (np.arange(0.0, 0.2 + 1e-12, STEP), lambda d: 0.3 + 20.0 * d - 100.0 * d * d, 20.0),
    "Eq 21 slide": (np.arange(0.0, 0.25, STEP), lambda d: nN_from_eV_per_nm(cf.F_x_eV_per_nm(d, 1.0)), K_SLIDE),
    "sine": (D, _sine, 2 * np.pi / T),
    "tanh": (D, _tanh, 2 * np.pi / T),
    "peel": (np.arange(0.0, 0.2, 0.0025), _peel, 14.4),
}


@pytest.mark.parametrize("name", list(CURVES))
def test_the_reading_is_within_its_uncertainty_below_one_percent_on_smooth_curves(name):
    d, f, k = CURVES[name]
    r = initial_stiffness_reading(d, f(d))
    assert abs(r.value - k) <= max(r.uncertainty, 1e-9 * k), (name, r)
    assert r.uncertainty < 0.01 * k, (name, r)
    assert initial_stiffness(d, f(d)) == r.value


def _draws(d, f, sigma, n=120, seed=3):
    """(deviation from the truth, stated uncertainty) of n noisy copies of f(d) (the same draws for every sigma)."""
    z = np.random.default_rng(seed).normal(size=(n, len(d)))
    out = np.array([(lambda r: (r.value, r.uncertainty))(initial_stiffness_reading(d, f(d) + sigma * zi)) for zi in z])
    return out[:, 0], out[:, 1]


@pytest.mark.parametrize("name,sigma", [("sine", 1e-3), ("peel", 5e-4), ("sine", 2.5e-4)])
@pytest.mark.slow
def test_with_noise_the_uncertainty_covers_the_truth_as_a_standard_deviation(name, sigma):
    """White noise of known deviation: the truth lies within the stated 1-sigma in ~68 % of the draws and within
    3 sigma in nearly all (measured 65-73 %, 89-95 % within 2 sigma)."""
    d, f, k = CURVES[name]
    value, unc = _draws(d, f, sigma)
    dev = np.abs(value - k)
    assert 0.55 <= np.mean(dev <= unc) <= 0.9, np.mean(dev <= unc)
    assert np.mean(dev <= 3 * unc) >= 0.95
    assert 0.7 <= np.sqrt(np.mean(dev**2)) / np.sqrt(np.mean(unc**2)) <= 1.3


@pytest.mark.slow
def test_halving_the_noise_halves_the_uncertainty():
    """On a straight line only the noise limits the reading: its uncertainty is proportional to the noise (the same
    draws, scaled).  Where truncation competes (the peel-like start), the balanced error falls as sigma^(2p/(2p+3))
    for a fit of degree p, between sigma^0.57 (p = 2) and sigma^0.73 (p = 4): halving the noise divides it by
    1.5-1.7, at most by 2."""
    def line(d):  # straight up to its peak at 0.1 nm
        return 2.0 + 30.0 * np.minimum(d, 0.2 - d)
    d = np.arange(0.0, 0.2, STEP)
    u1 = _draws(d, line, 1e-3, n=30)[1]
    u2 = _draws(d, line, 5e-4, n=30)[1]
    assert u2 == pytest.approx(0.5 * u1, rel=1e-6)
    d, f, _ = CURVES["peel"]
    ratio = np.mean(_draws(d, f, 1e-3, n=60)[1]) / np.mean(_draws(d, f, 5e-4, n=60)[1])
    assert 2**0.5 <= ratio <= 2.1, ratio


def test_the_reading_does_not_depend_on_the_window():
    """The failure mode of one fixed fit: a quadratic through the points below 10, 20, 40 % of the first peak's
    displacement reads a peel-like start of tangent 14.4 N/m 14.3, 14.0, 13.0 N/m; the tangent read with a window of 25, 50, 100 % of it
    agrees with itself and with the truth within its uncertainty, noise-free and noisy."""
    d, f, k = CURVES["peel"]
    i_peak = int(np.argmax(f(d)))
    fixed = [np.polyfit(d[:j], f(d)[:j], 2)[-2] for j in
             (int(np.searchsorted(d, w * d[i_peak], side="right")) for w in (0.1, 0.2, 0.4))]
    assert max(fixed) - min(fixed) > 0.05 * k
    for sigma in (0.0, 5e-4):
        y = f(d) + sigma * np.random.default_rng(5).normal(size=len(d))
        rs = [initial_stiffness_reading(d, y, window=w) for w in (0.25, 0.5, 1.0)]
        for r in rs:
            assert abs(r.value - k) <= 2 * r.uncertainty, (sigma, r)
            for s in rs:
                assert abs(r.value - s.value) <= 2 * math.hypot(r.uncertainty, s.uncertainty), (sigma, r, s)


def test_the_energy_is_a_second_reading_of_the_same_tangent():
    """F = dE/dd: the energy's curvature at the start reads the force's tangent; a noisy force (an MD minimiser's
    first-order force error) is rescued by an exact energy, and the two combine by inverse variance."""
    d, f, k = CURVES["peel"]
    x = np.linspace(0.0, 1.0, 4001)[:, None] * d[None, :]     # E(d) = int_0^d F dx (dense trapezoid, 1e-8)
    energy = np.trapezoid(f(x), x, axis=0) / nN_from_eV_per_nm(1.0)   # nN nm -> eV
    noisy = f(d) + 2e-3 * np.random.default_rng(2).normal(size=len(d))
    alone = initial_stiffness_reading(d, noisy)
    both = initial_stiffness_reading(d, noisy, energy)
    assert both.energy is not None and abs(both.energy.value - k) <= both.energy.uncertainty
    assert both.uncertainty < 0.2 * alone.uncertainty
    assert abs(both.value - k) <= both.uncertainty and both.uncertainty < 0.01 * k
    w = 1 / np.array([both.force.uncertainty, both.energy.uncertainty]) ** 2
    assert both.value == pytest.approx((w[0] * both.force.value + w[1] * both.energy.value) / w.sum())


def _continuum(mode, L, step, end, **constraints):
    return scene_from_mapping({"name": "k0", "ribbon": {"length_nm": L, "width_nm": 1.0, "orientation": "zigzag"},
                               "loading": {"mode": mode, "end_displacement_nm": end, "step_nm": step},
                               "constraints": constraints})


def _metrics(scene, scale=1.0):
    ld = scene.loading
    scene = dataclasses.replace(scene, loading=dataclasses.replace(ld, step_nm=ld.step_nm * scale, lift_nm=None))
    with plan.coarsened(scale):
        m = run_in_memory(scene)["metrics"]
    return m["initial_stiffness_N_per_m"], m["initial_stiffness_uncertainty_N_per_m"]


@pytest.mark.parametrize("L", [1.0, 5.0])
def test_a_short_constrained_zigzag_slide_reads_eq_27(L):
    """Eq 27, K_x(L) = (Et b / lambda_x) tanh(L / lambda_x): the linear stiffness of the ribbon on its interface,
    which for L << lambda_x (4.8 nm) is the rigid flake's k_x b L.  The run's reading agrees with it within its
    uncertainty plus the discretisation error (Richardson, order 2: the change under halved mesh and step / 3)."""
    scene = _continuum("slide", L, 0.005, 0.1, lateral="fixed", normal="fixed")
    k1, u1 = _metrics(scene)
    k2, u2 = _metrics(scene, 0.5)
    closed = N_per_m_from_eV_per_nm2(cf.K_x_eV_per_nm2(1.0, L))
    assert u1 < 0.01 * k1
    assert abs(k1 - closed) <= 2 * u1 + abs(k1 - k2) / 3 * 4 + 1e-4 * closed, (k1, u1, k2, closed)
    if L == 1.0:  # the rigid-flake limit: tanh(x) / x = 1 - x^2 / 3 + ...
        rigid = N_per_m_from_eV_per_nm2(cf.k_x_eV_per_nm4() * 1.0 * L)
        assert closed / rigid == pytest.approx(1 - (L / cf.lambda_x_nm()) ** 2 / 3, abs=1e-3)


def test_a_peel_reads_eq_14_at_every_step():
    """The peel's tangent does not depend on the load step: at 0.02, 0.01 and 0.005 nm it reads Eq 14's K_z(L)
    within its uncertainty plus 1e-3 (the continuum's own discretisation at the auto mesh); measured 14.459 +- 0.043,
    14.468 +- 0.028, 14.4829 +- 0.0038 for 14.4836 (one quadratic through the points below 10 % of the peak's
    displacement: 14.36, 14.34, 14.44)."""
    closed = N_per_m_from_eV_per_nm2(cf.K_z_eV_per_nm2(1.0, 5.0))
    for step in (0.02, 0.01, 0.005):
        k, u = _metrics(_continuum("peel", 5.0, step, 0.2))
        assert abs(k - closed) <= 2 * u + 1e-3 * closed, (step, k, u, closed)
        assert u < 0.01 * k


def test_compare_records_each_engines_uncertainty_and_the_ratios():
    """The ratio's uncertainty by first-order propagation, r sqrt((u_a/a)^2 + (u_b/b)^2), against the spread of the
    ratio of independent normal draws (Monte Carlo)."""
    def res(k, u):
        return {"metrics": {"initial_stiffness_N_per_m": k, "initial_stiffness_uncertainty_N_per_m": u},
                "slips": {"end_displacement_nm": []}}
    out = compare_metrics(res(15.2, 0.15), res(14.5, 0.29), 0.0025)["initial_stiffness_N_per_m"]
    assert out["continuum_uncertainty"] == 0.15 and out["lammps_uncertainty"] == 0.29
    z = np.random.default_rng(0).normal(size=(2, 400_000))
    mc = np.std((15.2 + 0.15 * z[0]) / (14.5 + 0.29 * z[1]))
    assert out["ratio_uncertainty"] == pytest.approx(mc, rel=0.02)
    missing = compare_metrics(res(15.2, None), res(14.5, 0.29), 0.0025)["initial_stiffness_N_per_m"]
    assert missing["ratio_uncertainty"] is None and missing["ratio"] == pytest.approx(15.2 / 14.5)


MD_SLIDE = """
name = "tiny_md_slide"
[ribbon]
length_nm = 2.2
width_nm = 0.8
orientation = "zigzag"
[loading]
mode = "slide"
end_displacement_nm = 0.02
step_nm = 0.0025
[constraints]
lateral = "fixed"
[atomistic]
grip_nm = 0.3
start_steps = 16
start_step_nm = 0.000625
"""


@pytest.mark.lammps
def test_a_tiny_md_slide_reads_its_tangent_to_one_percent(tmp_path):
    """The 2.2 nm MD slide of the engine tests, its first 0.01 nm in steps of 0.000625 nm (~15 s): the minimiser
    leaves ~2e-4 nN on the grip force, a 10 % uncertainty of its tangent alone, and a second-order error in the
    energy, whose curvature reads it to < 1 %; the two readings agree (chi^2 <= 4)."""
    path = tmp_path / "s.toml"
    path.write_text(MD_SLIDE)
    result = run(load_scene(path), "lammps", tmp_path / "out", progress=False)
    c = result["curve"]
    r = initial_stiffness_reading(c["end_displacement_nm"], c["force_nN"]["axial"], c["energy_eV"])
    assert r.uncertainty < 0.01 * r.value, r
    assert r.chi2 is not None and r.chi2 <= 4.0, r
    m = result["metrics"]
    assert m["initial_stiffness_N_per_m"] == pytest.approx(r.value)
    assert m["initial_stiffness_uncertainty_N_per_m"] == pytest.approx(r.uncertainty)
