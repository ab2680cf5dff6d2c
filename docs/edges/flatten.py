"""Which part of the relaxed edge the flat-layer site energies explain: the b = 2 nm ribbons re-shaped four ways.

    python docs/edges/flatten.py      # writes docs/edges/flatten.json and prints the table

For the built shape, the relaxed shape, the relaxed shape flattened (every atom at the carbons' mean height, the
in-plane relaxation kept) and the heights alone (the relaxed heights, every atom at its built in-plane site plus the
mean shift), the KC energy of the rigid ribbon at a few translations against the exact flat-layer sum
sum_i A0 [U(u_i) + sigma_i Ũ(u_i)] over its carbons (u_i each carbon's own displacement from its built AB site,
sigma_i its sublattice; continuum.potential.sublattice_asymmetry).  Where the shape is flat the sum must agree up to
the bulk fit's own error; where it does not, the difference is what tilted KC normals add.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from gnrvdw.atomistic.edge_runs import EdgeJob, edge_geometry
from gnrvdw.continuum.potential import evaluate, sublattice_asymmetry
from gnrvdw.fitting.edges import bulk_interface

HERE = Path(__file__).resolve().parent
SHIFTS_NM = ((0.0, 0.0, 0.0), (0.05, 0.0, 0.0), (0.0, 0.05, 0.0), (0.0, 0.142, 0.0))


def site_sum_eV(job: EdgeJob, shape, t, ip) -> float:
    a0 = 3.0 * np.sqrt(3.0) / 4.0 * ip.bond_nm ** 2
    c = job.carbon
    box = job.geom["box_A"] / 10.0
    d = (shape - job.x0)[c] / 10.0
    d[:, :2] -= box * np.round(d[:, :2] / box)
    u = d + np.asarray(t)
    u[:, 2] += job.x0[c, 2] / 10.0 - ip.z0_nm
    sig = job.sublattice[c]
    return float(np.sum(a0 * (evaluate(u, ip, 0)[0] + sig * sublattice_asymmetry(u, ip, 0)[0])))


def main() -> None:
    ip = bulk_interface()
    out, lines = {}, ["| ribbon | shape | translation nm | MD - flat-layer sum, meV per nm of edge |", "| --- | --- | --- | --- |"]
    for angle, kind in ((0, "zigzag"), (90, "armchair")):
        g = edge_geometry(2.0, angle)
        edge_nm = 2.0 * g["axial_length_A"] / 10.0
        with EdgeJob(g) as job:
            job.relax()
            rel, c, rib = job.shape.copy(), job.carbon, job.rib
            flat = rel.copy()
            flat[rib, 2] = rel[c, 2].mean()
            heights = rel.copy()
            heights[rib, :2] = job.x0[rib, :2] + (rel[c, :2] - job.x0[c, :2]).mean(axis=0)
            for name, shape in (("built", job.x0), ("relaxed", rel), ("flattened", flat), ("heights only", heights)):
                job.shape = shape
                for t in SHIFTS_NM:
                    diff = (job.kc_energy_eV(t) - site_sum_eV(job, shape, t, ip)) / edge_nm * 1e3
                    out.setdefault(kind, {}).setdefault(name, []).append({"shift_nm": t, "md_minus_sites_meV_per_nm": diff})
                    lines.append(f"| {kind} b = 2 | {name} | {t} | {diff:.3f} |")
    (HERE / "flatten.json").write_text(json.dumps(out, indent=1))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
