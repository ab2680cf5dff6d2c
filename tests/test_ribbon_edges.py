"""The rod's edge term (continuum.ribbon.edges): exact derivatives by finite differences, no change without it, and
the 1/b scaling of its share of the rigid-translation stiffness."""

import numpy as np
import pytest

from gnrvdw.continuum import InterfaceParams
from gnrvdw.continuum.errors import ParameterError
from gnrvdw.continuum.ribbon import RibbonModel, RibbonSpec
from gnrvdw.continuum.ribbon.edges import EdgeParams, EdgeStrip
from gnrvdw.fitting.bundled import BUNDLED_FITS
from gnrvdw.continuum.parameters import load_parameter_file

from test_ribbon_model import CASES, _assert_exact_derivatives

EDGES = EdgeParams((EdgeStrip(-1, 0.08, (0.003, 0.011, 0.006)), EdgeStrip(1, 0.05, (-0.002, 0.004, -0.007)),
                    EdgeStrip(1, 0.03, (0.0, -0.002, 0.001))), source="test")


def _spec(angle, fields, pres, *, edges=None, L=3.0, b=1.0, interface=None, seed=0):
    rng = np.random.default_rng(seed)
    nodes = np.sort(np.concatenate([[0.0, L], rng.uniform(0.05 * L, 0.95 * L, 9)]))
    kw = {} if interface is None else {"interface": interface}
    return RibbonSpec(L, b, nodes, angle, fields, pres, edges=edges, **kw), rng


@pytest.mark.parametrize("angle,fields,pres", CASES)
def test_edge_term_gradient_hessian_reaction_match_finite_differences(angle, fields, pres):
    spec, rng = _spec(angle, fields, pres, edges=EDGES)
    m = RibbonModel(spec)
    q = rng.normal(size=m.n_dofs) * 0.05
    end = np.array([0.03, 0.02, 0.04])
    _assert_exact_derivatives(m, q, end)
    # the edge term alone is not negligible at this state (the check above would pass trivially otherwise)
    Q = m.full(q, end)
    assert abs(m.edge_term.evaluate(Q, 0)[0]) > 1e-4


def test_edge_term_with_the_fitted_multi_shell_interface_has_exact_derivatives():
    interface, _ = load_parameter_file((BUNDLED_FITS / "interface_CC.KC-full_md") / "interface.toml")
    spec, rng = _spec(0.0, ("axial", "lateral", "normal"), ("axial",), edges=EDGES, interface=interface)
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
    want = sum(s.width_nm * (pot.energy(u + np.array(s.offset_nm)) - pot.energy(u)
                             - pot.energy(np.array(s.offset_nm)) + pot.energy(np.zeros(3))) for s in EDGES.strips)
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
