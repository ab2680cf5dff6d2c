"""Measure the edge excess of the interface energy: rigid axially-periodic ribbons on KC-full, built and relaxed.

    python docs/edges/measure.py            # LAMMPS runs (cached in docs/edges/profiles.json), then the tables
    python docs/edges/measure.py --tables   # the tables from the cached runs only

For zigzag (0 deg) and armchair (90 deg) ribbons of widths b = 1, 2, 4 nm (:func:`atomistic.edge_runs.edge_geometry`:
periodic along the axis, so the ribbon has its two long edges and no ends; H-passivated; CC.KC-full, 16 A, taper on,
the default scenes' interface) it records, for the built ribbon and for the ribbon relaxed with the substrate rigid:

* the relaxed shape (mean shift, width change of the edge rows, roll, edge-row heights) and the axial force the
  periodic box holds on the ribbon (an edge stress);
* the KC energy of the rigidly translated ribbon along two lines of registries in the paper frame, x (zigzag
  direction, one period sqrt3 a) and y (armchair, one period 3a: AB 0, AA +a, BA -a, SP -a/2), and against height at
  AB, AA, SP, a 5-point stencil about the shape for the rigid-translation stiffness, and a 6 x 9 grid of registries
  over one rectangular cell (the plane: what fixes the edge energy off the two lines).

Then :mod:`fitting.edges` subtracts the bulk continuum (the bundled fit interface_CC.KC-full_md, evaluated at the
ribbon's mean registry and height, times the carbons' area N_C A0) and writes the tables into
docs/edges/summary.json.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from gnrvdw.atomistic.edge_runs import EdgeJob, edge_geometry
from gnrvdw.fitting.edges_tables import edge_tables, write_summary

HERE = Path(__file__).resolve().parent
RAW = HERE / "profiles.json"
A_NM = 0.142
WIDTHS_NM = (1.0, 2.0, 4.0)
ANGLES = (0, 90)
X_LINE = np.linspace(0.0, 1.0, 13) * np.sqrt(3.0) * A_NM
Y_LINE = np.linspace(-0.5, 0.5, 19) * 3.0 * A_NM
DZ_NM = np.array([-0.03, -0.02, -0.01, 0.0, 0.01, 0.02, 0.03])
HEIGHT_SITES = {"AB": (0.0, 0.0), "AA": (0.0, A_NM), "SP": (0.0, -0.5 * A_NM)}
STENCIL_NM = np.array([-0.004, -0.002, 0.0, 0.002, 0.004])
#: a grid of registries over one rectangular cell (sqrt3 a x 3a), so that the fit sees the plane, not only two lines
GRID_NM = [(x, y) for x in np.arange(6) / 6 * np.sqrt(3.0) * A_NM for y in (np.arange(9) / 9 - 0.5) * 3.0 * A_NM]


def _scan(job: EdgeJob) -> dict:
    out = {"x_line": [job.kc_energy_eV((t, 0.0, 0.0)) for t in X_LINE],
           "y_line": [job.kc_energy_eV((0.0, t, 0.0)) for t in Y_LINE],
           "heights": {k: [job.kc_energy_eV((x, y, dz)) for dz in DZ_NM] for k, (x, y) in HEIGHT_SITES.items()},
           "stencil_x": [job.kc_energy_eV((t, 0.0, 0.0)) for t in STENCIL_NM],
           "stencil_y": [job.kc_energy_eV((0.0, t, 0.0)) for t in STENCIL_NM],
           "plane": [job.kc_energy_eV((x, y, 0.0)) for x, y in GRID_NM]}
    job.kc_energy_eV()
    out["axial_force_eV_per_A"] = job.ribbon_axial_force_eV_per_A()
    out["shape"] = job.shape_summary()
    return out


def measure_one(width_nm, angle: int) -> dict:
    geom = edge_geometry(width_nm, angle)
    t0 = time.time()
    rec = {"width_nm": width_nm, "angle_deg": angle, "n_carbon": geom["n_carbon"], "n_hydrogen": geom["n_hydrogen"],
           "n_substrate": geom["n_substrate"], "axial_length_nm": geom["axial_length_A"] / 10.0,
           "effective_width_nm": geom["effective_width_nm"], "spacing_nm": float(geom["positions_A"][0, 2] / 10.0)}
    with EdgeJob(geom) as job:
        rec["built"] = _scan(job)
        if width_nm is not None:
            job.relax()
            rec["relaxed"] = _scan(job)
    rec["seconds"] = time.time() - t0
    return rec


def main(argv) -> None:
    raw = json.loads(RAW.read_text()) if RAW.exists() else {}
    if "--tables" not in argv:
        raw["grid"] = {"x_line_nm": X_LINE.tolist(), "y_line_nm": Y_LINE.tolist(), "dz_nm": DZ_NM.tolist(),
                       "height_sites_nm": HEIGHT_SITES, "stencil_nm": STENCIL_NM.tolist(), "bond_nm": A_NM,
                       "plane_nm": [[float(x), float(y)] for x, y in GRID_NM],
                       "kc": "CC.KC-full, kolmogorov/crespi/full 16 A, taper 1; REBO CH.rebo; H in REBO only"}
        for angle in ANGLES:
            for w in (None, *WIDTHS_NM):
                key = f"{'zigzag' if angle == 0 else 'armchair'}_{'sheet' if w is None else f'b{w:g}'}"
                if key in raw:
                    continue
                raw[key] = measure_one(w, angle)
                print(f"{key}: {raw[key]['n_carbon']} C, {raw[key]['seconds']:.1f} s", flush=True)
                RAW.write_text(json.dumps(raw, indent=1))
    summary = edge_tables(raw)
    write_summary(summary, HERE / "summary.json")
    print(summary["markdown"])


if __name__ == "__main__":
    main(sys.argv[1:])
