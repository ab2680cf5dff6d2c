"""Section 2, continuum against MD: one block per matched compare (its metrics, ratio, verdicts, plot, timing)."""

from __future__ import annotations

from pathlib import Path

from ..compare import NO_CAUSE, TOLERANCES, failing
from .results import Results, est, read_json


def section_md(R: Results) -> dict:
    blocks = []
    for name, o in R.o.items():
        if o.job.kind != "compare":
            continue
        src = R.src(name)
        ans = o.answer
        if ans is None:
            blocks.append({"name": name, "error": o.error, "passed": False, "reason": f"the compare failed: {o.error}",
                           **src})
            continue
        metrics = []
        why = failing(ans)
        cont = read_json(Path(ans["runs"].get("continuum", {}).get("folder", "")) / "result.json")
        for key, m in (ans.get("metrics") or {}).items():
            metrics.append({"metric": key, "continuum": m.get("continuum"), "md": m.get("lammps"),
                            "continuum_err": est(cont, key) if cont else None,
                            "ratio": m.get("ratio"), "difference_nm": m.get("difference_nm"),
                            "tolerance": m.get("tolerance", m.get("tolerance_nm")),
                            "status": {True: "pass", False: "FAIL", None: "n/a"}[m.get("pass")],
                            "reason": why.get(key, "") if m.get("pass") is not False else why.get(key, NO_CAUSE)})
            if m.get("pass") is None:
                metrics[-1]["reason"] = (f"no verdict: a value is missing (continuum {m.get('continuum')}, MD "
                                         f"{m.get('lammps')})")
        runs = ans["runs"]
        blocks.append({"name": name, **src, "image_file": str(Path(src["result_file"]).parent / "compare.png"),
                       "metrics": metrics, "passed": ans.get("passed"),
                       "wall_s": {e: runs[e]["wall_s"] for e in runs},
                       "matched": {k: ans["matched"].get(k) for k in ("n_carbon", "matched_width_nm", "grip_nm")},
                       "sources": ans["matched"].get("sources", {})})
    return {"id": "md", "title": "2. Continuum vs MD on matched scenes",
            "intro": "Each scene run by LAMMPS (REBO ribbon, Kolmogorov-Crespi interface) and by the continuum "
                     "model on matched terms (interface fitted to the same KC file, cutoff and taper; elastic "
                     "constants of the MD ribbon potential; width N_C A0 / L; a rigid grip segment of the MD grip's "
                     "length). Ratio = continuum / MD; tolerances "
                     + ", ".join(f"{k} {v:.0%}" for k, v in TOLERANCES.items()) + ", first slip within two steps.",
            "compares": blocks}
