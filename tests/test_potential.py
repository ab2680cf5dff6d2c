"""The periodic interlayer potential, Eqs (1)-(9): derivatives, symmetry, minimum, rotated frame."""

import math

import numpy as np
import pytest

from gnrvdw.continuum import InterfaceParams, InterfacePotential, ParameterError
from gnrvdw.continuum import potential as P

IP = InterfaceParams()
A = IP.bond_nm
RNG = np.random.default_rng(20220101)


def random_points(n=400):
    u = np.empty((n, 3))
    u[:, 0] = RNG.uniform(-3 * A, 3 * A, n)
    u[:, 1] = RNG.uniform(-3 * A, 3 * A, n)
    u[:, 2] = RNG.uniform(-0.15, 1.0, n) * IP.z0_nm  # from compression to well past the traction peak
    return u


def central_difference(fun, u, h):
    """(..., 3) derivative of fun along each coordinate; O(h^2) accurate."""
    cols = []
    for i in range(3):
        d = np.zeros(3)
        d[i] = h
        cols.append((fun(u + d) - fun(u - d)) / (2 * h))
    return np.stack(cols, axis=-1)


def test_tractions_are_the_gradient_of_U():
    u = random_points()
    _, grad, _ = P.evaluate(u, IP)
    fd = central_difference(lambda x: P.energy_density(x, IP), u, 1e-6)
    scale = np.abs(grad).max()
    # O(h^2) truncation ~ 1e-12 x U''' plus round-off ~ 1e-16 |U| / h: both far below 1e-7 of the scale
    assert np.max(np.abs(fd - grad)) < 1e-7 * scale


def test_hessian_is_the_gradient_of_the_tractions():
    u = random_points()
    _, _, hess = P.evaluate(u, IP)
    fd = central_difference(lambda x: P.evaluate(x, IP, order=1)[1], u, 1e-6)  # (..., 3 grad comps, 3 dirs)
    assert np.allclose(hess, np.swapaxes(hess, -1, -2))
    assert np.max(np.abs(fd - hess)) < 1e-6 * np.abs(hess).max()


def test_named_tractions_match_eqs_6_and_7():
    u = random_points(50)
    sigma, tx, ty = P.tractions(u, IP)
    G = IP.G1_per_nm
    u1 = P.U1(u[:, 2], IP)
    eq6 = -math.sqrt(3) * G * u1 * np.sin(math.sqrt(3) / 2 * G * u[:, 0]) * np.cos(G * (u[:, 1] - A) / 2)
    eq7 = -G * u1 * (np.sin(G * (u[:, 1] - A)) + np.sin(G * (u[:, 1] - A) / 2) * np.cos(math.sqrt(3) * G * u[:, 0] / 2))
    eq5 = P.sigma0(u[:, 2], IP) + P.sigma1(u[:, 2], IP) * P.registry(u[:, 0], u[:, 1], IP)
    np.testing.assert_allclose(tx, eq6, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(ty, eq7, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(sigma, eq5, rtol=1e-12)


def test_periodic_under_substrate_lattice_translations():
    u = random_points(200)
    a1 = np.array([math.sqrt(3) * A, 0, 0])
    a2 = np.array([math.sqrt(3) / 2 * A, 1.5 * A, 0])
    U = P.energy_density(u, IP)
    for t in (a1, a2, a1 - a2, 3 * a2 - 2 * a1):
        np.testing.assert_allclose(P.energy_density(u + t, IP), U, rtol=1e-10, atol=1e-12)


def test_AB_is_the_minimum_with_minus_gamma0():
    assert P.energy_density(np.zeros(3), IP) == pytest.approx(-IP.gamma0_eV_per_nm2, rel=1e-14)
    _, grad, hess = P.evaluate(np.zeros(3), IP)
    assert np.max(np.abs(grad)) < 1e-12
    assert np.all(np.linalg.eigvalsh(hess) > 0)
    # no point of a dense sample of the cell and of separations is lower
    u = random_points(20000)
    assert P.energy_density(u, IP).min() >= -IP.gamma0_eV_per_nm2
    # AA and SP at contact: f = 4.5 and 0.5 (Sec 5.2.2), so U = -Gamma0 + U1e f
    assert P.energy_density([0, A, 0], IP) == pytest.approx(-IP.gamma0_eV_per_nm2 + 4.5 * IP.u1e_eV_per_nm2)
    assert P.energy_density([0, -A / 2, 0], IP) == pytest.approx(-IP.gamma0_eV_per_nm2 + 0.5 * IP.u1e_eV_per_nm2)


@pytest.mark.parametrize("theta, equivalent", [(0.0, "zigzag"), (120.0, "zigzag"), (60.0, "zigzag-mirrored"),
                                               (90.0, "armchair")])
def test_rotated_evaluation(theta, equivalent):
    """The ribbon-frame potential for a ribbon axis at theta from zigzag x.

    AB stacking has C3v, not C6, symmetry: 120 deg is the same zigzag direction,
    60 deg is a zigzag direction with the lateral axis mirrored (a 60-degree
    rotation about an AB site maps AB onto BA); 90 deg is armchair (axis along y).
    """
    pot = InterfacePotential(IP, theta)
    s = np.linspace(-2, 2, 41)
    u_rib = np.stack([s * A, 0.3 * s * A + 0.1 * A, 0.05 * np.cos(s)], -1)
    E, g, H = pot.evaluate(u_rib)
    if equivalent.startswith("zigzag"):
        mirror = np.diag([1.0, -1.0, 1.0]) if equivalent.endswith("mirrored") else np.eye(3)
        E0, g0, H0 = InterfacePotential(IP, 0.0).evaluate(u_rib @ mirror)
        np.testing.assert_allclose(E, E0, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(g, g0 @ mirror, rtol=1e-8, atol=1e-10)
        np.testing.assert_allclose(H, mirror @ H0 @ mirror, rtol=1e-8, atol=1e-8)
    else:
        # armchair: axial = +y, lateral = -x
        u_sub = np.stack([-u_rib[:, 1], u_rib[:, 0], u_rib[:, 2]], -1)
        np.testing.assert_allclose(E, P.energy_density(u_sub, IP), rtol=1e-12)
        _, gs, Hs = P.evaluate(u_sub, IP)
        np.testing.assert_allclose(g[:, 0], gs[:, 1], rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(g[:, 1], -gs[:, 0], rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(H[:, 0, 0], Hs[:, 1, 1], rtol=1e-10, atol=1e-10)
    # a 60-degree rotation is not a symmetry: the test above would notice a frame mix-up
    if theta == 60.0:
        assert np.max(np.abs(E - InterfacePotential(IP, 0.0).energy(u_rib))) > 1e-3 * IP.gamma0_eV_per_nm2
    # and in any frame the gradient/Hessian are the derivatives of the energy
    fd = central_difference(pot.energy, u_rib, 1e-6)
    np.testing.assert_allclose(fd, g, atol=1e-6 * np.abs(g).max())


def test_interface_params_reject_bad_values():
    with pytest.raises(ParameterError, match="beta"):
        InterfaceParams(beta=0.5)
    with pytest.raises(ParameterError, match="z0_nm"):
        InterfaceParams(z0_nm=-0.3)
    with pytest.raises(ParameterError, match="epsilon1_meV"):
        InterfaceParams(epsilon1_meV="x")


# --- the n-shell landscape ------------------------------------------------------------

#: an 8-shell potential with KC-like amplitudes (meV per atom; shells 2..8) and the third powers in use
IP8 = InterfaceParams(epsilon0_meV=36.7, epsilon1_meV=0.12, beta=26.0, z0_nm=0.3378, curvature0_meV=3.5,
                      anharmonicity0_meV=-2.0,
                      epsilon1_s16_meV=0.2, harmonics=8,
                      shell_s4_meV=[0.05, -0.3, -0.05, 0.04, 0.06, 0.01, 0.004],
                      shell_s10_meV=[-0.1, 0.2, 0.03, -0.02, -0.04, -0.006, -0.002],
                      shell_s16_meV=[0.03, -0.04, -0.01, 0.01, 0.01, 0.002, 0.001])


@pytest.mark.parametrize("ip", [IP, IP8], ids=["1 shell", "8 shells"])
def test_n_shell_derivatives_by_finite_differences(ip):
    u = random_points()
    U, grad, hess = P.evaluate(u, ip)
    fd = central_difference(lambda x: P.energy_density(x, ip), u, 1e-6)
    assert np.max(np.abs(fd - grad)) < 1e-7 * np.abs(grad).max()
    fd2 = central_difference(lambda x: P.evaluate(x, ip, order=1)[1], u, 1e-6)
    assert np.allclose(hess, np.swapaxes(hess, -1, -2))
    assert np.max(np.abs(fd2 - hess)) < 1e-6 * np.abs(hess).max()
    # the lower orders agree with the full evaluation
    np.testing.assert_allclose(P.evaluate(u, ip, order=0)[0], U, rtol=1e-13)
    np.testing.assert_allclose(P.evaluate(u, ip, order=1)[1], grad, rtol=1e-13)


def test_n_shell_periodic_and_C3v_about_AB():
    u = random_points(200)
    U = P.energy_density(u, IP8)
    for t in (np.array([math.sqrt(3) * A, 0, 0]), np.array([math.sqrt(3) / 2 * A, 1.5 * A, 0])):
        np.testing.assert_allclose(P.energy_density(u + t, IP8), U, rtol=1e-10, atol=1e-12)
    C3 = P.rotation(120.0)
    np.testing.assert_allclose(P.energy_density(u @ C3.T, IP8), U, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(P.energy_density(u * [-1, 1, 1], IP8), U, rtol=1e-10, atol=1e-12)
    # not C6: BA (u = (0, -a)) is a minimum too but AB -> BA is not a rotation of the landscape about AB
    assert abs(P.energy_density([0, 0.3 * A, 0], IP8) - P.energy_density([0, -0.3 * A, 0], IP8)) > 1e-4


def test_shells_vanish_at_AB_and_shell_one_is_eq_3():
    uz = np.linspace(-0.05, 0.3, 9)
    zero = np.zeros_like(uz)
    np.testing.assert_allclose(P.energy_density(np.stack([zero, zero, uz], -1), IP8), P.U0(uz, IP8), rtol=1e-13)
    f = P.shell_registry(*RNG.uniform(-3 * A, 3 * A, (2, 100)), 8, IP8)
    assert np.all(np.abs(P.shell_registry(0.0, 0.0, 8, IP8)) < 1e-13)
    x, y = RNG.uniform(-3 * A, 3 * A, (2, 100))
    np.testing.assert_allclose(P.shell_registry(x, y, 1, IP8)[..., 0], P.registry(x, y, IP8), atol=1e-13)
    assert f.shape == (100, 8)
    np.testing.assert_allclose(P.shell_norms(8), np.sqrt([1, 3, 4, 7, 9, 12, 13, 16]))
    # the energy is the sum over shells with their amplitudes
    uz = RNG.uniform(-0.02, 0.2, 100)
    fk = P.shell_registry(x, y, 8, IP8)
    expect = P.U0(uz, IP8) + (P.shell_amplitudes(uz, IP8) * fk).sum(-1)
    np.testing.assert_allclose(P.energy_density(np.stack([x, y, uz], -1), IP8), expect, rtol=1e-12, atol=1e-12)


def test_third_powers_keep_gamma0_and_z0_and_set_the_normal_stiffness():
    """curvature0 sets k_z (40 eps0 + 72 curvature0) / (A0 z0^2); anharmonicity0 leaves it as it is."""
    _, grad, hess = P.evaluate(np.zeros(3), IP8)
    assert P.energy_density(np.zeros(3), IP8) == pytest.approx(-IP8.gamma0_eV_per_nm2, rel=1e-13)
    assert abs(grad[2]) < 1e-10 * IP8.gamma0_eV_per_nm2 / IP8.z0_nm
    kz = (40 * IP8.epsilon0_meV + 72 * IP8.curvature0_meV) * 1e-3 / IP8.cell_area_nm2 / IP8.z0_nm**2
    assert hess[2, 2] == pytest.approx(kz, rel=1e-12)
    # the 0 / 60 degree (zigzag, lateral mirrored) equivalence holds for n shells too
    s = np.linspace(-2, 2, 41)
    u_rib = np.stack([s * A, 0.3 * s * A + 0.1 * A, 0.05 * np.cos(s)], -1)
    E60 = InterfacePotential(IP8, 60.0).energy(u_rib)
    np.testing.assert_allclose(E60, InterfacePotential(IP8, 0.0).energy(u_rib * [1, -1, 1]), rtol=1e-10, atol=1e-12)


# --- the stacking convention -------------------------------------------------------------

def test_start_stacking_rule():
    assert [P.start_stacking(t) for t in (0, 60, 90, 120, 180, -30)] == ["AB"] * 6
    assert [P.start_stacking(t) for t in (30, 45, 10, 150, 1e-3)] == ["BA"] * 5
    assert InterfacePotential(IP, 30.0).stacking == "BA"


@pytest.mark.parametrize("ip", [IP, IP8], ids=["1 shell", "8 shells"])
def test_chiral_30_is_armchair_90(ip):
    """30 deg starts in BA: its landscape is 90 deg's exactly (the frames differ by the C3 rotation)."""
    s = np.linspace(-3, 3, 61)
    u_rib = np.stack([s * A, 0.4 * np.sin(s) * A, 0.03 * np.cos(s)], -1)
    E30, g30, H30 = InterfacePotential(ip, 30.0).evaluate(u_rib)
    E90, g90, H90 = InterfacePotential(ip, 90.0).evaluate(u_rib)
    np.testing.assert_allclose(E30, E90, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(g30, g90, rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(H30, H90, rtol=1e-8, atol=1e-7)


@pytest.mark.parametrize("theta", [90.0, 30.0, 150.0, 210.0])
def test_axial_pull_at_armchair_passes_AA_BA_SP(theta):
    """Fig. 6's sequence for a +axial pull of an armchair ribbon: AB -> AA (a) -> BA (2a) -> SP (2.5a) -> AB (3a)."""
    pot = InterfacePotential(IP, theta)
    f = lambda t: (pot.energy([t * A, 0.0, 0.0]) + IP.gamma0_eV_per_nm2) / IP.u1e_eV_per_nm2  # noqa: E731
    assert [round(float(f(t)), 12) for t in (0.0, 1.0, 2.0, 2.5, 3.0)] == [0.0, 4.5, 0.0, 0.5, 0.0]
    # the other way (-axial) passes SP first: f(+0.75 a) = 2 + sqrt3, f(-0.75 a) = 2 - sqrt3
    assert f(0.75) == pytest.approx(2 + math.sqrt(3)) and f(-0.75) == pytest.approx(2 - math.sqrt(3))
