"""Timing of the elastic-constant LAMMPS runs.

Median of several runs on this machine; how a single relaxation grows with the
number of atoms (periodic sheet supercells, nanotubes), and the whole
``fit_elastic`` (REBO) end to end.

    /tmp/venv/bin/python benchmarks/bench_elastic.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time

from gnrvdw.atomistic import elastic_runs as er
from gnrvdw.fitting.elastic import fit_elastic


def median_time(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--intralayer", default="rebo")
    args = ap.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}; median of {args.repeat}")
    sheet = er.relax_flat_sheet(args.intralayer, reps=(1, 1))
    print("\nuniaxial point (box/relax transverse + atoms), periodic sheet:")
    print(f"{'atoms':>8} {'time_ms':>10} {'us/atom':>10}")
    for reps in [(1, 1), (3, 2), (6, 4), (12, 8), (24, 16)]:
        n = 4 * reps[0] * reps[1]
        t = median_time(lambda: er.uniaxial_stretch(args.intralayer, "zigzag", [2e-3], reps=reps, sheet=sheet),
                        args.repeat)
        print(f"{n:>8d} {t * 1e3:>10.2f} {t / n * 1e6:>10.1f}")
    print("\nrelaxed armchair (n,n) nanotube, one period:")
    print(f"{'atoms':>8} {'time_ms':>10} {'us/atom':>10}")
    for n in (5, 10, 20, 40, 80):
        t = median_time(lambda: er.relax_nanotube(args.intralayer, "armchair", n, sheet), args.repeat)
        print(f"{4 * n:>8d} {t * 1e3:>10.2f} {t / (4 * n) * 1e6:>10.1f}")
    with tempfile.TemporaryDirectory() as tmp:
        t = median_time(lambda: fit_elastic(args.intralayer, tmp, progress=False), max(1, args.repeat // 2))
    print(f"\nfit_elastic({args.intralayer!r}) end to end (LAMMPS + fits + plots): {t:.2f} s")


if __name__ == "__main__":
    main()
