"""Sparse linear algebra for the path following: factorisation as the stability test, lowest eigenpair, and
the iterate-level algebra that reuses one factorisation over many Newton iterations.

``SparseAlgebra`` has the interface of :class:`continuum.banded.BandedAlgebra`, so
:func:`~continuum.solver.minimize` / :func:`~continuum.solver.step` run the plate unchanged.

* ``factor(H)``: SuperLU (``scipy.sparse.linalg.splu``) in symmetric mode -- a symmetric fill-reducing
  ordering (minimum degree on H + H^T) and diagonal pivots only (``diag_pivot_thresh = 0``).  Then
  ``L U = P H P^T`` is an LDL^T in disguise: diag(U) = D, and by Sylvester's law of inertia H is positive
  definite iff every pivot is positive.  That is the rod's Cholesky-succeeds test, at sparse cost.  A pivot
  that is not positive -> None; so is a factor whose row and column permutations differ (the inertia argument
  needs them equal; symmetric mode keeps them so, never observed otherwise).
* ``lowest(H)``: the smallest eigenvalue by shift-invert Lanczos (ARPACK ``eigsh``) about a shift sigma
  below the spectrum: sigma = -s where H + s I factors as positive definite (s grown by 4 from a tiny
  value, as the rod's ``lowest_eigenpair``), so the eigenvalue nearest sigma is lambda_min.
* ``iterates(model, factor)``: what :func:`~continuum.solver.minimize` runs on,
  :class:`ReusedFactorIterates` -- a modified Newton: the factorisation of an earlier iterate (or of an earlier
  accepted state) is kept and preconditions CG for the Newton solves (inexact Newton, quadratic forcing); a
  direction of negative curvature met by CG, or a negative Rayleigh quotient of LOBPCG's lowest mode
  (preconditioned by the same factorisation), proves an iterate unstable without a factorisation.
* stability where the path following accepts a point (converged, or the Newton-decrement stop):
  :func:`certify`, ~22 Lanczos steps on the pencil (H, M), M the kept factorisation's matrix, from a Gaussian
  start: "stable" when the lowest Ritz value is at least half the largest, which for a Hessian that is not
  positive definite needs one of two Lanczos estimates of a largest eigenvalue to be off by 1/4 relative --
  Kuczynski & Wozniakowski's bound for a random start makes that chance < CERT_FAIL = 1e-6 per test (the
  start is isotropic: every symmetry class is in it, the armchair's mirror-antisymmetric mode included);
  "unsure" (near a fold, or a factorisation far from this iterate) -> the exact LDL^T inertia, as before.  So
  factorisations happen only where CG needs more than its cap, after a long CG, or near instability.
  Exits along negative curvature happen where they did (a saddle is still refused before it could be
  accepted); what changes is the path between accepted points, by the CG's tolerance: the accepted states
  agree with factorising every iterate to the loose stop's tolerance (``tests/test_plate_linalg.py``).

Choice (measured on this 2-core machine shared with 4-6 other jobs, load 4-9; CPU times, SuperLU at the
100 x 100 nm sheet, 11 025 nodes, 32 762 unknowns: factorisation 0.8-0.9 s, one solve with its factors 15 ms):

* acceptance by the certificate (chosen): a smooth load step (2 Newton iterations, 6 CG iterations, one
  certificate of 22 Lanczos steps) CPU 28 ms, 47 ms, 0.26 s, 0.88 s, 4.6 s at 441, 1 225, 3 481, 11 025 and
  43 264 nodes, against 26 ms, 53 ms, 0.30 s, 1.38 s, 9.7 s with the exact inertia at each acceptance and 29 ms,
  90 ms, 0.55 s, 2.7 s, 25 s factorising every iterate (``benchmarks/bench_plate.py``, median of 3, load 3.7-5.0):
  growth N^1.16 (largest three sizes N^1.15; N log N would be N^1.12 / N^1.11) against N^1.33 (1.38) and
  N^1.49 (1.53).  Idle, with the batched element Hessians (``element``): 24 ms, 79 ms, 0.30 s, 1.00 s, 3.8 s
  wall, growth N^1.11 wall / N^1.15 CPU (docs/plate/README.md has the table).  Its parts: assembly N^1.03 (largest three 1.21), one triangular solve with the factors
  N^1.22 (1.33) -- the minimum-degree fill nnz(L + U) grows N^1.31 (1.28; 148k .. 61M, 117 .. 474 per unknown),
  faster than N log N over these sizes, and the solve is memory-bound -- and the factorisation N^1.52 (1.59),
  now only where the certificate is unsure (near a fold), after a long CG, or when CG stalls; a nested-dissection
  ordering (METIS by pymetis 2025.2, on the unknowns' graph) had 17 % less fill at 33k unknowns
  (nnz(L + U) / (N ln N) 26.3 against 31.7, growing alike: 20.2, 23.0, 26.3 at 3.6k, 10k, 33k) and no faster
  solves (15.6 against 16.5 ms): not adopted.  The whole b = L = 100 nm zigzag curve (42 steps, six slips, the
  same load steps, slips and metrics as before, forces within 0.016 nN): 9 min 00 s wall, CPU 388 s, load ~4
  (``gnrvdw run``), against 11 min 35 s, CPU 420 s at load 4.5-6.3 with the exact inertia at each acceptance;
  along it 37 certificates, 22 "stable", and 210 factorisations, nearly all around the slips (383 of the 432
  Newton iterations are in the 21 steps around them), about half the curve's CPU time: the slips still grow
  as the factorisation, N^1.5.  Allowing the CG more iterations there (CG_MAXITER 24, CG_REFACTOR 16) halved
  the factorisations to the first slip (58 -> 28) for 30 % more CG iterations and the same CPU time (104 s):
  not adopted.  With the plate's step control (``hold_step_after_retry`` in ``plan.solver_options``: no
  re-walked halvings after a retry or a slip) the curve takes 152 factorisations and 4 min 15 s wall on an
  idle machine (``benchmarks/bench_plate.py --curve-sizes``); what grows faster than N log N is then the number
  of Newton iterations, those of a soliton gliding inside the sheet (docs/plate/README.md);
* the exact inertia at each acceptance (the previous default, ``SparseAlgebra.certify = False``): its
  factorisation, N^1.5 for a 2D mesh, dominated the smooth step; factorising every iterate, the curve's first
  0.116 nm (19 steps, the first slip) took 226 factorisations for 79 Newton iterations, CPU 252 s, against 59
  and 173 s with a first version of the reuse;
* a block LOBPCG at acceptance (4-8 vectors, the last lowest mode and random ones) on the same pencil: 9-12
  iterations to 1e-3 at 33k unknowns, CPU 0.56-0.75 s, as much as the factorisation (the pencil's eigenvalues
  cluster near 1, which slows each Ritz vector) and with no bound on missing a mode: not adopted;
* pyamg (smoothed aggregation, 5.4) as the CG preconditioner: 20 iterations to 1e-8 at 3.6k and at 33k
  unknowns (O(N) indeed), but at 33k its setup costs 1.2 s and the 20 V-cycles 1.4 s -- 3x a SuperLU
  factorisation and solve -- and it gives no inertia; LOBPCG with it for the lowest mode 2.4 s against
  shift-invert Lanczos 1.7 s: not adopted (it might pay on much larger sheets; not measured);
* CHOLMOD (scikit-sparse 0.4 on SuiteSparse 5), measured before: 1.4-1.6 s per factorisation against
  SuperLU's 1.5-2.0 s, the same fill (L nnz 5.7e6 vs 5.3e6): not worth a compiled dependency; a geometric
  nested-dissection ordering of the grid (separators two node lines wide, as the bending stencil needs):
  0.74 s against minimum degree's 0.85 s, more fill and slower solves: not adopted; PARDISO (pypardiso on
  MKL's wheels) not tried: its wrapper factorises as unsymmetric, the inertia would need MKL's iparm by hand.
"""

from __future__ import annotations

import weakref

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import SolverError

_OPTS = dict(permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))


class SparseAlgebra:
    _last_shift = 0.0
    #: acceptance by the randomised certificate where it is sure (else, and if False, the exact inertia)
    certify = True

    @classmethod
    def iterates(cls, model, factor):
        """The iterate-level algebra of the path following (see :class:`ReusedFactorIterates`)."""
        return ReusedFactorIterates(model, factor, certify=cls.certify)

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

    @staticmethod
    def lowest(H, tol: float = 1e-8):
        lam, x, _ = _shift_invert_lowest(H, tol)
        return lam, x


def _shift_invert_lowest(H, tol: float = 1e-8):
    """(lambda_min, unit eigenvector, the positive definite factorisation of H + s I it used)."""
    n = H.shape[0]
    scale = max(float(abs(H).max()), 1e-300)
    # start from the last shift / 64 (consecutive iterates of a slip have similar spectra): each trial is a
    # factorisation, ~1 s on a 100 x 100 nm sheet; the eigenpair itself does not depend on the start
    s = max(1e-9 * scale, SparseAlgebra._last_shift / 64.0)
    for _ in range(80):
        lu = SparseAlgebra.factor(SparseAlgebra.shifted(H, s))
        if lu is not None:
            break
        s *= 4.0
    else:
        raise SolverError("could not shift the Hessian to positive definite")
    SparseAlgebra._last_shift = s
    op = spla.LinearOperator((n, n), matvec=lu.solve, dtype=float)
    v0 = np.ones(n) + np.linspace(0.0, 0.5, n)  # deterministic start, as the rod's
    try:
        _, vecs = spla.eigsh(H, k=1, sigma=-s, which="LM", OPinv=op, v0=v0, tol=tol, maxiter=2000)
    except spla.ArpackNoConvergence as exc:  # pragma: no cover
        if not len(exc.eigenvalues):
            raise SolverError("lowest eigenpair: ARPACK did not converge") from None
        vecs = exc.eigenvectors
    x = vecs[:, 0]
    x /= np.linalg.norm(x)
    return float(x @ (H @ x)), x, lu


# ----------------------------------------------------------------------------- iterates reusing a factorisation

#: a preconditioned CG that needs more iterations than this gives up and the iterate is factorised afresh;
#: after a CG of more than CG_REFACTOR iterations the next iterate is factorised without trying CG (in a slip the
#: Hessian drifts fast: CG takes ~6, 9, then 12+ iterations on the same factorisation)
CG_MAXITER = 12
CG_REFACTOR = 8
#: relative residual of a Newton solve: eta = min(ETA_MAX, ETA_G |g|) (|g| in eV/nm), at least CG_RTOL -- an
#: inexact Newton with quadratic forcing (|H p + g| <= ETA_G |g|^2): it keeps Newton's quadratic convergence,
#: and its last solve (|g| ~ 1e-3) is accurate to 1e-8 eV/nm, well below the stopping gradient
CG_RTOL = 1e-10
ETA_MAX = 1e-3
ETA_G = 1e-2
#: relative residual of a shifted (Levenberg-Marquardt) step away from a saddle: a descent direction suffices
ETA_SHIFTED = 1e-2
#: LOBPCG: residual |H x - theta x| / |H|_max of the lowest eigenpair, and its iteration limit
EIG_RTOL = 1e-7
EIG_MAXITER = 40

_CACHE = weakref.WeakKeyDictionary()  # model -> _Store (the factorisation kept between iterates and steps)


class _Store:
    """What survives one iterate: the last factorisation (a preconditioner), the lowest mode, statistics."""

    def __init__(self):
        self.pre = None            # factorisation of H_c + s_c I (positive definite) of some earlier iterate
        self.mode = None           # last lowest eigenvector (LOBPCG's warm start)
        self.prev_unstable = False # the previous iterate was shown not positive definite
        self.last_cg = 0           # iterations of the last CG on the kept factorisation
        self.rng = np.random.default_rng(2022)  # the certificates' start vectors (reproducible runs)
        self.counts = dict(factor=0, cg=0, cg_iter=0, lobpcg=0, lobpcg_iter=0, lanczos=0, certify=0, certified=0)


def stats(model) -> dict:
    """Counters of the factorisations and iterative solves done for ``model`` (benchmarks)."""
    return dict(_store(model).counts)


def _store(model) -> _Store:
    st = _CACHE.get(model)
    if st is None:
        st = _CACHE[model] = _Store()
    return st


def _dot(a, b) -> float:
    # not BLAS's ddot: a threaded OpenBLAS level-1 call on a loaded 2-core machine waits for its second thread
    # (3 ms instead of 15 us for 33k entries, measured), and CG makes three of them per iteration
    return float(np.einsum("i,i->", a, b))


def _pcg(A, b, M, rtol, maxiter):
    """Preconditioned CG for A x = b from x = 0: (x, iterations, status) with status "ok", "maxiter" or
    "negative" (a direction of non-positive curvature p.A p <= 0: A is not positive definite, for certain)."""
    x = np.zeros_like(b)
    r = b.copy()
    tol2 = rtol * rtol * _dot(b, b)
    if tol2 == 0.0:
        return x, 0, "ok"
    z = M(r)
    p = z.copy()
    rz = _dot(r, z)
    for k in range(1, maxiter + 1):
        Ap = A @ p
        pAp = _dot(p, Ap)
        if not pAp > 0.0:
            return None, k, "negative"
        a = rz / pAp
        x += a * p
        r -= a * Ap
        if _dot(r, r) <= tol2:
            return x, k, "ok"
        z = M(r)
        rz, rz_old = _dot(r, z), rz
        p = z + (rz / rz_old) * p
    return x, maxiter, "maxiter"


def _lobpcg1(H, x, M, tol, maxiter):
    """The lowest eigenpair of symmetric H by LOBPCG with one vector (Knyazev 2001): Rayleigh-Ritz on
    span{x, M r, p} each iteration, r = H x - theta x, p the previous step; stops at |r| <= tol.
    (theta, unit x, iterations).  Written out rather than scipy's ``lobpcg``: that one's n x 3 products go
    through threaded BLAS, 1.5 s of overhead per call at 10k unknowns on the loaded 2-core machine (measured)."""
    x = x / _dot(x, x) ** 0.5
    Hx = H @ x
    lam = _dot(x, Hx)
    p = Hp = None
    for k in range(maxiter + 1):
        r = Hx - lam * x
        if _dot(r, r) <= tol * tol or k == maxiter:
            return lam, x, k
        vs, hvs = [x], [Hx]
        w = M(r)
        for v, hv in ((w, None), (p, Hp)):
            if v is None:
                continue
            hv = H @ v if hv is None else hv
            n0 = _dot(v, v) ** 0.5
            for _ in range(2):  # Gram-Schmidt twice: orthogonal to round-off
                for u, hu in zip(vs, hvs):
                    c = _dot(u, v)
                    v, hv = v - c * u, hv - c * hu
            nv = _dot(v, v) ** 0.5
            if nv > 1e-10 * n0:  # else the direction is already in the basis
                vs.append(v / nv)
                hvs.append(hv / nv)
        G = np.array([[_dot(u, hv) for hv in hvs] for u in vs])
        theta, C = np.linalg.eigh(0.5 * (G + G.T))
        if len(vs) == 1:  # pragma: no cover - M r in span{x}: x is an eigenvector to round-off
            return lam, x, k
        c = C[:, 0]
        p = sum(ci * v for ci, v in zip(c[1:], vs[1:]))
        Hp = sum(ci * hv for ci, hv in zip(c[1:], hvs[1:]))
        x, Hx = c[0] * x + p, c[0] * Hx + Hp
        nx = _dot(x, x) ** 0.5
        x, Hx = x / nx, Hx / nx
        lam = _dot(x, Hx)
    return lam, x, maxiter


#: the randomised stability certificate at acceptance (:func:`certify`): the bound on its chance of calling a
#: Hessian that is not positive definite positive definite, per test
CERT_FAIL = 1e-6


def lanczos_steps(n: int, fail: float = CERT_FAIL) -> int:
    """Lanczos steps (the Krylov dimension) for a certificate on n unknowns: k + 1, k the least with
    2 * 1.648 sqrt(n) exp(-sqrt(1/4) (2k - 1)) <= fail.  Kuczynski & Wozniakowski (SIAM J. Matrix Anal. Appl. 13,
    1992) bound the chance that the Lanczos algorithm with the Krylov information [b, A b, .., A^k b] from a random
    start b (uniform on the sphere) underestimates the largest eigenvalue of an n x n positive semidefinite
    matrix by a relative error >= eps by 1.648 sqrt(n) exp(-sqrt(eps) (2k - 1)); :func:`certify` needs two such
    events not to happen, each with eps = 1/4.  The one extra step: k read as the products after b (the Krylov
    dimension k + 1), whichever way the paper counts."""
    return int(np.ceil(0.5 * (2.0 * np.log(2 * 1.648 * np.sqrt(n) / fail) + 1.0))) + 1


def certify(H, lu, k: int, rng) -> tuple[str, float, float]:
    """Is H positive definite?  k Lanczos steps on the pencil (H, M), M the positive definite matrix that ``lu``
    factorises, without factorising H.

    The pencil's eigenvalues mu are those of C = F^-1 H F^-T (M = F F^T), whose inertia is H's (Sylvester).
    Lanczos on C from y0 = g (g Gaussian: uniform direction) is CG on H x = F g preconditioned by M (its
    coefficients give the tridiagonal; 1 solve with ``lu`` and one product with H per step).  Verdicts:

    * "unstable": CG met p.H p <= 0 -- H is not positive definite, for certain;
    * "stable": the Ritz values satisfy theta_1 >= theta_k / 2.  If H is not positive definite (mu_1 <= 0)
      that needs, for the positive semidefinite  mu_n I - C  or  C - mu_1 I , a top Ritz value off by a relative
      1/4 or more (if theta_k >= mu_n / 2: theta_1 >= mu_n / 4, and the first one's relative error
      (theta_1 - mu_1) / (mu_n - mu_1) >= theta_1 / mu_n; else the second's (mu_n - theta_k) / (mu_n - mu_1)
      >= 1/4 when -mu_1 <= mu_n, and the first's >= 1/2 when not): with k = lanczos_steps(n), a chance below
      CERT_FAIL (exact arithmetic; the kept factorisation and H are fixed before g is drawn);
    * "unsure": neither -- the caller computes the exact inertia.
    Returns (verdict, theta_1, theta_k)."""
    # F = P^T L D^(1/2): SuperLU's symmetric mode gives U = D L^T and equal row and column permutations P
    r = (lu.L @ (np.sqrt(lu.U.diagonal()) * rng.standard_normal(H.shape[0])))[lu.perm_r]  # F g
    z = lu.solve(r)
    p = z.copy()
    rz = _dot(r, z)
    alphas, betas = [], []
    for _ in range(k):
        Hp = H @ p
        pHp = _dot(p, Hp)
        if not pHp > 0.0:
            return "unstable", -np.inf, np.nan
        a = rz / pHp
        alphas.append(a)
        if len(alphas) == k:
            break
        r = r - a * Hp
        z = lu.solve(r)
        rz, rz_old = _dot(r, z), rz
        if not rz > 0.0:
            # the Krylov space is invariant (to round-off; M = H, say): from a random start (components along
            # every eigenvector) its Ritz values are then all of C's distinct eigenvalues
            break
        betas.append(rz / rz_old)
        p = z + betas[-1] * p
    a, bt = np.array(alphas), np.array(betas[:len(alphas) - 1])
    diag = 1.0 / a
    diag[1:] += bt / a[:-1]
    theta = sla.eigvalsh_tridiagonal(diag, np.sqrt(bt) / a[:-1]) if len(a) > 1 else diag
    lo, hi = float(theta[0]), float(theta[-1])
    return ("stable" if lo >= 0.5 * hi else "unsure"), lo, hi


class ReusedFactorIterates:
    """:class:`continuum.banded.FactorEveryIterate`'s interface, factorising only when needed.

    * ``probably_stable()`` after a stable iterate: True without a test -- the Newton solve is a CG
      preconditioned by the kept factorisation, and a direction of negative curvature in it proves the iterate
      unstable (``newton`` -> None); after an unstable one: a negative Rayleigh quotient of LOBPCG's lowest
      mode proves it unstable again, else the iterate is factorised (exact).
    * ``stable()`` (acceptance: converged, or the Newton-decrement stop): the randomised certificate with the
      kept factorisation (:func:`certify`; failure chance < CERT_FAIL) where the last CG on it was short, the
      exact LDL^T inertia where the certificate is unsure, where that CG was long, or with ``certify=False``.
    * ``shifted_newton``: CG on H + sigma I with the kept factorisation; ``lowest``: LOBPCG with it.
    Whenever CG needs more than CG_MAXITER iterations (the kept factorisation is too far from this iterate),
    or the last CG needed more than CG_REFACTOR, the iterate is factorised afresh and that factorisation kept.
    """

    def __init__(self, model, factor, certify: bool = True):
        self.st = _store(model)
        self.factor = factor
        self.certify = certify
        self.H = None
        self.st.prev_unstable = False  # a minimisation starts from an accepted (stable) state or near one

    def set(self, H):
        if H is self.H:  # the same iterate again (an aborted minimisation's last one): what is known stays
            return
        if self.H is not None:
            self.st.prev_unstable = self.unstable
        self.H = H
        self.exact = None          # None: not factorised; False: not positive definite; else its factorisation
        self.unstable = False      # proven not positive definite
        self.eig = None            # (lambda, x) for this iterate

    # -- exact test
    def _factor(self):
        if self.exact is None:
            self.st.counts["factor"] += 1
            f = self.factor(self.H)
            self.exact = False if f is None else f
            if f is not None:
                self.st.pre, self.st.last_cg = f, 0
            else:
                self.unstable = True
        return self.exact

    def stable(self) -> bool:
        if self.unstable:
            return False
        if self.certify and self.exact is None and self._reuse():
            # the randomised certificate with the kept factorisation (a factorisation too far from this
            # iterate -- its last CG was long -- would leave it unsure: then factorise at once)
            c = self.st.counts
            c["certify"] += 1
            verdict, _, _ = certify(self.H, self.st.pre, lanczos_steps(self.H.shape[0]), self.st.rng)
            if verdict == "unstable":
                self.unstable = True
                return False
            if verdict == "stable":
                c["certified"] += 1
                return True
        return self._factor() is not False

    def probably_stable(self) -> bool:
        if self.unstable:
            return False
        if self.exact is not None or self.st.pre is None:
            return self.stable()
        if self.st.prev_unstable:
            lam, _ = self.lowest(exact_fallback=False)
            if lam is not None and lam < 0.0:
                return False   # a negative Rayleigh quotient: unstable for certain
            return self.stable()
        return True

    # -- solves
    def _precond(self):
        pre = self.st.pre
        return lambda r: pre.solve(r)

    def _cg(self, A, b, rtol):
        c = self.st.counts
        x, k, status = _pcg(A, b, self._precond(), rtol, CG_MAXITER)
        c["cg"] += 1
        c["cg_iter"] += k
        self.st.last_cg = k
        return x, status

    def _reuse(self) -> bool:
        return self.st.pre is not None and self.st.last_cg <= CG_REFACTOR

    def newton(self, g):
        if self.exact is None and self._reuse():
            gn = _dot(g, g) ** 0.5
            x, status = self._cg(self.H, -np.asarray(g, float), max(CG_RTOL, min(ETA_MAX, ETA_G * gn)))
            if status == "ok":
                return x
            if status == "negative":
                self.unstable = True
                return None
        f = self._factor()
        if f is False:
            return None
        return -f.solve(np.asarray(g, float))

    def shifted_newton(self, sigma, g):
        Hs = SparseAlgebra.shifted(self.H, sigma)
        if self._reuse():
            x, status = self._cg(Hs, -np.asarray(g, float), ETA_SHIFTED)
            if status == "ok":
                return x
        for s in (sigma, 11 * sigma):  # as the rod's: a second, larger shift if the first does not factor
            self.st.counts["factor"] += 1
            f = SparseAlgebra.factor(SparseAlgebra.shifted(self.H, s))
            if f is not None:
                self.st.pre, self.st.last_cg = f, 0
                return -f.solve(np.asarray(g, float))
        # sigma came from an eigenvalue that was not the lowest (LOBPCG converged to another pair): the exact
        # lowest one, and the shift the solver would have taken from it
        self.st.counts["lanczos"] += 1
        lam, x, _ = _shift_invert_lowest(self.H)
        self.eig, self.st.mode = (lam, x), x
        s = max(sigma, -lam * 1.5 + 1e-8 + 1e-3 * abs(lam))
        f = SparseAlgebra.factor(SparseAlgebra.shifted(self.H, s))
        if f is None:  # pragma: no cover - s > -lambda_min by construction
            raise SolverError("the shifted Hessian does not factor")
        self.st.pre, self.st.last_cg = f, 0
        return -f.solve(np.asarray(g, float))

    # -- lowest mode
    def lowest(self, exact_fallback: bool = True):
        if self.eig is not None:
            return self.eig
        st = self.st
        H = self.H
        n = H.shape[0]
        scale = max(float(abs(H).max()), 1e-300)
        if st.pre is not None:
            # warm start: the last lowest mode, plus a tenth of the rod's deterministic start vector, which has
            # components of every symmetry class (the last mode alone would keep LOBPCG in its class: on the
            # symmetric path of an armchair slide the unstable mode is the antisymmetric one)
            X = np.ones(n) + np.linspace(0.0, 0.5, n)
            X /= np.linalg.norm(X)
            if st.mode is not None:
                X = st.mode + 0.1 * X
            st.counts["lobpcg"] += 1
            lam, x, k = _lobpcg1(H, X, self._precond(), EIG_RTOL * scale, EIG_MAXITER)
            st.counts["lobpcg_iter"] += k
            res = _dot(H @ x - lam * x, H @ x - lam * x) ** 0.5
            # accepted if converged, and not contradicting a proof of instability (a non-lowest pair)
            if lam is not None and res <= 10 * EIG_RTOL * scale and (lam < 0.0 or not self.unstable):
                if lam < 0.0:
                    self.unstable = True
                self.eig = (lam, x)
                st.mode = x
                return self.eig
        if not exact_fallback:
            return None, None
        st.counts["lanczos"] += 1
        lam, x, st.pre = _shift_invert_lowest(H)
        st.last_cg = 0
        if lam < 0.0:
            self.unstable = True
        self.eig = (lam, x)
        st.mode = x
        return self.eig
