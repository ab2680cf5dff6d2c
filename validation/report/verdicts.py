"""The report's verdicts: why each row that does not pass does not, and the headline that counts every section.

The headline counts each section on its own (paper rows pass / FAIL / other, matched compares agree / DISAGREE,
hard cases as expected / not) and puts a failing section first, so a failing compare is never hidden behind the
paper's rows.  A failing verdict's reason is its measured cause where :data:`..compare.KNOWN_CAUSES` holds one, else
"cause not measured".
"""

from __future__ import annotations

from ..compare import KNOWN_CAUSES, NO_CAUSE
from .html import fmt

#: why a paper row has no pass/FAIL verdict, when the row carries no note of its own
_NO_VERDICT = {"note": "the paper gives an approximate value: no tolerance is claimed",
               "paper inconsistent": "the paper's stated numbers disagree with each other",
               "not available": f"the value could not be read from the run; {NO_CAUSE}"}


def explain_paper(rows: list[dict]) -> None:
    """Give every paper row that does not pass a non-empty ``reason``."""
    for r in rows:
        st = r["status"]
        if st == "pass":
            continue
        note = r.get("note") or ""
        if st == "FAIL":
            seen = (f"ours {fmt(r['ours'])} against the paper's {fmt(r['paper'])} {r.get('unit', '')}".rstrip()
                    + f", outside {r['tolerance']}")
            r["reason"] = f"{seen}; {note or KNOWN_CAUSES.get(r['id'], NO_CAUSE)}"
        elif st == "error":
            r["reason"] = f"the run failed: {note or 'no message'}"
        else:
            r["reason"] = note or _NO_VERDICT.get(st, NO_CAUSE)


def _seen(m: dict) -> str:
    """A compare metric's measured value against its tolerance, as the page shows them."""
    if m.get("ratio") is not None:
        return f"ratio {fmt(m['ratio'])} (tolerance {m['tolerance']:.0%})"
    return f"difference {fmt(m.get('difference_nm'))} nm (tolerance {fmt(m['tolerance'])} nm)"


def verdicts(doc: dict) -> dict:
    """Per section the counts and the failing items (id and reason), and whether anything failed."""
    secs = {s["id"]: s for s in doc["sections"]}
    rows = secs["paper"]["rows"]
    bad_rows = [r for r in rows if r["status"] in ("FAIL", "error")]
    paper = {"pass": sum(r["status"] == "pass" for r in rows), "FAIL": len(bad_rows),
             "other": sum(r["status"] not in ("pass", "FAIL", "error") for r in rows),
             "failing": [{"id": r["id"], "reason": r["reason"]} for r in bad_rows]}
    blocks = secs["md"]["compares"]
    bad_md = [b for b in blocks if b.get("passed") is False]
    md = {"agree": sum(b.get("passed") is True for b in blocks), "DISAGREE": len(bad_md),
          "no verdict": sum(b.get("passed") is None for b in blocks),
          "failing": [{"id": b["name"], "metrics": [m["metric"] for m in b.get("metrics", []) if m["status"] == "FAIL"],
                       "reason": b.get("reason") or "; ".join(f"{m['metric']} {_seen(m)}: {m['reason']}"
                                                           for m in b["metrics"] if m["status"] == "FAIL") or NO_CAUSE}
                      for b in bad_md]}
    hrows = secs["hard"]["rows"]
    bad_hard = [r for r in hrows if r["status"] == "differs"]
    hard = {"as expected": sum(r["status"] == "consistent" for r in hrows), "not": len(bad_hard),
            "no verdict": sum(r["status"] not in ("consistent", "differs") for r in hrows),
            "failing": [{"id": r["id"], "reason": r["reason"]} for r in bad_hard]}
    runs = doc["counts"]["failed"]
    return {"paper": paper, "md": md, "hard": hard, "runs_failed": runs,
            "failed": bool(bad_rows or bad_md or bad_hard or runs)}


def headline(v: dict) -> str:
    """One line: FAIL or pass, then each section's counts, the failing sections first and naming what fails."""
    p, m, h = v["paper"], v["md"], v["hard"]

    def names(sec: dict) -> str:
        items = [f"{f['id']}" + (f" ({', '.join(f['metrics'])})" if f.get("metrics") else "") for f in sec["failing"]]
        return f": {'; '.join(items)}" if items else ""
    parts = [(bool(m["failing"]), f"matched compares {m['agree']} agree, {m['DISAGREE']} DISAGREE"
              + (f", {m['no verdict']} without a verdict" if m["no verdict"] else "") + names(m)),
             (bool(p["failing"]), f"paper rows {p['pass']} pass, {p['FAIL']} FAIL, {p['other']} other" + names(p)),
             (bool(h["failing"]), f"hard cases {h['as expected']} as expected, {h['not']} not"
              + (f", {h['no verdict']} without a verdict" if h["no verdict"] else "") + names(h))]
    if v["runs_failed"]:
        parts.insert(0, (True, f"{v['runs_failed']} runs failed"))
    parts.sort(key=lambda x: not x[0])      # stable: the failing sections first, each in its own order
    return ("FAIL" if v["failed"] else "pass") + " - " + " | ".join(text for _, text in parts)
