"""Benchmark of the LAMMPS engine on the MD scenes the validation matches (issue 4).

Scenes: peel (zigzag, b = 1 nm, L = 7 nm, delta_z 0 -> 4 nm); zigzag and armchair slides
(L = 20 nm, b = 1 nm) constrained (lateral and normal fixed) and unconstrained.  Each runs
through the CLI (``gnrvdw run --engine lammps``, optionally under ``mpirun -np N``) and we report
the peak force, the initial stiffness, the wall time and ribbon-atom-steps per second
(ribbon atoms x load steps / wall seconds spent minimising).  Then the cost of one force
call (energy + forces) with the trimmed and with a full periodic substrate, for growing L.

    /tmp/venv/bin/python benchmarks/bench_lammps.py [--np 2] [--coarse] [--only peel_L7,slide_zz_c]
                                                    [--slide-end 0.3] [--skip-force-calls] [--out DIR]

``--coarse`` uses 5x coarser load steps (peel 0.05 nm, slides 0.0125 nm) so the whole set fits in
minutes on 2 cores; the default steps are the scenes' (peel 0.01 nm, slides 0.0025 nm).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

SCENES = {
    "peel_L7": dict(length=7.0, orientation="zigzag", mode="peel", end=4.0, step=0.01, lateral="free", normal="free"),
    "slide_zz_c": dict(length=20.0, orientation="zigzag", mode="slide", end=0.3, step=0.0025, lateral="fixed", normal="fixed"),
    "slide_zz_u": dict(length=20.0, orientation="zigzag", mode="slide", end=0.3, step=0.0025, lateral="free", normal="free"),
    "slide_ac_c": dict(length=20.0, orientation="armchair", mode="slide", end=0.3, step=0.0025, lateral="fixed", normal="fixed"),
    "slide_ac_u": dict(length=20.0, orientation="armchair", mode="slide", end=0.3, step=0.0025, lateral="free", normal="free"),
}


def scene_text(name: str, sc: dict, coarse: bool) -> str:
    step = sc["step"] * 5 if coarse else sc["step"]
    return f"""name = "{name}"
[ribbon]
length_nm = {sc['length']}
width_nm = 1.0
orientation = "{sc['orientation']}"
[loading]
mode = "{sc['mode']}"
end_displacement_nm = {sc['end']}
step_nm = {step}
[constraints]
lateral = "{sc['lateral']}"
normal = "{sc['normal']}"
[atomistic]
dump_every = 10
restart_every = 20
[output]
fields_every = 10
"""


def run_scene(name: str, sc: dict, out: Path, nprocs: int, coarse: bool) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{name}.toml"
    path.write_text(scene_text(name, sc, coarse))
    cmd = [sys.executable, "-m", "validation.cli", "run", str(path), "--engine", "lammps",
           "--out", str(out / name), "--no-progress"]
    if nprocs > 1:
        cmd = [str(Path(sys.executable).parent / "mpirun"), "-np", str(nprocs)] + cmd
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=HERE.parent)
    wall = time.perf_counter() - t
    if p.returncode != 0:
        return {"name": name, "error": (p.stderr.strip().splitlines() or ["?"])[-1], "wall_s": wall}
    res = json.loads((out / name / "result.json").read_text())
    m, model = res["metrics"], res["model"]
    steps = len(res["curve"]["end_displacement_nm"])
    return {"name": name, "ribbon_atoms": model["atoms"]["n_ribbon"], "substrate_atoms": model["atoms"]["n_substrate"],
            "steps": steps, "step_nm": float(res["scene"]["loading"]["step_nm"]),
            "peak_force_nN": m["peak_force_nN"], "peak_nN": m["peak_nN"],
            "initial_stiffness_N_per_m": m["initial_stiffness_N_per_m"], "steady_force_nN": m.get("steady_force_nN"),
            "wall_s": wall, "iterations_per_step": res["iterations"]["per_step_mean"],
            "ribbon_atom_steps_per_s": model["ribbon_atom_steps_per_s"], "nprocs": nprocs}


def force_call_costs(lengths=(2.5, 5.0, 10.0, 20.0), repeats=5) -> list[dict]:
    from atomistic.build import build_system
    from atomistic.lammps_run import RibbonSimulation

    rows = []
    for L in lengths:
        row = {"length_nm": L}
        for kind, periodic in (("trimmed", False), ("periodic", True)):
            s = build_system(L, 1.0, 0.0, periodic=periodic)
            with RibbonSimulation(s) as sim:
                times = [sim.force_call_s(1) for _ in range(repeats)]
                e, f = sim.evaluate()
                row[kind] = {"substrate_atoms": int(s.substrate.sum()), "ribbon_atoms": int(s.ribbon.sum()),
                             "force_call_ms": 1e3 * statistics.median(times), "energy_eV": e,
                             "ribbon_forces": f[sim.ribbon_idx]}
        diffE = abs(row["trimmed"]["energy_eV"] - row["periodic"]["energy_eV"])
        diffF = float(abs(row["trimmed"]["ribbon_forces"] - row["periodic"]["ribbon_forces"]).max())
        for kind in ("trimmed", "periodic"):
            row[kind].pop("ribbon_forces")
        row["dE_eV"], row["dF_eV_per_A"] = diffE, diffF
        rows.append(row)
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--np", type=int, default=2)
    ap.add_argument("--coarse", action="store_true")
    ap.add_argument("--only", default="")
    ap.add_argument("--out", default="/tmp/gnrvdw_bench_lammps")
    ap.add_argument("--skip-force-calls", action="store_true")
    ap.add_argument("--slide-end", type=float, default=None, help="end displacement of the slides, nm (0.3)")
    args = ap.parse_args()
    out = Path(args.out)
    names = [n for n in SCENES if not args.only or n in args.only.split(",")]
    if args.slide_end:
        for n in SCENES:
            if SCENES[n]["mode"] == "slide":
                SCENES[n]["end"] = args.slide_end
    print(f"machine: {platform.node()} {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}; mpirun -np {args.np}; {'coarse' if args.coarse else 'scene'} steps")
    report = {"machine": {"cores": os.cpu_count(), "platform": platform.platform()}, "np": args.np,
              "coarse": args.coarse, "scenes": [], "force_calls": []}
    if not args.skip_force_calls:
        print("\nforce call (energy + forces, np=1, median of 5), zigzag b = 1 nm:")
        print(f"{'L nm':>6} {'ribbon':>7} {'sub trim':>9} {'ms trim':>8} {'sub per':>8} {'ms per':>7} {'|dE| eV':>9} {'|dF| eV/A':>10}")
        for r in force_call_costs():
            t, p = r["trimmed"], r["periodic"]
            print(f"{r['length_nm']:6.1f} {t['ribbon_atoms']:7d} {t['substrate_atoms']:9d} {t['force_call_ms']:8.1f} "
                  f"{p['substrate_atoms']:8d} {p['force_call_ms']:7.1f} {r['dE_eV']:9.1e} {r['dF_eV_per_A']:10.1e}")
            report["force_calls"].append(r)
    print("\nscenes:")
    print(f"{'scene':12} {'atoms':>6} {'steps':>6} {'peak nN':>8} {'K0 N/m':>8} {'steady':>7} {'it/step':>8} "
          f"{'wall s':>8} {'atom-steps/s':>13}")
    for n in names:
        r = run_scene(n, SCENES[n], out, args.np, args.coarse)
        report["scenes"].append(r)
        if "error" in r:
            print(f"{n:12} FAILED after {r['wall_s']:.0f} s: {r['error']}")
            continue
        st = r["steady_force_nN"]
        print(f"{n:12} {r['ribbon_atoms']:6d} {r['steps']:6d} {r['peak_force_nN']:8.3f} "
              f"{r['initial_stiffness_N_per_m']:8.2f} {st if st is None else round(st, 3)!s:>7} "
              f"{r['iterations_per_step']:8.0f} {r['wall_s']:8.1f} {r['ribbon_atom_steps_per_s']:13.1f}", flush=True)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_lammps.json").write_text(json.dumps(report, indent=1, default=float) + "\n")
    print(f"\n-> {out / 'bench_lammps.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
