"""Fig. 14: strain solitons in b = L = 100 nm ribbons sliding in the zigzag and armchair directions (plate model).

Runs (or reads) docs/plate/run_case.py outputs and writes, for each orientation, the strain maps around the
first slips (``fig14_<orientation>_slipK.png``, the layout of Fig. 14: axial / lateral / shear strain in per
cent) and ``fig14.json``: for every slip the soliton metrics of ``validation.metrics.soliton_2d`` (angle from
the pulling direction, type from the relative displacement across the band, FWHM across it, peak strain).

    nice -n 10 python docs/plate/run_case.py /tmp/z100.npz 100 100 0 free free 0.3 0.0175
    nice -n 10 python docs/plate/run_case.py /tmp/a100.npz 100 100 90 free free 0.3 0.0175
    python docs/plate/make_fig14.py zigzag=/tmp/z100.npz armchair=/tmp/a100.npz
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

import numpy as np  # noqa: E402

from continuum.plate import build  # noqa: E402
from continuum.ribbon import Case, fields_for  # noqa: E402
from validation.engines import plate_fields  # noqa: E402

HERE = Path(__file__).resolve().parent


def analyse(orient, npz):
    z = np.load(npz)
    case = Case(float(z["L"]), float(z["b"]), float(z["angle"]), "slide", 0.3)
    model = build(case, fields_for(case)[0])[0]
    curve = z["curve"]
    slips = sorted(int(k.split("_")[1]) for k in z.files if k.startswith("post_"))
    out = {"orientation": orient, "L_nm": float(z["L"]), "b_nm": float(z["b"]), "dofs": int(z["dofs"]),
           "wall_s": float(z["wall_s"]), "steps": int(len(curve)),
           "peak_nN": float(curve[:, 1].max() * 0.1602176634), "slips": []}
    for k, s in enumerate(slips, start=1):
        rec = {"step": s, "end_nm": float(curve[s, 0])}
        for tag in ("pre", "post"):
            rec[tag] = plate_fields.soliton_metrics(model, z[f"{tag}_{s}"])
        out["slips"].append(rec)
        if k <= 2:
            plate_fields._png(model, [("before slip", z[f"pre_{s}"]), ("after slip", z[f"post_{s}"])],
                              HERE / f"fig14_{orient}_b{z['b']:g}_L{z['L']:g}_slip{k}.png",
                              f"{orient}, b = {z['b']:g} nm, L = {z['L']:g} nm: slip {k} at {curve[s, 0]:.4g} nm")
    return out


def main(argv):
    res = [analyse(*a.split("=", 1)) for a in argv]
    tag = "_".join(f"{r['orientation']}_b{r['b_nm']:g}_L{r['L_nm']:g}" for r in res)
    (HERE / f"fig14_{tag}.json").write_text(json.dumps(res, indent=1) + "\n")
    for r in res:
        print(f"{r['orientation']}: {r['dofs']} dofs, {r['steps']} steps, {r['wall_s']:.0f} s, peak {r['peak_nN']:.4g} nN")
        for s in r["slips"]:
            m = s["post"]
            print(f"  slip at {s['end_nm']:.4g} nm: angle {m['soliton_angle_deg']}, type {m['soliton_type']}, "
                  f"jump angle {m['soliton_jump_angle_deg']}, FWHM {m['soliton_fwhm_nm']}, peak {m['soliton_max_strain']}")


if __name__ == "__main__":
    main(sys.argv[1:])
