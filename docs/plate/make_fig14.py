"""Fig. 14: strain solitons in b = L = 100 nm ribbons sliding in the zigzag and armchair directions (plate model).

Runs (or reads) docs/plate/run_case.py outputs and writes, for each orientation, the strain maps around the
first slips (``fig14_<orientation>_slipK.png``, the layout of Fig. 14: axial / lateral / shear strain in per
cent) and ``fig14.json``: for every slip the soliton metrics of ``validation.metrics.soliton_2d`` (angle from
the pulling direction, type from the relative displacement across the band, FWHM across it, peak strain, the
band angle of least line energy for the band's jump).

    nice -n 10 python docs/plate/run_case.py /tmp/z100.npz 100 100 0 free free 0.3 0.0175
    nice -n 10 python docs/plate/run_case.py /tmp/a100.npz 100 100 90 free free 0.3 0.0175
    nice -n 10 python docs/plate/run_case.py /tmp/a100x.npz 100 100 90 free free 0.3 0.0175 3 --edge axial --eig
    python docs/plate/make_fig14.py zigzag=/tmp/z100.npz armchair=/tmp/a100.npz
    python docs/plate/make_fig14.py armchair=/tmp/a100x.npz    # fig14_armchair_edge-axial_b100_L100*
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

import numpy as np  # noqa: E402

from gnrvdw.continuum.plate import Grid, PlateModel, PlateSpec  # noqa: E402
from gnrvdw.validation.engines import plate_fields  # noqa: E402

HERE = Path(__file__).resolve().parent
#: strain maps for the first slips (the armchair proxy b = 30 nm: shear soliton after slip 1, tensile after slip 3)
MAX_MAPS = 4


def analyse(orient, npz):
    z = np.load(npz)
    edge = str(z["edge"]) if "edge" in z.files else "rigid"
    model = PlateModel(PlateSpec(Grid(float(z["L"]), float(z["b"]), int(z["nx"]), int(z["ny"])), float(z["angle"]),
                                 edge=edge))
    curve = z["curve"]
    slips = sorted(int(k.split("_")[1]) for k in z.files if k.startswith("post_"))
    out = {"orientation": orient, "edge": edge, "L_nm": float(z["L"]), "b_nm": float(z["b"]), "dofs": int(z["dofs"]),
           "wall_s": float(z["wall_s"]), "steps": int(len(curve)),
           "peak_nN": float(curve[:, 1].max() * 0.1602176634), "slips": []}
    for k, s in enumerate(slips, start=1):
        rec = {"step": s, "end_nm": float(curve[s, 0])}
        for tag in ("pre", "post"):
            Q = z[f"{tag}_{s}"]
            rec[tag] = plate_fields.soliton_metrics(model, Q)
            st = model.strains_full(Q)
            # the peak strains of the maps themselves (Fig. 14 shows e_xx and the engineering shear g_xy)
            rec[tag]["max_abs_e_xx"] = float(np.abs(st["axial"]).max())
            rec[tag]["max_abs_g_xy"] = float(np.abs(st["shear"]).max())
        out["slips"].append(rec)
        if k <= MAX_MAPS:
            plate_fields._png(model, [("before slip", z[f"pre_{s}"]), ("after slip", z[f"post_{s}"])],
                              HERE / f"fig14_{orient}{_tag(edge)}_b{z['b']:g}_L{z['L']:g}_slip{k}.png",
                              f"{orient}, b = {z['b']:g} nm, L = {z['L']:g} nm, grip edge {edge}: slip {k} at "
                              f"{curve[s, 0]:.4g} nm")
    return out


def _tag(edge):
    return "" if edge == "rigid" else f"_edge-{edge}"


def main(argv):
    res = [analyse(*a.split("=", 1)) for a in argv]
    tag = "_".join(f"{r['orientation']}{_tag(r['edge'])}_b{r['b_nm']:g}_L{r['L_nm']:g}" for r in res)
    (HERE / f"fig14_{tag}.json").write_text(json.dumps(res, indent=1) + "\n")
    for r in res:
        print(f"{r['orientation']}: {r['dofs']} dofs, {r['steps']} steps, {r['wall_s']:.0f} s, peak {r['peak_nN']:.4g} nN")
        for s in r["slips"]:
            m = s["post"]
            print(f"  slip at {s['end_nm']:.4g} nm: angle {m['soliton_angle_deg']} (least line energy "
                  f"{m['soliton_least_energy_angle_deg']}), type {m['soliton_type']}, "
                  f"jump angle {m['soliton_jump_angle_deg']}, FWHM {m['soliton_fwhm_nm']}, peak {m['soliton_max_strain']}, "
                  f"max |e_xx| {m['max_abs_e_xx']:.4g}, max |g_xy| {m['max_abs_g_xy']:.4g}")


if __name__ == "__main__":
    main(sys.argv[1:])
