"""Linear algebra on the upper band storage (bw + 1, n) of a symmetric matrix: the rod's Hessian.

:class:`BandedAlgebra` is the path following's default algebra (:mod:`continuum.solver`; a model may carry
another one as ``model.algebra``, the plate's sparse :class:`continuum.plate.linalg.SparseAlgebra`), and
:class:`FactorEveryIterate` the iterate-level algebra it runs on when the algebra supplies none.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import LinAlgError, cho_solve_banded, cholesky_banded, solve_banded

from .errors import SolverError


def band_matvec(Hb: np.ndarray, x: np.ndarray) -> np.ndarray:
    """y = H x for H in upper band storage (bw+1, n)."""
    bw = Hb.shape[0] - 1
    y = Hb[bw] * x
    for k in range(1, bw + 1):
        a = Hb[bw - k, k:]  # H[i, i+k] for i = 0..n-k-1
        y[:-k] += a * x[k:]
        y[k:] += a * x[:-k]
    return y


def lowest_eigenpair(Hb: np.ndarray, tol: float = 1e-8, max_iter: int = 60):
    """Smallest eigenvalue and unit eigenvector of a banded symmetric H (upper storage), cheaply.

    ``eig_banded(select='i')`` forms an n x n transformation (O(n^2) memory and time), too slow on every
    indefinite Newton iterate of a long ribbon; instead: shifted inverse iteration with banded Cholesky,
    the shift sigma > -lambda_min found by trial factorisations and then tightened with the Rayleigh
    quotient.  Deterministic start vector.  Returns (lambda, v).
    """
    n = Hb.shape[1]
    scale = max(float(np.abs(Hb).max()), 1e-300)
    sigma = 1e-9 * scale
    for _ in range(80):
        Hs = Hb.copy()
        Hs[-1] += sigma
        c = _is_pd(Hs)
        if c is not None:
            break
        sigma *= 4.0
    else:
        raise SolverError("could not shift the Hessian to positive definite")
    x = np.ones(n) + np.linspace(0.0, 0.5, n)
    x /= np.linalg.norm(x)
    lam_old = np.inf
    for k in range(max_iter):
        y = cho_solve_banded((c, False), x, check_finite=False)
        x = y / np.linalg.norm(y)
        lam = float(x @ band_matvec(Hb, x))
        if abs(lam - lam_old) <= tol * scale and k > 2:
            break
        if k in (3, 10, 25):
            # tighten the shift toward -lambda (faster convergence); keep it positive definite
            trial = -lam + 1e-3 * abs(lam) + 1e-12 * scale
            if trial < sigma:
                Hs = Hb.copy()
                Hs[-1] += trial
                c2 = _is_pd(Hs)
                if c2 is not None:
                    c, sigma = c2, trial
        lam_old = lam
    return lam, x


def _lowest_eig(Hb):
    return lowest_eigenpair(Hb)


def _is_pd(Hb):
    try:
        return cholesky_banded(Hb, lower=False, check_finite=False)
    except LinAlgError:
        return None


class BandedAlgebra:
    """The linear algebra :func:`minimize` needs, on the rod's upper band storage.

    A model can carry another one as ``model.algebra`` (the plate's sparse matrices); the methods are:
    ``factor(H)`` -> a factorisation, or None when H is not positive definite (the stability test);
    ``solve(f, g)`` -> H^-1 g; ``shifted(H, sigma)`` -> H + sigma I (a copy); ``lowest(H)`` -> (lambda_min, unit
    eigenvector); ``solve_indefinite(H, g)`` (plain-Newton comparison mode only).
    """

    factor = staticmethod(_is_pd)
    lowest = staticmethod(_lowest_eig)

    @staticmethod
    def solve(f, g):
        return cho_solve_banded((f, False), g, check_finite=False)

    @staticmethod
    def shifted(H, sigma):
        Hs = H.copy()
        Hs[-1] += sigma
        return Hs

    @staticmethod
    def solve_indefinite(H, g):
        return _solve_indefinite(H, g)


class FactorEveryIterate:
    """The iterate-level algebra :func:`minimize` runs on: here every iterate is factorised (the rod's).

    ``set(H)`` takes a new iterate's Hessian; ``stable()`` is the exact stability test (H positive definite);
    ``probably_stable()`` decides between a Newton and a negative-curvature step and may be cheaper than exact
    (it is exact here); ``newton(g)`` -> -H^-1 g, or None when the solve found H not positive definite after
    all; ``lowest()`` -> (lambda_min, unit eigenvector); ``shifted_newton(sigma, g)`` -> -(H + sigma I)^-1 g for
    sigma > -lambda_min.  An algebra with an ``iterates(model, factor)`` method supplies its own (the plate's
    reuses factorisations across iterates, :mod:`continuum.plate.linalg`).
    """

    def __init__(self, alg, factor):
        self.alg, self.factor = alg, factor

    def set(self, H):
        self.H, self.f = H, self.factor(H)

    def stable(self) -> bool:
        return self.f is not None

    probably_stable = stable

    def newton(self, g):
        return -self.alg.solve(self.f, g)

    def lowest(self):
        return self.alg.lowest(self.H)

    def shifted_newton(self, sigma, g):
        alg = self.alg
        c2 = alg.factor(alg.shifted(self.H, sigma))
        if c2 is None:
            c2 = alg.factor(alg.shifted(self.H, 11 * sigma))
        return -alg.solve(c2, g)


def _solve_indefinite(Hb, g):
    """H^-1 g for an indefinite banded H (LU on the full band), for the plain-Newton comparison mode."""
    bw, n = Hb.shape[0] - 1, Hb.shape[1]
    ab = np.zeros((2 * bw + 1, n))
    ab[: bw + 1] = Hb
    for k in range(1, bw + 1):
        ab[bw + k, : n - k] = Hb[bw - k, k:]
    return solve_banded((bw, bw), ab, g, check_finite=False)


__all__ = ["band_matvec", "lowest_eigenpair", "BandedAlgebra", "FactorEveryIterate"]
