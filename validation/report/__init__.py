"""``gnrvdw report``: the validation report - the paper reproduced, continuum vs MD, speed against error.

``report(out_dir, tier=...)`` plans the runs of a tier (:mod:`.tiers`), runs what the cache does not hold
(:mod:`.runs`), turns the answers into sections of plain data (rows, tables, figure specifications: :mod:`.paper`,
:mod:`.md`, :mod:`.speed`, :mod:`.hard`, :mod:`.machine`), counts their verdicts into the headline (every row that
does not pass with its reason: :mod:`.verdicts`) and hands them to :mod:`.html`, which draws the figures and writes
``index.html``; ``report.json`` holds the same data, its ``headline`` first.  The paper's values and tolerances the
report checks are one table, :data:`.claims.CLAIMS`.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from gnrvdw.files import atomic_write_text

import gnrvdw.validation.report.runs as rr
from .machine import environment
from .hard import section_hard
from .html import render
from .md import section_md
from .paper import section_paper
from .tiers import TIERS, plan
from .results import Results, est, row, src_of
from .speed import _family, pareto, section_speed
from .verdicts import explain_paper, headline, verdicts

__all__ = ["SCHEMA", "TIERS", "_family", "all_rows", "est", "pareto", "plan", "report", "row"]

SCHEMA = "gnrvdw.report/1"


def _runs(outcomes: dict[str, rr.Outcome], cache: Path) -> list[dict]:
    """Section 5's run table: every job, its engine, cache key, whether it was reused, its CPU and wall time."""
    return [{"run": n, "kind": o.job.kind, "engine": o.job.engine if o.job.kind == "run" else "continuum + lammps",
             "key": o.job.key, "reused": o.reused, "error": o.error,
             "cpu_s": rr.timing(o.job, cache).get("cpu_s" if o.job.kind == "run" else "cpu_s_engines"),
             "wall_s": (o.answer or {}).get("wall_s") if o.job.kind == "run" else
             (sum(v["wall_s"] for v in (o.answer or {}).get("runs", {}).values()) if o.answer else None),
             **src_of(o, cache)} for n, o in outcomes.items()]


def report(out_dir: str | Path = "report", *, tier: str = "quick", workers: int = 1, kc: str | None = None,
           intralayer: str | None = None, cache: str | Path | None = None, progress: bool = True,
           only: tuple[str, ...] | None = None) -> dict:
    """Run (what is missing of) a tier and write out_dir/index.html and out_dir/report.json.

    only: keep just the jobs whose name starts with one of these (for the tests: a reduced report).
    """
    t0 = time.perf_counter()
    load0 = list(os.getloadavg())
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cache = Path(cache) if cache is not None else out / "cache"
    rr.clean_stale(cache)
    jobs = plan(tier, kc=kc, intralayer=intralayer)
    if only is not None:
        jobs = [j for j in jobs if j.name.startswith(tuple(only))]
    outcomes = rr.run_all(jobs, cache, workers=workers, progress=progress)
    R = Results(outcomes, cache)
    secs = [section_paper(R), section_md(R), section_speed(R, tier), section_hard(R)]
    explain_paper(secs[0]["rows"])
    runs = _runs(outcomes, cache)
    env = environment(load0)
    doc = {"headline": "", "schema": SCHEMA, "tier": tier, "created_utc": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()),
           "options": {"workers": workers, "kc": kc, "intralayer": intralayer, "cache": str(cache),
                       "only": list(only) if only is not None else None},
           "counts": {"runs": len(runs), "ran": sum(not r["reused"] and not r["error"] for r in runs),
                      "reused": sum(r["reused"] for r in runs), "failed": sum(bool(r["error"]) for r in runs)},
           "sections": secs + [{"id": "env", "title": "5. Environment", "environment": env, "runs": runs}]}
    doc["verdicts"] = verdicts(doc)
    doc["headline"] = headline(doc["verdicts"])
    doc["wall_s"] = time.perf_counter() - t0
    render(doc, out)
    doc["wall_s"] = time.perf_counter() - t0
    atomic_write_text(out / "report.json", json.dumps(doc, indent=1, default=str) + "\n")
    return doc


def all_rows(doc: dict) -> list[dict]:
    """Every row with an id of a report document (Sections 1 and 4), for checks against the page."""
    return [r for s in doc["sections"] for r in s.get("rows", [])]
