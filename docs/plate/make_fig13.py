"""Fig. 13: peak pulling force per width of unconstrained slides (L = 100 nm) against the width, plate model,
zigzag and armchair, with the rod at the same widths and the infinitely wide sheet's limit
(``continuum.plate.wide_sheet_peak``) for reference.  Writes docs/plate/fig13.json (updated after
every run, so that a partial sweep is kept) and docs/plate/fig13.png.

    nice -n 10 python docs/plate/make_fig13.py [--widths 1 2 5 10 20] [--length 100] [--edge rigid|axial] [--plot-only]

``--edge`` is the plate's grip edge (``[continuum] plate_edge``); rows without an "edge" key are "rigid" runs.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

import numpy as np  # noqa: E402

from gnrvdw.continuum.plate import build as plate_build, solver_options, wide_sheet_peak  # noqa: E402
from gnrvdw.continuum.case import Case  # noqa: E402
from gnrvdw.continuum.plan import build  # noqa: E402
from gnrvdw.continuum.ribbon import fields_for  # noqa: E402
from gnrvdw.continuum.solver import SolverOptions, solve_path  # noqa: E402
from gnrvdw.units import EV_PER_NM_IN_NN  # noqa: E402
from gnrvdw.validation.metrics import initial_stiffness  # noqa: E402

HERE = Path(__file__).resolve().parent
PAPER = {"zigzag": 2.7, "armchair": 3.83}  # N/m, Sec. 5.2.2 (L > 20 nm)
ANGLE = {"zigzag": 0.0, "armchair": 90.0}


def run(model_kind, b, L, orient, end, step, edge="rigid"):
    case = Case(L, b, ANGLE[orient], "slide", end, lateral="free", normal="free", plate_edge=edge)
    model, path, info = build(case) if model_kind == "rod" else plate_build(case, fields_for(case)[0])
    t = time.perf_counter()
    st = solve_path(model, path, SolverOptions(step_nm=step) if model_kind == "rod" else solver_options(step))
    wall = time.perf_counter() - t
    d = np.array([s.t for s in st])
    F = np.array([s.reaction[0] for s in st]) * EV_PER_NM_IN_NN
    return {"model": model_kind, "b_nm": b, "L_nm": L, "orientation": orient, "dofs": info["dofs"],
            "edge": edge if model_kind == "plate" else None, "end_nm": end,
            "peak_nN": float(F.max()), "peak_at_nm": float(d[F.argmax()]), "peak_per_width_N_per_m": float(F.max() / b),
            "stiffness_N_per_m": initial_stiffness(d, F), "steps": len(st), "wall_s": wall,
            "d_nm": d.tolist(), "F_nN": F.tolist()}


def _edge(row):
    return None if row["model"] == "rod" else row.get("edge") or "rigid"


def plot(rows, out):
    import matplotlib  # noqa: PLC0415
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415
    fig, ax = plt.subplots(figsize=(8, 4))
    for orient, c in (("zigzag", "C0"), ("armchair", "C3")):
        for kind, edge, mk, ls in (("plate", "rigid", "o", "-"), ("plate", "axial", "s", "--"), ("rod", None, "x", ":")):
            r = sorted((x for x in rows if x["orientation"] == orient and x["model"] == kind
                        and _edge(x) == edge), key=lambda x: x["b_nm"])
            if r:
                ax.plot([x["b_nm"] for x in r], [x["peak_per_width_N_per_m"] for x in r], ls, marker=mk, color=c,
                        mfc="none" if edge == "axial" else None,
                        label=f"{orient} ({kind}{', edge ' + edge if kind == 'plate' else ''})")
        ax.axhline(PAPER[orient], color=c, lw=0.8, ls="--")
        ax.text(0.98, PAPER[orient], f"paper ~{PAPER[orient]} N/m", color=c, ha="right", va="bottom", fontsize=8,
                transform=ax.get_yaxis_transform())
        limit = wide_sheet_peak(ANGLE[orient]).peak_per_width_N_per_m  # the infinitely wide sheet
        ax.axhline(limit, color=c, lw=0.8, ls=":")
        ax.text(0.02, limit, f"b -> infinity {limit:.3g} N/m", color=c, ha="left", va="bottom", fontsize=8,
                transform=ax.get_yaxis_transform())
    ax.set_xscale("log")
    ax.set_xlabel("ribbon width b (nm)")
    ax.set_ylabel("peak pulling force / b (N/m)")
    ax.set_title("Fig. 13: unconstrained sliding, L = 100 nm", fontsize=10)
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--widths", type=float, nargs="+", default=[1.0, 2.0, 5.0, 10.0, 20.0])
    ap.add_argument("--length", type=float, default=100.0)
    ap.add_argument("--end", type=float, default=0.3)
    ap.add_argument("--step", type=float, default=0.005)
    ap.add_argument("--edge", choices=("rigid", "axial"), default="rigid", help="the plate's grip edge")
    ap.add_argument("--orientations", nargs="+", choices=("zigzag", "armchair"), default=["zigzag", "armchair"])
    ap.add_argument("--rod", action="store_true", help="also run the rod at every width")
    ap.add_argument("--plot-only", action="store_true")
    args = ap.parse_args(argv)
    path = HERE / "fig13.json"
    rows = json.loads(path.read_text()) if path.exists() else []
    if not args.plot_only:
        for b in args.widths:
            for orient in args.orientations:
                for kind in (("plate", "rod") if args.rod or b == 1.0 else ("plate",)):
                    edge = args.edge if kind == "plate" else None
                    if any(r["model"] == kind and r["b_nm"] == b and r["orientation"] == orient
                           and r["L_nm"] == args.length and _edge(r) == edge for r in rows):
                        continue
                    r = run(kind, b, args.length, orient, args.end, args.step, edge or "rigid")
                    rows.append(r)
                    path.write_text(json.dumps(rows) + "\n")
                    print(f"{kind:5s} b {b:5g} {orient:8s}: peak {r['peak_nN']:.4g} nN = {r['peak_per_width_N_per_m']:.4g} "
                          f"N/m at {r['peak_at_nm']:.4g} nm, K {r['stiffness_N_per_m']:.4g} N/m, {r['dofs']} dofs, "
                          f"{r['wall_s']:.0f} s", flush=True)
    plot(rows, HERE / "fig13.png")


if __name__ == "__main__":
    main()
