"""Every error in its class, through `gnrvdw` as a user meets it: a path that is wrong (too long, a dangling
symlink, a symlink loop, a file where a folder goes, a folder, FIFO or device where a scene file goes) and a load
step below its floor are refused in one line (exit 2), a full disk fails the run in one line (exit 1) keeping its
steps; never a traceback or "internal error"."""

from __future__ import annotations

import errno
import json
import os
import shlex
import shutil
import subprocess
from pathlib import Path

import pytest

from gnrvdw.validation.runner import RUNNING

from cli_helpers import gnrvdw_cmd, one_line, repo_env, write_scene

# every case runs the command line in a subprocess: the full run's, not the fast core's
pytestmark = pytest.mark.slow

SCENE = """
name = "small"
[ribbon]
length_nm = 5.0
width_nm = 1.0
orientation = "zigzag"
[loading]
mode = "slide"
end_displacement_nm = 0.05
step_nm = 0.01
[constraints]
lateral = "fixed"
normal = "fixed"
"""


def _gnrvdw(args, cwd: Path, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run(gnrvdw_cmd() + [str(a) for a in args], capture_output=True, text=True, env=repo_env(),
                          cwd=cwd, timeout=timeout)


def _refused(p: subprocess.CompletedProcess, code: int = 2) -> str:
    line = one_line(p.stderr)
    assert p.returncode == code, p.stderr
    assert "internal error" not in line and "--debug" not in line, line
    return line


def _scene(tmp_path: Path, text: str = SCENE) -> Path:
    return write_scene(tmp_path, "small", text)


def _cases(tmp_path: Path) -> dict:
    """name -> (argv, what the one line must say): each a path or value in a class of its own."""
    scene = _scene(tmp_path)
    long_name = tmp_path / ("x" * 300)
    (tmp_path / "afile").write_text("not a folder\n")
    (tmp_path / "adir").mkdir()
    os.symlink(tmp_path / "nowhere", tmp_path / "dangling")
    os.symlink(tmp_path / "loop_b", tmp_path / "loop_a")
    os.symlink(tmp_path / "loop_a", tmp_path / "loop_b")
    os.mkfifo(tmp_path / "fifo")
    (tmp_path / "staged").mkdir()
    (tmp_path / "staged" / RUNNING).write_text("someone's file\n")
    too_long, loop = os.strerror(errno.ENAMETOOLONG), os.strerror(errno.ELOOP)
    run = ["run", scene, "--no-progress", "--out"]
    return {
        "out too long": (run + [long_name], f"--out '{long_name}': {too_long}"),
        "out below a too-long name": (run + [long_name / "run"], too_long),
        "scene too long": (["run", f"{long_name}.toml", "--out", tmp_path / "o"], f"{too_long}"),
        "out dangling symlink": (run + [tmp_path / "dangling"], "is a symlink to"),
        "out below a dangling symlink": (run + [tmp_path / "dangling" / "run"], "which does not exist"),
        "scene dangling symlink": (["run", tmp_path / "dangling", "--out", tmp_path / "o"], "is a symlink to"),
        "out symlink loop": (run + [tmp_path / "loop_a"], loop),
        "scene symlink loop": (["run", tmp_path / "loop_a", "--out", tmp_path / "o"], loop),
        "out a file": (run + [tmp_path / "afile"], "is a file, not a folder"),
        "out below a file": (run + [tmp_path / "afile" / "run"], os.strerror(errno.ENOTDIR)),
        "build out a file": (["build", scene, "--out", tmp_path / "afile"], "is a file, not a folder"),
        "fit out a file": (["fit", "elastic", "--out", tmp_path / "afile"], "is a file, not a folder"),
        ".running a file": (run + [tmp_path / "staged"], "is a file, not a run's staging folder"),
        ".running a file, resume": (run + [tmp_path / "staged", "--resume"], "is a file, not a run's staging folder"),
        "scene a directory": (["run", tmp_path / "adir", "--out", tmp_path / "o"], "is a directory, not a scene"),
        "scene a FIFO": (["run", tmp_path / "fifo", "--out", tmp_path / "o"], "is not a regular file (a FIFO)"),
        "scene /dev/zero": (["run", "/dev/zero", "--out", tmp_path / "o"], "is not a regular file (a device)"),
        "plot out a folder": (["plot", "tractions", "--out", tmp_path / "adir"], "names a folder; give a .png file"),
        "plot out a folder/": (["plot", "tractions", "--out", f"{tmp_path / 'adir'}/"], "names a folder"),
    }


CASES = ["out too long", "out below a too-long name", "scene too long", "out dangling symlink",
         "out below a dangling symlink", "scene dangling symlink", "out symlink loop", "scene symlink loop",
         "out a file", "out below a file", "build out a file", "fit out a file", ".running a file",
         ".running a file, resume", "scene a directory", "scene a FIFO", "scene /dev/zero", "plot out a folder",
         "plot out a folder/"]


@pytest.mark.parametrize("case", CASES)
def test_a_wrong_path_is_refused_in_one_line(tmp_path, case):
    argv, says = _cases(tmp_path)[case]
    line = _refused(_gnrvdw(argv, tmp_path, timeout=60))
    assert says in line, line
    assert not (tmp_path / "o").exists()                                  # refused before anything is written
    assert (tmp_path / "staged" / RUNNING).read_text() == "someone's file\n"
    assert (tmp_path / "afile").read_text() == "not a folder\n" and os.path.islink(tmp_path / "dangling")


@pytest.mark.parametrize("loading,says", [
    ("end_displacement_nm = 1e-300", "[loading] end_displacement_nm = 1e-300: must cover at least one load step"),
    ("end_displacement_nm = 1e-300\nstep_nm = 1e-300", "end_displacement_nm = 1e-300: must cover at least one"),
    ("end_displacement_nm = 1e-7\nstep_nm = 1e-7", "end_displacement_nm = 1e-07: must cover at least one"),
    ("end_displacement_nm = 0.05\nstep_nm = 1e-9", "[loading] step_nm = 1e-09: must be >= 1e-06 nm"),
    ("end_displacement_nm = 0.001", "end_displacement_nm = 0.001: must cover at least one load step (step_nm, "
                                    "0.0025 by default"),
])
def test_a_load_below_its_floor_is_refused_naming_the_floor(tmp_path, loading, says):
    text = SCENE.replace("end_displacement_nm = 0.05\nstep_nm = 0.01", loading)
    line = _refused(_gnrvdw(["run", _scene(tmp_path, text), "--out", tmp_path / "o", "--no-progress"], tmp_path))
    assert says in line, line
    if "1e-300" in loading or "1e-9" in loading or "1e-7" in loading:
        assert "1e-06 nm, the size the equilibria are converged to" in line      # the floor, and why
    assert not (tmp_path / "o").exists()


def test_the_smallest_step_runs(tmp_path):
    text = SCENE.replace("end_displacement_nm = 0.05\nstep_nm = 0.01", "end_displacement_nm = 2e-6\nstep_nm = 1e-6")
    p = _gnrvdw(["run", _scene(tmp_path, text), "--out", tmp_path / "o", "--no-progress"], tmp_path)
    assert p.returncode == 0, p.stderr
    curve = json.loads((tmp_path / "o" / "result.json").read_text())["curve"]
    d = curve["end_displacement_nm"]       # the solver may refine the first steps, never coarsen them
    assert d[0] == 0.0 and d[-1] == pytest.approx(2e-6, abs=1e-15) and len(d) >= 3


def _on_tmpfs(where: Path, size: str, script: str) -> subprocess.CompletedProcess | None:
    """Run the shell ``script`` with a tmpfs of ``size`` mounted at ``where`` (a private mount namespace: unshare;
    the tmpfs goes when the script ends), or None where this machine cannot mount one."""
    if shutil.which("unshare") is None:
        return None
    where.mkdir()
    mount = f"mount -t tmpfs -o size={size} tmpfs {shlex.quote(str(where))}"
    if subprocess.run(["unshare", "-rm", "sh", "-c", mount], capture_output=True).returncode:
        return None
    return subprocess.run(["unshare", "-rm", "sh", "-c", f"{mount} && {{ {script}; }}"], capture_output=True,
                          text=True, env=repo_env(), cwd=where.parent, timeout=120)


def test_a_full_disk_fails_the_run_in_one_line_and_resume_finishes_it(tmp_path):
    """A 24 kB disk fills part-way through the run: exit 1, one line naming the device error and what is kept; the
    kept steps, copied to a roomy disk, resume to the uninterrupted curve bit for bit."""
    scene = _scene(tmp_path, SCENE.replace("length_nm = 5.0", "length_nm = 12.0")
                   .replace("end_displacement_nm = 0.05\nstep_nm = 0.01", "end_displacement_nm = 0.25\nstep_nm = 0.0025"))
    disk, kept = tmp_path / "disk", tmp_path / "kept"
    run = shlex.join(gnrvdw_cmd() + ["run", str(scene), "--out", str(disk / "run"), "--no-progress"])
    p = _on_tmpfs(disk, "24k", f"{run}; rc=$?; cp -r {shlex.quote(str(disk / 'run'))} {shlex.quote(str(kept))}; "
                  "exit $rc")
    if p is None:
        pytest.skip("no tmpfs can be mounted here (unshare -rm)")
    line = _refused(p, code=1)
    assert line.startswith("gnrvdw: run failed: ") and os.strerror(errno.ENOSPC) in line, line
    assert "are kept in" in line and "--resume" in line
    full = _gnrvdw(["run", scene, "--out", tmp_path / "full", "--no-progress"], tmp_path)
    assert full.returncode == 0, full.stderr
    a = json.loads((tmp_path / "full" / "result.json").read_text())["curve"]
    n = len((kept / RUNNING / "progress.jsonl").read_text().splitlines())
    assert 0 < n < len(a["energy_eV"])
    p = _gnrvdw(["run", scene, "--out", kept, "--no-progress", "--resume"], tmp_path)
    assert p.returncode == 0, p.stderr
    assert "resuming" in one_line(p.stderr)
    assert json.loads((kept / "result.json").read_text())["curve"] == a
