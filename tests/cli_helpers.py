"""What the tests that drive `gnrvdw` in a subprocess share: the command, an environment that imports this
checkout, scene files from text, the one-line-error check, and the tiny LAMMPS slide most of them run."""

from __future__ import annotations

import os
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
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "validation.cli"]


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
