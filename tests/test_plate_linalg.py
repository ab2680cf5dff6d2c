"""The plate's path-following algebra that reuses factorisations (continuum.plate.linalg): CG with negative
curvature detection, the stability test and lowest mode against dense linear algebra, the randomised stability
certificate against a hidden negative mode of the other mirror class, and the same accepted states as factorising
every iterate along paths through slips (zigzag, and the armchair's mirror-antisymmetric exit), and the step
control that holds the step after a retry."""

import dataclasses

import numpy as np
import pytest

import scipy.linalg as sla
import scipy.sparse as sp

from gnrvdw.continuum.plate import Grid, PlateModel, PlateSpec, SparseAlgebra, build, solver_options
from gnrvdw.continuum.plate import linalg
from gnrvdw.continuum.case import Case
from gnrvdw.continuum.ribbon import fields_for
from gnrvdw.continuum.solver import LoadPath, init_path, solve_path, step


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
@pytest.mark.slow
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


def _zigzag_10nm():
    case = Case(10.0, 10.0, 0.0, "slide", 0.3)
    model, path, _ = build(case, fields_for(case)[0])
    return model, path


def _armchair_8x6nm():
    # the straight (mirror-symmetric) armchair path that loses stability to a mode antisymmetric about the pulling
    # axis (tests/test_plate.py): its first slip leaves the symmetric subspace
    return PlateModel(PlateSpec(Grid(8.0, 6.0, 8, 6), 90.0)), LoadPath("axial", 0.1)


@pytest.mark.parametrize("sheet", [_zigzag_10nm, _armchair_8x6nm])
@pytest.mark.slow
def test_reusing_factorisations_gives_the_states_of_factorising_every_iterate(sheet):
    """Slides through slips: the same accepted states, slips and forces as factorising every iterate (which takes
    every stability verdict from the exact inertia), with acceptances certified without a factorisation."""
    runs = {}
    for name, alg in (("reuse", SparseAlgebra), ("every", type("Every", (SparseAlgebra,), {"iterates": None}))):
        model, path = sheet()
        model.algebra = alg
        runs[name] = (solve_path(model, path, solver_options(0.0175)), linalg.stats(model))
    a, b = runs["reuse"][0], runs["every"][0]
    assert sum(s.slip for s in b) >= 1
    assert [s.t for s in a] == pytest.approx([s.t for s in b], abs=1e-12)
    assert [s.slip for s in a] == [s.slip for s in b] and all(s.stable for s in a)
    fmax = max(abs(s.reaction[0]) for s in b)
    # most points are accepted by the loose stop (|g| up to gtol_loose = 1e-3 eV/nm, decrement < etol): its grip
    # force is good to ~sqrt(2 k etol) (solver._corrugation_scale), 4e-4 of the peak here, and which iterate it
    # takes depends on the CG's path; measured 8e-6 (exact inertia at every acceptance), 1.8e-5 (certificates)
    assert np.abs(np.array([s.reaction[0] for s in a]) - [s.reaction[0] for s in b]).max() < 3e-5 * fmax
    # fewer factorisations than iterates (every iterate's would be one at least), certificates used
    counts = runs["reuse"][1]
    assert counts["factor"] < sum(s.iterations for s in a) and counts["certified"] >= 1


def _mirror_classes(model, H):
    """Dense eigenpairs of H split by the mirror y -> -y of a symmetric sheet: (lam, vecs, antisymmetric?)."""
    g = model.grid
    idx = np.arange(g.n_nodes)
    image = g.node(idx // (g.ny + 1), g.ny - idx % (g.ny + 1))
    lam, V = np.linalg.eigh(H.toarray())
    anti = []
    for v in V.T:
        D = model.full(v, np.zeros(3))
        M = D[image] * [1.0, -1.0, 1.0]
        anti.append(np.linalg.norm(D + M) < np.linalg.norm(D - M))
    return lam, V, np.array(anti)


def test_certificate_refuses_a_negative_mode_of_the_other_mirror_class():
    """A mirror-symmetric state whose lowest antisymmetric mode is made slightly negative (a rank-one shift), the
    symmetric modes untouched and the last lowest mode kept symmetric: the certificate, with the factorisation of
    a nearby stable state, never calls it stable (50 random starts), certifies the stable states, and the exit's
    lowest mode is the antisymmetric one."""
    model, path = _armchair_8x6nm()
    opts = solver_options(0.0175)
    st = init_path(model, path, opts)
    st1 = step(model, path, st, opts)
    H0 = model.evaluate(st.q, path.end(st.t))[2]
    H = model.evaluate(st1.q, path.end(st1.t))[2]
    lam, V, anti = _mirror_classes(model, H)
    assert anti.any() and (~anti).any()
    ia, is_ = np.flatnonzero(anti)[0], np.flatnonzero(~anti)[0]
    va = V[:, ia]
    for frac in (1e-1, 1e-3):  # the antisymmetric eigenvalue -> -frac x its value
        Hs = sp.csr_matrix(H.toarray() - (1 + frac) * lam[ia] * np.outer(va, va))
        assert sla.eigvalsh(Hs.toarray())[0] == pytest.approx(-frac * lam[ia], rel=1e-6)
        lu = SparseAlgebra.factor(H0)  # the kept factorisation: the previous accepted state's
        k = linalg.lanczos_steps(H.shape[0])
        rng = np.random.default_rng(0)
        verdicts = [linalg.certify(Hs, lu, k, rng)[0] for _ in range(50)]
        assert "stable" not in verdicts
        assert [linalg.certify(H, lu, k, rng)[0] for _ in range(5)] == ["stable"] * 5
        # through the path following's iterate: stable() refuses, lowest() finds the antisymmetric mode although
        # its warm start is the symmetric one
        its = SparseAlgebra.iterates(model, SparseAlgebra.factor)
        store = linalg._store(model)
        store.pre, store.last_cg, store.mode = lu, 0, V[:, is_]
        its.set(Hs)
        assert not its.stable()
        lo, v = its.lowest()
        assert lo == pytest.approx(-frac * lam[ia], rel=1e-5) and abs(v @ va) > 1 - 1e-6


def test_lanczos_steps_meet_the_stated_failure_bound():
    for n in (100, 3572, 32762, 131_000):
        k = linalg.lanczos_steps(n) - 1  # the Krylov dimension k + 1 (one step more than the bound's k)
        bound = lambda k: 2 * 1.648 * np.sqrt(n) * np.exp(-0.5 * (2 * k - 1))  # noqa: E731
        assert bound(k) <= linalg.CERT_FAIL < bound(k - 1)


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


@pytest.mark.slow
def test_holding_the_step_after_a_retry_keeps_slips_and_forces_for_fewer_factorisations():
    """The plate's step control (``SolverOptions.hold_step_after_retry``, on in ``solver_options``): after a step
    that had to be retried smaller, or a slip, the next step first tries the size that was accepted, not twice it
    (or the requested step).  On an armchair slide through four slips: the same slip loads, the same grip force at
    every load both runs reach (to the loose stop's tolerance, as above), and fewer factorisations -- the aborted
    trials it saves are where they happen, around the slips."""
    runs = {}
    for hold in (False, True):
        case = Case(20.0, 4.0, 90.0, "slide", 0.3)
        model, path, _ = build(case, fields_for(case)[0])
        opts = dataclasses.replace(solver_options(0.0175), hold_step_after_retry=hold)
        runs[hold] = (solve_path(model, path, opts), linalg.stats(model)["factor"])
    assert solver_options(0.0175).hold_step_after_retry
    old, new = runs[False][0], runs[True][0]
    slips = [s.t for s in old if s.slip]
    assert len(slips) >= 3 and [s.t for s in new if s.slip] == pytest.approx(slips, abs=1e-12)
    force_old = {round(s.t, 9): s.reaction[0] for s in old}
    common = [(force_old[round(s.t, 9)], s.reaction[0]) for s in new if round(s.t, 9) in force_old]
    assert len(common) >= 0.8 * len(old)
    fmax = max(abs(f) for f in force_old.values())
    assert max(abs(a - b) for a, b in common) < 3e-5 * fmax
    assert runs[True][1] < runs[False][1]
