"""Speed of the plate model (continuum.plate): time per Newton iteration and per load step at several sheet
sizes, the growth exponent with the node count, the linear solvers measured for the choice, and the whole
b = L = 100 nm zigzag curve.

    python benchmarks/bench_plate.py              # five sizes, medians of 3 (~8 min on 2 shared cores)
    python benchmarks/bench_plate.py --quick      # one repetition, no solver table
    python benchmarks/bench_plate.py --full-curve # also the whole b = L = 100 nm zigzag curve (0 -> 0.3 nm, ~4 min idle)
    python benchmarks/bench_plate.py --curve-sizes 25 50 100   # whole curves at three sizes, their growth

Sizes (unconstrained zigzag slide, the paper's parameters, cells ~lambda_x / 5 = 0.97 nm): L = b = 10, 32, 56,
100 and 200 nm, i.e. ~1e2, 1e3, 3e3, 1e4 and 4e4 nm^2 of sheet (441 .. 43 264 nodes).  One load step = the
solver's ``step`` at a requested increment a/8 = 0.0175 nm from the loaded state at 0.035 nm (before any
slip); one Newton iteration = that step's time over its iterations (energy + gradient + sparse Hessian
assembly, the linear algebra, the line search; the acceptance's stability test included).  Three algebras on the same states:

* ``certify`` (the path following's, :class:`continuum.plate.linalg.ReusedFactorIterates`): the Newton solves
  are CG preconditioned by the last factorisation kept; acceptance by the randomised Lanczos certificate with
  that factorisation (:func:`continuum.plate.linalg.certify`), the exact LDL^T inertia where it is unsure;
  a factorisation only there or when CG stalls;
* ``exact``: the same, with the exact inertia (a factorisation) at every acceptance (the previous default);
* ``factorise``: every iterate is factorised (SuperLU, symmetric mode, minimum degree).

Also per size: one triangular solve with the factors (the CG's preconditioner and the certificate's step) and
the factor's fill nnz(L + U), with their growth exponents.

Every timing is printed with the machine's load average (os.getloadavg, 1 min) and its CPU time
(time.process_time, less sensitive to the other jobs on a shared machine).
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import statistics
import time
import warnings

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from gnrvdw.continuum.case import Case
from gnrvdw.continuum.plate import SparseAlgebra, build, linalg, solver_options
from gnrvdw.continuum.ribbon import fields_for
from gnrvdw.continuum.solver import init_path, step

SIZES = (10.0, 32.0, 56.0, 100.0, 200.0)

#: the exact inertia at every acceptance (no certificate)
Exact = type("Exact", (SparseAlgebra,), {"certify": False})
#: the rod's FactorEveryIterate on the sparse matrices (no ``iterates`` of its own)
Factorise = type("Factorise", (SparseAlgebra,), {"iterates": None})
ALGEBRAS = (("certify", SparseAlgebra), ("exact", Exact), ("factorise", Factorise))


def load() -> str:
    return f"load {os.getloadavg()[0]:.1f}"


def timed(fn, reps, before=None):
    """Median wall and CPU time of fn() over reps runs (``before()`` untimed before each); the last result."""
    walls, cpus = [], []
    for _ in range(reps):
        if before:
            before()
        w, c = time.perf_counter(), time.process_time()
        out = fn()
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    return statistics.median(walls), statistics.median(cpus), out


def setup(L):
    case = Case(L, L, 0.0, "slide", 0.3)
    model, path, info = build(case, fields_for(case)[0])
    opts = solver_options(0.0175)
    st = init_path(model, path, opts)
    while st.t < 0.035 - 1e-12:
        st = step(model, path, st, opts)
    return model, path, opts, st


def fit(n, y):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return float(np.polyfit(np.log(n), np.log(y), 1)[0])


def solvers(H, reps):
    out = {}
    A = sp.csc_matrix(H)
    b = np.ones(A.shape[0])
    for spec in ("MMD_AT_PLUS_A", "COLAMD"):
        t, c, lu = timed(lambda: spla.splu(A, permc_spec=spec, diag_pivot_thresh=0.0,
                                           options=dict(SymmetricMode=True)), reps)
        out[f"SuperLU {spec}"] = (t, c, f"L+U nnz {lu.L.nnz + lu.U.nnz}")
    lu = SparseAlgebra.factor(H)
    t, c, _ = timed(lambda: lu.solve(b), reps)
    out["SuperLU solve"] = (t, c, "one solve with the factors")
    Hc = sp.coo_matrix(sp.triu(H))
    bw = int((Hc.col - Hc.row).max())
    ab = np.zeros((bw + 1, H.shape[0]))
    ab[bw + Hc.row - Hc.col, Hc.col] = Hc.data
    t, c, _ = timed(lambda: sla.cholesky_banded(ab, lower=False, check_finite=False), reps)
    out["banded Cholesky"] = (t, c, f"half-bandwidth {bw}")

    def cg_ilu():
        ilu = spla.spilu(A, drop_tol=1e-4, fill_factor=10)
        return spla.cg(A, b, M=spla.LinearOperator(A.shape, ilu.solve), rtol=1e-8, maxiter=2000)
    t, c, _ = timed(cg_ilu, reps)
    out["CG + spilu"] = (t, c, "to 1e-8, no inertia")
    t, c, _ = timed(lambda: SparseAlgebra.lowest(H), 1)
    out["lowest (Lanczos)"] = (t, c, "shift-invert, shift search included")
    return out


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--full-curve", action="store_true")
    ap.add_argument("--only-curve", action="store_true", help="just the whole b = L = 100 nm curve")
    ap.add_argument("--sizes", type=float, nargs="+", default=list(SIZES), help="L = b of the sheets (nm)")
    ap.add_argument("--curve-sizes", type=float, nargs="+", metavar="L",
                    help="only whole curves at these L = b (nm), and their growth with the node count")
    args = ap.parse_args(argv)
    reps = 1 if args.quick else 3
    warnings.simplefilter("ignore")  # LOBPCG's "not reaching the requested tolerance" (handled, see linalg)
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, {load()}")
    if args.curve_sizes:
        curve_growth(args.curve_sizes)
        return
    if not args.only_curve:
        sizes(args.sizes, reps, not args.quick)
    if args.full_curve or args.only_curve:
        full_curve()


def sizes(Ls, reps, with_solvers):
    rows, H_mid = [], None
    for L in Ls:
        model, path, opts, st = setup(L)
        end = path.end(st.t + 0.0175)
        H0 = model.evaluate(st.q, end)[2]
        if L == Ls[min(1, len(Ls) - 1)]:
            H_mid = H0
        t_ev, c_ev, _ = timed(lambda: model.evaluate(st.q, end), reps)
        t_f, c_f, lu = timed(lambda: SparseAlgebra.factor(H0), reps)
        b = np.ones(H0.shape[0])
        t_s, c_s, _ = timed(lambda: lu.solve(b), max(reps, 5))
        row = dict(L=L, n=model.n_nodes, dofs=model.n_dofs, assembly=(t_ev, c_ev), factor=(t_f, c_f),
                   solve=(t_s, c_s), fill=lu.L.nnz + lu.U.nnz)
        lu = None  # its memory back before the step timings (the 200 nm factor is ~0.7 GB)
        Hst = model.evaluate(st.q, path.end(st.t))[2]
        for name, alg in ALGEBRAS:
            model.algebra = alg
            store = linalg._store(model)

            def reset():  # the kept factorisation is the accepted state's, as in a run
                store.pre, store.mode = SparseAlgebra.factor(Hst), None
            c0 = linalg.stats(model)
            t_s, c_s, s1 = timed(lambda: step(model, path, st, opts), reps, reset)
            c1 = linalg.stats(model)
            nf = (c1["factor"] - c0["factor"]) / reps
            ncg = (c1["cg_iter"] - c0["cg_iter"]) / reps
            ncert = (c1["certified"] - c0["certified"]) / reps
            row[name] = dict(step=(t_s, c_s), it=s1.iterations, factor=nf, cg=ncg, cert=ncert)
        model.algebra = SparseAlgebra
        rows.append(row)
        print(f"L = b = {L:5.0f} nm ({L * L:6.0f} nm^2): {row['n']:6d} nodes, {row['dofs']:6d} dofs | assembly "
              f"{t_ev * 1e3:7.1f} ms (cpu {c_ev * 1e3:7.1f}), factorisation {t_f * 1e3:7.1f} ms "
              f"(cpu {c_f * 1e3:7.1f}), solve {row['solve'][0] * 1e3:6.2f} ms (cpu {row['solve'][1] * 1e3:6.2f}), "
              f"nnz(L+U) {row['fill']} | {load()}", flush=True)
        for name, _ in ALGEBRAS:
            d = row[name]
            it = max(d["it"], 1)
            extra = "" if name == "factorise" else \
                f", {d['factor']:.0f} factorisations, {d['cg']:.0f} CG iterations, {d['cert']:.0f} certified"
            print(f"    {name:9s}: load step {d['step'][0]:7.3f} s (cpu {d['step'][1]:7.3f}), {d['it']} iterations "
                  f"-> Newton iteration {d['step'][0] / it * 1e3:7.1f} ms (cpu {d['step'][1] / it * 1e3:7.1f}){extra}",
                  flush=True)
    n = np.array([r["n"] for r in rows], float)
    if len(rows) >= 2:
        nlogn = 1 + 1 / math.log(math.sqrt(n[0] * n[-1]))
        print(f"growth t ~ N^k over {len(rows)} sizes ({int(n[0])}..{int(n[-1])} nodes; N log N would be "
              f"k ~ {nlogn:.2f}):  [wall / cpu]")
        series = [("assembly", [r["assembly"] for r in rows]), ("factorisation", [r["factor"] for r in rows]),
                  ("triangular solve", [r["solve"] for r in rows]),
                  ("fill nnz(L+U) [count]", [(r["fill"], r["fill"]) for r in rows])]
        for name, _ in ALGEBRAS:
            series.append((f"load step, {name}", [r[name]["step"] for r in rows]))
            series.append((f"Newton iteration, {name}",
                           [tuple(x / max(r[name]["it"], 1) for x in r[name]["step"]) for r in rows]))
        for name, ys in series:
            kw, kc = fit(n, [y[0] for y in ys]), fit(n, [y[1] for y in ys])
            tail = ""
            if len(rows) >= 3:
                tail = f"   (largest three: {fit(n[-3:], [y[0] for y in ys[-3:]]):.2f} / " \
                       f"{fit(n[-3:], [y[1] for y in ys[-3:]]):.2f})"
            print(f"  {name:28s} k = {kw:.2f} / {kc:.2f}{tail}")
    if with_solvers and H_mid is not None:
        print(f"linear solvers on the {H_mid.shape[0]}-dof Hessian (median of 3; wall, cpu), {load()}:")
        for name, (t, c, note) in solvers(H_mid, 3).items():
            print(f"  {name:18s} {t * 1e3:9.1f} ms  cpu {c * 1e3:9.1f} ms  ({note})")


def full_curve(L=100.0, verbose=True):
    """The whole b = L zigzag curve 0 -> 0.3 nm (L = 100: the scene examples/slide_plate_zigzag_b100.toml's path);
    returns (nodes, wall s, cpu s, steps, Newton iterations, slips, factorisations, the most Newton iterations of
    one step)."""
    case = Case(L, L, 0.0, "slide", 0.3)
    model, path, _ = build(case, fields_for(case)[0])
    opts = solver_options(0.0175)
    print(f"whole b = L = {L:g} nm zigzag curve 0 -> {path.t_end} nm ({model.n_nodes} nodes), start {load()}", flush=True)
    w0, c0 = time.perf_counter(), time.process_time()
    st = init_path(model, path, opts)
    nst, nit, slips, most = 1, st.iterations, 0, st.iterations
    while st.t < path.t_end - 1e-12:
        st = step(model, path, st, opts)
        nst += 1
        nit += st.iterations
        slips += st.slip
        most = max(most, st.iterations)
        if verbose:
            print(f"  t = {st.t:.5f} nm  force {st.reaction[0]:9.3f} eV/nm  {st.iterations:3d} iterations"
                  f"{'  slip' if st.slip else ''}  [{time.perf_counter() - w0:6.0f} s, {load()}]", flush=True)
    wall, cpu, stats = time.perf_counter() - w0, time.process_time() - c0, linalg.stats(model)
    print(f"whole curve b = L = {L:g} nm: wall {wall:.0f} s, cpu {cpu:.0f} s, {nst} steps, {nit} Newton iterations, "
          f"{slips} slips, {stats}, end {load()}", flush=True)
    return model.n_nodes, wall, cpu, nst, nit, slips, stats["factor"], most


def curve_growth(Ls):
    """Whole curves at several sizes: how the cost of a whole path (slips included) grows with the node count."""
    rows = [full_curve(L, verbose=False) for L in Ls]
    n = np.array([r[0] for r in rows], float)
    print("whole curves (b = L zigzag, 0 -> 0.3 nm):")
    for L, r in zip(Ls, rows):
        print(f"  L = b = {L:5.0f} nm: {r[0]:6d} nodes, wall {r[1]:7.1f} s, cpu {r[2]:7.1f} s, {r[3]} steps, "
              f"{r[4]} Newton iterations ({r[4] / r[3]:.1f} a step, at most {r[7]} in one), {r[5]} slips, "
              f"{r[6]} factorisations")
    if len(rows) >= 2:
        nlogn = 1 + 1 / math.log(math.sqrt(n[0] * n[-1]))
        k_most = fit(n, [r[7] for r in rows])
        print(f"  growth (N log N would be k ~ {nlogn:.2f}): wall k = {fit(n, [r[1] for r in rows]):.2f}, cpu k = "
              f"{fit(n, [r[2] for r in rows]):.2f}, cpu per Newton iteration k = "
              f"{fit(n, [r[2] / r[4] for r in rows]):.2f}, Newton iterations k = {fit(n, [r[4] for r in rows]):.2f}, "
              f"factorisations k = {fit(n, [max(r[6], 1) for r in rows]):.2f}, the most iterations of one step k = "
              f"{k_most:.2f} (L^{2 * k_most:.2f})")


if __name__ == "__main__":
    main()
