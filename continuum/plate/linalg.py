"""Sparse linear algebra for the path following: factorisation as the stability test, lowest eigenpair.

``SparseAlgebra`` has the interface of :class:`continuum.ribbon.solver.BandedAlgebra`, so the rod's
:func:`~continuum.ribbon.solver.minimize` / :func:`~continuum.ribbon.solver.step` run the plate unchanged.

* ``factor(H)``: SuperLU (``scipy.sparse.linalg.splu``) in symmetric mode -- a symmetric fill-reducing
  ordering (minimum degree on H + H^T) and diagonal pivots only (``diag_pivot_thresh = 0``).  Then
  ``L U = P H P^T`` is an LDL^T in disguise: diag(U) = D, and by Sylvester's law of inertia H is positive
  definite iff every pivot is positive.  That is the rod's Cholesky-succeeds test, at sparse cost.  A pivot
  that is not positive -> None; so is a factor whose row and column permutations differ (the inertia argument
  needs them equal; symmetric mode keeps them so, never observed otherwise).  CHOLMOD (scikit-sparse 0.4 on
  SuiteSparse 5) was measured on the 33k-dof Hessian of a 100 x 100 nm sheet: 1.4-1.6 s per factorisation
  against SuperLU's 1.5-2.0 s on the loaded 2-core machine, the same fill (L nnz 5.7e6 vs 5.3e6): not worth a
  compiled dependency; PARDISO (pypardiso) needs MKL, not available here.
* ``lowest(H)``: the smallest eigenvalue by shift-invert Lanczos (ARPACK ``eigsh``) about a shift sigma
  below the spectrum: sigma = -s where H + s I factors as positive definite (s grown by 4 from a tiny
  value, as the rod's ``lowest_eigenpair``), so the eigenvalue nearest sigma is lambda_min.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import SolverError

_OPTS = dict(permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))


class SparseAlgebra:
    _last_shift = 0.0
    @staticmethod
    def factor(H):
        try:
            lu = spla.splu(sp.csc_matrix(H), **_OPTS)
        except RuntimeError:  # exactly singular
            return None
        d = lu.U.diagonal()
        if not np.all(d > 0):
            return None
        if not np.array_equal(lu.perm_r, lu.perm_c):  # pragma: no cover - symmetric mode keeps them equal
            return None
        return lu

    @staticmethod
    def solve(lu, g):
        return lu.solve(np.asarray(g, float))

    @staticmethod
    def shifted(H, sigma):
        return (H + sigma * sp.identity(H.shape[0], format="csr")).tocsr()

    @staticmethod
    def solve_indefinite(H, g):
        return spla.spsolve(sp.csc_matrix(H), g)

    @classmethod
    def lowest(cls, H, tol: float = 1e-8):
        n = H.shape[0]
        scale = max(float(abs(H).max()), 1e-300)
        # start from the last shift / 64 (consecutive iterates of a slip have similar spectra): each trial is a
        # factorisation, ~1 s on a 100 x 100 nm sheet; the eigenpair itself does not depend on the start
        s = max(1e-9 * scale, cls._last_shift / 64.0)
        for _ in range(80):
            lu = cls.factor(cls.shifted(H, s))
            if lu is not None:
                break
            s *= 4.0
        else:
            raise SolverError("could not shift the Hessian to positive definite")
        SparseAlgebra._last_shift = s
        op = spla.LinearOperator((n, n), matvec=lu.solve, dtype=float)
        v0 = np.ones(n) + np.linspace(0.0, 0.5, n)  # deterministic start, as the rod's
        try:
            vals, vecs = spla.eigsh(H, k=1, sigma=-s, which="LM", OPinv=op, v0=v0, tol=tol, maxiter=2000)
        except spla.ArpackNoConvergence as exc:  # pragma: no cover
            if not len(exc.eigenvalues):
                raise SolverError("lowest eigenpair: ARPACK did not converge") from None
            vals, vecs = exc.eigenvalues, exc.eigenvectors
        x = vecs[:, 0]
        x /= np.linalg.norm(x)
        return float(x @ (H @ x)), x
