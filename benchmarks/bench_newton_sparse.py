"""Memory and time of the MD Newton minimiser's linear algebra (atomistic.newton) against the number of
coordinates n: the finite-difference stiffness K of the real colouring, factorised dense (Cholesky, LAPACK) and
sparse (SuperLU with a symmetric ordering, as :class:`atomistic.newton.SparseFactor`; CHOLMOD through
scikit-sparse where it is installed), one BLAS thread as the minimiser runs.

    python benchmarks/bench_newton_sparse.py                    # L = 5, 20, 50, 150 nm, medians of 3
    python benchmarks/bench_newton_sparse.py --sizes 5 20 --repeats 1 --dense-max-nm 20

The matrices need no LAMMPS: the ribbon (zigzag, b = 1 nm, hydrogen edges, a 0.3 nm grip held; the load phase
of an unconstrained slide: every free atom's three components and the grip's lateral and normal translations)
comes from atomistic.build, and K is :func:`atomistic.newton.fd_stiffness` -- the colouring, the pattern and the
finite differences of the minimiser -- of a stand-in energy: harmonic springs between ribbon atoms closer than
4 A (bonds and farther neighbours, weaker with distance) and a weak on-site spring per component (the substrate's
adhesion and corrugation).  The colouring and the finite differences are the minimiser's; the 4 A reach is chosen
so that K has as many non-zeros a row as LAMMPS's (REBO + KC) on the L = 5 nm zigzag ribbon moved off its lattice
(46.2 here against 46.3 there; 34 on the unmoved lattice, whose symmetry zeros some couplings), so the fill of the
factor is the minimiser's; K's values are not.

Measured per size: the peak RSS increment of one stiffness refresh (the finite differences and the factorisation,
as the minimiser makes them: sparse, and with NewtonOptions(linear_algebra="dense") -- K assembled sparse, then
one dense copy and its Cholesky factor, 2 x 8 n^2 bytes), the bytes of K (CSR, or n^2 dense) and of the factor
(L + U of SuperLU; CHOLMOD's L; the dense triangle's n^2 array), the wall time of one factorisation and of one
solve (median of --repeats), and the growth exponent of each with n (a least-squares fit of log y on log n over
the sizes).  The timings are wall clock on whatever else the machine runs (its load average is printed); the
bytes do not depend on it.  The dense factorisation is run up to --dense-max-nm (default 50: at 150 nm it holds
2 x 3.9 GB and takes a minute or more on one core); beyond, the fit is extrapolated and printed as such.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from pathlib import Path


import numpy as np
from scipy.linalg import cho_factor, cho_solve
from scipy.spatial import cKDTree
from threadpoolctl import threadpool_limits

from gnrvdw.atomistic.builder import build_system
from gnrvdw.atomistic.newton import Dofs, NewtonOptions, SparseFactor, fd_stiffness, shifted_factor

try:
    from sksparse.cholmod import cholesky
except ImportError:            # scikit-sparse is optional: the table then has no CHOLMOD column
    cholesky = None

SIZES = (5.0, 20.0, 50.0, 150.0)


def ribbon_problem(length_nm: float, width_nm: float = 1.0):
    """(evaluate, dofs, x0_A): the stand-in energy of the ribbon and the load phase's coordinates."""
    s = build_system(length_nm, width_nm, 0.0, edges="hydrogen", grip_nm=0.3, travel_nm=(0.1, 0.1, 0.1))
    rib = np.flatnonzero(s.mol_id == 1)
    x0 = s.positions_nm * 10.0
    grip = np.intersect1d(s.grip, rib)
    free = np.setdiff1d(rib, grip)
    pairs = cKDTree(x0[rib]).query_pairs(4.0, output_type="ndarray")
    i, j = rib[pairs[:, 0]], rib[pairs[:, 1]]
    r0 = np.linalg.norm(x0[j] - x0[i], axis=1)
    k = 30.0 * np.exp(-(r0 - 1.4) / 0.5)            # eV/A^2: bonds ~30, farther neighbours weaker
    onsite = np.array([0.02, 0.02, 0.5])              # eV/A^2: corrugation in-plane, adhesion out of plane

    def evaluate(x):
        v = x[j] - x[i]
        r = np.linalg.norm(v, axis=1)
        t = (k * (r - r0) / r)[:, None] * v
        f = np.zeros_like(x)
        np.add.at(f, i, t)
        np.add.at(f, j, -t)
        f[rib] -= onsite * (x[rib] - x0[rib])
        e = 0.5 * float((k * (r - r0) ** 2).sum() + (onsite * (x[rib] - x0[rib]) ** 2).sum())
        return e, f

    dofs = Dofs(np.repeat(free, 3), np.tile(np.arange(3), len(free)), [(grip, 1), (grip, 2)])
    return evaluate, dofs, x0


def _status_kb(key: str) -> int:
    with open("/proc/self/status") as fh:
        return next(int(line.split()[1]) for line in fh if line.startswith(key + ":"))


def refresh_peak_mb(evaluate, x0, f0, dofs, linear_algebra: str) -> float:
    """The peak RSS increment (MB) of one stiffness refresh as the minimiser makes it (fd_stiffness, then
    shifted_factor), from the kernel's high-water mark reset before it (Linux /proc/self/clear_refs; NaN
    elsewhere).  It counts SuperLU's and LAPACK's own work arrays too."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
        base = _status_kb("VmRSS")
    except OSError:
        return float("nan")
    K, _ = fd_stiffness(evaluate, x0, f0, dofs, NewtonOptions().colour_distance_A)
    factor, _ = shifted_factor(K, linear_algebra)
    peak = _status_kb("VmHWM")
    return (peak - base) / 1e3


def timed(fn, repeats: int):
    """(median wall s, the last result) of fn() over repeats."""
    walls, out = [], None
    for _ in range(repeats):
        out = None                        # the previous result freed first: one factor alive at a time
        t = time.perf_counter()
        out = fn()
        walls.append(time.perf_counter() - t)
    return statistics.median(walls), out


def measure(length_nm: float, repeats: int, dense: bool) -> dict:
    evaluate, dofs, x0 = ribbon_problem(length_nm)
    _, f0 = evaluate(x0)
    peak = {la: refresh_peak_mb(evaluate, x0, f0, dofs, la) for la in ("sparse", "dense")[:1 + dense]}
    K, calls = fd_stiffness(evaluate, x0, f0, dofs, NewtonOptions().colour_distance_A)
    n = K.shape[0]
    rhs = np.random.default_rng(0).standard_normal(n)
    row = {"L_nm": length_nm, "n": n, "nnz_row": K.nnz / n, "fd_calls": calls,
           "K_sparse_MB": (K.data.nbytes + K.indices.nbytes + K.indptr.nbytes) / 1e6,
           "refresh_peak_sparse_MB": peak["sparse"]}
    if dense:
        row["refresh_peak_dense_MB"] = peak["dense"]
    t, lu = timed(lambda: SparseFactor(K), repeats)
    row.update(superlu_fact_s=t, superlu_MB=lu.nbytes / 1e6,
               superlu_solve_s=timed(lambda: lu.solve(rhs), repeats)[0])
    lu = None                         # freed before the next factor is made
    if cholesky is not None:
        Kc = K.tocsc()
        t, ch = timed(lambda: cholesky(Kc, ordering_method="amd"), repeats)
        L = ch.L()
        row.update(cholmod_fact_s=t, cholmod_MB=(L.data.nbytes + L.indices.nbytes + L.indptr.nbytes) / 1e6,
                   cholmod_solve_s=timed(lambda: ch(rhs), repeats)[0])
        ch = L = None
    row["dense_K_MB"] = 8.0 * n * n / 1e6
    if dense:
        Kd = K.toarray()
        t, c = timed(lambda: cho_factor(Kd, lower=True, check_finite=False), repeats)
        row.update(dense_fact_s=t, dense_MB=c[0].nbytes / 1e6,
                   dense_solve_s=timed(lambda: cho_solve(c, rhs, check_finite=False), repeats)[0])
        c = Kd = None
    return row


def exponent(n, y) -> float:
    """The slope of log y on log n (least squares)."""
    return float(np.polyfit(np.log(n), np.log(y), 1)[0])


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=float, nargs="+", default=list(SIZES), help="ribbon lengths L (nm)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--dense-max-nm", type=float, default=50.0, help="the longest ribbon factorised dense")
    a = ap.parse_args(argv)
    print(f"machine: {platform.platform()}, {platform.processor() or platform.machine()}, "
          f"os.cpu_count() = {os.cpu_count()}, python {platform.python_version()}; one BLAS thread; "
          f"load average {os.getloadavg()[0]:.2f}; median of {a.repeats}")
    rows = []
    with threadpool_limits(1, user_api="blas"):
        for L in a.sizes:
            rows.append(measure(L, a.repeats, L <= a.dense_max_nm))
            r = rows[-1]
            print(f"L = {L:5.0f} nm  n = {r['n']:6d}  nnz/row {r['nnz_row']:5.1f}  K: CSR {r['K_sparse_MB']:8.2f} MB, "
                  f"dense {r['dense_K_MB']:9.1f} MB | SuperLU fact {r['superlu_fact_s']:8.4f} s, "
                  f"solve {r['superlu_solve_s'] * 1e3:7.2f} ms, factor {r['superlu_MB']:8.2f} MB"
                  + (f" | CHOLMOD fact {r['cholmod_fact_s']:8.4f} s, solve {r['cholmod_solve_s'] * 1e3:7.2f} ms, "
                     f"L {r['cholmod_MB']:8.2f} MB" if "cholmod_fact_s" in r else "")
                  + (f" | dense fact {r['dense_fact_s']:8.3f} s, solve {r['dense_solve_s'] * 1e3:7.2f} ms, "
                     f"factor {r['dense_MB']:8.1f} MB" if "dense_fact_s" in r else " | dense not run")
                  + f" | peak RSS of a refresh: sparse {r['refresh_peak_sparse_MB']:.1f} MB"
                  + (f", dense {r['refresh_peak_dense_MB']:.1f} MB" if "refresh_peak_dense_MB" in r else ""),
                  flush=True)
    if len(rows) < 2:
        return
    n = np.array([r["n"] for r in rows], float)
    print("growth exponents with n (y ~ n^p):")
    for key in ("refresh_peak_sparse_MB", "refresh_peak_dense_MB", "K_sparse_MB", "superlu_MB", "superlu_fact_s",
                "superlu_solve_s", "cholmod_MB", "cholmod_fact_s", "cholmod_solve_s", "dense_fact_s", "dense_solve_s"):
        have = [i for i, r in enumerate(rows) if key in r]
        if len(have) >= 2:
            p = exponent(n[have], [rows[i][key] for i in have])
            print(f"  {key:16s} p = {p:5.2f}  (over n = {', '.join(str(int(n[i])) for i in have)})")
            missing = [i for i, r in enumerate(rows) if key not in r]
            for i in missing:
                last = have[-1]
                y = rows[last][key] * (n[i] / n[last]) ** p
                print(f"    extrapolated to n = {int(n[i])} (L = {rows[i]['L_nm']:g} nm): {y:.3g}")
    print(f"  dense K + factor at the largest n: {2 * rows[-1]['dense_K_MB'] / 1e3:.2f} GB (8 n^2 bytes each)")


if __name__ == "__main__":
    main()
