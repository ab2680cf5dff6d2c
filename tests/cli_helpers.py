"""What the tests that drive `gnrvdw` in a subprocess share: the command, an environment that imports this
checkout, scene files from text, the one-line-error check, the tiny LAMMPS slide most of them run, and a LAMMPS
run killed part-way."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: a 2.2 nm armchair ribbon slid 0.1 nm in 0.02 nm steps, lateral held: a LAMMPS run of seconds
TINY_LAMMPS_SLIDE = """
name = "tiny_slide"
[ribbon]
length_nm = 2.2
width_nm = 0.8
orientation = "armchair"
[loading]
mode = "slide"
end_displacement_nm = 0.1
step_nm = 0.02
[constraints]
lateral = "fixed"
[atomistic]
grip_nm = 0.3
restart_every = 2
start_steps = 0
"""


def gnrvdw_cmd() -> list[str]:
    """The console script next to this interpreter, or the module when it is not installed."""
    exe = Path(sys.executable).parent / "gnrvdw"
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "gnrvdw.validation.cli"]


def repo_env() -> dict:
    """The environment with this checkout first on PYTHONPATH (a subprocess imports this code, not another)."""
    return {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}


def write_scene(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / f"{name}.toml"
    p.write_text(textwrap.dedent(text))
    return p


def one_line(stderr: str) -> str:
    """The one line a refusal or a failed run prints (asserts it is one, and no traceback)."""
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in stderr, stderr[-3000:]
    return lines[0]


def lammps_run_killed_after(scene: Path, out_dir: Path, step: int = 3, **run_kwargs) -> subprocess.CompletedProcess:
    """``validation.runner.run`` of scene on the LAMMPS engine in a subprocess that SIGKILLs itself right after
    recording load step ``step`` (a real kill: no cleanup runs); run_kwargs go to ``runner.run``."""
    return run_killed_after(scene, out_dir, "lammps", step, **run_kwargs)


def run_killed_after(scene: Path, out_dir: Path, engine: str, step: int, **run_kwargs) -> subprocess.CompletedProcess:
    """``validation.runner.run`` of scene on ``engine`` ("continuum" or "lammps") in a subprocess that SIGKILLs
    itself right after recording load step ``step``, before the checkpoint that step may be due for (a real kill:
    no cleanup runs); run_kwargs go to ``runner.run``."""
    module = {"continuum": "continuum_engine", "lammps": "lammps_engine"}[engine]
    extra = "".join(f", {k}={v!r}" for k, v in run_kwargs.items())
    script = textwrap.dedent(f"""
        import os, signal
        from gnrvdw.validation import runner
        from gnrvdw.validation.engines import {module} as engine_module
        from gnrvdw.validation.scene import load_scene
        orig = engine_module.Session.after_record
        def after_record(self, out_dir, k, step):
            orig(self, out_dir, k, step)
            if k == {step}:
                os.kill(os.getpid(), signal.SIGKILL)
        engine_module.Session.after_record = after_record
        runner.run(load_scene({str(scene)!r}), {engine!r}, {str(out_dir)!r}, progress=False{extra})
    """)
    return subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=repo_env(), timeout=300)
