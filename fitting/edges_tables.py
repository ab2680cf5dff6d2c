"""The tables of docs/edges/README.md from the edge references (docs/edges/measure.py) and the edge fit (fitting.edges)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from gnrvdw.fitting.edges import (EDGES_FIT, KINDS, bulk_interface, excess, fit_edges, records, residuals, rod_rigid_check, row_strips,
                                  stiffnesses)
from gnrvdw.units import EV_PER_ANGSTROM_IN_NN

PM_PER_NM = 1e3


def _records(raw, kind):
    return records(raw, kind)


def _fourier(t, y, period, n=3):
    """Least-squares cos/sin amplitudes (n = 0..n) of y(t) with the given period."""
    cols = [np.ones_like(t)]
    for k in range(1, n + 1):
        cols += [np.cos(2 * np.pi * k * t / period), np.sin(2 * np.pi * k * t / period)]
    c = np.linalg.lstsq(np.column_stack(cols), y, rcond=None)[0]
    return {"mean": c[0], **{f"cos{k}": c[2 * k - 1] for k in range(1, n + 1)},
            **{f"sin{k}": c[2 * k] for k in range(1, n + 1)}}


def _shape_rows(raw, kind):
    sheet_force = raw[f"{kind}_sheet"]["built"]["axial_force_eV_per_A"] / raw[f"{kind}_sheet"]["effective_width_nm"]
    out = []
    for rec in _records(raw, kind):
        sh = rec["relaxed"]["shape"]
        f_edge = 0.5 * (rec["relaxed"]["axial_force_eV_per_A"] - sheet_force * rec["effective_width_nm"])
        rows = {(r["side"], r["index"]): r for r in sh["rows"]}
        out.append({"b_nm": rec["width_nm"], "b_eff_nm": rec["effective_width_nm"], "n_carbon": rec["n_carbon"],
                    "shift_axial_pm": sh["shift_axial_nm"] * PM_PER_NM, "shift_lateral_pm": sh["shift_lateral_nm"] * PM_PER_NM,
                    "height_change_pm": (sh["mean_height_nm"] - rec["spacing_nm"]) * PM_PER_NM,
                    "edge_row_width_change_pct": 100 * sh["edge_row_width_change_rel"],
                    "roll_pm": sh["roll_height_difference_nm"] * PM_PER_NM,
                    "outer_rows_pm": {s: [rows[(s, 0)][f"shift_{c}_nm"] * PM_PER_NM for c in ("axial", "lateral", "normal")]
                                      for s in (-1, 1)},
                    "edge_force_nN": f_edge * EV_PER_ANGSTROM_IN_NN})
    return out


def _excess_rows(raw, kind, ip):
    g = raw["grid"]
    a = g["bond_nm"]
    out = []
    for rec in _records(raw, kind):
        row = {"b_nm": rec["width_nm"]}
        for state in ("built", "relaxed"):
            ex = excess(raw, rec, state, ip)
            ey, exx = ex["y_line"][1], ex["x_line"][1]
            row[state] = {"AB": float(ex["stencil_x"][1][2]), "y_min": float(ey.min()), "y_max": float(ey.max()),
                          "x_min": float(exx.min()), "x_max": float(exx.max()),
                          "y_fourier": _fourier(np.asarray(g["y_line_nm"]), ey, 3 * a),
                          "x_fourier": _fourier(np.asarray(g["x_line_nm"]), exx, np.sqrt(3) * a),
                          "dz_slope_meV_per_nm_per_pm": {s: float(np.polyfit(np.asarray(g["dz_nm"]) * PM_PER_NM,
                                                                              ex[f"height_{s}"][1], 1)[0])
                                                         for s in g["height_sites_nm"]}}
            if state == "built":      # the bulk fit's own error at AA, per area of carbons (no sheet correction)
                area = rec["n_carbon"] * 3 * np.sqrt(3) / 4 * a * a
                raw_ex = excess(raw, rec, "built", ip, sheet_corrected=False)["y_line"][1]
                aa = int(np.argmin(np.abs(np.asarray(g["y_line_nm"]) - a)))
                row["built_AA_per_area_meV_per_nm2"] = float(raw_ex[aa] * 2 * rec["axial_length_nm"] / area)
        out.append(row)
    return out


def edge_tables(raw: dict) -> dict:
    """Summary dict (shapes, excess, Fourier content, fits, stiffnesses) with its markdown under ``markdown``."""
    ip = bulk_interface()
    summary, md = {}, []
    for angle, kind in KINDS.items():
        if not _records(raw, kind):
            continue
        params, fit = fit_edges(raw, angle, ip)
        recs = _records(raw, kind)
        rows, _ = row_strips(recs[-1], 6)       # the widest ribbon's measured rows: the flat-layer part, no fit
        fit["rows_residual"] = residuals(raw, recs, rows, ip)
        stiff = []
        for rec in recs:
            s0, s1, s2 = (stiffnesses(raw, rec, ip), stiffnesses(raw, rec, ip, params),
                          stiffnesses(raw, rec, ip, rows))
            stiff.append({"b_nm": rec["width_nm"], "md_x": s0["md_x"], "md_y": s0["md_y"],
                          "edge_free_x": s0["model_x"], "edge_free_y": s0["model_y"], "edges_x": s1["model_x"],
                          "edges_y": s1["model_y"], "rows_x": s2["model_x"], "rows_y": s2["model_y"],
                          "edges_rest_shift_pm": [v * PM_PER_NM for v in s1["model_equilibrium_shift_nm"]],
                          "rows_rest_shift_pm": [v * PM_PER_NM for v in s2["model_equilibrium_shift_nm"]],
                          "md_rest_shift_pm": [PM_PER_NM * rec["relaxed"]["shape"][k] for k in ("shift_axial_nm", "shift_lateral_nm")]
                          + [PM_PER_NM * (rec["relaxed"]["shape"]["mean_height_nm"] - rec["spacing_nm"])]})
        rod = {f"b{rec['width_nm']:g}": {"edge_free": rod_rigid_check(raw, rec, ip, None),
                                         "edges": rod_rigid_check(raw, rec, ip, params)} for rec in recs}
        h = params.harmonics
        summary[kind] = {"shape": _shape_rows(raw, kind), "excess": _excess_rows(raw, kind, ip), "stiffness": stiff, "rod": rod,
                         "fit": fit, "edge_harmonics": {"shells": h.shells, "cos_eV_per_nm": h.cos_eV_per_nm,
                                                        "sin_eV_per_nm": h.sin_eV_per_nm, "s4_eV_per_nm": h.s4_eV_per_nm,
                                                        "s10_eV_per_nm": h.s10_eV_per_nm}}
        md += _markdown(kind, summary[kind])
    summary["markdown"] = "\n".join(md)
    return summary


def _markdown(kind, s) -> list[str]:
    out = [f"### {kind}", "", "Relaxed shape (ribbon frame: axial, lateral e_t = e_z x e_s, normal; outer rows relative to the "
           "mean shift; edge force = (ribbon's axial force - sheet's per width x b_eff) / 2)", "",
           "| b nm | b_eff nm | N_C | shift ax pm | shift lat pm | dz mean pm | edge-row width % | roll pm | outer row t<0 (ax, lat, n) pm | outer row t>0 pm | edge force nN |",
           "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in s["shape"]:
        o = {k: ", ".join(f"{v:.2f}" for v in r["outer_rows_pm"][k]) for k in (-1, 1)}
        out.append(f"| {r['b_nm']:g} | {r['b_eff_nm']:.3f} | {r['n_carbon']} | {r['shift_axial_pm']:.2f} | "
                   f"{r['shift_lateral_pm']:.2f} | {r['height_change_pm']:.2f} | {r['edge_row_width_change_pct']:.3f} | "
                   f"{r['roll_pm']:.2f} | {o[-1]} | {o[1]} | {r['edge_force_nN']:.4f} |")
    out += ["", "Excess (MD - bulk continuum at the mean registry and height, minus the edge-free MD sheet's own "
            "difference from the continuum at the same translation) per unit edge length, meV/nm; Fourier "
            "amplitudes along the y line (period 3a, t from AB) and the x line (period sqrt3 a)", "",
            "| b nm | state | at rest | y line min..max | x line min..max | y: cos1 sin1 cos2 sin2 | x: cos1 sin1 | d/dz at AB, AA, SP (meV/nm per pm) |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in s["excess"]:
        for st in ("built", "relaxed"):
            e = r[st]
            fy, fx, dz = e["y_fourier"], e["x_fourier"], e["dz_slope_meV_per_nm_per_pm"]
            out.append(f"| {r['b_nm']:g} | {st} | {e['AB']:.3f} | {e['y_min']:.2f}..{e['y_max']:.2f} | "
                       f"{e['x_min']:.2f}..{e['x_max']:.2f} | {fy['cos1']:.2f} {fy['sin1']:.2f} {fy['cos2']:.2f} {fy['sin2']:.2f} | "
                       f"{fx['cos1']:.2f} {fx['sin1']:.2f} | {dz['AB']:.3f}, {dz['AA']:.3f}, {dz['SP']:.3f} |")
    out += ["", "Built ribbons, MD - bulk continuum at AA per area of carbons, without the sheet correction (meV/nm^2; "
            "the bulk fit's own error, the same per area at every width, no edge): " +
            ", ".join(f"b = {r['b_nm']:g}: {r['built_AA_per_area_meV_per_nm2']:.3f}" for r in s["excess"]), "",
            "Rigid-translation interface stiffness of the ribbon's periodic length (N/m; x = paper zigzag direction, y = "
            "armchair): MD relaxed; the continuum edge-free at AB; with the measured rows as strips (flat layers, "
            "no fit); with the fitted harmonic edge energy, each at the rigid rod's own rest registry", "",
            "| b nm | MD x | edge-free x | rows x | fitted x | MD y | edge-free y | rows y | fitted y | rest shift (ax, lat, n) pm: MD / rows / fitted |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in s["stiffness"]:
        def e(m, c, r=r):
            return f"{r[f'{m}_{c}']:.2f} ({100 * (r[f'{m}_{c}'] / r[f'md_{c}'] - 1):+.1f} %)"
        sh = " / ".join(", ".join(f"{v:.2f}" for v in r[k]) for k in ("md_rest_shift_pm", "rows_rest_shift_pm", "edges_rest_shift_pm"))
        out.append(f"| {r['b_nm']:g} | {r['md_x']:.2f} | {e('edge_free', 'x')} | {e('rows', 'x')} | {e('edges', 'x')} | "
                   f"{r['md_y']:.2f} | {e('edge_free', 'y')} | {e('rows', 'y')} | {e('edges', 'y')} | {sh} |")
    out += ["", "The rod itself (RibbonModel, b_eff, every node moved alike) against MD: stiffness from its banded Hessian, "
            "and the largest error of its energy profile along each line from the rest registry, relative to the MD's "
            "largest energy change", "",
            "| b nm | stiffness x: MD / edge-free / edges | stiffness y: MD / edge-free / edges | profile x error: edge-free / edges | profile y error: edge-free / edges |",
            "| --- | --- | --- | --- | --- |"]
    for key, r in s["rod"].items():
        e0, e1 = r["edge_free"], r["edges"]
        out.append(f"| {key[1:]} | " + " | ".join(f"{e0[f'md_stiffness_{c}_N_per_m']:.2f} / {e0[f'stiffness_{c}_N_per_m']:.2f} / "
                                                 f"{e1[f'stiffness_{c}_N_per_m']:.2f}" for c in "xy") + " | " +
                   " | ".join(f"{100 * e0[f'profile_{c}_max_rel_error']:.1f} % / {100 * e1[f'profile_{c}_max_rel_error']:.1f} %"
                              for c in "xy") + " |")
    f = s["fit"]
    out += ["", "Profile residual, rms over both lines and the heights, meV per nm of edge (measured excess rms in brackets): "
            "fitted harmonic " + ", ".join(f"{k}: {v['rms_meV_per_nm_edge']:.2f} ({v['data_rms_meV_per_nm_edge']:.2f})"
                                           for k, v in f["residual"].items()) +
            "; measured rows " + ", ".join(f"{k}: {v['rms_meV_per_nm_edge']:.2f}" for k, v in f["rows_residual"].items()), "",
            f"Fitted harmonic edge energy ({kind}, both edges, eV/nm): cos {np.round(s['edge_harmonics']['cos_eV_per_nm'], 5).tolist()}, "
            f"sin {np.round(s['edge_harmonics']['sin_eV_per_nm'], 5).tolist()}, s4 {s['edge_harmonics']['s4_eV_per_nm']:.5f}, "
            f"s10 {s['edge_harmonics']['s10_eV_per_nm']:.5f}", ""]
    return out


def write_summary(summary: dict, path: Path) -> None:
    """summary.json at ``path``, and the fitted edge energies with their checks as the bundled fit (EDGES_FIT)."""
    Path(path).write_text(json.dumps({k: v for k, v in summary.items() if k != "markdown"}, indent=1, default=float))
    fit = {k: {"harmonics": v["edge_harmonics"], "checks": v["fit"]["checks"],
               "reference": "docs/edges/measure.py: rigid axially periodic H-edged ribbons, b = 1, 2, 4 nm, relaxed "
                            "(REBO, substrate held); LAMMPS kolmogorov/crespi/full CC.KC-full 16 A taper 1",
               "bulk_interface": "interface_CC.KC-full_md"}
           for k, v in summary.items() if k in KINDS.values()}
    EDGES_FIT.parent.mkdir(parents=True, exist_ok=True)
    EDGES_FIT.write_text(json.dumps(fit, indent=1, default=float))
