"""--resume from damaged state: a real continuum run SIGKILLed part-way, its checkpoint truncated or garbled, the last
line of its progress.jsonl torn as a kill mid-write leaves it; the resume continues from the last intact step, says
so in one line, and finishes with the uninterrupted run's curve bit for bit."""

from __future__ import annotations

import io
import json
import shutil
import signal
import subprocess
from pathlib import Path

import numpy as np
import pytest

from gnrvdw.validation.runner import CHECKPOINT, CHECKPOINT_PREVIOUS, RUNNING, load_checkpoint

from cli_helpers import gnrvdw_cmd, one_line, repo_env, run_killed_after, write_scene

# every case kills a real run and resumes it: the full run's, not the fast core's
pytestmark = pytest.mark.slow

#: 109 recorded steps in about 0.3 s; checkpoints every 7 steps (at 1, 8, 15, 22, 29, ... recorded steps)
SCENE = """
name = "damaged"
[ribbon]
length_nm = 12.0
width_nm = 1.0
orientation = "zigzag"
[loading]
mode = "slide"
end_displacement_nm = 0.25
step_nm = 0.0025
[constraints]
lateral = "fixed"
normal = "fixed"
[continuum]
checkpoint_every = 7
"""
KILLED_AFTER = 29       # step 29 recorded (30 lines), the last checkpoint at 29 steps, the previous one at 22


@pytest.fixture(scope="module")
def killed(tmp_path_factory):
    """(scene file, the uninterrupted run's result, the staging folder a kill after step 29 left)."""
    d = tmp_path_factory.mktemp("damaged")
    scene = write_scene(d, "damaged", SCENE)
    p = subprocess.run(gnrvdw_cmd() + ["run", str(scene), "--out", str(d / "full"), "--no-progress"],
                       capture_output=True, text=True, env=repo_env(), timeout=300)
    assert p.returncode == 0, p.stderr
    p = run_killed_after(scene, d / "cut", "continuum", KILLED_AFTER, checkpoint_interval_s=0.0)
    assert p.returncode == -signal.SIGKILL, p.stderr[-2000:]
    work = d / "cut" / RUNNING
    assert len((work / "progress.jsonl").read_text().splitlines()) == KILLED_AFTER + 1
    assert load_checkpoint(work / CHECKPOINT)[0] == 29 and load_checkpoint(work / CHECKPOINT_PREVIOUS)[0] == 22
    return scene, json.loads((d / "full" / "result.json").read_text()), d / "cut"


def _resume_damaged(killed, tmp_path: Path, damage) -> tuple[str, dict]:
    """Copy the killed run, damage its staging folder, --resume it: (the one stderr line, the result), after
    checking that the resumed curve is the uninterrupted one bit for bit and that nothing of the resume is left."""
    scene, full, cut = killed
    out = tmp_path / "cut"
    shutil.copytree(cut, out, symlinks=True)
    damage(out / RUNNING)
    p = subprocess.run(gnrvdw_cmd() + ["run", str(scene), "--out", str(out), "--no-progress", "--resume"],
                       capture_output=True, text=True, env=repo_env(), timeout=300)
    assert p.returncode == 0, p.stderr
    line = one_line(p.stderr)
    result = json.loads((out / "result.json").read_text())
    assert result["curve"] == full["curve"]          # bit for bit: the same arithmetic from the same state
    assert result["metrics"] == full["metrics"]
    assert not (out / RUNNING).exists() and not (out / CHECKPOINT_PREVIOUS).exists()
    return line, result


def _truncate(path: Path, keep: float = 0.5) -> None:
    data = path.read_bytes()
    path.write_bytes(data[:int(len(data) * keep)])


def _garble(path: Path) -> None:
    path.write_bytes(np.random.default_rng(0).bytes(path.stat().st_size))


def _not_a_checkpoint(path: Path) -> None:
    """A whole zip of arrays without the step count (an npz that is not a run's checkpoint)."""
    buf = io.BytesIO()
    np.savez(buf, q=np.zeros(3))
    path.write_bytes(buf.getvalue())


def _tear_last_line(progress: Path, drop: int = 0) -> None:
    """Remove the last ``drop`` lines, then cut the new last line in the middle (no newline): a kill mid-write."""
    lines = progress.read_text().splitlines(keepends=True)
    lines = lines[:len(lines) - drop]
    lines[-1] = lines[-1][:len(lines[-1]) // 2]
    progress.write_text("".join(lines))


@pytest.mark.parametrize("damage,why", [
    (lambda p: _truncate(p), "BadZipFile"),
    (lambda p: _truncate(p, 0.0), "EOFError"),
    (_garble, "damaged"),
    (_not_a_checkpoint, "KeyError"),
], ids=["truncated", "empty", "garbled", "not-a-checkpoint"])
def test_a_damaged_checkpoint_falls_back_to_the_previous_one(killed, tmp_path, damage, why):
    line, result = _resume_damaged(killed, tmp_path, lambda work: damage(work / CHECKPOINT))
    assert "from step 22 (its previous checkpoint; checkpoint.npz is damaged (" in line and why in line, line
    assert result["model"]["resumed_from_steps"] == [22]


def test_a_torn_last_line_is_dropped_and_named(killed, tmp_path):
    """The kill cut step 29's line: steps 0..28 are whole, the last checkpoint holds them."""
    line, result = _resume_damaged(killed, tmp_path, lambda work: _tear_last_line(work / "progress.jsonl"))
    assert "from step 29 (its last checkpoint); dropped the torn last line of progress.jsonl" in line, line
    assert "not a whole record of step 29" in line
    assert result["model"]["resumed_from_steps"] == [29]


def test_a_checkpoint_past_the_whole_steps_falls_back(killed, tmp_path):
    """Step 28's line torn (29's gone): the last checkpoint would skip a step no file records; the previous one
    does not."""
    line, result = _resume_damaged(killed, tmp_path, lambda work: _tear_last_line(work / "progress.jsonl", drop=1))
    assert "from step 22 (its previous checkpoint; checkpoint.npz is at step 29, past the 28 whole steps" in line
    assert "dropped the torn last line of progress.jsonl (not a whole record of step 28" in line, line
    assert result["model"]["resumed_from_steps"] == [22]


def test_garbage_inside_progress_keeps_the_steps_before_it(killed, tmp_path):
    def damage(work):
        p = work / "progress.jsonl"
        lines = p.read_text().splitlines(keepends=True)
        lines[20] = "\0" * 40 + "\n"        # what a power cut can leave in a page that never reached the disk
        p.write_text("".join(lines))
    line, result = _resume_damaged(killed, tmp_path, damage)
    # both checkpoints (29, 22) are past the 20 whole steps: the run restarts, and says why
    assert "checkpoint.npz is at step 29, past the 20 whole steps" in line and "restarting from step 0" in line, line
    assert "dropped lines 21-30 of progress.jsonl (line 21 is not a whole record of step 20)" in line
    assert result["model"]["resumed_from_steps"] == []


@pytest.mark.parametrize("previous", ["damaged", "absent"])
def test_no_whole_checkpoint_restarts_saying_so(killed, tmp_path, previous):
    def damage(work):
        _truncate(work / CHECKPOINT)
        if previous == "damaged":
            _garble(work / CHECKPOINT_PREVIOUS)
        else:
            (work / CHECKPOINT_PREVIOUS).unlink()
    line, result = _resume_damaged(killed, tmp_path, damage)
    assert "checkpoint.npz is damaged (BadZipFile" in line, line
    assert ("checkpoint.prev.npz is damaged" in line) == (previous == "damaged")
    assert "no whole checkpoint to continue from, restarting from step 0" in line and "without --resume" in line
    assert result["model"]["resumed_from_steps"] == []



def _leave_temporaries(work: Path) -> None:
    """What a kill in the middle of a checkpoint or a fields write leaves: the writer's temporary files."""
    (work / f".{CHECKPOINT}.4242.tmp").write_bytes(b"half a checkpoint")
    (work / ".progress.jsonl.4242.tmp").write_text('{"step": 3')


def test_a_killed_writers_temporary_files_do_not_outlive_the_resume(killed, tmp_path):
    _, _ = _resume_damaged(killed, tmp_path, _leave_temporaries)
    assert not list((tmp_path / "cut").rglob("*.tmp"))
