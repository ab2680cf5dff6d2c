"""`gnrvdw run` end to end through the installed console script: a real continuum run, its files and its physics."""

import csv
import math
import json
import shutil
import subprocess
from pathlib import Path

import pytest

from gnrvdw.continuum import closed_form as cf
from gnrvdw.units import EV_PER_NM_IN_NN as NN
from cli_helpers import gnrvdw_cmd as _gnrvdw

SCENE = """
name = "cli_slide"
[ribbon]
length_nm = 20.0
width_nm = 1.0
orientation = "zigzag"
[loading]
mode = "slide"
end_displacement_nm = 0.6
step_nm = 0.005
[constraints]
lateral = "fixed"
normal = "fixed"
"""


ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_continuum_run_through_the_console_script(tmp_path):
    scene = tmp_path / "slide.toml"
    scene.write_text(SCENE)
    out = tmp_path / "out"
    p = subprocess.run(_gnrvdw() + ["run", str(scene), "--engine", "continuum", "--out", str(out), "--no-progress"],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert "cli_slide" in p.stdout and "result.json" in p.stdout
    result = json.loads((out / "result.json").read_text())
    assert result["schema"] == "gnrvdw.result/1" and result["engine"] == "continuum" and result["wall_s"] > 0
    m = result["metrics"]
    # Eq (22): a constrained zigzag ribbon of L = 20 nm slides at Fx^max (the peak is flat for L > ~20 nm, Fig. 5)
    assert m["peak_force_nN"] == pytest.approx(cf.F_x_max_eV_per_nm(1.0) * NN, rel=0.01)
    # stick-slip with the lattice period along zigzag, sqrt(3) a (Sec. 5.2.1)
    assert m["period_nm"] == pytest.approx(3 ** 0.5 * 0.142, rel=0.03)
    # at the first slip the strain decays from eps_xm at the grip as exp(-s / lambda_x) (Eqs 20, 26); the
    # largest element strain is that at the first element's midpoint, h / 2 from the end (observed 2 % above the
    # linearised decay: near its maximum the sine traction is softer than its tangent, so the strain decays slower)
    h = result["model"]["mesh_nm"]
    assert m["max_strain"] == pytest.approx(cf.eps_xm() * math.exp(-h / 2 / cf.lambda_x_nm()), rel=0.04)
    assert m["max_strain"] < cf.eps_xm()
    rows = list(csv.reader((out / "curve.csv").open()))
    assert len(rows) - 1 == len(result["curve"]["end_displacement_nm"])
    assert (out / "curve.png").stat().st_size > 1000


@pytest.mark.slow
def test_resume_of_a_finished_run_reproduces_it(tmp_path):
    scene = tmp_path / "slide.toml"
    scene.write_text(SCENE.replace("0.6", "0.3"))
    out = tmp_path / "out"
    cmd = _gnrvdw() + ["run", str(scene), "--engine", "continuum", "--out", str(out), "--no-progress"]
    assert subprocess.run(cmd, capture_output=True, timeout=300).returncode == 0
    first = json.loads((out / "result.json").read_text())["curve"]
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    p = subprocess.run(cmd[:-2] + [str(copy), "--resume", "--no-progress"], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    again = json.loads((copy / "result.json").read_text())["curve"]
    assert again["force_nN"]["axial"] == pytest.approx(first["force_nN"]["axial"], abs=1e-12)


@pytest.mark.parametrize("args, words", [
    (["run", "missing.toml", "--engine", "continuum", "--out", "o"], ["missing.toml"]),
    (["run", "{scene}", "--engine", "abaqus", "--out", "o"], ["abaqus", "continuum", "lammps"]),
])
@pytest.mark.slow
def test_cli_errors_are_one_line_with_exit_status_2(tmp_path, args, words):
    scene = tmp_path / "s.toml"
    scene.write_text(SCENE)
    args = [a.replace("{scene}", str(scene)) for a in args]
    p = subprocess.run(_gnrvdw() + args, capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert p.returncode == 2
    err = p.stderr.strip()
    assert len(err.splitlines()) == 1 and all(w in err for w in words), err


@pytest.mark.slow
def test_a_refused_run_keeps_the_previous_results(tmp_path):
    """The engine's own limits are checked before the output folder is touched; a run that fails or is killed
    writes beside the previous one (DIR/.running), so it costs nothing either."""
    scene = tmp_path / "s.toml"
    scene.write_text((ROOT / "examples" / "slide_zigzag_constrained_L5.toml").read_text())
    out = tmp_path / "out"
    cmd = _gnrvdw() + ["run", str(scene), "--engine", "continuum", "--out", str(out), "--no-progress"]
    assert subprocess.run(cmd, capture_output=True, timeout=300).returncode == 0
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    # two elements of 2.5 nm > 0.45 lambda_x = 2.18 nm: too coarse for the slide, refused
    scene.write_text(scene.read_text().replace('mesh_nm = "auto"', "mesh_nm = 3.0"))
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert p.returncode == 2 and "mesh_nm" in p.stderr and len(p.stderr.strip().splitlines()) == 1
    assert {q.name: q.read_bytes() for q in out.iterdir() if q.is_file()} == before


@pytest.mark.slow
def test_out_naming_a_file_and_a_broken_pipe_are_not_tracebacks(tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    p = subprocess.run(_gnrvdw() + ["run", str(ROOT / "examples" / "peel_L7.toml"), "--out", str(f)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "is a file" in p.stderr and "Traceback" not in p.stderr
    p = subprocess.run(" ".join(_gnrvdw()) + " analytic --json | head -c 10", shell=True, capture_output=True,
                       text=True, timeout=120)
    assert "Traceback" not in p.stderr and "BrokenPipe" not in p.stderr
