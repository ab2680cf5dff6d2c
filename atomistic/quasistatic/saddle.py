"""Saddle exits: the lowest stiffness mode of an accepted state, and the kick that leaves a saddle along it."""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy.sparse.linalg import LinearOperator, lobpcg
from threadpoolctl import threadpool_limits

from ..newton import NewtonMinimiser


@dataclass
class SaddleExit:
    """The lowest stiffness mode of an accepted state, and the kick that leaves a saddle along it.

    The mode: LOBPCG on the reduced Hessian over the load phase's generalised coordinates, its products by one-sided
    finite differences of LAMMPS's forces (h_A along the normalised vector: one force call each; central
    differences give the same eigenvalues to 1e-5), preconditioned by the Newton minimiser's (sparse) factor of K
    (an earlier state's stiffness: ~14 products a check), warm-started with the last mode plus a random vector
    (so a mode of another symmetry is not missed).  The soft mode is tiny: on the L = 5 nm unconstrained armchair
    slide (CC.KC-full) the lowest eigenvalue goes +0.0010, +0.0004, -0.0002, -0.0008, -0.0014, -0.0020 eV/A^2 at
    0.020, 0.0225, ..., 0.0325 nm on the symmetric path (the stiffness diagonal is ~70).  tol_eV_per_A2: a
    lowest eigenvalue below minus it is a saddle; kick_A: the largest atom move of the kick along the mode."""

    h_A: float = 1e-3
    tol_eV_per_A2: float = 1e-4
    kick_A: float = 0.05
    max_iterations: int = 12
    residual_tol: float = 5e-3
    exits: int = 0
    checks: int = 0
    unconverged: int = 0
    _last: np.ndarray | None = None

    def state(self) -> dict:
        """The counters (the check count seeds its random start vector) and the last mode (the warm start): a
        resumed run checks exactly as the uninterrupted one."""
        return {"saddle_counts": np.array([self.checks, self.exits, self.unconverged]),
                "saddle_last_mode": np.zeros(0) if self._last is None else self._last}

    def restore(self, state: dict) -> None:
        if "saddle_counts" in state:
            self.checks, self.exits, self.unconverged = (int(v) for v in state["saddle_counts"])
            last = np.asarray(state["saddle_last_mode"], float)
            self._last = last if len(last) else None

    def lowest_mode(self, evaluate, x: np.ndarray, newton: NewtonMinimiser) -> tuple[float, np.ndarray]:
        """(lowest eigenvalue eV/A^2, its mode as generalised coordinates scaled to a largest atom move of 1 A)."""
        dofs = newton.dofs
        n = dofs.n
        g0 = dofs.force(evaluate(x)[1])
        self.checks += 1

        def hv(V):
            V = np.asarray(V).reshape(n, -1)
            out = np.empty_like(V)
            for j in range(V.shape[1]):
                v = V[:, j]
                nv = float(np.linalg.norm(v))
                if nv == 0.0:
                    out[:, j] = 0.0
                    continue
                g = dofs.force(evaluate(dofs.apply(x, (self.h_A / nv) * v))[1])
                out[:, j] = -(g - g0) * (nv / self.h_A)          # H v: the gradient is minus the force
            return out

        A = LinearOperator((n, n), matvec=hv, matmat=hv, dtype=float)
        M = None
        if newton.has_stiffness:
            M = LinearOperator((n, n), matvec=newton.solve_stiffness, matmat=newton.solve_stiffness, dtype=float)
        rng = np.random.default_rng(self.checks)
        X = rng.standard_normal((n, 2))
        if self._last is not None and len(self._last) == n:
            X[:, 0] = self._last
        # residual tolerance 5e-3: the finite-difference products carry ~1e-3 of noise, near which LOBPCG stalls
        # (it then returns its best iterate: counted in `unconverged`)
        with threadpool_limits(1, user_api="blas"), warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            lam, V = lobpcg(A, X, M=M, largest=False, tol=self.residual_tol, maxiter=self.max_iterations)
        self.unconverged += any("not reaching the requested tolerance" in str(w.message) for w in caught)
        i = int(np.argmin(lam))
        v = V[:, i]
        self._last = v.copy()
        return float(lam[i]), v / max(dofs.largest_move_A(v), 1e-300)
