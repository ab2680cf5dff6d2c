"""gnrvdw report: the page and report.json agree, the page opens in a real browser with every image decoded, and a
report killed mid-way reruns only the runs it had not finished (on the reduced "test" tier: the quick tier itself
takes minutes)."""

import html.parser
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gnrvdw.validation import report as rp
from gnrvdw.validation.compare import KNOWN_CAUSES, KNOWN_CAUSES_WITH_EDGES, NO_CAUSE
from gnrvdw.validation.report.html import _paper, fmt

REPO = Path(__file__).resolve().parents[1]
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"


class _Rows(html.parser.HTMLParser):
    """data-id -> the text of the td.ours cell (or of every cell) of each table row with a data-id."""

    def __init__(self):
        super().__init__()
        self.rows, self.imgs, self.external = {}, [], []
        self._id, self._cls, self._buf, self._cells = None, None, None, None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "tr" and "data-id" in a:
            self._id, self._cells = a["data-id"], []
        elif tag == "td" and self._id is not None:
            self._cls, self._buf = a.get("class", ""), []
        elif tag == "img":
            self.imgs.append(a.get("src", ""))
        for k in ("src", "href"):
            v = a.get(k)
            if v and not (v.startswith("data:") or v.startswith("#")):
                self.external.append(v)
        if tag in ("script", "link", "iframe", "object"):
            self.external.append(tag)

    def handle_data(self, data):
        if self._buf is not None:
            self._buf.append(data)

    def handle_endtag(self, tag):
        if tag == "td" and self._buf is not None:
            self._cells.append(("".join(self._buf), self._cls))
            self._buf = None
        elif tag == "tr" and self._id is not None:
            self.rows[self._id] = self._cells
            self._id = None


def _headline_of_page(page: Path) -> tuple[str, str]:
    """(class, text) of the page's first element with the class "headline"."""
    text = page.read_text(encoding="utf-8")
    i = text.index('class="headline ')
    cls = text[i + len('class="'):text.index('"', i + len('class="'))]
    body = text[text.index(">", i) + 1:text.index("</p>", i)]
    return cls, html.unescape(body)


def _assert_every_verdict_that_does_not_pass_says_why(doc: dict) -> None:
    secs = {s["id"]: s for s in doc["sections"]}
    for r in secs["paper"]["rows"]:
        assert r["status"] == "pass" or r.get("reason"), r["id"]
    for r in secs["hard"]["rows"]:
        assert r["status"] == "consistent" or r.get("reason"), r["id"]
    for b in secs["md"]["compares"]:
        for m in b.get("metrics", []):
            assert m["status"] == "pass" or m.get("reason"), (b["name"], m["metric"])


def _parse(page: Path) -> _Rows:
    p = _Rows()
    p.feed(page.read_text(encoding="utf-8"))
    return p


@pytest.fixture(scope="module")
def test_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    doc = rp.report(out, tier="test", progress=False)
    return out, doc


@pytest.mark.slow
def test_page_and_report_json_hold_the_same_rows(test_report):
    out, doc = test_report
    saved = json.loads((out / "report.json").read_text())
    assert saved["counts"] == doc["counts"] and saved["counts"]["failed"] == 0
    page = _parse(out / "index.html")
    rows = rp.all_rows(saved)
    assert rows and {r["id"] for r in rows} <= set(page.rows)
    for r in saved["sections"][0]["rows"]:
        ours = [text for text, cls in page.rows[r["id"]] if "ours" in cls.split()]
        shown = fmt(r["ours"]) + ("" if r.get("ours_err") is None else f" ± {fmt(r['ours_err'], '.2g')}")
        assert ours == [shown], r["id"]
        assert r["status"] in ("pass", "FAIL", "paper inconsistent", "not available", "note", "error")
        if r["status"] in ("pass", "FAIL"):
            assert r["tolerance"], r["id"]
    # every run the page lists is in report.json, with the scene file and result it came from
    runs = {r["run"]: r for r in saved["sections"][-1]["runs"]}
    assert {f"run:{n}" for n in runs} <= set(page.rows)
    for r in runs.values():
        assert Path(r["scene_file"]).is_file() and Path(r["result_file"]).is_file()
    # the paper's closed forms pass at the paper's parameters; the paper's own inconsistencies are flagged
    status = {r["id"]: r["status"] for r in rows}
    assert status["closed:F_xmax_nN"] == "pass" and status["closed:z0_inversion"] == "paper inconsistent"
    assert status["fig5:rigid5"] == "pass"                       # a model run at the paper's parameters


def test_page_is_self_contained(test_report):
    out, _ = test_report
    page = _parse(out / "index.html")
    assert page.external == []
    assert page.imgs and all(s.startswith("data:image/png;base64,") for s in page.imgs)


CHECK = """<script>
window.__errors = [];
window.addEventListener('error', e => window.__errors.push(String(e.message || (e.target && e.target.src) || e)), true);
const _ce = console.error; console.error = (...a) => { window.__errors.push(a.join(' ')); _ce(...a); };
window.addEventListener('load', () => {
  const imgs = Array.from(document.images).map(i => [i.complete, i.naturalWidth, i.naturalHeight]);
  const pre = document.createElement('pre'); pre.id = '__check';
  pre.textContent = JSON.stringify({imgs: imgs, errors: window.__errors});
  document.body.appendChild(pre);
});
</script>"""


@pytest.mark.skipif(not Path(CHROMIUM).exists(), reason="needs chromium (.ci/run installs it)")
@pytest.mark.slow
def test_page_opens_in_headless_chromium_without_errors_and_every_image_decodes(test_report, tmp_path):
    out, _ = test_report
    page = (out / "index.html").read_text(encoding="utf-8")
    check = tmp_path / "check.html"
    check.write_text(page.replace("<head>", "<head>" + CHECK, 1), encoding="utf-8")
    p = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--enable-logging=stderr", "--v=0",
                        f"--user-data-dir={tmp_path / 'profile'}", "--virtual-time-budget=15000", "--dump-dom",
                        check.as_uri()], capture_output=True, text=True, timeout=120)
    dom = p.stdout
    assert '<pre id="__check">' in dom, p.stderr[-2000:]
    data = json.loads(html.unescape(dom.split('<pre id="__check">', 1)[1].split("</pre>", 1)[0]))
    assert data["errors"] == []
    n_imgs = len(_parse(out / "index.html").imgs)
    assert len(data["imgs"]) == n_imgs > 0
    assert all(done and w > 0 and h > 0 for done, w, h in data["imgs"])
    # the page's own console (chromium logs it on stderr as CONSOLE lines): nothing
    assert [ln for ln in p.stderr.splitlines() if "CONSOLE" in ln] == []


def _values(doc: dict) -> dict:
    """The numbers of a report that do not depend on the clock."""
    secs = {s["id"]: s for s in doc["sections"]}
    rows = {r["id"]: (r.get("ours"), r.get("status"), r.get("seen")) for r in rp.all_rows(doc)}
    pts = {(f["id"], p["fidelity"]): (p["value"], p["error"]) for f in secs["speed"]["families"]
           for p in f["points"]}
    return {"rows": rows, "points": pts}


def _n_finished(folder: Path) -> int:
    """Finished runs: their final folder (an unfinished one is ".KEY.running", renamed when it finishes)."""
    return sum(not p.parent.name.startswith(".") for p in folder.glob("*/result.json"))


@pytest.mark.slow
def test_a_killed_report_reruns_only_the_missing_runs_and_gives_the_same_numbers(tmp_path):
    out = tmp_path / "killed"
    code = (f"from validation.report import report; report({str(out)!r}, tier='test', progress=False)")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")]))}
    proc = subprocess.Popen([sys.executable, "-c", code], env=env, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    done_dir = out / "cache" / "run"
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if _n_finished(done_dir) >= 2:
                break
            time.sleep(0.02)
        assert proc.poll() is None, "the report finished before it could be killed"
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    assert not (out / "report.json").exists()
    finished = _n_finished(done_dir)
    total = len({j.key for j in rp.plan("test")})
    assert 2 <= finished < total
    resumed = rp.report(out, tier="test", progress=False)
    assert resumed["counts"]["ran"] == total - finished
    assert resumed["counts"]["reused"] == finished and resumed["counts"]["failed"] == 0
    # a report run at once gives the same numbers
    fresh = rp.report(tmp_path / "fresh", tier="test", progress=False)
    assert fresh["counts"]["ran"] == total
    a, b = _values(resumed), _values(fresh)
    assert a == b
    # and a third run runs nothing
    again = rp.report(out, tier="test", progress=False)
    assert again["counts"]["ran"] == 0 and again["counts"]["reused"] == total


@pytest.mark.slow
def test_report_cli_bad_workers_is_a_one_line_usage_error(tmp_path):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")]))}
    p = subprocess.run([sys.executable, "-m", "gnrvdw.validation.cli", "report", "--workers", "0", "--out", str(tmp_path)],
                       capture_output=True, text=True, env=env)
    assert p.returncode == 2
    assert p.stderr.count("\n") == 1 and "--workers" in p.stderr


def test_a_continuum_value_is_shown_with_its_run_s_error_estimate():
    result = {"error_estimate": {"metrics": {"peak_force_nN": {"abs": 0.004}, "period_nm": {"abs": None}}}}
    assert rp.est(result, "peak_force_nN", 2.0) == pytest.approx(0.002)
    assert rp.est(result, "period_nm") is None and rp.est({}, "peak_force_nN") is None
    r = rp.row("x:peak", "Fig 4", "peak / F_x^max", 1.0, 0.998, rel=0.01, err=rp.est(result, "peak_force_nN", 5.0))
    page = _paper({"rows": [r], "figures": []})
    assert "0.998 ± 0.0008" in page and r["status"] == "pass"


def test_pareto_front_and_cheapest_fidelity():
    pts = [{"fidelity": "a", "time_s": 1.0, "error": 0.2}, {"fidelity": "b", "time_s": 2.0, "error": 0.05},
           {"fidelity": "c", "time_s": 3.0, "error": 0.1}, {"fidelity": "d", "time_s": 4.0, "error": 0.005}]
    assert [p["fidelity"] for p in rp.pareto(pts)] == ["a", "b", "d"]
    fam = rp._family("x", "x", [dict(p, kind="continuum") for p in pts], "ref", "")
    assert [(c["threshold"], c["fidelity"]) for c in fam["cheapest"]] == [(0.01, "d"), (0.03, "d"), (0.1, "b")]
    assert [p["on_front"] for p in fam["points"]] == [True, True, False, True]


@pytest.mark.lammps
def test_md_compare_section_from_a_real_tiny_lammps_run(tmp_path):
    """Section 2 and the MD-matched speed family from the quick tier's tiny compare (L = 2.5 nm, 12 steps)."""
    doc = rp.report(tmp_path, tier="quick", only=("md_zigzag_constrained_L2.5", "mdfam_mesh0.25_step0.0125"),
                    progress=False)
    assert doc["counts"] == {"runs": 2, "ran": 2, "reused": 0, "failed": 0}
    secs = {s["id"]: s for s in doc["sections"]}
    (block,) = secs["md"]["compares"]
    assert set(block["wall_s"]) == {"continuum", "lammps"} and all(v > 0 for v in block["wall_s"].values())
    peak = next(m for m in block["metrics"] if m["metric"] == "peak_force_nN")
    assert peak["ratio"] == pytest.approx(peak["continuum"] / peak["md"])
    assert peak["status"] == ("pass" if abs(peak["ratio"] - 1) <= peak["tolerance"] else "FAIL")
    (fam,) = [f for f in secs["speed"]["families"] if f["id"] == "md_zigzag_constrained_L2.5"]
    md = next(p for p in fam["points"] if p["kind"] == "md")
    assert md["reference"] and md["value"] == peak["md"] and md["time_s"] > 0
    cont = next(p for p in fam["points"] if p["run"] == "mdfam_mesh0.25_step0.0125")
    assert cont["error"] == pytest.approx(abs(cont["value"] / peak["md"] - 1))
    # the headline counts the compare first when it disagrees, and each failing metric says why
    _assert_every_verdict_that_does_not_pass_says_why(doc)
    failing = [m["metric"] for m in block["metrics"] if m["status"] == "FAIL"]
    assert block["passed"] is (not failing)
    if failing:
        assert doc["headline"].startswith("FAIL - matched compares 0 agree, 1 DISAGREE: md_zigzag_constrained_L2.5")
        assert all(m in doc["headline"] for m in failing)
        for m in block["metrics"]:
            if m["status"] == "FAIL":
                # the compare ran with the fitted edge term (its default on a 1 nm ribbon): what is left of the gap
                assert m["reason"].startswith(KNOWN_CAUSES_WITH_EDGES.get(m["metric"], NO_CAUSE))
        cls, text = _headline_of_page(tmp_path / "index.html")
        assert cls == "headline FAIL" and text == doc["headline"]
    else:
        assert "matched compares 1 agree, 0 DISAGREE" in doc["headline"]
    page = _parse(tmp_path / "index.html")
    assert any(f"md:md_zigzag_constrained_L2.5:{m['metric']}" in page.rows for m in block["metrics"])
    assert len(page.imgs) >= 2 and all(s.startswith("data:image/png;base64,") for s in page.imgs)


@pytest.mark.slow
def test_two_worker_processes_give_the_same_numbers(test_report, tmp_path):
    _, serial = test_report
    parallel = rp.report(tmp_path, tier="test", workers=2, progress=False)
    assert parallel["counts"]["ran"] == serial["counts"]["ran"] and parallel["counts"]["failed"] == 0
    assert _values(parallel) == _values(serial)


def test_the_headline_counts_each_section_and_every_row_that_does_not_pass_says_why(test_report):
    out, doc = test_report
    saved = json.loads((out / "report.json").read_text())
    assert next(iter(saved)) == "headline" and saved["headline"] == doc["headline"]
    secs = {s["id"]: s for s in saved["sections"]}
    st = [r["status"] for r in secs["paper"]["rows"]]
    v = saved["verdicts"]
    assert (v["paper"]["pass"], v["paper"]["FAIL"]) == (st.count("pass"), st.count("FAIL") + st.count("error"))
    assert f"paper rows {v['paper']['pass']} pass, {v['paper']['FAIL']} FAIL, {v['paper']['other']} other" \
        in saved["headline"]
    hard = [r["status"] for r in secs["hard"]["rows"]]
    assert f"hard cases {hard.count('consistent')} as expected, {hard.count('differs')} not" in saved["headline"]
    assert saved["headline"].startswith("FAIL - " if v["failed"] else "pass - ")
    _assert_every_verdict_that_does_not_pass_says_why(saved)
    assert any(r["status"] != "pass" for r in secs["paper"]["rows"])        # the paper's own inconsistencies
    # the page opens with the same line, red when anything fails
    cls, text = _headline_of_page(out / "index.html")
    assert text == saved["headline"] and cls.split()[1] == ("FAIL" if v["failed"] else "pass")


@pytest.mark.slow
def test_a_hard_case_that_differs_heads_the_report_with_its_measured_reason(tmp_path):
    """Real continuum runs of the quick tier: the constrained L = 40 nm slide, where the row compares the force
    before the largest slip against 20 % of the peak, and the unconstrained L = 2 nm slide, whose rigid-flake row
    has no tolerance and states the measured cause (the free normal)."""
    doc = rp.report(tmp_path, tier="quick", only=("fig5_zigzag_constrained_L40", "fig12_zigzag_unconstrained_L2"),
                    progress=False)
    rows = {r["id"]: r for r in rp.all_rows(doc)}
    _assert_every_verdict_that_does_not_pass_says_why(doc)
    assert rows["hard:rigid_unconstrained_L2"]["status"] == "-"
    assert rows["hard:rigid_unconstrained_L2"]["reason"] == KNOWN_CAUSES["hard:rigid_unconstrained_L2"]
    snap = rows["hard:snap_L40"]
    if snap["status"] == "differs":
        assert doc["verdicts"]["failed"] and doc["headline"].startswith("FAIL - hard cases")
        assert "hard:snap_L40" in doc["headline"].split(" | ")[0]
        assert "% of the" in snap["reason"] and NO_CAUSE in snap["reason"]
        assert {"id": "hard:snap_L40", "reason": snap["reason"]} in doc["verdicts"]["hard"]["failing"]
    else:
        assert snap["status"] == "consistent" and not snap.get("reason")


@pytest.mark.parametrize("only,failing", [("fig5_zigzag_constrained_L40", True), ("fig5_zigzag_constrained_L5", False)])
@pytest.mark.slow
def test_report_strict_exits_1_when_a_verdict_fails_and_its_last_line_is_the_headline(tmp_path, only, failing):
    """gnrvdw report --strict on a reduced quick report of one real run: exit 1 exactly when report.json's verdicts
    fail; without --strict the exit status is 0 either way (no run failed)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")]))}
    cmd = [sys.executable, "-m", "gnrvdw.validation.cli", "report", "--only", only, "--out", str(tmp_path),
           "--workers", "1", "--no-progress"]
    p = subprocess.run(cmd + ["--strict"], capture_output=True, text=True, env=env, timeout=600)
    saved = json.loads((tmp_path / "report.json").read_text())
    assert saved["verdicts"]["failed"] is failing
    assert p.returncode == (1 if failing else 0), p.stderr
    assert p.stdout.strip().splitlines()[-1] == saved["headline"]
    for f in saved["verdicts"]["hard"]["failing"]:
        assert f"FAIL {f['id']}: {f['reason']}" in p.stdout
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert p.returncode == 0, p.stderr
