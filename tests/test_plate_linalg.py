"""The plate's path-following algebra that reuses factorisations (continuum.plate.linalg): CG with negative
curvature detection, the stability test and lowest mode against dense linear algebra, and the same accepted
states as factorising every iterate along a path through slips."""

import numpy as np
import pytest

from continuum.plate import SparseAlgebra, build, solver_options
from continuum.plate import linalg
from continuum.ribbon import Case, fields_for, solve_path


def _hessian():
    case = Case(8.0, 4.0, 0.0, "slide", 0.1)
    model, path, _ = build(case, fields_for(case)[0])
    return model, model.evaluate(np.zeros(model.n_dofs), path.end(0.03))[2]


def test_cg_solves_spd_systems_and_proves_indefiniteness():
    _, H = _hessian()
    lam = np.linalg.eigvalsh(H.toarray())
    lu = SparseAlgebra.factor(SparseAlgebra.shifted(H, 0.3 * lam[0]))  # a nearby matrix as preconditioner
    b = np.random.default_rng(0).normal(size=H.shape[0])
    x, k, status = linalg._pcg(H, b, lu.solve, 1e-10, 50)
    assert status == "ok" and np.linalg.norm(H @ x - b) <= 1e-10 * np.linalg.norm(b) and k < 20
    Hs = SparseAlgebra.shifted(H, -0.5 * (lam[0] + lam[1]))  # one negative eigenvalue
    assert linalg._pcg(Hs, b, lu.solve, 1e-10, 50)[2] == "negative"


@pytest.mark.parametrize("shift", [0.5, 1.5, 3.0])  # in units of the lowest gap: 0, 1 and 2 negative eigenvalues
def test_stability_and_lowest_mode_match_dense(shift):
    model, H = _hessian()
    lam = np.linalg.eigvalsh(H.toarray())
    Hs = SparseAlgebra.shifted(H, -(lam[0] + shift * (lam[1] - lam[0])) if shift > 1 else -shift * lam[0])
    exact = np.linalg.eigvalsh(Hs.toarray())
    its = SparseAlgebra.iterates(model, SparseAlgebra.factor)
    linalg._store(model).pre = SparseAlgebra.factor(H)  # kept from an earlier, stable iterate
    its.set(Hs)
    lo, v = its.lowest()
    assert lo == pytest.approx(exact[0], rel=1e-6, abs=1e-9 * abs(exact).max())
    assert np.linalg.norm(Hs @ v - lo * v) < 1e-5 * abs(exact).max()
    assert its.stable() == (exact[0] > 0)


def test_reusing_factorisations_gives_the_states_of_factorising_every_iterate():
    """A 10 x 10 nm zigzag slide through a slip: the same accepted states, slips and forces."""
    case = Case(10.0, 10.0, 0.0, "slide", 0.3)
    runs = {}
    for name, alg in (("reuse", SparseAlgebra), ("every", type("Every", (SparseAlgebra,), {"iterates": None}))):
        model, path, _ = build(case, fields_for(case)[0])
        model.algebra = alg
        runs[name] = (solve_path(model, path, solver_options(0.0175)), linalg.stats(model))
    a, b = runs["reuse"][0], runs["every"][0]
    assert sum(s.slip for s in b) >= 1
    assert [s.t for s in a] == pytest.approx([s.t for s in b], abs=1e-12)
    assert [s.slip for s in a] == [s.slip for s in b] and all(s.stable for s in a)
    fmax = max(abs(s.reaction[0]) for s in b)
    assert np.abs(np.array([s.reaction[0] for s in a]) - [s.reaction[0] for s in b]).max() < 1e-5 * fmax
    # and fewer factorisations than iterates (every iterate's would be one at least)
    assert runs["reuse"][1]["factor"] < sum(s.iterations for s in a)



def test_a_shift_from_a_non_lowest_eigenvalue_is_corrected_by_the_exact_lowest():
    model, H = _hessian()
    lam = np.linalg.eigvalsh(H.toarray())
    Hs = SparseAlgebra.shifted(H, -(lam[0] + 0.5 * (lam[1] - lam[0])))  # lowest eigenvalue -(lam1 - lam0) / 2
    low = -0.5 * (lam[1] - lam[0])
    its = SparseAlgebra.iterates(model, SparseAlgebra.factor)
    its.set(Hs)
    g = np.random.default_rng(1).normal(size=H.shape[0])
    p = its.shifted_newton(0.01 * abs(low), g)  # sigma and 11 sigma both below -lambda_min
    s = -1.5 * low + 1e-8 + 1e-3 * abs(low)
    assert np.linalg.norm(SparseAlgebra.shifted(Hs, s) @ p + g) < 1e-8 * np.linalg.norm(g)
    assert its.lowest()[0] == pytest.approx(low, rel=1e-6)
