"""What the runner's bookkeeping costs next to the solver: the Fig 4 scene (constrained zigzag slide, 0.6 nm in
0.0025 nm steps) at three lengths, median of several runs each.

    python benchmarks/bench_runner.py [--repeats 5] [--lengths 50,150,450]

Columns: the solver alone (library API: build + solve_path, nothing written), the runner without curve.png and
without the error estimate (recording every step, fields every 10 steps, checkpoints, result.json, curve.csv,
fields.npz), with curve.png, and with both (what ``gnrvdw run`` does); the bookkeeping fraction (runner without
plot - solver) / solver, and the plot's and the error estimate's own costs (the estimate is a second, coarser
solve: validation.accuracy).  Everything in one process
after a warm-up run, so imports (numpy, scipy, matplotlib) are not counted -- a `gnrvdw run` pays them once.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

from gnrvdw.continuum.plan import build
from gnrvdw.continuum.solver import SolverOptions, solve_path
from gnrvdw.validation import runner
from gnrvdw.validation.engines.continuum_engine import case_of
from gnrvdw.validation.scene import load_scene, scene_from_mapping

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "slide_zigzag_constrained.toml"


def scene_of(length_nm: float):
    d = load_scene(EXAMPLE).to_dict()
    d.pop("version")
    d["ribbon"]["length_nm"] = length_nm
    return scene_from_mapping(d)


def solver_s(scene) -> float:
    t = time.perf_counter()
    model, path, _ = build(case_of(scene))
    solve_path(model, path, SolverOptions(step_nm=scene.loading.step_nm))
    return time.perf_counter() - t


def runner_s(scene, plots: bool, estimate: bool = False) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        runner.run(scene, "continuum", Path(tmp) / "out", progress=False, plots=plots, error_estimate=estimate)
        return time.perf_counter() - t


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--lengths", default="50,150,450")
    args = ap.parse_args()
    print(f"# {platform.node()}, {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"load {os.getloadavg()[0]:.2f}; median of {args.repeats}")
    print("| L nm | solver s | runner, no plot s | + curve.png s | + error estimate s | bookkeeping / solver | "
          "plot s | estimate s |")
    print("|---|---|---|---|---|---|---|---|")
    runner_s(scene_of(50.0), True)      # warm-up: imports, matplotlib's font cache
    for L in (float(x) for x in args.lengths.split(",")):
        sc = scene_of(L)
        a = statistics.median(solver_s(sc) for _ in range(args.repeats))
        b = statistics.median(runner_s(sc, False) for _ in range(args.repeats))
        c = statistics.median(runner_s(sc, True) for _ in range(args.repeats))
        e = statistics.median(runner_s(sc, True, True) for _ in range(args.repeats))
        print(f"| {L:g} | {a:.3f} | {b:.3f} | {c:.3f} | {e:.3f} | {(b - a) / a:+.1%} | {c - b:.3f} | {e - c:.3f} |",
              flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
