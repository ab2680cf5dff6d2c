"""Benchmark of the atomistic-dc fidelity ([atomistic] substrate = "dc") against full KC on the L = 5 nm scenes.

Prints, on the same machine in one run:
  * the cost of one force call (energy + forces, ``run 0``, np = 1, median of ``--repeat`` x 5) of the scene's
    built system with the substrate's atoms and KC, and with the substrate field instead (no substrate atoms);
  * per scene, three ways through the CLI (``gnrvdw run --engine lammps``, the engine's defaults otherwise):
    full KC, dc (the field with the normals' first-order term) and dcflat (``dc_normals = false``): force calls,
    wall per curve, wall per force call inside the runs, and each dc curve's error against full KC -- peak
    force, max |dF| of the controlled force at the shared displacements, the slips.

Measured (2-core VM, load ~3, np 1, ``--scenes zz_c,zz_u,peel``, defaults): one force call full KC 19-21 ms, dc
1.7-1.8 ms (10.6-11.8x), dcflat 0.9 ms (21-24x); per curve dc 5-6x less wall; peak force dc +0.17 % (zz_c),
+2.19 % (zz_u), -0.31 % (peel); dcflat +5.91 %, +2.23 %, -0.13 %.  ``--scenes ac_c`` (load 7.5): one force call
full KC 115 ms, dc 12.8 ms (9.0x), dcflat 6.2 ms (18.5x); per curve dc 5.4x, dcflat 11.2x less wall; peak dc
+0.14 %, dcflat +0.16 %; max |dF| 0.17 % / 0.39 % of the peak.  One force call, all four scenes (``--end-nm 0.0125
--peel-end-nm 0.02 --repeat 10``, load ~2, after the normals' cross products were written out): full KC 18.2-21.6 ms,
dc 1.55-2.11 ms: zz_c 11.9x, zz_u 12.9x, ac_c 8.6x, peel 11.2x (ac_c 8.1x and 10.0x in two other runs: its field
evaluation costs 1.04 ms against zz_c's 0.87 and its full KC call is the cheapest).

    nice -n 5 python benchmarks/bench_lammps_dc.py [--scenes zz_c,zz_u,ac_c,peel] [--end-nm 0.15] [--peel-end-nm 0.3]
                                                   [--step-nm 0.0125] [--out DIR]

The scenes are benchmarks/bench_lammps.py's (the examples/ files), shortened to ``--end-nm`` (``--peel-end-nm``)
with steps of ``--step-nm``: a quick look, not the full curves.  The field itself is computed once and cached
(GNRVDW_CACHE); the first dc run of a fresh cache spends ~10 s on it, which the wall of that run includes.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import statistics
from pathlib import Path

# the scene runner and the curve comparison of the sibling benchmark (the script's folder is on sys.path)
import bench_lammps
from gnrvdw.atomistic.quasistatic.simulation import RibbonSimulation
from gnrvdw.atomistic.substrate_field import SubstrateField, without_substrate
from gnrvdw.examples import EXAMPLES_DIR
from gnrvdw.validation.engines import lammps_engine
from gnrvdw.validation.scene import load_scene

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


#: full KC; the field with the first-order normal term (the default of substrate = "dc"); the field alone
WAYS = {"full": {"substrate": "atoms"}, "dc": {"substrate": "dc"}, "dcflat": {"substrate": "dc", "dc_normals": False}}


def force_call_costs(name: str, repeat: int) -> dict:
    """Median wall of one force call of the scene's system, full KC and dc (np = 1)."""
    scene = load_scene(EXAMPLES_DIR / bench_lammps.SCENES[name])
    opts = lammps_engine._resolved(scene)
    system = lammps_engine.system_for(scene, opts)
    inter = lammps_engine._interactions(opts)
    field, _ = lammps_engine._substrate_field(opts, system)
    out = {"ribbon_atoms": int(system.ribbon.sum()), "substrate_atoms": int(system.substrate.sum())}
    flat = SubstrateField.from_mapping({k: v for k, v in field.to_mapping().items() if k != "tilt_eV"})
    for way, (sysm, fld) in (("full", (system, None)), ("dc", (without_substrate(system), field)),
                             ("dcflat", (without_substrate(system), flat))):
        with RibbonSimulation(sysm, inter, substrate_field=fld) as sim:
            out[f"{way}_ms"] = 1e3 * statistics.median(sim.force_call_s(5) for _ in range(repeat))
    out["ratio"] = out["full_ms"] / out["dc_ms"]
    out["ratio_flat"] = out["full_ms"] / out["dcflat_ms"]
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenes", default=",".join(bench_lammps.SCENES),
                    help=f"comma list of {', '.join(bench_lammps.SCENES)}")
    ap.add_argument("--end-nm", type=float, default=0.15, help="end displacement of the slides, nm")
    ap.add_argument("--peel-end-nm", type=float, default=0.3, help="end displacement of the peel, nm")
    ap.add_argument("--step-nm", type=float, default=0.0125, help="load step, nm")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--out", default="/tmp/gnrvdw_bench_lammps_dc")
    args = ap.parse_args()
    names = [n for n in args.scenes.split(",") if n]
    for n in names:
        if n not in bench_lammps.SCENES:
            ap.error(f"--scenes: unknown {n!r}; allowed {', '.join(bench_lammps.SCENES)}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(f"machine: {platform.node()} {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}; np 1; load average {os.getloadavg()}")
    report = {"machine": {"cores": os.cpu_count(), "platform": platform.platform()}, "args": vars(args),
              "force_calls": {}, "runs": [], "comparisons": {}}
    print("\none force call (run 0, median), the scene's built system:")
    for n in names:
        c = force_call_costs(n, args.repeat)
        report["force_calls"][n] = c
        print(f"{n:6} {c['ribbon_atoms']} ribbon + {c['substrate_atoms']} substrate atoms: full KC {c['full_ms']:.2f} ms, "
              f"dc {c['dc_ms']:.2f} ms ({c['ratio']:.1f}x cheaper), dc without normals {c['dcflat_ms']:.2f} ms "
              f"({c['ratio_flat']:.1f}x)", flush=True)

    # the bench_lammps runner with this benchmark's ways and load step
    bench_lammps.WAYS.update(WAYS)
    text0 = bench_lammps.scene_text

    def scene_text(name, end_nm, way):
        return re.sub(r"step_nm = [0-9.]+", f"step_nm = {args.step_nm}", text0(name, end_nm, way), count=1)

    bench_lammps.scene_text = scene_text
    print("\n" + bench_lammps.HEADER)
    for n in names:
        rows = {}
        for w in WAYS:
            r = bench_lammps.run_scene(n, w, out, 1, args.peel_end_nm if n == "peel" else args.end_nm)
            rows[w] = r
            report["runs"].append(r)
            print(bench_lammps.row_line(r), flush=True)
        if any("error" in r for r in rows.values()):
            continue
        for w in ("dc", "dcflat"):
            c = bench_lammps.compare(rows["full"], rows[w])
            report["comparisons"][f"{n} {w}"] = c
            print(bench_lammps.comparison_line(n, f"{w} vs full", c), flush=True)
    print(f"\nload average at the end {os.getloadavg()}")
    (out / "bench_lammps_dc.json").write_text(json.dumps(report, indent=1, default=float) + "\n")
    print(f"-> {out / 'bench_lammps_dc.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
