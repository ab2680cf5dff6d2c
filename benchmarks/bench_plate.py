"""Speed of the plate model (continuum.plate): time per Newton iteration and per load step at three sheet
sizes, the growth exponent with the node count, and the linear solvers measured for the choice.

    python benchmarks/bench_plate.py              # three sizes, medians of 3 (~3-6 min on 2 shared cores)
    python benchmarks/bench_plate.py --quick      # one repetition
    python benchmarks/bench_plate.py --full-curve # also the whole b = L = 100 nm zigzag curve (0 -> 0.3 nm)

Sizes (unconstrained zigzag slide, the paper's parameters, cells ~lambda_x / 5 = 0.97 nm): L = b = 10, 32 and
100 nm, i.e. ~1e2, 1e3 and 1e4 nm^2 of sheet.  One Newton iteration = energy + gradient + sparse Hessian
assembly, the factorisation (the stability test) and the solve.  One load step = the solver's ``step`` at a
requested increment a/8 = 0.0175 nm from the loaded state at 0.035 nm (before any slip).

Solvers compared on the middle size's Hessian (SPD): SuperLU in symmetric mode with the minimum-degree
ordering on H + H^T (chosen), SuperLU with COLAMD, banded Cholesky on the natural (width-fastest) ordering
(LAPACK pbtrf, the rod's solver), and CG with an incomplete-LU preconditioner (spilu) to 1e-8.  CHOLMOD
(scikit-sparse) and PARDISO (pypardiso) are not installable on this machine (no SuiteSparse headers, no
MKL wheel for it); pyamg would give O(N) solves but no inertia (stability) test.
"""

from __future__ import annotations

import argparse
import math
import warnings
import os
import platform
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402
import scipy.linalg as sla  # noqa: E402
import scipy.sparse as sp  # noqa: E402
import scipy.sparse.linalg as spla  # noqa: E402

from continuum.plate import SparseAlgebra, build, solver_options  # noqa: E402
from continuum.ribbon import Case, fields_for, init_path, step  # noqa: E402

SIZES = (10.0, 32.0, 100.0)


def median_time(fn, reps):
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts), out


def setup(L):
    case = Case(L, L, 0.0, "slide", 0.3)
    model, path, info = build(case, fields_for(case)[0])
    opts = solver_options(0.0175)
    st = init_path(model, path, opts)
    while st.t < 0.035 - 1e-12:
        st = step(model, path, st, opts)
    return model, path, opts, st


def newton_iteration(model, q, end):
    E, g, H, r = model.evaluate(q, end)
    lu = SparseAlgebra.factor(H)
    return lu.solve(g)


def solvers(H, reps):
    out = {}
    A = sp.csc_matrix(H)
    b = np.ones(A.shape[0])
    for spec in ("MMD_AT_PLUS_A", "COLAMD"):
        t, lu = median_time(lambda: spla.splu(A, permc_spec=spec, diag_pivot_thresh=0.0,
                                              options=dict(SymmetricMode=True)), reps)
        out[f"SuperLU {spec}"] = (t, f"L+U nnz {lu.L.nnz + lu.U.nnz}")
    # banded Cholesky on the natural ordering
    Hc = sp.coo_matrix(sp.triu(H))
    bw = int((Hc.col - Hc.row).max())
    ab = np.zeros((bw + 1, H.shape[0]))
    ab[bw + Hc.row - Hc.col, Hc.col] = Hc.data
    t, _ = median_time(lambda: sla.cholesky_banded(ab, lower=False, check_finite=False), reps)
    out["banded Cholesky"] = (t, f"half-bandwidth {bw}")
    t, _ = median_time(lambda: _cg(A, b), reps)
    out["CG + spilu"] = (t, "to 1e-8, no inertia")
    return out


def _cg(A, b):
    ilu = spla.spilu(A, drop_tol=1e-4, fill_factor=10)
    M = spla.LinearOperator(A.shape, ilu.solve)
    return spla.cg(A, b, M=M, rtol=1e-8, maxiter=2000)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--full-curve", action="store_true")
    ap.add_argument("--sizes", type=float, nargs="+", default=list(SIZES), help="L = b of the sheets (nm)")
    args = ap.parse_args(argv)
    reps = 1 if args.quick else 3
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    rows, Hs = [], []
    for L in args.sizes:
        model, path, opts, st = setup(L)
        end = path.end(st.t + 0.0175)
        t_it, _ = median_time(lambda: newton_iteration(model, st.q, end), reps)
        t_ev, _ = median_time(lambda: model.evaluate(st.q, end), reps)
        t_step, s1 = median_time(lambda: step(model, path, st, opts), reps)
        Hs.append(model.evaluate(st.q, end)[2])
        rows.append((L, model.n_nodes, model.n_dofs, t_ev, t_it, t_step, s1.iterations))
        print(f"L = b = {L:5.0f} nm ({L * L:7.0f} nm^2): {model.n_nodes:6d} nodes, {model.n_dofs:6d} dofs; assembly "
              f"{t_ev * 1e3:8.1f} ms, Newton iteration {t_it * 1e3:8.1f} ms, load step {t_step:7.2f} s "
              f"({s1.iterations} iterations)", flush=True)
    n = np.array([r[1] for r in rows], float)
    warnings.simplefilter("ignore", np.exceptions.RankWarning)
    for name, col in (("assembly", 3), ("Newton iteration", 4), ("load step", 5)):
        y = np.array([r[col] for r in rows])
        k = np.polyfit(np.log(n[1:]), np.log(y[1:]), 1)[0]
        k0 = np.polyfit(np.log(n), np.log(y), 1)[0]
        print(f"growth of the {name}: t ~ N^{k:.2f} between the two larger sizes (N^{k0:.2f} over all three; "
              f"N log N would be N^{1 + 1 / math.log(n[-1]):.2f})")
    H = Hs[min(1, len(Hs) - 1)]  # the middle size: the banded and CG solves of the largest take minutes here
    print(f"linear solvers on the {H.shape[0]}-dof Hessian (median of {reps}):")
    for name, (t, note) in solvers(H, reps).items():
        print(f"  {name:18s} {t * 1e3:9.1f} ms  ({note})")
    t, _ = median_time(lambda: SparseAlgebra.lowest(H), 1)
    print(f"  lowest eigenpair (shift-invert Lanczos) {t * 1e3:.0f} ms")
    if args.full_curve:
        case = Case(100.0, 100.0, 0.0, "slide", 0.3)
        model, path, _ = build(case, fields_for(case)[0])
        opts = solver_options(0.0175)
        t0 = time.perf_counter()
        st = init_path(model, path, opts)
        nst, nit = 1, st.iterations
        while st.t < path.t_end - 1e-12:
            st = step(model, path, st, opts)
            nst += 1
            nit += st.iterations
        print(f"whole b = L = 100 nm zigzag curve 0 -> 0.3 nm: {time.perf_counter() - t0:.0f} s, {nst} steps, "
              f"{nit} Newton iterations")


if __name__ == "__main__":
    main()
