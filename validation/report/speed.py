"""Section 3, speed against error: each scene family's fidelities as points (CPU seconds, relative error), the
Pareto front, the cheapest fidelity per error goal and where mesh_nm = "auto" lands."""

from __future__ import annotations

import json
import math
import timeit
import tomllib

from gnrvdw.continuum import InterfaceParams
from gnrvdw.continuum import closed_form as cf
from gnrvdw.units import nN_from_eV_per_nm

import gnrvdw.validation.report.runs as rr
from .tiers import MD_DC, families, family_jobs
from .results import Results, fig, finite_list, pts


def _err(v, ref):
    if v is None or ref in (None, 0):
        return None
    return abs(v / ref - 1.0)


def pareto(points: list[dict]) -> list[dict]:
    """The points no other point beats in both time (CPU seconds) and error."""
    pts_ = sorted((p for p in points if p["error"] is not None and p["time_s"] is not None),
                  key=lambda p: (p["time_s"], p["error"]))
    front, best = [], math.inf
    for p in pts_:
        if p["error"] < best:
            front.append(p)
            best = p["error"]
    return front


def _closed_form_s(fn, budget_s: float = 0.05) -> float:
    """Seconds per call of a closed form: after one warm-up call (its one-time set-up), calls in batches of 1, 2,
    4, ... until a batch takes budget_s (or 2048 calls), so that timing one takes about 0.1 s however slow or fast
    it is."""
    fn()
    timer, n = timeit.Timer(fn), 1
    while True:
        t = timer.timeit(n)
        if t >= budget_s or n >= 2048:
            return t / n
        n *= 2


def _family(fname: str, title: str, points: list[dict], ref_label: str, note: str) -> dict:
    """One family of Section 3: its points, the Pareto front, the cheapest fidelity per error goal, auto's place."""
    thresholds = (0.01, 0.03, 0.10)
    cand = [p for p in points if not p.get("reference") and p["error"] is not None]
    cheapest = []
    for t in thresholds:
        ok = [p for p in cand if p["error"] <= t]
        best = min(ok, key=lambda p: p["time_s"]) if ok else None
        cheapest.append({"threshold": t, "fidelity": best["fidelity"] if best else None,
                         "time_s": best["time_s"] if best else None, "error": best["error"] if best else None})
    front = pareto(cand)
    for p in points:
        p["on_front"] = any(p is q for q in front)
    auto = next((p for p in points if p.get("auto")), None)
    where = None
    if auto is not None and auto["error"] is not None:
        if auto["on_front"]:
            where = (f"mesh_nm = \"auto\" ({auto['fidelity']}) is on the Pareto front: error {auto['error']:.2%} in "
                     f"{auto['time_s']:.3g} s.")
        else:
            better = [p for p in front if p["error"] <= auto["error"]]
            if better:
                b = min(better, key=lambda p: p["time_s"])
                where = (f"mesh_nm = \"auto\" is off the front: error {auto['error']:.2%} in {auto['time_s']:.3g} s; "
                         f"{b['fidelity']} reaches {b['error']:.2%} in {b['time_s']:.3g} s "
                         f"({auto['time_s'] / b['time_s']:.2g}x less time).")
            else:
                where = f"mesh_nm = \"auto\": error {auto['error']:.2%} in {auto['time_s']:.3g} s."
    series = []
    for kind, lab in (("closed form", "closed form"), ("continuum", "continuum, fidelity auto (mesh, step)"),
                      ("fidelity", "continuum, another [continuum] fidelity"), ("md", "MD"),
                      ("md-dc", "MD-dc (substrate field)")):
        sel = [p for p in cand if p["kind"] == kind]
        if sel:
            series.append(pts(lab, [p["time_s"] for p in sel], [max(p["error"], 1e-6) for p in sel]))
    if front:
        series.append({"label": "Pareto front", "x": finite_list([p["time_s"] for p in front]),
                       "y": finite_list([max(p["error"], 1e-6) for p in front]), "kind": "front"})
    if auto is not None and auto["error"] is not None:
        series.append(pts('mesh_nm = "auto"', [auto["time_s"]], [max(auto["error"], 1e-6)], marker="*"))
    return {"id": fname, "title": title, "reference": ref_label, "note": note, "points": points,
            "cheapest": cheapest, "auto": where,
            "figure": fig(f"pareto_{fname}", title, "CPU time (s)", "relative error (floor 1e-6)", xscale="log",
                          yscale="log", series=series, hlines=[0.01, 0.03, 0.10])}


def _point(R: Results, n: str, fidelity: str, kind: str, value, ref_v, *, auto=False, reference=False) -> dict:
    o = R.o[n]
    r = o.answer
    t = rr.timing(o.job, R.cache)
    return {"fidelity": fidelity, "kind": kind, "run": n, "key": o.job.key, "time_s": t.get("cpu_s", r["wall_s"]),
            "wall_s": r["wall_s"], "value": value, "error": 0.0 if reference else _err(value, ref_v),
            "reference": reference, "auto": auto, "scene_file": str(o.job.folder(R.cache) / "scene.toml"),
            "result_file": str(o.job.folder(R.cache) / "result.json")}


def _dedup(points: list[dict]) -> list[dict]:
    """One point per run (mesh_nm = "auto" may be the very run of a grid point): keep the first, merge the labels."""
    out, seen = [], {}
    for p in points:
        k = p.get("key")
        if k and k in seen:
            q = seen[k]
            q["auto"] = q["auto"] or p["auto"]
            q["reference"] = q["reference"] or p["reference"]
            q["fidelity"] += f" (= {p['fidelity']})"
            continue
        if k:
            seen[k] = p
        out.append(p)
    return out


def _continuum_family(R: Results, fname: str, fam: dict) -> dict | None:
    """A convergence family: its runs' points against its finest run, and the closed form's point."""
    names = family_jobs(fname, fam)
    ref_name = f"{fname}_mesh{fam['meshes'][-1]:g}_step{fam['steps'][-1]:g}"
    ref = R.get(ref_name)
    if ref is None:
        return None
    ref_v = ref["metrics"]["peak_force_nN"]
    points = []
    for n in names:
        r = R.get(n)
        if r is None:
            continue
        c, step = r["scene"]["continuum"], r["scene"]["loading"]["step_nm"]
        used = r["model"].get("fidelity", "rod")       # what "auto" chose, or what the scene asked for
        if n.endswith("_auto"):
            fid, kind = (f"auto ({used}), mesh auto ({r['model'].get('mesh_nm', 0):.3g} nm), step {step:g}",
                         "continuum")
        elif c.get("fidelity", "auto") != "auto":
            fid, kind = f"{c['fidelity']}, mesh auto, step {step:g}", "fidelity"
        else:
            fid, kind = f"{used}, mesh {c['mesh_nm']:g}, step {step:g}", "continuum"
        points.append(_point(R, n, fid, kind, r["metrics"]["peak_force_nN"], ref_v, auto=n.endswith("_auto"),
                             reference=n == ref_name))
    label, value = fam["closed"]
    t = _closed_form_s(lambda: cf.F_x_max_eV_per_nm(1.0))
    points.append({"fidelity": f"closed form: {label}", "kind": "closed form", "run": "closed form",
                   "time_s": t, "wall_s": t, "value": value, "error": _err(value, ref_v), "reference": False,
                   "auto": False, "result_file": ""})
    return _family(fname, fam["title"], _dedup(points), f"the finest continuum run ({ref_name}: {ref_v:.5g} nN)",
                   "continuum convergence: error against the finest mesh and step")


def _md_family(R: Results) -> dict | None:
    """The MD-matched family: MD, MD-dc, the continuum on the compare's matched parameters, the rigid flake."""
    name = "md_zigzag_constrained_L2.5"
    if R.get(name) is None or not R.get(name).get("metrics"):
        return None
    o = R.o[name]
    folder = o.job.folder(R.cache)
    md_res = json.loads((folder / "lammps" / "result.json").read_text())
    ref_v = md_res["metrics"]["peak_force_nN"]
    t = rr.timing(o.job, R.cache)
    points = [{"fidelity": "MD (LAMMPS, REBO + KC)", "kind": "md", "run": name, "key": o.job.key,
               "time_s": t.get("cpu_s_engines") or md_res["wall_s"], "wall_s": md_res["wall_s"], "value": ref_v,
               "error": 0.0, "reference": True, "auto": False, "scene_file": str(folder / "scene.toml"),
               "result_file": str(folder / "lammps" / "result.json")}]
    if R.get(MD_DC) is not None and R.get(MD_DC).get("metrics"):
        points.append(_point(R, MD_DC, "MD-dc (LAMMPS, REBO in the substrate's DC field)", "md-dc",
                             R.get(MD_DC)["metrics"]["peak_force_nN"], ref_v))
    for n in R.o:
        if not n.startswith("mdfam_") or R.get(n) is None:
            continue
        r = R.get(n)
        c = r["scene"]["continuum"]
        mesh = f"auto ({r['model'].get('mesh_nm', 0):.3g} nm)" if c["mesh_nm"] == "auto" else f"{c['mesh_nm']:g}"
        used = r["model"].get("fidelity", "rod")
        points.append(_point(R, n, f"{used}, mesh {mesh}, step {r['scene']['loading']['step_nm']:g}", "continuum",
                             r["metrics"]["peak_force_nN"], ref_v, auto=n == "mdfam_auto"))
    cont = tomllib.loads((folder / "continuum_scene.toml").read_text())
    ipm = InterfaceParams.from_mapping(cont["interface"])
    b, L = cont["ribbon"]["width_nm"], cont["ribbon"]["length_nm"]
    rig = nN_from_eV_per_nm(cf.rigid_flake_peak_eV_per_nm(b, L, "constrained-zigzag", ipm))
    t = _closed_form_s(lambda: cf.rigid_flake_peak_eV_per_nm(b, L, ip=ipm))
    points.append({"fidelity": "closed form: rigid flake tau_xm b L (matched parameters)", "kind": "closed form",
                   "run": "closed form", "time_s": t, "wall_s": t, "value": rig, "error": _err(rig, ref_v),
                   "reference": False, "auto": False, "result_file": ""})
    return _family(name, "MD-matched constrained zigzag slide, L = 2.5 nm: peak force", _dedup(points),
                   f"MD ({ref_v:.4g} nN)", "error against MD; the continuum on the compare's matched "
                   "parameters; MD time: CPU seconds of the compare's engine processes")


def section_speed(R: Results, tier: str) -> dict:
    fams = [_continuum_family(R, fname, fam) for fname, fam in families(tier).items()] + [_md_family(R)]
    return {"id": "speed", "title": "3. Speed against error", "families": [f for f in fams if f is not None],
            "intro": "Every fidelity that can answer a scene family as a point (CPU seconds of the solve, relative "
                     "error of the family's quantity). Continuum families: error against the finest continuum run "
                     "(its own convergence); the MD-matched family: error against MD. Times are single runs; CPU "
                     "seconds rather than wall time, because this machine is shared (Section 5 has its load and "
                     "every run's wall time)."}
