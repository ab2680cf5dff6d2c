"""Cost of the continuum error estimate (validation.accuracy) against the run it estimates.

    python benchmarks/bench_accuracy.py [--repeat 5] [examples/peel_L7.toml ...]

For each scene (default: the examples below): the median wall time of the run in memory and of
``error_estimate(scene, metrics, curve)`` (one coarser rerun, mesh and step x2, cut past the first peak),
their ratio, where the rerun stopped, and the estimates.  The machine is printed with the table.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
import tomllib
from pathlib import Path

from gnrvdw.examples import example_path
from gnrvdw.validation.accuracy import error_estimate
from gnrvdw.validation.runner import run_in_memory
from gnrvdw.validation.scene import scene_from_mapping

DEFAULT = ["peel_L7", "peel_fixed_zigzag_L100", "slide_zigzag_constrained", "slide_zigzag_unconstrained",
           "slide_zigzag_unconstrained_L5", "slide_armchair_unconstrained"]


def _run(scene):
    res = run_in_memory(scene)
    return res["metrics"], res["curve"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenes", nargs="*")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    paths = [Path(p) for p in args.scenes] or [example_path(n) for n in DEFAULT]
    print(f"machine: {platform.processor() or platform.machine()}, python {platform.python_version()}; "
          f"median of {args.repeat}")
    print(f"{'scene':34s} {'run s':>7s} {'est. s':>7s} {'frac':>5s} {'cut nm':>7s}  estimates (rel.)")
    for path in paths:
        scene = scene_from_mapping(tomllib.loads(path.read_text()), source_path=path)
        t_run, t_est = [], []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            m, c = _run(scene)
            t_run.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            e = error_estimate(scene, m, c)
            t_est.append(time.perf_counter() - t0)
        r, s = statistics.median(t_run), statistics.median(t_est)
        cut = e["coarse_run"]["end_displacement_nm"] if e["coarse_run"] else float("nan")
        ests = ", ".join(f"{k.split('_')[0]} {v['rel']:.2%}" for k, v in e["metrics"].items() if v["rel"] is not None)
        print(f"{path.stem:34s} {r:7.3f} {s:7.3f} {s / r:5.2f} {cut:7.3g}  {ests}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
