"""The LAMMPS engine through the scene files and the CLI: peel, slide, kill + resume, MPI np=2, bad input."""

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from gnrvdw.atomistic.analysis import analyse, read_dump
from gnrvdw.atomistic.builder import build_system
from gnrvdw.atomistic.errors import LammpsRunError
from cli_helpers import TINY_LAMMPS_SLIDE, lammps_run_killed_after
from gnrvdw.validation.cli import main
from gnrvdw.validation.engines import lammps_engine
from gnrvdw.validation.scene import SceneError, load_scene

pytestmark = pytest.mark.lammps

PEEL = """
name = "tiny_peel"
[ribbon]
length_nm = 2.5
width_nm = 0.8
orientation = "zigzag"
[loading]
mode = "peel"
end_displacement_nm = 0.15
step_nm = 0.05
[atomistic]
grip_nm = 0.3
restart_every = 2
start_steps = 0
[output]
fields_every = 1
"""

SLIDE = TINY_LAMMPS_SLIDE


def _scene(tmp_path, text, name, **atomistic):
    extra = "".join(f"{k} = {json.dumps(v)}\n" for k, v in atomistic.items())
    text = text.replace("[atomistic]\n", "[atomistic]\n" + extra)
    path = tmp_path / f"{name}.toml"
    path.write_text(textwrap.dedent(text))
    return path


def _curve(out):
    return json.loads((Path(out) / "result.json").read_text())["curve"]


@pytest.mark.slow
def test_tiny_peel_end_to_end(tmp_path):
    scene = _scene(tmp_path, PEEL, "peel")
    out = tmp_path / "peel"
    assert main(["run", str(scene), "--engine", "lammps", "--out", str(out), "--no-progress"]) == 0
    result = json.loads((out / "result.json").read_text())
    assert result["engine"] == "lammps"
    c = result["curve"]
    assert c["end_displacement_nm"] == pytest.approx([0, 0.05, 0.10, 0.15])
    fz = np.array(c["force_nN"]["normal"])
    assert abs(fz[0]) < 0.01 and np.all(fz[1:] > 0.2)          # adhesion resists the lift
    assert np.allclose(c["end_nm"]["normal"], c["end_displacement_nm"], atol=1e-9)
    assert all(c["stable"])
    # force calls: per step in the curve, their total in the model; every minimiser iteration costs at least
    # one energy + force evaluation, and each step at least its setup and the final evaluation
    calls = c["force_calls"]
    assert len(calls) == len(c["end_displacement_nm"]) and all(n >= 2 for n in calls)
    assert result["model"]["force_calls"] == sum(calls) >= result["iterations"]["total"]
    # the dump (MDAnalysis) holds every step; the analysis sees the lifted end and the flat tail
    traj = read_dump(out / "dump.lammpstrj")
    assert list(traj.steps) == [0, 1, 2, 3]
    frames = analyse(traj, bin_nm=0.246)
    last = frames[-1]
    assert last["normal_profile_nm"][-1] > 0.1 and abs(last["normal_profile_nm"][0]) < 0.02
    assert np.isfinite(last["fields"].axial_strain).all()
    # fields written by the recorder agree with the dump analysis (same binning, same reference)
    with np.load(out / "fields" / "step_000003.npz") as z:
        assert np.allclose(z["u_nm"], last["fields"].u_nm, atol=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("adaptive", [False, True])
def test_kill_and_resume_gives_the_same_curve(tmp_path, adaptive):
    # adaptive: 10 grid steps of 0.01 nm taken in steps of up to 0.04 nm, so the checkpoint holds a
    # step size and a predictor history that the resumed run must continue from
    text = SLIDE.replace("step_nm = 0.02", "step_nm = 0.01") if adaptive else SLIDE
    extra = ({"adaptive_steps": True, "adaptive_max_step_nm": 0.04, "predictor": "quadratic", "net_ftol_nN": 0.002}
             if adaptive else {})
    a, _ = _killed_and_resumed_equals_uninterrupted(tmp_path, _scene(tmp_path, text, "slide", min_style="cg", **extra))
    if adaptive:       # long steps were taken, every point on the scene's grid
        d = np.asarray(a["end_displacement_nm"])
        assert len(d) < 11 and d[-1] == pytest.approx(0.1)
        assert np.allclose(d / 0.01, np.round(d / 0.01), atol=1e-9)


def _killed_and_resumed_equals_uninterrupted(tmp_path, scene) -> tuple[dict, dict]:
    """Run scene whole and killed after step 3 + resumed; assert the same curve (1e-6 nN) and dump; both curves."""
    full, cut = tmp_path / "full", tmp_path / "cut"
    assert main(["run", str(scene), "--engine", "lammps", "--out", str(full), "--no-progress"]) == 0
    # a real kill: the process SIGKILLs itself right after recording step 3; checkpoints every 2 recorded steps
    # however fast they come, so the last one holds steps 0-2 and the resumed run starts from step 2's state
    p = lammps_run_killed_after(scene, cut, 3, checkpoint_interval_s=0.0)
    assert p.returncode == -9, p.stderr
    assert not (cut / "result.json").exists()
    with np.load(cut / ".running" / "checkpoint.npz") as z:
        assert int(z["_n_steps"]) == 3
    assert main(["run", str(scene), "--engine", "lammps", "--out", str(cut), "--resume", "--no-progress"]) == 0
    a, b = _curve(full), _curve(cut)
    assert b["end_displacement_nm"] == pytest.approx(a["end_displacement_nm"])
    for comp in ("axial", "lateral", "normal"):
        assert np.allclose(a["force_nN"][comp], b["force_nN"][comp], atol=1e-6)
    assert np.allclose(a["energy_eV"], b["energy_eV"], atol=1e-7)
    assert list(read_dump(cut / "dump.lammpstrj").steps) == list(range(len(a["end_displacement_nm"])))
    return a, b


@pytest.mark.slow
@pytest.mark.parametrize("way", ["fixed", "adaptive", "saddle_exit"])
def test_kill_and_resume_under_newton_gives_the_same_curve(tmp_path, way):
    # the Newton minimiser keeps a stiffness matrix and L-BFGS pairs from step to step, the saddle check its
    # counters and last mode: the checkpoint carries them, so the resumed run takes the very iterations the
    # uninterrupted one takes
    adaptive = way == "adaptive"
    text = SLIDE.replace("step_nm = 0.02", "step_nm = 0.01") if adaptive else SLIDE
    extra = ({"adaptive_steps": True, "adaptive_max_step_nm": 0.04, "slip_min_style": "newton"} if adaptive else
             {"saddle_exit": True} if way == "saddle_exit" else {})
    scene = _scene(tmp_path, text, "slide", min_style="newton", **extra)
    a, b = _killed_and_resumed_equals_uninterrupted(tmp_path, scene)
    assert b["force_calls"] == a["force_calls"]       # the same iterations, not only an equally converged path
    m = json.loads((tmp_path / "cut" / "result.json").read_text())["model"]["minimiser"]
    assert m["newton"]["stiffness_matrices"] >= 1 and m["newton"]["fallbacks"] == 0
    if adaptive:
        assert len(a["end_displacement_nm"]) < 11
    if way == "saddle_exit":
        assert m["saddle_exit"]["checks"] == len(a["end_displacement_nm"]) - 1


@pytest.mark.slow
def test_mpi_two_ranks_agree_with_one(tmp_path):
    mpirun = Path(sys.executable).parent / "mpirun"
    if not mpirun.exists():
        pytest.skip("no mpirun next to the interpreter")
    scene = _scene(tmp_path, SLIDE.replace("end_displacement_nm = 0.1", "end_displacement_nm = 0.04"), "slide")
    one, two = tmp_path / "np1", tmp_path / "np2"
    assert main(["run", str(scene), "--engine", "lammps", "--out", str(one), "--no-progress"]) == 0
    p = subprocess.run([str(mpirun), "-np", "2", sys.executable, "-m", "gnrvdw.validation.cli", "run", str(scene),
                        "--engine", "lammps", "--out", str(two), "--no-progress"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr[-2000:]
    res2 = json.loads((two / "result.json").read_text())
    assert res2["model"]["nprocs"] == 2
    a, b = _curve(one), res2["curve"]
    # within the minimiser tolerance: the grip force is uncertain by the net force the tolerance leaves on the
    # free atoms (recorded per run; ~0.009 nN here, observed |dF| ~0.005 nN -- the two decompositions round
    # differently, and with only the midline held laterally the minimiser's paths part along the soft modes)
    res1 = json.loads((one / "result.json").read_text())
    tol_nN = max(1e-3 * 1.602, res1["model"]["minimiser"]["max_net_residual_force_nN"]
                 + res2["model"]["minimiser"]["max_net_residual_force_nN"])
    assert np.allclose(a["force_nN"]["axial"], b["force_nN"]["axial"], atol=tol_nN)
    assert np.allclose(a["energy_eV"], b["energy_eV"], atol=1e-3)
    print(f"\n[np=1 vs np=2] max |dF| {np.abs(np.subtract(a['force_nN']['axial'], b['force_nN']['axial'])).max():.2e} nN, "
          f"max |dE| {np.abs(np.subtract(a['energy_eV'], b['energy_eV'])).max():.2e} eV")


def test_parse_options_defaults_and_errors():
    opts = lammps_engine.parse_options({})
    assert opts["intralayer"] == "rebo" and opts["taper"] is True
    assert opts["edges"] == "hydrogen" and opts["interlayer_file"] == "CC.KC-full"
    assert opts["hydrogen_interlayer"] is False
    with pytest.raises(SceneError, match=r"unknown key 'gripnm'; allowed: intralayer"):
        lammps_engine.parse_options({"gripnm": 1})
    with pytest.raises(SceneError, match=r"grip_nm = -1"):
        lammps_engine.parse_options({"grip_nm": -1})
    with pytest.raises(SceneError, match=r"intralayer = 'lj'"):
        lammps_engine.parse_options({"intralayer": "lj"})
    with pytest.raises(SceneError, match=r"restart_every = 0"):
        lammps_engine.parse_options({"restart_every": 0})


def test_bad_scenes_are_one_line_errors(tmp_path, capsys):
    bad = _scene(tmp_path, PEEL, "missing", interlayer_file="nope.KC")
    assert main(["run", str(bad), "--engine", "lammps", "--out", str(tmp_path / "o1")]) == 2
    err = capsys.readouterr().err.strip()
    assert "nope.KC" in err and "\n" not in err
    big = _scene(tmp_path, PEEL.replace("step_nm = 0.05", "step_nm = 0.1"), "bigstep")
    assert main(["run", str(big), "--engine", "lammps", "--out", str(tmp_path / "o2")]) == 2
    assert "max_step_nm" in capsys.readouterr().err
    h = _scene(tmp_path, PEEL, "hyd", edges="hydrogen", hydrogen_interlayer=True)
    with pytest.raises(SceneError, match="C-H parameters"):
        lammps_engine.build(load_scene(h), tmp_path / "b")


def test_build_writes_structure_and_groups(tmp_path):
    scene = load_scene(_scene(tmp_path, PEEL, "peel"))
    info = lammps_engine.build(scene, tmp_path / "b")
    groups = json.loads((tmp_path / "b" / "groups.json").read_text())
    assert (tmp_path / "b" / "structure.extxyz").exists() and (tmp_path / "b" / "structure.data").exists()
    assert len(groups["ribbon"]) == info["n_ribbon"] and set(groups["grip"]) <= set(groups["ribbon"])
    assert not set(groups["substrate"]) & set(groups["ribbon"])


@pytest.mark.slow
def test_run_failure_keeps_finished_steps(tmp_path, monkeypatch):
    """Lost atoms at step 2 (a box too low for the lift): one-line error, steps 0-1 and a checkpoint stay."""
    from gnrvdw.validation import runner

    scene = load_scene(_scene(tmp_path, PEEL, "peel"))
    out = tmp_path / "fail"
    # travel -0.92 nm shrinks the box top to 0.08 nm above the ribbon: the grip leaves it at step 2
    system = build_system(2.5, 0.8, 0.0, grip_nm=0.3, travel_nm=(0.0, 0.3, -0.92))
    monkeypatch.setattr(lammps_engine, "system_for", lambda scene, opts=None: system)
    with pytest.raises(LammpsRunError) as exc:
        runner.run(scene, "lammps", out, progress=False)
    msg = str(exc.value)
    assert "Lost atoms" in msg and "\n" not in msg and "--resume" in msg
    work = out / runner.RUNNING
    lines = (work / "progress.jsonl").read_text().splitlines()
    assert len(lines) == 2
    assert runner.load_checkpoint(work / runner.CHECKPOINT)[0] == 2
    assert os.path.exists(work / "dump.lammpstrj")
    assert not (out / "result.json").exists()