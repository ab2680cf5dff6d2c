"""Speed of the continuum ribbon solver: median wall time of several runs, Newton iterations per
step, and how the time grows with the ribbon length.

    python benchmarks/bench_continuum.py            # the full set (~1-2 min on 2 cores)
    python benchmarks/bench_continuum.py --quick    # one run each, no length sweep

Cases (the paper's parameters, b = 1 nm):
  fig4   constrained zigzag slide, L = 150 nm, 0 -> 0.6 nm, step 0.0025 (lateral and normal fixed)
  fig8   unconstrained zigzag slide, L = 150 nm, 0 -> 0.6 nm, step 0.0025
  fig3   peel, L = 7 nm, 0 -> 6 nm, step 0.01
The times are for the solver (library API, no file output); the adapter's recording adds little.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time

import numpy as np
from gnrvdw.continuum.case import Case
from gnrvdw.continuum.plan import build
from gnrvdw.continuum.solver import SolverOptions, solve_path

CASES = {
    "fig4 constrained zigzag slide": (dict(length_nm=150.0, width_nm=1.0, angle_deg=0.0, mode="slide",
                                           end_displacement_nm=0.6, lateral="fixed", normal="fixed"), 0.0025),
    "fig8 unconstrained zigzag slide": (dict(length_nm=150.0, width_nm=1.0, angle_deg=0.0, mode="slide",
                                             end_displacement_nm=0.6), 0.0025),
    "fig3 peel L=7": (dict(length_nm=7.0, width_nm=1.0, angle_deg=0.0, mode="peel", end_displacement_nm=6.0), 0.01),
}


def run_once(kw, step):
    model, path, info = build(Case(**kw))
    t0 = time.perf_counter()
    states = solve_path(model, path, SolverOptions(step_nm=step))
    wall = time.perf_counter() - t0
    its = np.array([s.iterations for s in states[1:]])
    return wall, len(states), its, info


def bench(name, kw, step, repeats):
    walls = []
    for _ in range(repeats):
        wall, n, its, info = run_once(kw, step)
        walls.append(wall)
    print(f"{name:34s} {statistics.median(walls):7.3f} s  (median of {repeats}; min {min(walls):.3f})  "
          f"{n:4d} steps  Newton its/step mean {its.mean():.2f} median {np.median(its):.0f} max {its.max()}  "
          f"dofs {info['dofs']}")
    return statistics.median(walls)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="one run each, no length sweep")
    args = ap.parse_args(argv)
    reps = 1 if args.quick else 5
    print(f"machine: {platform.machine()} {platform.processor() or ''} {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, numpy {np.__version__}, {platform.system()} {platform.release()}")
    run_once(*CASES["fig3 peel L=7"])  # warm-up (imports, caches)
    for name, (kw, step) in CASES.items():
        bench(name, kw, step, reps if "fig4" in name else max(1, reps - 2))
    if args.quick:
        return 0
    print("\ntime vs length (0 -> 0.6 nm, step 0.0025; mesh lambda_x/5 -> dofs ~ L):")
    for label, extra in (("constrained zigzag", dict(lateral="fixed", normal="fixed")), ("unconstrained zigzag", {})):
        rows = []
        for L in (50.0, 150.0, 450.0):
            kw = dict(length_nm=L, width_nm=1.0, angle_deg=0.0, mode="slide", end_displacement_nm=0.6, **extra)
            walls = [run_once(kw, 0.0025)[0] for _ in range(3)]
            _, n, its, info = run_once(kw, 0.0025)
            rows.append((L, statistics.median(walls), info["dofs"], its.mean()))
        for L, w, dofs, it in rows:
            print(f"  {label:22s} L = {L:5.0f} nm  {w:7.3f} s  dofs {dofs:5d}  its/step {it:.2f}")
        (L0, w0, *_), (L2, w2, *_) = rows[0], rows[-1]
        print(f"  {label:22s} growth exponent d ln t / d ln L = {np.log(w2 / w0) / np.log(L2 / L0):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
