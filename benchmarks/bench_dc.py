"""Speed of the DC atom-monolayer energy W_DC (fitting.dc) beside LAMMPS for the same points.

Usage:  /tmp/venv/bin/python benchmarks/bench_dc.py [--lammps-points N]

Prints the machine, the median of several runs of W_DC for N = 1e2 .. 3e4 random
points (x, y in a 6 A square, z in 2.8-6 A) for both variants, the growth
exponent of the time with N, and LAMMPS's time (atomistic.references, many probe
atoms per ``run 0``) for 1e4 of the same points, with the largest difference of
the LAMMPS-equivalent variant from LAMMPS.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np

from gnrvdw.atomistic.references import KCSetup, atom_monolayer_energies_eV
from gnrvdw.fitting.dc import AtomMonolayer, make_variant
from gnrvdw.fitting.kc import read_kc_file


def _points(n, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-3, 3, n), rng.uniform(-3, 3, n), rng.uniform(2.8, 6.0, n)


def _median_time(fn, repeat):
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--lammps-points", type=int, default=10_000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}, numpy {np.__version__}")
    kc = read_kc_file("CC.KC-full")
    sizes = [100, 1000, 10_000, 30_000]
    for name in ("paper", "lammps"):
        W = AtomMonolayer(kc, make_variant(name))
        times = []
        for n in sizes:
            x, y, z = _points(n)
            times.append(_median_time(lambda: W(x, y, z), args.repeat if n <= 10_000 else 3))
        slope = np.polyfit(np.log(sizes[1:]), np.log(times[1:]), 1)[0]
        row = ", ".join(f"N={n}: {t * 1e3:.1f} ms" for n, t in zip(sizes, times))
        print(f"W_DC {name:6s} (r_cut {W.variant.rcut_A:g} A, {len(W.atoms)} sheet atoms): {row}; "
              f"time ~ N^{slope:.2f}")
    n = args.lammps_points
    x, y, z = _points(n, seed=1)
    W = AtomMonolayer(kc, make_variant("lammps"))
    t = time.perf_counter()
    ref = 1e3 * atom_monolayer_energies_eV(x / 10, y / 10, z / 10, KCSetup())
    t_lmp = time.perf_counter() - t
    t_dc = _median_time(lambda: W(x, y, z), args.repeat)
    diff = np.abs(W(x, y, z) - ref).max()
    print(f"same {n} points: LAMMPS KC-full (16 A, taper 0; ~28 probes per run 0) {t_lmp:.2f} s, "
          f"W_DC lammps variant {t_dc * 1e3:.1f} ms (median of {args.repeat}); "
          f"max |W_DC - LAMMPS| = {diff:.2e} meV")


if __name__ == "__main__":
    main()
