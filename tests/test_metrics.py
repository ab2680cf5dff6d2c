"""Metrics of result.json, measured on closed-form curves and profiles whose answers are known."""

import math

import numpy as np
import pytest

from gnrvdw.continuum import InterfaceParams, MaterialParams
from gnrvdw.continuum import closed_form as cf
from gnrvdw.units import N_per_m_from_eV_per_nm2, nN_from_eV_per_nm
from gnrvdw.validation import metrics

IP, MP = InterfaceParams(), MaterialParams()
A = IP.bond_nm


def test_period_and_stiffness_of_eq21():
    d = np.arange(0, 1.0, 0.0025)
    f = nN_from_eV_per_nm(cf.F_x_eV_per_nm(d, 1.0))
    assert metrics.period(d, f) == pytest.approx(math.sqrt(3) * A, rel=0.01)
    # the small-displacement slope of Eq (21) is K_x^inf = b sqrt(Et k_x) (Eq 27): the metric must find it
    assert metrics.initial_stiffness(d, f) == pytest.approx(N_per_m_from_eV_per_nm2(cf.K_x_eV_per_nm2(1.0)), rel=0.01)
    assert metrics.steady_force(d, f) is None


def test_period_of_the_two_branch_armchair_curve():
    d = np.arange(0, 8 * A, 0.002)
    assert metrics.period(d, nN_from_eV_per_nm(cf.F_y_unconstrained_eV_per_nm(d, 1.0))) == pytest.approx(1.5 * A, rel=0.01)
    # constrained armchair (Eq 31): primary and secondary peaks, the period is 3a, not the peak spacing
    assert metrics.period(d, nN_from_eV_per_nm(cf.F_y_eV_per_nm(d, 1.0))) == pytest.approx(3 * A, rel=0.01)


def test_period_needs_two_periods():
    d = np.arange(0, 1.5 * math.sqrt(3) * A, 0.002)
    assert metrics.period(d, nN_from_eV_per_nm(cf.F_x_eV_per_nm(d, 1.0))) is None


def test_fwhm_of_the_sine_gordon_soliton():
    """Eq (17) on an infinite ribbon: eps = eps_xm sech(x / lambda_x), whose FWHM is 2 arccosh(2) lambda_x."""
    lx = cf.lambda_x_nm(IP, MP)
    x = np.linspace(0, 150, 3001)
    eps = cf.eps_xm() / np.cosh((x - 80.0) / lx)
    assert metrics.fwhm(x, eps) == pytest.approx(2 * math.acosh(2) * lx, rel=1e-3)
    assert metrics.fwhm(x, np.exp(-x)) is None  # the maximum sits on the boundary: no full width


def test_detached_angle():
    s = np.linspace(0, 10, 201)
    theta = math.radians(24.0)
    # flat for s < 8, then a straight detached part at 24 deg (inextensible: x = 8 + (s - 8) cos, w = (s - 8) sin)
    u = np.zeros((len(s), 3))
    det = s > 8
    u[det, 0] = (s[det] - 8) * (math.cos(theta) - 1)
    u[det, 2] = (s[det] - 8) * math.sin(theta)
    assert metrics.detached_angle_deg(s, u) == pytest.approx(24.0, abs=1e-6)
    assert metrics.detached_angle_deg(s, np.zeros_like(u)) is None


@pytest.mark.slow
def test_prominent_peaks_is_scipys_find_peaks():
    """The metrics' own peak finder (no scipy.signal import) against scipy's on noisy stick-slip-like curves,
    flat tops and the -inf end marker the metrics append."""
    from scipy.signal import find_peaks

    from gnrvdw.validation.metrics import prominent_peaks
    rng = np.random.default_rng(7)
    for trial in range(200):
        n = int(rng.integers(3, 400))
        x = np.round(np.sin(np.linspace(0, rng.uniform(1, 30), n)) + rng.normal(0, rng.uniform(0, 0.5), n),
                     int(rng.integers(1, 4)))       # rounding makes flat tops
        if trial % 2:
            x = np.concatenate([x, [-np.inf]])
        for prom in (0.0, 0.05, 0.2, 1.0):
            assert list(prominent_peaks(x, prom)) == list(find_peaks(x, prominence=prom)[0]), (trial, prom)


def test_steady_peel_force_of_a_fluctuating_plateau():
    """Eq (15)'s plateau Gamma0 b, read through the oscillation of an atomistic peel (the front crossing the lattice's
    rows: +-5 % with the axial row spacing 3a/2 as period in the lift), and no plateau where the force still falls."""
    g0b = nN_from_eV_per_nm(cf.F_z_steady_eV_per_nm(1.0))
    d = np.arange(0.0, 4.0, 0.05)
    rise = np.minimum(d / 0.06, 1.0) * 6 * g0b                    # a peak of 6 Gamma0 b at 0.06 nm ...
    fall = g0b + 5 * g0b * np.exp(-(d - 0.06) / 0.1)              # ... decaying onto the plateau
    f = np.where(d <= 0.06, rise, fall) + 0.05 * g0b * np.sin(2 * np.pi * d / (1.5 * A)) * (d > 0.8)
    assert metrics.steady_force(d, f) == pytest.approx(g0b, rel=0.01)
    # the same curve falling by 10 % per nm of lift (a stretch of 20 % of the travel changes by ~8 %): no plateau
    assert metrics.steady_force(d, f * (1.0 - 0.1 * d)) is None
