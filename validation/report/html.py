"""Rendering of a report document (:func:`gnrvdw.validation.report.report`) as one self-contained HTML page.

Figures are drawn from their specifications (plain data) with matplotlib and embedded as base64 PNG data
URIs, as are the compare plots of Section 2; the page has no script and loads nothing from outside, so it
opens from disk.  Every number on the page comes from the document, which is also written as report.json.
"""

from __future__ import annotations

import base64
import html
import io
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import NullFormatter  # noqa: E402

from gnrvdw.files import atomic_write_text

CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:1.5em auto;max-width:1200px;color:#222;
line-height:1.4;padding:0 1em}
h1{font-size:1.6em}h2{border-bottom:2px solid #ccc;padding-bottom:.2em;margin-top:2em}h3{margin-top:1.5em}
table{border-collapse:collapse;margin:.6em 0;font-size:.86em}
th,td{border:1px solid #ccc;padding:.25em .5em;vertical-align:top}th{background:#f2f2f2;text-align:left}
td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
tr.pass td.status,td.pass{background:#dff3df}tr.FAIL td.status,td.FAIL{background:#f8d7d7;font-weight:bold}
tr.paper-inconsistent td.status{background:#fff1c9}tr.not-available td.status,tr.error td.status{background:#eee}
tr.consistent td.status{background:#dff3df}tr.differs td.status{background:#f8d7d7}
td.note{font-size:.92em;color:#444;max-width:30em}.src{font-size:.8em;color:#666;word-break:break-all}
figure{display:inline-block;margin:.5em;vertical-align:top}figcaption{font-size:.85em;color:#444;max-width:560px}
figure img{width:560px}figure.wide img{width:auto;max-width:100%}
img{max-width:100%;height:auto}.summary{background:#f7f7f7;border:1px solid #ddd;padding:.6em 1em}
.front{font-weight:bold}
.headline{font-weight:bold;padding:.5em 1em;margin:.6em 0;border-radius:3px}
.headline.FAIL{background:#c62828;color:#fff}.headline.pass{background:#dff3df}
ul.failing{background:#fdecec;border:1px solid #e6b3b3;padding:.5em 2em;font-size:.9em}
"""


def fmt(v, spec: str = ".4g") -> str:
    """How a number appears on the page (the tests compare the page with report.json through this)."""
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, float)):
        if isinstance(v, float) and not math.isfinite(v):
            return "–"
        return format(v, spec)
    return str(v)


def _e(s) -> str:
    return html.escape(str(s), quote=True)


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode()


def _file_png(path: str) -> str | None:
    p = Path(path)
    if not p.is_file():
        return None
    return "data:image/png;base64," + base64.b64encode(p.read_bytes()).decode()


def draw(spec: dict) -> str:
    """A figure specification (title, axes, series of points/lines/front) as a PNG data URI."""
    fig, ax = plt.subplots(figsize=(5.6, 3.9))
    logx, logy = spec.get("xscale") == "log", spec.get("yscale") == "log"
    for i, s in enumerate(spec["series"]):
        xy = [(x, y) for x, y in zip(s["x"], s["y"]) if x is not None and y is not None
              and (not logx or x > 0) and (not logy or y > 0)]
        if not xy:
            continue
        x, y = zip(*xy)
        kind = s.get("kind", "line")
        if kind == "points":
            ax.plot(x, y, s.get("marker", "o"), ms=9 if s.get("marker") == "*" else 5, label=s["label"],
                    color=f"C{i}", alpha=0.85)
        elif kind == "front":
            ax.step(x, y, where="post", color="k", lw=1.2, label=s["label"])
            ax.plot(x, y, "ks", ms=6, mfc="none")
        else:
            ax.plot(x, y, "--" if kind == "dashed" else "-", lw=1.3, label=s["label"], color=f"C{i}")
    for h in spec.get("hlines", []):
        ax.axhline(h, color="0.6", lw=0.7, ls=":")
    ax.set_xscale(spec.get("xscale", "linear"))
    ax.set_yscale(spec.get("yscale", "linear"))
    for axis, log in ((ax.xaxis, logx), (ax.yaxis, logy)):
        if log:
            axis.set_minor_formatter(NullFormatter())   # labelled minor ticks overlap on short log ranges
    ax.set_xlabel(spec["xlabel"])
    ax.set_ylabel(spec["ylabel"])
    ax.set_title(spec["title"], fontsize=10)
    ax.grid(alpha=0.3, which="both")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    fig.tight_layout()
    return _png(fig)


def _figure(spec: dict, caption: str = "") -> str:
    return (f'<figure id="{_e(spec["id"])}"><img alt="{_e(spec["title"])}" src="{draw(spec)}">'
            f"<figcaption>{_e(caption or spec['title'])}</figcaption></figure>")


def _table(cols: list[str], rows: list[list[str]], cls: list[str] | None = None, ids: list[str] | None = None) -> str:
    head = "".join(f"<th>{_e(c)}</th>" for c in cols)
    body = []
    for k, r in enumerate(rows):
        c = f' class="{_e(cls[k])}"' if cls else ""
        i = f' data-id="{_e(ids[k])}"' if ids else ""
        body.append(f"<tr{c}{i}>" + "".join(r) + "</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def _td(v, cls: str = "", spec: str = ".4g") -> str:
    num = isinstance(v, (int, float)) and not isinstance(v, bool)
    c = " ".join(x for x in (cls, "num" if num else "") if x)
    return f'<td{f" class={chr(34)}{c}{chr(34)}" if c else ""}>{_e(fmt(v, spec))}</td>'


def _pm(v, err, cls: str = "") -> str:
    """A value with the continuum run's own error estimate: "x ± e" (validation.accuracy), or just x."""
    if err is None or not isinstance(v, (int, float)) or isinstance(v, bool):
        return _td(v, cls)
    c = " ".join(x for x in (cls, "num") if x)
    return f'<td class="{c}">{_e(fmt(v, ".4g"))} ± {_e(fmt(err, ".2g"))}</td>'


def _src(r: dict) -> str:
    if not r.get("run"):
        return "<td></td>"
    parts = [_e(r["run"])]
    if r.get("scene_file"):
        parts.append(f'<div class="src">scene: {_e(r["scene_file"])}</div>')
    if r.get("result_file"):
        parts.append(f'<div class="src">result: {_e(r["result_file"])}</div>')
    return "<td>" + "".join(parts) + "</td>"


def _status_cls(s: str) -> str:
    return s.replace(" ", "-")


def _paper(sec: dict) -> str:
    rows = sec["rows"]
    cells = [[_td(r["figure"]), _td(r["quantity"]), _td(r["paper"]), _pm(r["ours"], r.get("ours_err"), "ours"),
              _td(r["unit"]),
              _td(r["tolerance"]), _td(r["status"], "status"), f'<td class="note">{_e(r["note"])}</td>',
              f'<td class="note why">{_e(r.get("reason", ""))}</td>', _src(r)]
             for r in rows]
    out = _table(["figure / eq", "quantity", "paper", "ours", "unit", "tolerance", "verdict", "note", "why not pass",
                  "from"], cells,
                 [_status_cls(r["status"]) for r in rows], [r["id"] for r in rows])
    figs = "".join(_figure(f) for f in sec["figures"])
    return out + f"<h3>Sweeps and curves</h3><div>{figs}</div>"


def _md(sec: dict) -> str:
    parts = []
    if not sec["compares"]:
        parts.append("<p>No matched compare in this tier.</p>")
    for b in sec["compares"]:
        parts.append(f'<h3 id="md-{_e(b["name"])}">{_e(b["name"])}</h3>')
        if b.get("error"):
            parts.append(f'<p class="headline FAIL">failed: {_e(b["error"])}</p>')
            continue
        img = _file_png(b["image_file"])
        if img:
            parts.append(f'<figure class="wide"><img alt="compare {_e(b["name"])}" src="{img}"><figcaption>continuum (lines) and '
                         f"MD (dots): force and profiles at matching displacements</figcaption></figure>")
        cells = [[_td(m["metric"]), _pm(m["continuum"], m.get("continuum_err")), _td(m["md"]), _td(m["ratio"]),
                  _td(m["difference_nm"]),
                  _td(m["tolerance"]), _td(m["status"], m["status"]),
                  f'<td class="note why">{_e(m.get("reason", ""))}</td>'] for m in b["metrics"]]
        if b.get("passed") is False:
            parts.append(f'<p class="headline FAIL">continuum vs MD DISAGREE on '
                         f'{_e(", ".join(m["metric"] for m in b["metrics"] if m["status"] == "FAIL"))}</p>')
        parts.append(_table(["metric", "continuum", "MD", "ratio C/MD", "difference (nm)", "tolerance", "verdict",
                             "why not pass"],
                            cells, ids=[f"md:{b['name']}:{m['metric']}" for m in b["metrics"]]))
        w = b["wall_s"]
        parts.append("<p>wall time: " + ", ".join(f"{_e(k)} {fmt(v, '.3g')} s" for k, v in w.items())
                     + f"; matched: {_e(', '.join(f'{k} = {fmt(v)}' for k, v in b['matched'].items()))}</p>")
        parts.append(f'<p class="src">scene: {_e(b["scene_file"])}<br>result: {_e(b["result_file"])}</p>')
    return "".join(parts)


def _speed(sec: dict) -> str:
    parts = []
    summary = [[_td(f["title"]), _td(next((c["fidelity"] for c in f["cheapest"] if c["threshold"] == 0.03), None)),
                _td(next((c["time_s"] for c in f["cheapest"] if c["threshold"] == 0.03), None), spec=".3g")]
               for f in sec["families"]]
    parts.append("<h3>Summary: the cheapest fidelity within 3 %</h3>"
                 + _table(["family", "cheapest within 3 %", "CPU time (s)"], summary,
                          ids=[f"speed:{f['id']}" for f in sec["families"]]))
    for f in sec["families"]:
        parts.append(f'<h3 id="speed-{_e(f["id"])}">{_e(f["title"])}</h3><p>{_e(f["note"])}; reference: '
                     f"{_e(f['reference'])}. {_e(f['auto'] or '')}</p>")
        parts.append(_figure(f["figure"], "CPU time against relative error; black steps: the Pareto front; dotted: "
                                          "1 %, 3 %, 10 %"))
        cells = [[_td(c["threshold"], spec=".0%"), _td(c["fidelity"]), _td(c["time_s"], spec=".3g"),
                  _td(c["error"], spec=".2%")] for c in f["cheapest"]]
        parts.append(_table(["error goal", "cheapest fidelity", "CPU time (s)", "its error"], cells))
        pts = sorted(f["points"], key=lambda p: (p["time_s"] is None, p["time_s"] or 0))
        cells = [[_td(p["fidelity"], "front" if p.get("on_front") else ""), _td(p["time_s"], spec=".3g"),
                  _td(p["wall_s"], spec=".3g"), _td(p["value"]),
                  _td(None if p.get("reference") else p["error"], spec=".3%"),
                  _td("reference" if p.get("reference") else ("yes" if p.get("on_front") else "")),
                  _td("yes" if p.get("auto") else "")] for p in pts]
        parts.append(_table(["fidelity", "CPU time (s)", "wall time (s)", "value (nN)", "error", "Pareto front",
                             "auto"], cells))
    return "".join(parts)


def _hard(sec: dict) -> str:
    rows = sec["rows"]
    cells = [[_td(r["case"]), _td(r["expected"]), _td(r["seen"]), _td(r["status"], "status"),
              f'<td class="note why">{_e(r.get("reason", ""))}</td>', _src(r)] for r in rows]
    return _table(["case", "the physics expects", "the continuum runs show", "", "why not as expected", "from"], cells,
                  [_status_cls(r["status"]) for r in rows], [r["id"] for r in rows])


def _env(sec: dict, doc: dict) -> str:
    e = sec["environment"]
    kv = [("tier", doc["tier"]), ("report wall time (s)", fmt(doc["wall_s"], ".4g")),
          ("runs", f"{doc['counts']['runs']} ({doc['counts']['ran']} ran, {doc['counts']['reused']} reused from the "
                   f"cache, {doc['counts']['failed']} failed)"),
          ("workers", doc["options"]["workers"]), ("python", e["python"]), ("gnrvdw", e["gnrvdw"]),
          ("git commit", e["git_commit"] + (" (with local changes)" if e["git_dirty"] else "")),
          ("CPU", e["cpu"]), ("cores", f"{e['cores']} ({e['usable_cores']} usable)"),
          ("load average at start (1, 5, 15 min)", ", ".join(f"{x:.2f}" for x in e["load_average_start"])),
          ("load average at end", ", ".join(f"{x:.2f}" for x in e["load_average_end"])),
          ("platform", e["platform"]), ("host", e["host"]), ("created (UTC)", doc["created_utc"])]
    kv += [(f"package {k}", v or "not installed") for k, v in e["packages"].items()]
    out = _table(["", ""], [[_td(k), _td(v)] for k, v in kv])
    runs = sorted(sec["runs"], key=lambda r: -(r["wall_s"] or 0))
    cells = [[_td(r["run"]), _td(r["engine"]), _td(r["wall_s"], spec=".3g"), _td(r.get("cpu_s"), spec=".3g"),
              _td("cache" if r["reused"] else "ran"), _td(r["error"] or ""), _td(r["key"])] for r in runs]
    return out + "<h3>Each run's wall time</h3>" + _table(
        ["run", "engine", "wall time (s)", "CPU time (s)", "", "error", "cache key"], cells,
        ids=[f"run:{r['run']}" for r in runs])


def render(doc: dict, out_dir: Path) -> Path:
    """Write out_dir/index.html from a report document."""
    secs = {s["id"]: s for s in doc["sections"]}
    env = secs["env"]["environment"]
    toc = "".join(f'<li><a href="#{_e(s["id"])}">{_e(s["title"])}</a></li>' for s in doc["sections"])
    v = doc["verdicts"]
    failing = [(sec, f) for sec in ("md", "paper", "hard") for f in v[sec]["failing"]]
    body = [f"<h1>gnrvdw validation report ({_e(doc['tier'])} tier)</h1>",
            f'<p class="headline {"FAIL" if v["failed"] else "pass"}" id="headline">{_e(doc["headline"])}</p>',
            ('<ul class="failing">' + "".join(f'<li><a href="#{_e(sec)}">{_e(f["id"])}</a>'
                                              + (f" ({_e(', '.join(f['metrics']))})" if f.get("metrics") else "")
                                              + f": {_e(f['reason'])}</li>" for sec, f in failing) + "</ul>")
            if failing else "",
            f'<div class="summary">Continuum model of graphene nanoribbons peeling and sliding on graphene (Xue, Chen, '
            f"Wang &amp; Huang, JMPS 2022) against the paper and against MD; every row that does not pass says why. "
            f"{doc['counts']['runs']} runs ({doc['counts']['ran']} ran now, {doc['counts']['reused']} from the cache, "
            f"{doc['counts']['failed']} failed) in {fmt(doc['wall_s'], '.4g')} s on {_e(env['cpu'])}, "
            f"{env['usable_cores']} cores, {doc['options']['workers']} workers; commit {_e(env['git_commit'][:10])}."
            f"</div><ul>{toc}</ul>"]
    render_of = {"paper": lambda s: _paper(s), "md": _md, "speed": _speed, "hard": _hard,
                 "env": lambda s: _env(s, doc)}
    for s in doc["sections"]:
        body.append(f'<h2 id="{_e(s["id"])}">{_e(s["title"])}</h2>')
        if s.get("intro"):
            body.append(f"<p>{_e(s['intro'])}</p>")
        body.append(render_of[s["id"]](s))
    page = ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>gnrvdw report ({_e(doc['tier'])})</title><style>{CSS}</style></head><body>"
            + "\n".join(body) + "</body></html>\n")
    path = Path(out_dir) / "index.html"
    atomic_write_text(path, page)
    return path
