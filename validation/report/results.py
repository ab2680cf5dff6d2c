"""What the section builders share: the jobs' answers by name (:class:`Results`), a checked row, figure specs.

A row is plain data (id, figure, quantity, the paper's value, ours with the run's own error estimate, tolerance,
verdict, where it came from); :func:`check` makes one from a claim of :mod:`.claims`.  A figure is a
specification (title, axes, series of points and lines) that :mod:`.html` draws.
"""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import numpy as np

from gnrvdw.examples import EXAMPLES_DIR

import gnrvdw.validation.report.runs as rr
from .claims import CLAIMS


def example(name: str) -> dict:
    """The scene mapping of a bundled example scene file (gnrvdw.examples), named after it."""
    d = tomllib.loads((EXAMPLES_DIR / f"{name}.toml").read_text())
    d["name"] = name
    return d


def _status(ok: bool | None) -> str:
    return "not available" if ok is None else ("pass" if ok else "FAIL")


def est(result: dict, key: str, scale: float = 1.0) -> float | None:
    """The run's estimated abs error of a metric (result.json "error_estimate", validation.accuracy) / scale."""
    e = ((result.get("error_estimate") or {}).get("metrics") or {}).get(key) or {}
    return None if e.get("abs") is None else e["abs"] / scale


def row(rid: str, figure: str, quantity: str, paper, ours, *, unit: str = "", rel=None, abs_=None, lo=None,
        hi=None, below=None, note: str = "", status: str | None = None, run=None, err=None) -> dict:
    """One row of Section 1: the paper's value, ours (± err, the run's own error estimate), tolerance, verdict."""
    tol, ok = "", None
    if ours is not None and not (isinstance(ours, float) and math.isnan(ours)):
        if rel is not None:
            tol, ok = f"±{rel:.3g} rel.", abs(ours - paper) <= rel * abs(paper)
        elif abs_ is not None:
            tol, ok = f"±{abs_:.3g}", abs(ours - paper) <= abs_
        elif lo is not None:
            tol, ok = f"in [{lo:g}, {hi:g}]", lo <= ours <= hi
        elif below is not None:
            tol, ok = f"< {below:g}", ours < below
    out = {"id": rid, "figure": figure, "quantity": quantity, "paper": paper, "ours": ours, "ours_err": err,
           "unit": unit, "tolerance": tol, "status": status or _status(ok), "note": note}
    if run is not None:
        out.update(run)
    return out


_TABLE_VALUE = object()


def check(cid: str, ours, *, run=None, err=None, note: str | None = None, paper=_TABLE_VALUE, **fields) -> dict:
    """The row of claim ``cid`` (:data:`.claims.CLAIMS`) for our value; note replaces the claim's own note,
    paper the table's value (a value the data file records), fields fill the claim's quantity."""
    c = CLAIMS[cid]
    return row(c.id, c.figure, c.quantity.format(**fields) if fields else c.quantity,
               c.paper if paper is _TABLE_VALUE else paper, ours, unit=c.unit, rel=c.rel, abs_=c.abs, lo=c.lo,
               hi=c.hi, below=c.below, note=c.note if note is None else note, status=c.status, run=run, err=err)


def src_of(o: rr.Outcome | None, cache: Path) -> dict:
    """Where a job's answer came from: its name, scene file (the example's own file if it is one) and result."""
    if o is None:
        return {}
    folder = o.job.folder(cache)
    res = "result.json" if o.job.kind == "run" else "compare.json"
    scene_file = folder / "scene.toml"
    ex = EXAMPLES_DIR / f"{o.job.name}.toml"
    return {"run": o.job.name, "scene_file": str(ex if ex.is_file() and o.job.scene == example(o.job.name)
                                                 else scene_file),
            "result_file": str(folder / res)}


class Results:
    """The answers of a report's jobs by name, with helpers for the section builders."""

    def __init__(self, outcomes: dict[str, rr.Outcome], cache: Path):
        self.o, self.cache = outcomes, Path(cache)

    def planned(self, name: str) -> bool:
        return name in self.o

    def get(self, name: str) -> dict | None:
        o = self.o.get(name)
        return None if o is None else o.answer

    def error(self, name: str) -> str | None:
        o = self.o.get(name)
        return None if o is None else o.error

    def src(self, *names) -> dict:
        d = src_of(self.o.get(names[0]), self.cache) if names else {}
        if len(names) > 1:
            d["run"] = ", ".join(names)
        return d

    def curve(self, name: str):
        r = self.get(name)
        c = r["curve"]
        d = np.asarray(c["end_displacement_nm"], float)
        f = {k: np.asarray([np.nan if v is None else v for v in c["force_nN"][k]], float) for k in c["force_nN"]}
        return d, f, np.asarray(c["slip"], bool), r


def rows_for(R: Results, name: str, builder) -> list[dict]:
    """Rows of one run: [] if it is not in the plan, an error row if it failed, else builder()."""
    if not R.planned(name):
        return []
    if R.get(name) is None:
        return [row(f"{name}:error", name, "run", None, None, status="error", note=R.error(name) or "",
                    run=R.src(name))]
    return builder()


def sweep(R: Results, prefix: str) -> dict[float, str]:
    """L -> run name of the finished runs of a sweep."""
    out = {}
    for name in R.o:
        if name.startswith(prefix) and R.get(name) is not None:
            out[float(name[len(prefix):])] = name
    return out


def read_json(path: Path) -> dict | None:
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None


# ------------------------------------------------------------------------------------------------ figure specs

def fig(fid, title, xlabel, ylabel, *, series, xscale="linear", yscale="linear", **kw) -> dict:
    return {"id": fid, "title": title, "xlabel": xlabel, "ylabel": ylabel, "xscale": xscale, "yscale": yscale,
            "series": series, **kw}


def finite_list(v):
    """Floats for JSON: None for a missing or non-finite value."""
    return [None if (x is None or (isinstance(x, float) and not math.isfinite(x))) else float(x) for x in v]


def pts(label, x, y, **kw) -> dict:
    return {"label": label, "x": finite_list(x), "y": finite_list(y), "kind": "points", **kw}


def line(label, x, y, dashed=False, **kw) -> dict:
    return {"label": label, "x": finite_list(x), "y": finite_list(y), "kind": "dashed" if dashed else "line", **kw}
