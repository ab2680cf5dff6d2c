"""Continuum vs MD on a matrix of matched scenes (``gnrvdw compare`` for each), one table.

    python benchmarks/bench_compare.py [--out DIR] [--kc CC.KC-full,CH_taper.KC] [--lengths 5,20]
                                       [--only NAME,...] [--np N] [--list] [--step-nm H]
                                       [--atomistic KEY=VALUE,...]

The matrix is :func:`gnrvdw.validation.matrix.scenes`: zigzag, armchair and 45-degree chiral ribbons x constrained
(lateral and normal fixed) and unconstrained slides at each length; a 90-degree peel at L = 5 nm lifted 2 nm; a
peel-fixed 5 nm ribbon.  The peels run on the first KC file only (every scene on CC.KC-full, the slides on
CH_taper.KC too).
Every run is kept under DIR (default ``bench_compare_out``); a rerun reuses finished runs, so the matrix can be
built up over several sessions and the table printed at once.  Each row: each metric for both engines, the ratio
(continuum / MD) and each engine's wall time; the goals are those of ``validation.compare.TOLERANCES``.
``--step-nm`` sets the slides' load step (default 0.0125 nm; the MD's period and first slip are read to one step,
so the period's 2 % goal needs 0.0025 nm); ``--atomistic`` adds [atomistic] keys to every scene, e.g.
``--atomistic min_style=cg,slip_min_style=cg,adaptive_steps=false`` (values as TOML: the engine's defaults before
they became min_style newton with adaptive steps).
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

from gnrvdw.validation.compare import TOLERANCES, compare
from gnrvdw.validation.matrix import scenes

def _fmt(v, spec=".4g"):
    return "-" if v is None else format(v, spec)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="bench_compare_out")
    ap.add_argument("--kc", default="CC.KC-full,CH_taper.KC")
    ap.add_argument("--lengths", default="5,20")
    ap.add_argument("--only", default="", help="comma-separated scene names (see --list)")
    ap.add_argument("--np", type=int, default=1)
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--step-nm", type=float, default=0.0125, help="the slides' load step, nm")
    ap.add_argument("--atomistic", default="", help="extra [atomistic] KEY=VALUE pairs, comma-separated (TOML values)")
    args = ap.parse_args()
    if any("=" not in kv for kv in args.atomistic.split(",") if kv.strip()):
        ap.error(f"--atomistic {args.atomistic!r}: expected KEY=VALUE pairs separated by commas")
    extra = "".join(f"{kv.split('=', 1)[0].strip()} = {kv.split('=', 1)[1].strip()}\n"
                    for kv in args.atomistic.split(",") if kv.strip())
    all_scenes = scenes(args.kc.split(","), [float(x) for x in args.lengths.split(",")], args.step_nm, extra)
    names = [n for n in all_scenes if not args.only or n in args.only.split(",")]
    if args.list:
        print("\n".join(all_scenes))
        return 0
    base = Path(args.out)
    (base / "scenes").mkdir(parents=True, exist_ok=True)
    rows = []
    for name in names:
        path = base / "scenes" / f"{name}.toml"
        path.write_text(all_scenes[name])
        t = time.perf_counter()
        try:
            out = compare(path, base / name, np_=args.np, progress=False)
        except Exception as exc:  # noqa: BLE001 - one failed scene must not hide the others
            print(f"{name}: FAILED {exc}", file=sys.stderr)
            continue
        rows.append((name, out))
        print(f"{name}: {time.perf_counter() - t:.0f} s", file=sys.stderr, flush=True)
    keys = list(TOLERANCES) + ["first_slip_nm"]
    print(f"# continuum vs MD, matched scenes ({platform.node()}, {platform.processor() or platform.machine()}, "
          f"np = {args.np}); ratio = continuum / MD; goals: " +
          ", ".join(f"{k} {v:.0%}" for k, v in TOLERANCES.items()) + ", first slip within 2 steps")
    print("| scene | " + " | ".join(f"{k} (C / MD / ratio)" for k in keys) + " | wall C s | wall MD s |")
    print("|---" * (len(keys) + 3) + "|")
    for name, out in rows:
        cells = []
        for k in keys:
            m = out["metrics"][k]
            if k == "first_slip_nm":
                cells.append(f"{_fmt(m['continuum'])} / {_fmt(m['lammps'])} / "
                             f"{_fmt(m['difference_nm'], '+.3g')}{' ok' if m['pass'] else (' X' if m['pass'] is False else '')}")
            else:
                cells.append(f"{_fmt(m['continuum'])} / {_fmt(m['lammps'])} / {_fmt(m['ratio'], '.3f')}"
                             f"{' ok' if m['pass'] else (' X' if m['pass'] is False else '')}")
        r = out["runs"]
        print(f"| {name} | " + " | ".join(cells) + f" | {r['continuum']['wall_s']:.3g} | {r['lammps']['wall_s']:.3g} |")
    (base / "table.json").write_text(json.dumps({n: o["metrics"] for n, o in rows}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
