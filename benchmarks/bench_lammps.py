"""Benchmark of the LAMMPS engine: the old way (grip moved, CG from there, every scene step) against the new
way (``min_style = "newton"``: L-BFGS preconditioned by a finite-difference stiffness matrix, from the quadratic
predictor, the grip-force stopping rule, adaptive load steps) on the four L = 5 nm MD scenes.

Scenes (b = 1 nm, hydrogen edges, the examples/ files): constrained zigzag slide, unconstrained zigzag slide,
constrained armchair slide (0.3 nm in steps of 0.0025 nm) and a 90-degree peel (1 nm in steps of 0.01 nm).
Each runs through the CLI (``gnrvdw run --engine lammps``, ``mpirun -np N`` when N > 1), both ways one after
the other on the same machine, and we print per scene and way: force calls (energy + force evaluations, the
minimiser's own count) per scene step, wall per curve, the energy balance of the curve (grip work - stored energy
over the steps without a slip: ~0 when the grip force is converged), and the curve difference new - old: peak
force, the slip displacements, max |dF| of the controlled force at the displacements both curves hold (paired by
value: the refined start steps count too).  The machine load (``os.getloadavg``) is printed before and after each
run: the walls are only comparable under similar load.

    nice -n 5 python benchmarks/bench_lammps.py [--np 1] [--scenes zz_c,zz_u,ac_c,peel] [--end-nm 0.3]
                                                [--peel-end-nm 1.0] [--ways old,new] [--out DIR] [--force-call-costs]
                                                [--rows-from DIR/bench_lammps.json ...]

Measured (2-core VM, np 1; the old way at load 1-8, the new way rerun at load 2.8; ``--rows-from`` of the two runs):
force calls per curve old -> new zz_c 18068 -> 322, zz_u 33208 -> 430, ac_c 18894 -> 372, peel 37076 -> 876 (42-77x);
wall 868 -> 6.2 s, 1629 -> 7.6 s, 368 -> 6.2 s, 515 -> 12.1 s (43-214x; 13-64x with the new way at load 6-7); peak
-0.21 / +0.42 / -0.06 / -0.03 %; no slips either way; max |dF| 0.009 / 0.008 / 0.040 / 0.001 nN.

``--end-nm`` / ``--peel-end-nm`` shorten the slides / the peel (a quick look); ``--ways old,new,ref`` adds the old
way converged by the grip-force rule (tells the old way's own error from the new way's); ``--ways cgnew`` the new
way's schedule with LAMMPS CG (the previous new way); ``--force-call-costs`` adds the cost of one force call with
the trimmed and with a full periodic substrate for growing L; ``--rows-from`` takes the rows of the ways it holds
from earlier runs' JSON (same scenes and ends) instead of rerunning them: the old way (~1 h at np = 1 on a loaded
2-core machine) and the new way can run at different times, and the table and comparisons are printed from both.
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

from gnrvdw.atomistic.builder import build_system
from gnrvdw.atomistic.quasistatic.simulation import RibbonSimulation
from gnrvdw.examples import EXAMPLES_DIR

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

SCENES = {
    "zz_c": "slide_zigzag_constrained_L5.toml",
    "zz_u": "slide_zigzag_unconstrained_L5.toml",
    "ac_c": "slide_armchair_constrained_L5.toml",
    "peel": "peel_L5.toml",
}
#: the [atomistic] keys of each way; everything else is the scene's (engine defaults)
WAYS = {
    "old": {"min_style": "cg", "predictor": "none", "net_ftol_nN": 0.0, "adaptive_steps": False},
    "new": {"min_style": "newton", "predictor": "quadratic", "net_ftol_nN": 0.002, "adaptive_steps": True,
            "adaptive_max_step_nm": 0.02, "adaptive_force_tol_nN": 0.2},
    # the previous new way: the same schedule with LAMMPS CG and a looser per-atom tolerance
    "cgnew": {"min_style": "cg", "predictor": "quadratic", "net_ftol_nN": 0.002, "ftol_eV_per_nm": 0.05,
              "adaptive_steps": True, "adaptive_max_step_nm": 0.02, "adaptive_force_tol_nN": 0.2},
    # the old way's steps and start, converged by the grip-force rule: what the old curve would be if its
    # minimiser had converged the grip force (expensive; to tell the old way's own error from the new way's)
    "ref": {"min_style": "cg", "predictor": "none", "net_ftol_nN": 0.002, "adaptive_steps": False},
}


def scene_text(name: str, end_nm: float | None, way: dict) -> str:
    text = (EXAMPLES_DIR / SCENES[name]).read_text()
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
    cmd = [sys.executable, "-m", "gnrvdw.validation.cli", "run", str(path), "--engine", "lammps",
           "--out", str(out / f"{name}_{way_name}"), "--no-progress"]
    if nprocs > 1:
        cmd = [str(Path(sys.executable).parent / "mpirun"), "-np", str(nprocs)] + cmd
    load0 = os.getloadavg()[0]
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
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


def compare(ref: dict, other: dict) -> dict:
    """other - ref, two rows of run_scene: peak (relative), max |dF| of the controlled force at the displacements
    both curves hold (paired by value, so the refined start steps, shorter than the scene step, count too; the
    grids are the same points j * step_nm), the slips matched within one scene step, and the costs (wall per
    curve, force calls, wall per force call)."""
    d_r, d_o = np.asarray(ref["d_nm"]), np.asarray(other["d_nm"])
    f_r, f_o = np.asarray(ref["force_nN"]), np.asarray(other["force_nN"])
    pairs = [(i, j) for j, x in enumerate(d_o) for i in np.flatnonzero(np.isclose(d_r, x, rtol=0, atol=1e-9))]
    df = np.array([f_o[j] - f_r[i] for i, j in pairs])
    k = int(np.argmax(np.abs(df)))
    step = ref["step_nm"]
    sr, so = list(ref["slips_nm"]), list(other["slips_nm"])
    # every slip of either curve has one of the other within one scene step
    matched = (all(any(abs(a - b) <= step * (1 + 1e-6) for b in so) for a in sr)
               and all(any(abs(a - b) <= step * (1 + 1e-6) for a in sr) for b in so))
    return {"peak_rel": (other["peak_nN"] - ref["peak_nN"]) / abs(ref["peak_nN"]), "max_dF_nN": float(abs(df[k])),
            "max_dF_at_nm": float(d_o[pairs[k][1]]), "max_dF_rel_to_peak": float(abs(df[k]) / abs(ref["peak_nN"])),
            "shared_points": len(pairs), "slips_match": matched,
            "speedup_wall": ref["wall_s"] / other["wall_s"], "speedup_calls": ref["force_calls"] / other["force_calls"],
            "speedup_per_call": (ref["wall_s"] / ref["force_calls"]) / (other["wall_s"] / other["force_calls"])}


def comparison_line(scene: str, label: str, c: dict) -> str:
    """One printed line of compare(): 'scene label: costs, curve difference'."""
    return (f"{scene:6} {label}: wall {c['speedup_wall']:.1f}x less ({c['speedup_calls']:.1f}x fewer force calls, "
            f"{c['speedup_per_call']:.2f}x per call), peak {100 * c['peak_rel']:+.3f} %, max |dF| {c['max_dF_nN']:.4f} "
            f"nN ({100 * c['max_dF_rel_to_peak']:.2f} % of the peak, at {c['max_dF_at_nm']:g} nm) over "
            f"{c['shared_points']} shared points, slips {'at the same step' if c['slips_match'] else 'DIFFER'}")


def force_call_costs(lengths=(2.5, 5.0, 10.0, 20.0), repeats=5) -> list[dict]:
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


HEADER = (f"{'scene':6} {'way':6} {'steps':>9} {'calls':>7} {'calls/step':>10} {'it/step':>8} {'wall s':>8} "
          f"{'ms/call':>7} {'load':>9} {'peak nN':>8} {'W-dE eV':>8}  slips nm")


def row_line(r: dict) -> str:
    """One printed line of a run_scene row under HEADER."""
    n, w = r["scene"], r["way"]
    if "error" in r:
        return f"{n:6} {w:6} FAILED after {r['wall_s']:.0f} s: {r['error']}"
    load = f"{r['load_before']:.1f}/{r['load_after']:.1f}"
    return (f"{n:6} {w:6} {r['recorded_steps'] - 1:4d}/{r['grid_steps']:<4d} {r['force_calls']:7d} "
            f"{r['calls_per_scene_step']:10.1f} {r['iterations_per_step']:8.1f} {r['wall_s']:8.1f} "
            f"{1e3 * r['wall_s'] / r['force_calls']:7.1f} {load:>9} {r['peak_nN']:8.4f} {r['energy_balance_eV']:8.4f}  "
            f"{_slips(r['slips_nm'])}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--np", type=int, default=1)
    ap.add_argument("--scenes", default=",".join(SCENES), help=f"comma list of {', '.join(SCENES)}")
    ap.add_argument("--ways", default="old,new")
    ap.add_argument("--end-nm", type=float, default=None, help="end displacement of the slides, nm (scene: 0.3)")
    ap.add_argument("--peel-end-nm", type=float, default=None, help="end displacement of the peel, nm (scene: 1.0)")
    ap.add_argument("--out", default="/tmp/gnrvdw_bench_lammps")
    ap.add_argument("--force-call-costs", action="store_true")
    ap.add_argument("--rows-from", action="append", default=[],
                    help="an earlier run's bench_lammps.json: its rows are used instead of rerunning (repeatable)")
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
    earlier = {}
    for src in args.rows_from:
        prev = json.loads(Path(src).read_text())
        for r in prev["runs"]:
            earlier[(r["scene"], r["way"])] = r
        print(f"rows of {src} (np {prev['np']}, end_nm {prev['end_nm']}): "
              + ", ".join(sorted({f"{r['scene']} {r['way']}" for r in prev["runs"]})))
    report["rows_from"] = args.rows_from
    out.mkdir(parents=True, exist_ok=True)
    print("\n" + HEADER)
    for n in names:
        rows = {}
        for w in ways:
            reused = (n, w) in earlier
            r = earlier[(n, w)] if reused else run_scene(n, w, out, args.np,
                                                          args.peel_end_nm if n == "peel" else args.end_nm)
            rows[w] = r
            report["runs"].append(r)
            print(row_line(r) + ("  (earlier run)" if reused else ""), flush=True)
            (out / "bench_lammps.json").write_text(json.dumps(report, indent=1, default=float) + "\n")
        for a in [w for w in ("new", "cgnew", "ref") if w in rows]:
            if "old" not in rows or "error" in rows["old"] or "error" in rows[a]:
                continue
            c = compare(rows["old"], rows[a])
            report["comparisons"][f"{n} {a}"] = c
            print(comparison_line(n, f"{a} vs old", c), flush=True)
    print(f"\nload average at the end {os.getloadavg()}")
    (out / "bench_lammps.json").write_text(json.dumps(report, indent=1, default=float) + "\n")
    print(f"-> {out / 'bench_lammps.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
