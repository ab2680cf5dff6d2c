"""The sparse linear algebra of the Newton minimiser (atomistic.newton.SparseFactor, shifted_factor), without
LAMMPS: the symmetric LU's test of positive definiteness is the matrix's spectrum, the shift it picks for an
indefinite matrix is the dense Cholesky rule's, and its solves are K + sigma I's."""

import numpy as np
import pytest
from scipy import sparse

from gnrvdw.atomistic.newton import DenseFactor, NewtonOptions, NotPositiveDefinite, SparseFactor, shifted_factor


def _banded(n: int, rng, soft: float) -> sparse.csr_matrix:
    """A symmetric sparse stiffness-like matrix: a chain of springs (bonds 30, second neighbours 3) in a random
    order of its coordinates, and an on-site term `soft` (negative: some directions unstable)."""
    k = sparse.diags([np.full(n - 1, -30.0), np.full(n - 2, -3.0)], [1, 2], shape=(n, n))
    k = k + k.T
    k = k - sparse.diags(np.asarray(k.sum(axis=1)).ravel())        # a spring network: rows sum to zero
    onsite = soft * np.ones(n) + 0.05 * rng.random(n)
    p = rng.permutation(n)
    return (k + sparse.diags(onsite)).tocsr()[p][:, p].tocsr()


def _dense_rule_sigma(K) -> float:
    """The shift ladder's first sigma with K + sigma I positive definite, by the spectrum (an eigenvalue
    decomposition: not a factorisation)."""
    scale = np.abs(K.diagonal()).max()
    lam = np.linalg.eigvalsh(K.toarray()).min()
    return next(s for s in (0.0, *(scale * 10.0 ** k for k in range(-4, 1))) if lam + s > 0)


def test_the_symmetric_lu_finds_positive_definiteness_as_the_spectrum_does():
    rng = np.random.default_rng(4)
    seen = set()
    for trial in range(40):
        n = int(rng.integers(5, 60))
        K = _banded(n, rng, float(rng.uniform(-0.5, 0.5)))
        pd = np.linalg.eigvalsh(K.toarray()).min() > 0
        seen.add(pd)
        try:
            SparseFactor(K)
            found = True
        except NotPositiveDefinite:
            found = False
        assert found == pd, (trial, n)
    assert seen == {True, False}
    # a zero pivot on the diagonal (an indefinite 2 x 2 block) and a singular matrix
    for M in (sparse.csr_matrix([[0.0, 1.0], [1.0, 0.0]]), sparse.csr_matrix(np.zeros((3, 3)))):
        with pytest.raises(NotPositiveDefinite):
            SparseFactor(M)


@pytest.mark.parametrize("soft", [0.1, -0.1, -0.8, -8.0])
def test_the_shift_is_the_dense_rules_sigma_and_solves_the_shifted_matrix(soft):
    rng = np.random.default_rng(5)
    K = _banded(200, rng, soft)
    expected = _dense_rule_sigma(K)
    assert (expected > 0) == (soft < 0)
    fs, sigma_s = shifted_factor(K, "sparse")
    fd, sigma_d = shifted_factor(K, "dense")
    assert isinstance(fs, SparseFactor) and isinstance(fd, DenseFactor)
    assert sigma_s == sigma_d == expected
    A = K.toarray() + sigma_s * np.eye(K.shape[0])
    r = rng.standard_normal((K.shape[0], 3))
    for f in (fs, fd):
        for rhs in (r[:, 0], r):                  # one vector and a block (the saddle check's preconditioner)
            x = f.solve(rhs)
            assert x.shape == rhs.shape
            assert np.abs(A @ x - rhs).max() <= 1e-9 * np.abs(A).max() * np.abs(x).max()


def test_a_matrix_no_shift_of_the_ladder_makes_definite_gives_no_factor():
    K = sparse.diags([1.0, -2.0, 1.0]).tocsr()      # the largest shift, max |diag| = 2, leaves a zero eigenvalue
    assert shifted_factor(K, "sparse") == (None, 0.0)
    assert shifted_factor(K, "dense") == (None, 0.0)



def test_an_unknown_linear_algebra_is_refused_with_the_allowed_ones():
    with pytest.raises(ValueError, match="'sparse', 'dense'"):
        NewtonOptions(linear_algebra="cholmod")
