"""Plate against rod at b = 1 nm: peak force and initial stiffness of the four slides (zigzag / armchair,
constrained / unconstrained laterally, normal free), L = 100 nm by default.  Writes docs/plate/compare_rod.json.

    nice -n 10 python docs/plate/compare_rod.py [--length 100] [--mesh auto]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

import numpy as np  # noqa: E402

from gnrvdw.continuum.plate import build as plate_build, solver_options  # noqa: E402
from gnrvdw.continuum.case import Case  # noqa: E402
from gnrvdw.continuum.plan import build  # noqa: E402
from gnrvdw.continuum.ribbon import fields_for  # noqa: E402
from gnrvdw.continuum.solver import SolverOptions, solve_path  # noqa: E402
from gnrvdw.units import EV_PER_NM_IN_NN  # noqa: E402
from gnrvdw.validation.metrics import initial_stiffness  # noqa: E402

CASES = [("zigzag", 0.0, "fixed", 0.3), ("zigzag", 0.0, "free", 0.3), ("armchair", 90.0, "fixed", 0.45),
         ("armchair", 90.0, "free", 0.45)]


def curve(model, path, step, plate=False):
    t = time.perf_counter()
    st = solve_path(model, path, solver_options(step) if plate else SolverOptions(step_nm=step))
    d = np.array([s.t for s in st])
    F = np.array([s.reaction[0] for s in st]) * EV_PER_NM_IN_NN
    return float(F.max()), initial_stiffness(d, F), time.perf_counter() - t


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--length", type=float, default=100.0)
    ap.add_argument("--mesh", default="auto")
    ap.add_argument("--step", type=float, default=0.0025)
    args = ap.parse_args(argv)
    mesh = args.mesh if args.mesh == "auto" else float(args.mesh)
    rows = []
    for orient, ang, lat, end in CASES:
        case = Case(args.length, 1.0, ang, "slide", end, lateral=lat, normal="free", mesh_nm=mesh)
        rp, rk, rt = curve(*build(case)[:2], args.step)
        pp, pk, pt = curve(*plate_build(case, fields_for(case)[0])[:2], args.step, plate=True)
        rows.append(dict(orientation=orient, lateral=lat, L_nm=args.length, mesh=args.mesh, rod_peak_nN=rp,
                         plate_peak_nN=pp, rod_K_N_per_m=rk, plate_K_N_per_m=pk, peak_diff=pp / rp - 1,
                         K_diff=pk / rk - 1, rod_s=rt, plate_s=pt))
        print(f"{orient:8s} lateral {lat:5s}: peak rod {rp:.4f} plate {pp:.4f} nN ({100 * (pp / rp - 1):+.2f} %), "
              f"K rod {rk:.4f} plate {pk:.4f} N/m ({100 * (pk / rk - 1):+.2f} %); {rt:.0f} s / {pt:.0f} s", flush=True)
    out = Path(__file__).resolve().parent / f"compare_rod_L{args.length:g}_{args.mesh}.json"
    out.write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
