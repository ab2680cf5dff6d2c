"""The discrete ribbon energy: finite-difference checks of gradient, Hessian and reactions; the fused
potential against continuum.potential; the flat AB reference; the banded eigen-solver; meshes."""

import numpy as np
import pytest
from scipy.linalg import eig_banded

from gnrvdw.continuum import InterfaceParams, MaterialParams
from gnrvdw.continuum.potential import InterfacePotential
from gnrvdw.continuum.banded import band_matvec, lowest_eigenpair
from gnrvdw.continuum.ribbon import RibbonModel, RibbonSpec, graded, uniform

CASES = [
    (0.0, ("axial", "lateral", "normal"), ("axial",)),
    (90.0, ("axial", "lateral", "normal"), ("axial", "lateral", "normal")),
    (37.0, ("axial", "normal"), ("normal",)),
    (45.0, ("axial", "lateral"), ("axial",)),
    (0.0, ("axial",), ("axial",)),
]


def _model(angle, fields, pres, seed=0, L=3.0):
    rng = np.random.default_rng(seed)
    nodes = np.sort(np.concatenate([[0.0, L], rng.uniform(0.05 * L, 0.95 * L, 9)]))  # non-uniform on purpose
    return RibbonModel(RibbonSpec(L, 1.0, nodes, angle, fields, pres)), rng


@pytest.mark.parametrize("angle,fields,pres", CASES)
def test_gradient_hessian_reaction_match_finite_differences(angle, fields, pres):
    m, rng = _model(angle, fields, pres)
    # large rotations in the axial-normal plane (normal displacements of ~L/3) where there is a normal field
    q = rng.normal(size=m.n_dofs) * 0.05
    if "normal" in fields:
        wi = m.red.reshape(-1, 3)[5:, 2]
        wi = wi[wi >= 0]
        q[wi] += np.linspace(0.2, 1.0, wi.size)
    end = np.array([0.03, 0.02, 1.1])
    _assert_exact_derivatives(m, q, end)


def _assert_exact_derivatives(m, q, end):
    """Gradient, Hessian and the grip's reactions against central finite differences of the energy."""
    E, g, Hb, reac = m.evaluate(q, end)
    H = m.hessian_dense(q, end)
    eps = 1e-6
    eye = np.eye(m.n_dofs)
    g_fd = np.array([(m.energy(q + eps * e, end) - m.energy(q - eps * e, end)) / (2 * eps) for e in eye])
    H_fd = np.array([(m.evaluate(q + eps * e, end, 1)[1] - m.evaluate(q - eps * e, end, 1)[1]) / (2 * eps) for e in eye])
    assert np.allclose(g, g_fd, rtol=1e-6, atol=1e-6 * np.abs(g).max())
    assert np.allclose(H, H_fd, rtol=1e-5, atol=1e-6 * np.abs(H).max())
    assert np.allclose(H, H.T)
    for c in m.pres_comp:  # the grip's force is dE/d(end value)
        de = np.zeros(3)
        de[c] = eps
        r_fd = (m.energy(q, end + de) - m.energy(q, end - de)) / (2 * eps)
        assert reac[c] == pytest.approx(r_fd, rel=1e-6, abs=1e-6 * np.abs(g).max())


def test_band_storage_is_the_hessian_band():
    m, rng = _model(0.0, ("axial", "lateral", "normal"), ("axial",))
    q = rng.normal(size=m.n_dofs) * 0.02
    H = m.hessian_dense(q, np.zeros(3))
    i, j = np.nonzero(H)
    assert np.abs(i - j).max() <= m.bw <= 8  # node-major ordering: half-bandwidth <= 3 * 3 - 1


@pytest.mark.parametrize("angle", [0.0, 90.0, 45.0, 13.0])
def test_fused_potential_equals_continuum_potential(angle):
    m, rng = _model(angle, ("axial", "lateral", "normal"), ("axial",))
    P = rng.normal(size=(40, 3)) * 0.2
    P[:, 2] = np.abs(P[:, 2]) - 0.1
    mine = m._potential(P, 2)
    ref = InterfacePotential(m.spec.interface, angle).evaluate(P, 2)
    for a, b in zip(mine, ref):
        assert np.allclose(a, b, rtol=1e-12, atol=1e-12 * np.abs(b).max())


def test_flat_ab_start_is_the_zero_of_energy_and_an_equilibrium():
    ip = InterfaceParams()
    m = RibbonModel(RibbonSpec(10.0, 1.0, uniform(10.0, 0.5), 0.0))
    E, g, _, reac = m.evaluate(np.zeros(m.n_dofs), np.zeros(3))
    assert E == pytest.approx(0.0, abs=1e-12)
    assert np.abs(g).max() < 1e-12 and np.abs(reac).max() < 1e-12
    # the reference itself is the adhesion energy -Gamma0 b L (U(0) = -Gamma0, Sec. 2.2)
    assert m.E_ref == pytest.approx(-ip.gamma0_eV_per_nm2 * 1.0 * 10.0, rel=1e-12)


def test_rigid_translation_by_a_lattice_period_costs_nothing():
    # zigzag: sqrt(3) a along x is a lattice vector -> same energy (Eq 3 periodicity)
    m = RibbonModel(RibbonSpec(10.0, 1.0, uniform(10.0, 0.5), 0.0, ("axial", "lateral", "normal"), ("axial",)))
    a = m.spec.interface.bond_nm
    Q = np.zeros((m.n_nodes, 3))
    Q[:, 0] = np.sqrt(3) * a
    assert m._energy_full(Q) == pytest.approx(0.0, abs=1e-10)
    # armchair ribbon: 3a along its axis
    m90 = RibbonModel(RibbonSpec(10.0, 1.0, uniform(10.0, 0.5), 90.0, ("axial", "lateral", "normal"), ("axial",)))
    Q[:, 0] = 3 * a
    assert m90._energy_full(Q) == pytest.approx(0.0, abs=1e-10)


def test_elastica_is_exact_for_a_rigid_rotation_and_a_circular_arc():
    mp = MaterialParams()
    L = 4.0
    n = 401
    s = np.linspace(0, L, n)
    m = RibbonModel(RibbonSpec(L, 1.0, s, 0.0, ("axial", "normal"), ("normal",)))
    # rigid rotation by 90 degrees about the tail: no stretch, no bending
    Q = np.zeros((n, 3))
    Q[:, 0] = -s
    Q[:, 2] = s
    P = m._pieces(Q, 0)
    assert P["seg"][0] == pytest.approx(0.0, abs=1e-20)
    assert P["turn"][0] == pytest.approx(0.0, abs=1e-20)
    # a quarter circle of radius R = 2L/pi: bending energy D b L / (2 R^2), inextensible up to O(h^2)
    R = 2 * L / np.pi
    phi = s / R
    Q[:, 0] = R * np.sin(phi) - s
    Q[:, 2] = R * (1 - np.cos(phi))
    P = m._pieces(Q, 0)
    # turning angles live at the n-2 interior nodes (dual length h each): the discrete arc is L - h long
    h = L / (n - 1)
    assert P["turn"][0] == pytest.approx(mp.bending_eV * 1.0 * (L - h) / (2 * R**2), rel=1e-5)
    assert P["seg"][0] < 1e-8


def test_lowest_eigenpair_matches_eig_banded():
    rng = np.random.default_rng(3)
    n, bw = 300, 8
    A = rng.normal(size=(n, n))
    A = np.triu(np.tril(A + A.T, bw), -bw) + np.diag(np.linspace(-2.0, 60.0, n))
    Hb = np.zeros((bw + 1, n))
    for k in range(bw + 1):
        off = bw - k
        j = np.arange(off, n)
        Hb[k, off:] = A[j - off, j]
    x = rng.normal(size=n)
    assert np.allclose(band_matvec(Hb, x), A @ x)
    lam, v = lowest_eigenpair(Hb)
    w, V = eig_banded(Hb, select="i", select_range=(0, 0))
    assert lam == pytest.approx(w[0], rel=1e-9)
    assert abs(abs(v @ V[:, 0]) - 1) < 1e-8


def test_graded_mesh_is_fine_at_the_pulled_end_and_grows_gently():
    nodes = graded(100.0, 1.0, 0.064, 90.0)
    h = np.diff(nodes)
    assert nodes[0] == 0.0 and nodes[-1] == pytest.approx(100.0)
    assert np.all(h > 0)
    assert h[nodes[1:] > 90.0 + 1e-9].max() <= 0.064 + 1e-12
    assert h.max() <= 1.0 + 1e-12
    ratios = np.maximum(h[1:] / h[:-1], h[:-1] / h[1:])
    assert ratios.max() < 1.3


@pytest.mark.parametrize("angle,fields,pres", [CASES[0], CASES[1], CASES[2]])
def test_rigid_grip_segment_derivatives_and_reaction_match_finite_differences(angle, fields, pres):
    """A rigid grip segment ties every node within grip_nm of the end to the end node; the energy stays exact."""
    L = 3.0
    nodes = np.linspace(0.0, L, 13)
    m = RibbonModel(RibbonSpec(L, 1.0, nodes, angle, fields, pres, grip_nm=0.6))
    assert list(m.grip_nodes) == [10, 11]  # s = 2.5, 2.75 (>= L - 0.6); the end node 12 carries them
    rng = np.random.default_rng(3)
    q = rng.normal(size=m.n_dofs) * 0.05
    end = np.array([0.03, 0.02, 0.4])
    Q = m.full(q, end)
    assert np.allclose(Q[10], Q[12]) and np.allclose(Q[11], Q[12])  # a rigid translation, no stretch or turn
    _assert_exact_derivatives(m, q, end)


@pytest.mark.parametrize("grip_nm", [0.25, 0.5])
def test_peel_with_a_rigid_flat_grip_has_the_guided_end_stiffness(grip_nm):
    """Linearised peel (Eq 10 with Eq 12) of a long ribbon whose last g nm are a rigid flat segment: the beam on the
    elastic foundation has a guided end (zero slope), K = k_z b lambda_z / (2 * 1/2) = k_z b lambda_z, plus the
    rigid segment's own foundation k_z b g: K_z = k_z b (g + lambda_z) (free end, Eq 14: 1/2 k_z b lambda_z)."""
    from gnrvdw.continuum import closed_form as cf
    from gnrvdw.continuum.case import Case
    from gnrvdw.continuum.plan import build
    from gnrvdw.continuum.solver import SolverOptions, minimize
    ip, mp = InterfaceParams(), MaterialParams()
    model, _, info = build(Case(8.0, 1.0, 0.0, "peel", 1.0, grip_nm=grip_nm))
    assert info["grip_nm"] == grip_nm and info["grip_nodes"] >= 3
    r = minimize(model, np.zeros(model.n_dofs), np.array([0.0, 0.0, 1e-5]), SolverOptions())
    kz = 40.0 * ip.gamma0_eV_per_nm2 / ip.z0_nm**2  # Eq 12
    lz = cf.lambda_z_nm(ip, mp)
    assert r.reaction[2] / 1e-5 == pytest.approx(kz * 1.0 * (grip_nm + lz), rel=0.01)


def test_rigid_grip_peel_stiffness_converges_with_the_mesh():
    """The junction with the rigid segment converges to the guided-end closed form (a dual cell that straddled the
    curvature jump left a k_z h / 2 error: -2.2 % at h = 0.015 nm).  Meshes whose nodes fall on the junction;
    observed errors -1.2 %, -0.33 %, -0.17 % at h = 0.1, 0.05, 0.025 nm."""
    from gnrvdw.continuum import closed_form as cf
    from gnrvdw.continuum.case import Case
    from gnrvdw.continuum.plan import build
    from gnrvdw.continuum.solver import SolverOptions, minimize
    ip, mp = InterfaceParams(), MaterialParams()
    exact = 40.0 * ip.gamma0_eV_per_nm2 / ip.z0_nm**2 * (0.5 + cf.lambda_z_nm(ip, mp))
    errors = []
    for h in (0.1, 0.05, 0.025):
        model, _, _ = build(Case(8.0, 1.0, 0.0, "peel", 1.0, grip_nm=0.5, mesh_nm=h))
        r = minimize(model, np.zeros(model.n_dofs), np.array([0.0, 0.0, 1e-5]), SolverOptions())
        errors.append(abs(r.reaction[2] / 1e-5 / exact - 1.0))
    assert errors[0] > errors[1] > errors[2] and errors[2] < 2.5e-3
