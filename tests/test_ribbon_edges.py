"""The rod's edge term (continuum.ribbon.edges): exact derivatives by finite differences, no change without it, and
the 1/b scaling of its share of the rigid-translation stiffness."""

import hashlib

import numpy as np
import pytest

from gnrvdw.continuum import InterfaceParams
from gnrvdw.continuum.errors import ParameterError
from gnrvdw.continuum.ribbon import RibbonModel, RibbonSpec
from gnrvdw.continuum.potential import evaluate, star_vectors, sublattice_asymmetry
from gnrvdw.continuum.ribbon.edges import EdgeHarmonics, EdgeParams, EdgeStrip
from gnrvdw.fitting.bundled import BUNDLED_FITS
from gnrvdw.continuum.parameters import load_parameter_file

from test_ribbon_model import CASES, _assert_exact_derivatives

EDGES = EdgeParams((EdgeStrip(-1, 0.08, (0.003, 0.011, 0.006), 1), EdgeStrip(1, 0.05, (-0.002, 0.004, -0.007), -1),
                    EdgeStrip(1, 0.03, (0.0, -0.002, 0.001))), source="test")
_M = len(star_vectors(3)[0])
HARMONICS = EdgeHarmonics(3, tuple(np.linspace(-0.01, 0.008, _M)), tuple(np.linspace(0.006, -0.004, _M)), 0.02, -0.01)
EDGES_H = EdgeParams(EDGES.strips, HARMONICS, source="test")
FITTED = load_parameter_file(BUNDLED_FITS / "interface_CC.KC-full_md" / "interface.toml")[0]


def _spec(angle, fields, pres, *, edges=None, L=3.0, b=1.0, interface=None, seed=0):
    rng = np.random.default_rng(seed)
    nodes = np.sort(np.concatenate([[0.0, L], rng.uniform(0.05 * L, 0.95 * L, 9)]))
    kw = {} if interface is None else {"interface": interface}
    return RibbonSpec(L, b, nodes, angle, fields, pres, edges=edges, **kw), rng


@pytest.mark.parametrize("angle,fields,pres", CASES)
@pytest.mark.parametrize("which", ["strips", "harmonics", "both"])
def test_edge_term_gradient_hessian_reaction_match_finite_differences(angle, fields, pres, which):
    edges = {"strips": EDGES, "harmonics": EdgeParams(harmonics=HARMONICS), "both": EDGES_H}[which]
    spec, rng = _spec(angle, fields, pres, edges=edges, interface=FITTED if which == "both" else None)
    m = RibbonModel(spec)
    q = rng.normal(size=m.n_dofs) * 0.05
    end = np.array([0.03, 0.02, 0.04])
    _assert_exact_derivatives(m, q, end)
    # the edge term alone is not negligible at this state (the check above would pass trivially otherwise)
    Q = m.full(q, end)
    assert abs(m.edge_term.evaluate(Q, 0)[0]) > 1e-4


def test_edge_term_with_the_fitted_multi_shell_interface_has_exact_derivatives():
    interface, _ = load_parameter_file((BUNDLED_FITS / "interface_CC.KC-full_md") / "interface.toml")
    spec, rng = _spec(0.0, ("axial", "lateral", "normal"), ("axial",), edges=EDGES_H, interface=interface)
    m = RibbonModel(spec)
    _assert_exact_derivatives(m, rng.normal(size=m.n_dofs) * 0.03, np.array([0.05, 0.0, 0.0]))


@pytest.mark.parametrize("angle,fields,pres", CASES)
def test_without_edges_the_model_is_unchanged_bit_for_bit(angle, fields, pres):
    spec, rng = _spec(angle, fields, pres)
    m = RibbonModel(spec)
    q = rng.normal(size=m.n_dofs) * 0.05
    end = np.array([0.03, 0.02, 0.04])
    E, g, H, r = m.evaluate(q, end)
    assert m.edge_term is None
    assert [nm for nm, _ in m._terms] == ["seg"] + (["turn"] if m.use_bend else []) + \
        (["inpl"] if m.use_inplane else []) + ["el"]
    # the same model built again evaluates to the same bits (no state leaks from an edged model built in between)
    RibbonModel(_spec(angle, fields, pres, edges=EDGES)[0]).evaluate(q, end)
    E2, g2, H2, r2 = RibbonModel(spec).evaluate(q, end)
    assert E == E2 and np.array_equal(g, g2) and np.array_equal(H, H2) and np.array_equal(r, r2)


def test_edge_energy_is_the_strips_offset_bulk_energy_per_edge_length():
    """A rigid translation: E_edges = L sum_m l_m [U(u + d_m) - U(u)] (relative to the flat start)."""
    L = 4.0
    spec, _ = _spec(0.0, ("axial", "lateral", "normal"), ("axial",), edges=EDGES, L=L)
    m, m0 = RibbonModel(spec), RibbonModel(_spec(0.0, ("axial", "lateral", "normal"), ("axial",), L=L)[0])
    u = np.array([0.05, 0.02, 0.01])
    Q = np.tile(u, (m.n_nodes, 1))
    pot = m.pot

    def e(s, x):
        return pot.energy(x) + s.sublattice * pot.evaluate_asymmetry(x, 0)[0]

    want = sum(s.width_nm * (e(s, u + np.array(s.offset_nm)) - e(s, u) - e(s, np.array(s.offset_nm)) + e(s, np.zeros(3)))
               for s in EDGES.strips)
    got = m._energy_full(Q) - m0._energy_full(Q)
    assert got == pytest.approx(L * want, rel=1e-12)


def _rigid_axial_stiffness(m):
    """d2E/du2 of a rigid axial translation about the flat start: 1^T H 1 over the axial dofs (no grip held)."""
    H = m.hessian_dense(np.zeros(m.n_dofs), np.zeros(3))
    ax = m.red.reshape(-1, 3)[:, 0]
    ax = np.unique(ax[ax >= 0])
    return H[np.ix_(ax, ax)].sum()


def test_edge_share_of_rigid_translation_stiffness_falls_as_one_over_width():
    edges = EdgeParams((EdgeStrip(-1, 0.1, (0.0, 0.007, 0.005)), EdgeStrip(1, 0.1, (0.0, 0.007, -0.007))))
    share = []
    for b in (1.0, 2.0, 4.0):
        nodes = np.linspace(0.0, 5.0, 11)
        kw = dict(fields=("axial", "lateral", "normal"), prescribed=())
        k0 = _rigid_axial_stiffness(RibbonModel(RibbonSpec(5.0, b, nodes, **kw)))
        k1 = _rigid_axial_stiffness(RibbonModel(RibbonSpec(5.0, b, nodes, edges=edges, **kw)))
        share.append((k1 - k0) / k0)
    share = np.array(share)
    assert abs(share[0]) > 1e-3
    assert share * np.array([1.0, 2.0, 4.0]) == pytest.approx(np.full(3, share[0]), rel=1e-9)


def test_edge_parameters_are_checked():
    with pytest.raises(ParameterError):
        EdgeStrip(0, 0.1, (0.0, 0.0, 0.0))
    with pytest.raises(ParameterError):
        EdgeStrip(1, 0.1, (0.0, 0.0))
    with pytest.raises(ParameterError):
        EdgeParams(())
    with pytest.raises(ParameterError):
        EdgeHarmonics(2, (0.0,), (0.0,))



def test_harmonic_edge_energy_has_exact_derivatives_and_vanishes_off_the_substrate():
    interface, _ = load_parameter_file(BUNDLED_FITS / "interface_CC.KC-full_md" / "interface.toml")
    u = np.random.default_rng(5).normal(size=(7, 3)) * 0.05
    E, g, H = HARMONICS.evaluate(u, interface)
    eps = 1e-6
    g_fd = np.stack([(HARMONICS.evaluate(u + eps * e, interface, 0)[0] - HARMONICS.evaluate(u - eps * e, interface, 0)[0])
                     / (2 * eps) for e in np.eye(3)], axis=-1)
    H_fd = np.stack([(HARMONICS.evaluate(u + eps * e, interface, 1)[1] - HARMONICS.evaluate(u - eps * e, interface, 1)[1])
                     / (2 * eps) for e in np.eye(3)], axis=-1)
    assert np.allclose(g, g_fd, rtol=1e-6, atol=1e-7 * np.abs(g).max())
    assert np.allclose(H, H_fd, rtol=1e-5, atol=1e-6 * np.abs(H).max())
    far = HARMONICS.evaluate(np.array([0.03, 0.01, 5.0]), interface, 0)[0]
    assert abs(far) < 1e-3 * abs(HARMONICS.evaluate(np.zeros(3), interface, 0)[0])


def test_sublattice_asymmetry_has_exact_derivatives_and_the_site_energies_of_the_stackings():
    interface, _ = load_parameter_file(BUNDLED_FITS / "interface_CC.KC-full_md" / "interface.toml")
    for p in (InterfaceParams(), interface):
        u = np.random.default_rng(3).normal(size=(6, 3)) * 0.05
        _, g, H = sublattice_asymmetry(u, p)
        eps = 1e-6
        g_fd = np.stack([(sublattice_asymmetry(u + eps * e, p, 0)[0] - sublattice_asymmetry(u - eps * e, p, 0)[0])
                         / (2 * eps) for e in np.eye(3)], axis=-1)
        H_fd = np.stack([(sublattice_asymmetry(u + eps * e, p, 1)[1] - sublattice_asymmetry(u - eps * e, p, 1)[1])
                         / (2 * eps) for e in np.eye(3)], axis=-1)
        assert np.allclose(g, g_fd, rtol=1e-6, atol=1e-7 * np.abs(g).max())
        assert np.allclose(H, H_fd, rtol=1e-5, atol=1e-6 * np.abs(H).max())
        a = p.bond_nm
        AB, AA, SP = np.zeros(3), np.array([0.0, a, 0.0]), np.array([0.0, -0.5 * a, 0.0])
        # AA and SP: both sublattices sit alike (over atoms; at bridge points), so Ũ = 0
        assert abs(sublattice_asymmetry(AA, p, 0)[0]) < 1e-12 and abs(sublattice_asymmetry(SP, p, 0)[0]) < 1e-12
        # AB: the carbon over a substrate atom has the site energy of an AA carbon
        assert evaluate(AB, p, 0)[0] - sublattice_asymmetry(AB, p, 0)[0] == pytest.approx(evaluate(AA, p, 0)[0], rel=1e-12)


#: E and a digest of (g, H band, reaction) computed by the code before the edge term existed (commit 516f747), for
#: three models; without edges the model must give the same bits
_BEFORE_EDGES = [(485.61354752598777, "01aeb676f32a2511"), (449.17189501546966, "8f401b50a1bdb57a"),
                 (76.66965746430661, "43da526f1e060c18")]


def test_without_edges_the_numbers_are_those_before_the_edge_term():
    cases = ((0.0, ("axial", "lateral", "normal"), ("axial",), None),
             (90.0, ("axial", "lateral", "normal"), ("axial", "lateral", "normal"), FITTED),
             (37.0, ("axial", "normal"), ("normal",), FITTED))
    for (angle, fields, pres, interface), (E_ref, digest) in zip(cases, _BEFORE_EDGES):
        nodes = np.linspace(0.0, 3.0, 11) ** 1.1 / 3.0 ** 0.1
        kw = {} if interface is None else {"interface": interface}
        m = RibbonModel(RibbonSpec(3.0, 1.0, nodes, angle, fields, pres, **kw))
        q = np.sin(np.arange(m.n_dofs) * 0.7) * 0.05
        E, g, H, r = m.evaluate(q, np.array([0.03, 0.02, 0.04]))
        assert float(E) == E_ref
        assert hashlib.sha256(np.concatenate([g, H.ravel(), r]).tobytes()).hexdigest()[:16] == digest
