"""Preconditioned quasi-Newton minimisation of a ribbon load step, LAMMPS evaluating energy and forces.

The substrate is rigid (fix setforce 0), so the unknowns are the ribbon's free coordinates: every free atom's
components that no fix holds, plus one rigid translation per free component of the grip (fix aveforce moves the
grip as one body).  These are the generalised coordinates q of :class:`Dofs`: positions x = x0 + T q, and the
generalised force g = T^T f is minus the energy's gradient in q (the energy is LAMMPS's potential energy; the
forces its exact derivatives).

Why: LAMMPS's conjugate gradients (no preconditioner) need 50-250 iterations per load step on a 5 nm ribbon,
because the soft modes -- the ribbon's uniform stretch against its sliding over a weak corrugation -- are three
orders of magnitude softer than a bond.  The stiffness matrix K = dT^T(-f)/dq (the energy's Hessian) resolves
them: with K (or a K from a nearby load step) as the preconditioner of L-BFGS, a step from the load path's
predictor converges in a few force calls.

K by finite differences of the forces with a colouring (Curtis-Powell-Reid): the energy couples atoms only within
a range R -- REBO within a few bonds (bond order, conjugation, dihedrals), KC's ribbon part through the normals of
the ribbon atoms (their three neighbours; the substrate is rigid, so its atoms are not unknowns) -- so atoms farther
apart than 2 R can be displaced in the same call, and a row atom's force change is the column of the one displaced
atom within R of it.  The rigid grip translations couple to every atom near the grip: each is its own column, and
its row follows from K's symmetry.  :func:`fd_stiffness` with ``distance_A = inf`` is the dense finite-difference
matrix the colouring is checked against (tests/test_newton.py).

K is kept sparse (the colouring's pattern: 35-46 non-zeros a row) and factorised sparse (:class:`SparseFactor`,
SuperLU with a symmetric ordering), so the minimiser's memory grows as the number of coordinates n, not n^2 (a
dense K of the L = 150 nm ribbon alone is 3.9 GB); where K is not positive definite the factor of K + sigma I
(:func:`shifted_factor`).  benchmarks/bench_newton_sparse.py measures both against n.

This module imports numpy and scipy only; the LAMMPS side is a callable ``evaluate(x_A) -> (energy_eV, f_eV_per_A)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import sparse
from scipy.linalg import LinAlgError, cho_factor, cho_solve
from scipy.sparse.linalg import splu
from scipy.spatial import cKDTree
from threadpoolctl import threadpool_limits


@dataclass
class Dofs:
    """Generalised coordinates of the ribbon: individual (atom, component) pairs, then rigid group translations.

    atom, comp: (n_ind,) the atom index and Cartesian component of each individual coordinate;
    groups: (atom indices, component) of each rigid translation (the grip's components under fix aveforce).
    """

    atom: np.ndarray
    comp: np.ndarray
    groups: list = field(default_factory=list)

    @property
    def n(self) -> int:
        return len(self.atom) + len(self.groups)

    def apply(self, x: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """x + T dq (x: (n_atoms, 3), a copy)."""
        y = x.copy()
        n_ind = len(self.atom)
        y[self.atom, self.comp] += dq[:n_ind]
        for j, (idx, c) in enumerate(self.groups):
            y[idx, c] += dq[n_ind + j]
        return y

    def force(self, f: np.ndarray) -> np.ndarray:
        """T^T f: the generalised force (a group's is the sum over its atoms: fix aveforce leaves each the mean)."""
        g = np.empty(self.n)
        n_ind = len(self.atom)
        g[:n_ind] = f[self.atom, self.comp]
        for j, (idx, c) in enumerate(self.groups):
            g[n_ind + j] = f[idx, c].sum()
        return g

    def largest_move_A(self, dq: np.ndarray) -> float:
        """The largest per-atom displacement |T dq| (Angstrom)."""
        n_ind = len(self.atom)
        d = np.zeros((int(self.atom.max()) + 1 if n_ind else 1, 3))
        d[self.atom, self.comp] = dq[:n_ind]
        m = float(np.sqrt((d ** 2).sum(axis=1)).max()) if n_ind else 0.0
        return max([m] + [abs(float(v)) for v in dq[n_ind:]]) if self.groups else m


def colour_atoms(positions_A: np.ndarray, distance_A: float) -> np.ndarray:
    """Greedy colouring: atoms closer than distance_A get different colours (inf: every atom its own)."""
    n = len(positions_A)
    if not math.isfinite(distance_A):
        return np.arange(n)
    tree = cKDTree(positions_A)
    colour = np.full(n, -1)
    for i in range(n):
        used = {int(colour[j]) for j in tree.query_ball_point(positions_A[i], distance_A) if colour[j] >= 0}
        c = 0
        while c in used:
            c += 1
        colour[i] = c
    return colour


def fd_stiffness(evaluate, x0_A: np.ndarray, f0: np.ndarray, dofs: Dofs, distance_A: float,
                 h_A: float = 1e-3) -> tuple[sparse.csr_matrix, int]:
    """The stiffness K = -dg/dq at x0 (sparse CSR (n, n), symmetrised) by forward differences of the forces, the
    atoms coloured so that atoms closer than ``distance_A`` (twice the coupling range) are displaced in different
    calls.  K holds only the colouring's pattern -- each row atom's couplings to the atoms within distance_A / 2,
    and the grip translations' full rows and columns -- so its memory grows as n, not n^2 (distance_A = inf: every
    entry, the dense finite-difference matrix as a CSR).

    f0: the forces at x0.  Returns (K eV/A^2, force calls)."""
    n_ind = len(dofs.atom)
    g0 = dofs.force(f0)
    atoms = np.unique(dofs.atom)
    pos = x0_A[atoms]
    colour = colour_atoms(pos, distance_A)
    n_col = int(colour.max()) + 1 if len(atoms) else 0
    dense = not math.isfinite(distance_A)
    # owner[c, b]: the atom (index into atoms) of colour c within distance/2 of atom b, -1 if none (unique: two
    # atoms of one colour are >= distance apart); dense: every atom its own colour, every row kept
    owner = np.full((n_col, len(atoms)), -1)
    if not dense:
        tree = cKDTree(pos)
        for b, near in enumerate(tree.query_ball_point(pos, 0.5 * distance_A)):
            owner[colour[near], b] = near
    slot = np.searchsorted(atoms, dofs.atom)   # each individual coordinate's atom as an index into atoms
    col_map = np.full((len(atoms), 3), -1)     # the individual coordinate of (atom slot, component), -1: none
    col_map[slot, dofs.comp] = np.arange(n_ind)
    rows_all, cols_all, vals_all = [], [], []
    calls = 0
    for c in range(n_col):
        members = np.flatnonzero(colour == c)
        for comp in range(3):
            cols = col_map[members, comp]
            cols = cols[cols >= 0]
            if not len(cols):
                continue
            dq = np.zeros(dofs.n)
            dq[cols] = h_A
            _, f = evaluate(dofs.apply(x0_A, dq))
            calls += 1
            dg = dofs.force(f)[:n_ind] - g0[:n_ind]
            if dense:
                rows, row_cols = np.arange(n_ind), np.full(n_ind, cols[0])
            else:
                a_of_row = owner[c, slot]        # the displaced atom each row belongs to
                rows = np.flatnonzero(a_of_row >= 0)
                row_cols = col_map[a_of_row[rows], comp]
                rows, row_cols = rows[row_cols >= 0], row_cols[row_cols >= 0]
            rows_all.append(rows)
            cols_all.append(row_cols)
            vals_all.append(-dg[rows] / h_A)
    for j in range(len(dofs.groups)):
        dq = np.zeros(dofs.n)
        dq[n_ind + j] = h_A
        _, f = evaluate(dofs.apply(x0_A, dq))
        calls += 1
        col = -(dofs.force(f) - g0) / h_A
        # its column (every coordinate), and its row from K's symmetry (the individual coordinates')
        rows_all += [np.arange(dofs.n), np.full(n_ind, n_ind + j)]
        cols_all += [np.full(dofs.n, n_ind + j), np.arange(n_ind)]
        vals_all += [col, col[:n_ind]]
    cat = (lambda parts, dtype: np.concatenate(parts).astype(dtype) if parts else np.zeros(0, dtype))  # noqa: E731
    K = sparse.coo_matrix((cat(vals_all, float), (cat(rows_all, np.int64), cat(cols_all, np.int64))),
                          shape=(dofs.n, dofs.n)).tocsr()       # each entry is set once: no duplicates summed
    K = (0.5 * (K + K.T)).tocsr()
    K.eliminate_zeros()                 # pairs of the pattern whose forces did not change (exactly symmetric)
    K.sort_indices()
    return K, calls


class NotPositiveDefinite(Exception):
    """A factorisation found its matrix not positive definite."""


class SparseFactor:
    """The factor of a sparse symmetric A by SuperLU with a symmetric ordering and diagonal pivots only
    (``permc_spec="MMD_AT_PLUS_A"``, ``diag_pivot_thresh=0``, ``SymmetricMode``): P A P^T = L U with U = D L^T,
    so the diagonal of U is the D of an LDL^T, and A is positive definite iff every entry of it is positive
    (Sylvester's law of inertia).  NotPositiveDefinite otherwise, or where the pivots were not kept on the
    diagonal (perm_r != perm_c: a zero pivot) or A is exactly singular."""

    def __init__(self, A: sparse.spmatrix):
        try:
            lu = splu(sparse.csc_matrix(A), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                      options={"SymmetricMode": True})
        except RuntimeError as exc:           # "Factor is exactly singular"
            raise NotPositiveDefinite(str(exc)) from None
        if not np.array_equal(lu.perm_r, lu.perm_c) or not (lu.U.diagonal() > 0).all():
            raise NotPositiveDefinite("a pivot of the symmetric LU is not positive")
        self._lu = lu

    @property
    def nbytes(self) -> int:
        """Bytes of the factor's values and indices (L and U)."""
        return sum(m.data.nbytes + m.indices.nbytes + m.indptr.nbytes for m in (self._lu.L, self._lu.U))

    def solve(self, r: np.ndarray) -> np.ndarray:
        return self._lu.solve(np.asarray(r, float))


class DenseFactor:
    """The dense Cholesky factor of A (any matrix .toarray() makes dense): the reference the sparse factor is
    checked against (tests/test_newton.py); NotPositiveDefinite where Cholesky fails."""

    def __init__(self, A):
        A = A.toarray() if sparse.issparse(A) else np.asarray(A, float)
        try:
            self._c = cho_factor(A, lower=True, check_finite=False)
        except LinAlgError as exc:
            raise NotPositiveDefinite(str(exc)) from None

    @property
    def nbytes(self) -> int:
        return self._c[0].nbytes

    def solve(self, r: np.ndarray) -> np.ndarray:
        return cho_solve(self._c, r, check_finite=False)


LINEAR_ALGEBRA = {"sparse": SparseFactor, "dense": DenseFactor}


def _shift(K: sparse.spmatrix, sigma: float) -> sparse.spmatrix:
    """K + sigma I (K itself for sigma 0): one expression, so that a restored K gives the very same matrix."""
    return K + sigma * sparse.identity(K.shape[0], format="csr") if sigma else K


def shifted_factor(K: sparse.spmatrix, linear_algebra: str = "sparse"):
    """(factor, sigma) of K + sigma I with the smallest sigma of 0, 1e-4, 1e-3, ..., 1 x max |diag K| that is
    positive definite (the factor's own test: a failed Cholesky, or a non-positive pivot of the symmetric LU);
    (None, 0.0) if none is."""
    make = LINEAR_ALGEBRA[linear_algebra]
    n = K.shape[0]
    scale = float(np.abs(K.diagonal()).max()) if n else 1.0
    for sigma in (0.0, *(scale * 10.0 ** k for k in range(-4, 1))):
        try:
            return make(_shift(K, sigma)), sigma
        except NotPositiveDefinite:
            continue
    return None, 0.0


@dataclass
class NewtonOptions:
    """colour_distance_A: twice the coupling range of the energy (see the module docstring; measured on the L = 5 nm
    zigzag ribbon, tests/test_newton.py); h_A: the finite-difference displacement; memory: L-BFGS pairs on top of
    K; max_iterations: per load step before the caller's fallback; refresh_iterations: a step that needed more
    iterations marks K stale, the next step recomputes it at its start; max_move_A: the largest atom displacement
    of one iteration (a trust cap; a grip step moves the atoms by at most a few hundredths of an Angstrom
    beyond the predictor); linear_algebra: how K + sigma I is factorised, "sparse" (:class:`SparseFactor`:
    memory O(n), benchmarks/bench_newton_sparse.py) or "dense" (:class:`DenseFactor`: O(n^2) memory and
    O(n^3) time; the reference the sparse one is tested against)."""

    colour_distance_A: float = 9.0
    h_A: float = 1e-3
    memory: int = 8
    max_iterations: int = 60
    refresh_iterations: int = 15
    max_move_A: float = 0.5
    linear_algebra: str = "sparse"

    def __post_init__(self):
        if self.linear_algebra not in LINEAR_ALGEBRA:
            raise ValueError(f"linear_algebra = {self.linear_algebra!r}: allowed "
                             f"{', '.join(map(repr, LINEAR_ALGEBRA))}")


class NewtonMinimiser:
    """L-BFGS preconditioned by a finite-difference stiffness matrix kept across load steps.

    ``evaluate(x_A) -> (energy eV, forces eV/A (n_atoms, 3) after the fixes)``; ``dofs``: the generalised
    coordinates (fixed for the minimiser's life: the fixes of the load phase)."""

    def __init__(self, evaluate, dofs: Dofs, options: NewtonOptions | None = None):
        self.evaluate = evaluate
        self.dofs = dofs
        # None: this module's NewtonOptions() at construction (not at import: a test may set the defaults)
        self.options = NewtonOptions() if options is None else options
        self._factor = None            # SparseFactor / DenseFactor of K + sigma I
        self._K = None                 # K (sparse: the colouring's pattern) and its shift: what the factor is of
        self._sigma = 0.0
        self._pairs: list = []         # L-BFGS pairs (s, y, 1 / s.y), kept across solves until K is recomputed
        self.stale = True
        self.hessians = 0              # stiffness matrices computed
        self.hessian_calls = 0         # force calls spent on them
        self.shifts = 0                # of them not positive definite (shifted)

    @property
    def has_stiffness(self) -> bool:
        return self._factor is not None

    def solve_stiffness(self, r: np.ndarray) -> np.ndarray:
        """K^-1 r with the kept factor (r: (n,) or (n, m); see has_stiffness)."""
        return self._factor.solve(r)

    def mark_stale(self) -> None:
        self.stale = True
        self._pairs = []

    def release(self) -> None:
        """Drop the matrices and pairs (a minimiser that will not be used again keeps only its counters)."""
        self.mark_stale()
        self._factor = self._K = None

    def _refresh(self, x: np.ndarray, f: np.ndarray) -> bool:
        """K at x (forces f there), factorised.  Where K is not positive definite -- a start away from the
        equilibrium, e.g. a predicted state of a partly detached peel, or a fold -- K + sigma I with the
        smallest sigma = 1e-4, 1e-3, ... x max diag(K) that is: the steps stay descent directions and the line
        search on the energy finds the minimum (a slip then shows as released energy, as with CG).  False if
        none is (the caller falls back to CG)."""
        o = self.options
        K, calls = fd_stiffness(self.evaluate, x, f, self.dofs, o.colour_distance_A, o.h_A)
        self.hessians += 1
        self.hessian_calls += calls
        self.stale = False
        self._pairs = []
        self._factor = None                 # the old factor goes before the new one is made (peak memory)
        self._factor, self._sigma = shifted_factor(K, o.linear_algebra)
        if self._factor is None:
            self._K = None
            return False
        self._K = K
        self.shifts += self._sigma > 0
        return True

    # --- the state a checkpoint carries: with it a resumed run takes the very iterations of the uninterrupted one
    def state(self) -> dict:
        """Plain arrays (an npz's): K as CSR (``K_data``, ``K_indices``, ``K_indptr``; none when there is no
        factor) and its shift ``sigma``, the L-BFGS pairs (``pairs_s``, ``pairs_y``: (m, n); ``pairs_rho``),
        ``stale`` and the counters.  The factor itself is not stored: ``restore`` refactorises K + sigma I, which
        gives the same factor bit for bit (the same matrix, one BLAS thread)."""
        n = self.dofs.n
        K = self._K if self._factor is not None else None
        out = {"n": n, "stale": self.stale, "has_factor": K is not None, "sigma": self._sigma,
               "K_data": K.data if K is not None else np.zeros(0),
               "K_indices": K.indices if K is not None else np.zeros(0, np.int32),
               "K_indptr": K.indptr if K is not None else np.zeros(0, np.int32),
               "pairs_s": np.array([p[0] for p in self._pairs]).reshape(-1, n),
               "pairs_y": np.array([p[1] for p in self._pairs]).reshape(-1, n),
               "pairs_rho": np.array([p[2] for p in self._pairs], float),
               "hessians": self.hessians, "hessian_calls": self.hessian_calls, "shifts": self.shifts}
        return out

    def restore(self, state: dict) -> None:
        """Continue from ``state()``'s arrays (ValueError if they are of another set of coordinates)."""
        n = self.dofs.n
        if int(state["n"]) != n:
            raise ValueError(f"the checkpoint's Newton state has {int(state['n'])} coordinates, the run {n}")
        self.stale = bool(state["stale"])
        self._sigma = float(state["sigma"])
        self._K = self._factor = None
        if bool(state["has_factor"]):
            self._K = sparse.csr_matrix((np.asarray(state["K_data"], float), np.asarray(state["K_indices"]),
                                         np.asarray(state["K_indptr"])), shape=(n, n))
            with threadpool_limits(1, user_api="blas"):
                self._factor = LINEAR_ALGEBRA[self.options.linear_algebra](_shift(self._K, self._sigma))
        self._pairs = [(np.array(s, float), np.array(y, float), float(rho))
                       for s, y, rho in zip(state["pairs_s"], state["pairs_y"], state["pairs_rho"])]
        self.hessians = int(state["hessians"])
        self.hessian_calls = int(state["hessian_calls"])
        self.shifts = int(state["shifts"])

    def solve(self, x_A: np.ndarray, converged, max_iterations: int | None = None):
        """Minimise from x_A until ``converged(forces)``; returns (converged, iterations, energy, forces, x).

        One BLAS thread: the factorisations are small (a 900 x 900 dense Cholesky takes 20 ms on one core, the
        sparse one less), and a threaded BLAS beside LAMMPS and other jobs on a loaded machine took 100x longer
        (2.8 s)."""
        with threadpool_limits(1, user_api="blas"):
            return self._solve(x_A, converged, max_iterations)

    def _solve(self, x_A, converged, max_iterations):
        o = self.options
        cap = o.max_iterations if max_iterations is None else min(o.max_iterations, max_iterations)
        dofs = self.dofs
        x = x_A
        e, f = self.evaluate(x)
        if converged(f):
            return True, 0, e, f, x
        fresh = self.stale or self._factor is None      # K computed at this solve's start
        if fresh and not self._refresh(x, f):
            return False, 0, e, f, x
        g = dofs.force(f)
        pairs = self._pairs
        it = 0
        while it < cap:
            it += 1
            p = self._direction(g, pairs)
            gp = float(g @ p)
            if not gp > 0:                       # not a descent direction: drop the pairs, use K alone
                pairs = []
                p = self._factor.solve(g)
                gp = float(g @ p)
            move = dofs.largest_move_A(p)
            alpha = min(1.0, o.max_move_A / move) if move > 0 else 1.0
            for _ in range(8):                   # backtracking on the energy (Armijo)
                xt = dofs.apply(x, alpha * p)
                et, ft = self.evaluate(xt)
                if et <= e - 1e-4 * alpha * gp + 1e-8:
                    break
                alpha *= 0.3
            else:
                return False, it, e, f, x
            gt = dofs.force(ft)
            s, y = alpha * p, g - gt             # y: the change of the energy's gradient (-g)
            sy = float(s @ y)
            if sy > 1e-12 * float(s @ s):
                pairs = (pairs + [(s, y, 1.0 / sy)])[-o.memory:]
            x, e, f, g = xt, et, ft, gt
            if converged(f):
                if it > o.refresh_iterations:
                    self.stale = True
                self._pairs = pairs
                return True, it, e, f, x
            if it == 2 * o.refresh_iterations and not fresh:
                # a K from an earlier step that no longer fits: recompute it here, once
                fresh = True
                if not self._refresh(x, f):
                    return False, it, e, f, x
                pairs = self._pairs

        self.stale = True
        return False, it, e, f, x

    def _direction(self, g: np.ndarray, pairs) -> np.ndarray:
        """L-BFGS two-loop recursion with K^-1 as the initial inverse Hessian: the step for the force g."""
        q = g.copy()
        a = []
        for s, y, rho in reversed(pairs):
            ai = rho * float(s @ q)
            q -= ai * y
            a.append(ai)
        r = self._factor.solve(q)
        for (s, y, rho), ai in zip(pairs, reversed(a)):
            b = rho * float(y @ r)
            r += (ai - b) * s
        return r
