"""`gnrvdw compare`: the matched continuum scene (parameters, width, grip), the compare folder's contract, reuse of
finished runs, and one-line errors."""

import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

from gnrvdw.validation.compare import (KNOWN_CAUSES, KNOWN_CAUSES_WITH_EDGES, NO_CAUSE, compare, matched_continuum,
                                       md_start_steps)
from gnrvdw.validation.compare import failing as failing_causes
from gnrvdw.validation.scene import dumps_scene, load_scene, scene_from_mapping
from cli_helpers import gnrvdw_cmd as _gnrvdw

ROOT = Path(__file__).resolve().parents[1]
A0 = 3.0 * math.sqrt(3.0) / 4.0 * 0.142**2

SLIDE = """name = "tiny_slide"
[ribbon]
length_nm = 2.5
width_nm = 1.0
orientation = "zigzag"
[loading]
mode = "slide"
end_displacement_nm = 0.15
step_nm = 0.0125
[constraints]
lateral = "fixed"
normal = "fixed"
"""


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("GNRVDW_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


def _scene(tmp_path, text=SLIDE, name="scene.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_matched_continuum_takes_the_md_ribbons_carbon_count_grip_and_fitted_potentials(tmp_path, cache):
    scene = load_scene(_scene(tmp_path))
    mapping, prov = matched_continuum(scene)
    from gnrvdw.validation.engines import lammps_engine as le
    system = le.system_for(scene)
    n_c = int((system.ribbon & (system.symbols == "C")).sum())
    assert prov["n_carbon"] == n_c
    # the continuum ribbon carries exactly the MD ribbon's carbon atoms over its built length: b L / A0 = N_C
    L = mapping["ribbon"]["length_nm"]
    assert L == pytest.approx(system.info["built_length_nm"]) and abs(L - 2.5) < math.sqrt(3) * 0.142 / 2
    assert mapping["ribbon"]["width_nm"] * L / A0 == pytest.approx(n_c, rel=1e-12)
    assert mapping["ribbon"]["width_nm"] > 1.0                      # a zigzag 1 nm ribbon carries more than b L / A0
    # the grip: from the ribbon's end to the MD grip's innermost carbon row (zigzag: 5 rows sqrt(3) a / 2 apart within
    # grip_nm = 0.5 of the last one, so a span of 4 x 0.123 nm plus half a row spacing)
    row = math.sqrt(3) * 0.142 / 2
    assert mapping["continuum"]["grip_nm"] == prov["grip_nm"] == pytest.approx(4.5 * row, rel=1e-6)
    assert prov["grip_nm"] == pytest.approx(system.info["grip_length_nm"] - 0.5 * system.info["axial_spacing_nm"])
    # the continuum runs at the MD's refined start step throughout, so both read the tangent from the same points
    assert mapping["loading"]["step_nm"] == pytest.approx(0.0025)
    # the fits of the MD's own potentials (REBO: Et ~ 243 N/m, nu ~ 0.40), not the paper's 345 N/m
    assert 230 < mapping["material"]["youngs_2d_N_per_m"] < 255
    assert "CC.KC-full" in prov["sources"]["interface"] and (cache / "fits").is_dir()
    # the mapping is a valid scene, and survives the TOML round trip
    s1 = scene_from_mapping(mapping)
    p = tmp_path / "cont.toml"
    p.write_text(dumps_scene(mapping))
    assert load_scene(p).to_dict() | {"name": ""} == s1.to_dict() | {"name": ""}


def test_a_pinned_interface_table_is_kept(tmp_path, cache):
    scene = load_scene(_scene(tmp_path, SLIDE + "[interface]\nepsilon1_meV = 0.5\n"))
    mapping, prov = matched_continuum(scene)
    assert mapping["interface"]["epsilon1_meV"] == 0.5
    assert "pinned" in prov["sources"]["interface"]


@pytest.mark.slow
def test_continuum_only_compare_writes_the_folder_and_reuses_a_finished_run(tmp_path, cache):
    out = tmp_path / "cmp"
    res = compare(_scene(tmp_path), out, engines=("continuum",), progress=False)
    for name in ("compare.json", "compare.png", "continuum_scene.toml", "continuum/result.json"):
        assert (out / name).is_file(), name
    assert json.loads((out / "compare.json").read_text())["matched"]["n_carbon"] == res["matched"]["n_carbon"]
    assert res["runs"]["continuum"]["reused"] is False
    first = json.loads((out / "continuum" / "result.json").read_text())
    again = compare(_scene(tmp_path), out, engines=("continuum",), progress=False)
    assert again["runs"]["continuum"]["reused"] is True
    assert json.loads((out / "continuum" / "result.json").read_text())["wall_s"] == first["wall_s"]
    # a finished run made by other code (an older version, an edited engine) is not reused: it is made again
    assert first["code"]["source"] and first["code"]["version"]
    stale = first | {"code": first["code"] | {"source": "0" * 16}}
    (out / "continuum" / "result.json").write_text(json.dumps(stale))
    third = compare(_scene(tmp_path), out, engines=("continuum",), progress=False)
    assert third["runs"]["continuum"]["reused"] is False
    assert json.loads((out / "continuum" / "result.json").read_text())["code"] == first["code"]
    # the continuum result is the matched scene's: its width is the carbon-count width
    assert first["scene"]["ribbon"]["width_nm"] == pytest.approx(res["matched"]["matched_width_nm"])


@pytest.mark.parametrize("extra,words", [(["--engines", "continuum,abaqus"], ["--engines", "allowed"]),
                                         (["--np", "0"], ["--np", ">= 1"])])
@pytest.mark.slow
def test_bad_compare_input_is_one_line_and_exit_2(tmp_path, cache, extra, words):
    p = subprocess.run(_gnrvdw() + ["compare", str(_scene(tmp_path)), "--out", str(tmp_path / "o")] + extra,
                       capture_output=True, text=True, timeout=120, env={**__import__("os").environ})
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and all(w in lines[0] for w in words), lines
    assert not (tmp_path / "o").exists()                              # refused before any work


@pytest.mark.slow
def test_out_naming_a_file_is_refused(tmp_path, cache):
    f = tmp_path / "afile"
    f.write_text("keep me")
    p = subprocess.run(_gnrvdw() + ["compare", str(_scene(tmp_path)), "--out", str(f), "--engines", "continuum"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "is a file" in p.stderr and f.read_text() == "keep me"


TINY_ARMCHAIR = (SLIDE.replace('"tiny_slide"', '"tiny_armchair_constrained"').replace("length_nm = 2.5", "length_nm = 3.0")
                 .replace('"zigzag"', '"armchair"'))


@pytest.mark.lammps
@pytest.mark.slow
def test_matched_tiny_armchair_slide_agrees_with_md(tmp_path, cache):
    """A real LAMMPS run and the matched continuum of the same 3 nm constrained armchair slide (30 load steps), with
    the fitted edges (compare's edges = "auto") and without: peak ratio 1.001 with, 0.983 without; initial stiffness
    1.033 with, 1.209 without (the MD ribbon's edges relax its start off the ideal AB registry, and the rod with
    edges starts at its edges' rest).  The whole curve within 6 % of the peak without edges (measured 4.7 %), 7 %
    with (6.2 %, the last point on the steep falling branch past the peak: the rod rests 3.45 pm back along the
    axis, the periodic fit's, the 3 nm MD ribbon 1.66 pm, its ends held by the bulk; the MD curve lies between)."""
    out = compare(_scene(tmp_path, TINY_ARMCHAIR), tmp_path / "cmp", progress=False)
    peak, k = out["metrics"]["peak_force_nN"], out["metrics"]["initial_stiffness_N_per_m"]
    assert peak["pass"] is True and peak["tolerance"] == 0.03, peak
    assert k["pass"] is True and abs(k["ratio_without_edges"] - 1.0) > 0.1, k
    assert abs(peak["ratio_without_edges"] - 1.0) < 0.03, peak
    m = json.loads((tmp_path / "cmp" / "lammps" / "result.json").read_text())["curve"]
    fm = np.asarray(m["force_nN"]["axial"])
    for run, tol in (("continuum", 0.07), ("continuum_no_edges", 0.06)):
        c = json.loads((tmp_path / "cmp" / run / "result.json").read_text())["curve"]
        fc = np.interp(m["end_displacement_nm"], c["end_displacement_nm"], c["force_nN"]["axial"])
        assert np.abs(fc - fm).max() < tol * fm.max(), run
    assert out["matched"]["start_stacking"] == "AB" and out["runs"]["lammps"]["wall_s"] > 0
    # the MD start against the built lattice: the fitted interface reproduces the built ribbon's rigid-translation
    # stiffness (measured 12.90 MD vs 13.14 N/m continuum), and the relaxed start, off the registry by the
    # edges, is softer (measured 12.03 N/m; -1.6 pm along the axis)
    k = out["md_start"]["rigid_axial_stiffness_N_per_m"]
    assert k["continuum"] == pytest.approx(k["md_built"], rel=0.05), k
    assert k["md_relaxed"] < k["md_built"], k


TINY_PEEL = """name = "tiny_peel"
[ribbon]
length_nm = 3.0
width_nm = 1.0
orientation = "zigzag"
[loading]
mode = "peel"
end_displacement_nm = 0.4
step_nm = 0.04
"""


@pytest.mark.lammps
@pytest.mark.slow
def test_matched_tiny_peel_agrees_with_md(tmp_path, cache):
    """A real LAMMPS run and the matched continuum of a 3 nm 90-degree peel lifted 0.4 nm (past the peak at ~0.4 z0
    and into the falling branch): the peak within the compare's own 3 % (measured 1.021) and the whole curve
    within 5 % of the peak (measured 3.4 %).  The initial stiffness is reported, not asserted (measured 1.09): the
    rigid MD grip patch and the continuum's rigid grip segment agree on the peak to ~2 % but not on the first
    picometres, where the grip's equivalent length matters most (the peel's sensitivity to it: docs/compare.md)."""
    out = compare(_scene(tmp_path, TINY_PEEL), tmp_path / "cmp", progress=False)
    peak = out["metrics"]["peak_force_nN"]
    assert peak["pass"] is True and peak["tolerance"] == 0.03, peak
    c = json.loads((tmp_path / "cmp" / "continuum" / "result.json").read_text())["curve"]
    m = json.loads((tmp_path / "cmp" / "lammps" / "result.json").read_text())["curve"]
    fm = np.asarray(m["force_nN"]["normal"])
    fc = np.interp(m["end_displacement_nm"], c["end_displacement_nm"], c["force_nN"]["normal"])
    assert np.abs(fc - fm).max() < 0.05 * fm.max()
    # past the peak both ribbons are partly detached: the falling branch is the interface's adhesion, not the grip
    late = np.asarray(m["end_displacement_nm"]) >= 0.2
    assert np.allclose(fc[late], fm[late], rtol=0.02)


@pytest.mark.parametrize("first_peak_nm", [0.0375, 0.06, 0.12, 0.35])
def test_md_start_steps_put_four_points_where_the_initial_stiffness_is_read(first_peak_nm):
    """The MD's refined start steps for a compare: at least four MD points (zero included) within 10 % of the
    continuum's first peak, where validation.metrics reads the tangent, on the scene's grid (its step halved)
    and never coarser than asked; unchanged where the defaults already do (a late peak)."""
    from gnrvdw.validation.metrics import initial_stiffness
    step, start = md_start_steps(0.0025, 0.0025, 6, first_peak_nm)
    assert step <= 0.0025 and math.log2(0.0025 / step) == int(math.log2(0.0025 / step)) and start >= 6
    d = np.concatenate([np.arange(start + 1) * step, start * step + 0.02 * np.arange(1, 40)])
    assert (d <= 0.1 * first_peak_nm).sum() >= 4
    if first_peak_nm >= 0.12:
        assert step == 0.0025
    # what the points buy: a convex curve f = k d + c d^2 peaking at first_peak_nm reads its tangent k
    k, c = 20.0, 2000.0
    f = np.where(d <= first_peak_nm, k * d + c * d * d, -1.0)
    assert initial_stiffness(d, f) == pytest.approx(k, rel=1e-6)


@pytest.mark.slow
def test_strict_compare_exits_0_on_a_continuum_only_run_without_a_verdict(tmp_path, cache):
    """--strict fails only a compare that fails: a continuum-only run has no verdict, so it exits 0 and says so."""
    out = tmp_path / "cmp"
    p = subprocess.run(_gnrvdw() + ["compare", str(_scene(tmp_path)), "--out", str(out), "--engines", "continuum",
                                    "--no-progress", "--strict"], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert json.loads((out / "compare.json").read_text()).get("passed") is None
    assert "no verdict" in p.stdout.strip().splitlines()[-1]


@pytest.mark.lammps
def test_strict_compare_exits_1_on_the_failing_tiny_zigzag_compare_and_names_each_failing_metric(tmp_path, cache):
    """The quick tier's tiny matched scene (2.5 nm constrained zigzag, 1 nm wide, H edges, full KC): even with the
    fitted edge term (compare's default here) the continuum is stiffer than the MD ribbon (docs/edges/README.md), so
    the compare fails; --strict exits 1, without it the exit status is 0, and the printed verdict names each failing
    metric with its known cause and the edge-free ratio beside it."""
    scene = _scene(tmp_path, SLIDE + '[atomistic]\ninterlayer_file = "CC.KC-full"\n')
    out = tmp_path / "cmp"
    p = subprocess.run(_gnrvdw() + ["compare", str(scene), "--out", str(out), "--no-progress", "--strict"],
                       capture_output=True, text=True, timeout=900)
    res = json.loads((out / "compare.json").read_text())
    failing = [k for k, m in res["metrics"].items() if m["pass"] is False]
    assert res["passed"] is False and "initial_stiffness_N_per_m" in failing, res["metrics"]
    assert p.returncode == 1, p.stderr
    verdict = p.stdout[p.stdout.index("DISAGREE on"):]
    for key in failing:
        line = next(ln for ln in verdict.splitlines() if ln.strip().startswith(f"FAIL {key}:"))
        assert failing_causes(res)[key] in line
        assert (KNOWN_CAUSES_WITH_EDGES.get(key) or KNOWN_CAUSES.get(key) or NO_CAUSE) in line
    assert "continuum_no_edges" in res and "without edges the ratio is" in verdict
    # the same compare, reused, without --strict: the exit status stays 0
    p = subprocess.run(_gnrvdw() + ["compare", str(scene), "--out", str(out), "--no-progress"],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0 and "DISAGREE on" in p.stdout, p.stderr
