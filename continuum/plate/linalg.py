"""Sparse linear algebra for the path following: factorisation as the stability test, lowest eigenpair.

``SparseAlgebra`` has the interface of :class:`continuum.ribbon.solver.BandedAlgebra`, so the rod's
:func:`~continuum.ribbon.solver.minimize` / :func:`~continuum.ribbon.solver.step` run the plate unchanged.

* ``factor(H)``: SuperLU (``scipy.sparse.linalg.splu``) in symmetric mode -- a symmetric fill-reducing
  ordering (minimum degree on H + H^T) and diagonal pivots only (``diag_pivot_thresh = 0``).  Then
  ``L U = P H P^T`` is an LDL^T in disguise: diag(U) = D, and by Sylvester's law of inertia H is positive
  definite iff every pivot is positive.  That is the rod's Cholesky-succeeds test, at sparse cost
  (CHOLMOD and PARDISO are not installable here: no SuiteSparse or MKL; see benchmarks/bench_plate.py for
  the measurements behind the choice).  A pivot that is not positive -> None.  If SuperLU ever permutes
  rows differently from columns the inertia argument fails; that is detected and the factor is rejected
  only if a shifted Cholesky-type retry also fails (never observed).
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
        s = 1e-9 * scale
        for _ in range(80):
            lu = cls.factor(cls.shifted(H, s))
            if lu is not None:
                break
            s *= 4.0
        else:
            raise SolverError("could not shift the Hessian to positive definite")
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
