"""Benchmark of the LAMMPS engine: the old way (grip moved, CG from there, every scene step) against the new
way (secant predictor, the grip-force stopping rule, adaptive load steps) on the four L = 5 nm MD scenes.

Scenes (b = 1 nm, hydrogen edges, the examples/ files): constrained zigzag slide, unconstrained zigzag slide,
constrained armchair slide (0.3 nm in steps of 0.0025 nm) and a 90-degree peel (1 nm in steps of 0.01 nm).
Each runs through the CLI (``gnrvdw run --engine lammps``, ``mpirun -np N`` when N > 1), both ways one after
the other on the same machine, and we print per scene and way: force calls (energy + force evaluations, the
minimiser's own count) per scene step, wall per curve, the energy balance of the curve (grip work - stored energy
over the steps without a slip: ~0 when the grip force is converged), and the curve difference new - old: peak
force, the slip displacements, max |dF| of the controlled force at the displacements both curves hold.  The machine load
(``os.getloadavg``) is printed before and after each run: the walls are only comparable under similar load.

    nice -n 5 python benchmarks/bench_lammps.py [--np 1] [--scenes zz_c,zz_u,ac_c,peel] [--end-nm 0.3]
                                                [--peel-end-nm 1.0] [--ways old,new] [--out DIR] [--force-call-costs]

``--end-nm`` / ``--peel-end-nm`` shorten the slides / the peel (a quick look); ``--ways old,new,ref`` adds the old
way converged by the grip-force rule (tells the old way's own error from the new way's); ``--force-call-costs`` adds the cost
of one force call with the trimmed and with a full periodic substrate for growing L.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))

SCENES = {
    "zz_c": "slide_zigzag_constrained_L5.toml",
    "zz_u": "slide_zigzag_unconstrained_L5.toml",
    "ac_c": "slide_armchair_constrained_L5.toml",
    "peel": "peel_L5.toml",
}
#: the [atomistic] keys of each way; everything else is the scene's (engine defaults)
WAYS = {
    "old": {"predictor": "none", "net_ftol_nN": 0.0, "adaptive_steps": False},
    "new": {"predictor": "quadratic", "net_ftol_nN": 0.002, "ftol_eV_per_nm": 0.05, "adaptive_steps": True,
            "adaptive_max_step_nm": 0.02, "adaptive_force_tol_nN": 0.2},
    # the old way's steps and start, converged by the grip-force rule: what the old curve would be if its
    # minimiser had converged the grip force (expensive; to tell the old way's own error from the new way's)
    "ref": {"predictor": "none", "net_ftol_nN": 0.002, "adaptive_steps": False},
}


def scene_text(name: str, end_nm: float | None, way: dict) -> str:
    text = (ROOT / "examples" / SCENES[name]).read_text()
    if end_nm is not None and end_nm > 0:
        text = re.sub(r"end_displacement_nm = [0-9.]+", f"end_displacement_nm = {end_nm}", text)
    extra = "".join(f"{k} = {json.dumps(v)}\n" for k, v in way.items())
    return text + "\n[atomistic]\ndump_every = 10\nrestart_every = 20\n" + extra


def energy_balance_eV(d, f, e, slip) -> float:
    """Sum over the steps without a slip of (grip work by the trapezoid rule - change of stored energy): ~0 on
    an equilibrium path (each step's trapezoid error is O(h^3)); a grip force that is off by dF adds ~dF x travel."""
    d, f, e = map(np.asarray, (d, f, e))
    w = 0.5 * (f[1:] + f[:-1]) * np.diff(d) / 1.602176634 * 10.0       # nN nm -> eV
    keep = ~np.asarray(slip[1:], bool)
    return float(np.sum((w - np.diff(e))[keep]))


def run_scene(name: str, way_name: str, out: Path, nprocs: int, end_nm: float | None) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{name}_{way_name}.toml"
    path.write_text(scene_text(name, end_nm, WAYS[way_name]))
    cmd = [sys.executable, "-m", "validation.cli", "run", str(path), "--engine", "lammps",
           "--out", str(out / f"{name}_{way_name}"), "--no-progress"]
    if nprocs > 1:
        cmd = [str(Path(sys.executable).parent / "mpirun"), "-np", str(nprocs)] + cmd
    load0 = os.getloadavg()[0]
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT,
                       env={**os.environ, "PYTHONPATH": str(ROOT)})
    wall = time.perf_counter() - t
    row = {"scene": name, "way": way_name, "wall_s": wall, "load_before": load0, "load_after": os.getloadavg()[0]}
    if p.returncode != 0:
        return {**row, "error": (p.stderr.strip().splitlines() or ["?"])[-1]}
    res = json.loads((out / f"{name}_{way_name}" / "result.json").read_text())
    c = res["curve"]
    axis = {"peel": "normal"}.get(name, "axial")
    step_nm = float(res["scene"]["loading"]["step_nm"])
    d = np.asarray(c["end_displacement_nm"])
    grid_steps = int(round(d[-1] / step_nm))
    calls = int(res["model"]["force_calls"])
    return {**row, "step_nm": step_nm, "axis": axis, "d_nm": d.tolist(), "force_nN": c["force_nN"][axis],
            "slips_nm": res["slips"]["end_displacement_nm"], "peak_nN": res["metrics"]["peak_force_nN"],
            "recorded_steps": len(d), "grid_steps": grid_steps, "force_calls": calls,
            "calls_per_scene_step": calls / max(grid_steps, 1),
            "calls_per_recorded_step": calls / max(len(d) - 1, 1),
            "iterations_per_step": res["iterations"]["per_step_mean"], "metrics": res["metrics"],
            "energy_balance_eV": energy_balance_eV(d, c["force_nN"][axis], c["energy_eV"], c["slip"])}


def compare(old: dict, new: dict) -> dict:
    """new - old: peak (relative), slips matched within one scene step, max |dF| at the shared displacements."""
    step = old["step_nm"]
    d_old, d_new = np.asarray(old["d_nm"]), np.asarray(new["d_nm"])
    f_old, f_new = np.asarray(old["force_nN"]), np.asarray(new["force_nN"])
    i_old = {int(round(x / step)): i for i, x in enumerate(d_old)}
    shared = [(i_old[int(round(x / step))], j) for j, x in enumerate(d_new) if int(round(x / step)) in i_old]
    df = max(abs(f_new[j] - f_old[i]) for i, j in shared)
    so, sn = list(old["slips_nm"]), list(new["slips_nm"])
    # every slip of either curve has one of the other within one scene step
    matched = (all(any(abs(a - b) <= step * (1 + 1e-6) for b in sn) for a in so)
               and all(any(abs(a - b) <= step * (1 + 1e-6) for a in so) for b in sn))
    return {"peak_rel": (new["peak_nN"] - old["peak_nN"]) / abs(old["peak_nN"]), "max_dF_nN": float(df),
            "shared_points": len(shared), "slips_match": matched,
            "speedup_wall": old["wall_s"] / new["wall_s"], "speedup_calls": old["force_calls"] / new["force_calls"]}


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
                row[kind] = {"substrate_atoms": int(s.substrate.sum()), "ribbon_atoms": int(s.ribbon.sum()),
                             "force_call_ms": 1e3 * statistics.median(times)}
        rows.append(row)
    return rows


def _slips(xs) -> str:
    return "[" + " ".join(f"{x:.4g}" for x in xs) + "]"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--np", type=int, default=1)
    ap.add_argument("--scenes", default=",".join(SCENES), help=f"comma list of {', '.join(SCENES)}")
    ap.add_argument("--ways", default="old,new")
    ap.add_argument("--end-nm", type=float, default=None, help="end displacement of the slides, nm (scene: 0.3)")
    ap.add_argument("--peel-end-nm", type=float, default=None, help="end displacement of the peel, nm (scene: 1.0)")
    ap.add_argument("--out", default="/tmp/gnrvdw_bench_lammps")
    ap.add_argument("--force-call-costs", action="store_true")
    args = ap.parse_args()
    out = Path(args.out)
    names = [n for n in args.scenes.split(",") if n]
    ways = [w for w in args.ways.split(",") if w]
    for n in names:
        if n not in SCENES:
            ap.error(f"--scenes: unknown {n!r}; allowed {', '.join(SCENES)}")
    print(f"machine: {platform.node()} {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}; mpirun -np {args.np}; load average {os.getloadavg()}")
    for w in ways:
        print(f"way {w}: [atomistic] {WAYS[w]}")
    report = {"machine": {"cores": os.cpu_count(), "platform": platform.platform()}, "np": args.np,
              "end_nm": args.end_nm, "ways": {w: WAYS[w] for w in ways}, "runs": [], "comparisons": {}}
    if args.force_call_costs:
        print("\nforce call (energy + forces, np=1, median of 5), zigzag b = 1 nm:")
        for r in force_call_costs():
            t, p = r["trimmed"], r["periodic"]
            print(f"L {r['length_nm']:5.1f} nm: trimmed {t['substrate_atoms']} substrate atoms {t['force_call_ms']:.1f} ms;"
                  f" periodic {p['substrate_atoms']} {p['force_call_ms']:.1f} ms")
            report["force_calls"] = report.get("force_calls", []) + [r]
    print(f"\n{'scene':6} {'way':4} {'steps':>9} {'calls':>7} {'calls/step':>10} {'it/step':>8} {'wall s':>8} "
          f"{'load':>9} {'peak nN':>8} {'W-dE eV':>8}  slips nm")
    for n in names:
        rows = {}
        for w in ways:
            r = run_scene(n, w, out, args.np, args.peel_end_nm if n == "peel" else args.end_nm)
            rows[w] = r
            report["runs"].append(r)
            load = f"{r['load_before']:.1f}/{r['load_after']:.1f}"
            if "error" in r:
                print(f"{n:6} {w:4} FAILED after {r['wall_s']:.0f} s: {r['error']}", flush=True)
                continue
            print(f"{n:6} {w:4} {r['recorded_steps'] - 1:4d}/{r['grid_steps']:<4d} {r['force_calls']:7d} "
                  f"{r['calls_per_scene_step']:10.1f} {r['iterations_per_step']:8.1f} {r['wall_s']:8.1f} {load:>9} "
                  f"{r['peak_nN']:8.4f} {r['energy_balance_eV']:8.4f}  {_slips(r['slips_nm'])}", flush=True)
        for a in [w for w in ("new", "ref") if w in rows]:
            if "old" not in rows or "error" in rows["old"] or "error" in rows[a]:
                continue
            c = compare(rows["old"], rows[a])
            report["comparisons"][f"{n} {a}"] = c
            print(f"{n:6} {a} vs old: wall {c['speedup_wall']:.1f}x less, force calls {c['speedup_calls']:.1f}x less, "
                  f"peak {100 * c['peak_rel']:+.3f} %, max |dF| {c['max_dF_nN']:.4f} nN over {c['shared_points']} "
                  f"shared points, slips {'at the same step' if c['slips_match'] else 'DIFFER'}", flush=True)
    print(f"\nload average at the end {os.getloadavg()}")
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_lammps.json").write_text(json.dumps(report, indent=1, default=float) + "\n")
    print(f"-> {out / 'bench_lammps.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
